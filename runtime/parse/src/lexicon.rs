//! The word lists of the rules parser: action verbs, articles and the relation phrases with the
//! canonical predicate each one maps to (docs/guides/parsing.md explains every choice).

use std::sync::OnceLock;

use lingo_core::Predicate;

use super::Side;

/// Verbs that may open an instruction; the parser returns the one used as the action.
pub const VERBS: [&str; 25] = [
    "put", "place", "move", "pack", "push", "set", "drop", "bring", "position", "slide", "shift",
    "lay", "stick", "get", "carry", "transfer", "relocate", "leave", "insert", "stack", "go",
    "drive", "navigate", "head", "come",
];

/// Polite openings and wrappers skipped before the verb ("could you put ...", "i'd like you to
/// put ...", "now, put ..."); several may follow one another ("now please could you put").
/// These, the closings below and the fillers are the only words the parser drops unread.
pub const OPENINGS: [&[&str]; 16] = [
    &["please"],
    &["could", "you"],
    &["can", "you"],
    &["would", "you"],
    &["will", "you"],
    &["i'd", "like", "you", "to"],
    &["i", "would", "like", "you", "to"],
    &["i'd", "like", "to"],
    &["i", "would", "like", "to"],
    &["i", "want", "you", "to"],
    &["i", "want", "to"],
    &["i", "want"],
    &["now"],
    &["then"],
    &["and", "then"],
    &[","],
];

/// Polite closings dropped from the end ("..., thanks", "... thank you", "... for me").
pub const CLOSINGS: [&[&str]; 9] = [
    &["and", "thank", "you"],
    &["and", "thanks"],
    &["for", "me"],
    &["please"],
    &["thanks"],
    &["thank", "you"],
    &["now"],
    &["then"],
    &[","],
];

/// Words the parser refuses rather than misread: negation and alternatives change what the
/// relations mean, and "under" and "over" have no canonical predicate on a tabletop.
pub const UNSUPPORTED: [&str; 8] =
    ["not", "never", "don't", "or", "under", "underneath", "beneath", "over"];

/// Verbs (and verb phrases) of a sentence whose subject is the object, read as a placing
/// action: "the cup belongs next to the plate", "the mug should go left of the tray", and, after
/// a purpose opener, "so that it sits behind the box". The parser returns the phrase as the
/// action.
pub const COPULAS: [&[&str]; 32] = [
    &["belongs"],
    &["belong"],
    &["goes"],
    &["go"],
    &["should", "go"],
    &["should", "be"],
    &["should", "sit"],
    &["should", "stand"],
    &["must", "go"],
    &["must", "be"],
    &["needs", "to", "go"],
    &["needs", "to", "be"],
    &["has", "to", "go"],
    &["has", "to", "be"],
    &["is", "to", "be"],
    &["ought", "to", "be"],
    &["will", "go"],
    &["will", "be"],
    &["can", "go"],
    &["sits"],
    &["sit"],
    &["stands"],
    &["stand"],
    &["lies"],
    &["rests"],
    &["stays"],
    &["is"],
    &["are"],
    &["ends", "up"],
    &["end", "up"],
    &["is", "placed"],
    &["gets", "placed"],
];

/// What opens a purpose clause after the object: "put the cup down so that it sits ...".
pub const PURPOSE: [&[&str]; 3] = [&["so", "that"], &["so"], &["such", "that"]];

/// Manner adverbs: read and left out (they say how to move, not where): "put the cup next to
/// the plate carefully". A reference ends before one.
pub const MANNER: [&str; 24] = [
    "quickly",
    "slowly",
    "carefully",
    "gently",
    "softly",
    "neatly",
    "firmly",
    "lightly",
    "safely",
    "precisely",
    "gingerly",
    "calmly",
    "steadily",
    "properly",
    "nicely",
    "tidily",
    "again",
    "smoothly",
    "cautiously",
    "delicately",
    "accurately",
    "promptly",
    "swiftly",
    "quietly",
];

/// Words that approximate a stated distance ("about 10 cm left of"): read and left out.
pub const APPROXIMATELY: [&str; 5] = ["about", "around", "roughly", "approximately", "some"];

/// Ordinal words and their position: "the second bowl from the front".
pub const ORDINALS: [(&str, u8); 12] = [
    ("first", 1),
    ("1st", 1),
    ("second", 2),
    ("2nd", 2),
    ("third", 3),
    ("3rd", 3),
    ("fourth", 4),
    ("4th", 4),
    ("fifth", 5),
    ("5th", 5),
    ("sixth", 6),
    ("6th", 6),
];

/// Words for the object furthest to one side: "the rightmost cup", "the front-most bowl".
pub const EXTREMES: [(&str, Side); 14] = [
    ("leftmost", Side::Left),
    ("left-most", Side::Left),
    ("rightmost", Side::Right),
    ("right-most", Side::Right),
    ("frontmost", Side::Front),
    ("front-most", Side::Front),
    ("foremost", Side::Front),
    ("nearest", Side::Front),
    ("backmost", Side::Back),
    ("back-most", Side::Back),
    ("rearmost", Side::Back),
    ("rear-most", Side::Back),
    ("hindmost", Side::Back),
    ("furthest", Side::Back),
];

/// Side words after "from the" ("the second bowl from the front") or "on the"/"at the" ("the
/// cup on the left").
pub const SIDE_WORDS: [(&str, Side); 7] = [
    ("left", Side::Left),
    ("right", Side::Right),
    ("front", Side::Front),
    ("back", Side::Back),
    ("rear", Side::Back),
    ("far", Side::Back),
    ("near", Side::Front),
];

/// Size words: comparatives and superlatives only ("the larger ring", "the smallest bowl"),
/// with whether they pick the larger one. "big" and "small" stay in names.
pub const SIZES: [(&str, bool); 8] = [
    ("larger", true),
    ("largest", true),
    ("bigger", true),
    ("biggest", true),
    ("smaller", false),
    ("smallest", false),
    ("littler", false),
    ("littlest", false),
];

/// Verbs that may have no object: "move to the front of the table" moves the robot itself.
pub const SELF_MOTION_VERBS: [&str; 6] = ["move", "go", "drive", "navigate", "head", "come"];

/// The source returned when a self-motion verb has no object (docs/reference/lingo-space.md §6's demonstration).
pub const ROBOT: &str = "robot";

/// Articles and determiners dropped from the front of a reference or source phrase.
pub const ARTICLES: [&str; 4] = ["the", "a", "an", "some"];

/// Words that stand for the object already named ("and put it behind the ring").
pub const PRONOUNS: [&str; 2] = ["it", "them"];

/// Words skipped where they open a clause after a separator ("and then behind ...", ", now
/// put it ...", "but also near ...").
pub const FILLERS: [&str; 4] = ["please", "then", "now", "also"];

/// Words that join two relations like "and" does ("left of the cup but far from the plate",
/// "near the cup as well as behind the plate"). None of them occurs inside a name, so a
/// reference always ends before one.
pub const CONJUNCTIONS: [&[&str]; 2] = [&["but"], &["as", "well", "as"]];

/// Politeness words that never belong to a name: a reference ends before them, so that a
/// closing the parser does not drop ("thank you very much") is an error, not part of a name.
pub const POLITE: [&str; 3] = ["please", "thanks", "thank"];

/// Adverbs that may stand right before a relation phrase ("just behind", "right next to",
/// "somewhere near"); they modify the relation, not the object, so they are dropped from the
/// end of the source and skipped after a separator.
pub const ADVERBS: [&str; 12] = [
    "just",
    "back",
    "diagonally",
    "down",
    "right",
    "directly",
    "slightly",
    "somewhere",
    "exactly",
    "immediately",
    "straight",
    "anywhere",
];

/// One relation phrase as tokens, with its predicate.
pub type Phrase = (Vec<&'static str>, Predicate);

/// Every relation phrase, longest first so that the first match at a position is the longest.
pub fn relation_phrases() -> &'static [Phrase] {
    static PHRASES: OnceLock<Vec<Phrase>> = OnceLock::new();
    PHRASES.get_or_init(build)
}

/// Sides "X of": left, right, behind-like and front-like words usable after "to the", "on the",
/// "at the" (and "on the X side of").
fn sides() -> [(&'static str, Predicate); 8] {
    use Predicate::*;
    [
        ("left", Left),
        ("right", Right),
        ("back", Above),
        ("rear", Above),
        ("far", Above),
        ("front", Below),
        ("near", Below),
        ("top", Above),
    ]
}

/// The diagonal words ("upper left", "top-right", "above-left", ...) with their predicate.
fn diagonals() -> Vec<(Vec<&'static str>, Predicate)> {
    use Predicate::*;
    let mut out = Vec::new();
    // "back left" and "front right" name the corners as seen from the viewer (behind = above).
    let vertical: [(&str, bool); 9] = [
        ("back", true),
        ("rear", true),
        ("front", false),
        ("upper", true),
        ("top", true),
        ("above", true),
        ("lower", false),
        ("bottom", false),
        ("below", false),
    ];
    let hyphenated = [
        ("upper-left", AboveLeft),
        ("upper-right", AboveRight),
        ("top-left", AboveLeft),
        ("top-right", AboveRight),
        ("above-left", AboveLeft),
        ("above-right", AboveRight),
        ("lower-left", BelowLeft),
        ("lower-right", BelowRight),
        ("bottom-left", BelowLeft),
        ("bottom-right", BelowRight),
        ("below-left", BelowLeft),
        ("below-right", BelowRight),
        ("back-left", AboveLeft),
        ("back-right", AboveRight),
        ("rear-left", AboveLeft),
        ("rear-right", AboveRight),
        ("front-left", BelowLeft),
        ("front-right", BelowRight),
    ];
    for (v, up) in vertical {
        for (h, left) in [("left", true), ("right", false)] {
            out.push((vec![v, h], diagonal(up, left)));
        }
    }
    for (w, p) in hyphenated {
        out.push((vec![w], p));
    }
    out
}

/// The diagonal predicate for a vertical and a horizontal half.
fn diagonal(up: bool, left: bool) -> Predicate {
    match (up, left) {
        (true, true) => Predicate::AboveLeft,
        (true, false) => Predicate::AboveRight,
        (false, true) => Predicate::BelowLeft,
        (false, false) => Predicate::BelowRight,
    }
}

/// Every relation phrase, longest first (phrases of one length in the order added).
fn build() -> Vec<Phrase> {
    let mut out: Vec<Phrase> = Vec::new();
    side_phrases(&mut out);
    // Vertical words (the image frame: behind is up, in front is down, docs/reference/lingo-space.md §8).
    for (words, p) in VERTICAL_WORDS {
        add(&mut out, words, p);
    }
    diagonal_phrases(&mut out);
    compound_diagonals(&mut out);
    // In: containment and "on" (a top-down tabletop view cannot tell on from in).
    for words in IN_WORDS {
        add(&mut out, words, Predicate::In);
    }
    // Center.
    for prep in ["at", "in", "to", "on", "into"] {
        for mid in ["center", "centre", "middle"] {
            add(&mut out, &[prep, "the", mid, "of"], Predicate::Center);
            add(&mut out, &[prep, "the", "very", mid, "of"], Predicate::Center);
        }
    }
    for words in [&["centered", "on"][..], &["centred", "on"], &["centered", "in"]] {
        add(&mut out, words, Predicate::Center);
    }
    for words in CLOSE_WORDS {
        add(&mut out, words, Predicate::Close);
    }
    for words in FAR_WORDS {
        add(&mut out, words, Predicate::Far);
    }
    for words in BETWEEN_WORDS {
        add(&mut out, words, Predicate::Between);
    }
    out.sort_by_key(|p| std::cmp::Reverse(p.0.len()));
    out
}

/// Adds the phrase `words` for `p`.
fn add(out: &mut Vec<Phrase>, words: &[&'static str], p: Predicate) {
    out.push((words.to_vec(), p));
}

/// The vertical relation words.
const VERTICAL_WORDS: [(&[&str], Predicate); 7] = [
    (&["above"], Predicate::Above),
    (&["behind"], Predicate::Above),
    (&["in", "back", "of"], Predicate::Above),
    (&["beyond"], Predicate::Above),
    (&["below"], Predicate::Below),
    (&["in", "front", "of"], Predicate::Below),
    (&["before"], Predicate::Below),
];

/// The phrases of `In`.
const IN_WORDS: [&[&str]; 11] = [
    &["in"],
    &["into"],
    &["inside"],
    &["inside", "of"],
    &["within"],
    &["on"],
    &["onto"],
    &["on", "to"],
    &["on", "top", "of"],
    &["atop"],
    &["in", "the", "inside", "of"],
];

/// The phrases of `Close`.
const CLOSE_WORDS: [&[&str]; 15] = [
    &["close", "to"],
    &["closer", "to"],
    &["close", "by"],
    &["next", "to"],
    &["right", "next", "to"],
    &["near"],
    &["near", "to"],
    &["nearer", "to"],
    &["nearby"],
    &["beside"],
    &["besides"],
    &["alongside"],
    &["by"],
    &["by", "the", "side", "of"],
    &["adjacent", "to"],
];

/// The phrases of `Far`.
const FAR_WORDS: [&[&str]; 11] = [
    &["far", "from"],
    &["far", "away", "from"],
    &["away", "from"],
    &["far", "off", "from"],
    &["farther", "from"],
    &["further", "from"],
    &["farther", "away", "from"],
    &["further", "away", "from"],
    &["distant", "from"],
    &["a", "long", "way", "from"],
    &["well", "away", "from"],
];

/// The phrases of `Between`, each followed by two references joined by "and". "in the middle
/// of" and "at the center of" are `Center` and become `Between` when two references follow them
/// (the parser's rule).
const BETWEEN_WORDS: [&[&str]; 7] = [
    &["between"],
    &["in", "between"],
    &["halfway", "between"],
    &["half", "way", "between"],
    &["midway", "between"],
    &["right", "between"],
    &["somewhere", "between"],
];

/// Sides: "left of", "to the left of", "on the left of", "at the left side of", ...
fn side_phrases(out: &mut Vec<Phrase>) {
    for (side, p) in sides() {
        // "far of", "near of" and "top of" alone are not English; "front of" is kept only
        // after a preposition because "in front of" is the usual form.
        if matches!(side, "left" | "right") {
            add(out, &[side, "of"], p);
        }
        for prep in ["to", "on", "at", "in", "towards", "toward"] {
            // "on top of" and "in the top of" mean in/on, handled below.
            if side == "top" {
                continue;
            }
            add(out, &[prep, "the", side, "of"], p);
            add(out, &[prep, "the", side, "side", "of"], p);
            let hand: &'static str = match side {
                "left" => "left-hand",
                "right" => "right-hand",
                _ => continue,
            };
            // "left hand side" and "left-hand side" tokenise differently; both are read.
            add(out, &[prep, "the", side, "hand", "side", "of"], p);
            add(out, &[prep, "the", hand, "side", "of"], p);
        }
    }
}

/// Diagonals: "upper left of", "to the upper left of", "at the top-right corner of", ...
fn diagonal_phrases(out: &mut Vec<Phrase>) {
    for (d, p) in diagonals() {
        let mut bare = d.clone();
        bare.push("of");
        add(out, &bare, p);
        for prep in ["to", "on", "at", "in", "towards", "toward"] {
            for tail in [&["of"][..], &["side", "of"], &["corner", "of"]] {
                let mut w = vec![prep, "the"];
                w.extend_from_slice(&d);
                w.extend_from_slice(tail);
                add(out, &w, p);
            }
        }
    }
}

/// Compound diagonals: "above and to the left of", "behind and left of", "in front and to the
/// right of", "to the left of and above", "left and behind", ...
fn compound_diagonals(out: &mut Vec<Phrase>) {
    let vertical: [(&[&'static str], bool); 5] = [
        (&["above"], true),
        (&["behind"], true),
        (&["below"], false),
        (&["in", "front"], false),
        (&["in", "front", "of"], false),
    ];
    let horizontal_of: [(&[&'static str], bool); 4] = [
        (&["to", "the", "left", "of"], true),
        (&["left", "of"], true),
        (&["to", "the", "right", "of"], false),
        (&["right", "of"], false),
    ];
    let horizontal_bare: [(&[&'static str], bool); 8] = [
        (&["left"], true),
        (&["right"], false),
        (&["to", "the", "left", "of"], true),
        (&["to", "the", "left"], true),
        (&["left", "of"], true),
        (&["to", "the", "right", "of"], false),
        (&["to", "the", "right"], false),
        (&["right", "of"], false),
    ];
    let vertical_last: [(&[&'static str], bool); 4] = [
        (&["above"], true),
        (&["behind"], true),
        (&["below"], false),
        (&["in", "front", "of"], false),
    ];
    for (v, up) in vertical {
        for (h, left) in horizontal_of {
            let mut w = v.to_vec();
            w.push("and");
            w.extend_from_slice(h);
            add(out, &w, diagonal(up, left));
        }
    }
    for (h, left) in horizontal_bare {
        for (v, up) in vertical_last {
            let mut w = h.to_vec();
            w.push("and");
            w.extend_from_slice(v);
            add(out, &w, diagonal(up, left));
        }
    }
}

/// The canonical predicate a predicate word or phrase names, read through the same relation
/// phrases as the rules parser: a canonical name ("above-left", "close"), a relation phrase
/// ("to the left of", "behind", "on top of"), or the bare head of one ("front", "top left",
/// "close", "far", "upper_left"), which is tried with the preposition frames the phrase table
/// uses ("X of", "to the X of", "in X of", "X to", "X from"). Case, surrounding whitespace and
/// underscores for hyphens do not matter; anything else is `None`.
pub fn canonical_predicate(text: &str) -> Option<Predicate> {
    let norm = text.trim().to_lowercase().replace('_', "-");
    if let Some(p) = Predicate::from_name(&norm) {
        return Some(p);
    }
    let words: Vec<&str> = norm.split_whitespace().collect();
    if words.is_empty() {
        return None;
    }
    let framed = |before: &[&'static str], after: &[&'static str]| -> Vec<&str> {
        let mut w: Vec<&str> = before.to_vec();
        w.extend_from_slice(&words);
        w.extend_from_slice(after);
        w
    };
    let frames: [(&[&'static str], &[&'static str]); 7] = [
        (&[], &[]),
        (&[], &["of"]),
        (&["to", "the"], &["of"]),
        (&["in"], &["of"]),
        (&["at", "the"], &["of"]),
        (&[], &["to"]),
        (&[], &["from"]),
    ];
    frames.iter().find_map(|(before, after)| {
        let want = framed(before, after);
        relation_phrases().iter().find(|(phrase, _)| *phrase == want).map(|(_, p)| *p)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phrases_are_longest_first_and_unambiguous() {
        let p = relation_phrases();
        assert!(p.windows(2).all(|w| w[0].0.len() >= w[1].0.len()));
        for (i, a) in p.iter().enumerate() {
            for b in &p[i + 1..] {
                assert!(a.0 != b.0 || a.1 == b.1, "{:?} maps to two predicates", a.0);
            }
        }
    }

    #[test]
    fn every_predicate_has_a_phrase() {
        for pred in Predicate::ALL {
            assert!(relation_phrases().iter().any(|(_, p)| *p == pred), "{pred}");
        }
    }

    #[test]
    fn predicate_words_map_to_canonical_predicates() {
        use Predicate::*;
        let cases = [
            ("left", Left),
            ("LEFT", Left),
            ("above-left", AboveLeft),
            ("above_left", AboveLeft),
            ("to the left of", Left),
            ("left of", Left),
            ("behind", Above),
            ("front", Below),
            ("in front of", Below),
            ("upper left", AboveLeft),
            ("top-right", AboveRight),
            ("lower left corner", BelowLeft),
            ("on top of", In),
            ("inside", In),
            ("into", In),
            ("middle", Center),
            ("next to", Close),
            ("near", Close),
            ("close", Close),
            ("far", Far),
            ("away from", Far),
            ("far from", Far),
        ];
        for (text, want) in cases {
            assert_eq!(canonical_predicate(text), Some(want), "{text}");
        }
        for text in ["", "  ", "under", "left right", "of", "the", "blorp"] {
            assert_eq!(canonical_predicate(text), None, "{text}");
        }
        for p in Predicate::ALL {
            assert_eq!(canonical_predicate(p.name()), Some(p));
        }
    }
}
