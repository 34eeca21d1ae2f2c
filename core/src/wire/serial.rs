//! The serial link: the wire format's messages over a byte stream (a UART, or a TCP socket to
//! an emulator's UART), each in one COBS frame with a CRC-32C, and the link's own reports
//! (docs/contracts/wire-format.md, "The serial link").
//!
//! A frame is the COBS encoding of a payload followed by the CRC-32C of the payload (4 bytes,
//! little-endian), then the delimiter `0x00`, which COBS keeps out of the frame itself. The
//! payload is one message: a [`GoalRequest`] from the host, a [`GoalReply`] from the device
//! (both with their version byte and request id, exactly as `wire::encode_request` and
//! `wire::encode_reply` write them), or a link report ([`REPORT_TAG`]): the device's answer to
//! a frame it could not read, its boot announcement, or its answer to the host's report
//! request. Frames are written with postcard's `Cobs` and `CrcModifier` flavors and read with
//! the COBS decoder postcard's `from_bytes_cobs` uses and the same CRC.
//!
//! The device side is [`Receiver`] (bytes in, frames out, at most [`MAX_REQUEST_FRAME_BYTES`]
//! held) and [`Link::serve`] (a frame in, the framed reply or report out, counted in
//! [`Counters`]); neither allocates. The host side is [`frame_request`], [`open`] and
//! [`decode_incoming`]; lingo-runtime's driver (feature `serial`) adds the timeout and retry.
//!
//! ```
//! use lingo_core::wire::serial::{self, Incoming, Link, Received, Receiver};
//! use lingo_core::wire::GoalRequest;
//! use lingo_core::{Combination, Grid, Mixture, Point, PolarComponent};
//!
//! let right = PolarComponent::new(Point::new(0.3, 0.25), 0.0, 0.12, 0.03, 0.0, 8.0)?;
//! let request = GoalRequest {
//!     request_id: 7,
//!     grid: Grid::new(lingo_core::default_workspace(), 64, 32)?,
//!     mask: None,
//!     combination: Combination::from_steps(&[Mixture::from_components(&[right])?])?,
//!     top_k: 0,
//!     min_separation: 0.0,
//!     with_entropy: false,
//! };
//! // The host frames the request.
//! let mut out = [0u8; serial::MAX_REQUEST_FRAME_BYTES];
//! let frame = serial::frame_request(&request, &mut out)?.to_vec();
//!
//! // The device reads it byte by byte and answers.
//! let (mut rx_buf, mut reply_buf) =
//!     ([0u8; serial::MAX_REQUEST_FRAME_BYTES], [0u8; serial::MAX_REPLY_FRAME_BYTES]);
//! let (mut receiver, mut link) = (Receiver::new(&mut rx_buf), Link::new());
//! let mut answer = None;
//! for &byte in &frame {
//!     if let Some(received) = receiver.push(byte) {
//!         answer = Some(link.serve(received, &mut reply_buf)?.to_vec());
//!     }
//! }
//!
//! // The host opens the reply's frame (without its delimiter) and decodes it.
//! let mut reply = answer.unwrap();
//! let n = reply.len() - 1;
//! match serial::decode_incoming(serial::open(&mut reply[..n])?)? {
//!     Incoming::Reply(r) => assert_eq!(r.request_id, 7),
//!     Incoming::Report(r) => panic!("a report: {r:?}"),
//! }
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```

use crc::{CRC_32_ISCSI, Crc, NoTable};
use postcard::ser_flavors::crc::CrcModifier;
use postcard::ser_flavors::{Cobs, Slice};
use serde::{Deserialize, Serialize};

use super::{
    Framed, GoalReply, GoalRequest, MAX_REPLY_BYTES, MAX_REQUEST_BYTES, WIRE_VERSION, WireError,
    decode_and_respond_in, decode_reply, refused_reply, ser_error,
};
use crate::mixture::Prepared;
use crate::status::Status;

/// The byte between frames. COBS keeps it out of every frame.
pub const DELIMITER: u8 = 0x00;

/// The first byte of a link report's payload, and of the host's report request: a value no
/// wire version takes (those are 1..=127), so one byte tells a report from a message.
pub const REPORT_TAG: u8 = 0xF1;

/// Bytes of a frame's CRC.
pub const CRC_BYTES: usize = 4;

/// The frames' CRC: CRC-32C (Castagnoli; the crc crate's `CRC_32_ISCSI`: polynomial
/// 0x1EDC6F41, reflected, initial and final value 0xFFFFFFFF), over the payload, stored
/// little-endian after it.
pub static CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

/// The largest COBS encoding of `n` bytes (without the delimiter): one code byte per 254 data
/// bytes and one more, as postcard's `max_encoding_length`.
const fn cobs_len(n: usize) -> usize {
    n + n / 254 + 1
}

/// The largest link report payload: tag, nonce, status and five counters (varints).
pub const MAX_REPORT_BYTES: usize = 1 + 5 + 1 + 5 * 5;

/// The largest frame a device receives, its delimiter included: a request of
/// [`MAX_REQUEST_BYTES`] and its CRC, COBS-encoded. A receiver that holds this many bytes
/// reads every valid request; a longer run of bytes without a delimiter is [`Received::TooLong`].
pub const MAX_REQUEST_FRAME_BYTES: usize = cobs_len(MAX_REQUEST_BYTES + CRC_BYTES) + 1;

/// The largest frame a device sends, its delimiter included: a reply or a report.
pub const MAX_REPLY_FRAME_BYTES: usize = cobs_len(
    if MAX_REPLY_BYTES > MAX_REPORT_BYTES { MAX_REPLY_BYTES } else { MAX_REPORT_BYTES } + CRC_BYTES,
) + 1;

/// Why a frame could not be read, or that the device restarted: the link report's status, one
/// stable byte from the status table's wire column (48..=63).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[repr(u8)]
#[non_exhaustive]
pub enum LinkStatus {
    /// The frame's CRC does not match its bytes.
    FrameCrc = Status::FrameCrc.wire_discriminant(),
    /// The frame is not a COBS encoding, or too short for a CRC and one byte.
    FrameEncoding = Status::FrameEncoding.wire_discriminant(),
    /// More bytes than [`MAX_REQUEST_FRAME_BYTES`] came before a delimiter.
    FrameTooLong = Status::FrameTooLong.wire_discriminant(),
    /// The device (re)started (its boot report); a request in flight was lost.
    DeviceReset = Status::DeviceReset.wire_discriminant(),
}

impl LinkStatus {
    /// Every status, in numeric order.
    pub const ALL: [LinkStatus; 4] = [
        LinkStatus::FrameCrc,
        LinkStatus::FrameEncoding,
        LinkStatus::FrameTooLong,
        LinkStatus::DeviceReset,
    ];

    /// The byte in a report.
    pub const fn as_u8(self) -> u8 {
        self as u8
    }

    /// The status for `byte`, if the link defines one.
    pub fn from_u8(byte: u8) -> Option<LinkStatus> {
        LinkStatus::ALL.iter().copied().find(|s| s.as_u8() == byte)
    }

    /// The status's row in the one status table.
    pub const fn status(self) -> Status {
        match Status::from_wire(self as u8) {
            Some(s) => s,
            None => panic!("every link status has a row in the status table"),
        }
    }
}

impl core::fmt::Display for LinkStatus {
    /// The status table's name (`frame-crc`, ...).
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        core::fmt::Display::fmt(&self.status(), f)
    }
}

impl core::error::Error for LinkStatus {}

/// What a device has received and answered since it started; every report carries them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Counters {
    /// Frames received (non-empty runs of bytes between delimiters, too long ones included).
    pub frames: u32,
    /// Replies sent to requests (`GoalReply` frames, error replies included).
    pub served: u32,
    /// Frames whose CRC did not match.
    pub crc: u32,
    /// Frames that were not COBS encodings or too short.
    pub encoding: u32,
    /// Runs of bytes longer than [`MAX_REQUEST_FRAME_BYTES`] before a delimiter.
    pub too_long: u32,
}

/// A link report: the device's answer to a frame it could not read (`status` says why), to a
/// report request (`status` `None`, the request's `nonce` echoed), or its boot announcement
/// ([`LinkStatus::DeviceReset`], nonce 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Report {
    /// The report request's nonce, or 0 for a report nobody asked for.
    pub nonce: u32,
    /// Why the report was sent, `None` for the answer to a report request.
    pub status: Option<LinkStatus>,
    /// The device's counters after the frame it answers.
    pub counters: Counters,
}

/// A report's bytes: tag, nonce, status byte (0 for none), counters.
#[derive(Serialize, Deserialize)]
struct RawReport {
    tag: u8,
    nonce: u32,
    status: u8,
    counters: Counters,
}

/// A report request's bytes: tag and nonce.
#[derive(Serialize, Deserialize)]
struct RawReportRequest {
    tag: u8,
    nonce: u32,
}

/// [`CRC`] computed bit by bit, without its 1 KB table: the same values, for the device's side
/// ([`frame_bytes`], [`open`]), where flash is scarce and a frame is short.
static CRC_BITWISE: Crc<u32, NoTable> = Crc::<u32, NoTable>::new(&CRC_32_ISCSI);

/// `value` as one frame in `buf`: postcard's CRC flavor over its bytes inside its COBS flavor,
/// the delimiter at the end. The used part is returned.
fn frame<'b, T: Serialize + ?Sized>(
    value: &T,
    buf: &'b mut [u8],
) -> Result<&'b mut [u8], WireError> {
    let cobs = Cobs::try_new(Slice::new(buf)).map_err(ser_error)?;
    postcard::serialize_with_flavor(value, CrcModifier::new(cobs, CRC.digest())).map_err(ser_error)
}

/// A validated request as one frame (delimiter included) in `buf`; [`MAX_REQUEST_FRAME_BYTES`]
/// always suffice. The request goes straight into the flavors, with no copy of its bytes
/// (a host's function: a device frames replies).
pub fn frame_request<'b>(req: &GoalRequest, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    req.validate()?;
    frame(&Framed { version: WIRE_VERSION, body: req }, buf)
}

/// A validated reply as one frame (delimiter included) in `buf`; [`MAX_REPLY_FRAME_BYTES`]
/// always suffice. The reply is encoded first (`wire::encode_reply`, on the stack) and its bytes
/// framed by [`frame_bytes`]: one instance of the flavors' per-byte code serves every frame a
/// device sends, which keeps a firmware's flash small.
pub fn frame_reply<'b>(reply: &GoalReply, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    let mut bytes = [0u8; MAX_REPLY_BYTES];
    let bytes = super::encode_reply(reply, &mut bytes)?;
    frame_bytes(bytes, buf)
}

/// Any bytes as one frame's payload (delimiter included): the reply and report frames, a host
/// that holds a request's wire bytes already, a test that frames broken ones. The same bytes as
/// postcard's flavors write ([`frame_request`]), through the cobs crate's encoder and the CRC
/// without a table, which keeps the flavors' code and the table out of a device's flash.
#[inline(never)]
pub fn frame_bytes<'b>(payload: &[u8], buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    let crc = CRC_BITWISE.checksum(payload).to_le_bytes();
    let mut encoder = cobs::CobsEncoder::new(buf);
    encoder
        .push(payload)
        .and_then(|()| encoder.push(&crc))
        .map_err(|_| WireError::BufferTooSmall)?;
    let n = encoder.finalize();
    *buf.get_mut(n).ok_or(WireError::BufferTooSmall)? = DELIMITER;
    Ok(&mut buf[..=n])
}

/// A report as one frame (delimiter included) in `buf`.
pub fn frame_report<'b>(report: &Report, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
    let raw = RawReport {
        tag: REPORT_TAG,
        nonce: report.nonce,
        status: report.status.map_or(0, LinkStatus::as_u8),
        counters: report.counters,
    };
    let mut bytes = [0u8; MAX_REPORT_BYTES];
    let bytes = postcard::to_slice(&raw, &mut bytes).map_err(ser_error)?;
    frame_bytes(bytes, buf)
}

/// The host's report request as one frame (delimiter included): the device answers it with a
/// [`Report`] carrying `nonce`, after everything it received before it. A host that reads up to
/// that report knows that nothing older is still on its way (lingo-runtime's driver syncs so).
pub fn frame_report_request(nonce: u32, buf: &mut [u8]) -> Result<&mut [u8], WireError> {
    frame(&RawReportRequest { tag: REPORT_TAG, nonce }, buf)
}

/// A frame's payload, checked: COBS-decodes `frame` (the bytes between two delimiters) in
/// place and checks its CRC. `FrameEncoding` for bytes that are no COBS encoding or decode to
/// fewer than a CRC and one byte, `FrameCrc` for a CRC that does not match.
pub fn open(frame: &mut [u8]) -> Result<&[u8], LinkStatus> {
    let n = cobs::decode_in_place(frame).map_err(|_| LinkStatus::FrameEncoding)?;
    let decoded = frame.get(..n).ok_or(LinkStatus::FrameEncoding)?;
    let Some(split) = n.checked_sub(CRC_BYTES).filter(|&s| s > 0) else {
        return Err(LinkStatus::FrameEncoding);
    };
    let (payload, crc) = decoded.split_at(split);
    let crc: [u8; CRC_BYTES] = crc.try_into().map_err(|_| LinkStatus::FrameEncoding)?;
    if CRC_BITWISE.checksum(payload) == u32::from_le_bytes(crc) {
        Ok(payload)
    } else {
        Err(LinkStatus::FrameCrc)
    }
}

/// A payload a host receives: a reply or a report.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Incoming {
    /// A reply to a request, decoded and validated by `wire::decode_reply`.
    Reply(GoalReply),
    /// A link report.
    Report(Report),
}

/// Decodes a payload from [`open`]: a report when it starts with [`REPORT_TAG`], else a reply
/// (`wire::decode_reply`, with its errors).
pub fn decode_incoming(payload: &[u8]) -> Result<Incoming, WireError> {
    if payload.first() != Some(&REPORT_TAG) {
        return decode_reply(payload).map(Incoming::Reply);
    }
    let (raw, rest) = postcard::take_from_bytes::<RawReport>(payload).map_err(report_error)?;
    super::no_trailing(rest)?;
    let status = match raw.status {
        0 => None,
        b => Some(LinkStatus::from_u8(b).ok_or(WireError::UnknownErrorCode(b))?),
    };
    Ok(Incoming::Report(Report { nonce: raw.nonce, status, counters: raw.counters }))
}

/// A report's decoding error.
fn report_error(e: postcard::Error) -> WireError {
    match e {
        postcard::Error::DeserializeUnexpectedEnd => WireError::Truncated,
        _ => WireError::Malformed("not a link report"),
    }
}

/// What a [`Receiver`] has at a delimiter.
#[derive(Debug, PartialEq, Eq)]
pub enum Received<'a> {
    /// The bytes since the last delimiter (never empty), for [`open`] or [`Link::serve`].
    Frame(&'a mut [u8]),
    /// More bytes than the receiver holds came before this delimiter; they were dropped.
    TooLong,
}

/// Collects bytes into frames at each delimiter, in a buffer the caller owns (give it
/// [`MAX_REQUEST_FRAME_BYTES`] on a device). Empty frames (two delimiters in a row, or the
/// delimiter a sender puts before a frame to end a partial one) are skipped.
#[derive(Debug)]
pub struct Receiver<'b> {
    buf: &'b mut [u8],
    len: usize,
    overflow: bool,
}

impl<'b> Receiver<'b> {
    /// An empty receiver over `buf`.
    pub fn new(buf: &'b mut [u8]) -> Self {
        Receiver { buf, len: 0, overflow: false }
    }

    /// Takes one byte: at a delimiter, the frame it ends (or that it ran too long), else `None`.
    #[inline]
    pub fn push(&mut self, byte: u8) -> Option<Received<'_>> {
        if byte != DELIMITER {
            match self.buf.get_mut(self.len) {
                Some(slot) => {
                    *slot = byte;
                    self.len += 1;
                }
                None => self.overflow = true,
            }
            return None;
        }
        let (len, overflow) = (self.len, self.overflow);
        (self.len, self.overflow) = (0, false);
        if overflow {
            Some(Received::TooLong)
        } else if len == 0 {
            None
        } else {
            self.buf.get_mut(..len).map(Received::Frame)
        }
    }

    /// Whether bytes of an unfinished frame are held.
    pub fn pending(&self) -> bool {
        self.len > 0 || self.overflow
    }
}

/// A device's side of the link: serves frames and counts what it received. It holds the
/// kernels of the request being served (8.8 KB on a Cortex-M), so that a device can keep them out of its
/// stack by keeping the link in a static (tests/firmware's serving image does).
#[derive(Clone, Debug)]
pub struct Link {
    counters: Counters,
    /// The decoded request's kernels, overwritten by each request.
    kernels: Prepared,
}

impl Default for Link {
    fn default() -> Self {
        Link::new()
    }
}

impl Link {
    /// A link that has received nothing yet.
    pub const fn new() -> Self {
        Link {
            counters: Counters { frames: 0, served: 0, crc: 0, encoding: 0, too_long: 0 },
            kernels: Prepared::new(),
        }
    }

    /// The counters so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// The boot report as one frame, delimiter included: [`LinkStatus::DeviceReset`] and the
    /// counters (zero at boot). A device sends a delimiter, then this, when it starts, so that
    /// a host reading a reply cut short by the reset sees the partial frame end there.
    pub fn boot_report<'b>(&self, buf: &'b mut [u8]) -> Result<&'b mut [u8], WireError> {
        self.report(0, Some(LinkStatus::DeviceReset), buf)
    }

    fn report<'b>(
        &self,
        nonce: u32,
        status: Option<LinkStatus>,
        buf: &'b mut [u8],
    ) -> Result<&'b mut [u8], WireError> {
        frame_report(&Report { nonce, status, counters: self.counters }, buf)
    }

    /// Answers what a [`Receiver`] got, into `out` (give it [`MAX_REPLY_FRAME_BYTES`]): a
    /// request's reply (`wire::serve`'s, bit for bit, framed), a report request's report, or a
    /// report of why the frame could not be read. The frame is decoded in place. The only
    /// error is [`WireError::BufferTooSmall`].
    pub fn serve<'b>(
        &mut self,
        got: Received<'_>,
        out: &'b mut [u8],
    ) -> Result<&'b mut [u8], WireError> {
        self.counters.frames = self.counters.frames.wrapping_add(1);
        let frame = match got {
            Received::TooLong => return self.refuse(LinkStatus::FrameTooLong, out),
            Received::Frame(frame) => frame,
        };
        let payload = match open(frame) {
            Ok(p) => p,
            Err(status) => return self.refuse(status, out),
        };
        if payload.first() == Some(&REPORT_TAG) {
            return match postcard::take_from_bytes::<RawReportRequest>(payload) {
                Ok((req, [])) => self.report(req.nonce, None, out),
                _ => self.refuse(LinkStatus::FrameEncoding, out),
            };
        }
        let reply = serve_payload(payload, &mut self.kernels);
        self.counters.served = self.counters.served.wrapping_add(1);
        frame_reply(&reply, out)
    }

    /// Counts a frame that could not be read and reports why.
    fn refuse<'b>(
        &mut self,
        status: LinkStatus,
        out: &'b mut [u8],
    ) -> Result<&'b mut [u8], WireError> {
        let c = &mut self.counters;
        let counter = match status {
            LinkStatus::FrameCrc => &mut c.crc,
            LinkStatus::FrameTooLong => &mut c.too_long,
            LinkStatus::FrameEncoding | LinkStatus::DeviceReset => &mut c.encoding,
        };
        *counter = counter.wrapping_add(1);
        self.report(0, Some(status), out)
    }
}

/// `wire::serve`'s reply to a request's bytes, before encoding. Out of line, so that the
/// decoding's and the search's frames are gone when the reply is framed.
#[inline(never)]
fn serve_payload(request: &[u8], kernels: &mut Prepared) -> GoalReply {
    decode_and_respond_in(request, kernels)
        .unwrap_or_else(|refused| refused_reply(request, refused))
}

#[cfg(test)]
mod tests;
