//! QEMU running the serving image: UART0 on a Unix socket (the proxy's link to the device), the
//! human monitor on another (the proxy resets the device through it), the semihosting log in
//! a file.

use std::fs::File;
use std::io::{self, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The QEMU process; killed when dropped.
pub(crate) struct Qemu {
    child: Child,
    /// The semihosting log (the image's `LINGO-SERIAL`, `LINK` and `REPORT` lines).
    pub(crate) log: PathBuf,
}

impl Qemu {
    /// Starts `elf` on mps2-an386 with its sockets in `dir`, and connects to both: the UART
    /// and the monitor. `icount`: count instructions exactly (`-icount shift=0`), slower.
    pub(crate) fn start(
        elf: &Path,
        dir: &Path,
        icount: bool,
    ) -> io::Result<(Qemu, UnixStream, Monitor)> {
        let (uart, monitor, log) =
            (dir.join("uart.sock"), dir.join("monitor.sock"), dir.join("qemu.log"));
        for p in [&uart, &monitor] {
            let _ = std::fs::remove_file(p);
        }
        let mut cmd = Command::new("qemu-system-arm");
        cmd.args(["-cpu", "cortex-m4", "-machine", "netduinoplus2", "-display", "none"])
            .arg("-chardev")
            .arg(format!("socket,id=uart,path={},server=on,wait=off", uart.display()))
            .args(["-serial", "chardev:uart"])
            .arg("-monitor")
            .arg(format!("unix:{},server=on,wait=off", monitor.display()))
            .args(["-semihosting-config", "enable=on,target=native"]);
        if icount {
            cmd.args(["-icount", "shift=0"]);
        }
        cmd.arg("-kernel").arg(elf);
        let out = File::create(&log)?;
        let child = cmd.stdin(Stdio::null()).stdout(out.try_clone()?).stderr(out).spawn()?;
        let qemu = Qemu { child, log };
        let uart = connect(&uart)?;
        let monitor = Monitor::connect(&monitor)?;
        Ok((qemu, uart, monitor))
    }

    /// The log so far.
    pub(crate) fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Whether QEMU has exited (the image ends the run on a panic or a HardFault).
    pub(crate) fn exited(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(Some(_)))
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Connects to a socket QEMU creates, waiting for it to appear.
fn connect(path: &Path) -> io::Result<UnixStream> {
    let deadline = Instant::now() + crate::proxy::CONNECT_WAIT;
    loop {
        match UnixStream::connect(path) {
            Ok(s) => return Ok(s),
            Err(e) if Instant::now() > deadline => return Err(e),
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
}

/// QEMU's human monitor.
pub(crate) struct Monitor {
    stream: UnixStream,
}

/// The monitor's prompt, after its banner and after every command's output.
const PROMPT: &[u8] = b"(qemu) ";

impl Monitor {
    fn connect(path: &Path) -> io::Result<Monitor> {
        let stream = connect(path)?;
        stream.set_read_timeout(Some(Duration::from_secs(10)))?;
        let mut m = Monitor { stream };
        m.until_prompt()?;
        Ok(m)
    }

    /// Runs one command and waits for the prompt after it.
    pub(crate) fn command(&mut self, cmd: &str) -> io::Result<()> {
        self.stream.write_all(cmd.as_bytes())?;
        self.stream.write_all(b"\n")?;
        self.until_prompt()
    }

    fn until_prompt(&mut self) -> io::Result<()> {
        let mut seen = Vec::new();
        let mut buf = [0u8; 256];
        while !seen.ends_with(PROMPT) {
            let n = self.stream.read(&mut buf)?;
            if n == 0 {
                return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "the monitor closed"));
            }
            seen.extend_from_slice(&buf[..n]);
        }
        Ok(())
    }
}
