/* anchor:casadi-sqp-qrqp-gn: CasADi's own sqpmethod with its qrqp QP solver and a Gauss-Newton
 * Hessian (the hess_lag option), generated to C by CasADi (anchor_sqp.c, the whole solver:
 * the torque-exact start nearest mid-range, the SQP iterations, qrqp). This file only gives it
 * the harness's interface. */
#include <stdlib.h>

#include "anchor.h"
#include "anchor_sqp.h"

static casadi_real* w;
static casadi_int* iw;
static const casadi_real** arg;
static casadi_real** res;
static int mem;

int anchor_init(void) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    anchor_sqp_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    w = (casadi_real*)malloc((size_t)(sz_w + 1) * sizeof *w);
    iw = (casadi_int*)malloc((size_t)(sz_iw + 1) * sizeof *iw);
    arg = (const casadi_real**)malloc((size_t)(sz_arg + 1) * sizeof *arg);
    res = (casadi_real**)malloc((size_t)(sz_res + 1) * sizeof *res);
    anchor_sqp_incref();
    mem = anchor_sqp_checkout();
    return w == NULL || iw == NULL || arg == NULL || res == NULL || mem < 0;
}

int anchor_solve(const double* tau, const double* K_des, const double* q, double* f) {
    arg[0] = tau;
    arg[1] = K_des;
    arg[2] = q;
    res[0] = f;
    /* the generated solver returns nonzero on failure; it reports no iteration count */
    return anchor_sqp(arg, res, iw, w, mem) != 0 ? -1 : 0;
}
