/*
 * board.h: what the C image needs of the board (QEMU mps2-an386, Cortex-M4F): semihosting
 * output and exit, the SysTick instruction counter, and stack painting. Mirrors
 * tests/firmware/src/{out,icount,stack}.rs so that both images measure the same way.
 */
#ifndef BOARD_H
#define BOARD_H

#include <stddef.h>
#include <stdint.h>

/* Semihosting: a NUL-terminated string to the host's stdout; the end of the run. */
void board_write(const char *s);
__attribute__((noreturn)) void board_exit(int success);
/* Prints `what` and exits with failure. */
__attribute__((noreturn)) void fault(const char *what);

/* One output line, built without printf (as the Rust image's out.rs does without core::fmt). */
typedef struct {
    char buf[1024];
    size_t len;
} Line;
void line_start(Line *l, const char *keyword);
void line_text(Line *l, const char *s);
void line_dec(Line *l, uint64_t v);
void line_hex(Line *l, const uint8_t *bytes, size_t n);
void line_bits(Line *l, uint32_t v);
void line_send(Line *l);

/* Instructions under -icount shift=0: SysTick ticks x 40 (25 MHz core clock, 1 ns each). */
#define INSTRUCTIONS_PER_TICK 40u
void icount_start(void);
uint64_t icount_ticks(void);
void systick_handler(void);
/* A loop of exactly 2 n instructions; returns the instructions measured. */
uint64_t icount_calibrate(uint32_t n);

/* Paints [_stack_end, sp - STACK_MARGIN) and returns the stack region's size; high_water is
 * the bytes from the top of RAM to the deepest word that lost the paint. */
#define STACK_MARGIN 256u
uint32_t stack_paint(void);
uint32_t stack_high_water(void);
uint32_t stack_depth(void);

#endif
