//! `lingo-serial-check`: the serving image under QEMU against lingo-runtime's serial driver,
//! through the fault proxy. tests/firmware-serial/run.sh builds both and runs this; it prints
//! one line per check and exits non-zero when any fails.
//!
//! Usage: `lingo-serial-check ELF VECTORS-DIR [--generated N] [--frames N] [--timeout-ms MS] [--heavy-timeout-ms MS]`.
//! In order: every committed request of VECTORS-DIR (tests/firmware/vectors) must get the reply
//! of its `expected.txt` line, which is also `wire::serve`'s here; N generated requests (1,000
//! by default) must get the local reply bit for bit; the fault cases (`cases.rs`); then a run
//! of N frames in a row (10,000 by default) with the lost and wrong replies counted, both of
//! which must be 0. Last, the image's stack high-water mark from its log, against the serving
//! budget of 16 KB.

mod cases;
mod proxy;
mod qemu;
mod requests;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use lingo_runtime::serial::{Device, DeviceOptions, local_reply};

use proxy::Proxy;
use qemu::Qemu;
use requests::Size;

/// The serving stack budget (issue 38, item 5).
const STACK_BUDGET: u64 = 16 * 1024;

struct Args {
    elf: PathBuf,
    vectors: PathBuf,
    generated: u64,
    frames: u64,
    /// The driver's timeout in the fault cases and the long run (small requests).
    timeout: Duration,
    /// The driver's timeout for the committed vectors and the broad generated requests, some
    /// of which take QEMU more than a second (a 160 x 80 grid of 6 steps with top-3 and the
    /// entropy, on a busy machine): a resent heavy request would queue behind the first.
    heavy_timeout: Duration,
}

fn args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let usage = "usage: lingo-serial-check ELF VECTORS-DIR [--generated N] [--frames N] [--timeout-ms MS] [--heavy-timeout-ms MS]";
    let elf = it.next().ok_or(usage)?.into();
    let vectors = it.next().ok_or(usage)?.into();
    let mut a = Args {
        elf,
        vectors,
        generated: 1000,
        frames: 10_000,
        timeout: Duration::from_secs(1),
        heavy_timeout: Duration::from_secs(20),
    };
    while let Some(flag) = it.next() {
        let v: u64 = it.next().and_then(|v| v.parse().ok()).ok_or(usage)?;
        match flag.as_str() {
            "--generated" => a.generated = v,
            "--frames" => a.frames = v,
            "--timeout-ms" => a.timeout = Duration::from_millis(v),
            "--heavy-timeout-ms" => a.heavy_timeout = Duration::from_millis(v),
            _ => return Err(usage.into()),
        }
    }
    Ok(a)
}

fn main() -> ExitCode {
    let args = match args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Prints a check's line; returns whether it passed.
fn line(name: &str, result: Result<String, String>) -> bool {
    match result {
        Ok(what) => {
            println!("  ok    {name}: {what}");
            true
        }
        Err(why) => {
            println!("  FAIL  {name}: {why}");
            false
        }
    }
}

fn run(args: &Args) -> Result<bool, String> {
    let dir = std::env::temp_dir().join(format!("lingo-serial-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let (mut qemu, uart, monitor) =
        Qemu::start(&args.elf, &dir, false).map_err(|e| format!("starting QEMU: {e}"))?;
    let proxy = Proxy::start(uart, monitor).map_err(|e| format!("starting the proxy: {e}"))?;
    let options = DeviceOptions { timeout: args.timeout, retries: 3 };
    let mut device =
        Device::connect_tcp(&proxy.addr, options).map_err(|e| format!("connecting: {e}"))?;
    let mut ok = true;
    device.set_options(DeviceOptions { timeout: args.heavy_timeout, ..options });
    let t = Instant::now();
    let r = vectors(&mut device, &args.vectors).map(|s| with_time(s, t));
    ok &= line("committed vectors", r);
    let t = Instant::now();
    let r = generated(&mut device, args.generated, Size::Broad, 0x38).map(|s| with_time(s, t));
    ok &= line("generated requests", r);
    device.set_options(options);
    // The vectors and the broad requests are the deepest serving; the reset case below starts
    // the image's high-water mark again.
    let deepest = stack(&mut device, &qemu);
    println!("  fault cases (each followed by a good request):");
    for r in cases::run(&proxy, &mut device, options) {
        ok &= line(r.name, r.ok);
    }
    let start = Instant::now();
    let long = generated(&mut device, args.frames, Size::Tiny, 0x1038);
    let secs = start.elapsed().as_secs_f64();
    let rate = args.frames as f64 / secs.max(1e-9);
    ok &= line("frames in a row", long.map(|s| format!("{s} in {secs:.1} s ({rate:.0} frames/s)")));
    ok &= line("serving stack, vectors and generated", deepest);
    ok &= line("serving stack, after the reset", stack(&mut device, &qemu));
    if qemu.exited() {
        println!("  FAIL  the image stopped: {}", last_lines(&qemu.log_text()));
        ok = false;
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(ok)
}

/// Every committed request, against its expected reply and the local one.
fn vectors(device: &mut Device, dir: &Path) -> Result<String, String> {
    let (requests, expected) = (requests::vectors(dir)?, requests::expected(dir)?);
    if requests.len() != expected.len() || requests.is_empty() {
        return Err(format!("{} requests but {} expected replies", requests.len(), expected.len()));
    }
    for (i, (r, want)) in requests.iter().zip(&expected).enumerate() {
        let got = device.serve_bytes(r).map_err(|e| format!("vector {i}: {e}"))?;
        if &got != want || got != local_reply(r) {
            return Err(format!(
                "vector {i}: the reply differs from expected.txt or the local one"
            ));
        }
    }
    Ok(format!("{} replies bit-identical to expected.txt and the local ones", requests.len()))
}

/// `n` generated requests in a row: `Err` unless every reply is the local one.
fn generated(device: &mut Device, n: u64, size: Size, seed: u64) -> Result<String, String> {
    let (mut lost, mut wrong, mut first) = (0u64, 0u64, None);
    let before = device.stats();
    for i in 0..n {
        let r = requests::generated(seed, i, size);
        match device.serve_bytes(&r) {
            Ok(got) if got == local_reply(&r) => {}
            Ok(_) => wrong += 1,
            Err(e) => {
                lost += 1;
                first.get_or_insert(format!("request {i}: {e}"));
            }
        }
    }
    let s = device.stats();
    let summary = format!(
        "{n} requests, {lost} lost, {wrong} wrong ({} resent, {} bad frames)",
        s.resent - before.resent,
        s.bad_frames - before.bad_frames
    );
    if lost + wrong == 0 {
        Ok(summary)
    } else {
        Err(format!("{summary}; {}", first.unwrap_or_default()))
    }
}

/// The image's stack high-water mark: its log's last `REPORT` line, after one more report.
fn stack(device: &mut Device, qemu: &Qemu) -> Result<String, String> {
    device.report().map_err(|e| e.to_string())?;
    // The image logs the line before it sends the report's frame, so it is there now.
    let log = qemu.log_text();
    let last =
        log.lines().rev().find(|l| l.starts_with("REPORT ")).ok_or("no REPORT line in the log")?;
    let bytes: u64 =
        last.split_whitespace().last().and_then(|v| v.parse().ok()).ok_or("a bad REPORT line")?;
    let verdict = format!("{bytes} B high-water (budget {STACK_BUDGET} B)");
    if bytes <= STACK_BUDGET { Ok(verdict) } else { Err(verdict) }
}

/// A check's summary with the seconds it took.
fn with_time(summary: String, start: Instant) -> String {
    format!("{summary} in {:.1} s", start.elapsed().as_secs_f64())
}

fn last_lines(log: &str) -> String {
    let lines: Vec<&str> = log.lines().collect();
    lines[lines.len().saturating_sub(5)..].join(" | ")
}
