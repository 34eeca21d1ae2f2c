//! lingo-core on a Cortex-M4F (QEMU mps2-an386): answers every embedded goal request and
//! reports the reply bytes, then the stack high-water mark and instruction counts.
//!
//! Output, one line each (run.sh parses it): `LINGO-FW 1`; `CAL expected measured` (the
//! instruction-count check); `VEC index instructions stack-bytes reply-hex` per request; `BENCH
//! name instructions stack-bytes cell-ix cell-iy log-density-bits [entropy-bits]` for the calls
//! timed on the first request (the 160 x 80, 3 x 7 benchmark: `search_goal`,
//! `search_top3_entropy`, then `argmax`, `argmax_dense`, `top_k3`, `entropy`); `STACK deepest
//! region main-depth`; `DONE
//! count`. A panic or a HardFault prints `PANIC`/`HARDFAULT` and exits non-zero.

#![no_std]
#![no_main]

#[cfg(not(feature = "goal-only"))]
mod bench;
#[cfg(feature = "goal-only")]
mod goal_only;
mod icount;
mod out;
mod stack;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use lingo_core::Goal;
#[cfg(not(feature = "goal-only"))]
use lingo_core::SearchOptions;
#[cfg(not(feature = "goal-only"))]
use lingo_core::wire;
use lingo_core::wire::MAX_REPLY_BYTES;
use out::Line;

/// The requests: a sequence of (u32 little-endian length, wire-format request), written by
/// host/.
static REQUESTS: &[u8] = include_bytes!("../vectors/requests.bin");

/// Splits the next length-prefixed record off `rest`.
fn next_record<'a>(rest: &mut &'a [u8]) -> Option<&'a [u8]> {
    let (len, tail) = rest.split_first_chunk::<4>()?;
    let len = u32::from_le_bytes(*len) as usize;
    if tail.len() < len {
        return None;
    }
    let (rec, tail) = tail.split_at(len);
    *rest = tail;
    Some(rec)
}

#[cfg_attr(feature = "goal-only", allow(dead_code))]
/// Reports one timed call: its name, instructions, stack bytes and what it found.
fn bench_line(name: &str, instructions: u64, stack: u32, goal: Option<Goal>, extra: Option<u32>) {
    let mut l = Line::new("BENCH");
    l.text(" ").text(name).dec(instructions).dec(stack as u64);
    match goal {
        Some(g) => l.dec(g.cell.ix as u64).dec(g.cell.iy as u64).bits(g.log_density.to_bits()),
        None => l.text(" - - -"),
    };
    if let Some(bits) = extra {
        l.bits(bits);
    }
    l.send();
}

/// Runs `f` with the stack freshly painted; returns its instructions, the stack high-water mark
/// (bytes from the top of RAM) during it, and its result.
#[inline(always)]
fn timed<T>(f: impl FnOnce() -> T) -> (u64, u32, T) {
    stack::paint();
    let (n, r) = icount::measure(f);
    (n, stack::high_water(), r)
}

unsafe extern "C" {
    /// cortex-m-rt's default handler (its linker script provides the symbol).
    fn DefaultHandler();
}

/// The device-specific part of the vector table, which cortex-m-rt's `device` feature leaves to
/// each image (tests/firmware/Cargo.toml): the 240 `DefaultHandler` entries that cortex-m-rt
/// itself gives without the feature, so this image's flash is as before.
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
static __INTERRUPTS: [unsafe extern "C" fn(); 240] = [DefaultHandler; 240];

#[entry]
fn main() -> ! {
    let region = stack::paint();
    let Some(mut cp) = cortex_m::Peripherals::take() else { out::exit(false) };
    icount::start(&mut cp.SYST);
    Line::new("LINGO-FW 1").send();

    const CAL_LOOPS: u32 = 1_000_000;
    Line::new("CAL").dec(2 * CAL_LOOPS as u64).dec(icount::calibrate(CAL_LOOPS)).send();

    // The work is in functions of their own, so that main's frame holds no request or reply
    // and the stack figure is the one a firmware's serving loop would see.
    let deepest = stack::high_water();
    let (count, served) = serve_all();
    #[cfg(not(feature = "goal-only"))]
    let benched = bench_first();
    #[cfg(feature = "goal-only")]
    let benched = 0;
    Line::new("STACK")
        .dec(deepest.max(served).max(benched) as u64)
        .dec(region as u64)
        .dec(stack::depth() as u64)
        .send();
    Line::new("DONE").dec(count).send();
    out::exit(true)
}

/// Answers every embedded request with `wire::serve` and reports each reply; returns the count
/// and the deepest stack of the calls.
#[inline(never)]
fn serve_all() -> (u64, u32) {
    let mut deepest = 0;
    let mut rest = REQUESTS;
    let mut count = 0u64;
    let mut reply = [0u8; MAX_REPLY_BYTES];
    while let Some(request) = next_record(&mut rest) {
        // Decode, compute, encode: `serve` is the firmware's whole job.
        #[cfg(not(feature = "goal-only"))]
        let (instructions, used, answered) =
            timed(|| wire::serve(request, &mut reply).map(|r| r.len()));
        #[cfg(feature = "goal-only")]
        let (instructions, used, answered) = match timed(|| goal_only::serve(request, &mut reply)) {
            (n, used, Some(r)) => (n, used, r),
            (_, _, None) => {
                Line::new("SKIP").dec(count).send();
                count += 1;
                continue;
            }
        };
        deepest = deepest.max(used);
        let mut l = Line::new("VEC");
        l.dec(count).dec(instructions).dec(used as u64);
        match answered {
            Ok(n) => l.hex(&reply[..n]),
            Err(_) => l.text(" reply-too-large"),
        };
        l.send();
        count += 1;
    }
    if !rest.is_empty() {
        Line::new("BADVECTORS").dec(rest.len() as u64).send();
        out::exit(false);
    }
    (count, deepest)
}

#[cfg(not(feature = "goal-only"))]
/// Times the single-goal benchmark, the first request (host/ puts it there): the goal search
/// alone and with top-3 and the entropy, then the separate calls it replaces. Returns the
/// deepest stack of the calls.
#[inline(never)]
fn bench_first() -> u32 {
    let mut rest = REQUESTS;
    let Some(Ok(b)) = next_record(&mut rest).map(wire::decode_request) else { out::exit(false) };
    let (c, g, m) = (&b.combination, &b.grid, b.mask.as_ref());
    let mut deepest = 0;
    let (n, s, r) = timed(|| bench::goal_search(c, g, m, &SearchOptions::GOAL_ONLY));
    bench_line("search_goal", n, s, r.ok().map(|f| f.goal), None);
    deepest = deepest.max(s);
    let top3 = SearchOptions { top_k: 3, min_separation: 0.05, entropy: true };
    let (n, s, r) = timed(|| bench::goal_search(c, g, m, &top3));
    let entropy = r.as_ref().ok().and_then(|f| f.entropy).map(f32::to_bits);
    bench_line("search_top3_entropy", n, s, r.ok().map(|f| f.goal), entropy);
    deepest = deepest.max(s);
    let (n, s, r) = timed(|| bench::argmax(c, g, m));
    bench_line("argmax", n, s, r.ok(), None);
    deepest = deepest.max(s);
    let (n, s, r) = timed(|| bench::argmax_dense(c, g, m));
    bench_line("argmax_dense", n, s, r.ok(), None);
    deepest = deepest.max(s);
    let (n, s, r) = timed(|| bench::top_k(c, g, m, 3, 0.05));
    bench_line("top_k3", n, s, r.ok().and_then(|v| v.first().map(|rg| rg.goal)), None);
    deepest = deepest.max(s);
    let (n, s, r) = timed(|| bench::entropy(c, g, m));
    bench_line("entropy", n, s, None, r.ok().map(f32::to_bits));
    deepest.max(s)
}

#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    Line::new("HARDFAULT pc").bits(frame.pc()).send();
    out::exit(false)
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    let mut l = Line::new("PANIC");
    if let Some(loc) = info.location() {
        l.text(" ").text(loc.file()).dec(loc.line() as u64);
    }
    l.send();
    out::exit(false)
}
