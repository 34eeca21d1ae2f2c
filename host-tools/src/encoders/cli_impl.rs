//! The `lingo encoders ...` subcommands: eval (quality and speed report), distill (rebuild the
//! static table), encode (one phrase), check (the installed `minilm` files).

use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Subcommand;

use lingo_encoders::distill::{build_table, embed_vocabulary};
use super::eval::{EncoderReport, Pool, format_reports, report, retrieval, retrieval_set};
use lingo_encoders::{StaticTable, Weighting};
use super::{EncoderFiles, EncoderKind, MiniLm, StaticEncoder, TextEncoder, load};

/// `lingo encoders` subcommands.
#[derive(Subcommand, Debug, Clone)]
pub enum EncodersCommand {
    /// Retrieval accuracy under synonym swaps, cosine tables and encode latency, as Markdown.
    Eval {
        /// Encoders to measure, comma-separated (minilm needs scripts/fetch-encoders.sh).
        #[arg(long, value_delimiter = ',', default_value = "minilm,static,hash")]
        encoders: Vec<EncoderKind>,
        /// Measure this static table file instead of the embedded one.
        #[arg(long)]
        table: Option<PathBuf>,
        /// Milliseconds of timing per encoder (0: no latency table).
        #[arg(long, default_value_t = 2000)]
        latency_ms: u64,
        /// Also list every retrieval miss.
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
    /// Encodes one phrase and prints the encoder id, the dimension and the vector as JSON.
    Encode {
        /// minilm, static or hash.
        #[arg(long, default_value = "static")]
        encoder: EncoderKind,
        /// The phrase.
        text: String,
    },
    /// Checks the files scripts/fetch-encoders.sh installs (paths and sha256).
    Check,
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
        EncodersCommand::Eval {
            encoders,
            table,
            latency_ms,
            misses,
        } => eval(&encoders, table, latency_ms, misses),
        EncodersCommand::Distill {
            dims,
            weighting,
            compare,
            out,
        } => distill(dims, parse_weighting(&weighting)?, &compare, &out),
        EncodersCommand::Encode { encoder, text } => {
            let e = load(encoder)?;
            let v = e.encode(&text)?;
            let values: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
            println!(
                "{{\"id\": \"{}\", \"dim\": {}, \"vector\": [{}]}}",
                e.id(),
                e.dim(),
                values.join(", ")
            );
            Ok(())
        }
        EncodersCommand::Check => {
            let files = EncoderFiles::locate();
            for path in [
                files.checked_onnx()?,
                files.checked_tokenizer()?,
                files.checked_vocab()?,
            ] {
                println!("ok {}", path.display());
            }
            Ok(())
        }
    }
}

fn eval(
    kinds: &[EncoderKind],
    table: Option<PathBuf>,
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
        eprintln!(
            "{}: loaded in {:.0} ms",
            encoder.id(),
            t.elapsed().as_secs_f64() * 1e3
        );
        if kind == EncoderKind::MiniLm {
            reference = Some(reports.len());
        }
        reports.push(report(encoder.as_ref(), budget)?);
    }
    println!("{}", format_reports(&reports, reference));
    if misses {
        for r in &reports {
            for x in &r.retrieval {
                println!(
                    "\n{} misses on `{}` ({}):",
                    r.id,
                    x.pool.name(),
                    x.misses.len()
                );
                for (q, want, got) in &x.misses {
                    println!("  {q:<28} want {want:<16} got {got}");
                }
            }
        }
    }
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
    eprintln!(
        "embedding the vocabulary took {:.1} s",
        t.elapsed().as_secs_f64()
    );
    let chosen = build_table(&tokens, dims, weighting)?;
    if !compare.is_empty() {
        let sets: Vec<_> = Pool::ALL.iter().map(|&p| retrieval_set(p)).collect();
        let score = |e: &dyn TextEncoder| -> anyhow::Result<Vec<f64>> {
            sets.iter()
                .map(|s| Ok(retrieval(e, s)?.accuracy()))
                .collect()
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
