"""The achievable-stiffness atlas: which joint stiffness a hand can reach at a given torque.

At a joint position q and a torque tau the feasible forces form the polytope

    F(tau) = { f : P(q)^T f = tau,  f_min <= f <= f_max }          ((7.6)'s constraints, errata 1)

and the stiffness of (7.1) at fixed q is separable in the forces:

    <C, K_q(f)> = sum_i w_i k_t,i(f_i) + d^T f,     w_i = P_i^T C P_i,

with P_i the i-th row of P(q) and d^T f the (linear) derivative term sum_i f_i <C, d^2 h_i/dq^2>.
For a diagonal entry K_jj (C = e_j e_j^T) every w_i = P_ij^2 >= 0. Which extreme problem is
easy therefore depends only on the curvature of the spring laws on [f_min, f_max]:

- minimising a sum of concave (or linear) terms over a polytope: the minimum is at a vertex,
  found *exactly* by enumerating the vertices of F(tau) (``method = "vertices"``);
- minimising a sum of convex terms (maximising concave ones): a convex program, solved to its
  global optimum by IPOPT via CasADi from the symbolic model (``method = "convex"``);
- mixed curvature: IPOPT from the best vertex and from mid-range forces, the best kept; a feasible
  point, hence an inner bound of the range, not a certificate (``method = "local"``).

The built-in progressive spring k_t = sqrt(k0^2 + 4 c f) is concave, so the minimum of K_jj is
exact by vertex enumeration and its maximum a convex program. Curvature is read from the second
derivative of each law sampled on its force range and at its spline breakpoints (exact for the
piecewise cubic laws, whose k'' is piecewise linear).

Over a torque grid the atlas also reports

- the *maximum uniform stiffness* u(tau) = max_{f in F(tau)} min_j K_jj(f): the largest stiffness
  every joint can have at once (a convex program for concave springs: min of concave functions);
- the *stiffness range* of joint j, max K_jj - min K_jj, the span over which the stiffness of joint
  j can be set at that torque, and its smallest value over the joints.

These are the torque/stiffness workspace quantities of tendon mechanisms with bounded forces.
:func:`label_achievable` says whether a request's K_des is reachable at its torque (see there);
:func:`diagonal_in_range` is the necessary condition that its diagonal lies in these ranges.
Vertex enumeration visits C(m, r) 2^r bound patterns, r = m - n (1120 for 8 tendons, 4 joints);
P(q) must have full column rank n.

The maths is :mod:`.ranges`; :mod:`.files` writes the atlas (figures, Markdown, JSON).
"""

from forcedist.atlas.files import default_torque, write_atlas
from forcedist.atlas.ranges import (
    EntryRange,
    Uniform,
    achievable_samples,
    diagonal_in_range,
    entry_range,
    feasible_vertices,
    label_achievable,
    stiffness_ranges,
    torque_extent,
    torque_grid,
    uniform_stiffness,
)

__all__ = [
    "EntryRange",
    "Uniform",
    "achievable_samples",
    "default_torque",
    "diagonal_in_range",
    "entry_range",
    "feasible_vertices",
    "label_achievable",
    "stiffness_ranges",
    "torque_extent",
    "torque_grid",
    "uniform_stiffness",
    "write_atlas",
]
