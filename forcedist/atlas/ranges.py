"""The maths of the achievable-stiffness atlas (see :mod:`forcedist.atlas`): the feasible-force
polytope, the exact or convex extreme stiffness problems, the uniform stiffness, the torque grid
and the achievability labels."""

from __future__ import annotations

import itertools
import math
import weakref
from dataclasses import dataclass
from typing import Any, Literal

import casadi as ca
import numpy as np
from scipy.optimize import linprog

from forcedist.backend import CASADI
from forcedist.errors import FieldError, UsageError
from forcedist.feasibility import TORQUE_TOL, closest_torque_forces, midrange_forces
from forcedist.model import HandModel
from forcedist.problem import Request
from forcedist.springs import PiecewiseSpring
from forcedist.validate import real_array

Method = Literal["vertices", "convex", "local"]
Entry = tuple[int, int]

#: vertex enumeration visits at most this many bound patterns per torque (about 3 s)
VERTEX_PATTERN_LIMIT = 10**6

#: IPOPT settings for the atlas problems; bounds honoured exactly as in forcedist.solvers.ipopt
_IPOPT = {
    "print_time": False,
    "ipopt": {
        "print_level": 0,
        "sb": "yes",
        "tol": 1e-10,
        "max_iter": 500,
        "bound_relax_factor": 0.0,
        "honor_original_bounds": "yes",
    },
}


@dataclass(frozen=True)
class EntryRange:
    """min and max of K_q[entry] over F(tau), the forces attaining them, and how each was found."""

    entry: Entry
    low: float
    high: float
    f_low: np.ndarray
    f_high: np.ndarray
    method_low: Method
    method_high: Method

    @property
    def span(self) -> float:
        return self.high - self.low


@dataclass(frozen=True)
class Uniform:
    """The maximum uniform stiffness max_f min_j K_jj(f) at one torque."""

    value: float
    f: np.ndarray
    method: Method


class _Problems:
    """The CasADi functions and NLPs of the atlas, built once per model."""

    def __init__(self, model: HandModel) -> None:
        n, m = model.n, model.m
        f, q, tau = ca.SX.sym("f", m), ca.SX.sym("q", n), ca.SX.sym("tau", n)
        C = ca.SX.sym("C", n, n)
        K = model.joint_stiffness(CASADI, f, q)
        torque = model.joint_torque(CASADI, f, q) - tau
        self.K = ca.Function("K", [f, q], [ca.reshape(K, n * n, 1)])
        self.linear = ca.nlpsol(
            "linear",
            "ipopt",
            {"x": f, "p": ca.vertcat(q, tau, ca.vec(C)), "f": ca.sum1(ca.sum2(C * K)), "g": torque},
            _IPOPT,
        )
        t = ca.SX.sym("t")
        self.uniform = ca.nlpsol(
            "uniform",
            "ipopt",
            {
                "x": ca.vertcat(f, t),
                "p": ca.vertcat(q, tau),
                "f": -t,
                "g": ca.vertcat(torque, ca.diag(K) - t),
            },
            _IPOPT,
        )
        self.curvature = _spring_curvature(model)

    def stiffness(self, F: np.ndarray, q: np.ndarray) -> np.ndarray:
        """K_q at each row of F (N x m), as an N x n x n array."""
        N, n = F.shape[0], len(q)
        out = np.asarray(self.K.map(N)(F.T, np.tile(q[:, None], (1, N))))
        return out.T.reshape(N, n, n).transpose(0, 2, 1)


_PROBLEMS: weakref.WeakKeyDictionary[HandModel, _Problems] = weakref.WeakKeyDictionary()


def _problems(model: HandModel) -> _Problems:
    if model not in _PROBLEMS:
        _PROBLEMS[model] = _Problems(model)
    return _PROBLEMS[model]


def _spring_curvature(model: HandModel, samples: int = 257) -> np.ndarray:
    """Per tendon: +1 if k_t is convex on [f_min, f_max], -1 if concave, 0 if linear (both),
    NaN if neither."""
    f = ca.SX.sym("f", model.m)
    d2 = ca.Function(
        "d2", [f], [ca.diag(ca.hessian(ca.sum1(model.tendon_stiffness(CASADI, f)), f)[0])]
    )
    k = ca.Function("k", [f], [model.tendon_stiffness(CASADI, f)])
    s = np.linspace(0.0, 1.0, samples)
    F = model.f_min[:, None] + s[None, :] * (model.f_max - model.f_min)[:, None]
    out = np.empty(model.m)
    for i, law in enumerate(model.springs):
        pts = F[i]
        if isinstance(law, PiecewiseSpring):  # k'' is linear between breakpoints: check them
            inner = law.breaks[(law.breaks > pts[0]) & (law.breaks < pts[-1])]
            pts = np.sort(np.concatenate([pts, inner - 1e-9, inner + 1e-9]))
        X = np.tile(pts, (model.m, 1))
        curv = np.asarray(d2.map(len(pts))(X))[i]
        width = model.f_max[i] - model.f_min[i]
        tol = 1e-9 * float(np.max(np.abs(np.asarray(k.map(len(pts))(X))[i]))) / width**2
        convex, concave = curv.min() >= -tol, curv.max() <= tol
        out[i] = 0.0 if convex and concave else 1.0 if convex else -1.0 if concave else np.nan
    return out


def too_many_vertices(m: int, n: int) -> str | None:
    """Why vertex enumeration for m tendons and n joints (C(m, r) 2^r bound patterns, r = m - n)
    is refused, or None when it is within :data:`VERTEX_PATTERN_LIMIT`."""
    r = m - n
    patterns = math.comb(m, r) * 2**r
    if patterns <= VERTEX_PATTERN_LIMIT:
        return None
    return (
        f"vertex enumeration would visit C({m}, {r}) 2^{r} = {float(patterns):.3g} bound "
        f"patterns ({m} tendons, {n} joints), above the limit {VERTEX_PATTERN_LIMIT:.0e}"
    )


def feasible_vertices(model: HandModel, tau: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
    """All vertices of F(tau) (V x m; empty when the torque is infeasible). A vertex has r = m - n
    tendons at a bound whose removal leaves a nonsingular n x n system for the others. A
    :class:`UsageError` when there are too many patterns (:func:`too_many_vertices`)."""
    q = model.q_nominal if q is None else np.asarray(q, float)
    P = model.P(q)
    m, n = P.shape
    if np.linalg.matrix_rank(P) < n:
        raise FieldError("q", f"P(q) has rank below {n}: the atlas needs full column rank")
    refused = too_many_vertices(m, n)
    if refused is not None:
        raise UsageError(f"{model.name}: {refused}")
    lo, hi = model.f_min, model.f_max
    tol = 1e-9 * float(np.max(hi - lo))
    patterns = np.array(list(itertools.product((False, True), repeat=m - n)), dtype=bool)
    rows = []
    for fixed in itertools.combinations(range(m), m - n):
        fixed = list(fixed)
        free = [i for i in range(m) if i not in fixed]
        A = P[free].T
        if np.linalg.cond(A) > 1e12:
            continue
        f_fixed = np.where(patterns, hi[fixed], lo[fixed])
        f_free = np.linalg.solve(A, (tau[None, :] - f_fixed @ P[fixed]).T).T
        F = np.empty((len(patterns), m))
        F[:, fixed], F[:, free] = f_fixed, f_free
        ok = np.all((lo - tol <= F) & (hi + tol >= F), axis=1)
        rows.append(np.clip(F[ok], lo, hi))
    V = np.concatenate(rows) if rows else np.empty((0, m))
    return np.unique(np.round(V, 9), axis=0) if len(V) else V


def _entry_weight(n: int, entry: Entry) -> np.ndarray:
    a, b = entry
    if not (0 <= a < n and 0 <= b < n):
        raise FieldError("entry", f"({a}, {b}) is not an entry of a {n} x {n} stiffness")
    C = np.zeros((n, n))
    C[a, b] += 0.5
    C[b, a] += 0.5
    return C


class _Torque:
    """One (tau, q): its vertices and the extreme problems over F(tau)."""

    def __init__(self, model: HandModel, tau: np.ndarray, q: np.ndarray | None) -> None:
        self.model, self.probs = model, _problems(model)
        self.q = model.q_nominal if q is None else np.asarray(q, float)
        self.tau = np.asarray(tau, float)
        _, err = closest_torque_forces(model, model.P(self.q), self.tau)
        feasible = err <= TORQUE_TOL
        self.V = feasible_vertices(model, self.tau, self.q) if feasible else np.empty((0, model.m))
        self.feasible = len(self.V) > 0
        if self.feasible:
            self.KV = self.probs.stiffness(self.V, self.q)

    def _ipopt_linear(self, C: np.ndarray, f0: np.ndarray) -> np.ndarray:
        sol = self.probs.linear(
            x0=f0,
            p=np.concatenate([self.q, self.tau, C.ravel(order="F")]),
            lbx=self.model.f_min,
            ubx=self.model.f_max,
            lbg=0.0,
            ubg=0.0,
        )
        return np.clip(np.asarray(sol["x"]).ravel(), self.model.f_min, self.model.f_max)

    def _value(self, C: np.ndarray, f: np.ndarray) -> float:
        return float(np.sum(C * self.probs.stiffness(f[None, :], self.q)[0]))

    def minimise(self, C: np.ndarray) -> tuple[float, np.ndarray, Method]:
        """min over F(tau) of <C, K_q(f)>."""
        P = self.model.P(self.q)
        w = np.einsum("ij,jk,ik->i", P, C, P)
        curv = np.where(np.abs(w) > 0, np.sign(w) * self.probs.curvature, 0.0)
        values = np.einsum("vjk,jk->v", self.KV, C)
        best = int(np.argmin(values))
        if np.all(curv <= 0):  # concave: the minimum is at a vertex
            return float(values[best]), self.V[best], "vertices"
        starts = [self.V[best]]
        method: Method = "convex" if np.all(curv >= 0) else "local"
        if method == "local":
            mid = midrange_forces(self.model, self.tau, self.q)
            starts.append(np.clip(mid, self.model.f_min, self.model.f_max))
        candidates = [(float(values[best]), self.V[best])]
        for f0 in starts:
            f = self._ipopt_linear(C, f0)
            if np.max(np.abs(P.T @ f - self.tau)) <= 1e-7:
                candidates.append((self._value(C, f), f))
        value, f = min(candidates, key=lambda c: c[0])
        return value, f, method

    def entry_range(self, entry: Entry) -> EntryRange:
        C = _entry_weight(self.model.n, entry)
        low, f_low, m_low = self.minimise(C)
        neg_high, f_high, m_high = self.minimise(-C)
        return EntryRange(entry, low, -neg_high, f_low, f_high, m_low, m_high)

    def uniform(self) -> Uniform:
        diag = np.diagonal(self.KV, axis1=1, axis2=2).min(axis=1)
        best = int(np.argmax(diag))
        P = self.model.P(self.q)
        curv = np.where(P**2 > 0, self.probs.curvature[:, None], 0.0)
        method: Method = "convex" if np.all(curv <= 0) else "local"
        sol = self.probs.uniform(
            x0=np.concatenate([self.V[best], [diag[best]]]),
            p=np.concatenate([self.q, self.tau]),
            lbx=np.concatenate([self.model.f_min, [-np.inf]]),
            ubx=np.concatenate([self.model.f_max, [np.inf]]),
            lbg=np.concatenate([np.zeros(self.model.n), np.zeros(self.model.n)]),
            ubg=np.concatenate([np.zeros(self.model.n), np.full(self.model.n, np.inf)]),
        )
        f = np.clip(np.asarray(sol["x"]).ravel()[:-1], self.model.f_min, self.model.f_max)
        value = float(np.min(np.diag(self.probs.stiffness(f[None, :], self.q)[0])))
        if np.max(np.abs(P.T @ f - self.tau)) > 1e-7 or value < diag[best]:
            return Uniform(float(diag[best]), self.V[best], method)
        return Uniform(value, f, method)


def checked_torque(model: HandModel, tau: Any, q: Any) -> _Torque:
    """The atlas problems at (tau, q): each a request's field (real numbers within
    ``MAGNITUDE_LIMIT``, q first), tau within the force limits."""
    q = None if q is None else real_array(q, (model.n,), "q")
    tau = real_array(tau, (model.n,), "tau")
    t = _Torque(model, tau, q)
    if not t.feasible:
        raise FieldError("tau", f"{tau.tolist()} is outside what the force limits allow")
    return t


def stiffness_ranges(
    model: HandModel, tau: np.ndarray, q: np.ndarray | None = None
) -> list[EntryRange]:
    """The range of each diagonal entry K_q[j, j] over F(tau) (see the module docstring)."""
    t = checked_torque(model, tau, q)
    return [t.entry_range((j, j)) for j in range(model.n)]


def entry_range(
    model: HandModel, tau: np.ndarray, entry: Entry, q: np.ndarray | None = None
) -> EntryRange:
    """The range of one entry K_q[j, l] over F(tau); off-diagonal weights w_i may take both signs,
    so such ranges are usually ``local``."""
    return checked_torque(model, tau, q).entry_range(entry)


def uniform_stiffness(model: HandModel, tau: np.ndarray, q: np.ndarray | None = None) -> Uniform:
    """max over F(tau) of min_j K_jj(f)."""
    return checked_torque(model, tau, q).uniform()


def achievable_samples(
    model: HandModel,
    tau: np.ndarray,
    q: np.ndarray | None = None,
    count: int = 2000,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Forces in F(tau) and their stiffness (count x m, count x n x n): the vertices, points on
    segments between vertices and random convex combinations of them. An inner sample of the
    achievable set, for plots."""
    t = checked_torque(model, tau, q)
    rng = np.random.default_rng(seed)
    V = t.V
    k = max(count - len(V), 0)
    pairs = rng.integers(0, len(V), size=(k // 2, 2))
    s = rng.uniform(size=(k // 2, 1))
    seg = s * V[pairs[:, 0]] + (1 - s) * V[pairs[:, 1]]
    mix = rng.dirichlet(np.full(len(V), 0.3), size=k - k // 2) @ V
    F = np.clip(np.concatenate([V, seg, mix]), model.f_min, model.f_max)
    return F, t.probs.stiffness(F, t.q)


def torque_extent(model: HandModel, joint: int, q: np.ndarray | None = None) -> tuple[float, float]:
    """min and max of tau_joint with every other joint torque zero (two LPs)."""
    P = model.P(q)
    bounds = list(zip(model.f_min, model.f_max, strict=True))
    A_eq = np.delete(P.T, joint, axis=0)
    out = []
    for sign in (1.0, -1.0):
        res = linprog(sign * P[:, joint], A_eq=A_eq, b_eq=np.zeros(model.n - 1), bounds=bounds)
        if res.status != 0:
            raise FieldError("joints", f"joint {joint} cannot carry torque alone ({res.message})")
        out.append(float(P[:, joint] @ res.x))
    return out[0], out[1]


def torque_grid(
    model: HandModel,
    joints: tuple[int, int] = (0, 1),
    points: int = 9,
    q: np.ndarray | None = None,
) -> list[dict[str, Any]]:
    """The maximum uniform stiffness and the diagonal ranges on a ``points`` x ``points`` grid
    of (tau_a, tau_b) for the two ``joints`` (every other torque zero), spanning each joint's
    extent (shrunk by 0.1% so the grid edges keep an interior). One dict per grid point; NaN
    values where the torque is infeasible."""
    a, b = joints
    if a == b or not all(0 <= j < model.n for j in joints):
        raise FieldError("joints", f"must be two different joints in 0..{model.n - 1}")
    axes = []
    for j in joints:
        lo, hi = torque_extent(model, j, q)
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 0.999
        axes.append(np.linspace(mid - half, mid + half, points))
    rows = []
    for ta, tb in itertools.product(*axes):
        tau = np.zeros(model.n)
        tau[a], tau[b] = ta, tb
        t = _Torque(model, tau, q)
        row: dict[str, Any] = {"tau": tau.tolist(), "feasible": bool(t.feasible)}
        if t.feasible:
            u = t.uniform()
            ranges = [t.entry_range((j, j)) for j in range(model.n)]
            row |= {
                "uniform_max": u.value,
                "uniform_method": u.method,
                "low": [r.low for r in ranges],
                "high": [r.high for r in ranges],
                "span_min": min(r.span for r in ranges),
            }
        else:
            nan = [float("nan")] * model.n
            row |= {"uniform_max": float("nan"), "low": nan, "high": nan, "span_min": float("nan")}
        rows.append(row)
    return rows


def label_achievable(
    model: HandModel, requests: list[Request], rel_tol: float = 1e-3, solver: str = "ipopt"
) -> list[bool]:
    """Whether each request's K_des is reachable at its torque: True iff the (7.6) solution of
    ``solver`` (IPOPT by default) has, by the judge, exact torque and in-bounds forces (1e-6) and
    ||K_q(f) - K_des||_F <= rel_tol ||K_des||_F (unweighted). A True label is certified by those
    forces; a False one is exact where (7.6) has a single local minimum, as the measurements
    found on ``awiwi-index`` (IPOPT from one and twelve starts agreed on every request). An
    infeasible torque or an invalid request is labelled False."""
    from forcedist.batch import solve_batch
    from forcedist.judging import judge

    F, _ = solve_batch(solver, model, requests, formulation="7.6")
    labels = []
    for req, f in zip(requests, F, strict=True):
        if not np.all(np.isfinite(f)):
            labels.append(False)
            continue
        m = judge(model, req.validated(model.n), f)
        labels.append(bool(m.feasible() and m.stiffness_error_rel <= rel_tol))
    return labels


def diagonal_in_range(model: HandModel, requests: list[Request], tol: float = 1e-9) -> list[bool]:
    """A necessary condition for reachability, cheaper to read than :func:`label_achievable`:
    the torque is feasible and every K_des[j, j] lies in the range of K_q[j, j] at that torque
    (to ``tol`` relative). Exact where the ranges are (``vertices`` / ``convex``); False for an
    invalid request."""
    labels = []
    for req in requests:
        try:
            r = req.validated(model.n)
        except FieldError:
            labels.append(False)
            continue
        t = _Torque(model, r.tau_des, r.q)
        if not t.feasible:
            labels.append(False)
            continue
        ranges = [t.entry_range((j, j)) for j in range(model.n)]
        labels.append(
            all(
                e.low * (1 - tol) <= r.K_des[j, j] <= e.high * (1 + tol)
                for j, e in enumerate(ranges)
            )
        )
    return labels


__all__ = [
    "VERTEX_PATTERN_LIMIT",
    "Entry",
    "EntryRange",
    "Method",
    "Uniform",
    "achievable_samples",
    "checked_torque",
    "diagonal_in_range",
    "entry_range",
    "feasible_vertices",
    "label_achievable",
    "stiffness_ranges",
    "too_many_vertices",
    "torque_extent",
    "torque_grid",
    "uniform_stiffness",
]
