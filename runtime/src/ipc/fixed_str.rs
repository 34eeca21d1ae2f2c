//! `FixedStr<N>`: a UTF-8 string of at most N bytes stored inline (`len: u32`, then N bytes),
//! the string field of every IPC message. A length from another process is never trusted.

use core::fmt;

use iceoryx2::prelude::ZeroCopySend;

/// A UTF-8 string of at most `N` bytes, stored inline.
#[repr(C)]
#[derive(Clone, Copy, PartialEq, Eq, ZeroCopySend)]
pub struct FixedStr<const N: usize> {
    len: u32,
    bytes: [u8; N],
}

/// A string longer than its field's capacity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TooLong {
    /// The string's length in bytes.
    pub len: usize,
    /// The field's capacity in bytes.
    pub capacity: usize,
}

impl fmt::Display for TooLong {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} bytes do not fit a {}-byte field", self.len, self.capacity)
    }
}

impl std::error::Error for TooLong {}

impl<const N: usize> FixedStr<N> {
    /// The empty string.
    pub const EMPTY: Self = FixedStr { len: 0, bytes: [0; N] };

    /// The raw field as another process may have written it: nothing is checked here, and
    /// [`FixedStr::as_str`] checks on reading (tests of hostile input use it).
    pub fn from_raw(len: u32, bytes: [u8; N]) -> Self {
        FixedStr { len, bytes }
    }

    /// Stores `s`, or says it is too long.
    pub fn new(s: &str) -> Result<Self, TooLong> {
        let mut f = Self::EMPTY;
        f.set(s)?;
        Ok(f)
    }

    /// Replaces the contents with `s`; on error the contents are unchanged.
    pub fn set(&mut self, s: &str) -> Result<(), TooLong> {
        if s.len() > N {
            return Err(TooLong { len: s.len(), capacity: N });
        }
        self.bytes[..s.len()].copy_from_slice(s.as_bytes());
        self.bytes[s.len()..].fill(0);
        self.len = s.len() as u32;
        Ok(())
    }

    /// Stores `s` cut at the last character boundary that fits (for error messages, where a
    /// shortened text is better than none).
    pub fn set_truncated(&mut self, s: &str) {
        let mut end = s.len().min(N);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        // Cannot fail: `end <= N`.
        let _ = self.set(&s[..end]);
    }

    /// The string, or `None` when the length is over capacity or the bytes are not UTF-8
    /// (a message from a broken or hostile sender).
    pub fn as_str(&self) -> Option<&str> {
        let len = usize::try_from(self.len).ok().filter(|&l| l <= N)?;
        core::str::from_utf8(&self.bytes[..len]).ok()
    }

    /// The string for logs: the text, or a marker when it is not valid.
    pub fn display(&self) -> &str {
        self.as_str().unwrap_or("<invalid string>")
    }
}

impl<const N: usize> fmt::Debug for FixedStr<N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.as_str() {
            Some(s) => fmt::Debug::fmt(s, f),
            None => write!(f, "<invalid: len {}>", self.len),
        }
    }
}

impl<const N: usize> FixedStr<N> {
    /// The offsets of `len` and `bytes` (the layout descriptor reads them here, where the
    /// fields are visible).
    pub(crate) fn field_offsets() -> (usize, usize) {
        (core::mem::offset_of!(Self, len), core::mem::offset_of!(Self, bytes))
    }
}
