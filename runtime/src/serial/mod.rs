//! The host driver of a serial goal-search device: lingo-runtime sends a goal search to a
//! microcontroller that runs lingo-core (tests/firmware's serving image, or any firmware that
//! speaks the serial link of docs/contracts/wire-format.md) instead of running it locally, and
//! gets the reply that `lingo_core::wire::serve` would give here, bit for bit.
//!
//! The link is a byte stream: a TCP address (QEMU's UART backend, a serial-to-TCP bridge) or a
//! character device already set to raw mode. The driver is stop-and-wait: it sends one frame
//! (after a delimiter, which ends any partial frame the device holds) and waits for the reply
//! with the request's id, up to [`DeviceOptions::timeout`]; it sends the frame again after a
//! timeout, a report that the frame could not be read, or the device's boot report (the
//! request was lost), up to [`DeviceOptions::retries`] times, and then fails with
//! [`DeviceError::NoReply`]. Frames that fail their CRC are dropped and counted
//! ([`DriverStats`]); replies to other requests are dropped. After any exchange that was not
//! clean, and when it connects, the driver syncs: it asks for a report with a fresh nonce and
//! drops everything before it, so that no reply to an earlier request is ever taken for a later
//! one. A goal comes back only in a frame whose CRC holds, decoded and validated, with the
//! request's id: a wrong goal would need a damaged frame whose CRC-32C still matches.
//!
//! ```no_run
//! use lingo_core::{Combination, Grid, Mixture, Point, PolarComponent, SearchOptions};
//! use lingo_runtime::serial::{Device, DeviceOptions};
//!
//! let right = PolarComponent::new(Point::new(0.3, 0.25), 0.0, 0.12, 0.03, 0.0, 8.0)?;
//! let comb = Combination::from_steps(&[Mixture::from_components(&[right])?])?;
//! let mut device = Device::connect_tcp("127.0.0.1:4567", DeviceOptions::default())?;
//! let found = device.goal_search(&comb, &Grid::default(), None, &SearchOptions::GOAL_ONLY)?;
//! println!("goal {:?}", found.goal.point);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod link;

use std::fmt;
use std::io;
use std::net::ToSocketAddrs;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use lingo_core::status::Status;
use lingo_core::wire::serial::{
    self, DELIMITER, Incoming, LinkStatus, MAX_REPLY_FRAME_BYTES, MAX_REQUEST_FRAME_BYTES, Report,
};
use lingo_core::wire::{self, ErrorCode, GoalReply, GoalRequest, WireError};
use lingo_core::{Combination, GoalSearch, Grid, PlacementMask, SearchOptions};

use link::Link;

/// How long the driver waits and how often it tries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DeviceOptions {
    /// How long to wait for the reply to one sending of a frame (and to connect).
    pub timeout: Duration,
    /// How many times a frame is sent again after the first sending.
    pub retries: u32,
}

impl Default for DeviceOptions {
    /// 2 s per try, 3 retries: a Cortex-M4F at 100 MHz answers the largest top-3 + entropy
    /// search well within the first.
    fn default() -> Self {
        DeviceOptions { timeout: Duration::from_secs(2), retries: 3 }
    }
}

/// Why a sending got no reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Cause {
    /// Nothing came back in time (or only frames that failed their CRC).
    Timeout,
    /// The device reported that it could not read the frame.
    Refused(LinkStatus),
    /// The device restarted and lost the request.
    DeviceReset,
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::Timeout => f.write_str("no reply within the timeout"),
            Cause::Refused(s) => write!(f, "the device could not read the frame ({})", s.status()),
            Cause::DeviceReset => f.write_str("the device restarted"),
        }
    }
}

/// What went wrong with a goal search on the device.
#[derive(Debug)]
#[non_exhaustive]
pub enum DeviceError {
    /// The link could not be opened, or it broke (the device's end closed, a write failed).
    Unreachable(io::Error),
    /// No valid reply to the request after every try.
    NoReply {
        /// How many times the frame was sent.
        attempts: u32,
        /// Why the last sending got no reply.
        last: Cause,
    },
    /// The request cannot be encoded (a value its type does not allow).
    Request(WireError),
    /// The device sent a frame whose CRC holds but that is not a valid reply or report (a
    /// device of another wire version, or a bug).
    Protocol(WireError),
    /// The device answered with an error code: the request itself has no goal.
    Refused(ErrorCode),
}

impl DeviceError {
    /// The error's row in the status table.
    pub fn status(&self) -> Status {
        match self {
            DeviceError::Unreachable(_) => Status::DeviceUnreachable,
            DeviceError::NoReply { .. } => Status::DeviceTimeout,
            DeviceError::Request(e) | DeviceError::Protocol(e) => ErrorCode::from(*e).status(),
            DeviceError::Refused(code) => code.status(),
        }
    }
}

impl fmt::Display for DeviceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceError::Unreachable(e) => write!(f, "serial device unreachable: {e}"),
            DeviceError::NoReply { attempts, last } => write!(
                f,
                "no valid reply from the serial device after {attempts} tries (the last: {last})"
            ),
            DeviceError::Request(e) => write!(f, "request cannot be sent: {e}"),
            DeviceError::Protocol(e) => write!(f, "the serial device sent an invalid frame: {e}"),
            DeviceError::Refused(code) => write!(f, "the serial device answered {}", code.status()),
        }
    }
}

impl std::error::Error for DeviceError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            DeviceError::Unreachable(e) => Some(e),
            DeviceError::Request(e) | DeviceError::Protocol(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for DeviceError {
    fn from(e: io::Error) -> Self {
        DeviceError::Unreachable(e)
    }
}

/// What the driver has seen since it connected.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DriverStats {
    /// Requests answered (error replies included).
    pub replies: u64,
    /// Frames sent again.
    pub resent: u64,
    /// Sendings that got no reply in time.
    pub timeouts: u64,
    /// Frames received that failed their COBS decoding or CRC, or ran too long.
    pub bad_frames: u64,
    /// Replies to other requests, and reports older than a sync, dropped.
    pub stale: u64,
    /// Reports that the device could not read a frame.
    pub refused: u64,
    /// Boot reports: the device restarted.
    pub resets: u64,
    /// Syncs (a report request and everything before its report dropped).
    pub syncs: u64,
}

/// Which reply answers the request in flight.
#[derive(Clone, Copy, Debug)]
enum Expect {
    /// The reply with this request id.
    Id(u32),
    /// A request whose id cannot be read is answered with id 0.
    Unreadable,
}

impl Expect {
    fn of(request: &[u8]) -> Expect {
        wire::request_id_of(request).map_or(Expect::Unreadable, Expect::Id)
    }

    fn matches(self, id: u32) -> bool {
        match self {
            Expect::Id(want) => id == want,
            Expect::Unreadable => id == 0,
        }
    }
}

/// A connection to one device.
pub struct Device {
    link: Link,
    options: DeviceOptions,
    /// The frame being received.
    frame: Vec<u8>,
    overflow: bool,
    stats: DriverStats,
    /// An earlier exchange may have left a reply on its way: sync before the next.
    dirty: bool,
    next_id: u32,
    next_nonce: u32,
}

impl Device {
    /// Connects over TCP and syncs.
    pub fn connect_tcp(
        addr: impl ToSocketAddrs,
        options: DeviceOptions,
    ) -> Result<Device, DeviceError> {
        Device::start(Link::tcp(addr, options.timeout)?, options)
    }

    /// Opens a character device (set to raw mode and its baud rate beforehand) and syncs.
    pub fn open_path(
        path: impl AsRef<Path>,
        options: DeviceOptions,
    ) -> Result<Device, DeviceError> {
        Device::start(Link::path(path.as_ref())?, options)
    }

    /// Any byte stream: `reader` is read on a thread of the driver's own, `writer` written.
    pub fn from_stream(
        reader: impl io::Read + Send + 'static,
        writer: impl io::Write + Send + 'static,
        options: DeviceOptions,
    ) -> Result<Device, DeviceError> {
        Device::start(Link::spawn(reader, Box::new(writer), None), options)
    }

    fn start(link: Link, options: DeviceOptions) -> Result<Device, DeviceError> {
        // Ids and nonces start somewhere different for every connection, so that a reply meant
        // for an earlier host process is not this one's even before the first sync.
        let seed = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
            ^ (u64::from(std::process::id()) << 32);
        let mut device = Device {
            link,
            options,
            frame: Vec::with_capacity(MAX_REPLY_FRAME_BYTES),
            overflow: false,
            stats: DriverStats::default(),
            dirty: true,
            next_id: (seed as u32) | 1,
            next_nonce: ((seed >> 32) as u32) | 1,
        };
        device.sync()?;
        Ok(device)
    }

    /// The timeout and retries from now on (a caller that knows the next frame is slow to
    /// arrive, such as one behind a long run of bytes on a slow line, waits longer for it).
    pub fn set_options(&mut self, options: DeviceOptions) {
        self.options = options;
    }

    /// The timeout and retries in use.
    pub fn options(&self) -> DeviceOptions {
        self.options
    }

    /// What the driver has seen so far.
    pub fn stats(&self) -> DriverStats {
        self.stats
    }

    /// The goal search of `lingo_core::goal_search`, run on the device: the same goal,
    /// alternatives and entropy bits as `wire::serve` on this host. The request gets the
    /// driver's next id.
    pub fn goal_search(
        &mut self,
        comb: &Combination,
        grid: &Grid,
        mask: Option<&PlacementMask>,
        options: &SearchOptions,
    ) -> Result<GoalSearch, DeviceError> {
        if options.top_k > usize::from(u8::MAX) {
            return Err(DeviceError::Request(WireError::TooManyGoals));
        }
        let request = GoalRequest {
            request_id: self.take_id(),
            grid: *grid,
            mask: mask.cloned(),
            combination: comb.clone(),
            top_k: options.top_k as u8,
            min_separation: options.min_separation,
            with_entropy: options.entropy,
        };
        match self.serve(&request)?.result {
            Ok(a) => {
                Ok(GoalSearch { goal: a.goal, alternatives: a.alternatives, entropy: a.entropy })
            }
            Err(code) => Err(DeviceError::Refused(code)),
        }
    }

    /// The device's reply to `request` (its own id kept).
    pub fn serve(&mut self, request: &GoalRequest) -> Result<GoalReply, DeviceError> {
        let mut buf = vec![0u8; MAX_REQUEST_FRAME_BYTES];
        let frame = serial::frame_request(request, &mut buf).map_err(DeviceError::Request)?;
        let frame = frame.to_vec();
        self.exchange(&frame, Expect::Id(request.request_id))
    }

    /// The device's reply to a request's wire bytes, whatever they are (a broken request gets
    /// `wire::serve`'s error reply), as the reply's wire bytes.
    pub fn serve_bytes(&mut self, request: &[u8]) -> Result<Vec<u8>, DeviceError> {
        let mut buf = vec![0u8; MAX_REQUEST_FRAME_BYTES.max(request.len() * 2 + 8)];
        let frame = serial::frame_bytes(request, &mut buf).map_err(DeviceError::Request)?.to_vec();
        let reply = self.exchange(&frame, Expect::of(request))?;
        let mut out = vec![0u8; wire::MAX_REPLY_BYTES];
        let n = wire::encode_reply(&reply, &mut out).map_err(DeviceError::Protocol)?.len();
        out.truncate(n);
        Ok(out)
    }

    /// The device's counters, through a sync.
    pub fn report(&mut self) -> Result<Report, DeviceError> {
        self.sync()
    }

    fn take_id(&mut self) -> u32 {
        let id = self.next_id;
        self.next_id = self.next_id.wrapping_add(1).max(1);
        id
    }

    /// Sends `frame` until the reply that `expect` names comes back (module docs).
    fn exchange(&mut self, frame: &[u8], expect: Expect) -> Result<GoalReply, DeviceError> {
        if self.dirty {
            self.sync()?;
        }
        let mut last = Cause::Timeout;
        let attempts = self.options.retries + 1;
        for attempt in 0..attempts {
            if attempt > 0 {
                self.stats.resent += 1;
                // A reply to an earlier sending may still come: sync before the next exchange.
                self.dirty = true;
            }
            self.send(frame)?;
            let deadline = Instant::now() + self.options.timeout;
            last = loop {
                let Some(incoming) = self.next_incoming(deadline)? else {
                    self.stats.timeouts += 1;
                    break Cause::Timeout;
                };
                match incoming {
                    Incoming::Reply(r) if expect.matches(r.request_id) => {
                        self.stats.replies += 1;
                        return Ok(r);
                    }
                    Incoming::Reply(_) => self.stats.stale += 1,
                    Incoming::Report(r) => match r.status {
                        Some(LinkStatus::DeviceReset) => {
                            self.stats.resets += 1;
                            break Cause::DeviceReset;
                        }
                        Some(s) => {
                            self.stats.refused += 1;
                            break Cause::Refused(s);
                        }
                        // An answer to an earlier sync.
                        None => self.stats.stale += 1,
                    },
                }
            };
        }
        self.dirty = true;
        Err(DeviceError::NoReply { attempts, last })
    }

    /// Asks for a report with a fresh nonce and drops everything that comes before it.
    fn sync(&mut self) -> Result<Report, DeviceError> {
        self.stats.syncs += 1;
        let attempts = self.options.retries + 1;
        let mut last = Cause::Timeout;
        for _ in 0..attempts {
            let nonce = self.next_nonce;
            self.next_nonce = self.next_nonce.wrapping_add(1).max(1);
            let mut buf = [0u8; 16];
            let frame =
                serial::frame_report_request(nonce, &mut buf).map_err(DeviceError::Request)?;
            let frame = frame.to_vec();
            self.send(&frame)?;
            let deadline = Instant::now() + self.options.timeout;
            last = loop {
                match self.next_incoming(deadline)? {
                    None => {
                        self.stats.timeouts += 1;
                        break Cause::Timeout;
                    }
                    Some(Incoming::Report(r)) if r.nonce == nonce && r.status.is_none() => {
                        self.dirty = false;
                        return Ok(r);
                    }
                    Some(Incoming::Report(r)) if r.status == Some(LinkStatus::DeviceReset) => {
                        self.stats.resets += 1;
                        break Cause::DeviceReset;
                    }
                    Some(Incoming::Report(r)) if r.status.is_some() => {
                        self.stats.refused += 1;
                    }
                    Some(_) => self.stats.stale += 1,
                }
            };
        }
        Err(DeviceError::NoReply { attempts, last })
    }

    /// Writes a delimiter (ending any partial frame on the device) and the frame.
    fn send(&mut self, frame: &[u8]) -> Result<(), DeviceError> {
        self.link.send(&[DELIMITER])?;
        self.link.send(frame)?;
        Ok(())
    }

    /// The next frame from the device that opens and decodes, before `deadline`; frames that
    /// do not open are counted and dropped.
    fn next_incoming(&mut self, deadline: Instant) -> Result<Option<Incoming>, DeviceError> {
        loop {
            let Some(bytes) = self.link.recv(deadline)? else { return Ok(None) };
            for (i, &b) in bytes.iter().enumerate() {
                if b != DELIMITER {
                    if self.frame.len() < MAX_REPLY_FRAME_BYTES {
                        self.frame.push(b);
                    } else {
                        self.overflow = true;
                    }
                    continue;
                }
                let (overflow, empty) = (self.overflow, self.frame.is_empty());
                self.overflow = false;
                if empty && !overflow {
                    continue;
                }
                let mut frame = std::mem::take(&mut self.frame);
                let opened = if overflow { None } else { serial::open(&mut frame).ok() };
                let incoming = match opened {
                    None => {
                        self.stats.bad_frames += 1;
                        None
                    }
                    Some(payload) => Some(serial::decode_incoming(payload)),
                };
                frame.clear();
                self.frame = frame;
                if let Some(incoming) = incoming {
                    self.link.unread(&bytes[i + 1..]);
                    return incoming.map(Some).map_err(DeviceError::Protocol);
                }
            }
        }
    }
}

/// The local reply a device's must equal: `wire::serve` on this host.
pub fn local_reply(request: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8; wire::MAX_REPLY_BYTES];
    match wire::serve(request, &mut out) {
        Ok(r) => r.to_vec(),
        // `MAX_REPLY_BYTES` holds every reply, so this cannot happen.
        Err(_) => Vec::new(),
    }
}

#[cfg(test)]
mod tests;
