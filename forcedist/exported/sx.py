"""CasADi SX building blocks of the exported solvers: min and max as comparisons, reductions,
finiteness and box tests, a fixed-size Cholesky solve, the kernel basis of a symbolic coupling,
and :func:`function` (a CasADi Function with common subexpressions merged).

min and max are written as comparisons (inlined in C, unlike libm's fmin/fmax); where NaN
matters the callers test finiteness separately.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

#: what the helpers take: an SX expression, a numeric DM or a number
Sym = ca.SX | ca.DM | float


def broadcast(a, b) -> tuple[ca.SX, ca.SX]:
    a, b = ca.SX(a), ca.SX(b)
    size = max(a.numel(), b.numel())
    return ca.repmat(a, size // a.numel(), 1), ca.repmat(b, size // b.numel(), 1)


def minimum(a, b) -> ca.SX:
    a, b = broadcast(a, b)
    return ca.if_else(a < b, a, b)


def maximum(a, b) -> ca.SX:
    a, b = broadcast(a, b)
    return ca.if_else(a > b, a, b)


def vmax(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = maximum(x[i], out)
    return out


def vmin(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = minimum(x[i], out)
    return out


def argmin(x: ca.SX, bound: Sym) -> tuple[ca.SX, ca.SX]:
    """(smallest entry of x below ``bound``, its first index), or (bound, -1) when none is."""
    best, index = ca.SX(bound), ca.SX(-1.0)
    for i in range(x.numel()):
        lower = x[i] < best
        best, index = ca.if_else(lower, x[i], best), ca.if_else(lower, i, index)
    return best, index


def product(x: ca.SX) -> ca.SX:
    out = x[0]
    for i in range(1, x.numel()):
        out = out * x[i]
    return out


def within(x: ca.SX, limit: float) -> ca.SX:
    """1 when every |entry| <= limit; 0 for NaN (NaN compares false)."""
    return product(ca.fabs(x) <= limit)


def finite(x: ca.SX) -> ca.SX:
    """1 when the sum of x is finite (NaN and Inf propagate through the sum)."""
    return ca.fabs(ca.sum1(ca.vec(x))) <= 1e300


def in_box(f: ca.SX, lo: ca.SX | ca.DM, hi: ca.SX | ca.DM, tol: float) -> ca.SX:
    return product(f >= lo - tol) * product(f <= hi + tol)


def clip(f: ca.SX, lo: ca.SX | ca.DM, hi: ca.SX | ca.DM) -> ca.SX:
    return minimum(maximum(f, lo), hi)


def max_step(x_inv: ca.SX, dx: ca.SX, frac: Sym) -> ca.SX:
    """Largest t in (0, 1] with x + t dx >= (1 - frac) x, for x > 0 given as 1/x."""
    return ratio_step(dx * x_inv, frac)


def ratio_step(ratio: ca.SX, frac: Sym) -> ca.SX:
    """Largest t in (0, 1] with 1 + t ratio >= 1 - frac (ratio = dx / x, x > 0)."""
    return frac / maximum(frac, -vmin(ratio))


def at_least(x: ca.SX, lo: ca.DM) -> ca.SX:
    """max(x, lo), exactly x where x >= lo."""
    return x + ca.if_else(x < lo, lo - x, 0.0)


def decide_above(expr: ca.SX, u: ca.SX, lo: ca.DM) -> ca.SX:
    """``expr`` with every comparison of an entry u_i of the symbols u against a constant
    that u_i >= lo_i decides replaced by its value, so that the branches for u_i < lo_i (a
    spring law's continuation below the force range, for forces >= f_min) drop out; valid
    where u >= lo. ``expr`` itself where it holds an operation this does not replay (a call:
    a table law's segment lookup)."""
    rest = [v for v in ca.symvar(expr) if not ca.depends_on(v, u)]
    column = ca.vec(expr)
    fn = ca.Function("decide", [u, ca.vertcat(*rest)], [column])
    inputs = [ca.vertsplit(u), rest]
    bound = np.asarray(ca.DM(lo), float).ravel()
    work: list = [None] * fn.sz_w()
    low: dict[int, float] = {}  # work slots holding an entry of u: its lower bound
    out = [ca.SX(0)] * column.nnz()  # the output's structural nonzeros, in order
    for k in range(fn.n_instructions()):
        op, i, o = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_OUTPUT:
            out[o[1]] = work[i[0]]
            continue
        if op == ca.OP_CALL:
            return expr
        if op == ca.OP_INPUT:
            value = inputs[i[0]][i[1]]
        elif op == ca.OP_CONST:
            value = ca.SX(fn.instruction_constant(k))
        else:
            args = [work[j] for j in i]
            value = _decided(op, args, [low.get(j) for j in i])
            if value is None:
                value = ca.SX.unary(op, *args) if len(args) == 1 else ca.SX.binary(op, *args)
        low.pop(o[0], None)
        if op == ca.OP_INPUT and i[0] == 0:
            low[o[0]] = bound[i[1]]
        work[o[0]] = value
    return ca.reshape(ca.SX(column.sparsity(), ca.vertcat(ca.SX(0, 1), *out)), expr.shape)


def _decided(op: int, args: list, low: list) -> ca.SX | None:
    """The value of a comparison a < b or a <= b that the lower bounds decide (one side an
    entry of u with its lower bound, the other a constant), else None."""
    if op not in (ca.OP_LT, ca.OP_LE) or len(args) != 2:
        return None
    (a, b), (low_a, low_b) = args, low
    strict = op == ca.OP_LT
    if low_a is not None and b.is_constant():  # u < c, u <= c: false when u >= lo beyond c
        c = float(b)
        return ca.SX(0.0) if (low_a >= c if strict else low_a > c) else None
    if low_b is not None and a.is_constant():  # c < u, c <= u: true when lo beyond c
        c = float(a)
        return ca.SX(1.0) if (low_b > c if strict else low_b >= c) else None
    return None


def cholesky(M: ca.SX) -> list[list[ca.SX]]:
    r = M.shape[0]
    L = [[ca.SX(0)] * r for _ in range(r)]
    for j in range(r):
        L[j][j] = ca.sqrt(M[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0)))
        for i in range(j + 1, r):
            acc = sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))
            L[i][j] = (M[i, j] - acc) / L[j][j]
    return L


def forward_solve(L: list[list[ca.SX]], b: ca.SX) -> ca.SX:
    """y with L y = b (L lower triangular, from :func:`cholesky`)."""
    r = len(L)
    y = [ca.SX(0)] * r
    for i in range(r):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*y)


def backward_solve(L: list[list[ca.SX]], y: ca.SX) -> ca.SX:
    """x with L^T x = y."""
    r = len(L)
    x = [ca.SX(0)] * r
    for i in reversed(range(r)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, r)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def cholesky_solve(L: list[list[ca.SX]], b: ca.SX) -> ca.SX:
    """x with L L^T x = b."""
    return backward_solve(L, forward_solve(L, b))


def function(
    name: str,
    inputs: list,
    outputs: list,
    names_in: list[str] | None = None,
    names_out: list[str] | None = None,
) -> ca.Function:
    """A CasADi Function with common subexpressions merged (each residual evaluation rebuilds
    the model's P(q) and derivative term; ``cse`` shares them)."""
    if names_in is None or names_out is None:
        return ca.Function(name, inputs, outputs, {"cse": True})
    return ca.Function(name, inputs, outputs, names_in, names_out, {"cse": True})


def fixed(fn: ca.Function, name: str, **values: Sym) -> ca.Function:
    """``fn`` with the named inputs fixed to constants (numbers or DM), the others kept in
    order: CasADi folds the constants through ``fn``'s operations, so the generated C does
    only what those values leave (the C driver's first-start functions,
    :attr:`.driver.Exported.start_first` and :attr:`.driver.Exported.advance_first`)."""
    kept = [i for i in range(fn.n_in()) if fn.name_in(i) not in values]
    args = {fn.name_in(i): ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in kept}
    constants = {k: ca.SX(v * ca.DM.ones(fn.sparsity_in(k))) for k, v in values.items()}
    out = fn.call({**args, **constants})
    names_out = fn.name_out()
    return function(name, list(args.values()), [out[k] for k in names_out], list(args), names_out)


@dataclass(frozen=True)
class KernelFrame:
    """The coordinates a local step computes in: the state holds x, the coordinates of the
    forces in the orthonormal basis G (g = g0 + G x); the step works in y = ``from_x`` x with
    the basis ``B`` = G ``to_x`` of the same space (g = g0 + B y), chosen so that products
    with B are cheap, and maps its step back by dx = ``to_x`` dy. ``metric`` = (B^T B)^-1
    gives the 2-norms of the state's coordinates: ||G^T v||^2 = u^T metric u for u = B^T v.
    None: B = G (y = x)."""

    B: ca.SX | ca.DM
    to_x: ca.DM | None = None
    from_x: ca.DM | None = None
    metric: ca.DM | None = None

    def coords(self, x: ca.SX) -> ca.SX:
        return x if self.from_x is None else self.from_x @ x

    def step(self, dy: ca.SX) -> ca.SX:
        return dy if self.to_x is None else self.to_x @ dy

    def norm(self, u: ca.SX) -> ca.SX:
        """The 2-norm in the state's coordinates of u = B^T v (a gradient in y)."""
        return ca.norm_2(u) if self.metric is None else ca.sqrt(ca.dot(u, self.metric @ u))

    def trace(self, H: ca.SX) -> ca.SX:
        """The trace in the state's coordinates of H = B^T A B (a Hessian in y)."""
        return ca.trace(H) if self.metric is None else ca.sum1(ca.sum2(H * self.metric))

    # G's own products through the sparse B (G = B from_x): the same values to rounding

    def g_t(self, v: ca.SX) -> ca.SX:
        """G^T v."""
        u = self.B.T @ v
        return u if self.from_x is None else self.from_x.T @ u

    def g(self, x: ca.SX) -> ca.SX:
        """G x."""
        return self.B @ (x if self.from_x is None else self.from_x @ x)

    def gram(self, d: ca.SX) -> ca.SX:
        """G^T diag(d) G."""
        H = self.B.T @ ca.diag(d) @ self.B
        return H if self.from_x is None else self.from_x.T @ H @ self.from_x

    def project(self, v: ca.SX) -> ca.SX:
        """G G^T v, the projection onto the basis' span (B metric B^T v)."""
        u = self.B.T @ v
        return self.B @ (u if self.metric is None else self.metric @ u)


#: entries of the reduced basis this close to an integer (relative to 1) are that integer
SNAP_TOL = 64 * np.finfo(float).eps


def kernel_frame(G: ca.SX | ca.DM) -> KernelFrame:
    """The :class:`KernelFrame` of the basis G: for a constant G its reduced row echelon form
    B = G G_S^-1 (S: r rows of G picked by a QR factorisation of G^T with column pivoting, so
    G_S is well conditioned and B_S = I), with entries within ``SNAP_TOL`` of an integer
    rounded to it: a block-structured kernel, such as the Awiwi index finger's, then has a
    sparse B of entries +-1, and the Gauss-Newton products J = dr/dg B, B^T D B and B dy cost a
    fraction of those with G. A symbolic G (a position-dependent coupling) is kept."""
    if not isinstance(G, ca.DM):
        return KernelFrame(G)
    Gn = np.asarray(G, float)
    qr = scipy.linalg.qr(Gn.T, mode="economic", pivoting=True)
    rows = np.asarray(qr[-1])[: Gn.shape[1]]
    to_x = np.linalg.inv(Gn[rows])
    B = Gn @ to_x
    near = np.abs(B - np.round(B)) <= SNAP_TOL
    B[near] = np.round(B[near])
    B[rows] = np.eye(Gn.shape[1])
    parts = [B, to_x, Gn[rows], np.linalg.inv(B.T @ B)]
    for a in parts[1:]:
        a[np.abs(a) <= SNAP_TOL * np.abs(a).max()] = 0.0
    return KernelFrame(*(ca.sparsify(ca.DM(a)) for a in parts))


def kernel_basis(P: ca.SX, blocks: tuple) -> tuple[ca.SX, ca.SX]:
    """(pinv(P^T), W) for a symbolic m x n P without an SVD. Per block (tendons T, joints J) of a
    block-diagonal P: pinv(B^T) = B (B^T B)^-1 and the projector N = I - B (B^T B)^-1 B^T onto
    ker B^T; W's columns come from N by Gram-Schmidt, pivoting on the largest remaining diagonal
    (a rank-k projector on R^|T| has trace k, so the pivot is >= 1/|T|: never small). ``blocks``
    empty means one block, the whole matrix. B must have full column rank."""
    m, n = P.shape
    blocks = blocks or ((tuple(range(m)), tuple(range(n))),)
    pinv = ca.SX.zeros(m, n)
    cols = []
    for tendons, joints in blocks:
        B = P[list(tendons), list(joints)]
        Bp = B @ ca.inv(B.T @ B)
        for a, i in enumerate(tendons):
            for b, j in enumerate(joints):
                pinv[i, j] = Bp[a, b]
        N = ca.SX.eye(len(tendons)) - Bp @ B.T
        for _ in range(len(tendons) - len(joints)):
            col, best = N[:, 0], N[0, 0]
            for i in range(1, len(tendons)):
                better = N[i, i] > best
                col = ca.if_else(better, N[:, i], col)
                best = ca.if_else(better, N[i, i], best)
            w = col / ca.sqrt(best)
            N = N - w @ w.T
            full = ca.SX.zeros(m, 1)
            for a, i in enumerate(tendons):
                full[i] = w[a]
            cols.append(full)
    return pinv, ca.horzcat(*cols)


__all__ = [
    "SNAP_TOL",
    "KernelFrame",
    "Sym",
    "argmin",
    "at_least",
    "backward_solve",
    "broadcast",
    "cholesky",
    "cholesky_solve",
    "clip",
    "decide_above",
    "finite",
    "fixed",
    "forward_solve",
    "function",
    "in_box",
    "kernel_basis",
    "kernel_frame",
    "max_step",
    "maximum",
    "minimum",
    "product",
    "ratio_step",
    "vmax",
    "vmin",
    "within",
]
