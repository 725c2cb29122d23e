"""CasADi SX building blocks of the exported solvers: min and max as comparisons, reductions,
finiteness and box tests, a fixed-size Cholesky solve, the kernel basis of a symbolic coupling,
and :func:`function` (a CasADi Function with common subexpressions merged).

min and max are written as comparisons (inlined in C, unlike libm's fmin/fmax); where NaN
matters the callers test finiteness separately.
"""

from __future__ import annotations

import casadi as ca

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


def in_box(f: ca.SX, lo: ca.DM, hi: ca.DM, tol: float) -> ca.SX:
    return product(f >= lo - tol) * product(f <= hi + tol)


def clip(f: ca.SX, lo: ca.DM, hi: ca.DM) -> ca.SX:
    return minimum(maximum(f, lo), hi)


def max_step(x_inv: ca.SX, dx: ca.SX, frac: Sym) -> ca.SX:
    """Largest t in (0, 1] with x + t dx >= (1 - frac) x, for x > 0 given as 1/x."""
    return frac / maximum(frac, vmax(-dx * x_inv))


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
    "Sym",
    "argmin",
    "backward_solve",
    "broadcast",
    "cholesky",
    "cholesky_solve",
    "clip",
    "finite",
    "forward_solve",
    "function",
    "in_box",
    "kernel_basis",
    "max_step",
    "maximum",
    "minimum",
    "product",
    "vmax",
    "vmin",
    "within",
]
