//! The lexicon's detector rule (module docs of [`super`], "Detector classes"): the class names
//! that the common object detectors print (COCO, LVIS, Objects365, Open Images;
//! lingo-encoders' `detectors`: models/detector-classes.tsv, made by scripts/detector-classes.py
//! from the datasets' published category lists) name the everyday names those datasets give them, so that a scene labelled
//! by a detector ("frying_pan", "Hair drier", "Dining Table") matches what people say
//! ("frypan", "hairdryer", "table").
//!
//! Each class becomes a group of keys that are synonyms (depth 0), spelt by lingo-encoders'
//! `lexicon::label_words` (the pipeline's normalisation of a label):
//! - an LVIS class: its name, its synonyms and the words of its WordNet 3.0 synset
//!   ({frying_pan, frypan, skillet}; hair_dryer with {blow dryer, blow drier, hair dryer, hair
//!   drier, hand blower});
//! - a COCO, Objects365 or Open Images class: the LVIS groups whose keys hold its name
//!   ("dining table"), else the words of its name's only WordNet noun sense, else nothing;
//! - an Objects365 class of alternatives ("Barrel/bucket", spelt "barrel bucket") names each
//!   alternative and what it names, and the alternatives do not name each other;
//! - a two-word key of a group also joins it written as one word ("hairdryer", "fryingpan"),
//!   the closed compound people write.
//!
//! A key the earlier rules made keeps its senses: it takes the group's synonyms only when the
//! class names it outright (its name or a dataset synonym) and it has no synonym of its own
//! ("frypan" and "skillet" for "frying pan"), so "ring", whose synonyms are the shape's, does
//! not name "band" through LVIS's jewellery ring, nor "cup" "trophy cup". A new key takes the
//! group's synonyms and also names what the group's known keys name, at their depths ("hair
//! drier", new, names "dryer" one step up through the known "hair dryer").

use std::collections::{BTreeMap, BTreeSet, HashSet};

use lingo_encoders::detectors::classes;
use lingo_encoders::lexicon::{label_words, well_formed};

use super::offer;
use crate::wordnet::WordNet;

/// The groups of synonym keys and the classes of alternatives, made from the list and
/// WordNet; owned, so that the lexicon's names can borrow them.
#[derive(Debug, Default)]
pub(super) struct Groups {
    /// Each group's keys, every one well formed, and those its class names outright (its name
    /// and the dataset's synonyms, not its synset's other words).
    synonyms: Vec<(BTreeSet<String>, BTreeSet<String>)>,
    /// An alternatives class's key and its alternatives' keys.
    alternatives: Vec<(String, Vec<String>)>,
}

/// The closed compound of a two-word key of letters ("hair dryer": "hairdryer").
fn closed(key: &str) -> Option<String> {
    let (a, b) = key.split_once(' ')?;
    let letters = |w: &str| !w.is_empty() && w.bytes().all(|c| c.is_ascii_lowercase());
    (letters(a) && letters(b)).then(|| format!("{a}{b}"))
}

/// The list's groups (module docs).
pub(super) fn groups(wn: &WordNet) -> Groups {
    let classes =
        classes().expect("models/detector-classes.tsv is well formed (a unit test reads it)");
    let mut g = Groups::default();
    let synset_words = |s: usize| wn.synsets[s].words.iter().map(|w| label_words(w));
    for c in classes.iter().filter(|c| c.detector == "lvis") {
        let mut named: BTreeSet<String> = BTreeSet::new();
        named.insert(label_words(c.name));
        named.extend(c.others.iter().map(|o| label_words(o)));
        let mut keys = named.clone();
        if let Some(s) = c.synset.and_then(|s| wn.sense(s).ok()) {
            keys.extend(synset_words(s));
        }
        g.synonyms.push((keys, named));
    }
    for c in classes.iter().filter(|c| c.detector != "lvis") {
        let key = label_words(c.name);
        if !c.others.is_empty() {
            let alts: Vec<String> = c.others.iter().map(|o| label_words(o)).collect();
            g.alternatives.push((key, alts));
            continue;
        }
        if !g.synonyms.iter().any(|(keys, _)| keys.contains(&key))
            && let [s] = wn.noun_senses(&key)
        {
            let mut keys: BTreeSet<String> = synset_words(*s).collect();
            keys.insert(key.clone());
            g.synonyms.push((keys, BTreeSet::from([key])));
        }
    }
    for (keys, _) in &mut g.synonyms {
        let compounds: Vec<String> = keys.iter().filter_map(|k| closed(k)).collect();
        keys.extend(compounds);
        keys.retain(|k| well_formed(k));
    }
    g.synonyms.retain(|(keys, _)| keys.len() > 1);
    g.alternatives.retain(|(k, alts)| well_formed(k) && alts.iter().all(|a| well_formed(a)));
    g
}

/// Adds the groups' names (module docs) to `names`, whose keys so far are the known ones.
pub(super) fn name_classes<'w>(
    g: &'w Groups,
    names: &mut BTreeMap<&'w str, BTreeMap<&'w str, u8>>,
) {
    let known: HashSet<&str> = names.keys().copied().collect();
    // What known keys name, as each group member inherits it.
    let inherited = |keys: &mut dyn Iterator<Item = &'w str>,
                     names: &BTreeMap<&'w str, BTreeMap<&'w str, u8>>| {
        let mut out: BTreeMap<&'w str, u8> = BTreeMap::new();
        for k in keys.filter(|k| known.contains(k)) {
            out.entry(k).or_insert(0);
            for (&n, &d) in names.get(k).into_iter().flatten() {
                let e = out.entry(n).or_insert(d);
                *e = (*e).min(d);
            }
        }
        out
    };
    let mut lent: Vec<(&'w str, &'w str, u8)> = Vec::new();
    for (keys, named) in &g.synonyms {
        let from_known = inherited(&mut keys.iter().map(String::as_str), names);
        for m in keys.iter().map(String::as_str) {
            let synonyms = keys.iter().map(String::as_str).filter(|o| *o != m).map(|o| (m, o, 0));
            if !known.contains(m) {
                lent.extend(synonyms);
                lent.extend(from_known.iter().filter(|(n, _)| **n != m).map(|(&n, &d)| (m, n, d)));
            } else if named.contains(m) && !names.get(m).into_iter().flatten().any(|(_, &d)| d == 0)
            {
                // A known key that the class names outright and that has no synonym of its
                // own takes the group's ("frypan" and "skillet" for "frying pan"); one with
                // synonyms keeps its senses, and so does a word that is only in the class's
                // synset ("cup" of {loving cup, trophy cup, cup}, LVIS's trophy_cup).
                lent.extend(synonyms);
            }
        }
    }
    for (key, alts) in &g.alternatives {
        if known.contains(key.as_str()) {
            continue;
        }
        let from_known = inherited(&mut alts.iter().map(String::as_str), names);
        for a in alts {
            lent.push((key.as_str(), a.as_str(), 0));
        }
        lent.extend(
            from_known
                .iter()
                .filter(|(n, _)| **n != key.as_str())
                .map(|(&n, &d)| (key.as_str(), n, d)),
        );
    }
    for (w, n, d) in lent {
        offer(names, w, n, d);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_compounds_are_two_words_of_letters() {
        assert_eq!(closed("hair dryer").as_deref(), Some("hairdryer"));
        assert_eq!(closed("hot air balloon"), None);
        assert_eq!(closed("t-shirt"), None);
        assert_eq!(closed("cup"), None);
    }

    #[test]
    fn the_committed_lexicon_links_detector_classes_to_everyday_names() {
        let lex = lingo_encoders::Lexicon::embedded();
        for (phrase, label) in [
            ("frypan", "frying pan"),
            ("skillet", "frying pan"),
            ("hairdryer", "hair drier"),
            ("hair dryer", "hair drier"),
            ("table", "dining table"),
            ("mitt", "baseball glove"),
            ("bucket", "barrel bucket"),
        ] {
            assert!(lex.cover(phrase, label).is_some(), "{phrase:?} should cover {label:?}");
        }
        // A word of the domain keeps its own senses ("cup" is only in the synset of LVIS's
        // trophy_cup).
        assert_eq!(lex.names("cup", "trophy cup"), None);
        assert!(lex.cover("barrel", "bucket").is_none());
    }
}
