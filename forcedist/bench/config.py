"""The benchmark configuration: ``benchmarks/suites.toml`` read into typed values.

Configuration is data (qpbenchmark): suites, budgets, the timing shift, per-solver request
caps and settings profiles live in the TOML file; this module only reads and checks it. A
missing or mistyped field is a :class:`~forcedist.errors.FieldError` naming it.
"""

from __future__ import annotations

import importlib.util
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from forcedist.errors import FieldError, UsageError


def _benchmarks_dir() -> Path:
    """The suite definitions and cached reference optima: the repository's top-level folder
    benchmarks/, installed as the data package ``forcedist.benchmarks`` (setup.py), so found in
    a checkout and in an installed wheel alike."""
    spec = importlib.util.find_spec("forcedist.benchmarks")
    if spec is None or not spec.submodule_search_locations:
        raise UsageError(
            "forcedist.benchmarks (benchmarks/suites.toml) is not installed: reinstall forcedist "
            "(in a checkout: pip install -e .)"
        )
    return Path(next(iter(spec.submodule_search_locations)))


BENCHMARKS_DIR = _benchmarks_dir()
DEFAULT_CONFIG = BENCHMARKS_DIR / "suites.toml"
#: what a relative model path in the configuration is relative to: the repository root in a
#: checkout, the installed package (which carries examples/ as ``forcedist.examples``) in a wheel
DATA_ROOT = BENCHMARKS_DIR.parent


def resolve_model(name: str) -> str:
    """A configured model: a built-in name as it is, a relative TOML path under
    :data:`DATA_ROOT`, so that ``examples/...`` is found from any working directory."""
    if not name.endswith(".toml") or Path(name).is_absolute():
        return name
    return str(DATA_ROOT / name)


REFERENCE_DIR = BENCHMARKS_DIR / "reference"


@dataclass(frozen=True)
class Profile:
    """One configuration of a solver: a label for the tables and the options it runs with."""

    label: str
    solver: str
    formulation: str
    options: dict[str, Any] = field(default_factory=dict)

    @property
    def key(self) -> str:
        return f"{self.label}:{self.formulation}"


@dataclass(frozen=True)
class BenchConfig:
    source: str
    #: what ``forcedist bench`` runs without --suite and --model: (model, suites) pairs
    default_runs: tuple[tuple[str, tuple[str, ...]], ...]
    seed: int
    warmup: int
    shift_us: float
    failure_time_us: float
    budgets_us: dict[str, float]
    tau_tol: float
    bound_tol: float
    subopt_floor: float
    subopt_tol: float
    recommend_budget: str
    recommend_quantile: float
    recommend_suite: str
    suites: dict[str, dict[str, Any]]
    extra_solvers: tuple[str, ...]
    exclude: tuple[str, ...]
    limits: dict[str, dict[str, int]]
    profiles: tuple[Profile, ...]
    compiled: dict[str, Any]
    batch: dict[str, Any]
    plots: dict[str, Any]
    quick: dict[str, Any]
    #: --quick: at most this many requests per solver and suite (None: the limits above)
    limit_all: int | None = None

    def suite(self, name: str) -> dict[str, Any]:
        """The parameters of one suite."""
        if name not in self.suites:
            raise UsageError(f"unknown suite {name!r}; known: {', '.join(sorted(self.suites))}")
        return self.suites[name]

    def limit(self, profile: Profile, suite: str) -> int | None:
        """At most this many requests of ``suite`` for ``profile`` (None: all)."""
        caps = []
        for key in (profile.key, profile.label, f"{profile.solver}:{profile.formulation}"):
            if key in self.limits and suite in self.limits[key]:
                caps.append(self.limits[key][suite])
                break
        if self.limit_all is not None:
            caps.append(self.limit_all)
        return min(caps) if caps else None

    def budget_us(self, name: str) -> float:
        if name not in self.budgets_us:
            raise FieldError(
                "recommend.budget", f"{name!r} is not one of {', '.join(self.budgets_us)}"
            )
        return self.budgets_us[name]

    def quick_run(self) -> BenchConfig:
        """The small run of ``--quick``: few requests, few starts, one warm-up."""
        q = self.quick
        suites = {
            name: {**params, "n": _get(q, name, int, "quick")}
            for name, params in self.suites.items()
        }
        plots = {
            **self.plots,
            "convergence_requests": _get(q, "convergence_requests", int, "quick"),
            "convergence_iterations": _get(q, "convergence_iterations", int, "quick"),
        }
        compiled = {
            **self.compiled,
            "repeats": _get(q, "compiled_repeats", int, "quick"),
            "suites": _strings(q, "compiled_suites", "quick"),
            "solvers": _strings(q, "compiled_solvers", "quick"),
            "anchors": _strings(q, "compiled_anchors", "quick"),
        }
        batch = {**self.batch, "requests": _get(q, "batch_requests", int, "quick")}
        return replace(
            self,
            warmup=_get(q, "warmup", int, "quick"),
            suites=suites,
            plots=plots,
            compiled=compiled,
            batch=batch,
            limit_all=_get(q, "limit", int, "quick"),
        )


def _get(table: dict[str, Any], key: str, kind: type, where: str) -> Any:
    """``table[key]`` of type ``kind``, or a FieldError naming ``where.key``."""
    name = f"{where}.{key}" if where else key
    if key not in table:
        raise FieldError(name, "missing")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
        raise FieldError(name, f"must be a {kind.__name__}, got {value!r}")
    return value


def _strings(table: dict[str, Any], key: str, where: str) -> tuple[str, ...]:
    values = _get(table, key, list, where)
    if not all(isinstance(v, str) for v in values):
        raise FieldError(f"{where}.{key}", "must be a list of strings")
    return tuple(values)


def _runs(data: dict[str, Any]) -> tuple[tuple[str, tuple[str, ...]], ...]:
    runs = _get(data, "default_runs", list, "")
    if not runs or not all(isinstance(r, dict) for r in runs):
        raise FieldError("default_runs", "must be a list of {model = ..., suites = [...]}")
    return tuple(
        (
            resolve_model(_get(r, "model", str, f"default_runs[{i}]")),
            _strings(r, "suites", f"default_runs[{i}]"),
        )
        for i, r in enumerate(runs)
    )


def _read(path: Path) -> dict[str, Any]:
    """The configuration file's TOML table; a file that cannot be read or parsed is a
    UsageError naming it."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise UsageError(f"cannot read benchmark configuration {path}: {e.strerror}") from e
    except UnicodeDecodeError as e:
        raise UsageError(f"{path}: not UTF-8 text (byte {e.start}), as TOML must be") from e
    except tomllib.TOMLDecodeError as e:
        raise UsageError(f"{path}: invalid TOML: {e}") from e


def _limits(solvers: dict[str, Any]) -> dict[str, dict[str, int]]:
    """``[solvers.limits]``: per profile (its key, label or solver:formulation), a table
    suite = the most requests of that suite it runs."""
    limits: dict[str, dict[str, int]] = {}
    for key, caps in _get(solvers, "limits", dict, "solvers").items():
        if not isinstance(caps, dict):
            raise FieldError(f"solvers.limits.{key}", "must be a table suite = count")
        limits[key] = {s: _get(caps, s, int, f"solvers.limits.{key}") for s in caps}
    return limits


def _profiles(solvers: dict[str, Any]) -> list[Profile]:
    """``[[solvers.profiles]]``: a label for a solver, formulation and options."""
    profiles = []
    for i, p in enumerate(solvers.get("profiles", [])):
        where = f"solvers.profiles[{i}]"
        profiles.append(
            Profile(
                label=_get(p, "label", str, where),
                solver=_get(p, "solver", str, where),
                formulation=_get(p, "formulation", str, where),
                options=dict(p.get("options", {})),
            )
        )
    return profiles


def load_config(path: Path | str = DEFAULT_CONFIG) -> BenchConfig:
    """Read and check a benchmark configuration file.

    Examples:
        >>> from forcedist import load_config
        >>> config = load_config()  # the default, benchmarks/suites.toml
        >>> config.recommend_suite, config.budget_us("1kHz")
        ('random', 1000.0)
    """
    path = Path(path)
    data = _read(path)
    if _get(data, "seed", int, "") < 0:
        raise FieldError("seed", "must be >= 0 (a NumPy seed)", str(path))
    timing = _get(data, "timing", dict, "")
    success = _get(data, "success", dict, "")
    recommend = _get(data, "recommend", dict, "")
    solvers = _get(data, "solvers", dict, "")
    budgets = _get(timing, "budgets_us", dict, "timing")
    limits = _limits(solvers)
    profiles = _profiles(solvers)
    suites = _get(data, "suites", dict, "")
    config = BenchConfig(
        source=str(path),
        default_runs=_runs(data),
        seed=_get(data, "seed", int, ""),
        warmup=_get(timing, "warmup", int, "timing"),
        shift_us=_get(timing, "shift_us", float, "timing"),
        failure_time_us=_get(timing, "failure_time_us", float, "timing"),
        budgets_us={k: _get(budgets, k, float, "timing.budgets_us") for k in budgets},
        tau_tol=_get(success, "tau_tol", float, "success"),
        bound_tol=_get(success, "bound_tol", float, "success"),
        subopt_floor=_get(success, "subopt_floor", float, "success"),
        subopt_tol=_get(success, "subopt_tol", float, "success"),
        recommend_budget=_get(recommend, "budget", str, "recommend"),
        recommend_quantile=_get(recommend, "quantile", float, "recommend"),
        recommend_suite=_get(recommend, "suite", str, "recommend"),
        suites=suites,
        extra_solvers=_strings(solvers, "extra", "solvers"),
        exclude=_strings(solvers, "exclude", "solvers"),
        limits=limits,
        profiles=tuple(profiles),
        compiled=_get(data, "compiled", dict, ""),
        batch=_get(data, "batch", dict, ""),
        plots=_get(data, "plots", dict, ""),
        quick=_get(data, "quick", dict, ""),
    )
    config.budget_us(config.recommend_budget)
    for _, suites in config.default_runs:
        for name in suites:
            config.suite(name)
    return config


__all__ = [
    "BENCHMARKS_DIR",
    "DATA_ROOT",
    "DEFAULT_CONFIG",
    "REFERENCE_DIR",
    "BenchConfig",
    "Profile",
    "load_config",
    "resolve_model",
]
