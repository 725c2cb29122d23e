"""A spatial tendon's path around a wrapping geom (sphere or cylinder), as MuJoCo defines it.

MuJoCo's ``mju_wrap`` and ``wrap_circle`` (``engine_util_misc.c``, as in MuJoCo 4.1), written
against :class:`~forcedist.backend.Ops` so that CasADi, JAX and the generated C all hold it, with
every switch of MuJoCo's (wrap or not, which tangent solution) an ``Ops.where`` in the graph. In
the geom's frame, with the sites at p0, p1 and the radius r:

- the 2D frame: for a cylinder its x and y axes (the path is projected along the axis); for a
  sphere the plane through the centre, p0 and p1 (first axis along p0);
- no wrap (the straight segment p0 p1) when a site is within r of the centre (in the 2D frame),
  the sites coincide, or the segment clears the circle (its nearest point to the centre lies
  outside) and, with a side site, winds round the centre as the polyline p0 - side - p1 does
  (within pi);
- otherwise one of the two tangent solutions: with a side site the one that turns as that
  polyline does, else the shorter chord (one whose tangent lines cross is never chosen, and
  no wrap if the chosen one crosses); the arc between its tangent points: with a side site the
  polyline's winding less that of the two tangent segments, else the angle between them, the
  long way round where the solution turns against it (unless under 1e-6 rad);
- the length: the two tangent lengths sqrt(|d_k|^2 - r^2) plus the arc; a cylinder adds the
  rise along its axis as a helix, which unrolled makes the piece sqrt(planar^2 + dz^2) (MuJoCo
  interpolates z along the unrolled path, so this is its sum of three pieces);
- a side site inside the geom selects MuJoCo's ``wrap_inside`` (an iterative solve), which this
  module does not implement: :mod:`forcedist.models.mjcf` refuses it when loading.

MuJoCo's Jacobian (``ten_J``) holds the tangent points fixed on the geom; the wrapped path is a
geodesic, stationary in them, so that Jacobian is dh/dq, here by automatic differentiation.

Where a tendon switches between wrapped and straight because the straight line starts or stops
touching the geom, h is C1 (the arc shrinks to zero length with matching slope) and d2h/dq2,
hence the derivative term of (7.1), jumps. Exactly at that point the graph takes MuJoCo's
choice: a segment whose nearest point is at distance exactly r wraps (MuJoCo's test for clear
is ``> r^2``), with a zero arc, so P(q) is the common value and the derivative term is the
wrapped side's limit. Every solver, the certificate and the exported C evaluate this one graph,
so all of them see that side there. Elsewhere MuJoCo's own definition has jumps, followed here,
not smoothed: a site that enters the circle, a side site that sends the path the long way
round, the two tangent solutions swapping where the segment crosses the centre (h continuous,
P jumps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from forcedist.backend import Expr, Ops

Scalar = float | Expr

#: MuJoCo's ``mjMINVAL``, the threshold of its degenerate-case tests
MINVAL = 1e-15
#: floor under squared lengths before a square root (m^2): branches the graph evaluates but does
#: not take stay finite, with finite derivatives (JAX differentiates untaken branches too)
_FLOOR = 1e-30


def wrapped_length(
    ops: Ops,
    p0: Sequence[Scalar],
    p1: Sequence[Scalar],
    radius: float,
    cylinder: bool,
    side: Sequence[Scalar] | None = None,
) -> Scalar:
    """The length of the piece site - geom - site: the wrapped path where MuJoCo wraps, else the
    straight segment. ``p0``, ``p1`` (the sites) and ``side`` (the side site, if any) are in the
    geom's frame; ``radius`` is the geom's radius, ``cylinder`` its type (else a sphere)."""
    gap = [b - a for a, b in zip(p0, p1, strict=True)]
    straight = ops.sqrt(_dot(gap, gap))
    if radius < MINVAL:  # MuJoCo: circle too small, never wraps
        return straight
    if cylinder:
        d = (p0[0], p0[1], p1[0], p1[1])
        sd = None if side is None else (side[0], side[1])
    else:
        d, sd = _sphere_plane(ops, p0, p1, side)
    if sd is not None:
        sd = tuple(radius * c for c in _normalize(ops, sd))
    wraps, tangent0, tangent1, arc = _circle(ops, d, sd, radius)
    planar = tangent0 + arc + tangent1
    wrapped = _sqrt(ops, planar * planar + (p1[2] - p0[2]) ** 2) if cylinder else planar
    near_centre = _any(ops, _dot(p0, p0) < MINVAL**2, _dot(p1, p1) < MINVAL**2)
    return ops.where(_all(ops, wraps, _not(ops, near_centre)), wrapped, straight)


def _sphere_plane(
    ops: Ops, p0: Sequence[Scalar], p1: Sequence[Scalar], side: Sequence[Scalar] | None
) -> tuple[tuple[Scalar, ...], tuple[Scalar, Scalar] | None]:
    """The sites (and side site) in the sphere's 2D frame: first axis along p0, normal along
    p0 x p1 (MuJoCo's fallback normal where p0 and p1 are parallel)."""
    axis0 = _normalize(ops, p0)
    normal = _cross(p0, p1)
    parallel = _dot(normal, normal) < MINVAL**2
    size = [ops.abs(c) for c in axis0]
    # MuJoCo: a second axis with 0 at axis0's largest component (ties to the first), 1 elsewhere
    at1 = _all(ops, size[1] > size[0], size[1] > size[2])
    at2 = _all(ops, size[2] > size[0], size[2] > size[1])
    ones = (ops.where(_any(ops, at1, at2), 1.0, 0.0), ops.where(at1, 0.0, 1.0))
    other = (ones[0], ones[1], ops.where(at2, 0.0, 1.0))
    normal = [
        ops.where(parallel, a, b)
        for a, b in zip(_normalize(ops, _cross(axis0, other)), _normalize(ops, normal), strict=True)
    ]
    axis1 = _normalize(ops, _cross(normal, axis0))
    d = (_dot(p0, axis0), _dot(p0, axis1), _dot(p1, axis0), _dot(p1, axis1))
    sd = None if side is None else (_dot(side, axis0), _dot(side, axis1))
    return d, sd


def _circle(
    ops: Ops, d: Sequence[Scalar], sd: Sequence[Scalar] | None, r: float
) -> tuple[Expr, Scalar, Scalar, Scalar]:
    """MuJoCo's ``wrap_circle`` on the 2D endpoints ``d`` = (x0, y0, x1, y1) and side point
    ``sd``: (whether it wraps, the two tangent lengths, the arc length)."""
    end0, end1 = (d[0], d[1]), (d[2], d[3])
    sqrad = r * r
    sqlen0, sqlen1 = _dot(end0, end0), _dot(end1, end1)
    dif = (d[2] - d[0], d[3] - d[1])
    dd = _dot(dif, dif)
    # the segment's nearest point to the centre; "clear" when it is outside the circle
    a = ops.minimum(ops.maximum(-_dot(dif, end0) / ops.where(dd < MINVAL, 1.0, dd), 0.0), 1.0)
    nearest = (a * dif[0] + d[0], a * dif[1] + d[1])
    clear = _dot(nearest, nearest) > sqrad
    wside = None
    if sd is not None:
        # the path is homotopic to the polyline end0 - side - end1: the straight segment stands
        # when it is clear and winds the same way; else the wrap turns as the polyline does
        wside = _winding(ops, end0, sd) + _winding(ops, sd, end1)
        clear = _all(ops, clear, ops.abs(wside - _winding(ops, end0, end1)) < math.pi)
    straight = _any(ops, sqlen0 < sqrad, sqlen1 < sqrad, dd < MINVAL, clear)
    tangent0, tangent1 = _sqrt(ops, sqlen0 - sqrad), _sqrt(ops, sqlen1 - sqrad)
    len0, len1 = ops.maximum(sqlen0, sqrad), ops.maximum(sqlen1, sqrad)
    solutions = []
    for sgn in (1.0, -1.0):  # the second solution is the counterclockwise one
        t0 = (
            (d[0] * sqrad + sgn * r * d[1] * tangent0) / len0,
            (d[1] * sqrad - sgn * r * d[0] * tangent0) / len0,
        )
        t1 = (
            (d[2] * sqrad - sgn * r * d[3] * tangent1) / len1,
            (d[3] * sqrad + sgn * r * d[2] * tangent1) / len1,
        )
        chord = (t0[0] - t1[0], t0[1] - t1[1])
        good = ops.where(_crosses(ops, end0, t0, end1, t1), -10000.0, -_dot(chord, chord))
        solutions.append((t0, t1, good))
    # with a side site the polyline's orientation chooses, else the shorter chord
    first = _not(ops, wside > 0.0) if wside is not None else solutions[0][2] > solutions[1][2]
    t0, t1 = (
        tuple(ops.where(first, u, v) for u, v in zip(solutions[0][k], solutions[1][k], strict=True))
        for k in (0, 1)
    )
    straight = _any(ops, straight, _crosses(ops, end0, t0, end1, t1))
    if wside is not None:
        # the winding of the path less that of its tangent segments, signed by the orientation
        # (MuJoCo takes its absolute value: the same but where rounding leaves it at -0)
        arc = wside - _winding(ops, end0, t0) - _winding(ops, t1, end1)
        return _not(ops, straight), tangent0, tangent1, r * ops.where(first, -arc, arc)
    # MuJoCo's length_circle: the angle from t0 to t1, the long way round (2 pi less it) when
    # the chosen solution turns against it, unless under 1e-6 rad
    turn = t0[1] * t1[0] - t0[0] * t1[1]
    turn = ops.where(first, turn, -turn)
    angle = ops.atan2(turn, _dot(t0, t1))
    flip = _all(ops, turn < 0.0, -angle > 1e-6)
    arc = ops.where(turn < 0.0, ops.where(flip, 2.0 * math.pi + angle, -angle), angle)
    return _not(ops, straight), tangent0, tangent1, r * arc


def _winding(ops: Ops, p: Sequence[Scalar], q: Sequence[Scalar]) -> Scalar:
    """MuJoCo's ``winding_angle``: the signed angle from p to q about the origin, in (-pi, pi]."""
    return ops.atan2(p[0] * q[1] - p[1] * q[0], _dot(p, q))


def _crosses(ops: Ops, p1, p2, p3, p4) -> Expr:
    """MuJoCo's ``is_intersect``: whether the 2D segments p1 p2 and p3 p4 cross (by the signs
    of cross products, end points p2 and p4 excluded)."""
    u = (p2[0] - p1[0], p2[1] - p1[1])
    v = (p4[0] - p3[0], p4[1] - p3[1])
    w = (p1[0] - p3[0], p1[1] - p3[1])
    e = (p2[0] - p4[0], p2[1] - p4[1])
    det = v[1] * u[0] - v[0] * u[1]
    sign = ops.where(det > 0.0, 1.0, -1.0)
    a0 = (v[0] * w[1] - v[1] * w[0]) * sign
    a1 = (v[0] * e[1] - v[1] * e[0]) * sign
    b0 = (u[0] * w[1] - u[1] * w[0]) * sign
    b1 = (u[0] * e[1] - u[1] * e[0]) * sign
    return _all(ops, ops.abs(det) >= MINVAL, a0 >= 0.0, a1 < 0.0, b0 >= 0.0, b1 < 0.0)


# -- small helpers on tuples of scalars ------------------------------------------------------


def _dot(a: Sequence[Scalar], b: Sequence[Scalar]) -> Scalar:
    return sum((x * y for x, y in zip(a, b, strict=True)), 0.0)


def _cross(a: Sequence[Scalar], b: Sequence[Scalar]) -> tuple[Scalar, Scalar, Scalar]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _sqrt(ops: Ops, x: Scalar) -> Scalar:
    return ops.sqrt(ops.maximum(x, _FLOOR))


def _normalize(ops: Ops, v: Sequence[Scalar]) -> tuple[Scalar, ...]:
    """MuJoCo's ``mju_normalize``: v / |v|, and (1, 0, ...) where |v| < mjMINVAL."""
    square = _dot(v, v)
    tiny, norm = square < MINVAL**2, _sqrt(ops, square)
    return tuple(ops.where(tiny, 1.0 if k == 0 else 0.0, c / norm) for k, c in enumerate(v))


def _all(ops: Ops, *conditions: Expr) -> Expr:
    out = conditions[0]
    for c in conditions[1:]:
        out = ops.where(out, c, out)
    return out


def _any(ops: Ops, *conditions: Expr) -> Expr:
    out = conditions[0]
    for c in conditions[1:]:
        out = ops.where(out, out, c)
    return out


def _not(ops: Ops, condition: Expr) -> Expr:
    return ops.where(condition, False, True)


__all__ = ["MINVAL", "wrapped_length"]
