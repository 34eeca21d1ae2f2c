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

fn one(s: &str) -> Relation {
    let p = parse(s).unwrap_or_else(|e| panic!("{s}: {e}"));
    assert_eq!(p.target.len(), 1, "{s}: {p:?}");
    p.target[0].clone()
}

fn metres(r: &Relation) -> Option<(f32, bool)> {
    r.distance.map(|d| (d.metres, d.ring))
}

#[test]
fn distances_before_the_relation_after_by_and_as_rings() {
    for (s, m) in [
        ("put the cyan bowl 10 cm left of the chocolate", 0.1),
        ("put the cyan bowl 10cm to the left of the chocolate", 0.1),
        ("put the cyan bowl 0.1 m left of the chocolate", 0.1),
        ("put the cyan bowl ten centimetres left of the chocolate", 0.1),
        ("put the cyan bowl half a metre left of the chocolate", 0.5),
        ("put the cyan bowl two inches left of the chocolate", 0.0508),
        ("put the cyan bowl 1 ft left of the chocolate", 0.3048),
        ("put the cyan bowl 50 mm left of the chocolate", 0.05),
        ("put the cyan bowl about 10 cm just left of the chocolate", 0.1),
        ("put the cyan bowl left of the chocolate by 10 cm", 0.1),
    ] {
        let p = parse(s).unwrap();
        assert_eq!(p.source, "cyan bowl", "{s}");
        let r = &p.target[0];
        assert_eq!((r.reference.as_str(), r.predicate), ("chocolate", Left), "{s}");
        assert_eq!(metres(r), Some((m, false)), "{s}");
    }
    let r = one("put the lid 10 cm from the pot");
    assert_eq!((r.predicate, metres(&r)), (Close, Some((0.1, true))));
    let r = one("put the lid 10 cm away from the pot");
    assert_eq!((r.predicate, metres(&r)), (Close, Some((0.1, true))));
    // "far away from" is still far, with no distance.
    let r = one("put the lid far away from the pot");
    assert_eq!((r.predicate, metres(&r)), (Far, None));
    // A distance far too long for a table is read; the pipeline refuses it.
    assert_eq!(metres(&one("put the lid 10 km left of the pot")), Some((10_000.0, false)));
}

#[test]
fn bad_distances_and_numbers_in_names_are_errors() {
    assert_eq!(
        parse("put the lid -5 cm left of the pot").unwrap_err(),
        ParseError::BadDistance { text: "-5 cm".into() }
    );
    assert!(matches!(
        parse("put the lid 10 cm in the box"),
        Err(ParseError::DistanceWithout { predicate: In, .. })
    ));
    assert_eq!(
        parse("put the cup 10 left of the plate").unwrap_err(),
        ParseError::NumberInName { words: "10".into(), name: "cup 10".into() }
    );
    assert!(matches!(
        parse("put the cup left of the plate 10 cm"),
        Err(ParseError::NumberInName { .. })
    ));
}

#[test]
fn between_two_references_and_with_other_relations() {
    let r = one("put the cup between the bowl and the plate");
    assert_eq!(
        (r.reference.as_str(), r.predicate, r.and.as_deref()),
        ("bowl", Between, Some("plate"))
    );
    for s in [
        "put the cup in between the bowl and the plate",
        "put the cup halfway between the bowl and the plate",
        "put the cup in the middle of the bowl and the plate",
    ] {
        let r = one(s);
        assert_eq!(
            (r.reference.as_str(), r.predicate, r.and.as_deref()),
            ("bowl", Between, Some("plate")),
            "{s}"
        );
    }
    let p = parse("put the cup between the black and white mug and the plate and close to the jar")
        .unwrap();
    assert_eq!(p.target[0].reference, "black and white mug");
    assert_eq!(p.target[0].and.as_deref(), Some("plate"));
    assert_eq!((p.target[1].reference.as_str(), p.target[1].predicate), ("jar", Close));
    // "in the middle of" one object is still the centre.
    assert_eq!(one("put the cup in the middle of the tray").predicate, Center);
    assert!(matches!(parse("put the cup between the bowl"), Err(ParseError::Between { .. })));
    assert!(matches!(
        parse("put the cup between the bowl and the bowl"),
        Err(ParseError::Between { .. })
    ));
}

#[test]
fn word_orders_beyond_the_verb_first_template() {
    // (instruction, action, source, relations)
    type Case<'a> = (&'a str, &'a str, &'a str, Vec<(&'a str, Predicate)>);
    let cases: [Case<'_>; 8] = [
        ("Next to the plate, set the cup down", "set", "cup", vec![("plate", Close)]),
        (
            "to the left of the bowl and behind the tray, put the mug",
            "put",
            "mug",
            vec![("bowl", Left), ("tray", Above)],
        ),
        ("the cup belongs next to the plate", "belongs", "cup", vec![("plate", Close)]),
        ("the mug should go left of the tray", "should go", "mug", vec![("tray", Left)]),
        ("put the cup down so that it sits behind the box", "put", "cup", vec![("box", Above)]),
        ("put the cup somewhere near the box", "put", "cup", vec![("box", Close)]),
        ("pick up the mug and put it left of the plate", "put", "mug", vec![("plate", Left)]),
        ("place the cup at the box's right", "place", "cup", vec![("box", Right)]),
    ];
    for (s, action, source, want) in cases {
        let p = parse(s).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!((p.action.as_str(), p.source.as_str()), (action, source), "{s}");
        assert_eq!(rels(&p), want, "{s}");
    }
    let p = parse("put the cup next to the bowl, to its left").unwrap();
    assert_eq!(rels(&p), [("bowl", Close), ("bowl", Left)]);
    let p = parse("put the cup left of the red box and behind it").unwrap();
    assert_eq!(rels(&p), [("red box", Left), ("red box", Above)]);
    assert_eq!(one("put the cup on top of the box").predicate, In);
    assert_eq!(one("put the cup inside the box").predicate, In);
    assert_eq!(
        parse("put the cup behind it").unwrap_err(),
        ParseError::DanglingPronoun { word: "it".into() }
    );
}

#[test]
fn picks_among_same_named_objects() {
    let p = parse("put the rightmost cup left of the plate").unwrap();
    assert_eq!(
        (p.source.as_str(), p.source_pick.clone()),
        ("cup", Some(Pick::Order { from: super::super::Side::Right, n: 1 }))
    );
    use super::super::Side;
    let cases: [(&str, Pick); 8] = [
        ("put the cup left of the leftmost plate", Pick::Order { from: Side::Left, n: 1 }),
        (
            "put the cup left of the second plate from the front",
            Pick::Order { from: Side::Front, n: 2 },
        ),
        (
            "put the cup left of the last plate from the left",
            Pick::Order { from: Side::Right, n: 1 },
        ),
        ("put the cup left of the plate on the right", Pick::Order { from: Side::Right, n: 1 }),
        (
            "put the cup left of the plate nearest the bowl",
            Pick::Nearness { reference: "bowl".into(), farthest: false },
        ),
        (
            "put the cup left of the plate farthest from the bowl",
            Pick::Nearness { reference: "bowl".into(), farthest: true },
        ),
        ("put the cup left of the larger plate", Pick::Size { larger: true }),
        (
            "put the cup left of the plate that is behind the bowl",
            Pick::Relation { predicate: Above, reference: "bowl".into() },
        ),
    ];
    for (s, pick) in cases {
        let r = one(s);
        assert_eq!((r.reference.as_str(), r.pick), ("plate", Some(pick)), "{s}");
    }
    // A pick on the source, then a relation.
    let p = parse("put the cup nearest the bowl behind the box").unwrap();
    assert_eq!(p.source, "cup");
    assert_eq!(p.source_pick, Some(Pick::Nearness { reference: "bowl".into(), farthest: false }));
    assert_eq!(rels(&p), [("box", Above)]);
    // "on the left of" is still a relation.
    assert_eq!(one("put the cup on the left of the plate").pick, None);
    // An ordinal needs a side to count from.
    assert!(parse("put the cup left of the second plate").is_err());
}

#[test]
fn manner_adverbs_are_read_and_left_out() {
    let p = parse("carefully put the cup next to the plate quickly").unwrap();
    assert_eq!((p.source.as_str(), rels(&p)), ("cup", vec![("plate", Close)]));
    let p = parse("put the cup gently next to the plate, please").unwrap();
    assert_eq!((p.source.as_str(), rels(&p)), ("cup", vec![("plate", Close)]));
}
