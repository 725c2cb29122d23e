# %% [markdown]
# # 02 · Solver comparison
#
# Reads the benchmark's results (`results/random/`: the long CSV, one row per request x solver x
# formulation, and `summary.json`, written by `forcedist bench`). When they are absent it runs a
# small benchmark (`forcedist bench --quick --suite random`) into a temporary folder first.
# Latencies are Python call latencies (interpreter overhead included); compiled-C timings are in
# the benchmark report when the code generator is present.

# %%
import csv
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from forcedist import get_model, make_solver
from forcedist.cli import main
from forcedist.sampling import random_requests

ROOT = next(p for p in [Path.cwd(), *Path.cwd().parents] if (p / "pyproject.toml").is_file())
RESULTS = ROOT / "results"
if not (RESULTS / "random" / "results.csv").is_file():
    RESULTS = Path(tempfile.mkdtemp(prefix="forcedist-bench-"))
    main(["bench", "--quick", "--suite", "random", "--out", str(RESULTS), "--no-progress"])
print("results from", RESULTS)
summary = json.loads((RESULTS / "random" / "summary.json").read_text())
print(summary["command"], "|", summary["environment"]["cpu"], "|", summary["environment"]["date"])

# %%
NUMERIC = ("tau_error", "bound_violation", "stiffness_error_rel", "suboptimality", "solve_time_us")
with open(RESULTS / "random" / "results.csv", newline="") as fh:
    rows = list(csv.DictReader(fh))
MODEL = "awiwi-index"
rows = [r for r in rows if r["model"] == MODEL]
for r in rows:
    for key in NUMERIC:
        r[key] = float(r[key]) if r[key] not in ("", "nan") else np.nan
    r["success"] = r["success"] == "true"
    r["config"] = f"{r['solver']} ({r['formulation']})"
configs = sorted({r["config"] for r in rows})
feasible = [r for r in rows if r["expected"] == "solved"]
by = {c: [r for r in feasible if r["config"] == c] for c in configs}
print(
    f"{len(rows)} rows, {len(configs)} configurations, {len({r['request'] for r in rows})} requests"
)

# %% [markdown]
# ## Success and accuracy
# Success = status solved, torque error <= 1e-6 Nm and bound violation <= 1e-6 N (the judge).
# Suboptimality = (J - J*) / J* against the best-known (7.6) optimum; negative values are
# bought by leaving the (7.6) constraints (torque for (7.5), bounds for (7.7)).

# %%
order = sorted(configs, key=lambda c: -np.mean([r["success"] for r in by[c]]))
fig, axes = plt.subplots(1, 2, figsize=(12, 0.3 * len(configs) + 1.5), sharey=True)
y = np.arange(len(order))
axes[0].barh(y, [np.mean([r["success"] for r in by[c]]) for c in order])
axes[0].set_yticks(y, order, fontsize=7)
axes[0].set_xlabel("success rate (feasible requests)")
for k, c in enumerate(order):
    s = np.array([r["suboptimality"] for r in by[c]])
    axes[1].scatter(np.clip(np.abs(s), 1e-12, None), np.full(len(s), k), s=8, alpha=0.6)
axes[1].set_xscale("log")
axes[1].set_xlabel("|suboptimality| (clipped at 1e-12)")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Latency against the real-time budgets
# 1 kHz = 1000 us, 3 kHz = 333 us per solve (the hand's control loops).

# %%
fig, ax = plt.subplots(figsize=(9, 0.3 * len(configs) + 1.5))
for k, c in enumerate(order):
    t = [r["solve_time_us"] for r in rows if r["config"] == c]
    ax.scatter(t, np.full(len(t), k), s=8, alpha=0.6)
for name, us in summary["timing"]["budgets_us"].items():
    ax.axvline(us, color="k", ls="--", lw=0.8)
    ax.text(us, len(order) - 0.5, name, fontsize=8)
ax.set_xscale("log")
ax.set_yticks(np.arange(len(order)), order, fontsize=7)
ax.set_xlabel("solve latency (us, Python call)")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## The trade-off: stiffness error against latency
# One point per configuration: median latency and median relative stiffness error
# ||K_q - K_des||_F / ||K_des||_F over the feasible requests (marker size: success rate).

# %%
fig, ax = plt.subplots(figsize=(8, 5))
for c in configs:
    t = np.median([r["solve_time_us"] for r in by[c]])
    e = np.nanmedian([r["stiffness_error_rel"] for r in by[c]])
    ok = np.mean([r["success"] for r in by[c]])
    ax.scatter(t, e, s=20 + 80 * ok)
    ax.annotate(c, (t, e), fontsize=6)
ax.set_xscale("log")
ax.axvline(1000.0, color="k", ls="--", lw=0.8)
ax.axvline(333.0, color="k", ls=":", lw=0.8)
ax.set_xlabel("median latency (us)")
ax.set_ylabel("median relative stiffness error")
plt.show()

# %% [markdown]
# ## Algorithm 2 as printed vs corrected (errata 7)
# The printed loop overwrites the gradient with the one at a rejected trial point and only ever
# halves the step; the corrected one keeps g on rejection and grows the step on acceptance.
# C_best - C* of (7.7) per iteration on three requests, C* from IPOPT on (7.7).

# %%
model = get_model(MODEL)
reqs = random_requests(model, 3, seed=1)
ipopt77 = make_solver("ipopt", model, "7.7")
fig, ax = plt.subplots(figsize=(8, 4))
for variant, style in (("printed", "--"), ("corrected", "-")):
    search = make_solver("gradient", model, "7.7", {"variant": variant, "record": True})
    for k, req in enumerate(reqs):
        c_star = ipopt77.run(req).info["objective"]
        gap = np.maximum(np.array(search.run(req).info["history"]) - c_star, 1e-12)
        ax.semilogy(gap, style, color=f"C{k}", label=f"{variant}, request {k}")
ax.set_xlabel("iteration")
ax.set_ylabel("C_best - C* (7.7)")
ax.legend(fontsize=7, ncol=2)
plt.show()

# %% [markdown]
# ## Batched throughput and the recommendation

# %%
for t in summary["models"][MODEL].get("throughput", []):
    print(
        f"{t['path']:40} {t['requests_per_s']:12.0f} req/s   max |f - f_single| = "
        f"{t['max_abs_diff_vs_single']:.1e} N"
    )
chosen = summary["models"][MODEL].get("recommendation")
print("\nRecommendation (meets the budget at its quantile; then best success rate, lowest")
print("median relative stiffness error, lowest median latency):")
print(json.dumps(chosen, indent=1))
