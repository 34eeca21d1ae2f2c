//! The byte stream under the driver: a writer, and a reader thread that hands whatever it
//! reads to the driver over a channel, so that every wait has a deadline whatever the stream
//! is (a TCP socket, a character device such as /dev/ttyUSB0, a test's pipe).

use std::io::{self, Read, Write};
use std::net::{Shutdown, TcpStream, ToSocketAddrs};
use std::path::Path;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// What the reader thread sends: bytes read, or the end of the stream (with the error, if any).
type Chunk = Result<Vec<u8>, Option<io::Error>>;

/// Both directions of the link.
pub(crate) struct Link {
    writer: Box<dyn Write + Send>,
    chunks: Receiver<Chunk>,
    /// Bytes received and not yet taken.
    pending: Vec<u8>,
    /// Set once the reader thread has seen the end of the stream.
    closed: Option<io::Error>,
    /// Shuts the socket down on drop, so that the reader thread ends.
    socket: Option<TcpStream>,
}

impl Link {
    /// A TCP connection (an emulator's UART backend, a serial-to-TCP bridge).
    pub(crate) fn tcp(addr: impl ToSocketAddrs, timeout: Duration) -> io::Result<Link> {
        let mut last = None;
        for a in addr.to_socket_addrs()? {
            match TcpStream::connect_timeout(&a, timeout) {
                Ok(s) => {
                    s.set_nodelay(true)?;
                    let reader = s.try_clone()?;
                    let writer = s.try_clone()?;
                    return Ok(Link::spawn(reader, Box::new(writer), Some(s)));
                }
                Err(e) => last = Some(e),
            }
        }
        Err(last.unwrap_or_else(|| io::Error::new(io::ErrorKind::NotFound, "no address")))
    }

    /// A character device or any file that reads and writes bytes (a serial port already set
    /// to raw mode and its baud rate, e.g. with `stty -F /dev/ttyUSB0 115200 raw -echo`).
    pub(crate) fn path(path: &Path) -> io::Result<Link> {
        let file = std::fs::OpenOptions::new().read(true).write(true).open(path)?;
        let writer = file.try_clone()?;
        Ok(Link::spawn(file, Box::new(writer), None))
    }

    /// Any stream: `reader` moves to the reader thread.
    pub(crate) fn spawn(
        mut reader: impl Read + Send + 'static,
        writer: Box<dyn Write + Send>,
        socket: Option<TcpStream>,
    ) -> Link {
        let (tx, chunks) = mpsc::channel();
        std::thread::spawn(move || {
            let mut buf = vec![0u8; 4096];
            loop {
                let chunk = match reader.read(&mut buf) {
                    Ok(0) => Err(None),
                    Ok(n) => Ok(buf[..n].to_vec()),
                    Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                    Err(e) => Err(Some(e)),
                };
                let end = chunk.is_err();
                // The driver is gone, or the stream ended: either way this thread is done.
                if tx.send(chunk).is_err() || end {
                    return;
                }
            }
        });
        Link { writer, chunks, pending: Vec::new(), closed: None, socket }
    }

    /// Writes all of `bytes` and flushes.
    pub(crate) fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.writer.write_all(bytes)?;
        self.writer.flush()
    }

    /// Received bytes, waiting until `deadline` for some: `Ok(None)` when none came in time,
    /// an error once the stream has ended.
    pub(crate) fn recv(&mut self, deadline: Instant) -> io::Result<Option<Vec<u8>>> {
        if !self.pending.is_empty() {
            return Ok(Some(std::mem::take(&mut self.pending)));
        }
        if let Some(e) = &self.closed {
            return Err(io::Error::new(e.kind(), e.to_string()));
        }
        let wait = deadline.saturating_duration_since(Instant::now());
        match self.chunks.recv_timeout(wait) {
            Ok(Ok(bytes)) => Ok(Some(bytes)),
            Ok(Err(e)) => {
                let e = e.unwrap_or_else(|| {
                    io::Error::new(io::ErrorKind::UnexpectedEof, "the device closed the link")
                });
                let out = io::Error::new(e.kind(), e.to_string());
                self.closed = Some(e);
                Err(out)
            }
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => {
                Err(io::Error::new(io::ErrorKind::BrokenPipe, "the link's reader stopped"))
            }
        }
    }

    /// Puts back bytes that [`Link::recv`] returned but the caller did not use.
    pub(crate) fn unread(&mut self, bytes: &[u8]) {
        let mut rest = bytes.to_vec();
        rest.extend_from_slice(&self.pending);
        self.pending = rest;
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        if let Some(s) = &self.socket {
            let _ = s.shutdown(Shutdown::Both);
        }
    }
}
