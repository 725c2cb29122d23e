/* The test board of `make firmware-check`: a Cortex-M7 (QEMU's mps2-an500) solves the generated
 * package's test vectors, compiled in (board_vectors.h, written by firmware/check.py from the
 * package's test_vectors.txt), compares each answer with the Python solver's like the package's
 * main.c (same status, forces within 1e-9 N), and reports over semihosting; the emulator's exit
 * status is 0 only when every vector matched. No file system, no interrupts, no heap but
 * newlib's for snprintf. */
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

int main(void) {
    const int count = (int)(sizeof board_vectors / sizeof board_vectors[0]);
    char line[160];
    double f[FD_M], worst = 0.0;
    fd_info info;
    int bad = 0, k, i;
    for (k = 0; k < count; ++k) {
        const board_vector* v = &board_vectors[k];
        int status = fd_solve(v->tau, v->K_des, v->q, v->have_prev ? v->f_prev : NULL, f, &info);
        double err = 0.0;
        for (i = 0; i < FD_M; ++i) {
            double e = fabs(f[i] - v->f_expected[i]);
            err = e > err ? e : err;
        }
        worst = err > worst ? err : worst;
        if (status != v->status || !(err <= 1e-9) || info.certified != v->certified) {
            ++bad;
            snprintf(line, sizeof line,
                     "vector %d: status %d (expected %d), certified %d (expected %d), max force "
                     "difference %.3g N\n",
                     k, status, v->status, info.certified, v->certified, err);
            say(line);
        }
    }
    snprintf(line, sizeof line,
             "%d/%d test vectors match (forces within 1e-9 N, same status and label); largest force "
             "difference %.3g N\n",
             count - bad, count, worst);
    say(line);
    return bad != 0 || count == 0;
}
