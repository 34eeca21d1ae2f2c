//! Detector class names against the everyday names for them (issue 36 item 3): does a phrase
//! that names a class the way its dataset does match the class name as the detector prints it,
//! and does the name of a near-miss class (another class of the detector with the same head
//! word: "coffee table" for "dining_table") stay unmatched? Pairs from lingo-encoders'
//! `detectors` list (models/detector-classes.tsv), judged as the pipeline judges a phrase
//! against a label: the label normalised (`pipeline::normalise_label`), then [`Score`] at the
//! pipeline's threshold, contradictions refused.
//!
//! - **Synonym pairs**: an LVIS class and each of its dataset synonyms ("frying_pan" and
//!   "frypan", "skillet"); a COCO, Objects365 or Open Images class and the synonyms of the LVIS
//!   classes with the same name ("baseball glove" and LVIS baseball_glove's "baseball mitt"); an Objects365 class
//!   of alternatives and each alternative ("Barrel/bucket" and "bucket"). Phrases are written as
//!   people write them: underscores as spaces, qualifiers dropped (`lexicon::label_words`).
//! - **Near-miss pairs**: each class of two or more words and the first other such class of the
//!   same detector whose name ends in the same word but is another name, a sibling
//!   ("dining_table" and "coffee table"; not "table" for it, which is more general and names it).

use lingo_encoders::detectors::{Class, classes};
use lingo_encoders::lexicon::label_words;
use lingo_runtime::pipeline::{DEFAULT_MIN_SIMILARITY, Score, normalise_label};

use super::TextEncoder;

/// One pair: the detector, the class name as printed, the phrase, whether it names the class.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectorPair {
    /// The detector whose class is the label.
    pub detector: &'static str,
    /// The class name as the detector prints it.
    pub label: &'static str,
    /// The phrase.
    pub phrase: String,
    /// True when the phrase names the class; false for a near miss.
    pub synonym: bool,
}

/// The pairs (module docs), in the list's order.
pub fn detector_pairs() -> anyhow::Result<Vec<DetectorPair>> {
    let list = classes().map_err(anyhow::Error::msg)?;
    let lvis: Vec<&Class> = list.iter().filter(|c| c.detector == "lvis").collect();
    let names = |c: &Class| -> Vec<String> {
        std::iter::once(c.name).chain(c.others.iter().copied()).map(label_words).collect()
    };
    let mut out = Vec::new();
    for c in &list {
        let own = label_words(c.name);
        let mut phrases: Vec<String> = if c.detector == "lvis" {
            names(c)
        } else if c.others.is_empty() {
            lvis.iter().filter(|l| names(l).contains(&own)).flat_map(|l| names(l)).collect()
        } else {
            c.others.iter().map(|o| label_words(o)).collect()
        };
        phrases.retain(|p| !p.is_empty() && *p != own);
        phrases.dedup();
        for phrase in phrases {
            out.push(DetectorPair { detector: c.detector, label: c.name, phrase, synonym: true });
        }
        let head = own.rsplit(' ').next().unwrap_or_default();
        if let Some(other) = list.iter().find(|o| {
            let theirs = label_words(o.name);
            o.detector == c.detector
                && theirs != own
                && own.contains(' ')
                && theirs.contains(' ')
                && theirs.rsplit(' ').next() == Some(head)
                && !names(o).contains(&own)
                && !names(c).contains(&theirs)
        }) {
            let phrase = label_words(other.name);
            out.push(DetectorPair { detector: c.detector, label: c.name, phrase, synonym: false });
        }
    }
    Ok(out)
}

/// Accept rates per detector and in all: (detector or "all", synonyms accepted / pairs,
/// near misses accepted / pairs).
pub type DetectorRates = Vec<(&'static str, (usize, usize), (usize, usize))>;

/// Judges every pair under `encoder` as the pipeline does; the rates and the pairs judged
/// wrongly.
pub fn measure(
    encoder: &dyn TextEncoder,
) -> anyhow::Result<(DetectorRates, Vec<(DetectorPair, Score)>)> {
    let pairs = detector_pairs()?;
    let mut judged = Vec::with_capacity(pairs.len());
    for p in pairs {
        let label = normalise_label(p.label);
        let (v, q) = (encoder.encode(&label)?, encoder.encode(&p.phrase)?);
        let score = Score::of(&q, &p.phrase, &v, &label);
        judged.push((p, score));
    }
    let mut rates: DetectorRates = Vec::new();
    for d in ["all", "lvis", "coco", "objects365", "open-images"] {
        let rows: Vec<&(DetectorPair, Score)> =
            judged.iter().filter(|(p, _)| d == "all" || p.detector == d).collect();
        let count = |synonym: bool| {
            let of: Vec<_> = rows.iter().filter(|(p, _)| p.synonym == synonym).collect();
            (of.iter().filter(|(_, s)| s.accepted(DEFAULT_MIN_SIMILARITY)).count(), of.len())
        };
        rates.push((d, count(true), count(false)));
    }
    let wrong = judged
        .into_iter()
        .filter(|(p, s)| s.accepted(DEFAULT_MIN_SIMILARITY) != p.synonym)
        .collect();
    Ok((rates, wrong))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pairs_hold_the_issue_examples_and_near_misses() {
        let pairs = detector_pairs().unwrap();
        let has = |label: &str, phrase: &str, synonym: bool| {
            pairs.iter().any(|p| p.label == label && p.phrase == phrase && p.synonym == synonym)
        };
        assert!(has("frying_pan", "frypan", true));
        assert!(has("baseball_glove", "baseball mitt", true));
        assert!(has("baseball glove", "baseball mitt", true), "COCO's class against LVIS's names");
        assert!(has("Barrel/bucket", "bucket", true));
        assert!(pairs.iter().any(|p| p.label == "dining_table" && !p.synonym));
        assert!(pairs.iter().filter(|p| p.synonym).count() >= 500);
        assert!(pairs.iter().filter(|p| !p.synonym).count() >= 200);
    }

    #[test]
    fn the_shipped_matcher_takes_the_detectors_names_and_refuses_near_misses() {
        let enc = lingo_encoders::StaticEncoder::embedded_v2().unwrap();
        let (rates, _) = measure(&enc).unwrap();
        let (_, (syn, n_syn), (miss, n_miss)) = rates[0];
        assert!(syn as f64 >= 0.95 * n_syn as f64, "{syn} of {n_syn} synonym pairs");
        assert!(miss as f64 <= 0.05 * n_miss as f64, "{miss} of {n_miss} near misses");
    }
}
