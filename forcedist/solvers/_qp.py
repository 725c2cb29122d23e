"""What the QP/LP solvers share: the linearised stiffness error, the QP backends, one LP, the
repair that makes forces exactly feasible, and the status check on the returned forces.

Every QP here is a least-squares QP in the forces,

    min_f  0.5 ||J f + c||^2   s.t.   P(q)^T f = tau_des,   f_min <= f <= f_max,

and every backend receives it in this one form (:class:`LeastSquaresQp`); the backends are rows
of the data table :data:`QP_BACKENDS`, and the solvers that use a QP loop over that table.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, Protocol

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from forcedist.backend import CASADI
from forcedist.errors import FieldError, SolverUnavailableError
from forcedist.feasibility import TORQUE_TOL
from forcedist.model import HandModel
from forcedist.problem import Status
from forcedist.symbolic import casadi_params
from formulations.base import Formulation, StiffnessOptions, objective


class StiffnessLinearisation:
    """The weighted stiffness residual e(f) = vec(W o (K_q(f, q) - K_des)) of a formulation, its
    Jacobian J = de/df and the formulation's objective, as CasADi functions of (f, request
    parameters), built once per model from the symbolic definitions (model.joint_stiffness,
    model.tendon_stiffness through ``formulation.terms``). Around f_k, linearising k_t(f) gives
    e(f) ~ e(f_k) + J (f - f_k): the stiffness error becomes the convex quadratic
    0.5 ||J f + (e - J f_k)||^2 (Gauss-Newton); exact when e is affine in f. The curvature the
    linearisation drops, S = sum_j e_j d^2 e_j / df^2 (the objective's Hessian minus J^T J;
    indefinite in general), comes with it."""

    def __init__(self, model: HandModel, formulation: Formulation, fopts: StiffnessOptions) -> None:
        params, p = casadi_params(model)
        f = ca.SX.sym("f", model.m)
        terms = formulation.terms(CASADI, model, f, params, fopts)
        e = ca.vec(terms.stiffness)
        cost = objective(CASADI, terms, "fro")
        J = ca.jacobian(e, f)
        S = ca.hessian(cost, f)[0] - J.T @ J
        self._linearise = ca.Function("linearise", [f, p], [cost, e, J, S])
        self._cost = ca.Function("cost", [f, p], [cost])

    def linearise(
        self, f: np.ndarray, p: np.ndarray
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """(objective, e, J, S) at forces f for the packed request parameters p."""
        cost, e, J, S = self._linearise(f, p)
        return float(cost), np.asarray(e).ravel(), np.asarray(J), np.asarray(S)

    def cost(self, f: np.ndarray, p: np.ndarray) -> float:
        """The formulation's objective at f."""
        return float(self._cost(f, p))


def require_norm(solver: str, fopts: StiffnessOptions, norm: Literal["fro", "max"]) -> None:
    """The solvers here minimise one norm each; a mismatch is a user error naming the option."""
    if fopts.norm != norm:
        raise FieldError("norm", f"solver {solver!r} minimises the {norm!r} norm; use norm={norm}")


# -- QP backends ------------------------------------------------------------------------------


class LeastSquaresQp(Protocol):
    """min 0.5 ||J x + c||^2 s.t. A x = b, lb <= x <= ub, with the bounds and the shapes fixed
    when the backend is built; ``solve`` returns x, or None when the backend reports failure."""

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None: ...


@dataclass(frozen=True)
class QpShape:
    rows: int  #: rows of J
    m: int  #: variables
    n_eq: int  #: equality constraints
    lb: np.ndarray
    ub: np.ndarray


def _conditioned(
    J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The same QP, better posed for the backends: J^T J scaled to unit mean diagonal and the
    equality rows to unit norm (so that absolute tolerances mean the same on every model:
    moment arms are ~1e-2 m), and the residual A x - b appended to the least squares. That term
    is zero on the feasible set, so the minimiser is unchanged, but it makes the Hessian definite
    off the torque kernel: antagonistic tendons with parallel moment-arm rows leave J^T J
    singular there (dual active-set methods such as DAQP fail on it)."""
    s = np.sqrt(J.shape[1] / max(float(np.sum(J * J)), np.finfo(float).tiny))
    d = 1.0 / np.linalg.norm(A, axis=1)
    A, b = d[:, None] * A, d * b
    return np.vstack([s * J, A]), np.concatenate([s * c, -b]), A, b


class _HessianQp:
    """Backends that take H = J^T J and g = J^T c."""

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        J, c, A, b = _conditioned(J, c, A, b)
        return self.solve_qp(J.T @ J, J.T @ c, A, b, x0)

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        raise NotImplementedError


PROXQP_MAX_ITER = 1000


class ProxsuiteQp(_HessianQp):
    """ProxQP dense through proxsuite's own API: one QP object, initialised once, then updated in
    place (the factorisation workspace is reused; each solve starts from the equality-constrained
    initial guess)."""

    def __init__(self, shape: QpShape) -> None:
        from proxsuite import proxqp

        self._proxqp = proxqp
        self.qp = proxqp.dense.QP(shape.m, shape.n_eq, 0, box_constraints=True)
        self.qp.settings.eps_abs = 1e-11
        self.qp.settings.eps_rel = 0.0
        # an infeasible QP (infeasible torque) otherwise runs ProxQP's default 10,000 outer
        # iterations: 20-50 s; converging QPs here take a few dozen
        self.qp.settings.max_iter = PROXQP_MAX_ITER
        self.qp.settings.verbose = False
        # warm-starting from the previous QP's solution (another request's, often) made ProxQP
        # need thousands of iterations on some requests; the equality-constrained guess does not
        self.qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        self.lb, self.ub = shape.lb, shape.ub
        self.initialised = False

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        if self.initialised:
            self.qp.update(H=H, g=g, A=A, b=b, update_preconditioner=True)
        else:
            self.qp.init(H, g, A, b, None, None, None, self.lb, self.ub)
            self.initialised = True
        self.qp.solve()
        if self.qp.results.info.status != self._proxqp.QPSolverOutput.PROXQP_SOLVED:
            return None
        return np.array(self.qp.results.x)


class ClarabelQp(_HessianQp):
    """Clarabel through its own API: the solver object is built on the first call and its data
    updated in place afterwards (same sparsity pattern: the full upper triangle of H and a dense
    equality block). An interior-point method: nothing to warm-start."""

    def __init__(self, shape: QpShape) -> None:
        import clarabel

        self._clarabel = clarabel
        m, k = shape.m, shape.n_eq
        self.rows, self.cols = np.triu_indices(m)
        order = np.lexsort((self.rows, self.cols))  # CSC: column-major
        self.rows, self.cols = self.rows[order], self.cols[order]
        self.h_indptr = np.searchsorted(self.cols, np.arange(m + 1))
        # constraints [A; I; -I] x + s = [b; ub; -lb], s in {0}^k x R_+^{2m}
        self.a_indices = np.concatenate([np.r_[np.arange(k), k + j, k + m + j] for j in range(m)])
        self.a_indptr = np.arange(m + 1) * (k + 2)
        self.shape = shape
        self.cones = [clarabel.ZeroConeT(k), clarabel.NonnegativeConeT(2 * m)]
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self.settings.presolve_enable = False  # keeps data updates allowed
        self.settings.tol_gap_abs = self.settings.tol_gap_rel = 1e-11
        self.settings.tol_feas = 1e-11
        self.solver: Any = None

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        sh = self.shape
        m, k = sh.m, sh.n_eq
        Hc = sp.csc_matrix((H[self.rows, self.cols], self.rows, self.h_indptr), shape=(m, m))
        data = np.concatenate([np.r_[A[:, j], 1.0, -1.0] for j in range(m)])
        Ac = sp.csc_matrix((data, self.a_indices, self.a_indptr), shape=(k + 2 * m, m))
        rhs = np.concatenate([b, sh.ub, -sh.lb])
        if self.solver is None:
            self.solver = self._clarabel.DefaultSolver(Hc, g, Ac, rhs, self.cones, self.settings)
        else:
            self.solver.update(P=Hc, q=g, A=Ac, b=rhs)
        sol = self.solver.solve()
        if sol.status != self._clarabel.SolverStatus.Solved:
            return None
        return np.array(sol.x)


class QpsolversQp(_HessianQp):
    """One qpsolvers backend through ``qpsolvers.solve_qp``; settings pass straight through.
    Sparse-only backends get the matrices as CSC (qpsolvers would convert them with a warning)."""

    def __init__(self, shape: QpShape, name: str, settings: dict[str, Any], warm: bool) -> None:
        import qpsolvers

        self._solve_qp = qpsolvers.solve_qp
        self.name, self.settings, self.warm = name, settings, warm
        self.sparse = name not in qpsolvers.dense_solvers
        self.lb, self.ub = shape.lb, shape.ub

    def solve_qp(
        self, H: np.ndarray, g: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        if self.sparse:
            H, A = sp.csc_matrix(H), sp.csc_matrix(A)
        x = self._solve_qp(
            H,
            g,
            A=A,
            b=b,
            lb=self.lb,
            ub=self.ub,
            solver=self.name,
            initvals=x0 if self.warm else None,
            **self.settings,
        )
        return None if x is None else np.asarray(x, float)


class CvxpyQp:
    """The least-squares QP written once in cvxpy with J, c, A, b as Parameters (DPP: cvxpy
    compiles the problem once in ``__init__``; each solve only substitutes the values), solved by
    Clarabel."""

    def __init__(self, shape: QpShape) -> None:
        import cvxpy as cp

        self._cp = cp
        x = cp.Variable(shape.m)
        rows = shape.rows + shape.n_eq  # with the torque rows of _conditioned
        self.J = cp.Parameter((rows, shape.m))
        self.c = cp.Parameter(rows)
        self.A = cp.Parameter((shape.n_eq, shape.m))
        self.b = cp.Parameter(shape.n_eq)
        self.x = x
        self.problem = cp.Problem(
            cp.Minimize(0.5 * cp.sum_squares(self.J @ x + self.c)),
            [self.A @ x == self.b, x >= shape.lb, x <= shape.ub],
        )
        assert self.problem.is_dpp()
        # compile once now (the first solve would otherwise pay it)
        self.problem.get_problem_data(cp.CLARABEL)

    def solve(
        self, J: np.ndarray, c: np.ndarray, A: np.ndarray, b: np.ndarray, x0: np.ndarray
    ) -> np.ndarray | None:
        J, c, A, b = _conditioned(J, c, A, b)
        self.J.value, self.c.value, self.A.value, self.b.value = J, c, A, b
        try:
            self.problem.solve(
                solver=self._cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11
            )
        except self._cp.SolverError:
            return None
        if self.problem.status != self._cp.OPTIMAL:
            return None
        return np.array(self.x.value)


@dataclass(frozen=True)
class QpBackend:
    key: str  #: the solver-name suffix and the value of the ``backend`` options
    summary: str
    requires: tuple[str, ...]  #: modules it imports
    build: Callable[[QpShape], LeastSquaresQp]

    @property
    def installed(self) -> bool:
        return all(importlib.util.find_spec(mod) is not None for mod in self.requires)

    def check_installed(self) -> None:
        missing = [mod for mod in self.requires if importlib.util.find_spec(mod) is None]
        if missing:
            raise SolverUnavailableError(
                f"QP backend {self.key!r} needs {', '.join(missing)}, which is not installed: "
                f"pip install {' '.join(missing)}"
            )


def _qpsolvers(name: str, settings: dict[str, Any], warm: bool) -> Callable[[QpShape], Any]:
    return lambda shape: QpsolversQp(shape, name, settings, warm)


_TIGHT = 1e-11
#: qpsolvers backends: (qpsolvers name, key here, module, warm start, settings). ``warm``: the
#: backend uses ``initvals`` (the others ignore it or warn). The settings ask for tolerances
#: near machine precision: the first-order methods' defaults (~1e-3..1e-5) are too loose for a
#: 1e-4 relative optimum of (7.6).
_QPSOLVERS: tuple[tuple[str, str, str, bool, dict[str, Any]], ...] = (
    ("daqp", "daqp", "daqp", False, {}),
    ("quadprog", "quadprog", "quadprog", False, {}),
    (
        "osqp",
        "osqp",
        "osqp",
        True,
        {"eps_abs": _TIGHT, "eps_rel": _TIGHT, "max_iter": 100_000, "raise_error": False},
    ),
    ("piqp", "piqp", "piqp", False, {"eps_abs": _TIGHT, "eps_rel": _TIGHT}),
    (
        "proxqp",
        "qpsolvers-proxqp",
        "proxsuite",
        True,
        {"eps_abs": _TIGHT, "eps_rel": 0.0, "max_iter": PROXQP_MAX_ITER},
    ),
    (
        "clarabel",
        "qpsolvers-clarabel",
        "clarabel",
        False,
        {"tol_gap_abs": _TIGHT, "tol_gap_rel": _TIGHT, "tol_feas": _TIGHT},
    ),
    (
        "highs",
        "highs",
        "highspy",
        False,
        {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    ),
    ("scs", "scs", "scs", True, {"eps_abs": _TIGHT, "eps_rel": _TIGHT, "max_iters": 100_000}),
)

QP_BACKENDS: dict[str, QpBackend] = {
    b.key: b
    for b in (
        QpBackend(
            "proxsuite",
            "ProxQP dense (proxsuite API, updated in place)",
            ("proxsuite",),
            ProxsuiteQp,
        ),
        QpBackend(
            "clarabel", "Clarabel (own API, data updated in place)", ("clarabel",), ClarabelQp
        ),
        QpBackend(
            "cvxpy",
            "cvxpy + Clarabel (DPP parameters, compiled once)",
            ("cvxpy", "clarabel"),
            CvxpyQp,
        ),
        *(
            QpBackend(
                key,
                f"{name} through qpsolvers",
                ("qpsolvers", module),
                _qpsolvers(name, settings, warm),
            )
            for name, key, module, warm, settings in _QPSOLVERS
        ),
    )
}

#: the ``backend`` option of the solvers that take one
QpBackendKey = Literal[tuple(QP_BACKENDS)]  # type: ignore[valid-type]


def build_qp(key: str, shape: QpShape) -> LeastSquaresQp:
    """The backend ``key`` built for ``shape``; a :class:`SolverUnavailableError` if missing."""
    backend = QP_BACKENDS[key]
    backend.check_installed()
    return backend.build(shape)


def model_qp_shape(model: HandModel, rows: int) -> QpShape:
    """The QP shape of (7.6) on ``model``: m forces, n torque equalities, the force bounds."""
    return QpShape(rows, model.m, model.n, model.f_min, model.f_max)


# -- LP: the max-abs epigraph -----------------------------------------------------------------


def minimise_max_abs(
    G: np.ndarray, h: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray, ub: np.ndarray
) -> np.ndarray | None:
    """min_x max_i |G x + h|_i s.t. A x = b, lb <= x <= ub, as the epigraph LP
    min t s.t. -t <= G x + h <= t (scipy's HiGHS); None if HiGHS reports failure."""
    r, m = G.shape
    cost = np.zeros(m + 1)
    cost[-1] = 1.0
    ones = np.ones((r, 1))
    res = linprog(
        cost,
        A_ub=np.block([[G, -ones], [-G, -ones]]),
        b_ub=np.concatenate([-h, h]),
        A_eq=np.hstack([A, np.zeros((A.shape[0], 1))]),
        b_eq=b,
        bounds=[*zip(lb, ub, strict=True), (0.0, None)],
        method="highs",
    )
    return res.x[:m] if res.status == 0 else None


# -- exact feasibility ------------------------------------------------------------------------


def fix_saturated(
    P: np.ndarray,
    tau: np.ndarray,
    f_ref: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    pinv_PT: np.ndarray | None = None,
) -> tuple[np.ndarray | None, int]:
    """The improved closed form (cable robots): f_F = f_ref,F + pinv(P_F^T)(tau - P^T f) on the
    free tendons F; the free tendon that violates its bounds most is fixed at that bound and the
    rest recomputed, until every force is in bounds. Returns (f, rounds), or (None, rounds) when
    the free tendons can no longer produce tau (their coupling lost rank). The forces returned
    are in [lb, ub] exactly and give tau to ``TORQUE_TOL``. ``pinv_PT`` = pinv(P^T), when known,
    saves the first pseudo-inverse."""
    f = np.array(f_ref, float)
    free = np.ones(f.size, bool)
    for rounds in range(1, f.size + 2):
        f[free] = f_ref[free]
        r = tau - P.T @ f
        if rounds == 1 and pinv_PT is not None:
            f += pinv_PT @ r
        else:
            f[free] += np.linalg.lstsq(P[free].T, r, rcond=None)[0]
        if np.max(np.abs(P.T @ f - tau)) > TORQUE_TOL:
            return None, rounds
        violation = np.where(free, np.maximum(lb - f, f - ub), 0.0)
        i = int(np.argmax(violation))
        if violation[i] <= 0.0:
            return f, rounds
        f[i] = lb[i] if f[i] < lb[i] else ub[i]
        free[i] = False
    return None, f.size + 1


def repair(
    model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray, pinv_PT: np.ndarray
) -> np.ndarray | None:
    """A backend's approximate answer made exactly feasible: clipped to the bounds, then the
    torque restored on the free tendons (:func:`fix_saturated`). The change is of the order of
    the backend's tolerance; None if the torque cannot be restored."""
    return fix_saturated(
        P, tau, np.clip(f, model.f_min, model.f_max), model.f_min, model.f_max, pinv_PT
    )[0]


def exactly_feasible(model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray) -> bool:
    """Torque to ``TORQUE_TOL`` and every force in [f_min, f_max] exactly."""
    return bool(
        np.all(np.isfinite(f))
        and np.all(f >= model.f_min)
        and np.all(f <= model.f_max)
        and np.max(np.abs(P.T @ f - tau)) <= TORQUE_TOL
    )


def checked_status(
    model: HandModel, P: np.ndarray, tau: np.ndarray, f: np.ndarray, claimed: Status
) -> Status:
    """The status the returned forces allow: a claimed ``solved`` stands only if they are
    exactly feasible, else it becomes ``numerical_failure`` (never a violating answer marked
    solved; :class:`BoundSolver` then reports ``infeasible_torque`` when the torque is
    infeasible). Any other claim is a failure already and stands."""
    if claimed == Status.SOLVED and not exactly_feasible(model, P, tau, f):
        return Status.NUMERICAL_FAILURE
    return claimed
