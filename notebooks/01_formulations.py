# %% [markdown]
# # 01 · The formulations of chapter 7 in pictures
#
# One request on the built-in `awiwi-index` finger, solved by IPOPT (the reference solver) in
# each formulation:
#
# - **(7.5)** weighted stiffness and torque errors, hard force bounds (the torque is only
#   approximated);
# - **(7.6)** stiffness error with the exact torque P^T f = tau (errata 1) and hard bounds;
# - **(7.7)** the kernel search f = pinv(P^T) tau + W alpha with boundary potentials: exact
#   torque, soft bounds.
#
# Every number below comes from the one judge (`forcedist.judge`), not from the solver.

# %%
import casadi as ca
import matplotlib.pyplot as plt
import numpy as np

from forcedist import get_model, make_solver
from forcedist.backend import CASADI
from forcedist.formulations.kernel import POTENTIALS, boundary_potential
from forcedist.sampling import random_requests

model = get_model("awiwi-index")
print(model.description)
print("P (m x n) =\n", model.P())

# %% [markdown]
# A request from the seeded generator: its torque comes from forces in [15, 100] N, its desired
# stiffness is 1.5 times the stiffness of those forces (the chapter 8 rule (8.2)), so it asks
# for more stiffness than the tendons can give: bounds become active.

# %%
requests = random_requests(model, 9, seed=0, kinds=("scaled",))
solver76 = make_solver("ipopt", model, "7.6")
results = [solver76.run(r) for r in requests]
n_active = [
    int(np.sum(np.isclose(r.f, model.f_min) | np.isclose(r.f, model.f_max))) for r in results
]
request = requests[int(np.argmax(n_active))]
print("active bounds at the (7.6) optimum per request:", n_active)
print("tau_des =", np.round(request.tau_des, 4))

# %%
solved = {}
for form in ("7.5", "7.6", "7.7"):
    solved[form] = make_solver("ipopt", model, form).run(request)
print(f"{'':6} {'status':10} {'tau err (Nm)':>13} {'bound viol (N)':>15} {'||K-K_des||_F':>14}")
for form, res in solved.items():
    m = res.metrics
    print(
        f"({form}) {res.status.value:10} {m.tau_error:13.2e} {m.bound_violation:15.2e} "
        f"{m.stiffness_error:14.4f}"
    )

# %% [markdown]
# ## Forces against the bounds

# %%
fig, ax = plt.subplots(figsize=(8, 3.5))
x = np.arange(model.m)
for k, (form, res) in enumerate(solved.items()):
    ax.bar(x + (k - 1) * 0.27, res.f, width=0.27, label=f"({form})")
ax.axhline(model.f_min[0], color="k", ls="--", lw=0.8)
ax.axhline(model.f_max[0], color="k", ls="--", lw=0.8, label="f_min, f_max")
ax.set_xticks(x, model.tendons)
ax.set_ylabel("tendon force (N)")
ax.legend(ncol=4, fontsize=8)
plt.show()

# %% [markdown]
# ## Achieved and desired stiffness
# As matrices (Nm/rad), and as stiffness ellipses of the (mcp, pip) block: the joint torque
# -K dq for unit joint deflections |dq| = 1.

# %%
Ks = {"K_des": request.K_des} | {f"({k})": model.evaluate(r.f)[2] for k, r in solved.items()}
vmax = max(np.abs(K).max() for K in Ks.values())
fig, axes = plt.subplots(1, 4, figsize=(12, 3))
for ax, (name, K) in zip(axes, Ks.items(), strict=True):
    ax.imshow(K, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
    for (i, j), v in np.ndenumerate(K):
        ax.text(j, i, f"{v:.1f}", ha="center", va="center", fontsize=7)
    ax.set_title(name)
    ax.set_xticks(range(4), model.joints, fontsize=7)
    ax.set_yticks(range(4), model.joints, fontsize=7)
plt.show()

theta = np.linspace(0, 2 * np.pi, 200)
unit = np.stack([np.cos(theta), np.sin(theta)])
fig, ax = plt.subplots(figsize=(4.5, 4.5))
for name, K in Ks.items():
    ellipse = K[1:3, 1:3] @ unit
    ax.plot(*ellipse, label=name, lw=2 if name == "K_des" else 1)
ax.set_aspect("equal")
ax.set_xlabel("mcp torque (Nm) per rad")
ax.set_ylabel("pip torque (Nm) per rad")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# ## The boundary potential of (7.7)
# The source only says the potential is "repulsive" (errata 8); its shape is a design choice.
# phi(d) of the distance d to a force limit, for the three shapes of `forcedist.formulations.kernel`
# (each finite for d <= 0, errata 9):

# %%
d = np.linspace(-1.0, 5.0, 300)
fig, axes = plt.subplots(1, 2, figsize=(10, 3.2))
for shape in POTENTIALS:
    axes[0].plot(d, np.asarray(boundary_potential(CASADI, ca.DM(d), shape, 1.0)), label=shape)
for width in (0.5, 1.0, 2.0):
    axes[1].plot(
        d, np.asarray(boundary_potential(CASADI, ca.DM(d), "exp", width)), label=f"w={width}"
    )
axes[0].set_title("shapes (width 1 N)")
axes[1].set_title("exp, three widths")
for ax in axes:
    ax.set_xlabel("distance to the limit d (N)")
    ax.set_ylim(0, 5)
    ax.legend()
plt.show()

# %% [markdown]
# What the weight gamma_2 = gamma_3 and the shape do to the (7.7) answer (IPOPT on (7.7)): a
# large weight keeps the forces away from the limits at the cost of stiffness error; a small one
# approaches (7.6) but lets the forces cross the limits (the bounds are soft).

# %%
weights = [1e-4, 1e-3, 1e-2, 1e-1, 1.0]
fig, axes = plt.subplots(1, 2, figsize=(10, 3.4))
for shape in POTENTIALS:
    margin, error = [], []
    for g in weights:
        res = make_solver(
            "ipopt", model, "7.7", {"potential": shape, "gamma2": g, "gamma3": g}
        ).run(request)
        margin.append(np.min(np.minimum(res.f - model.f_min, model.f_max - res.f)))
        error.append(res.metrics.stiffness_error)
    axes[0].semilogx(weights, margin, "o-", label=shape)
    axes[1].semilogx(weights, error, "o-", label=shape)
axes[1].axhline(solved["7.6"].metrics.stiffness_error, color="k", ls="--", label="(7.6)")
axes[0].axhline(0.0, color="k", lw=0.8)
axes[0].set_ylabel("smallest distance to a limit (N)")
axes[1].set_ylabel("||K_q - K_des||_F (Nm/rad)")
for ax in axes:
    ax.set_xlabel("gamma_2 = gamma_3")
    ax.legend()
plt.show()
