//! The fault proxy between lingo-runtime's driver and QEMU's UART socket: it passes the byte
//! stream on frame by frame and, when armed, damages the next request or reply frame in one
//! way, byte for byte, so that every fault case is made deterministically rather than waited
//! for. The driver connects to it over loopback TCP (one client at a time, a new one when the
//! "host" restarts); its own connection to QEMU stays up throughout, as a UART line would.

use std::io::{self, Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::os::unix::net::UnixStream;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use lingo_core::wire::WIRE_VERSION;
use lingo_core::wire::serial::{self, DELIMITER};

use crate::qemu::Monitor;

/// Bytes of the run without a delimiter in the "64 KB frame" cases.
pub(crate) const HUGE: usize = 64 * 1024;

/// One way to damage the next request (host to device) or reply (device to host) frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fault {
    /// No damage.
    None,
    /// Flip the bits of one byte in the middle of the next request frame.
    UpCorrupt,
    /// Drop one byte in the middle of the next request frame.
    UpDrop,
    /// Pass the first half of the next request frame only, without its delimiter.
    UpCut,
    /// Glue the next request frame to the one after it (the delimiters between them dropped).
    UpGlue,
    /// 64 KB without a delimiter just before the next request frame.
    UpHuge,
    /// Drop the next request frames entirely, this many of them.
    UpSwallow(u32),
    /// Flip one byte of the next reply frame.
    DownCorrupt,
    /// Drop one byte of the next reply frame.
    DownDrop,
    /// Pass the first half of the next reply frame only, without its delimiter.
    DownCut,
    /// Glue the next reply frame to the frame after it.
    DownGlue,
    /// 64 KB without a delimiter, then a delimiter, before the next reply frame.
    DownHuge,
    /// Pass the first half of the next reply frame, then reset the device (QEMU's
    /// `system_reset`) and drop the rest.
    DownResetMidReply,
}

/// What both directions share: the armed fault, the device's monitor, the current client.
struct Shared {
    fault: Fault,
    /// Delimiters still to drop after a glued frame.
    glue_up: u32,
    monitor: Monitor,
    /// The current client's writer (device-to-host bytes go there; dropped while none).
    client: Option<TcpStream>,
}

/// The proxy: a listening port for the driver, the link to QEMU, the armed fault.
pub(crate) struct Proxy {
    shared: Arc<Mutex<Shared>>,
    /// Where the driver connects.
    pub(crate) addr: String,
}

fn lock(shared: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    // A thread that panicked holding the lock ends the check anyway; go on with its state.
    shared.lock().unwrap_or_else(|e| e.into_inner())
}

impl Proxy {
    /// Connects to QEMU's UART socket and starts both directions.
    pub(crate) fn start(uart: UnixStream, monitor: Monitor) -> io::Result<Proxy> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        let addr = listener.local_addr()?.to_string();
        let shared =
            Arc::new(Mutex::new(Shared { fault: Fault::None, glue_up: 0, monitor, client: None }));
        let to_device = uart.try_clone()?;
        let s = Arc::clone(&shared);
        std::thread::spawn(move || accept_clients(listener, to_device, s));
        let s = Arc::clone(&shared);
        std::thread::spawn(move || downstream(uart, s));
        Ok(Proxy { shared, addr })
    }

    /// Arms `fault` for the next frame in its direction.
    pub(crate) fn arm(&self, fault: Fault) {
        lock(&self.shared).fault = fault;
    }

    /// The fault still armed (`Fault::None` once it has been applied).
    pub(crate) fn armed(&self) -> Fault {
        lock(&self.shared).fault
    }
}

/// Accepts driver connections; the newest one is the host, as when a process opens a serial
/// port that another had open: the previous connection is shut down (its driver sees the link
/// close) and whatever part of a frame it had sent stays with the device.
fn accept_clients(listener: TcpListener, to_device: UnixStream, shared: Arc<Mutex<Shared>>) {
    let mut previous: Option<std::thread::JoinHandle<()>> = None;
    for client in listener.incoming() {
        let Ok(client) = client else { continue };
        let _ = client.set_nodelay(true);
        let (Ok(writer), Ok(to_device)) = (client.try_clone(), to_device.try_clone()) else {
            continue;
        };
        if let Some(old) = lock(&shared).client.replace(writer) {
            let _ = old.shutdown(Shutdown::Both);
        }
        // The previous host's bytes, its partial frame included, reach the device before any
        // of this one's.
        if let Some(h) = previous.take() {
            let _ = h.join();
        }
        let s = Arc::clone(&shared);
        previous = Some(std::thread::spawn(move || upstream_client(client, to_device, s)));
    }
}

/// Passes one host connection's bytes to the device, frame by frame, until it closes; then
/// the part of a frame it had sent, undamaged (a host that stopped mid-frame).
fn upstream_client(mut client: TcpStream, mut to_device: UnixStream, shared: Arc<Mutex<Shared>>) {
    let mut frames = Frames::default();
    let mut buf = [0u8; 4096];
    loop {
        let n = match client.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => n,
        };
        for &b in &buf[..n] {
            let Some(frame) = frames.push(b) else { continue };
            let out = upstream(&shared, frame);
            if to_device.write_all(&out).is_err() {
                return;
            }
        }
    }
    let _ = to_device.write_all(&frames.current);
}

/// Splits a byte stream at its delimiters; each piece comes back with its delimiter.
#[derive(Default)]
struct Frames {
    current: Vec<u8>,
}

impl Frames {
    fn push(&mut self, b: u8) -> Option<Vec<u8>> {
        self.current.push(b);
        (b == DELIMITER).then(|| std::mem::take(&mut self.current))
    }
}

/// The first payload byte of a frame (its delimiter last), if it opens.
fn kind(frame: &[u8]) -> Option<u8> {
    let mut body = frame.strip_suffix(&[DELIMITER])?.to_vec();
    serial::open(&mut body).ok().and_then(|p| p.first().copied())
}

/// What goes to the device for one piece of the host's stream (a frame or a lone delimiter).
fn upstream(shared: &Mutex<Shared>, frame: Vec<u8>) -> Vec<u8> {
    let mut s = lock(shared);
    if frame == [DELIMITER] {
        if s.glue_up > 0 {
            s.glue_up -= 1;
            return Vec::new();
        }
        return frame;
    }
    if s.glue_up > 0 {
        // The second frame of a glued pair ends the glue.
        s.glue_up = 0;
    }
    if kind(&frame) != Some(WIRE_VERSION) {
        return frame;
    }
    let body = frame.len() - 1;
    let mid = body / 2;
    let (fault, out) = match s.fault {
        Fault::UpCorrupt => {
            let mut f = frame;
            f[mid] ^= 0xFF;
            if f[mid] == DELIMITER {
                f[mid] = 0x5A;
            }
            (Fault::None, f)
        }
        Fault::UpDrop => (Fault::None, [&frame[..mid], &frame[mid + 1..]].concat()),
        Fault::UpCut => (Fault::None, frame[..mid].to_vec()),
        Fault::UpGlue => {
            // This frame's delimiter, the next sending's leading one.
            s.glue_up = 1;
            (Fault::None, frame[..body].to_vec())
        }
        Fault::UpHuge => (Fault::None, [&vec![0x55u8; HUGE][..], &frame].concat()),
        Fault::UpSwallow(n) if n > 1 => (Fault::UpSwallow(n - 1), Vec::new()),
        Fault::UpSwallow(_) => (Fault::None, Vec::new()),
        other => (other, frame),
    };
    s.fault = fault;
    out
}

/// Passes the device's stream to the current client, damaging the next reply when armed.
fn downstream(mut uart: UnixStream, shared: Arc<Mutex<Shared>>) {
    let mut frames = Frames::default();
    let mut buf = [0u8; 4096];
    loop {
        let n = match uart.read(&mut buf) {
            Ok(0) | Err(_) => return,
            Ok(n) => n,
        };
        for &b in &buf[..n] {
            let Some(frame) = frames.push(b) else { continue };
            let mut s = lock(&shared);
            let out = damage_reply(&mut s, frame);
            if let Some(c) = s.client.as_mut()
                && c.write_all(&out).is_err()
            {
                s.client = None;
            }
        }
    }
}

/// The bytes that go to the host for one frame of the device's.
fn damage_reply(s: &mut Shared, frame: Vec<u8>) -> Vec<u8> {
    if kind(&frame) != Some(WIRE_VERSION) {
        return frame;
    }
    let body = frame.len() - 1;
    let mid = body / 2;
    let (fault, out) = match s.fault {
        Fault::DownCorrupt => {
            let mut f = frame;
            f[mid] = if f[mid] == 0xA5 { 0x5A } else { 0xA5 };
            (Fault::None, f)
        }
        Fault::DownDrop => (Fault::None, [&frame[..mid], &frame[mid + 1..]].concat()),
        Fault::DownCut => (Fault::None, frame[..mid].to_vec()),
        Fault::DownGlue => (Fault::None, frame[..body].to_vec()),
        Fault::DownHuge => (Fault::None, [&vec![0x42u8; HUGE][..], &[DELIMITER], &frame].concat()),
        Fault::DownResetMidReply => {
            // The whole reply is in hand; the host gets half of it, then the device restarts.
            let half = frame[..mid].to_vec();
            if let Err(e) = s.monitor.command("system_reset") {
                eprintln!("serial check: the monitor did not take system_reset: {e}");
            }
            (Fault::None, half)
        }
        other => (other, frame),
    };
    s.fault = fault;
    out
}

/// How long the check waits for QEMU's sockets to appear.
pub(crate) const CONNECT_WAIT: Duration = Duration::from_secs(20);
