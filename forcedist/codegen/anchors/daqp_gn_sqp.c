/* anchor:daqp-gn-sqp, a Gauss-Newton SQP for (7.6) in the kernel coordinates, each QP solved
 * by DAQP (daqp/, MIT licence). The per-request data, the residual r and its Jacobian come from
 * CasADi-generated functions (anchor_functions.c, the same input check, data vector and
 * residual as forcedist's exported solvers); this file is the loop:
 *
 *   f(alpha) = f_0 + W alpha;  start alpha = W^T f_mid (the torque-exact forces nearest
 *   mid-range); per iteration the QP   min_d 0.5 d^T (J^T J) d + (J^T r)^T d
 *                                      s.t. f_min - f <= W d <= f_max - f
 *   then the full step while the iterate is out of bounds (the rows are linear: one full step
 *   makes it feasible), else an Armijo backtracking on 0.5 ||r||^2; it stops when the
 *   predicted decrease or the step is negligible, or after ANCHOR_MAX_ITER QPs. */
#include <math.h>
#include <stdlib.h>

#include "anchor.h"
#include "anchor_functions.h"
#include "api.h"
#include "auxiliary.h"
#include "utils.h"

#define ANCHOR_MAX_ITER 50
#define ANCHOR_MAX_LS 30
#define ANCHOR_ARMIJO 1e-4
/* stop when the predicted decrease -g'd is below this times max(J, ANCHOR_J_FLOOR) */
#define ANCHOR_DECREASE_TOL 1e-10
#define ANCHOR_J_FLOOR 1e-3
/* or when the step moves no force by more than this (N) */
#define ANCHOR_STEP_TOL 1e-10

static const double lo[ANCHOR_M] = {ANCHOR_F_MIN};
static const double hi[ANCHOR_M] = {ANCHOR_F_MAX};
static casadi_real* w;
static casadi_int* iw;
static const casadi_real** arg;
static casadi_real** res;
static DAQPSettings settings;
/* one DAQP workspace for every QP: set up once, its LDP updated per QP (DAQP's documented
 * update path), the working set cleared at each request and kept between its iterations */
static double H[ANCHOR_R * ANCHOR_R], g[ANCHOR_R], A[ANCHOR_M * ANCHOR_R], bl[ANCHOR_M],
    bu[ANCHOR_M];
static DAQPProblem qp = {ANCHOR_R, ANCHOR_M, 0, H, g, A, bu, bl, NULL, NULL, 0, 0};
static DAQPWorkspace work;
#define ANCHOR_UPDATE (DAQP_UPDATE_Rinv | DAQP_UPDATE_M | DAQP_UPDATE_v | DAQP_UPDATE_d)

int anchor_init(void) {
    casadi_int sz_arg = 0, sz_res = 0, sz_iw = 0, sz_w = 0, a, r, i_, w_;
    int (*works[4])(casadi_int*, casadi_int*, casadi_int*, casadi_int*) = {
        anchor_setup_work, anchor_start_work, anchor_gn_work, anchor_cost_work};
    int i;
    for (i = 0; i < 4; ++i) { /* the largest of each buffer over the four functions */
        works[i](&a, &r, &i_, &w_);
        sz_arg = a > sz_arg ? a : sz_arg;
        sz_res = r > sz_res ? r : sz_res;
        sz_iw = i_ > sz_iw ? i_ : sz_iw;
        sz_w = w_ > sz_w ? w_ : sz_w;
    }
    w = (casadi_real*)malloc((size_t)(sz_w + 1) * sizeof *w);
    iw = (casadi_int*)malloc((size_t)(sz_iw + 1) * sizeof *iw);
    arg = (const casadi_real**)malloc((size_t)(sz_arg + 1) * sizeof *arg);
    res = (casadi_real**)malloc((size_t)(sz_res + 1) * sizeof *res);
    daqp_default_settings(&settings);
    settings.primal_tol = 1e-9;
    work.settings = &settings;
    /* a placeholder QP for the setup (sizes, allocation); each QP overwrites all of it */
    for (i = 0; i < ANCHOR_R; ++i) H[i * (ANCHOR_R + 1)] = 1.0;
    for (i = 0; i < ANCHOR_M; ++i) {
        A[i * ANCHOR_R + i % ANCHOR_R] = 1.0;
        bl[i] = -1.0;
        bu[i] = 1.0;
    }
    if (setup_daqp(&qp, &work, NULL) < 0) return 1;
    return w == NULL || iw == NULL || arg == NULL || res == NULL;
}

static void cost(const double* alpha, const double* data, double* f, double* J) {
    arg[0] = alpha;
    arg[1] = data;
    res[0] = f;
    res[1] = J;
    anchor_cost(arg, res, iw, w, 0);
}

int anchor_solve(const double* tau, const double* K_des, const double* q, double* f) {
    double data[ANCHOR_DATA], valid, alpha[ANCHOR_R], trial[ANCHOR_R], d[ANCHOR_R],
        lam[ANCHOR_M], W[ANCHOR_M * ANCHOR_R], J, J_trial, slope, t, move, zero = 0;
    DAQPResult out;
    int it, ls, i, j, feasible = 0, qps = 0;
    arg[0] = tau;
    arg[1] = K_des;
    arg[2] = q;
    arg[3] = f; /* f_prev: unused (have_prev = 0) */
    arg[4] = &zero;
    res[0] = data;
    res[1] = &valid;
    res[2] = f; /* the safe forces, the answer to an invalid request */
    anchor_setup(arg, res, iw, w, 0);
    if (valid == 0) return -1;
    arg[0] = data;
    res[0] = alpha;
    anchor_start(arg, res, iw, w, 0);
    out.x = d;
    out.lam = lam;
    daqp_deactivate_constraints(&work);
    for (it = 0; it < ANCHOR_MAX_ITER; ++it) {
        arg[0] = alpha;
        arg[1] = data;
        res[0] = f;
        res[1] = &J;
        res[2] = H;
        res[3] = g;
        res[4] = W;
        anchor_gn(arg, res, iw, w, 0);
        if (it == 0) {
            for (i = 0, feasible = 1; i < ANCHOR_M; ++i) feasible &= f[i] >= lo[i] && f[i] <= hi[i];
        }
        for (i = 0; i < ANCHOR_M; ++i) {
            bl[i] = lo[i] - f[i];
            bu[i] = hi[i] - f[i];
            for (j = 0; j < ANCHOR_R; ++j) A[i * ANCHOR_R + j] = W[i + j * ANCHOR_M];
        }
        out.exitflag = daqp_update_ldp(ANCHOR_UPDATE, &work, &qp);
        if (out.exitflag >= 0) daqp_solve(&out, &work);
        ++qps;
        if (out.exitflag < 0) {
            if (!feasible) return -1; /* an infeasible torque */
            break;
        }
        for (j = 0, slope = 0; j < ANCHOR_R; ++j) slope += g[j] * d[j];
        t = 1.0;
        if (feasible) {
            if (-slope <= ANCHOR_DECREASE_TOL * (J > ANCHOR_J_FLOOR ? J : ANCHOR_J_FLOOR)) break;
            for (ls = 0; ls < ANCHOR_MAX_LS; ++ls, t *= 0.5) {
                for (j = 0; j < ANCHOR_R; ++j) trial[j] = alpha[j] + t * d[j];
                cost(trial, data, f, &J_trial);
                if (J_trial <= J + ANCHOR_ARMIJO * t * slope) break;
            }
        }
        feasible = 1;
        for (j = 0; j < ANCHOR_R; ++j) alpha[j] += t * d[j];
        for (i = 0, move = 0; i < ANCHOR_M; ++i) {
            double df = 0;
            for (j = 0; j < ANCHOR_R; ++j) df += W[i + j * ANCHOR_M] * t * d[j];
            move = fabs(df) > move ? fabs(df) : move;
        }
        if (move <= ANCHOR_STEP_TOL) break;
    }
    cost(alpha, data, f, &J);
    /* the QP's rows hold to DAQP's primal tolerance: clip onto the box exactly */
    for (i = 0; i < ANCHOR_M; ++i) f[i] = f[i] < lo[i] ? lo[i] : f[i] > hi[i] ? hi[i] : f[i];
    return qps;
}
