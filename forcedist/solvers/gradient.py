"""The projected gradient search of Algorithm 2 on (7.7), in NumPy and in JAX.

Each iteration evaluates the cost C and gradient g of (7.7) at the trial point alpha - s g and
accepts it if C < C_best. Three variants (option ``variant``, documented in
:mod:`forcedist.exported.gradient`): ``printed`` (the literal text), ``errata`` (errata 7 only:
g kept on a rejected trial) and ``corrected`` (errata and step growth on acceptance).

The loop body is written once (:func:`forcedist.exported.gradient.search_step`, against
``numpy``, ``jax.numpy`` or CasADi expressions, with the options and the variants);
``gradient`` runs it in Python with the cost from a compiled CasADi function, ``gradient-jax``
runs it under ``jax.jit`` (``lax.fori_loop``), and :meth:`GradientSearchJax.solve_batch` under
``jax.vmap`` over a batch of requests. "Projected" refers to the search in the kernel of P^T: the
torque is exact by construction; the bounds are only discouraged by the potentials.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from forcedist import _jax
from forcedist.backend import CASADI, Evaluator
from forcedist.exported.gradient import GradientOptions, SearchState, search_step
from forcedist.feasibility import midrange_forces
from forcedist.formulations.base import (
    Formulation,
    Params,
    StiffnessOptions,
    numeric_params,
    objective,
)
from forcedist.model import HandModel
from forcedist.problem import Request, Status
from forcedist.solvers.registry import Output, register
from forcedist.symbolic import casadi_params, pack_params


class _Search:
    """What both drivers share: the start point and the status."""

    model: HandModel
    options: GradientOptions

    def start(self, request: Request, params: Params, warm_start: np.ndarray | None) -> np.ndarray:
        if warm_start is not None:
            f = warm_start
        elif self.options.start == "midrange":
            f = midrange_forces(self.model, request.tau_des, request.q)
        else:
            f = params.f0
        return params.basis.T @ (f - params.f0)

    def status(self, c: float, g: np.ndarray) -> Status:
        if not (np.isfinite(c) and np.all(np.isfinite(g))):
            return Status.NUMERICAL_FAILURE
        ok = np.linalg.norm(g) <= self.options.gtol * (1.0 + abs(c))
        return Status.SOLVED if ok else Status.ITERATION_LIMIT


_FORMS = ("7.7",)


@register(
    "gradient",
    formulations=_FORMS,
    options=GradientOptions,
    requires=("casadi",),
    summary="Algorithm 2 (projected gradient on (7.7)) in NumPy, cost from CasADi",
)
class GradientSearch(_Search):
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: GradientOptions,
    ) -> None:
        self.model, self.options = model, options
        params, p = casadi_params(model)
        alpha = ca.SX.sym("alpha", model.kernel_dim)
        C = objective(CASADI, formulation.terms(CASADI, model, alpha, params, fopts), fopts.norm)
        self.cost_grad_fn = Evaluator(
            ca.Function("cost_grad", [alpha, p], [C, ca.gradient(C, alpha)])
        )

    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        params = numeric_params(self.model, request.tau_des, request.K_des, request.q)
        p = pack_params(params)

        def cost_grad(a: np.ndarray) -> tuple[float, np.ndarray]:
            c, g = self.cost_grad_fn(a, p)
            return c, np.atleast_1d(g)

        a0 = self.start(request, params, warm_start)
        st = SearchState(a0, np.zeros_like(a0), self.options.step, np.inf)
        history = []
        for _ in range(self.options.iterations):
            st = search_step(np, cost_grad, self.options, st)
            if self.options.record:
                history.append(float(st.c_best))
        c, g = cost_grad(st.alpha)
        info: dict[str, Any] = {"cost": c, "step": float(st.s)}
        if self.options.record:
            info["history"] = history
        return Output(
            f=params.f0 + params.basis @ st.alpha,
            status=self.status(c, g),
            iterations=self.options.iterations,
            info=info,
        )


@register(
    "gradient-jax",
    formulations=_FORMS,
    options=GradientOptions,
    requires=("jax",),
    summary="Algorithm 2 (projected gradient on (7.7)) under jax.jit; vmap for batches",
)
class GradientSearchJax(_Search):
    @_jax.float64
    def __init__(
        self,
        model: HandModel,
        formulation: Formulation,
        fopts: StiffnessOptions,
        options: GradientOptions,
    ) -> None:
        self.model, self.options = model, options
        jax, jnp, JAX = _jax.jax, _jax.jnp, _jax.JAX  # JAX is imported here, on first use

        def cost(alpha, tau, K, q, f0, basis):
            p = Params(tau_des=tau, K_des=K, q=q, f0=f0, basis=basis)
            return objective(JAX, formulation.terms(JAX, model, alpha, p, fopts), fopts.norm)

        value_grad = jax.value_and_grad(cost)

        def run(alpha0, tau, K, q, f0, basis):
            def cost_grad(a):
                return value_grad(a, tau, K, q, f0, basis)

            def body(_, st):
                return search_step(jnp, cost_grad, options, st)

            st0 = SearchState(
                alpha0, jnp.zeros_like(alpha0), jnp.asarray(options.step), jnp.asarray(jnp.inf)
            )
            st = jax.lax.fori_loop(0, options.iterations, body, st0)
            c, g = cost_grad(st.alpha)
            return f0 + basis @ st.alpha, c, g

        self._run = jax.jit(run)
        self._run_batch = jax.jit(jax.vmap(run))

    @_jax.float64
    def solve(self, request: Request, warm_start: np.ndarray | None) -> Output:
        params = numeric_params(self.model, request.tau_des, request.K_des, request.q)
        a0 = self.start(request, params, warm_start)
        f, c, g = self._run(a0, params.tau_des, params.K_des, params.q, params.f0, params.basis)
        f, c, g = np.asarray(f), float(c), np.asarray(g)
        return Output(
            f=f, status=self.status(c, g), iterations=self.options.iterations, info={"cost": c}
        )

    @_jax.float64
    def solve_batch(self, requests: list[Request]) -> tuple[np.ndarray, list[Status]]:
        """Forces (B x m) and statuses for validated requests, in one vmapped call."""
        ps = [numeric_params(self.model, r.tau_des, r.K_des, r.q) for r in requests]
        a0 = np.stack([self.start(r, p, None) for r, p in zip(requests, ps, strict=True)])
        stacked = [
            np.stack([getattr(p, k) for p in ps]) for k in ("tau_des", "K_des", "q", "f0", "basis")
        ]
        f, c, g = self._run_batch(a0, *stacked)
        c, g = np.asarray(c), np.asarray(g)
        return np.asarray(f), [self.status(ci, gi) for ci, gi in zip(c, g, strict=True)]


__all__ = [
    "GradientSearch",
    "GradientSearchJax",
]
