/*
 * startup.c: the vector table and reset handler of the C image (Cortex-M4F, mps2-an386):
 * enable the FPU, copy .data, zero .bss, run main. No C library start-up code (newlib's libc
 * provides only the string functions).
 */
#include <stdint.h>

#include "board.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _stack_start;
int main(void);

/* The FPU must be on before any floating-point instruction: this function and what it calls
 * first use none (naked is not needed, it is compiled with integer code only). */
__attribute__((noreturn, used)) void reset_handler(void) {
    /* CPACR: full access to CP10 and CP11 (the single-precision FPU). */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm volatile("dsb\n isb" ::: "memory");
    for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
    for (uint32_t *dst = &_sbss; dst < &_ebss;) *dst++ = 0;
    board_exit(main() == 0);
}

static void default_handler(void) { fault("UNEXPECTED-EXCEPTION"); }
static void hard_fault_handler(void) { fault("HARDFAULT"); }

typedef void (*handler)(void);

__attribute__((section(".vector_table"), used)) static const handler vector_table[16] = {
    (handler)&_stack_start, /* initial stack pointer: the top of RAM */
    reset_handler,
    default_handler,    /* NMI */
    hard_fault_handler, /* HardFault (a Rust panic traps here: udf) */
    default_handler,    /* MemManage */
    default_handler,    /* BusFault */
    default_handler,    /* UsageFault */
    0, 0, 0, 0,
    default_handler,    /* SVCall */
    default_handler,    /* DebugMonitor */
    0,
    default_handler,    /* PendSV */
    systick_handler,    /* SysTick: the instruction counter's wraps */
};
