//! USART1 of the STM32F405 (QEMU's netduinoplus2 board), polled, asleep between bytes.
//!
//! Registers (RM0090, restated in docs/reference/dependencies.md): `SR` at +0x00 (bit 5 RXNE, a
//! received byte waits in `DR`; bit 7 TXE, the transmit register is empty), `DR` at +0x04,
//! `BRR` at +0x08, `CR1` at +0x0C (bit 13 UE, bit 5 RXNEIE, bit 3 TE, bit 2 RE); its interrupt
//! is number 37. QEMU's model sends a byte as soon as it is written and takes the next one from
//! its character backend as soon as the last one is read (so nothing is lost: the backend
//! buffers), but only when its main loop runs, which a core spinning on the status register
//! starves. So the receiver sleeps (`WFI`) until the USART's interrupt is pending. The image
//! runs with PRIMASK set throughout, so the interrupt wakes the core but is never taken: no
//! handler runs (QEMU's USART keeps its line high until `DR` is read, so a handler that
//! returned would be entered again at once). Before each sleep the stale pending bit is
//! cleared, and RXNEIE is set only after that, so a byte that arrives at any point either is
//! seen by the test before `WFI` or makes the interrupt pending again.

use core::ptr::{read_volatile, write_volatile};

/// USART1's registers.
const BASE: usize = 0x4001_1000;
const SR: usize = BASE;
const DR: usize = BASE + 0x04;
const BRR: usize = BASE + 0x08;
const CR1: usize = BASE + 0x0C;

/// `SR`: a received byte waits in `DR`.
const RXNE: u32 = 1 << 5;
/// `SR`: the transmit data register is empty.
const TXE: u32 = 1 << 7;
/// `CR1`: the USART, its transmitter and its receiver enabled.
const ENABLE: u32 = (1 << 13) | (1 << 3) | (1 << 2);
/// `CR1`: the receive interrupt (a byte waits in `DR`).
const RXNEIE: u32 = 1 << 5;
/// USART1's interrupt number on the STM32F405.
const IRQ: u16 = 37;

/// USART1's interrupt, for the NVIC.
#[derive(Clone, Copy)]
struct Usart1;

// SAFETY: 37 is USART1's position in the STM32F405's vector table, and a valid interrupt number.
unsafe impl cortex_m::interrupt::InterruptNumber for Usart1 {
    fn number(self) -> u16 {
        IRQ
    }
}
/// 115,200 baud from the 16 MHz reset clock (16e6 / 115200 = 138.9: mantissa 8, fraction 11);
/// QEMU's model ignores it.
const BRR_115200: u32 = (8 << 4) | 11;

/// The polled USART; one exists, made by [`Uart::init`].
pub(crate) struct Uart(());

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of USART1's registers, a fixed MMIO address on this chip; volatile
    // 32-bit reads of them have no other effect than the device's own.
    unsafe { read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; only this module touches USART1.
    unsafe { write_volatile(addr as *mut u32, value) }
}

impl Uart {
    /// Programs the rate, enables both directions, turns interrupts off at the core (PRIMASK)
    /// and enables USART1's in the NVIC, so that it can wake [`Uart::read_byte`]'s `WFI`.
    pub(crate) fn init() -> Self {
        write(BRR, BRR_115200);
        write(CR1, ENABLE);
        cortex_m::interrupt::disable();
        // SAFETY: PRIMASK is set and stays set (this image enables interrupts nowhere), so the
        // interrupt only wakes the core; no handler runs and no critical section is broken.
        unsafe { cortex_m::peripheral::NVIC::unmask(Usart1) };
        Uart(())
    }

    /// Waits for the next received byte, asleep between bytes.
    #[inline]
    pub(crate) fn read_byte(&mut self) -> u8 {
        loop {
            if read(SR) & RXNE != 0 {
                return read(DR) as u8;
            }
            // The pending bit is stale here (RXNE is clear, so the line is low): clear it, then
            // let the next byte raise the interrupt. Writing RXNEIE while RXNE is set raises it
            // too, so a byte that came after the test above still wakes the core.
            cortex_m::peripheral::NVIC::unpend(Usart1);
            write(CR1, ENABLE | RXNEIE);
            if read(SR) & RXNE == 0 {
                cortex_m::asm::wfi();
            }
            write(CR1, ENABLE);
        }
    }

    /// Sends `bytes`, each once the transmit register is empty.
    pub(crate) fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            while read(SR) & TXE == 0 {}
            write(DR, u32::from(b));
        }
    }
}
