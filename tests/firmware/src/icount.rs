//! Instruction counting under QEMU's `-icount shift=0`.
//!
//! QEMU emulates no DWT cycle counter (it reads 0), but with `-icount shift=0` every guest
//! instruction advances virtual time by exactly 1 ns, and SysTick on the core clock of
//! mps2-an386 (25 MHz) ticks every 40 ns: instructions = ticks x 40. The 24-bit counter is
//! extended with a wrap count kept by the SysTick exception. [`calibrate`] checks the factor
//! against a loop of known length on every run.

use core::sync::atomic::{AtomicU32, Ordering};

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use cortex_m_rt::exception;

/// Guest instructions per SysTick tick (25 MHz core clock, 1 ns per instruction).
pub(crate) const INSTRUCTIONS_PER_TICK: u64 = 40;
const RELOAD: u32 = 0x00FF_FFFF;

static WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Starts SysTick free-running on the core clock with its wrap interrupt.
pub(crate) fn start(syst: &mut SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(RELOAD);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

/// Ticks since [`start`].
pub(crate) fn ticks() -> u64 {
    cortex_m::interrupt::free(|_| {
        let mut wraps = WRAPS.load(Ordering::Relaxed) as u64;
        let current = SYST::get_current();
        // A wrap whose exception is still pending (interrupts are off here) has reloaded the
        // counter but not yet been counted.
        if SCB::is_pendst_pending() && current > RELOAD / 2 {
            wraps += 1;
        }
        wraps * (RELOAD as u64 + 1) + (RELOAD - current) as u64
    })
}

/// Instructions (ticks x 40) spent in `f`, and its result.
#[inline(always)]
pub(crate) fn measure<T>(f: impl FnOnce() -> T) -> (u64, T) {
    let t0 = ticks();
    let r = f();
    let t1 = ticks();
    ((t1 - t0) * INSTRUCTIONS_PER_TICK, r)
}

/// Runs a loop of exactly `2 n` instructions (`subs` and `bne`, n times) and returns the
/// instructions [`measure`] saw, to check the ticks-to-instructions factor.
pub(crate) fn calibrate(n: u32) -> u64 {
    measure(|| {
        // SAFETY: a register-only countdown loop; it touches no memory and no flags that the
        // compiler relies on across the block.
        unsafe {
            core::arch::asm!(
                "2:",
                "subs {0}, {0}, #1",
                "bne 2b",
                inout(reg) n => _,
                options(nomem, nostack),
            );
        }
    })
    .0
}
