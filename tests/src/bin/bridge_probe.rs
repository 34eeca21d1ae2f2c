//! `lingo-tests-bridge-probe`: the client of scripts/check-bridge.sh. Sends `--requests`
//! grounding requests (text parsed by the rules parser, embedded with the default encoder) over
//! iceoryx2 under `--prefix`, one after another, and prints one JSON line: how many came back
//! with a goal, with `bridge-failed`, with another code, how many timed out, how many were
//! wrong (a reply naming another request, a second reply to one request, or a goal differing
//! from the first one), the round trip's p50 and p99, and the first reply's goal fields as
//! bit patterns. `--until-ok-s S` first retries (each try counted apart) until a goal comes
//! back, for at most S seconds, and reports how long that took: the time to resume after a
//! fault. `--ready-file F` creates F once a measured request has come back with a goal, and
//! `--until-file F` goes on sending past `--requests` until F exists: a script that starts a
//! fault after the first and creates the second after the fault is over knows that the
//! requests ran across the whole fault, however fast or slow this machine is.

use std::collections::HashSet;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use clap::Parser;
use lingo_host_tools::encoders::{TextEncoder, load_by_id};
use lingo_host_tools::ipc::embed::{
    DEFAULT_ENCODER, EmbeddedRelation, embed_relations, fill_request,
};
use lingo_host_tools::parse::RulesParser;
use lingo_runtime::ipc::{Endpoint, ErrorCode, GroundClient, GroundReply, IpcError};

#[derive(Parser, Debug)]
#[command(name = "lingo-tests-bridge-probe")]
struct Args {
    /// Service-name prefix.
    #[arg(long)]
    prefix: String,
    /// The instruction every request carries.
    #[arg(
        long,
        default_value = "put the cyan bowl above the chocolate and left of the silver spoon"
    )]
    instruction: String,
    /// Requests to send.
    #[arg(long, default_value_t = 1)]
    requests: u64,
    /// Ranked alternatives asked for.
    #[arg(long, default_value_t = 3)]
    top_k: u32,
    /// Per-request timeout, milliseconds.
    #[arg(long, default_value_t = 10_000)]
    timeout_ms: u64,
    /// Before the measured requests, retry until one gets a goal, for at most this long.
    #[arg(long)]
    until_ok_s: Option<f64>,
    /// The first sequence number (each probe run should use its own range).
    #[arg(long, default_value_t = 1)]
    first_sequence: u64,
    /// Create this file once a measured request has come back with a goal.
    #[arg(long)]
    ready_file: Option<PathBuf>,
    /// After the `--requests` requests, go on sending until this file exists.
    #[arg(long)]
    until_file: Option<PathBuf>,
}

/// The goal fields that must agree bit for bit, as hex bit patterns.
fn goal_bits(r: &GroundReply) -> serde_json::Value {
    let f = |v: f32| format!("{:08x}", v.to_bits());
    let alts: Vec<serde_json::Value> = r
        .alternatives
        .iter()
        .take(r.alternative_count.min(8) as usize)
        .map(|a| serde_json::json!([f(a.xy[0]), f(a.xy[1]), f(a.log_density), f(a.mass_share)]))
        .collect();
    serde_json::json!({
        "goal": [f(r.goal[0]), f(r.goal[1])],
        "log_density": f(r.log_density),
        "entropy": f(r.entropy),
        "cell": r.cell,
        "step_count": r.step_count,
        "flags": r.flags,
        "source_id": r.source_id,
        "alternatives": alts,
    })
}

fn percentile(sorted: &[u64], p: f64) -> u64 {
    if sorted.is_empty() {
        return 0;
    }
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    lingo_runtime::ipc::set_iceoryx2_log_level(lingo_runtime::ipc::IceoryxLogLevel::Error);
    let ep = Endpoint::new(&a.prefix, &format!("lingo-bridge-probe-{}", std::process::id()))
        .context("endpoint")?;
    let enc = load_by_id(DEFAULT_ENCODER)?;
    let parse = RulesParser.parse(&a.instruction)?;
    let rels = embed_relations(&parse, enc.as_ref())?;
    let client = GroundClient::new(&ep)?;
    let probe =
        Probe { client, enc, rels, top_k: a.top_k, timeout: Duration::from_millis(a.timeout_ms) };
    let mut seq = a.first_sequence;
    let resume = match a.until_ok_s {
        Some(limit) => probe.until_ok(limit, &mut seq)?,
        None => serde_json::Value::Null,
    };
    let mut c = probe.measure(&a, &mut seq)?;
    c.rtt_us.sort_unstable();
    println!(
        "{}",
        serde_json::json!({
            "requests": c.sent,
            "ok": c.ok,
            "bridge_failed": c.bridge_failed,
            "other_errors": c.other,
            "lost": c.lost,
            "wrong": c.wrong,
            "last_error": c.last_error,
            "p50_us": percentile(&c.rtt_us, 0.5),
            "p99_us": percentile(&c.rtt_us, 0.99),
            "resume": resume,
            "next_sequence": seq,
            "reply": c.first,
        })
    );
    Ok(())
}

/// The probe's client and what every request carries.
struct Probe {
    client: GroundClient,
    enc: Box<dyn TextEncoder>,
    rels: Vec<EmbeddedRelation>,
    top_k: u32,
    timeout: Duration,
}

/// What the measured requests gave.
#[derive(Default)]
struct Counts {
    sent: u64,
    ok: u64,
    bridge_failed: u64,
    other: u64,
    lost: u64,
    wrong: u64,
    /// The first reply's goal fields ([`goal_bits`]).
    first: Option<serde_json::Value>,
    last_error: String,
    /// Round trips of the replies with a goal, microseconds.
    rtt_us: Vec<u64>,
}

impl Probe {
    /// Request `seq`.
    fn request(&self, seq: u64) -> Result<GroundReply, IpcError> {
        self.client.request(
            |r| fill_request(&self.rels, self.enc.as_ref(), seq, self.top_k, r),
            self.timeout,
        )
    }

    /// Retries from `seq` on (every 100 ms) until a request gets a goal, for at most `limit`
    /// seconds: the tries and the time it took.
    fn until_ok(&self, limit: f64, seq: &mut u64) -> anyhow::Result<serde_json::Value> {
        let start = Instant::now();
        let mut tries = 0u64;
        let mut last: String;
        loop {
            tries += 1;
            match self.request(*seq) {
                Ok(r) if r.is_ok() => break,
                Ok(r) => {
                    last = format!(
                        "{}: {}",
                        r.code().map_or("?", ErrorCode::name),
                        r.message.display()
                    )
                }
                Err(IpcError::Timeout { .. }) => last = "timeout".into(),
                Err(e) => return Err(e.into()),
            }
            *seq += 1;
            if start.elapsed().as_secs_f64() > limit {
                bail!("no goal within {limit} s ({tries} tries; last: {last})");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        *seq += 1;
        Ok(serde_json::json!({ "tries": tries, "ms": start.elapsed().as_millis() as u64 }))
    }

    /// The measured requests from `seq` on: `--requests` of them, and more until
    /// `--until-file` exists; `--ready-file` is written at the first goal.
    fn measure(&self, a: &Args, seq: &mut u64) -> anyhow::Result<Counts> {
        let mut c = Counts { rtt_us: Vec::with_capacity(a.requests as usize), ..Counts::default() };
        let mut seen = HashSet::new();
        let mut ready = a.ready_file.clone();
        while c.sent < a.requests || a.until_file.as_ref().is_some_and(|f| !f.exists()) {
            c.sent += 1;
            let t = Instant::now();
            let r = self.request(*seq);
            let us = t.elapsed().as_micros() as u64;
            match r {
                Ok(r) => {
                    if r.request_sequence != *seq || !seen.insert(r.request_sequence) {
                        c.wrong += 1;
                        eprintln!("request {seq}: a reply for {}", r.request_sequence);
                    } else if r.is_ok() {
                        c.ok += 1;
                        if let Some(f) = ready.take() {
                            std::fs::write(&f, b"ready\n")
                                .with_context(|| format!("cannot write {}", f.display()))?;
                        }
                        c.rtt_us.push(us);
                        let bits = goal_bits(&r);
                        if *c.first.get_or_insert_with(|| bits.clone()) != bits {
                            c.wrong += 1;
                            eprintln!("request {seq}: another goal {bits}");
                        }
                    } else {
                        if r.code() == Some(ErrorCode::BridgeFailed) {
                            c.bridge_failed += 1;
                        } else {
                            c.other += 1;
                        }
                        c.last_error = format!(
                            "{}: {}",
                            r.code().map_or("?", ErrorCode::name),
                            r.message.display()
                        );
                    }
                }
                Err(IpcError::Timeout { .. }) => c.lost += 1,
                Err(e) => return Err(e).with_context(|| format!("request {seq}")),
            }
            *seq += 1;
        }
        Ok(c)
    }
}
