/* The anchors' timing harness, the same measurement as the forcedist package's timing.c:
 *   ./anchor SUITE [REPEATS]   every request solved REPEATS times, each call timed with
 *                              clock_gettime(CLOCK_MONOTONIC); one JSON object (ns)
 * Built with -DANCHOR_SOLVE it solves each request once and prints one line per request: the
 * iterations (-1: failed), then the m forces; with -DANCHOR_CALLGRIND too, each solve runs
 * between CALLGRIND_ZERO_STATS and CALLGRIND_DUMP_STATS, so that callgrind writes one
 * instruction count per solve.
 * SUITE: one request a line, tau (n), K_des (n x n, column-major), q (n). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "anchor.h"
#ifdef ANCHOR_CALLGRIND
#include <valgrind/callgrind.h>
#endif

#define ANCHOR_INPUTS (ANCHOR_N + ANCHOR_N * ANCHOR_N + ANCHOR_N)

static double now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static int compare(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

static void split(const double* v, const double** tau, const double** K, const double** q) {
    *tau = v;
    *K = v + ANCHOR_N;
    *q = v + ANCHOR_N + ANCHOR_N * ANCHOR_N;
}

#ifdef ANCHOR_SOLVE
static int solve_suite(const double* v, int count) {
    double f[ANCHOR_M];
    const double *tau, *K, *q;
    int i, j, it;
    for (i = 0; i < count; ++i) {
        split(v + (long)i * ANCHOR_INPUTS, &tau, &K, &q);
#ifdef ANCHOR_CALLGRIND
        CALLGRIND_ZERO_STATS;
#endif
        it = anchor_solve(tau, K, q, f);
#ifdef ANCHOR_CALLGRIND
        CALLGRIND_DUMP_STATS;
#endif
        printf("%d", it);
        for (j = 0; j < ANCHOR_M; ++j) printf(" %.17g", f[j]);
        printf("\n");
    }
    return 0;
}
#else
static int time_suite(const double* v, int count, int repeats) {
    double f[ANCHOR_M], *samples, mean = 0.0;
    const double *tau, *K, *q;
    long n = (long)count * repeats, j;
    int i, r, it, iterations_max = 0, failures = 0;
    samples = (double*)malloc((size_t)n * sizeof *samples);
    if (samples == NULL) return 2;
    for (i = 0; i < count; ++i) { /* warm-up pass: iterations and failures */
        split(v + (long)i * ANCHOR_INPUTS, &tau, &K, &q);
        it = anchor_solve(tau, K, q, f);
        if (it < 0) ++failures;
        if (it > iterations_max) iterations_max = it;
    }
    for (r = 0; r < repeats; ++r) {
        for (i = 0; i < count; ++i) {
            double t0;
            split(v + (long)i * ANCHOR_INPUTS, &tau, &K, &q);
            t0 = now_ns();
            anchor_solve(tau, K, q, f);
            samples[(long)r * count + i] = now_ns() - t0;
        }
    }
    for (j = 0; j < n; ++j) mean += samples[j] / (double)n;
    qsort(samples, (size_t)n, sizeof *samples, compare);
    printf("{\"requests\": %d, \"repeats\": %d, \"median_ns\": %.1f, \"p99_ns\": %.1f, "
           "\"max_ns\": %.1f, \"min_ns\": %.1f, \"mean_ns\": %.1f, \"iterations_max\": %d, "
           "\"failures\": %d}\n",
           count, repeats, samples[n / 2], samples[(long)(0.99 * (double)(n - 1))], samples[n - 1],
           samples[0], mean, iterations_max, failures);
    free(samples);
    return 0;
}
#endif

int main(int argc, char** argv) {
    FILE* fh;
    double* v = NULL;
    long count = 0, capacity = 0, k;
    int repeats = argc > 2 ? atoi(argv[2]) : 100, rc;
    if (argc < 2 || repeats < 1 || (fh = fopen(argv[1], "r")) == NULL) {
        fprintf(stderr, "usage: %s SUITE [REPEATS]\n", argv[0]);
        return 2;
    }
    for (;;) {
        if (count == capacity) {
            double* grown;
            capacity = capacity ? 2 * capacity : 64;
            grown = (double*)realloc(v, (size_t)(capacity * ANCHOR_INPUTS) * sizeof *v);
            if (grown == NULL) return 2;
            v = grown;
        }
        for (k = 0; k < ANCHOR_INPUTS; ++k)
            if (fscanf(fh, "%lf", &v[count * ANCHOR_INPUTS + k]) != 1) break;
        if (k < ANCHOR_INPUTS) break;
        ++count;
    }
    fclose(fh);
    if (count == 0 || anchor_init() != 0) return 2;
#ifdef ANCHOR_SOLVE
    rc = solve_suite(v, (int)count);
#else
    rc = time_suite(v, (int)count, repeats);
#endif
    free(v);
    return rc;
}
