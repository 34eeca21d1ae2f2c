//! Stack high-water mark: paint the unused stack at boot, find the deepest overwritten word
//! after the work.
//!
//! cortex-m-rt puts the stack at the top of RAM (`_stack_start`) growing down to `_stack_end`
//! (the end of .bss/.uninit). At boot everything below the current stack pointer, less a small
//! margin for the painting code itself, is filled with a pattern; later the lowest word that no
//! longer holds the pattern marks the deepest the stack has been. The unpainted margin counts
//! as used, so the figure is an upper bound by at most [`MARGIN`] bytes.

/// Bytes below the stack pointer left unpainted at boot.
pub(crate) const MARGIN: u32 = 256;
/// The paint: a word that neither zero-initialised data nor small integers and addresses are.
const PATTERN: u32 = 0xC5AC_CE55;

unsafe extern "C" {
    static mut _stack_start: u32;
    static mut _stack_end: u32;
}

/// The stack region, or its top `window` bytes when it is larger.
fn bounds(window: u32) -> (u32, u32) {
    // Only the addresses of the linker symbols are used, never their contents.
    let top = core::ptr::addr_of_mut!(_stack_start) as u32;
    let bottom = core::ptr::addr_of_mut!(_stack_end) as u32;
    (bottom.max(top.saturating_sub(window)), top)
}

/// Paints `[_stack_end, sp - MARGIN)`; returns the size of the whole stack region in bytes.
#[inline(always)]
pub(crate) fn paint() -> u32 {
    paint_window(u32::MAX)
}

/// [`paint`] over the top `window` bytes of the stack region only: for an image that checks
/// its high-water mark often ([`high_water_window`] scans no more than the window).
#[inline(always)]
pub(crate) fn paint_window(window: u32) -> u32 {
    let (bottom, top) = bounds(window);
    let sp = cortex_m::register::msp::read();
    let mut p = bottom;
    while p + 4 <= sp - MARGIN {
        // SAFETY: [bottom, sp - MARGIN) is RAM between the end of .bss and the live stack,
        // which nothing else owns; the writes are word aligned (both ends are 4-aligned).
        unsafe { core::ptr::write_volatile(p as *mut u32, PATTERN) };
        p += 4;
    }
    top - bottom
}

/// Bytes of stack used so far: from the top of RAM to the deepest word that lost the paint.
pub(crate) fn high_water() -> u32 {
    high_water_window(u32::MAX)
}

/// [`high_water`] after [`paint_window`] with the same `window`.
pub(crate) fn high_water_window(window: u32) -> u32 {
    let (bottom, top) = bounds(window);
    let mut p = bottom;
    // SAFETY: reads of aligned words in RAM between the end of .bss and the top of the stack.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PATTERN {
        p += 4;
    }
    top - p
}

/// Bytes of stack in use right now (from the top of RAM to the stack pointer).
#[inline(always)]
pub(crate) fn depth() -> u32 {
    bounds(u32::MAX).1 - cortex_m::register::msp::read()
}
