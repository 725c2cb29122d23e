"""Plant-side models shared by the chapter 8-10 simulations: tendon spring and friction.

These are models of the simulated hardware, not of the force distribution: the tendon goes slack
below zero elongation, and friction sticks. The distribution model (errata 9) needs a law that is
smooth on the whole real line; the plant needs the physical one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.floating[Any]]


@dataclass(frozen=True)
class TendonSpring:
    """Force-elongation law of one tendon: f(h) = k0 h + c h^2 for h >= 0, f = 0 when slack.

    Defaults are the calibration of every tendon of the reference model ``awiwi-index``.
    """

    k0: float = 1000.0  # N/m
    c: float = 4.0e6  # N/m^2

    def force(self, h: ArrayLike) -> FloatArray:
        """Tendon force (N) at elongation ``h`` (m)."""
        h = np.maximum(np.asarray(h, dtype=float), 0.0)
        return self.k0 * h + self.c * h * h

    def stiffness(self, f: ArrayLike) -> FloatArray:
        """Tendon stiffness df/dh (N/m) at force ``f``: sqrt(k0^2 + 4 c f)."""
        return np.sqrt(self.k0**2 + 4.0 * self.c * np.maximum(np.asarray(f, dtype=float), 0.0))

    def elongation(self, f: ArrayLike) -> FloatArray:
        """Elongation (m) at which the tendon carries force ``f`` >= 0 (inverse of ``force``)."""
        return (self.stiffness(f) - self.k0) / (2.0 * self.c)


@dataclass(frozen=True)
class Friction:
    """Coulomb + viscous friction with stiction (Stribeck curve), as a torque on one axis.

    The dry part has magnitude ``coulomb + (static - coulomb) exp(-(v / stribeck_velocity)^2)``;
    at rest it holds any torque up to ``static``.
    """

    coulomb: float  # N m
    static: float  # N m, breakaway torque (>= coulomb)
    viscous: float  # N m s/rad
    stribeck_velocity: float  # rad/s

    def dry_limit(self, v: ArrayLike) -> FloatArray:
        """Magnitude of the dry (Coulomb + stiction) friction at velocity ``v``."""
        v = np.asarray(v, dtype=float)
        return self.coulomb + (self.static - self.coulomb) * np.exp(
            -((v / self.stribeck_velocity) ** 2)
        )

    def estimate(self, v: ArrayLike, smoothing_velocity: float) -> FloatArray:
        """Smooth model of the resisting torque (positive along ``v``), for feedforward use.

        Coulomb friction is smoothed with tanh so that the compensation does not switch on noise.
        """
        v = np.asarray(v, dtype=float)
        return self.coulomb * np.tanh(v / smoothing_velocity) + self.viscous * v

    def scaled(self, factor: float) -> Friction:
        """This curve with every torque coefficient times ``factor`` (a mis-identified model)."""
        return Friction(
            self.coulomb * factor,
            self.static * factor,
            self.viscous * factor,
            self.stribeck_velocity,
        )

    def step(
        self, v: ArrayLike, tau: ArrayLike, dt: float, inertia: float | ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        """Advance ``inertia * dv/dt = tau + tau_fric`` by one step; return (v_new, tau_fric).

        Time-stepping with friction implicit (a Moreau-type scheme): if the dry friction can stop
        the axis within the step it sticks (v_new = 0, friction balances the load), otherwise
        the dry friction takes its limit against the motion. No regularisation, so stiction and
        stick-slip appear as they do on the hardware, and the scheme is stable for any ``dt``.
        ``tau_fric`` is the torque friction exerts on the axis (opposite to the motion).
        """
        v = np.asarray(v, dtype=float)
        inertia = np.asarray(inertia, dtype=float)
        z = v + dt * np.asarray(tau, dtype=float) / inertia  # velocity without friction
        dry_max = dt * self.dry_limit(v) / inertia
        sticks = np.abs(z) <= dry_max
        v_new = np.where(
            sticks, 0.0, (z - dry_max * np.sign(z)) / (1.0 + dt * self.viscous / inertia)
        )
        tau_fric = inertia * (v_new - z) / dt
        return v_new, tau_fric


__all__ = [
    "FloatArray",
    "Friction",
    "TendonSpring",
]
