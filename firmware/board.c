/* The test board of `make firmware-check`: a Cortex-M7 (QEMU's mps2-an500) solves the generated
 * package's test vectors, compiled in (board_vectors.h, written by firmware/check.py from the
 * package's test_vectors.txt), compares each answer with the Python solver's like the package's
 * main.c (same status, forces within 1e-9 N), and reports over semihosting; the emulator's exit
 * status is 0 only when every vector matched. No file system, no interrupts, no heap but
 * newlib's for snprintf.
 *
 * Instructions per solve: the board reads CMSDK APB timer 0 before and after each fd_solve and
 * prints the ticks between ("ticks solve<k> <n>"). Under QEMU's -icount the timer runs on a
 * virtual clock that advances a fixed time per instruction, so the ticks count instructions;
 * firmware/check.py converts them and checks the conversion on the calibration windows printed
 * first, whose instruction counts are known from their assembly ("ticks <name> <n>").
 *
 * Built with -DBOARD_COUNT_ONLY (and the package's <P>_WORST_CASE: every iteration of the cap
 * and the fallback run) it only counts: those answers are not the solver's. */
#include <math.h>
#include <stdio.h>

#include "fd.h"

typedef struct {
    double tau[FD_N], K_des[FD_N * FD_N], q[FD_N], f_prev[FD_M], f_expected[FD_M];
    int have_prev, status, certified;
} board_vector;

#include "board_vectors.h" /* static const board_vector board_vectors[] */

#define SYS_WRITE0 0x04
#define SYS_EXIT 0x18
#define APPLICATION_EXIT 0x20026 /* ADP_Stopped_ApplicationExit: QEMU exits with status 0 */
#define RUNTIME_ERROR 0x20023    /* ADP_Stopped_RunTimeErrorUnknown: QEMU exits with status 1 */

/* CMSDK APB timer 0: CTRL, VALUE (counts down from RELOAD, then reloads), RELOAD */
#define TIMER0 ((volatile unsigned long*)0x40000000u)
#define TIMER_CTRL 0
#define TIMER_VALUE 1
#define TIMER_RELOAD 2

#ifdef BOARD_COUNT_ONLY
#define BOARD_COMPARES 0
#else
#define BOARD_COMPARES 1
#endif

extern unsigned long _sidata[], _sdata[], _edata[], _sbss[], _ebss[];
void reset_handler(void);
void fault_handler(void);
int main(void);

static void semihost(int op, const void* arg) {
    register int r0 __asm__("r0") = op;
    register const void* r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
}

static void say(const char* text) { semihost(SYS_WRITE0, text); }

static void stop(int ok) {
    semihost(SYS_EXIT, (const void*)(ok ? APPLICATION_EXIT : RUNTIME_ERROR));
    for (;;) {
    }
}

void reset_handler(void) {
    volatile unsigned long* const cpacr = (volatile unsigned long*)0xE000ED88u;
    const unsigned long* src = _sidata;
    unsigned long* dst;
    *cpacr |= 0xFul << 20; /* CP10 and CP11 (the FPU) full access, before the first double */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (dst = _sdata; dst < _edata; ++dst) *dst = *src++;
    for (dst = _sbss; dst < _ebss; ++dst) *dst = 0;
    stop(main() == 0);
}

void fault_handler(void) {
    say("fault: the board stopped in an exception handler\n");
    stop(0);
}

/* The calibration windows: the timer ticks between two reads with nothing, 1000 nops, and a
 * two-instruction loop of 100000 iterations between them: 1, 1001 and 200001 instructions, one
 * of the two reads counted (firmware/check.py's CALIBRATION) */
static void calibrate(void) {
    volatile unsigned long* const value = &TIMER0[TIMER_VALUE];
    unsigned long before, after, n = 100000;
    char line[64];
    __asm__ volatile("ldr %0, [%2]\n\tldr %1, [%2]" : "=&r"(before), "=&r"(after) : "r"(value));
    snprintf(line, sizeof line, "ticks empty %lu\n", before - after);
    say(line);
    __asm__ volatile("ldr %0, [%2]\n\t.rept 1000\n\tnop\n\t.endr\n\tldr %1, [%2]"
                     : "=&r"(before), "=&r"(after)
                     : "r"(value));
    snprintf(line, sizeof line, "ticks nop1000 %lu\n", before - after);
    say(line);
    __asm__ volatile("ldr %0, [%3]\n1:\n\tsubs %2, %2, #1\n\tbne 1b\n\tldr %1, [%3]"
                     : "=&r"(before), "=&r"(after), "+r"(n)
                     : "r"(value)
                     : "cc");
    snprintf(line, sizeof line, "ticks loop100000 %lu\n", before - after);
    say(line);
}

int main(void) {
    const int count = (int)(sizeof board_vectors / sizeof board_vectors[0]);
    char line[160];
    double f[FD_M], worst = 0.0;
    fd_info info;
    int bad = 0, k, i;
    TIMER0[TIMER_CTRL] = 0;
    TIMER0[TIMER_RELOAD] = 0xFFFFFFFFul; /* a window's ticks: the difference modulo 2^32 */
    TIMER0[TIMER_VALUE] = 0xFFFFFFFFul;
    TIMER0[TIMER_CTRL] = 1; /* enable, no interrupt */
    calibrate();
    for (k = 0; k < count; ++k) {
        const board_vector* v = &board_vectors[k];
        const double* f_prev = v->have_prev ? v->f_prev : NULL;
        const unsigned long before = TIMER0[TIMER_VALUE];
        const int status = fd_solve(v->tau, v->K_des, v->q, f_prev, f, &info);
        const unsigned long ticks = before - TIMER0[TIMER_VALUE];
        double err = 0.0;
        snprintf(line, sizeof line, "ticks solve%d %lu\n", k, ticks);
        say(line);
        for (i = 0; i < FD_M; ++i) {
            double e = fabs(f[i] - v->f_expected[i]);
            err = e > err ? e : err;
        }
        worst = err > worst ? err : worst;
        if (BOARD_COMPARES &&
            (status != v->status || !(err <= 1e-9) || info.certified != v->certified)) {
            ++bad;
            snprintf(line, sizeof line,
                     "vector %d: status %d (expected %d), certified %d (expected %d), max force "
                     "difference %.3g N\n",
                     k, status, v->status, info.certified, v->certified, err);
            say(line);
        }
    }
    if (BOARD_COMPARES) {
        snprintf(line, sizeof line,
                 "%d/%d test vectors match (forces within 1e-9 N, same status and label); largest "
                 "force difference %.3g N\n",
                 count - bad, count, worst);
    } else {
        snprintf(line, sizeof line, "%d solves counted (answers not compared)\n", count);
    }
    say(line);
    return bad != 0 || count == 0;
}
