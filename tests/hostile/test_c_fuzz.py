"""The generated C under AddressSanitizer and UndefinedBehaviorSanitizer: ``fuzz.c`` drives
``fd_solve_ws`` with mutated inputs and checks every answer against the header's promise
(issue 10, items 5 and 6). ``FORCEDIST_FUZZ_INPUTS`` sets the number of inputs (CI: 100,000
for ``realtime``; ``make fuzz``: 1,000,000 and more)."""

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from forcedist.codegen import package
from forcedist.problem import Request
from forcedist.sampling import random_requests

HERE = Path(__file__).parent
INPUTS = int(os.environ.get("FORCEDIST_FUZZ_INPUTS", "100000"))
#: Algorithm 2 runs its 1000 iterations on every input: a tenth of the inputs
SHARE = {"realtime": 1.0, "gradient": 0.1}


def _c_array(x) -> str:
    return ", ".join(f"{v:.17g}" for v in np.ravel(x))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc (sanitizers)")
@pytest.mark.parametrize("solver", ["realtime", "gradient"])
def test_fuzz_under_sanitizers(tmp_path, index, solver):
    pkg = package.generate(index, solver, tmp_path / "pkg", vectors=4)
    model = index
    seeds = [
        *package.test_requests(model, 16),
        *((r, None) for r in random_requests(model, 48, seed=11)),
        (Request(np.zeros(model.n), np.zeros((model.n, model.n))), None),
    ]
    package.write_vectors(tmp_path / "seeds.txt", pkg.functions, seeds, expected=False)
    mid = 0.5 * (model.f_min + model.f_max)
    (tmp_path / "fuzz_model.h").write_text(
        f"static const double FZ_F_MIN[FD_M] = {{{_c_array(model.f_min)}}};\n"
        f"static const double FZ_F_MAX[FD_M] = {{{_c_array(model.f_max)}}};\n"
        f"static const double FZ_PRETENSION[FD_M] = {{{_c_array(mid)}}};\n"
        f"static const double FZ_P[FD_M * FD_N] = {{{_c_array(model.P())}}};\n"
    )
    exe = tmp_path / "fuzz"
    flags = ["-std=c99", "-O1", "-g", "-fno-omit-frame-pointer"]
    sanitize = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
    subprocess.run(
        [
            "gcc",
            *flags,
            *sanitize,
            f"-I{pkg.directory}",
            f"-I{tmp_path}",
            str(HERE / "fuzz.c"),
            str(pkg.directory / "fd.c"),
            str(pkg.directory / "fd_casadi.c"),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
        capture_output=True,
    )
    count = max(1000, int(INPUTS * SHARE[solver]))
    run = subprocess.run(
        [str(exe), str(tmp_path / "seeds.txt"), str(count), "1"],
        capture_output=True,
        text=True,
        timeout=3600,
        env={**os.environ, "UBSAN_OPTIONS": "print_stacktrace=1"},
    )
    assert "runtime error" not in run.stderr and "AddressSanitizer" not in run.stderr, run.stderr
    summary = json.loads(run.stdout)
    print(solver, json.dumps(summary))
    assert summary["inputs"] == count
    assert summary["failed"] == 0, (summary, run.stderr)
    assert run.returncode == 0
    # the mutations reach every outcome the solver has (else the fuzzing is too tame)
    statuses = summary["by_status"]
    assert statuses["solved"] > 0 and statuses["invalid_input"] > 0
    assert statuses["infeasible_torque"] > 0
