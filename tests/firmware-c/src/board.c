/*
 * board.c: semihosting output, the SysTick instruction counter and stack painting for the C
 * image, the same methods as the Rust image's tests/firmware/src/{out,icount,stack}.rs.
 */
#include "board.h"

/* ---- semihosting (ARM semihosting: bkpt 0xAB, operation in r0, argument in r1) ---- */

static uint32_t semihost(uint32_t op, const void *arg) {
    register uint32_t r0 __asm("r0") = op;
    register const void *r1 __asm("r1") = arg;
    __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

#define SYS_WRITE0 0x04u
#define SYS_EXIT 0x18u
#define ADP_STOPPED_APPLICATION_EXIT 0x20026u
#define ADP_STOPPED_RUN_TIME_ERROR 0x20023u

void board_write(const char *s) { semihost(SYS_WRITE0, s); }

void board_exit(int success) {
    /* QEMU exits with status 0 for ApplicationExit and 1 otherwise. */
    semihost(SYS_EXIT, (const void *)(success ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR));
    for (;;) __asm volatile("wfi");
}

void fault(const char *what) {
    board_write(what);
    board_write("\n");
    board_exit(0);
}

/* ---- output lines ---- */

static void line_byte(Line *l, char c) {
    /* Keep room for "...\n" and the NUL. */
    if (l->len + 5 < sizeof l->buf) l->buf[l->len++] = c;
}

void line_start(Line *l, const char *keyword) {
    l->len = 0;
    line_text(l, keyword);
}

void line_text(Line *l, const char *s) {
    while (*s) line_byte(l, *s++);
}

void line_dec(Line *l, uint64_t v) {
    char digits[20];
    int n = 0;
    do {
        digits[n++] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    line_byte(l, ' ');
    while (n) line_byte(l, digits[--n]);
}

void line_hex(Line *l, const uint8_t *bytes, size_t n) {
    static const char hex[] = "0123456789abcdef";
    line_byte(l, ' ');
    if (n == 0) line_byte(l, '-');
    for (size_t i = 0; i < n; i++) {
        line_byte(l, hex[bytes[i] >> 4]);
        line_byte(l, hex[bytes[i] & 15]);
    }
}

void line_bits(Line *l, uint32_t v) {
    uint8_t be[4] = {(uint8_t)(v >> 24), (uint8_t)(v >> 16), (uint8_t)(v >> 8), (uint8_t)v};
    line_hex(l, be, 4);
}

void line_send(Line *l) {
    l->buf[l->len++] = '\n';
    l->buf[l->len] = 0;
    board_write(l->buf);
}

/* ---- SysTick instruction counter ---- */

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SCB_ICSR (*(volatile uint32_t *)0xE000ED04u)
#define ICSR_PENDSTSET (1u << 26)
#define RELOAD 0x00FFFFFFu

static volatile uint32_t wraps;

void systick_handler(void) { wraps++; }

void icount_start(void) {
    SYST_RVR = RELOAD;
    SYST_CVR = 0;
    /* Core clock, interrupt on wrap, enabled. */
    SYST_CSR = 0x7u;
}

uint64_t icount_ticks(void) {
    uint32_t primask;
    __asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
    uint64_t w = wraps;
    uint32_t current = SYST_CVR;
    /* A wrap whose exception is still pending has reloaded the counter but is not counted. */
    if ((SCB_ICSR & ICSR_PENDSTSET) && current > RELOAD / 2) w++;
    __asm volatile("msr primask, %0" ::"r"(primask) : "memory");
    return w * ((uint64_t)RELOAD + 1) + (RELOAD - current);
}

uint64_t icount_calibrate(uint32_t n) {
    uint64_t t0 = icount_ticks();
    __asm volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n)::"cc");
    uint64_t t1 = icount_ticks();
    return (t1 - t0) * INSTRUCTIONS_PER_TICK;
}

/* ---- stack painting ---- */

extern uint32_t _stack_start, _stack_end;
#define PATTERN 0xC5ACCE55u

static uint32_t sp(void) {
    uint32_t v;
    __asm volatile("mov %0, sp" : "=r"(v));
    return v;
}

uint32_t stack_paint(void) {
    uint32_t bottom = (uint32_t)&_stack_end, top = (uint32_t)&_stack_start;
    uint32_t limit = sp() - STACK_MARGIN;
    for (uint32_t p = bottom; p + 4 <= limit; p += 4) *(volatile uint32_t *)p = PATTERN;
    return top - bottom;
}

uint32_t stack_high_water(void) {
    uint32_t bottom = (uint32_t)&_stack_end, top = (uint32_t)&_stack_start;
    uint32_t p = bottom;
    while (p < top && *(volatile uint32_t *)p == PATTERN) p += 4;
    return top - p;
}

uint32_t stack_depth(void) { return (uint32_t)&_stack_start - sp(); }
