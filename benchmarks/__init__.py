"""The benchmark's data: suite definitions (``suites.toml``) and cached best-known optima
(``reference/``), installed as ``forcedist.benchmarks`` (see setup.py) so that ``forcedist
bench`` finds them outside a checkout; ``check_realtime.py`` is the realtime acceptance check."""
