"""Chapter 8: effective stiffness as the serial interconnection of controller and tendons."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from forcedist.control.plant import FloatArray, TendonSpring
from forcedist.errors import UsageError


def _matrix(K: ArrayLike) -> FloatArray:
    K = np.atleast_2d(np.asarray(K, dtype=float))
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise ValueError(f"a stiffness must be a square matrix, got shape {K.shape}")
    return 0.5 * (K + K.T)


def serial_interconnection(
    *,
    K_eff: ArrayLike | None = None,
    K_imp: ArrayLike | None = None,
    K_mech: ArrayLike | None = None,
) -> FloatArray:
    """The one of (K_eff, K_imp, K_mech) left out, from the other two, by (8.1):
    K_eff^-1 = K_imp^-1 + K_mech^-1.

    Raises ``numpy.linalg.LinAlgError`` when the result does not exist (K_eff = K_mech in some
    direction for K_imp): use :func:`impedance_gain` for a guarded K_imp.
    """
    given = {"K_eff": K_eff, "K_imp": K_imp, "K_mech": K_mech}
    missing = [name for name, K in given.items() if K is None]
    if len(missing) != 1:
        raise ValueError(f"give exactly two of K_eff, K_imp, K_mech (missing: {missing})")
    inv = {name: np.linalg.inv(_matrix(K)) for name, K in given.items() if K is not None}
    if missing[0] == "K_eff":
        compliance = inv["K_imp"] + inv["K_mech"]
    else:
        other = "K_mech" if missing[0] == "K_imp" else "K_imp"
        compliance = inv["K_eff"] - inv[other]
    return np.linalg.inv(_matrix(compliance))


def mechanical_target(K_eff_des: ArrayLike, eps: float) -> FloatArray:
    """Selection rule (8.2): K_mech,des = eps K_eff,des, eps > 1 (errata 10: 1.5 in the
    experiments of Section 8.4, 2 or 3 in the text; a parameter here)."""
    if not eps > 1.0:
        raise ValueError(f"eps must exceed 1 to keep K_mech,des away from K_eff,des, got {eps}")
    return eps * _matrix(K_eff_des)


@dataclass(frozen=True)
class ImpedanceGuard:
    """Eigenvalue bounds for K_imp (N m/rad) (errata 11).

    ``k_min`` > 0 keeps K_imp positive definite (Section 8.2: a non-positive definite gain pushes
    against the disturbance); ``k_max`` caps the gain where K_mech approaches K_eff and the exact
    K_imp of (8.1) goes to infinity (Section 8.3).
    """

    k_min: float = 0.05
    k_max: float = 50.0
    #: K_imp <= loop_gain_max K_mech (None: no bound). The loop tau_des -> tendon forces ->
    #: elongation -> q_m feeds tau_des back with the gain K_mech^-1 K_imp, delayed by the tendon
    #: force loops: measured on the stiff cascade run (issue 15), a gain up to 7.8 (guard at
    #: k_max = 2) oscillates once the tendon controllers track closely; 2 does not
    loop_gain_max: float | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.k_min < self.k_max:
            raise ValueError("ImpedanceGuard needs 0 < k_min < k_max")
        if self.loop_gain_max is not None and not self.loop_gain_max > 0.0:
            raise ValueError("ImpedanceGuard needs loop_gain_max > 0 (or None)")


@dataclass(frozen=True)
class ImpedanceGain:
    """A guarded K_imp and what it achieves."""

    K_imp: FloatArray
    K_eff: FloatArray  # (8.1) with the guarded K_imp and the given K_mech
    error: float  # ||K_eff - K_eff,des||_F / ||K_eff,des||_F
    projected: bool  # True when the guard changed the exact K_imp


def impedance_gain(K_eff_des: ArrayLike, K_mech: ArrayLike, guard: ImpedanceGuard) -> ImpedanceGain:
    """K_imp achieving K_eff,des with the mechanical stiffness ``K_mech`` actually achieved, (8.1).

    The controller compliance S = K_eff,des^-1 - K_mech^-1 is projected onto the symmetric
    matrices with eigenvalues in [1/k_max, 1/k_min] by clipping its eigenvalues: the nearest such
    matrix in the Frobenius norm. K_imp = S^-1 then has every eigenvalue in [k_min, k_max]. Where
    K_mech is softer than K_eff,des (S has a non-positive eigenvalue) the projection makes the
    controller as stiff as allowed, so K_eff comes as close to K_eff,des as the tendons permit;
    the remaining error is reported, not hidden.

    K_mech must be positive definite: where the derivative term of (7.1) of a q-dependent
    coupling outweighs the tendons' springs (tendons that buckle the joint they pull), (8.1)
    has no series compliance to correct, and the error says so.
    """
    K_eff_des, K_mech = _matrix(K_eff_des), _matrix(K_mech)
    lowest = float(np.linalg.eigvalsh(K_mech)[0])
    if lowest <= 0.0:
        raise UsageError(
            f"K_mech has the eigenvalue {lowest:.3g} N m/rad <= 0 (the derivative term of (7.1) "
            "outweighs the tendon springs at these forces): the (8.1) correction is undefined"
        )
    S = _matrix(np.linalg.inv(K_eff_des) - np.linalg.inv(K_mech))
    projected = False
    if guard.loop_gain_max is not None:
        # K_imp <= g K_mech  <=>  S >= (g K_mech)^-1  <=>  L^T S L >= I / g  (K_mech = L L^T):
        # raise the eigenvalues of the whitened compliance to 1/g. The clip below can only
        # raise S further, except where it keeps K_imp >= k_min, which takes precedence
        L = np.linalg.cholesky(K_mech)
        w, U = np.linalg.eigh(_matrix(L.T @ S @ L))
        if np.any(w < 1.0 / guard.loop_gain_max):
            L_inv = np.linalg.inv(L)
            S = _matrix(L_inv.T @ ((U * np.maximum(w, 1.0 / guard.loop_gain_max)) @ U.T) @ L_inv)
            projected = True
    s, V = np.linalg.eigh(S)
    s_clipped = np.clip(s, 1.0 / guard.k_max, 1.0 / guard.k_min)
    K_imp = _matrix((V / s_clipped) @ V.T)
    K_eff = serial_interconnection(K_imp=K_imp, K_mech=K_mech)
    error = np.linalg.norm(K_eff - K_eff_des) / np.linalg.norm(K_eff_des)
    return ImpedanceGain(K_imp, K_eff, float(error), projected or bool(np.any(s_clipped != s)))


@dataclass(frozen=True)
class AntagonisticPair:
    """Exact force distribution of one joint driven by two tendons (P = [rho, -rho]^T).

    f1 - f2 = tau / rho fixes the difference; the pretension is chosen so that
    rho^2 (k_t(f1) + k_t(f2)) = K_des, or the nearest value the force limits allow.
    """

    radius: float  # rho, m
    spring: TendonSpring
    f_min: float = 5.0  # N
    f_max: float = 120.0  # N

    def __call__(
        self, tau_des: FloatArray, K_des: FloatArray, warm: FloatArray | None = None
    ) -> FloatArray:
        """Desired forces (f1, f2) for the 1-vector ``tau_des`` and the 1x1 ``K_des``."""
        diff = float(np.asarray(tau_des).ravel()[0]) / self.radius
        target = float(np.asarray(K_des).ravel()[0])
        low = self.f_min + max(0.0, -diff)  # smallest f2 with both forces >= f_min
        high = self.f_max - max(0.0, diff)  # largest f2 with both forces <= f_max

        def excess(f2: float) -> float:
            return self.radius**2 * float(self.spring.stiffness([f2 + diff, f2]).sum()) - target

        if low > high:
            raise ValueError(
                f"|tau_des| = {abs(diff) * self.radius:.3g} N m exceeds the force range"
            )
        if excess(low) >= 0.0:
            f2 = low
        elif excess(high) <= 0.0:
            f2 = high
        else:
            root = brentq(excess, low, high, xtol=1e-9)
            assert isinstance(root, float)  # the root alone (full_output is off)
            f2 = root
        return np.array([f2 + diff, f2])


__all__ = [
    "AntagonisticPair",
    "ImpedanceGain",
    "ImpedanceGuard",
    "impedance_gain",
    "mechanical_target",
    "serial_interconnection",
]
