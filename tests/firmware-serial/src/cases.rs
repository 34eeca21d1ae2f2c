//! The fault cases of issue 38, item 4, each made byte for byte by the proxy (or, for the
//! host restarts, by a raw connection that stops part way): the case's own request either
//! comes back bit-identical to the local reply or fails with the driver's clear error, never
//! with a wrong goal; the next good request is served; and the device counted what it could
//! not read. Nothing here depends on timing but the driver's own timeouts, whose outcome (a
//! second sending) is the same whenever they fire.

use std::io::Write;
use std::net::TcpStream;

use lingo_core::wire::serial::{self, Counters, MAX_REQUEST_FRAME_BYTES};
use lingo_runtime::serial::{Device, DeviceError, DeviceOptions, DriverStats, local_reply};

use crate::proxy::{Fault, Proxy};
use crate::requests::{Size, generated};

/// How long the driver waits for each sending in the 64 KB case.
const HUGE_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// What a case's own request must come to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    /// The local reply, bit for bit, after the driver's retries.
    Reply,
    /// The driver's `NoReply` error.
    NoReply,
}

/// Which of the device's counters the case must raise, and by how much.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Counted {
    /// Frames that failed their CRC or COBS decoding.
    Damaged(u32),
    /// Runs longer than the largest frame.
    TooLong(u32),
    /// None: the damage was on the way back, which the driver counts.
    Nothing,
    /// The device restarted: its counters start again.
    Restarted,
}

/// How the case damages the link.
#[derive(Clone, Copy, Debug)]
enum Damage {
    /// The proxy damages the next frame.
    Proxy(Fault),
    /// A host sends half a request frame and goes away; a new host connects.
    HostRestartMidFrame,
    /// A host sends a whole request and goes away before the reply; a new host connects.
    HostRestartBeforeReply,
}

struct Case {
    name: &'static str,
    damage: Damage,
    outcome: Outcome,
    counted: Counted,
}

/// The cases, in the order they run.
fn cases(retries: u32) -> Vec<Case> {
    use Counted::*;
    use Damage::*;
    let c = |name, damage, outcome, counted| Case { name, damage, outcome, counted };
    vec![
        c("corrupted byte, host to device", Proxy(Fault::UpCorrupt), Outcome::Reply, Damaged(1)),
        c("dropped byte, host to device", Proxy(Fault::UpDrop), Outcome::Reply, Damaged(1)),
        c("frame cut in half, host to device", Proxy(Fault::UpCut), Outcome::Reply, Damaged(1)),
        c("two frames glued, host to device", Proxy(Fault::UpGlue), Outcome::Reply, Damaged(1)),
        c("a 64 KB frame, host to device", Proxy(Fault::UpHuge), Outcome::Reply, TooLong(1)),
        c("corrupted byte, device to host", Proxy(Fault::DownCorrupt), Outcome::Reply, Nothing),
        c("dropped byte, device to host", Proxy(Fault::DownDrop), Outcome::Reply, Nothing),
        c("frame cut in half, device to host", Proxy(Fault::DownCut), Outcome::Reply, Nothing),
        c("two frames glued, device to host", Proxy(Fault::DownGlue), Outcome::Reply, Nothing),
        c("a 64 KB frame, device to host", Proxy(Fault::DownHuge), Outcome::Reply, Nothing),
        c("host restarted mid-frame", HostRestartMidFrame, Outcome::Reply, Damaged(1)),
        c("host restarted before the reply", HostRestartBeforeReply, Outcome::Reply, Nothing),
        c("device reset mid-reply", Proxy(Fault::DownResetMidReply), Outcome::Reply, Restarted),
        c(
            "every sending lost (the clear error)",
            Proxy(Fault::UpSwallow(retries + 1)),
            Outcome::NoReply,
            Nothing,
        ),
    ]
}

/// One case's result line, or why it failed.
pub(crate) struct CaseResult {
    pub(crate) name: &'static str,
    pub(crate) ok: Result<String, String>,
}

/// Runs every case against the device behind `proxy`; `device` is replaced when a case
/// restarts the host.
pub(crate) fn run(proxy: &Proxy, device: &mut Device, options: DeviceOptions) -> Vec<CaseResult> {
    cases(options.retries)
        .iter()
        .enumerate()
        .map(|(i, case)| CaseResult {
            name: case.name,
            ok: run_case(proxy, device, options, case, i as u64),
        })
        .collect()
}

fn errors(c: &Counters) -> u32 {
    c.crc + c.encoding
}

/// One case (module docs): its request, then the next good one, then the counters.
fn run_case(
    proxy: &Proxy,
    device: &mut Device,
    options: DeviceOptions,
    case: &Case,
    i: u64,
) -> Result<String, String> {
    let before = device.report().map_err(|e| format!("report before: {e}"))?.counters;
    let mut stats = device.stats();
    let request = generated(0xFA17, i, Size::Small);
    let result = match case.damage {
        Damage::Proxy(fault) => {
            proxy.arm(fault);
            // 64 KB reach the device in about 3.5 s under QEMU (5.7 s at 115,200 baud): the
            // driver waits that long for the refusal before it sends again.
            if fault == Fault::UpHuge {
                device.set_options(DeviceOptions { timeout: HUGE_WAIT, ..options });
            }
            let got = device.serve_bytes(&request);
            device.set_options(options);
            got
        }
        Damage::HostRestartMidFrame | Damage::HostRestartBeforeReply => {
            restart_host(proxy, &request, matches!(case.damage, Damage::HostRestartMidFrame))?;
            *device =
                Device::connect_tcp(&proxy.addr, options).map_err(|e| format!("reconnect: {e}"))?;
            stats = DriverStats::default();
            device.serve_bytes(&request)
        }
    };
    if proxy.armed() != Fault::None {
        proxy.arm(Fault::None);
        return Err("the proxy never met the frame to damage".into());
    }
    let said = outcome(case.outcome, &request, result)?;
    // The next good frame is served.
    let next = generated(0xFA17, 1000 + i, Size::Small);
    match device.serve_bytes(&next) {
        Ok(r) if r == local_reply(&next) => {}
        Ok(_) => return Err("the next request's reply differs from the local one".into()),
        Err(e) => return Err(format!("the next request failed: {e}")),
    }
    let after = device.report().map_err(|e| format!("report after: {e}"))?.counters;
    let counted = check_counted(case.counted, &before, &after)?;
    Ok(format!("{said}; {counted}; driver: {}", delta(&stats, &device.stats())))
}

/// Checks the case's own result against what it must come to.
fn outcome(
    want: Outcome,
    request: &[u8],
    got: Result<Vec<u8>, DeviceError>,
) -> Result<String, String> {
    match (want, got) {
        (Outcome::Reply, Ok(r)) if r == local_reply(request) => Ok("reply bit-identical".into()),
        (_, Ok(_)) => Err("A WRONG REPLY: it differs from the local one".into()),
        (Outcome::NoReply, Err(e @ DeviceError::NoReply { .. })) => Ok(format!("error: {e}")),
        (_, Err(e)) => Err(format!("unexpected error: {e}")),
    }
}

/// Checks the device's counters against the case's.
fn check_counted(want: Counted, before: &Counters, after: &Counters) -> Result<String, String> {
    let (damaged, too_long) = (errors(after) - errors(before), after.too_long - before.too_long);
    match want {
        Counted::Restarted if after.frames < before.frames => {
            Ok(format!("device restarted ({} frames since)", after.frames))
        }
        Counted::Restarted => Err("the device's counters did not start again".into()),
        Counted::Damaged(n) if damaged == n && too_long == 0 => {
            Ok(format!("device counted {n} damaged"))
        }
        Counted::TooLong(n) if too_long == n && damaged == 0 => {
            Ok(format!("device counted {n} too long"))
        }
        Counted::Nothing if damaged == 0 && too_long == 0 => Ok("device counted nothing".into()),
        _ => Err(format!("device counters: {damaged} damaged, {too_long} too long, not {want:?}")),
    }
}

/// A host that sends `request` (half of its frame, or all of it) and goes away.
fn restart_host(proxy: &Proxy, request: &[u8], mid_frame: bool) -> Result<(), String> {
    let mut buf = vec![0u8; MAX_REQUEST_FRAME_BYTES];
    let frame = serial::frame_bytes(request, &mut buf).map_err(|e| e.to_string())?;
    let cut = if mid_frame { frame.len() / 2 } else { frame.len() };
    let mut host = TcpStream::connect(&proxy.addr).map_err(|e| e.to_string())?;
    host.write_all(&[0]).and_then(|()| host.write_all(&frame[..cut])).map_err(|e| e.to_string())?;
    host.flush().map_err(|e| e.to_string())
    // Dropped here: the host is gone.
}

/// What the driver saw during a case, as a few numbers.
fn delta(a: &DriverStats, b: &DriverStats) -> String {
    format!(
        "{} resent, {} timeouts, {} bad frames, {} refused, {} resets, {} stale",
        b.resent - a.resent,
        b.timeouts - a.timeouts,
        b.bad_frames - a.bad_frames,
        b.refused - a.refused,
        b.resets - a.resets,
        b.stale - a.stale
    )
}
