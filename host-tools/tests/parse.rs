//! Accuracy tests of the rules parser: the suite's ground-truth parses (a generated subset of
//! every task's test split) and the hand-written paraphrase set, plus `lingo parse` itself.

use std::process::{Command, Output};

use lingo_host_tools::parse::{Parse, Parser, RulesParser, accuracy};

/// Test episodes per task: enough for every template and relation, a few seconds in debug.
const PER_TASK: u32 = 40;

const PARAPHRASES: &str = include_str!("data/paraphrases.jsonl");

/// Instructions phrased the way people talk (politeness, wrappers, more verbs, lists with
/// "but", diagonals), written by `data/phrasings.py` from word lists of its own.
const PHRASINGS: &str = include_str!("data/phrasings.jsonl");

fn lingo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lingo")).args(args).output().expect("run lingo")
}

#[test]
fn suite_ground_truth_is_matched_on_every_task() {
    let scores: Vec<_> = lingo_host_tools::bench::task::Task::ALL
        .iter()
        .map(|&t| accuracy::score_task(&RulesParser, t, PER_TASK).unwrap())
        .collect();
    println!("{}", accuracy::table(&scores));
    for s in &scores {
        assert_eq!(s.total, PER_TASK as usize, "{}", s.name);
        assert!(s.percent() >= 99.0, "{}: {:.2}% {:?}", s.name, s.percent(), s.first_miss);
    }
}

#[test]
fn the_language_family_is_read_as_its_gold_parse() {
    let scores: Vec<_> = lingo_host_tools::bench::task::Task::LANGUAGE
        .iter()
        .map(|&t| accuracy::score_task(&RulesParser, t, 200).unwrap())
        .collect();
    println!("{}", accuracy::table(&scores));
    for s in &scores {
        assert!(s.percent() >= 99.0, "{}: {:.2}% {:?}", s.name, s.percent(), s.first_miss);
    }
}

#[test]
fn paraphrase_set_is_parsed_exactly() {
    let set = accuracy::read_paraphrases(PARAPHRASES).unwrap();
    assert!(set.len() >= 60, "{} paraphrases", set.len());
    let score = accuracy::score_paraphrases(&RulesParser, "paraphrases", &set);
    println!("{}", accuracy::table(std::slice::from_ref(&score)));
    assert_eq!(score.exact, score.total, "{:?}", score.first_miss);
}

#[test]
fn everyday_phrasings_are_parsed_at_least_97_percent() {
    let set = accuracy::read_paraphrases(PHRASINGS).unwrap();
    assert!(set.len() >= 300, "{} phrasings", set.len());
    let score = accuracy::score_paraphrases(&RulesParser, "phrasings", &set);
    println!("{}", accuracy::table(std::slice::from_ref(&score)));
    for p in &set {
        let got = RulesParser.parse(&p.instruction);
        if got.as_ref() != Ok(&p.parse) {
            println!("miss: {}\n  got {:?}", p.instruction, got);
        }
    }
    assert!(score.percent() >= 97.0, "{}/{}: {:?}", score.exact, score.total, score.first_miss);
}

#[test]
fn everyday_wrappers_and_lists_are_read() {
    use lingo_core::Predicate::*;
    let read = |s: &str| {
        let p = RulesParser.parse(s).unwrap_or_else(|e| panic!("{s}: {e}"));
        let rels: Vec<(String, lingo_core::Predicate)> =
            p.target.iter().map(|r| (r.reference.clone(), r.predicate)).collect();
        (p.action, p.source, rels)
    };
    let r = |s: &str, p| (s.to_string(), p);
    assert_eq!(
        read("put the red cube left of the ring and close to the blue cylinder, thanks"),
        ("put".into(), "red cube".into(), vec![r("ring", Left), r("blue cylinder", Close)])
    );
    assert_eq!(
        read("I'd like you to put the pink triangle in front of the beige cup"),
        ("put".into(), "pink triangle".into(), vec![r("beige cup", Below)])
    );
    assert_eq!(
        read("Now, could you slide the mug left of the cup, behind the plate and near the bowl?"),
        ("slide".into(), "mug".into(), vec![r("cup", Left), r("plate", Above), r("bowl", Close)])
    );
    assert_eq!(
        read("i want you to set the jar left of the cup but far from the plate, thank you"),
        ("set".into(), "jar".into(), vec![r("cup", Left), r("plate", Far)])
    );
    assert_eq!(
        read("get the peg behind and to the left of the tray then in front of the lid"),
        ("get".into(), "peg".into(), vec![r("tray", AboveLeft), r("lid", Below)])
    );
}

#[test]
fn unknown_words_are_still_errors() {
    use lingo_host_tools::parse::RulesError;
    for (text, part) in [
        ("put the cube left of the ring, cheers", "cheers"),
        ("put the cube left of the ring but the bowl", "the bowl"),
        ("put the cube left of the ring, thanks a lot", "thanks a lot"),
    ] {
        assert_eq!(
            RulesParser.parse(text),
            Err(RulesError::UnreadRelation { part: part.into() }),
            "{text}"
        );
    }
    assert_eq!(
        RulesParser.parse("i'd love you to put the cube left of the ring"),
        Err(RulesError::NoAction { word: "i'd".into() })
    );
    let o = lingo(&["parse", "kindly put the cube left of the ring"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("\"kindly\""),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn paraphrases_cover_every_predicate() {
    let set = accuracy::read_paraphrases(PARAPHRASES).unwrap();
    for pred in lingo_core::Predicate::ALL {
        assert!(set.iter().any(|p| p.parse.target.iter().any(|r| r.predicate == pred)), "{pred}");
    }
}

#[test]
fn json_output_has_the_ground_field_shape() {
    let o = lingo(&[
        "parse",
        "--json",
        "put the scarlet hexahedron above and to the left of the azure hoop and near a cube",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v,
        serde_json::json!({
            "action": "put",
            "source": "scarlet hexahedron",
            "target": [["azure hoop", "above-left"], ["cube", "close"]]
        })
    );
    let back: Parse = serde_json::from_value(v).unwrap();
    assert_eq!(back.target.len(), 2);
}

#[test]
fn unreadable_instruction_fails_with_one_clear_line() {
    let o = lingo(&["parse", "put the red cube the blorp of the cube"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "error: could not read a relation in \"the blorp of the cube\"\n"
    );
    let o = lingo(&["parse", ""]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr), "error: empty instruction\n");
}

#[test]
fn accuracy_command_prints_the_table() {
    let o = lingo(&[
        "parse",
        "--accuracy",
        "--n",
        "3",
        "--paraphrases",
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/paraphrases.jsonl"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>() == ["composite", "3", "3", "100.00%"]),
        "{out}"
    );
    assert!(out.lines().any(|l| l.starts_with("paraphrases")), "{out}");
}

#[test]
fn parser_trait_is_object_safe() {
    let parsers: Vec<Box<dyn Parser>> = vec![Box::new(RulesParser)];
    assert_eq!(parsers[0].name(), "rules");
    assert!(parsers[0].parse("move to the front of the table").is_ok());
}

#[test]
fn suite_vocabulary_holds_no_parser_keyword() {
    use lingo_parse::lexicon::{
        ARTICLES, CONJUNCTIONS, FILLERS, POLITE, UNSUPPORTED, VERBS, relation_phrases,
    };
    // A label word that is a one-word relation or a refused word would cut the label in
    // two, and so would a verb, article or filler right after an "and" inside a label
    // ("black and blue sneakers" is fine, "hard drive" is fine as no "and" precedes it).
    let one_word: Vec<&str> =
        relation_phrases().iter().filter(|(w, _)| w.len() == 1).map(|(w, _)| w[0]).collect();
    let labels = lingo_suite::vocab::all_labels();
    for label in &labels {
        let words: Vec<String> = label.to_lowercase().split(' ').map(str::to_string).collect();
        for (k, w) in words.iter().enumerate() {
            let w = w.as_str();
            assert!(
                !one_word.contains(&w)
                    && !UNSUPPORTED.contains(&w)
                    && !POLITE.contains(&w)
                    && !CONJUNCTIONS.iter().any(|c| c[0] == w),
                "{label}: {w}"
            );
            if k > 0 && words[k - 1] == "and" {
                assert!(
                    !VERBS.contains(&w) && !ARTICLES.contains(&w) && !FILLERS.contains(&w),
                    "{label}: and {w}"
                );
            }
        }
    }
    assert!(labels.iter().any(|l| l.contains(" and ")));
    for w in lingo_suite::vocab::all_instruction_words() {
        assert!(!one_word.contains(&w) && !UNSUPPORTED.contains(&w), "{w}");
    }
}
