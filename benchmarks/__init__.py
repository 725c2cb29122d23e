"""The benchmark's data: suite definitions (``suites.toml``) and cached best-known optima
(``reference/``), installed as ``forcedist.benchmarks`` (see setup.py) so that ``forcedist
bench`` finds them outside a checkout. The development tools in ``tools/`` (the real-time
acceptance check, instruction counts, code-generation cost) run from a checkout and are not
installed."""
