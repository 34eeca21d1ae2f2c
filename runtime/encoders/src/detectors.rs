//! The class names that the common object detectors print, with the everyday names their
//! datasets give them: models/detector-classes.tsv (compiled in; made by
//! scripts/detector-classes.py from the category lists COCO, LVIS v1, Objects365 and Open Images
//! V7 publish, its header names the files). The lexicon's builder makes them synonyms of those
//! names (lingo-wordtools' `lexicon::detectors`); the benchmark's detector variant labels
//! scenes with them (lingo-suite's `robust`).
//!
//! # File format
//! UTF-8 text; lines starting with `#` are comments. Every other line has four tab-separated
//! fields: the detector (`lvis`, `coco`, `objects365`, `open-images`), the class name exactly as
//! the detector prints it, its WordNet 3.0 synset (`frying_pan.n.01`; LVIS only, `-` for the
//! others) and its other names, comma-separated and possibly none (LVIS's synonyms,
//! Objects365's alternatives of a class such as "Barrel/bucket").

/// The class list, compiled in (its header says how it was made).
const CLASSES: &str = include_str!("../../../models/detector-classes.tsv");

/// The detectors of the list, in its order.
pub const DETECTORS: [&str; 4] = ["lvis", "coco", "objects365", "open-images"];

/// One class of a detector, as the list gives it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Class {
    /// One of [`DETECTORS`].
    pub detector: &'static str,
    /// The class name exactly as the detector prints it.
    pub name: &'static str,
    /// Its WordNet 3.0 synset (LVIS only).
    pub synset: Option<&'static str>,
    /// Its other names: LVIS's synonyms, Objects365's alternatives.
    pub others: Vec<&'static str>,
}

/// The compiled-in class list, read strictly (a malformed line is an error naming it).
pub fn classes() -> Result<Vec<Class>, String> {
    let mut out = Vec::new();
    for (i, line) in CLASSES.lines().enumerate() {
        if line.starts_with('#') {
            continue;
        }
        let bad =
            |why: &str| format!("models/detector-classes.tsv line {}: {why}: {line:?}", i + 1);
        let [detector, name, synset, others] = line.split('\t').collect::<Vec<_>>()[..] else {
            return Err(bad("not four tab-separated fields"));
        };
        let detector =
            DETECTORS.iter().copied().find(|d| *d == detector).ok_or_else(|| bad("detector"))?;
        if name.trim().is_empty() || name.trim() != name {
            return Err(bad("class name"));
        }
        let synset = match (detector, synset) {
            ("lvis", s) if s != "-" && s.contains(".n.") => Some(s),
            (d, "-") if d != "lvis" => None,
            _ => return Err(bad("synset")),
        };
        let others: Vec<&str> =
            if others.is_empty() { Vec::new() } else { others.split(',').collect() };
        if others.iter().any(|o| o.trim().is_empty()) {
            return Err(bad("an empty other name"));
        }
        out.push(Class { detector, name, synset, others });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_class_list_parses_with_every_detector_and_its_count() {
        let classes = classes().unwrap();
        let count = |d: &str| classes.iter().filter(|c| c.detector == d).count();
        assert_eq!(
            (count("lvis"), count("coco"), count("objects365"), count("open-images")),
            (1203, 80, 365, 601)
        );
        let pan = classes.iter().find(|c| c.name == "frying_pan").unwrap();
        assert_eq!(
            (pan.synset, &pan.others[..]),
            (Some("frying_pan.n.01"), &["frypan", "skillet"][..])
        );
        assert!(classes.iter().any(|c| c.detector == "coco" && c.name == "hair drier"));
        let barrel = classes.iter().find(|c| c.name == "Barrel/bucket").unwrap();
        assert_eq!(barrel.others, ["Barrel", "bucket"]);
    }
}
