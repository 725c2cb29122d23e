"""(7.6) in the kernel coordinates of the torque constraint: the problem, its bounds and its local
search, shared by the certified global solver (:mod:`forcedist.solvers.branch_bound`), SCIP's
model (:mod:`forcedist.solvers.scip`), the front's stationarity check (:mod:`forcedist.solve`)
and the benchmark's multimodality test (:mod:`forcedist.bench.suites`).

    f(alpha) = f_0 + W alpha  (torque exact, 7.7),   alpha in R^r,  r = m - rank P
    min_alpha  J(alpha) = 0.5 ||r(alpha)||^2,   r = w o (A k_t(f) + B f - vec K_des)      (7.6)
    s.t.       f_min <= f(alpha) <= f_max

- :mod:`.problem`: :class:`Problem` (one request) and :class:`KernelForm` (the per-model part),
  the first- and second-order tests of a point;
- :mod:`.bounds`: the polytope's bounding box, interval bound tightening, the envelope bound and
  the convexity (alphaBB) bound of a box, the linear dual bound;
- :mod:`.local`: the local SQP over a box, the structured starts and the incumbent.
"""

from forcedist.kernel.bounds import (
    envelope_bound,
    hessian_floor,
    is_empty,
    linear_dual_bound,
    root_box,
    tighten,
)
from forcedist.kernel.local import (
    MINIMUM_TOL,
    SAME_VALUE,
    Incumbent,
    local_minima,
    local_searches,
    local_sqp,
)
from forcedist.kernel.problem import KernelForm, Problem, is_local_minimum, stationarity

__all__ = [
    "MINIMUM_TOL",
    "SAME_VALUE",
    "Incumbent",
    "KernelForm",
    "Problem",
    "envelope_bound",
    "hessian_floor",
    "is_empty",
    "is_local_minimum",
    "linear_dual_bound",
    "local_minima",
    "local_searches",
    "local_sqp",
    "root_box",
    "stationarity",
    "tighten",
]
