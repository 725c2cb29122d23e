"""The package list, which pyproject.toml cannot state: every package under forcedist/ (with
``forcedist.formulations``: the symbolic link forcedist/formulations to the top-level folder
formulations/, so that it is not a generic top-level package) and the top-level folder
benchmarks/ (suite definitions, reference optima) and examples/ (the example hands the suites
name) as the data packages ``forcedist.benchmarks`` and ``forcedist.examples``. Everything else
is configured in pyproject.toml."""

from setuptools import find_namespace_packages, setup

setup(
    packages=[
        *find_namespace_packages(include=["forcedist", "forcedist.*"], exclude=["*.__pycache__"]),
        "forcedist.benchmarks",
        "forcedist.examples",
    ],
    package_dir={"forcedist.benchmarks": "benchmarks", "forcedist.examples": "examples"},
)
