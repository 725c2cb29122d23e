"""What a closed-loop run delivered, from its trajectories: one definition for the cascade study
and the closed-loop benchmark.

- delivered torque: the error tau_des - P^T f_true of the true tendon forces, RMS and max over
  the joints and samples, and the max as a share of each joint's commanded range
  (max tau_des_j - min tau_des_j);
- tendon forces: min and max of the true forces, the time any tendon spends below f_min (or above
  f_max), the number of excursions below f_min and of slack events (a true force reaching zero),
  counted per tendon at their onsets, and the peak force rate |df/dt| between samples;
- effective stiffness *measured* from the simulated deflection: a least-squares fit of the
  external torque, less the links' own inertial and velocity torques, against the joint
  deflection x = q - q_des (q_des = 0): tau_ext - M(q) q_ddot - c(q, q_dot) = K x + b, every row
  of K full; next to the mean of the value from (8.1) over the same samples. M(q) is the
  plant's full joint-space inertia at every sample (MuJoCo's ``mj_fullM`` on the user's file,
  whose links couple the joints: off-diagonal entries of M are not assumed away) and c its
  Coriolis and viscous damping torques (MuJoCo's ``qfrc_bias - qfrc_damper``; D q_dot on the
  in-house plant), both recorded by the plant (:class:`~forcedist.control.loop.LoopRun`). They
  are known, not fitted: alongside K they are not separable from it under a sinusoidal
  disturbance (q_ddot = -omega^2 q), and left out they bias K by omega^2 M (23 % on the distal
  joint at 1.7 Hz). The file's own joint springs and limits stay in K: they are part of the
  stiffness the finger shows.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from forcedist.control.loop import LoopRun
from forcedist.control.plant import FloatArray


def _onsets(flags: np.ndarray) -> int:
    """Number of False -> True transitions per column, summed (a run starting True counts)."""
    padded = np.vstack([np.zeros((1, flags.shape[1]), dtype=bool), flags])
    return int(np.sum(padded[1:] & ~padded[:-1]))


def measured_stiffness(run: LoopRun, start: float) -> FloatArray:
    """K_eff (n x n, N m/rad) fitted to the samples at t >= ``start`` (see the module doc),
    with the inertial torque M(q) q_ddot of the full mass matrix the plant recorded.

    The accelerations are central differences of the sampled joint velocities.
    """
    T = float(run.t[1] - run.t[0])
    keep = run.t >= start
    qdd = np.gradient(run.qd, T, axis=0)
    y = run.tau_ext - np.einsum("kij,kj->ki", run.M, qdd) - run.tau_bias
    x = run.q[keep]
    A = np.hstack([x, np.ones((len(x), 1))])
    coef, *_ = np.linalg.lstsq(A, y[keep], rcond=None)
    return coef[: x.shape[1]].T  # y = K x: row i of K is the fit of joint i's torque


def _relative(K: FloatArray, K_ref: FloatArray) -> float:
    return float(np.linalg.norm(K - K_ref) / np.linalg.norm(K_ref))


def loop_metrics(
    run: LoopRun,
    K_eff_des: FloatArray,
    f_min: float,
    f_max: float,
    start: float,
) -> dict[str, Any]:
    """The delivered-torque, tendon-force and stiffness figures of ``run`` (keys with units).

    ``start`` is when the disturbance starts: the stiffness fit and the mean of (8.1) use the
    samples from then on; every other figure uses the whole run.
    """
    T = float(run.t[1] - run.t[0])
    err = run.tau_des - run.tau
    commanded = run.tau_des.max(axis=0) - run.tau_des.min(axis=0)
    share = np.abs(err).max(axis=0) / np.where(commanded > 0, commanded, np.nan)
    below, above = run.f < f_min, run.f > f_max
    K_fit = measured_stiffness(run, start)
    K_81 = run.K_eff[run.t >= start].mean(axis=0)
    return {
        "torque_error_rms_mNm": 1e3 * float(np.sqrt(np.mean(err**2))),
        "torque_error_max_mNm": 1e3 * float(np.abs(err).max()),
        "torque_error_max_share_pct": 100 * float(np.nanmax(share)),
        "f_true_min_N": float(run.f.min()),
        "f_true_max_N": float(run.f.max()),
        "below_f_min_ms": 1e3 * T * float(below.any(axis=1).sum()),
        "above_f_max_ms": 1e3 * T * float(above.any(axis=1).sum()),
        "below_f_min_events": _onsets(below),
        "slack_events": _onsets(run.f <= 0.0),
        "peak_force_rate_N_per_s": float(np.abs(np.diff(run.f, axis=0)).max() / T),
        "K_eff_measured_error_pct": 100 * _relative(K_fit, K_eff_des),
        "K_eff_8_1_error_pct": 100 * _relative(K_81, K_eff_des),
        "K_eff_measured_vs_8_1_pct": 100 * _relative(K_fit, K_81),
        "K_eff_measured_diag": [float(v) for v in np.diag(K_fit)],
        "K_eff_8_1_diag": [float(v) for v in np.diag(K_81)],
    }


__all__ = [
    "loop_metrics",
    "measured_stiffness",
]
