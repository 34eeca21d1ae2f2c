//! USART1 of the STM32F405 (QEMU's netduinoplus2 board), polled.
//!
//! Registers (RM0090, restated in docs/reference/dependencies.md): `SR` at +0x00 (bit 5 RXNE, a
//! received byte waits in `DR`; bit 7 TXE, the transmit register is empty), `DR` at +0x04,
//! `BRR` at +0x08, `CR1` at +0x0C (bit 13 UE, bit 5 RXNEIE, bit 3 TE, bit 2 RE); its interrupt
//! is number 37. QEMU's model sends a byte as soon as it is written and takes the next one from
//! its character backend as soon as the last one is read (so nothing is lost: the backend
//! buffers), but only when its main loop runs, which a core spinning on the status register
//! starves. So the receiver sleeps instead (`WFI`) until the USART's interrupt says a byte is
//! there; the interrupt only wakes the core and masks itself, and the byte is read here.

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
    /// Programs the rate, enables both directions and unmasks the interrupt in the NVIC (the
    /// USART raises it only while [`Uart::read_byte`] sleeps).
    pub(crate) fn init() -> Self {
        write(BRR, BRR_115200);
        write(CR1, ENABLE);
        // SAFETY: the interrupt's handler (`on_interrupt`) touches only CR1, and no critical
        // section of this image relies on USART1's interrupt being masked.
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
            // With interrupts off: a byte that comes between the test and WFI leaves the
            // interrupt pending, and WFI returns at once.
            cortex_m::interrupt::disable();
            if read(SR) & RXNE == 0 {
                write(CR1, ENABLE | RXNEIE);
                cortex_m::asm::wfi();
            }
            // SAFETY: interrupts were on before the `disable` above (this image turns them off
            // nowhere else), so turning them back on restores that state.
            unsafe { cortex_m::interrupt::enable() };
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

/// USART1's interrupt: masks itself (the byte stays in `DR` for [`Uart::read_byte`]).
pub(crate) fn on_interrupt() {
    write(CR1, ENABLE);
}
