# %% [markdown]
# # 04 · The control around the distribution (chapters 8-10)
#
# The simulations of `forcedist.control` (also `forcedist simulate stiffness|observer|tendon|
# cascade|closed-loop`), with their figures and metric tables. Read the errata first: the
# printed gain formulas (10.10)/(10.11) are swapped (errata 13), and (10.8) uses beta where
# gamma belongs (errata 12); the code uses the corrected forms.

# %%
import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from forcedist.control.cascade import cascade_figures, cascade_study
from forcedist.control.observer import (
    ObserverParams,
    observer_figures,
    observer_metrics,
    simulate_observer,
)
from forcedist.control.report import markdown_table
from forcedist.control.stiffness_study import stiffness_figures, stiffness_study
from forcedist.control.tendon_study import tendon_figures, tendon_study, tendon_summary


def show(figures):
    for fig in figures.values():
        display(fig)
        plt.close(fig)


# %% [markdown]
# ## Chapter 8: stiffness correction
# The mechanical stiffness K_mech follows the tendon forces; the impedance gain K_imp from the
# serial interconnection (8.1), K_eff^-1 = K_imp^-1 + K_mech^-1, keeps the effective stiffness
# K_eff near its target (1 and 0.7 Nm/rad, Figure 8.3). The guard keeps K_imp positive definite
# when K_mech - K_eff is not (errata 11).

# %%
stiffness = stiffness_study()
show(stiffness_figures(stiffness))
display(Markdown(markdown_table(stiffness.rows)))
display(Markdown(markdown_table(stiffness.guard_rows)))

# %% [markdown]
# ## Chapter 9: friction observer and compensation
# A slow sinusoid tracked without and with the compensation u = u_c + tau_fric_hat
# (Figure 9.3). The compensation cuts the tracking error; at each reversal the estimate makes one
# smooth swing and the motor torque changes faster, but the joint sticks and slips as often as
# without it: the chattering the chapter reports on the hardware does not appear here.

# %%
obs_params = ObserverParams()
obs = simulate_observer(obs_params)
show(observer_figures(obs, obs_params))
display(Markdown(markdown_table(observer_metrics(obs, obs_params))))

# %% [markdown]
# ## Chapter 10: tendon force control, fixed vs scheduled gains
# Steps of 10 N and of 5 N from several forces (Figures 10.2 and 10.3). Fixed gains are tuned
# for critical damping at 30 N; the scheduled gains use K_p = omega^2 B / alpha and
# K_d = 2 xi omega B / alpha with alpha the tendon stiffness (times r) at the working point.

# %%
tendon = tendon_study()
show(tendon_figures(tendon))
for key, value in tendon_summary(tendon).items():
    print(f"{key:50} {value}")

# %% [markdown]
# ## The cascade at 1 kHz
# User K_eff -> (8.2) K_mech,des -> the force distribution (the chosen real-time solver) ->
# eight tendon force controllers (fed f_dot_des, force rate from motor and joint encoders) ->
# the finger under a disturbance, with the K_imp correction. The table gives the delivered
# torque error, the true tendon forces against [f_min, f_max], and K_eff measured from the
# simulated deflection next to K_eff from (8.1). The closed-loop benchmark (the distributions
# compared in this loop, MuJoCo plant) is `forcedist simulate closed-loop`; its committed
# report is `results/simulations/closed-loop/metrics.md`.

# %%
cascade = cascade_study()
print("force distribution solver:", cascade.solver)
show(cascade_figures(cascade))
display(Markdown(markdown_table(cascade.rows)))
