import csv
import dataclasses

import pytest

from forcedist import get_model
from forcedist.bench.config import load_config
from forcedist.bench.runner import run_suite


@pytest.fixture(scope="session")
def index():
    return get_model("awiwi-index")


@pytest.fixture(scope="session")
def thumb():
    return get_model("awiwi-thumb")


@pytest.fixture(scope="session")
def run_stress(index):
    """The resume tests' bench run: the stress suite on awiwi-index with the quick run's small
    settings, without its per-solver cap (6 rows per configuration), into ``out``."""
    cfg = dataclasses.replace(load_config().quick_run(), limit_all=None)

    def run(out, solvers, **kw):
        return run_suite(
            "stress",
            index,
            cfg,
            out=out,
            command="test",
            solvers=solvers,
            formulations=["7.6"],
            n=6,
            progress=False,
            reference_dir=out / "reference",
            **kw,
        )

    return run


@pytest.fixture(scope="session")
def csv_rows():
    """The rows of a results CSV, as dictionaries of strings."""

    def rows(path):
        with path.open(newline="") as fh:
            return list(csv.DictReader(fh))

    return rows
