"""``forcedist bench``: compare formulations and solvers on the same requests.

- :mod:`.config`: the configuration ``benchmarks/suites.toml`` (suites, budgets, shift, caps).
- :mod:`.suites`: the seeded request sets (random, trajectory, stress).
- :mod:`.reference`: certified global optima of (7.6) (solver `global`, on Dask), cached.
- :mod:`.harness`: the configurations (every installed registered solver x formulation) and the
  timing loop; :mod:`.store`: the resumable long-format CSV.
- :mod:`.metrics`: success, suboptimality, shifted geometric means, the recommendation.
- :mod:`.report`, :mod:`.plots`: the Markdown report, JSON summary and figures;
  :mod:`.environment`: the machine and software a measurement was made on.
- :mod:`.runner`: a suite's run: measure, assemble, write.
"""

from forcedist.bench.config import BenchConfig, load_config
from forcedist.bench.runner import SuiteRun, run_bench

__all__ = ["BenchConfig", "SuiteRun", "load_config", "run_bench"]
