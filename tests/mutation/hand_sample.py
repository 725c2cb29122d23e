"""The issue's hand-made mutation sample, kept as a standing check: each mutant (a text
replacement in one source file) must make its test fail. Run by `make mutation` after the
mutmut runs (mutmut's own operators do not produce these: names such as min/max, constants at
module level, removed calls).

    .venv/bin/python tests/mutation/hand_sample.py
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

#: (source file, text, its mutant, the test that must fail)
SAMPLE: list[tuple[str, str, str, str]] = [
    (
        "forcedist/kernel/bounds.py",
        "box = np.minimum(coef * (lo - alpha), coef * (hi - alpha)).sum()",
        "box = np.maximum(coef * (lo - alpha), coef * (hi - alpha)).sum()",
        "tests/solvers/test_branch_bound.py::test_the_linear_dual_bound_is_below_the_lps_minimum",
    ),
    (
        "forcedist/solvers/branch_bound.py",
        "lower = min(closed_min, open_min, inc.value)",
        "lower = max(closed_min, open_min, inc.value)",
        "tests/solvers/test_branch_bound.py::test_the_tree_finds_the_global_minimum_the_local_searches_miss",
    ),
    (
        "forcedist/solvers/branch_bound.py",
        "            closed_min = min(closed_min, lb)\n",
        "            closed_min = max(closed_min, lb)\n",
        "tests/solvers/test_branch_bound.py::test_the_tree_finds_the_global_minimum_the_local_searches_miss",
    ),
    (
        "forcedist/kernel/problem.py",
        "    if res > tol * scale:\n        return False\n",
        "",
        "tests/solvers/test_branch_bound.py::test_local_minima_and_the_local_minimum_test",
    ),
    (
        "forcedist/solvers/branch_bound.py",
        "f = np.clip(prob.forces(inc.alpha), model.f_min, model.f_max)",
        "f = prob.forces(inc.alpha)",
        "tests/solvers/test_branch_bound.py::test_answers_are_exactly_in_bounds",
    ),
    (
        "forcedist/feasibility.py",
        "return f, float(np.max(np.abs(P.T @ f - tau_des)))",
        "return f, float(np.min(np.abs(P.T @ f - tau_des)))",
        "tests/test_feasibility.py",
    ),
    (
        "forcedist/feasibility.py",
        "f = np.clip(x, model.f_min, model.f_max)",
        "f = x",
        "tests/test_feasibility.py::test_closest_torque_forces_are_clipped_into_the_bounds",
    ),
    (
        "forcedist/validate.py",
        "if abs(x) > limit:",
        "if abs(x) >= limit:",
        "tests/test_validate.py::test_real_accepts_up_to_the_limit",
    ),
    (
        "forcedist/validate.py",
        "big = np.abs(arr) > limit",
        "big = np.abs(arr) >= limit",
        "tests/test_validate.py::test_real_array_values",
    ),
    (
        "forcedist/exported/driver.py",
        "return candidate[1] == SOLVED and not candidate[2] and candidate[3] < score",
        "return candidate[1] == SOLVED and candidate[3] < score",
        "tests/solvers/test_driver.py::test_a_later_start_must_converge_to_feasible_forces",
    ),
    (
        "forcedist/exported/driver.py",
        "KEEP_REL, KEEP_ABS = 1.0e-4, 1.0e-8",
        "KEEP_REL, KEEP_ABS = 1.0e-3, 1.0e-8",
        "tests/solvers/test_driver.py",
    ),
]


def main() -> int:
    # a timeout's SIGTERM still restores the source file (the finally below)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    failures = 0
    for path, text, mutant, test in SAMPLE:
        source = ROOT / path
        original = source.read_text()
        if original.count(text) != 1:
            print(f"STALE  {path}: {text.strip()!r} not found once")
            failures += 1
            continue
        source.write_text(original.replace(text, mutant))
        try:
            run = subprocess.run(
                [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test],
                cwd=ROOT,
                capture_output=True,
                timeout=600,
            )
        finally:
            source.write_text(original)
        killed = run.returncode == 1
        failures += not killed
        print(
            f"{'killed' if killed else 'SURVIVED'}  {path}: {text.strip()!r} -> {mutant.strip()!r}"
        )
    print(f"hand sample: {len(SAMPLE) - failures} of {len(SAMPLE)} killed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
