//! The serving image: lingo-core on a Cortex-M4F (QEMU netduinoplus2, an STM32F405) answering
//! goal requests that arrive over USART1 in the serial link's frames (docs/contracts/wire-format.md, "The
//! serial link"), with no heap: the frame being received, the frame being sent and the link
//! (with the decoded request's kernels) are statics, everything else is on the stack.
//!
//! At boot it sends a delimiter and its boot report (status `device-reset`), then serves each
//! frame as it is completed: `wire::serial::Link::serve` answers a request with
//! `wire::serve`'s reply, a report request with the counters, and a frame it cannot read with
//! a report of why. Its log goes to the host over semihosting, one line an event (run.sh
//! parses it): `LINGO-SERIAL 1` at boot; `LINK status frames served crc encoding too-long`
//! for each frame it could not read; `REPORT frames served crc encoding too-long stack`
//! for each report request, with the stack high-water mark in bytes since boot; a panic or
//! a HardFault prints `PANIC`/`HARDFAULT` and ends the run.

#![no_std]
#![no_main]

#[allow(dead_code)]
#[path = "../out.rs"]
mod out;
#[allow(dead_code)]
#[path = "../stack.rs"]
mod stack;
mod uart;

use core::mem::MaybeUninit;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use lingo_core::wire::serial::{Counters, Link, MAX_REPLY_FRAME_BYTES, MAX_REQUEST_FRAME_BYTES};
use lingo_core::wire::serial::{Received, Receiver};
use out::Line;
use uart::Uart;

/// The frame being received. Static (RAM, not stack): a full request frame is 7.8 KB.
static mut RX: [u8; MAX_REQUEST_FRAME_BYTES] = [0; MAX_REQUEST_FRAME_BYTES];
/// The frame being sent.
static mut TX: [u8; MAX_REPLY_FRAME_BYTES] = [0; MAX_REPLY_FRAME_BYTES];
/// The link: its counters and the kernels of the request being served (8.8 KB, which
/// would otherwise be on the stack). In `.uninit`, written at boot: a `Link::new()` initialiser
/// would put its 8.8 KB image into flash as `.data`.
#[unsafe(link_section = ".uninit.LINK")]
static mut LINK: MaybeUninit<Link> = MaybeUninit::uninit();

/// The stack window painted at boot and scanned for the high-water mark: four times the
/// serving budget, so that an overrun shows as a figure rather than going unseen.
const STACK_WINDOW: u32 = 64 * 1024;

unsafe extern "C" {
    /// cortex-m-rt's default handler (its linker script provides the symbol).
    fn DefaultHandler();
}

/// The device-specific part of the vector table (cortex-m-rt's `device` feature,
/// tests/firmware/Cargo.toml): interrupts 0 to 37, each `DefaultHandler`. No handler ever
/// runs (uart.rs: USART1's interrupt, number 37, only wakes the core, with PRIMASK set), so 38
/// entries suffice where cortex-m-rt would otherwise give 240: 808 bytes of flash.
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
static __INTERRUPTS: [unsafe extern "C" fn(); 38] = [DefaultHandler; 38];

#[entry]
fn main() -> ! {
    stack::paint_window(STACK_WINDOW);
    // SAFETY: `main` runs once and these are its only references to the statics; no interrupt
    // handler runs in this image (uart.rs).
    let (rx, tx, link) = unsafe {
        (
            &mut *core::ptr::addr_of_mut!(RX),
            &mut *core::ptr::addr_of_mut!(TX),
            (*core::ptr::addr_of_mut!(LINK)).write(Link::new()),
        )
    };
    let mut uart = Uart::init();
    boot_line();
    // A delimiter first: it ends whatever partial frame the host was reading when the device
    // reset.
    uart.write_all(&[0]);
    if let Ok(boot) = link.boot_report(tx) {
        uart.write_all(boot);
    }
    let mut receiver = Receiver::new(rx);
    loop {
        let byte = uart.read_byte();
        if let Some(got) = receiver.push(byte) {
            let before = link.counters();
            let too_long = got == Received::TooLong;
            let reply = serve(link, got, tx);
            // Logged before the frame goes out, so that a host that has the frame finds the
            // line in the log (lingo-serial-check reads the stack figure so).
            log(&before, &link.counters(), too_long);
            match reply {
                Some(n) => uart.write_all(&tx[..n]),
                None => too_large(),
            }
        }
    }
}

/// One frame served into `tx`; the reply's length. Out of line, so that its frames are the
/// ones the stack figure measures.
#[inline(never)]
fn serve(link: &mut Link, got: Received<'_>, tx: &mut [u8]) -> Option<usize> {
    link.serve(got, tx).ok().map(|f| f.len())
}

/// The boot line. Out of line (as every log function here), so that the log line's buffer is
/// not in `main`'s frame while a request is served.
#[inline(never)]
fn boot_line() {
    Line::new("LINGO-SERIAL 1").send();
}

/// A reply that did not fit its buffer (which cannot happen: `MAX_REPLY_FRAME_BYTES`).
#[inline(never)]
fn too_large() {
    Line::new("PANIC reply-too-large").send();
}

/// Logs a frame that could not be read, or the answer to a report request.
#[inline(never)]
fn log(before: &Counters, after: &Counters, too_long: bool) {
    let errors = |c: &Counters| c.crc + c.encoding + c.too_long;
    let status = if too_long {
        " frame-too-long"
    } else if after.crc != before.crc {
        " frame-crc"
    } else if after.encoding != before.encoding {
        " frame-encoding"
    } else if after.served == before.served && errors(after) == errors(before) {
        // Neither served nor refused: a report request.
        let mut l = Line::new("REPORT");
        counters(&mut l, after).dec32(stack::high_water_window(STACK_WINDOW)).send();
        return;
    } else {
        return;
    };
    let mut l = Line::new("LINK");
    l.text(status);
    counters(&mut l, after).send();
}

/// Appends the counters to a log line.
fn counters<'l>(l: &'l mut Line, c: &Counters) -> &'l mut Line {
    l.dec32(c.frames).dec32(c.served).dec32(c.crc).dec32(c.encoding).dec32(c.too_long)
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
        l.text(" ").text(loc.file()).dec32(loc.line());
    }
    l.send();
    out::exit(false)
}
