"""The package list, which pyproject.toml cannot state: every package under forcedist/, and the
top-level folder formulations/ installed as ``forcedist.formulations`` (not as a generic
top-level package). Everything else is configured in pyproject.toml."""

from setuptools import find_namespace_packages, setup

setup(
    packages=[
        *find_namespace_packages(include=["forcedist", "forcedist.*"], exclude=["*.__pycache__"]),
        "forcedist.formulations",
    ],
    package_dir={"forcedist.formulations": "formulations"},
)
