//! The `lingo encoders ...` subcommands: eval (quality and speed report), distill (rebuild the
//! static table), encode (one phrase, or one per line of stdin with `--batch`), check (the
//! installed `minilm` files).

use std::io::{Read, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Subcommand;

use super::eval::{EncoderReport, Pool, format_reports, report, retrieval, retrieval_set};
use super::{EncoderFiles, EncoderKind, MiniLm, StaticEncoder, TextEncoder, load};
use lingo_encoders::{EncodeError, StaticTable, Weighting, WordTable};
use lingo_wordtools::distill::{build_table, embed_vocabulary};
use lingo_wordtools::retrofit::{DEFAULT_REPEL_ROOTS, DEFAULT_ROOTS, Options as RetrofitOptions};

use crate::ground::{CliError, failure};

/// `lingo encoders` subcommands.
#[derive(Subcommand, Debug, Clone)]
pub enum EncodersCommand {
    /// Retrieval accuracy under synonym swaps, cosine tables and encode latency, as Markdown.
    Eval {
        /// Encoders to measure, comma-separated (minilm needs scripts/fetch-encoders.sh).
        #[arg(long, value_delimiter = ',', default_value = "minilm,static,static-v2,hash")]
        encoders: Vec<EncoderKind>,
        /// Measure this static table file instead of the embedded one.
        #[arg(long)]
        table: Option<PathBuf>,
        /// Also measure `static` with this word table over it (a `static-v2` candidate from
        /// `lingo encoders retrofit`).
        #[arg(long)]
        words: Option<PathBuf>,
        /// Milliseconds of timing per encoder (0: no latency table).
        #[arg(long, default_value_t = 2000)]
        latency_ms: u64,
        /// Also list every retrieval miss, and every label-matching miss at the chosen threshold.
        #[arg(long)]
        misses: bool,
    },
    /// Rebuilds the static table from minilm (needs scripts/fetch-encoders.sh).
    Distill {
        /// Dimensions of the table written.
        #[arg(long, default_value_t = 192)]
        dims: usize,
        /// Row weighting: zipf or none.
        #[arg(long, default_value = "none")]
        weighting: String,
        /// Also measure tables of these dimensions (each with both weightings) and print a
        /// comparison; only the `--dims` table is written.
        #[arg(long, value_delimiter = ',')]
        compare: Vec<usize>,
        /// Where to write the table.
        #[arg(long, default_value = "models/static-encoder.bin")]
        out: PathBuf,
    },
    /// Builds the word table of `static-v2` by retrofitting the static table's word vectors to
    /// WordNet (Debian's wordnet-base); prints the retrieval and label-matching report of
    /// `static` and the result side by side.
    Retrofit {
        /// The WordNet 3.0 database folder.
        #[arg(long, default_value = "/usr/share/wordnet")]
        wordnet: PathBuf,
        /// Root senses of the domain, comma-separated (NLTK-style names).
        #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_ROOTS.map(String::from))]
        roots: Vec<String>,
        /// Root senses below which sibling synsets repel, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_REPEL_ROOTS.map(String::from))]
        repel_roots: Vec<String>,
        /// Cosine under which two words of one synset pull.
        #[arg(long, default_value_t = RetrofitOptions::default().synonym_margin)]
        synonym_margin: f32,
        /// Cosine under which a word and its hypernym's words pull.
        #[arg(long, default_value_t = RetrofitOptions::default().hypernym_margin)]
        hypernym_margin: f32,
        /// Cosine over which sibling words push.
        #[arg(long, default_value_t = RetrofitOptions::default().repel_margin)]
        repel_margin: f32,
        /// Weight of the pull back to the start vectors.
        #[arg(long, default_value_t = RetrofitOptions::default().keep)]
        keep: f32,
        /// Weight of the repelling term.
        #[arg(long, default_value_t = RetrofitOptions::default().repel)]
        repel: f32,
        /// Step size.
        #[arg(long, default_value_t = RetrofitOptions::default().step)]
        step: f32,
        /// Gradient steps.
        #[arg(long, default_value_t = RetrofitOptions::default().epochs)]
        epochs: usize,
        /// The most keys kept.
        #[arg(long, default_value_t = RetrofitOptions::default().max_keys)]
        max_keys: usize,
        /// Where to write the word table.
        #[arg(long, default_value = "models/static-words.bin")]
        out: PathBuf,
    },
    /// Builds the lexicon label matching uses (which words name which, from WordNet 3.0:
    /// Debian's wordnet-base, and the XKCD colour survey's names compiled in from
    /// models/xkcd-colour-names.txt) and writes it as text (models/lexicon.tsv, compiled into
    /// `lingo`); deterministic, so CI rebuilds it and compares the bytes.
    Lexicon {
        /// The WordNet 3.0 database folder.
        #[arg(long, default_value = "/usr/share/wordnet")]
        wordnet: PathBuf,
        /// Root senses of the domain, comma-separated (NLTK-style names).
        #[arg(long, value_delimiter = ',', default_values_t = DEFAULT_ROOTS.map(String::from))]
        roots: Vec<String>,
        /// Where to write the lexicon.
        #[arg(long, default_value = "models/lexicon.tsv")]
        out: PathBuf,
    },
    /// Encodes one phrase and prints the encoder id, the dimension and the vector as JSON.
    ///
    /// Prints one line, `{"id": ID, "dim": D, "vector": [..]}`. Every float is written in the
    /// shortest form that reads back to the same f32 bits (`-0.0`, `1e-45`), so a client that
    /// parses it as f32 gets exactly the vector lingo computes.
    ///
    /// With `--batch`, reads stdin instead: one phrase per line (the line as given, without its
    /// `\n` or `\r\n`), and prints one line per input line, in order,
    /// `{"id": ID, "dim": D, "text": LINE, "vector": [..]}`, each vector bit for bit what the
    /// single-phrase form gives. Every line is checked and encoded before anything is printed: an
    /// empty or whitespace-only line, a line that is not UTF-8 or one the encoder cannot encode
    /// prints nothing on stdout and exits 2 with one line on stderr naming the line
    /// (`error: line 3: empty line ...`). Empty input prints nothing.
    #[command(verbatim_doc_comment)]
    Encode {
        /// minilm, static, static-v2 or hash.
        #[arg(long, default_value = "static")]
        encoder: EncoderKind,
        /// Read phrases from stdin, one per line; print one JSON line per phrase.
        #[arg(long, conflicts_with = "text")]
        batch: bool,
        /// The phrase (not with --batch).
        #[arg(required_unless_present = "batch")]
        text: Option<String>,
    },
    /// Checks the files scripts/fetch-encoders.sh installs (paths and sha256).
    Check,
}

/// An encoder's error, classified (docs/guides/ground.md, "Exit status and errors"): text it cannot
/// encode is bad input (2), its tokenizer or model failing is a failure (1).
fn encode_error(e: EncodeError) -> anyhow::Error {
    match e {
        EncodeError::Tokenizer(_) | EncodeError::Model(_) => failure(e),
        _ => e.into(),
    }
}

/// `new`, tagged as a failure when `old` is one.
fn tag_like(old: &anyhow::Error, new: anyhow::Error) -> anyhow::Error {
    if CliError::status_of(old) == 1 { failure(new) } else { new }
}

fn parse_weighting(s: &str) -> anyhow::Result<Weighting> {
    match s {
        "zipf" => Ok(Weighting::Zipf),
        "none" => Ok(Weighting::None),
        _ => anyhow::bail!("unknown weighting `{s}` (expected zipf or none)"),
    }
}

/// Runs one `lingo encoders` subcommand, printing to stdout.
pub fn run(command: EncodersCommand) -> anyhow::Result<()> {
    match command {
        EncodersCommand::Eval { encoders, table, words, latency_ms, misses } => {
            eval(&encoders, table, words, latency_ms, misses)
        }
        EncodersCommand::Retrofit {
            wordnet,
            roots,
            repel_roots,
            synonym_margin,
            hypernym_margin,
            repel_margin,
            keep,
            repel,
            step,
            epochs,
            max_keys,
            out,
        } => {
            let opts = RetrofitOptions {
                roots,
                repel_roots,
                synonym_margin,
                hypernym_margin,
                repel_margin,
                keep,
                repel,
                step,
                epochs,
                max_keys,
            };
            retrofit(&wordnet, &opts, &out)
        }
        EncodersCommand::Lexicon { wordnet, roots, out } => lexicon(&wordnet, &roots, &out),
        EncodersCommand::Distill { dims, weighting, compare, out } => {
            distill(dims, parse_weighting(&weighting)?, &compare, &out)
        }
        EncodersCommand::Encode { encoder, batch, text } => {
            let out = if batch {
                let mut input = Vec::new();
                std::io::stdin()
                    .read_to_end(&mut input)
                    .map_err(|e| failure(anyhow::anyhow!("cannot read stdin: {e}")))?;
                let lines = batch_lines(&input)?;
                let e = load(encoder)?;
                encode_lines(e.as_ref(), &lines)?
            } else {
                let text = text.unwrap_or_default();
                let e = load(encoder)?;
                let v = e.encode(&text).map_err(encode_error)?;
                encode_line(e.as_ref(), None, &v)?
            };
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(out.as_bytes())
                .map_err(|e| failure(anyhow::anyhow!("cannot write stdout: {e}")))?;
            stdout.flush().map_err(|e| failure(anyhow::anyhow!("cannot write stdout: {e}")))?;
            Ok(())
        }
        EncodersCommand::Check => {
            let files = EncoderFiles::locate();
            for path in [files.checked_onnx()?, files.checked_tokenizer()?, files.checked_vocab()?]
            {
                println!("ok {}", path.display());
            }
            Ok(())
        }
    }
}

/// The phrases of `lingo encoders encode --batch`: the lines of `input` (`\n` or `\r\n`; a
/// last line need not end in one), each checked to be UTF-8 and not blank. Errors name the
/// 1-based line.
fn batch_lines(input: &[u8]) -> anyhow::Result<Vec<&str>> {
    let mut lines = Vec::new();
    if input.is_empty() {
        return Ok(lines);
    }
    let body = input.strip_suffix(b"\n").unwrap_or(input);
    for (i, raw) in body.split(|&b| b == b'\n').enumerate() {
        let n = i + 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let line =
            std::str::from_utf8(raw).map_err(|e| anyhow::anyhow!("line {n}: not UTF-8 ({e})"))?;
        if line.trim().is_empty() {
            anyhow::bail!(
                "line {n}: empty line (every line of --batch input must hold a phrase; nothing was printed)"
            );
        }
        lines.push(line);
    }
    Ok(lines)
}

/// Encodes every line one at a time (so each vector is exactly what `encode` gives the phrase
/// alone) and returns all the output lines; nothing is returned if any line fails.
fn encode_lines(e: &dyn TextEncoder, lines: &[&str]) -> anyhow::Result<String> {
    let mut out = String::new();
    for (i, line) in lines.iter().enumerate() {
        let v = e
            .encode(line)
            .map_err(|err| encode_error(err).context(format!("line {}", i + 1)))
            .map_err(|err| tag_like(&err, anyhow::anyhow!("{err:#} (nothing was printed)")))?;
        out.push_str(&encode_line(e, Some(line), &v)?);
    }
    Ok(out)
}

/// One output line of `lingo encoders encode`, newline included:
/// `{"id": .., "dim": .., ["text": .., ]"vector": [..]}`.
fn encode_line(e: &dyn TextEncoder, text: Option<&str>, v: &[f32]) -> anyhow::Result<String> {
    let mut line = format!("{{\"id\": {}, \"dim\": {}, ", serde_json::to_string(e.id())?, e.dim());
    if let Some(t) = text {
        line.push_str(&format!("\"text\": {}, ", serde_json::to_string(t)?));
    }
    line.push_str(&format!("\"vector\": {}}}\n", json_vector(v)?));
    Ok(line)
}

/// `[a, b, ..]` with each f32 in the shortest decimal that parses back (as f32) to the same bits,
/// negative zero and subnormals included. Refuses NaN and infinities, which JSON cannot hold.
fn json_vector(v: &[f32]) -> anyhow::Result<String> {
    let mut s = String::from("[");
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(failure(anyhow::anyhow!(
                "the encoder returned a non-finite value ({x}) at index {i}"
            )));
        }
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(&serde_json::to_string(&x)?);
    }
    s.push(']');
    Ok(s)
}

fn read_file(path: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))
}

fn eval(
    kinds: &[EncoderKind],
    table: Option<PathBuf>,
    words: Option<PathBuf>,
    latency_ms: u64,
    misses: bool,
) -> anyhow::Result<()> {
    let budget = (latency_ms > 0).then(|| Duration::from_millis(latency_ms));
    let mut reports: Vec<EncoderReport> = Vec::new();
    let mut reference = None;
    for &kind in kinds {
        let t = Instant::now();
        let encoder: Box<dyn TextEncoder> = match (kind, &table) {
            (EncoderKind::Static, Some(path)) => {
                let bytes = std::fs::read(path)
                    .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
                Box::new(StaticEncoder::from_table(StaticTable::parse(bytes)?)?)
            }
            _ => load(kind)?,
        };
        eprintln!("{}: loaded in {:.0} ms", encoder.id(), t.elapsed().as_secs_f64() * 1e3);
        if kind == EncoderKind::MiniLm {
            reference = Some(reports.len());
        }
        reports.push(report(encoder.as_ref(), budget, false)?);
        reports.push(report(encoder.as_ref(), None, true)?);
    }
    if let Some(path) = words {
        let table = match &table {
            Some(t) => StaticTable::parse(read_file(t)?)?,
            None => StaticEncoder::embedded()?.table().clone(),
        };
        let encoder = StaticEncoder::with_words(table, WordTable::parse(read_file(&path)?)?)?;
        eprintln!("{}: loaded", encoder.id());
        reports.push(report(&encoder, budget, false)?);
        reports.push(report(&encoder, None, true)?);
    }
    println!("{}", format_reports(&reports, reference));
    if misses {
        for r in &reports {
            for x in &r.retrieval {
                println!("\n{} misses on `{}` ({}):", r.id, x.pool.name(), x.misses.len());
                for (q, want, got) in &x.misses {
                    println!("  {q:<28} want {want:<16} got {got}");
                }
            }
            let m = &r.matching;
            println!("\n{} matching misses at {:.3} ({}):", r.id, m.chosen, m.misses.len());
            for (p, cosine, covered) in &m.misses {
                let split = if p.validation { "validation" } else { "test" };
                let kind = if p.synonym { "synonym refused" } else { "distractor accepted" };
                let by = if *covered { " (a lexicon cover)" } else { "" };
                println!(
                    "  {split:<10} {kind:<19} {:<20} {:<24} cosine {cosine:.3}{by}",
                    p.label, p.phrase
                );
            }
            if r.detectors.is_some() {
                println!("\n{} detector-name misses ({}):", r.id, r.detector_misses.len());
                for (p, cosine) in &r.detector_misses {
                    let kind = if p.synonym { "synonym refused" } else { "near miss accepted" };
                    println!(
                        "  {:<12} {kind:<19} {:<28} {:<28} cosine {cosine:.3}",
                        p.detector, p.label, p.phrase
                    );
                }
            }
        }
    }
    Ok(())
}

fn lexicon(
    wordnet: &std::path::Path,
    roots: &[String],
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let wn = lingo_wordtools::wordnet::WordNet::load(wordnet)?;
    let entries = lingo_wordtools::lexicon::build(&wn, roots)?;
    let sha: String = wn.source_sha256().iter().map(|b| format!("{b:02x}")).collect();
    let comments = [
        "lingo's lexicon: which words name which (runtime/encoders/src/lexicon.rs has the format).".to_string(),
        "Made by `lingo encoders lexicon` from WordNet 3.0 (Princeton University; models/WORDNET-LICENSE),".to_string(),
        "the XKCD colour survey's names (models/xkcd-colour-names.txt, CC0) and the detector class lists".to_string(),
        "of models/detector-classes.tsv (COCO, LVIS, Objects365, Open Images; its header names the sources).".to_string(),
        format!("WordNet files sha256 {sha}"),
        format!("roots {}; hypernym depth {}", roots.join(","), lingo_encoders::lexicon::MAX_DEPTH),
    ];
    let text = lingo_encoders::Lexicon::format(&comments, &entries);
    // What is written must read back.
    let lex = lingo_encoders::Lexicon::parse(&text)?;
    std::fs::write(out, &text)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    println!("wrote {} ({} bytes, {} keys)", out.display(), text.len(), lex.len());
    Ok(())
}

fn retrofit(
    wordnet: &std::path::Path,
    opts: &RetrofitOptions,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let t = Instant::now();
    let wn = lingo_wordtools::wordnet::WordNet::load(wordnet)?;
    eprintln!("read {} WordNet synsets in {:.1} s", wn.synsets.len(), t.elapsed().as_secs_f64());
    let base = StaticEncoder::embedded()?;
    let t = Instant::now();
    let (words, r) = lingo_wordtools::retrofit::retrofit(&wn, &base, opts)?;
    eprintln!(
        "retrofit: {} synsets, {} keys ({} left out), {} synonym + {} hypernym pairs (mean cosine {:.3} -> {:.3}), \
         {} repelling pairs ({:.3} -> {:.3}), {:.1} s",
        r.synsets,
        r.keys,
        r.skipped,
        r.attract.0,
        r.attract.1,
        r.attract_cosine.0,
        r.attract_cosine.1,
        r.repel,
        r.repel_cosine.0,
        r.repel_cosine.1,
        t.elapsed().as_secs_f64()
    );
    let encoder = StaticEncoder::with_words(base.table().clone(), words.clone())?;
    let reports = vec![report(&base, None, false)?, report(&encoder, None, false)?];
    println!("{}", format_reports(&reports, Some(0)));
    std::fs::write(out, words.to_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    println!(
        "wrote {} ({} bytes, {} keys; with the static table {} bytes; id {})",
        out.display(),
        words.to_bytes().len(),
        words.len(),
        words.to_bytes().len() + base.table().to_bytes().len() + lingo_encoders::VOCAB_TXT.len(),
        encoder.id()
    );
    Ok(())
}

fn distill(
    dims: usize,
    weighting: Weighting,
    compare: &[usize],
    out: &std::path::Path,
) -> anyhow::Result<()> {
    let minilm = MiniLm::load(&EncoderFiles::locate())?;
    let t = Instant::now();
    let tokens = embed_vocabulary(&minilm, |done, n| {
        if done % 8192 < 512 || done == n {
            eprintln!("embedded {done} / {n} tokens");
        }
    })?;
    eprintln!("embedding the vocabulary took {:.1} s", t.elapsed().as_secs_f64());
    let chosen = build_table(&tokens, dims, weighting)?;
    if !compare.is_empty() {
        let sets: Vec<_> = Pool::ALL.iter().map(|&p| retrieval_set(p)).collect();
        let score = |e: &dyn TextEncoder| -> anyhow::Result<Vec<f64>> {
            sets.iter().map(|s| Ok(retrieval(e, s, false)?.accuracy())).collect()
        };
        let base = score(&minilm)?;
        println!(
            "| table | bytes | all | shapes | words | paper-all | all, vs minilm |\n|---|---|---|---|---|---|---|"
        );
        let row = |name: &str, bytes: usize, acc: &[f64]| {
            println!(
                "| {name} | {bytes} | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% |",
                100.0 * acc[0],
                100.0 * acc[1],
                100.0 * acc[2],
                100.0 * acc[3],
                100.0 * acc[0] / base[0].max(1e-9)
            );
        };
        row("minilm (reference)", 0, &base);
        let mut all_dims: Vec<usize> = compare.to_vec();
        all_dims.push(dims);
        all_dims.sort_unstable();
        all_dims.dedup();
        for d in all_dims {
            for w in [Weighting::None, Weighting::Zipf] {
                let table = build_table(&tokens, d, w)?;
                let bytes = table.to_bytes().len();
                let acc = score(&StaticEncoder::from_table(table)?)?;
                row(&format!("d{d} {w:?}"), bytes, &acc);
            }
        }
    }
    std::fs::write(out, chosen.to_bytes())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", out.display()))?;
    println!(
        "wrote {} ({} bytes, {} x {}, {weighting:?}, id static-v1-d{}-{})",
        out.display(),
        chosen.to_bytes().len(),
        chosen.vocab_size(),
        chosen.dims(),
        chosen.dims(),
        chosen.short_hash()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_round_trips(x: f32) {
        let s = json_vector(&[x]).unwrap();
        let inner = s.strip_prefix('[').unwrap().strip_suffix(']').unwrap();
        let back: f32 = inner
            .parse()
            .unwrap_or_else(|e| panic!("{inner:?} ({x:e}) does not parse as f32: {e}"));
        assert_eq!(back.to_bits(), x.to_bits(), "{x:e} printed as {inner}");
        let json: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert!(json[0].is_f64(), "{inner} is not a JSON float");
    }

    #[test]
    fn encoders_json_floats_read_back_to_the_same_bits() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1.0 / 3.0,
            f32::EPSILON,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            f32::from_bits(0x8000_0001),
            f32::from_bits(0x007f_ffff),
            f32::MAX,
            f32::MIN,
            16_777_217.0,
            1e-7,
            0.072_168_78,
        ];
        for x in special {
            assert_round_trips(x);
        }
        assert_eq!(json_vector(&[-0.0]).unwrap(), "[-0.0]");
        assert_eq!(json_vector(&[f32::from_bits(1)]).unwrap(), "[1e-45]");
        // A spread of bit patterns over every exponent, both signs (xorshift, fixed seed).
        let mut state: u32 = 0x9e37_79b9;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            let x = f32::from_bits(state);
            if x.is_finite() {
                assert_round_trips(x);
            }
        }
    }

    #[test]
    fn encoders_json_vector_refuses_non_finite_values() {
        for x in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let e = json_vector(&[0.5, x]).unwrap_err().to_string();
            assert!(e.contains("index 1"), "{e}");
        }
        assert_eq!(json_vector(&[]).unwrap(), "[]");
        assert_eq!(json_vector(&[0.5, -0.25]).unwrap(), "[0.5, -0.25]");
    }

    #[test]
    fn encoders_batch_lines_split_check_and_name_the_line() {
        assert!(batch_lines(b"").unwrap().is_empty());
        assert_eq!(batch_lines(b"red cube").unwrap(), ["red cube"]);
        assert_eq!(
            batch_lines(b"red cube\r\n  blue  bowl \n").unwrap(),
            ["red cube", "  blue  bowl "]
        );
        for (input, n) in [(&b"\n"[..], 1), (b"a\n\nb\n", 2), (b"a\nb\n \t\r\n", 3), (b"a\n\n", 2)]
        {
            let e = batch_lines(input).unwrap_err().to_string();
            assert!(e.starts_with(&format!("line {n}: empty line")), "{e}");
        }
        let e = batch_lines(b"ok\n\xff\xfe\n").unwrap_err().to_string();
        assert!(e.starts_with("line 2: not UTF-8"), "{e}");
    }
}
