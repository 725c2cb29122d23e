/* Fuzzing the generated C solver (tests/hostile/test_c_fuzz.py builds it with the package under
 * gcc -fsanitize=address,undefined -fno-sanitize-recover=all).
 *   ./fuzz SEEDS COUNT RNG_SEED
 * SEEDS is a vector file of the package (fd_vectors.h); each of COUNT inputs is a seed vector
 * mutated at random: scaled, entries replaced by special values (0, subnormals, the input limit
 * and just above it, NaN, Inf, 1e308, random bit patterns), torques put exactly on the boundary
 * of what the force box allows (tau = P^T f with f at a corner, or a face), asymmetric K_des,
 * previous forces absent, inside, outside the box or NaN. Every call is checked against the
 * header's promise:
 *   - the status is one of the five codes, info agrees, 0 <= iterations <= FD_MAX_ITER;
 *   - the forces are finite and inside [f_min, f_max];
 *   - solved and iteration limit: the torque is exact (|P^T f - tau| <= 1e-9 (1 + |tau|));
 *   - numerical failure and invalid input: the forces are the safe ones (f_prev when given and
 *     inside the box, else the pretension).
 * Prints one JSON object (counts); exit status 1 when any check failed. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fd.h"
#include "fd_vectors.h"
#include "fuzz_model.h" /* FZ_F_MIN, FZ_F_MAX, FZ_P (M x N, row-major), written by the test */

#define MAX_SEEDS 4096

static uint64_t rng_state;

static uint64_t next_u64(void) { /* splitmix64 */
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static double uniform(void) { return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0); }

static int below(int n) { return (int)(next_u64() % (uint64_t)n); }

static double special(void) {
    static const double table[] = {0.0, -0.0, 5e-324, -5e-324, 1e-300, 2.2250738585072014e-308,
                                   1e12, -1e12, 1.000000000001e12, -1.000000000001e12, 1e308,
                                   -1e308, 1e-9, 1.0, -1.0, 1e6};
    int k = below(20);
    uint64_t bits;
    double x;
    if (k < 16) return table[k];
    if (k == 16) return NAN;
    if (k == 17) return INFINITY;
    if (k == 18) return -INFINITY;
    bits = next_u64();
    memcpy(&x, &bits, sizeof x);
    return x;
}

static double* entry(fd_vector* v) {
    int k = below(FD_N + FD_N * FD_N + FD_N);
    if (k < FD_N) return &v->tau[k];
    k -= FD_N;
    if (k < FD_N * FD_N) return &v->K_des[k];
    return &v->q[k - FD_N * FD_N];
}

static void boundary_torque(fd_vector* v) {
    double f[FD_M];
    int i, j, face = below(FD_M);
    for (i = 0; i < FD_M; ++i) {
        int c = below(3);
        f[i] = c == 0 ? FZ_F_MIN[i] : c == 1 ? FZ_F_MAX[i] : FZ_F_MIN[i] + uniform() * (FZ_F_MAX[i] - FZ_F_MIN[i]);
    }
    f[face] = below(2) ? FZ_F_MIN[face] : FZ_F_MAX[face];
    for (j = 0; j < FD_N; ++j) {
        double t = 0.0;
        for (i = 0; i < FD_M; ++i) t += FZ_P[i * FD_N + j] * f[i];
        v->tau[j] = below(4) ? t : t * (1.0 + (uniform() - 0.5) * 1e-12);
    }
}

static void mutate(fd_vector* v) {
    int kind = below(10), i, j;
    double s;
    switch (kind) {
        case 0:
            break;
        case 1:
            s = pow(10.0, 6.0 * uniform() - 3.0);
            for (i = 0; i < FD_N; ++i) v->tau[i] *= s;
            break;
        case 2:
            s = pow(10.0, 6.0 * uniform() - 3.0);
            for (i = 0; i < FD_N * FD_N; ++i) v->K_des[i] *= s;
            break;
        case 3:
        case 4:
            for (j = 1 + below(kind == 3 ? 1 : 4); j > 0; --j) *entry(v) = special();
            break;
        case 5:
        case 6:
            boundary_torque(v);
            break;
        case 7:
            for (i = 0; i < FD_N + FD_N * FD_N + FD_N; ++i) *entry(v) *= 1.0 + (uniform() - 0.5) * 2e-6;
            break;
        case 8: /* symmetric change of one K_des pair */
            i = below(FD_N);
            j = below(FD_N);
            s = (uniform() - 0.5) * pow(10.0, 8.0 * uniform() - 2.0);
            v->K_des[i + FD_N * j] += s;
            if (below(5)) v->K_des[j + FD_N * i] = v->K_des[i + FD_N * j];
            break;
        default:
            boundary_torque(v);
            *entry(v) = special();
            break;
    }
    switch (below(5)) { /* previous forces */
        case 0:
            v->have_prev = 0;
            break;
        case 1:
            v->have_prev = 1;
            for (i = 0; i < FD_M; ++i) v->f_prev[i] = FZ_F_MIN[i] + uniform() * (FZ_F_MAX[i] - FZ_F_MIN[i]);
            break;
        case 2:
            v->have_prev = 1;
            v->f_prev[below(FD_M)] = special();
            break;
        default:
            break; /* as in the seed */
    }
}

static int in_box(const double* f) {
    int i;
    for (i = 0; i < FD_M; ++i) {
        if (!(f[i] >= FZ_F_MIN[i] && f[i] <= FZ_F_MAX[i])) return 0;
    }
    return 1;
}

int main(int argc, char** argv) {
    static fd_vector seeds[MAX_SEEDS];
    static fd_workspace ws;
    long count, n, bad = 0, by_status[5] = {0}, failures[5] = {0};
    int nseeds = 0, i;
    FILE* fh;
    if (argc != 4) {
        fprintf(stderr, "usage: fuzz SEEDS COUNT RNG_SEED\n");
        return 2;
    }
    fh = fopen(argv[1], "r");
    if (fh == NULL) return 2;
    while (nseeds < MAX_SEEDS && fd_read_vector(fh, &seeds[nseeds])) ++nseeds;
    fclose(fh);
    if (nseeds == 0) return 2;
    count = atol(argv[2]);
    rng_state = (uint64_t)atoll(argv[3]);
    for (n = 0; n < count; ++n) {
        fd_vector v = seeds[below(nseeds)];
        fd_info info;
        double f[FD_M], tau_err = 0.0, tau_max = 0.0;
        const double* prev;
        int code, ok = 1, j, check = -1;
        mutate(&v);
        prev = v.have_prev ? v.f_prev : NULL;
        code = fd_solve_ws(v.tau, v.K_des, v.q, prev, f, &info, &ws);
        if (code < 0 || code > 4 || info.status != code || info.iterations < 0 ||
            info.iterations > FD_MAX_ITER) {
            ok = 0;
            check = 0;
        } else {
            ++by_status[code];
        }
        for (i = 0; ok && i < FD_M; ++i) {
            if (!isfinite(f[i])) ok = 0, check = 1;
        }
        if (ok && !in_box(f)) ok = 0, check = 1;
        if (ok && (code == FD_SOLVED || code == FD_ITERATION_LIMIT)) {
            for (j = 0; j < FD_N; ++j) {
                double t = 0.0;
                for (i = 0; i < FD_M; ++i) t += FZ_P[i * FD_N + j] * f[i];
                tau_err = fmax(tau_err, fabs(t - v.tau[j]));
                tau_max = fmax(tau_max, fabs(v.tau[j]));
            }
            if (!(tau_err <= 1e-9 * (1.0 + tau_max))) ok = 0, check = 2;
        }
        if (ok && (code == FD_NUMERICAL_FAILURE || code == FD_INVALID_INPUT)) {
            const double* safe = prev != NULL && in_box(prev) ? prev : FZ_PRETENSION;
            for (i = 0; i < FD_M; ++i) {
                if (f[i] != safe[i]) ok = 0, check = 3;
            }
        }
        if (!ok) {
            ++bad;
            ++failures[check];
            if (bad <= 5) {
                fprintf(stderr, "input %ld: check %d failed, status %d, tau error %.3g; tau", n,
                        check, code, tau_err);
                for (j = 0; j < FD_N; ++j) fprintf(stderr, " %.17g", v.tau[j]);
                fprintf(stderr, "\n");
            }
        }
    }
    printf("{\"inputs\": %ld, \"failed\": %ld, \"failed_by_check\": {\"status\": %ld, "
           "\"bounds\": %ld, \"torque\": %ld, \"safe_forces\": %ld}, \"by_status\": "
           "{\"solved\": %ld, \"infeasible_torque\": %ld, \"iteration_limit\": %ld, "
           "\"numerical_failure\": %ld, \"invalid_input\": %ld}}\n",
           count, bad, failures[0], failures[1], failures[2], failures[3], by_status[0],
           by_status[1], by_status[2], by_status[3], by_status[4]);
    return bad != 0;
}
