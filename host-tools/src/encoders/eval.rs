//! Encoder quality and speed: nearest-label retrieval under the benchmark's synonym swaps,
//! cosine tables, and encode latency. `lingo encoders eval` prints these; the retrieval test and
//! `lingo encoders distill` use the same functions.
//!
//! Retrieval: every label of a pool is encoded; every query is a label with its colour and/or
//! shape swapped for a synonym ("scarlet hexahedron" for "red cube"; queries equal to their
//! label are left out). Synonyms are the benchmark suite's (crate::bench::vocab) except in
//! `paper-all`, which uses the original LINGO-Space generator's lists (super::vocab). A query is correct when its own label is the nearest by cosine (ties go
//! to the earlier label, so a tie never counts in the encoder's favour unless the own label comes
//! first). Pools:
//! - `shapes`: the 44 "{colour} {shape}" labels (11 colours x 4 shapes);
//! - `all`: those plus the 56 google object names (100 labels; same queries);
//! - `words`: the 15 bare colours and shapes, queried by each single-word or two-word synonym;
//! - `paper-all`: the `all` labels, queried with the paper's synonym lists.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use super::vocab::paper_synonyms;
use lingo_runtime::pipeline::Score;

use super::{TextEncoder, cosine};
use crate::bench::vocab::{GOOGLE_SEEN, SHAPES, SYNONYMS, all_colors, synonyms};

/// The label pools retrieval is measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pool {
    /// "{colour} {shape}" labels.
    Shapes,
    /// Coloured shapes and google object names.
    All,
    /// Bare colour and shape words.
    Words,
    /// The `All` labels with the paper's synonym lists.
    PaperAll,
}

impl Pool {
    /// All pools, in report order.
    pub const ALL: [Pool; 4] = [Pool::All, Pool::Shapes, Pool::Words, Pool::PaperAll];

    /// The pool's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Shapes => "shapes",
            Self::All => "all",
            Self::Words => "words",
            Self::PaperAll => "paper-all",
        }
    }
}

/// Labels and the synonym queries whose answer is a label's index.
#[derive(Debug, Clone)]
pub struct RetrievalSet {
    /// The pool.
    pub pool: Pool,
    /// Candidate labels.
    pub labels: Vec<String>,
    /// (query, index of its label).
    pub queries: Vec<(String, usize)>,
}

/// Builds the labels and queries of a pool.
pub fn retrieval_set(pool: Pool) -> RetrievalSet {
    let mut labels = Vec::new();
    let mut queries = Vec::new();
    match pool {
        Pool::Shapes | Pool::All | Pool::PaperAll => {
            let synonyms: fn(&str) -> &'static [&'static str] =
                if pool == Pool::PaperAll { paper_synonyms } else { synonyms };
            for color in all_colors() {
                for shape in SHAPES {
                    let index = labels.len();
                    labels.push(format!("{color} {shape}"));
                    let colors = std::iter::once(color).chain(synonyms(color).iter().copied());
                    for c in colors {
                        let shapes = std::iter::once(shape).chain(synonyms(shape).iter().copied());
                        for s in shapes {
                            if c != color || s != shape {
                                queries.push((format!("{c} {s}"), index));
                            }
                        }
                    }
                }
            }
            if pool != Pool::Shapes {
                labels.extend(GOOGLE_SEEN.iter().map(|s| (*s).to_owned()));
            }
        }
        Pool::Words => {
            labels.extend(all_colors().into_iter().chain(SHAPES).map(str::to_owned));
            for (word, syns) in SYNONYMS {
                let index =
                    labels.iter().position(|l| l == word).expect("every synonym's word is a label");
                queries.extend(syns.iter().map(|s| ((*s).to_owned(), index)));
            }
        }
    }
    RetrievalSet { pool, labels, queries }
}

/// The outcome of one retrieval run.
#[derive(Debug, Clone, PartialEq)]
pub struct Retrieval {
    /// The pool measured.
    pub pool: Pool,
    /// Queries whose nearest label was their own.
    pub correct: usize,
    /// Queries.
    pub total: usize,
    /// (query, label expected, label found) for every miss.
    pub misses: Vec<(String, String, String)>,
}

impl Retrieval {
    /// correct / total.
    pub fn accuracy(&self) -> f64 {
        self.correct as f64 / self.total.max(1) as f64
    }
}

/// Measures nearest-label retrieval of `set` with `encoder`: by cosine alone, or (`lexicon`)
/// ranked as the pipeline ranks labels ([`Score::rank`]: a lexicon cover first).
pub fn retrieval(
    encoder: &dyn TextEncoder,
    set: &RetrievalSet,
    lexicon: bool,
) -> anyhow::Result<Retrieval> {
    let labels: Vec<&str> = set.labels.iter().map(String::as_str).collect();
    let queries: Vec<&str> = set.queries.iter().map(|(q, _)| q.as_str()).collect();
    let label_vecs = encoder.encode_batch(&labels)?;
    let query_vecs = encoder.encode_batch(&queries)?;
    let mut correct = 0;
    let mut misses = Vec::new();
    for ((query, want), qv) in set.queries.iter().zip(&query_vecs) {
        let mut best: Option<(usize, Score)> = None;
        for (i, lv) in label_vecs.iter().enumerate() {
            let mut s = Score::of(qv, query, lv, &set.labels[i]);
            if !lexicon {
                s.cover = None;
            }
            if best.as_ref().is_none_or(|b| s.rank(&b.1) == std::cmp::Ordering::Greater) {
                best = Some((i, s));
            }
        }
        let best = best.map_or(0, |b| b.0);
        if best == *want {
            correct += 1;
        } else {
            misses.push((query.clone(), set.labels[*want].clone(), set.labels[best].clone()));
        }
    }
    Ok(Retrieval { pool: set.pool, correct, total: set.queries.len(), misses })
}

/// Pairs whose cosines the report tabulates: synonym swaps, near misses and unrelated words.
pub const COSINE_PAIRS: [(&str, &str); 14] = [
    ("red", "scarlet"),
    ("cube", "hexahedron"),
    ("bowl", "receptacle"),
    ("gray", "grey"),
    ("red cube", "scarlet hexahedron"),
    ("blue bowl", "azure vessel"),
    ("white ring", "colourless hoop"),
    ("red cube", "blue cube"),
    ("red cube", "red bowl"),
    ("red cube", "scarlet bowl"),
    ("cup", "mug"),
    ("cup", "weather"),
    ("left of", "to the left"),
    ("close to", "far away from"),
];

/// The cosine of each pair under `encoder`.
pub fn cosine_table(encoder: &dyn TextEncoder, pairs: &[(&str, &str)]) -> anyhow::Result<Vec<f32>> {
    pairs.iter().map(|(a, b)| Ok(cosine(&encoder.encode(a)?, &encoder.encode(b)?))).collect()
}

/// Encode latency: per phrase one at a time, and per phrase within `encode_batch`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latency {
    /// Mean time of one `encode` call.
    pub single: Duration,
    /// Mean time per phrase of an `encode_batch` call over all phrases.
    pub batched: Duration,
    /// Phrases timed per round.
    pub phrases: usize,
    /// Rounds run (each round encodes every phrase once singly and once batched).
    pub rounds: usize,
}

/// Times `encoder` on `phrases`, repeating rounds until `budget` has passed (at least one).
pub fn latency(
    encoder: &dyn TextEncoder,
    phrases: &[&str],
    budget: Duration,
) -> anyhow::Result<Latency> {
    anyhow::ensure!(!phrases.is_empty(), "no phrases to time");
    // One untimed round warms caches and any lazily built state.
    encoder.encode_batch(phrases)?;
    let (mut single, mut batched, mut rounds) = (Duration::ZERO, Duration::ZERO, 0usize);
    let start = Instant::now();
    while rounds == 0 || start.elapsed() < budget {
        let t = Instant::now();
        for p in phrases {
            std::hint::black_box(encoder.encode(p)?);
        }
        single += t.elapsed();
        let t = Instant::now();
        std::hint::black_box(encoder.encode_batch(phrases)?);
        batched += t.elapsed();
        rounds += 1;
    }
    let n = (phrases.len() * rounds) as u32;
    Ok(Latency { single: single / n, batched: batched / n, phrases: phrases.len(), rounds })
}

/// One encoder's figures for the report.
#[derive(Debug, Clone)]
pub struct EncoderReport {
    /// The encoder's id.
    pub id: String,
    /// Its dimension.
    pub dim: usize,
    /// Retrieval per pool, in `Pool::ALL` order.
    pub retrieval: Vec<Retrieval>,
    /// Cosines of `COSINE_PAIRS`.
    pub cosines: Vec<f32>,
    /// Encode latency, when timed.
    pub latency: Option<Latency>,
    /// Label matching on the held-out pairs.
    pub matching: super::matching::Matching,
    /// With the lexicon (as the pipeline matches): detector class names against their
    /// datasets' everyday names and against near-miss classes.
    pub detectors: Option<super::detector_pairs::DetectorRates>,
    /// The detector pairs judged wrongly, with their cosine (`--misses`).
    pub detector_misses: Vec<(super::detector_pairs::DetectorPair, f32)>,
}

/// Measures retrieval on every pool, the cosine table and (with a budget) latency; with
/// `lexicon`, retrieval and matching as the pipeline matches (the row is named "ID + lexicon").
pub fn report(
    encoder: &dyn TextEncoder,
    latency_budget: Option<Duration>,
    lexicon: bool,
) -> anyhow::Result<EncoderReport> {
    let retrieval = Pool::ALL
        .iter()
        .map(|&p| retrieval(encoder, &retrieval_set(p), lexicon))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let cosines = cosine_table(encoder, &COSINE_PAIRS)?;
    let latency = match latency_budget {
        Some(budget) => {
            let set = retrieval_set(Pool::All);
            let phrases: Vec<&str> = set
                .queries
                .iter()
                .map(|(q, _)| q.as_str())
                .chain(set.labels.iter().map(String::as_str))
                .collect();
            Some(latency(encoder, &phrases, budget)?)
        }
        None => None,
    };
    let matching = super::matching::matching(
        encoder,
        lingo_runtime::pipeline::DEFAULT_MIN_SIMILARITY,
        lexicon,
    )?;
    let (detectors, detector_misses) = if lexicon {
        let (rates, wrong) = super::detector_pairs::measure(encoder)?;
        (Some(rates), wrong.into_iter().map(|(p, s)| (p, s.cosine)).collect())
    } else {
        (None, Vec::new())
    };
    Ok(EncoderReport {
        detectors,
        detector_misses,
        id: if lexicon { format!("{} + lexicon", encoder.id()) } else { encoder.id().to_owned() },
        dim: encoder.dim(),
        retrieval,
        cosines,
        latency,
        matching,
    })
}

/// Formats reports as Markdown tables (retrieval, cosines, latency), with each encoder's
/// retrieval also relative to `reference` (an index into `reports`, normally `minilm`).
pub fn format_reports(reports: &[EncoderReport], reference: Option<usize>) -> String {
    let mut out = String::new();
    write_retrieval(&mut out, reports, reference);
    write_matching(&mut out, reports);
    write_detectors(&mut out, reports);
    write_cosines(&mut out, reports);
    write_latency(&mut out, reports);
    out
}

/// The retrieval table: each pool's accuracy, and the whole set's relative to `reference`.
fn write_retrieval(out: &mut String, reports: &[EncoderReport], reference: Option<usize>) {
    let _ = writeln!(out, "Nearest-label retrieval under synonym swaps (correct / queries)\n");
    let mut header = String::from("| encoder | dim |");
    let mut rule = String::from("|---|---|");
    for p in Pool::ALL {
        let _ = write!(header, " {} |", p.name());
        rule.push_str("---|");
    }
    if reference.is_some() {
        header.push_str(" all, vs reference |");
        rule.push_str("---|");
    }
    let _ = writeln!(out, "{header}\n{rule}");
    for r in reports {
        let _ = write!(out, "| {} | {} |", r.id, r.dim);
        for x in &r.retrieval {
            let _ = write!(out, " {:.1}% ({}/{}) |", 100.0 * x.accuracy(), x.correct, x.total);
        }
        if let Some(i) = reference {
            let base = reports[i].retrieval[0].accuracy();
            let _ = write!(out, " {:.1}% |", 100.0 * r.retrieval[0].accuracy() / base.max(1e-9));
        }
        out.push('\n');
    }
}

/// The label-matching table: the threshold chosen on validation, and the rates it gives.
fn write_matching(out: &mut String, reports: &[EncoderReport]) {
    if let Some(m) = reports.first().map(|r| &r.matching) {
        let _ = writeln!(
            out,
            "\nLabel matching on held-out pairs (accepted synonym pairs / accepted distractor pairs; \
             validation {} + {}, test {} + {}; threshold chosen on validation with at most {:.0}% of \
             its distractors)\n",
            m.counts[0],
            m.counts[1],
            m.counts[2],
            m.counts[3],
            100.0 * super::matching::MAX_DISTRACTOR_SHARE
        );
        let _ = writeln!(
            out,
            "| encoder | chosen threshold | validation | test | test at the pipeline's {} |\n|---|---|---|---|---|",
            m.default
        );
    }
    for r in reports {
        let m = &r.matching;
        let pct = |x: super::matching::Rates| {
            format!("{:.1}% / {:.1}%", 100.0 * x.synonyms, 100.0 * x.distractors)
        };
        let _ = writeln!(
            out,
            "| {} | {:.3} | {} | {} | {} |",
            r.id,
            m.chosen,
            pct(m.validation),
            pct(m.test),
            pct(m.test_at_default)
        );
    }
}

/// The detector table (reports measured with the lexicon only): per detector, the synonym
/// pairs and the near-miss pairs accepted as the pipeline accepts a phrase for a label.
fn write_detectors(out: &mut String, reports: &[EncoderReport]) {
    let rows: Vec<_> =
        reports.iter().filter_map(|r| Some((&r.id, r.detectors.as_ref()?))).collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "\nDetector class names (models/detector-classes.tsv) as the pipeline matches them: \
         accepted synonym pairs / accepted near misses (another class with the same head word)\n"
    );
    let _ = writeln!(
        out,
        "| encoder | all | lvis | coco | objects365 | open-images |\n|---|---|---|---|---|---|"
    );
    for (id, rates) in rows {
        let _ = write!(out, "| {id} |");
        for (_, (s, ns), (m, nm)) in rates {
            let pct = |a: usize, n: usize| 100.0 * a as f64 / n.max(1) as f64;
            let _ = write!(out, " {:.1}% of {ns} / {:.1}% of {nm} |", pct(*s, *ns), pct(*m, *nm));
        }
        let _ = writeln!(out);
    }
}

/// The cosine table: each pair's similarity under each encoder.
fn write_cosines(out: &mut String, reports: &[EncoderReport]) {
    let _ = writeln!(out, "\nCosine similarity\n");
    let _ = write!(out, "| a | b |");
    for r in reports {
        let _ = write!(out, " {} |", r.id);
    }
    let _ = writeln!(out, "\n|---|---|{}", "---|".repeat(reports.len()));
    for (k, (a, b)) in COSINE_PAIRS.iter().enumerate() {
        let _ = write!(out, "| {a} | {b} |");
        for r in reports {
            let _ = write!(out, " {:.3} |", r.cosines[k]);
        }
        out.push('\n');
    }
}

/// The latency table, when any report measured it.
fn write_latency(out: &mut String, reports: &[EncoderReport]) {
    if reports.iter().any(|r| r.latency.is_some()) {
        let _ = writeln!(out, "\nEncode latency per phrase (mean over the retrieval phrases)\n");
        let _ = writeln!(
            out,
            "| encoder | encode, one phrase | encode_batch, per phrase | phrases x rounds |\n|---|---|---|---|"
        );
        for r in reports {
            if let Some(l) = r.latency {
                let _ = writeln!(
                    out,
                    "| {} | {:.1} us | {:.1} us | {} x {} |",
                    r.id,
                    l.single.as_secs_f64() * 1e6,
                    l.batched.as_secs_f64() * 1e6,
                    l.phrases,
                    l.rounds
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encoders::HashEncoder;

    #[test]
    fn sets_have_the_expected_sizes() {
        let shapes = retrieval_set(Pool::Shapes);
        assert_eq!(shapes.labels.len(), 44);
        // Per label: (1 + colour synonyms) x (1 + shape synonyms) - 1 queries.
        let expected: usize = all_colors()
            .into_iter()
            .flat_map(|c| {
                SHAPES.map(move |s| (1 + synonyms(c).len()) * (1 + synonyms(s).len()) - 1)
            })
            .sum();
        assert_eq!(shapes.queries.len(), expected);
        assert!(
            shapes
                .queries
                .iter()
                .any(|(q, i)| q == "scarlet hexahedron" && shapes.labels[*i] == "red cube")
        );
        assert_eq!(retrieval_set(Pool::All).labels.len(), 100);
        let words = retrieval_set(Pool::Words);
        assert_eq!(words.labels.len(), 15);
        assert_eq!(words.queries.len(), SYNONYMS.iter().map(|(_, s)| s.len()).sum::<usize>());
    }

    #[test]
    fn hash_encoder_finds_only_spelling_variants() {
        // "grey" for "gray" shares character n-grams; a word-level synonym shares nothing, so
        // the hash encoder must do far worse than perfect yet better than nothing.
        let e = HashEncoder::new(256).unwrap();
        let r = retrieval(&e, &retrieval_set(Pool::Shapes), false).unwrap();
        assert!(r.correct > 0 && r.correct < r.total, "{} of {}", r.correct, r.total);
        assert_eq!(r.correct + r.misses.len(), r.total);
    }

    #[test]
    fn report_formats_every_encoder() {
        let e = HashEncoder::new(64).unwrap();
        let rep = report(&e, None, false).unwrap();
        let text = format_reports(&[rep], Some(0));
        assert!(text.contains("hash-v1-d64"));
        assert!(text.contains("scarlet hexahedron"));
        assert!(text.contains("100.0% |"));
    }
}
