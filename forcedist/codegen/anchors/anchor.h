/* The interface every anchor implements for harness.c. ANCHOR_N (joints) and ANCHOR_M
 * (tendons) are set on the compiler's command line. */
#ifndef ANCHOR_H
#define ANCHOR_H

/* Allocate what the solver needs, once, outside the timed calls; 0 on success. */
int anchor_init(void);

/* One solve of (7.6) for tau (n), K_des (n x n, column-major) and q (n): the forces into f (m);
 * the number of iterations, or -1 when the solver reports failure. */
int anchor_solve(const double* tau, const double* K_des, const double* q, double* f);

#endif
