//! The driver against a device made of lingo-core's own `Link` on a thread, over loopback TCP,
//! with faults made on purpose, frame by frame: every outcome is decided by the bytes the fake
//! device sends, never by which thread is faster.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::thread::JoinHandle;

use lingo_core::testing::Realistic;
use lingo_core::wire::serial::{Link as DeviceLink, Receiver};
use lingo_core::wire::{MAX_REQUEST_BYTES, encode_request};
use lingo_core::{Grid, default_workspace};

use super::*;

/// What the fake device does with the n-th frame it receives (report requests included).
#[derive(Clone, Debug, PartialEq)]
enum Act {
    /// Serve it.
    Serve,
    /// Act as if it never arrived.
    Ignore,
    /// Serve it, but change one byte of the reply frame on the way.
    CorruptReply,
    /// Serve it, send the first half of the reply, then restart: a delimiter and the boot report.
    ResetMidReply,
    /// Serve it after sending 64 KB without a delimiter, then a delimiter.
    GarbageFirst,
    /// Send a reply to another request first, then serve it.
    StaleFirst,
}

/// A fake device on a loopback port; `script(n)` says what to do with frame n.
fn fake_device(script: fn(usize) -> Act) -> (String, JoinHandle<()>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let handle = std::thread::spawn(move || {
        let Ok((mut s, _)) = listener.accept() else { return };
        run_device(&mut s, script);
    });
    (addr, handle)
}

fn run_device(s: &mut TcpStream, script: fn(usize) -> Act) {
    let mut link = DeviceLink::new();
    let mut rx = vec![0u8; lingo_core::wire::serial::MAX_REQUEST_FRAME_BYTES];
    let mut receiver = Receiver::new(&mut rx);
    let mut n = 0;
    let mut byte = [0u8; 1];
    while s.read_exact(&mut byte).is_ok() {
        let Some(got) = receiver.push(byte[0]) else { continue };
        let act = script(n);
        n += 1;
        if act == Act::Ignore {
            continue;
        }
        let mut out = [0u8; MAX_REPLY_FRAME_BYTES];
        let frame = link.serve(got, &mut out).unwrap().to_vec();
        let sent = match act {
            Act::CorruptReply => {
                let mut f = frame.clone();
                f[3] ^= 0x20;
                f
            }
            Act::ResetMidReply => {
                let mut f = frame[..frame.len() / 2].to_vec();
                f.push(0);
                let mut boot = [0u8; MAX_REPLY_FRAME_BYTES];
                f.extend_from_slice(DeviceLink::new().boot_report(&mut boot).unwrap());
                f
            }
            Act::GarbageFirst => [&vec![0x42u8; 65_536][..], &[0], &frame].concat(),
            Act::StaleFirst => {
                let stale = GoalReply { request_id: 0xABCD, result: Err(ErrorCode::ZeroDensity) };
                let mut b = [0u8; MAX_REPLY_FRAME_BYTES];
                [serial::frame_reply(&stale, &mut b).unwrap(), &frame[..]].concat()
            }
            _ => frame,
        };
        if s.write_all(&sent).is_err() {
            return;
        }
    }
}

fn quick() -> DeviceOptions {
    DeviceOptions { timeout: Duration::from_millis(300), retries: 3 }
}

/// Seeded realistic requests on small grids, every option.
fn requests(n: usize) -> Vec<Vec<u8>> {
    (0..n)
        .map(|i| {
            let comb = Realistic::new(1 + i % 3, 1 + i % 6).combination(i as u64).unwrap();
            let req = GoalRequest {
                request_id: i as u32 + 1,
                grid: Grid::new(default_workspace(), 24 + (i % 5) as u16 * 8, 12).unwrap(),
                mask: None,
                combination: comb,
                top_k: (i % 4) as u8,
                min_separation: 0.05,
                with_entropy: i % 2 == 0,
            };
            let mut buf = vec![0u8; MAX_REQUEST_BYTES];
            encode_request(&req, &mut buf).unwrap().to_vec()
        })
        .collect()
}

#[test]
fn replies_are_the_local_ones_bit_for_bit() {
    let (addr, _device) = fake_device(|_| Act::Serve);
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let mut broken = requests(3);
    broken[0][0] = 9;
    broken[1].truncate(10);
    broken[2].push(0);
    for r in requests(40).iter().chain(broken.iter()) {
        assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    }
    let s = d.stats();
    assert_eq!((s.replies, s.resent, s.bad_frames, s.stale), (43, 0, 0, 0));
}

#[test]
fn goal_search_is_lingo_core_s() {
    let (addr, _device) = fake_device(|_| Act::Serve);
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let comb = Realistic::new(3, 7).combination(5).unwrap();
    let grid = Grid::new(default_workspace(), 64, 32).unwrap();
    let options = SearchOptions { top_k: 3, min_separation: 0.05, entropy: true };
    let here = lingo_core::goal_search(&comb, &grid, None, &options).unwrap();
    assert_eq!(d.goal_search(&comb, &grid, None, &options).unwrap(), here);
    let blocked = PlacementMask::new(lingo_core::Vector::new(2.0, 2.0), true, &[]).unwrap();
    let e = d.goal_search(&comb, &grid, Some(&blocked), &options).unwrap_err();
    assert!(matches!(e, DeviceError::Refused(ErrorCode::NoFeasibleCell)), "{e}");
    assert_eq!(e.status(), Status::NoFeasibleCell);
}

#[test]
fn a_lost_frame_is_sent_again() {
    // Frame 0 is the connect's sync; frame 1 the first request, which never arrives.
    let (addr, _device) = fake_device(|n| if n == 1 { Act::Ignore } else { Act::Serve });
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let r = &requests(1)[0];
    assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    let s = d.stats();
    assert_eq!((s.timeouts, s.resent), (1, 1));
    // The next exchange syncs first (the lost sending might still have been answered).
    assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    assert_eq!(d.stats().syncs, 2);
}

#[test]
fn a_damaged_reply_is_dropped_and_the_request_sent_again() {
    let (addr, _device) = fake_device(|n| if n == 1 { Act::CorruptReply } else { Act::Serve });
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let r = &requests(2)[1];
    assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    let s = d.stats();
    assert_eq!((s.bad_frames, s.timeouts, s.resent), (1, 1, 1));
}

#[test]
fn a_reset_mid_reply_is_seen_and_the_request_sent_again() {
    let (addr, _device) = fake_device(|n| if n == 1 { Act::ResetMidReply } else { Act::Serve });
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let r = &requests(3)[2];
    assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    let s = d.stats();
    assert_eq!((s.bad_frames, s.resets, s.resent, s.timeouts), (1, 1, 1, 0));
}

#[test]
fn garbage_and_stale_replies_are_dropped() {
    let (addr, _device) = fake_device(|n| match n {
        1 => Act::GarbageFirst,
        2 => Act::StaleFirst,
        _ => Act::Serve,
    });
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    for r in &requests(3) {
        assert_eq!(d.serve_bytes(r).unwrap(), local_reply(r));
    }
    let s = d.stats();
    assert_eq!((s.bad_frames, s.stale, s.resent), (1, 1, 0));
}

#[test]
fn a_silent_device_gives_a_clear_error() {
    // The sync at connect is answered, nothing after it.
    let (addr, _device) = fake_device(|n| if n == 0 { Act::Serve } else { Act::Ignore });
    let mut d = Device::connect_tcp(&addr, quick()).unwrap();
    let e = d.serve_bytes(&requests(1)[0]).unwrap_err();
    assert!(matches!(e, DeviceError::NoReply { attempts: 4, last: Cause::Timeout }), "{e}");
    assert_eq!(e.status(), Status::DeviceTimeout);
    assert_eq!(
        e.to_string(),
        "no valid reply from the serial device after 4 tries (the last: no reply within the timeout)"
    );
}

#[test]
fn a_closed_link_and_no_device_are_unreachable() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    drop(listener);
    let e = Device::connect_tcp(addr, quick()).map(|_| ()).unwrap_err();
    assert_eq!(e.status(), Status::DeviceUnreachable);
    // A device that hangs up after the sync.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    let device = std::thread::spawn(move || {
        let (mut s, _) = listener.accept().unwrap();
        let mut link = DeviceLink::new();
        let mut rx = vec![0u8; 64];
        let mut receiver = Receiver::new(&mut rx);
        let mut byte = [0u8; 1];
        while s.read_exact(&mut byte).is_ok() {
            if let Some(got) = receiver.push(byte[0]) {
                let mut out = [0u8; MAX_REPLY_FRAME_BYTES];
                s.write_all(link.serve(got, &mut out).unwrap()).unwrap();
                return;
            }
        }
    });
    let mut d = Device::connect_tcp(addr, quick()).unwrap();
    device.join().unwrap();
    let e = d.serve_bytes(&requests(1)[0]).unwrap_err();
    assert!(matches!(e, DeviceError::Unreachable(_)), "{e}");
}
