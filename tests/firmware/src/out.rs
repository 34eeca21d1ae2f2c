//! Line-oriented reporting to the host over semihosting, without `core::fmt`.
//!
//! Every line the firmware prints is one keyword and a few numbers or hex strings, assembled in
//! a fixed buffer and written with one semihosting call. Hand-written number formatting keeps
//! `core::fmt` (and float formatting with it) out of the image, so the flash figure is the
//! computation's, not the formatter's.

use core::cell::Cell;

use cortex_m::interrupt::{self, Mutex};
use cortex_m_semihosting::{debug, hio};

/// The host's stdout, opened on first use.
static STDOUT: Mutex<Cell<Option<hio::HostStream>>> = Mutex::new(Cell::new(None));

/// Longest line: a reply of up to about 500 bytes in hex plus its keyword and counters (the
/// largest reply, 8 ranked goals and the entropy, is under 200 bytes).
const LINE_CAPACITY: usize = 1024;

/// One output line under construction; too long a line is cut (and marked with `...`).
pub(crate) struct Line {
    buf: [u8; LINE_CAPACITY],
    len: usize,
    cut: bool,
}

impl Line {
    /// A line starting with `keyword`.
    pub(crate) fn new(keyword: &str) -> Self {
        let mut l = Line { buf: [0; LINE_CAPACITY], len: 0, cut: false };
        l.text(keyword);
        l
    }

    fn byte(&mut self, b: u8) {
        // Keep room for the "...\n" tail.
        if self.len + 4 < LINE_CAPACITY {
            self.buf[self.len] = b;
            self.len += 1;
        } else {
            self.cut = true;
        }
    }

    /// Appends `s` verbatim.
    pub(crate) fn text(&mut self, s: &str) -> &mut Self {
        s.bytes().for_each(|b| self.byte(b));
        self
    }

    /// Appends a space and `v` in decimal.
    pub(crate) fn dec(&mut self, v: u64) -> &mut Self {
        match u32::try_from(v) {
            Ok(v) => self.dec32(v),
            Err(_) => self.dec64(v),
        }
    }

    /// [`Line::dec`] of a `u32`: no 64-bit division linked in (the serving image's flash).
    pub(crate) fn dec32(&mut self, v: u32) -> &mut Self {
        self.byte(b' ');
        let mut digits = [0u8; 10];
        let mut n = 0;
        let mut v = v;
        loop {
            digits[n] = b'0' + (v % 10) as u8;
            n += 1;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        digits[..n].iter().rev().for_each(|&d| self.byte(d));
        self
    }

    fn dec64(&mut self, v: u64) -> &mut Self {
        self.byte(b' ');
        let mut digits = [0u8; 20];
        let mut n = 0;
        let mut v = v;
        loop {
            digits[n] = b'0' + (v % 10) as u8;
            n += 1;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        digits[..n].iter().rev().for_each(|&d| self.byte(d));
        self
    }

    /// Appends a space and `bytes` as lowercase hex, two digits a byte ("-" when empty).
    pub(crate) fn hex(&mut self, bytes: &[u8]) -> &mut Self {
        const HEX: &[u8; 16] = b"0123456789abcdef";
        self.byte(b' ');
        if bytes.is_empty() {
            self.byte(b'-');
        }
        for &b in bytes {
            self.byte(HEX[(b >> 4) as usize]);
            self.byte(HEX[(b & 15) as usize]);
        }
        self
    }

    /// Appends a space and the bit pattern of `v` as 8 hex digits (exact, unlike decimal).
    pub(crate) fn bits(&mut self, v: u32) -> &mut Self {
        self.hex(&v.to_be_bytes())
    }

    /// Writes the line and its newline to the host.
    pub(crate) fn send(&mut self) {
        if self.cut {
            self.buf[self.len..self.len + 3].copy_from_slice(b"...");
            self.len += 3;
        }
        self.buf[self.len] = b'\n';
        write_raw(&self.buf[..=self.len]);
    }
}

/// Writes bytes to the host's stdout; output is best effort (nothing to do if the host is gone).
pub(crate) fn write_raw(bytes: &[u8]) {
    interrupt::free(|cs| {
        let cell = STDOUT.borrow(cs);
        let stream = match cell.get() {
            Some(s) => Some(s),
            None => {
                let s = hio::hstdout().ok();
                cell.set(s);
                s
            }
        };
        if let Some(mut s) = stream {
            let _ = s.write_all(bytes);
        }
    });
}

/// Ends the QEMU run: semihosting exit status success or failure becomes QEMU's exit code.
pub(crate) fn exit(success: bool) -> ! {
    debug::exit(if success { debug::EXIT_SUCCESS } else { debug::EXIT_FAILURE });
    // Only reached when no debugger/emulator handles semihosting: stop here.
    loop {
        cortex_m::asm::wfi();
    }
}
