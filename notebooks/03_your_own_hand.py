# %% [markdown]
# # 03 · Your own hand
#
# A new finger defined in TOML (the format of `forcedist.models.table`): two joints (mcp, pip),
# three tendons (a common flexor, a common extensor and a pip flexor), and for the pip flexor a
# spring given by calibration points (elongation h, force f) instead of a formula. Then: solve,
# benchmark quickly, chart its achievable stiffness, and export and run its C code.

# %%
import importlib.util
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Image, display

from forcedist import Request, get_model, make_solver
from forcedist.atlas import diagonal_in_range, label_achievable, stiffness_ranges, write_atlas
from forcedist.backend import CASADI
from forcedist.cli import main
from forcedist.sampling import random_requests

work = Path(tempfile.mkdtemp(prefix="my-hand-"))

# %% [markdown]
# The calibration of the pip flexor's spring: a progressive spring measured at eight
# elongations (a CSV file next to the model, as a test bench would write it).

# %%
calibration = """h_m,f_N
0.0000,0.0
0.0005,1.2
0.0010,3.1
0.0015,6.0
0.0020,10.4
0.0025,16.8
0.0030,25.9
0.0035,38.5
0.0040,55.0
0.0045,76.0
0.0050,101.0
"""
(work / "pip_flexor.csv").write_text(calibration)
toml_text = """
name = "my-finger"
joints = ["mcp", "pip"]
tendons = ["flexor", "extensor", "pip_flexor"]
# m x n moment arms (m): tau = P^T f
coupling = [[0.008, 0.006], [-0.008, -0.006], [0.0, 0.005]]
f_min = 5.0
f_max = [100.0, 100.0, 90.0]

[springs.default]
law = "quadratic"     # f(h) = k0 h + c h^2
k0 = 1000.0
c = 4.0e6

[springs.pip_flexor]
law = "table"
file = "pip_flexor.csv"
"""
toml_path = work / "my_finger.toml"
toml_path.write_text(toml_text)
model = get_model(str(toml_path))
main(["models", "--model", str(toml_path)])

# %% [markdown]
# The table law: a monotone PCHIP through the points gives f(h) and its slopes k = df/dh at the
# points; a second PCHIP of k over f makes k_t(f) C1 (and it is continued outside the
# calibrated range, errata 9).

# %%
pts = np.loadtxt(work / "pip_flexor.csv", delimiter=",", skiprows=1)
fs = ca.SX.sym("f", model.m)
k_fn = ca.Function("k", [fs], [model.tendon_stiffness(CASADI, fs)])
grid = np.linspace(-5.0, 110.0, 300)
k = np.array([np.asarray(k_fn(np.full(model.m, g))).ravel() for g in grid])
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
axes[0].plot(pts[:, 0] * 1e3, pts[:, 1], "o")
axes[0].set_xlabel("elongation h (mm)")
axes[0].set_ylabel("force f (N)")
axes[0].set_title("calibration points")
mid = 0.5 * (pts[1:, 1] + pts[:-1, 1])
axes[1].plot(mid, np.diff(pts[:, 1]) / np.diff(pts[:, 0]), "o", label="secant slopes of the points")
axes[1].plot(grid, k[:, 2], label="k_t(f), table law (pip_flexor)")
axes[1].plot(grid, k[:, 0], "--", label="k_t(f), quadratic law (flexor)")
axes[1].axvspan(model.f_min[2], model.f_max[2], color="0.9", label="force range")
axes[1].set_xlabel("force f (N)")
axes[1].set_ylabel("tendon stiffness (N/m)")
axes[1].legend(fontsize=8)
plt.show()

# %% [markdown]
# ## Solve
# One request: a torque and a stiffness the finger can reach (those of the forces f_true).

# %%
f_true = np.array([40.0, 30.0, 50.0])
_, tau, K = model.evaluate(f_true)
request = Request(tau_des=tau, K_des=K)
for name, form in (("realtime", "7.6"), ("ipopt", "7.6"), ("gradient-jax", "7.7")):
    res = make_solver(name, model, form).run(request)
    m = res.metrics
    print(
        f"{name:13} ({form}) {res.status.value:10} f = {np.round(res.f, 3)}  "
        f"tau err {m.tau_error:.1e} Nm  ||K - K_des||_F {m.stiffness_error:.2e}"
    )

# %% [markdown]
# ## A quick benchmark
# 30 seeded requests (torques of forces in [10, 85] N, inside every tendon's limits; diagonal,
# full and eps-scaled K_des); every metric from the judge. Python call latencies. With one
# kernel dimension the reachable stiffness at a torque is a curve in the 3-dimensional space of
# symmetric 2 x 2 matrices, so a random K_des is almost never reachable exactly; its diagonal
# often lies within the reachable ranges.

# %%
requests = random_requests(model, 30, seed=0, force_range=(10.0, 85.0))
reachable = label_achievable(model, requests)
print(f"K_des reachable at its torque: {sum(reachable)} of {len(requests)}; diagonal within the")
print(f"reachable ranges: {sum(diagonal_in_range(model, requests))} of {len(requests)}")
print(f"{'solver':24} {'success':>8} {'median us':>10} {'median rel. stiffness error':>28}")
for name, form in (("realtime", "7.6"), ("ipopt", "7.6"), ("gradient-jax", "7.7")):
    solver = make_solver(name, model, form)
    solver.run(requests[0])  # warm-up (JIT compilation)
    results = [solver.run(r) for r in requests]
    print(
        f"{name + ' (' + form + ')':24} {np.mean([r.success for r in results]):8.2f} "
        f"{np.median([r.solve_time_us for r in results]):10.0f} "
        f"{np.median([r.metrics.stiffness_error_rel for r in results]):28.4f}"
    )

# %% [markdown]
# ## What stiffness can this finger reach?
# The atlas (`forcedist atlas --model my_finger.toml`): at the torque of mid-range forces, the
# exact range of each diagonal stiffness; over a torque grid, the maximum uniform stiffness and
# the smallest stiffness range. Each range says how it was found: `vertices` and `convex` are
# exact (they follow from the curvature of the spring laws, see `forcedist.atlas`), `local`
# (a table law of mixed curvature) is a feasible inner bound.

# %%
for r in stiffness_ranges(model, tau):
    j = r.entry[0]
    span = f"[{r.low:.3f}, {r.high:.3f}] Nm/rad"
    print(f"K[{model.joints[j]}] in {span} ({r.method_low}, {r.method_high})")
paths = write_atlas(model, work / "atlas", tau=tau, points=9)
for p in paths:
    if p.suffix == ".png":
        display(Image(filename=str(p), width=640))

# %% [markdown]
# ## Export and run the C code
# `forcedist codegen` writes a self-contained C99 package for this model (its numbers baked in);
# its Makefile builds the library and the example, which runs on the package's test vectors.
# Then the compiled solver `c:realtime`, loaded in-process, is compared with the Python one.
# (Skipped, with a note, in a build without the code generator.)

# %%
if importlib.util.find_spec("forcedist.codegen") is None:
    print("forcedist.codegen is not in this build: the C export is skipped")
else:
    c_dir = work / "c"
    main(["codegen", "--model", str(toml_path), "--solver", "realtime", "--out", str(c_dir)])
    print(sorted(p.name for p in c_dir.iterdir()))
    build = subprocess.run(["make"], cwd=c_dir, check=True, capture_output=True, text=True)
    print(build.stdout[-1500:])
    compiled = make_solver("c:realtime", model, "7.6")
    python = make_solver("realtime", model, "7.6")
    diff = max(np.max(np.abs(compiled.run(r).f - python.run(r).f)) for r in requests)
    print(f"compiled vs Python forces on {len(requests)} requests: max |df| = {diff:.1e} N")
