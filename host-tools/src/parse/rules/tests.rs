//! The rules parser's unit tests: the templates, the word orders, the phrases and every error.

use super::*;
use Predicate::*;

fn parse(s: &str) -> Result<Parse, ParseError> {
    RulesParser.parse(s)
}

fn rels(p: &Parse) -> Vec<(&str, Predicate)> {
    p.target.iter().map(|r| (r.reference.as_str(), r.predicate)).collect()
}

#[test]
fn reads_the_benchmark_templates() {
    let p = parse("put the red cube to the left of the blue ring").unwrap();
    assert_eq!((p.action.as_str(), p.source.as_str()), ("put", "red cube"));
    assert_eq!(rels(&p), [("blue ring", Left)]);
    let p = parse("pack the black and blue sneakers in the brown box").unwrap();
    assert_eq!(p.source, "black and blue sneakers");
    assert_eq!(rels(&p), [("brown box", In)]);
    let p = parse(
        "put the red cube above and to the left of the gray ring, far away from the \
         cyan bowl and close to the blue cube",
    )
    .unwrap();
    assert_eq!(rels(&p), [("gray ring", AboveLeft), ("cyan bowl", Far), ("blue cube", Close)]);
    let p = parse(
        "put the red cube behind the blue ring and put the red cube in front of the green bowl",
    )
    .unwrap();
    assert_eq!(rels(&p), [("blue ring", Above), ("green bowl", Below)]);
}

#[test]
fn names_with_and_stay_whole() {
    let p = parse("put the red and white flashlight left of the black and blue sneakers").unwrap();
    assert_eq!(p.source, "red and white flashlight");
    assert_eq!(rels(&p), [("black and blue sneakers", Left)]);
}

#[test]
fn polite_openings_are_skipped() {
    let p = parse("Could you please put the cube near the ring, please?").unwrap();
    assert_eq!((p.action.as_str(), p.source.as_str()), ("put", "cube"));
    assert_eq!(rels(&p), [("ring", Close)]);
}

#[test]
fn robot_moves_itself() {
    let p = parse("move to the front of the table").unwrap();
    assert_eq!((p.action.as_str(), p.source.as_str()), ("move", "robot"));
    assert_eq!(rels(&p), [("table", Below)]);
}

#[test]
fn errors_name_what_failed() {
    assert_eq!(parse("  "), Err(ParseError::Empty));
    assert_eq!(parse("please"), Err(ParseError::Empty));
    assert!(matches!(parse("the cube left of the ring"), Err(ParseError::NoAction { .. })));
    assert!(matches!(parse("put the cube"), Err(ParseError::NoRelation { .. })));
    assert!(matches!(parse("put left of the ring"), Err(ParseError::NoSource { .. })));
    assert_eq!(
        parse("put the red cube the blorp of the cube").unwrap_err().to_string(),
        "could not read a relation in \"the blorp of the cube\""
    );
    assert_eq!(
        parse("put the cube left of the ring and the blorp of the cube").unwrap_err().to_string(),
        "could not read a relation in \"the blorp of the cube\""
    );
    assert_eq!(
        parse("put the cube left of the ring, blorp the bowl").unwrap_err(),
        ParseError::UnreadRelation { part: "blorp the bowl".into() }
    );
    assert_eq!(
        parse("put the cube to the left of").unwrap_err(),
        ParseError::NoReference { relation: "to the left of".into() }
    );
    assert_eq!(
        parse("put the cube left of the ring or right of the bowl"),
        Err(ParseError::Unsupported { word: "or".into() })
    );
    assert!(matches!(
        parse("put the cube left of the ring and put the bowl behind the ring"),
        Err(ParseError::TwoSources { .. })
    ));
}

#[test]
fn lists_of_references_share_the_predicate() {
    let p = parse("put the red cube far from the blue ring and the green bowl").unwrap();
    assert_eq!(rels(&p), [("blue ring", Far), ("green bowl", Far)]);
    let p = parse("put the cube next to the ring, a bowl and the cylinder, and behind the box")
        .unwrap();
    assert_eq!(rels(&p), [("ring", Close), ("bowl", Close), ("cylinder", Close), ("box", Above)]);
}

#[test]
fn adverbs_before_a_relation_are_dropped() {
    let p = parse("put the red cube just behind the blue ring").unwrap();
    assert_eq!((p.source.as_str(), rels(&p)), ("red cube", vec![("blue ring", Above)]));
    let p = parse("put the red cube right behind the ring and directly left of the bowl").unwrap();
    assert_eq!(p.source, "red cube");
    assert_eq!(rels(&p), [("ring", Above), ("bowl", Left)]);
    // "right of" is still a relation, and "right next to" still close.
    let p = parse("put the cube right of the ring and right next to the bowl").unwrap();
    assert_eq!(rels(&p), [("ring", Right), ("bowl", Close)]);
}

#[test]
fn wrappers_closings_and_conjunctions_are_read() {
    let p = parse("I\u{2019}d like you to put the cup left of the plate for me, thanks!").unwrap();
    assert_eq!((p.action.as_str(), p.source.as_str()), ("put", "cup"));
    assert_eq!(rels(&p), [("plate", Left)]);
    let p = parse("now then set the mug down near the cup as well as the plate but also behind the bowl, please and thank you")
        .unwrap();
    assert_eq!((p.action.as_str(), p.source.as_str()), ("set", "mug"));
    assert_eq!(rels(&p), [("cup", Close), ("plate", Close), ("bowl", Above)]);
    let p = parse("put the cup left and behind the plate then right of the bowl").unwrap();
    assert_eq!(rels(&p), [("plate", AboveLeft), ("bowl", Right)]);
    let p = parse("put the cup at the back-left corner of the tray").unwrap();
    assert_eq!(rels(&p), [("tray", AboveLeft)]);
    assert_eq!(
        parse("put the cup near the plate thank you very much").unwrap_err(),
        ParseError::UnreadRelation { part: "thank you very much".into() }
    );
}

#[test]
fn a_reference_naming_the_moved_object_is_refused() {
    for s in [
        "put the red apple left of the red apple",
        "put the red apples behind the cube and left of the red apple",
    ] {
        match parse(s) {
            Err(ParseError::SelfReference { phrase }) => {
                assert!(phrase.starts_with("red apple"), "{s}")
            }
            other => panic!("{s}: {other:?}"),
        }
    }
    let e = parse("put the red apple left of the red apple").unwrap_err();
    assert_eq!(
        e.to_string(),
        "the reference \"red apple\" names the object being moved; a reference must be another \
         object"
    );
    // Another object with an overlapping name is fine.
    assert!(parse("put the red apple left of the green apple").is_ok());
    assert!(parse("put the apple left of the red apple").is_ok());
}

#[test]
fn tokenizer_splits_commas_and_drops_punctuation() {
    assert_eq!(tokenize("Put the Cube, please!"), ["put", "the", "cube", ",", "please"]);
}
