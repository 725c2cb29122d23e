"""Piecewise spring laws (table and polynomial) in every backend and in generated C: the value
k_t(f) and its first two derivatives equal scipy's PCHIP inside the calibrated range (at every
knot, between knots, at both ends) and the C1 continuations outside it."""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import PchipInterpolator

from forcedist import _jax
from forcedist.backend import CASADI, JAX
from forcedist.models import get_model
from forcedist.springs import PiecewiseSpring, QuadraticSpring, SpringLaw

EXAMPLE = Path(__file__).parents[1] / "examples" / "calibrated-hand"


def _table_points(name: str) -> np.ndarray:
    return np.loadtxt(EXAMPLE / name, delimiter=",", skiprows=1)


def _reference(law: PiecewiseSpring, pchip: PchipInterpolator, f: np.ndarray) -> np.ndarray:
    """(k, dk/df, d2k/df2) at f: scipy's PCHIP inside, the documented continuations outside
    (below: k0 exp(s0 (f - lo) / k0); above: linear with the end slope, or the same exponential
    form when the end slope is negative)."""
    lo, hi = law.breaks[0], law.breaks[-1]
    out = np.stack([pchip(f), pchip.derivative(1)(f), pchip.derivative(2)(f)])
    k0, s0 = pchip(lo), pchip.derivative(1)(lo)
    below = f < lo
    e = np.exp(s0 * (f[below] - lo) / k0)
    out[:, below] = [k0 * e, s0 * e, s0**2 / k0 * e]
    k1, s1 = pchip(hi), pchip.derivative(1)(hi)
    above = f > hi
    if s1 >= 0:
        out[:, above] = [k1 + s1 * (f[above] - hi), np.full(above.sum(), s1), np.zeros(above.sum())]
    else:
        e = np.exp(s1 * (f[above] - hi) / k1)
        out[:, above] = [k1 * e, s1 * e, s1**2 / k1 * e]
    return out


def _laws() -> dict[str, tuple[PiecewiseSpring, PchipInterpolator]]:
    laws = {}
    for name in ("t1.csv", "t6.csv"):
        h, f = _table_points(name).T
        pchip = PchipInterpolator(f, PchipInterpolator(h, f).derivative()(h))
        laws[name] = PiecewiseSpring.from_table(h, f), pchip
    # a short table whose stiffness falls at the top end (the exponential continuation above)
    h = np.linspace(0.0, 0.004, 9)
    f = 2000.0 * h - 1.5e5 * h**2
    pchip = PchipInterpolator(f, PchipInterpolator(h, f).derivative()(h))
    laws["softening"] = PiecewiseSpring.from_table(h, f), pchip
    return laws


LAWS = _laws()


def _grid(law: PiecewiseSpring) -> np.ndarray:
    b = law.breaks
    mids = 0.5 * (b[1:] + b[:-1])
    span = b[-1] - b[0]
    outside = np.array([b[0] - span, b[0] - 1.0, b[0] - 1e-9, b[-1] + 1e-9, b[-1] + 1.0])
    return np.sort(np.concatenate([b, mids, outside, [b[-1] + span]]))


def _casadi_outputs(law: SpringLaw, x: ca.SX, via: str) -> list[ca.SX]:
    """(k, dk/df, d2k/df2) at the symbol x: by automatic differentiation of the law's value
    (``ad``) or as the law writes them out (``jet``, one evaluation of the law)."""
    if via == "jet":
        return list(law.jet(CASADI, x))
    k = law.stiffness(CASADI, x)
    dk = ca.gradient(k, x)
    return [k, dk, ca.gradient(dk, x)]


def _casadi(law: SpringLaw, f: np.ndarray, via: str = "ad") -> np.ndarray:
    x = ca.SX.sym("f")
    fn = ca.Function("k", [x], _casadi_outputs(law, x, via))
    return np.array([[float(v) for v in fn(fi)] for fi in f]).T


@_jax.float64
def _jax_values(law: SpringLaw, f: np.ndarray, via: str = "ad") -> np.ndarray:
    jax, jnp = _jax.jax, _jax.jnp
    if via == "jet":
        return np.stack([np.asarray(v) for v in law.jet(JAX, jnp.asarray(f))])

    def k(x):
        return law.stiffness(JAX, x)

    dk = jax.grad(k)
    fns = [jax.vmap(g) for g in (k, dk, jax.grad(dk))]
    return np.stack([np.asarray(g(jnp.asarray(f))) for g in fns])


def _generated_c(law: SpringLaw, f: np.ndarray, tmp: Path, via: str = "ad") -> np.ndarray:
    """The same three outputs through CasADi's generated C, compiled and called by ctypes."""
    x = ca.SX.sym("f")
    cg = ca.CodeGenerator("law.c")
    cg.add(ca.Function("law", [x], [ca.vertcat(*_casadi_outputs(law, x, via))]))
    cg.generate(f"{tmp}/")
    subprocess.run(
        ["cc", "-std=c99", "-O2", "-fPIC", "-shared", "law.c", "-lm", "-o", "law.so"],
        cwd=tmp,
        check=True,
    )
    lib = ctypes.CDLL(str(tmp / "law.so"))
    sizes = [ctypes.c_longlong() for _ in range(4)]
    lib.law_work(*[ctypes.byref(s) for s in sizes])
    dbl = ctypes.c_double
    iw = (ctypes.c_longlong * max(1, sizes[2].value))()
    w = (dbl * max(1, sizes[3].value))()
    out = []
    for fi in f:
        arg_in, res = dbl(fi), (dbl * 3)()
        args = (ctypes.POINTER(dbl) * max(1, sizes[0].value))(ctypes.pointer(arg_in))
        ress = (ctypes.POINTER(dbl) * max(1, sizes[1].value))(ctypes.cast(res, ctypes.POINTER(dbl)))
        assert lib.law(args, ress, iw, w, 0) == 0
        out.append(list(res))
    return np.array(out).T


BACKENDS = {
    "casadi": lambda law, f, tmp, via: _casadi(law, f, via),
    "jax": lambda law, f, tmp, via: _jax_values(law, f, via),
    "c": _generated_c,
}


@pytest.mark.parametrize("via", ["ad", "jet"])
@pytest.mark.parametrize("backend", list(BACKENDS))
@pytest.mark.parametrize("law_name", list(LAWS))
def test_law_matches_pchip_and_continuation(law_name, backend, via, tmp_path):
    """Both ways to the derivatives: automatic differentiation of k_t, and the law's own
    :meth:`jet` (what the exported real-time step uses)."""
    if backend == "c" and shutil.which("cc") is None:
        pytest.skip("needs a C compiler (cc)")
    law, pchip = LAWS[law_name]
    f = _grid(law)
    got = BACKENDS[backend](law, f, tmp_path, via)
    want = _reference(law, pchip, f)
    scale = np.abs(want).max(axis=1, keepdims=True)
    for order in range(3):
        np.testing.assert_allclose(
            got[order], want[order], rtol=1e-11, atol=1e-12 * scale[order, 0], err_msg=f"{order}"
        )


def test_polynomial_law_is_exact_at_its_knots():
    """f(h) = 1000 h + 4e6 h^2 + 2e8 h^3: at the knots k = f'(h) and dk/df = f''(h) / f'(h)."""
    a = [0.0, 1000.0, 4.0e6, 2.0e8]
    law = PiecewiseSpring.from_polynomial(a, h_max=0.006)
    poly = np.polynomial.Polynomial(a)
    h = np.linspace(0.0, 0.006, 129)
    got = _casadi(law, poly(h))
    np.testing.assert_allclose(got[0], poly.deriv(1)(h), rtol=1e-12)
    np.testing.assert_allclose(got[1], poly.deriv(2)(h) / poly.deriv(1)(h), rtol=1e-10)
    np.testing.assert_allclose(_jax_values(law, poly(h))[:2], got[:2], rtol=1e-12)


@pytest.mark.parametrize(
    "law",
    [
        PiecewiseSpring.from_polynomial([0.0, 1000.0, 4.0e6, 2.0e8], h_max=0.006),
        QuadraticSpring(k0=1000.0, c=4.0e6),
        QuadraticSpring(k0=800.0, c=0.0),
    ],
    ids=["polynomial", "quadratic", "linear"],
)
def test_jet_equals_automatic_differentiation(law):
    """The written-out derivatives of :meth:`jet` equal CasADi's and JAX's automatic
    differentiation of the law's value, in and beyond the calibrated range and at its ends."""
    lo, hi = (law.breaks[0], law.breaks[-1]) if isinstance(law, PiecewiseSpring) else (0.0, 50.0)
    f = np.concatenate([np.linspace(lo - 30.0, hi + 30.0, 301), [lo, hi, lo - 1e-9, hi + 1e-9]])
    want = _casadi(law, f)
    scale = np.abs(want).max(axis=1, keepdims=True)
    for got in (_casadi(law, f, "jet"), _jax_values(law, f, "jet")):
        for order in range(3):
            np.testing.assert_allclose(
                got[order], want[order], rtol=1e-12, atol=1e-13 * scale[order, 0]
            )


def test_realtime_step_evaluates_each_law_twice_and_differentiates_none():
    """The exported step of the 8-table hand calls each law's segment lookup twice (k_t and
    its derivatives at the iterate, k_t at the Armijo trial point) and no derivative of it."""
    from forcedist.exported import build_export, resolve_export

    model = get_model(str(EXAMPLE / "hand.toml"))
    r = resolve_export("realtime", None)
    step = build_export(model, r.key, r.formulation_options, r.options, "fd").step
    calls = sum(step.instruction_id(k) == ca.OP_CALL for k in range(step.n_instructions()))
    called = sorted(f.name() for f in step.find_functions())
    assert calls == 2 * model.m
    assert len(called) == model.m and all(name.startswith("segment_") for name in called)

    model = get_model(str(EXAMPLE / "hand.toml"))
    assert (model.n, model.m) == (4, 8)
    assert all(len(s.breaks) == 129 for s in model.springs)
    assert len({s.coeffs.tobytes() for s in model.springs}) == 8


def test_calibrated_hand_generated_solver_matches_python(tmp_path, capsys, monkeypatch):
    """The exported real-time solver of the 8-table hand, built with the package's strict flags,
    gives the Python driver's forces (1e-9 N) and statuses on its test vectors."""
    if shutil.which("cc") is None:
        pytest.skip("needs a C compiler (cc)")
    from forcedist.cli import main

    monkeypatch.setenv("FORCEDIST_CACHE", str(tmp_path / "cache"))
    model = str(EXAMPLE / "hand.toml")
    assert main(["codegen", "--model", model, "--out", str(tmp_path / "c"), "--check"]) == 0
    assert re.search(r"\b(\d+)/\1 test vectors match", capsys.readouterr().out)
