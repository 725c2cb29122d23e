"""``make mutation``: mutmut over the core modules, one module at a time, each module's mutants
against that module's own fast tests (:data:`MODULES`), in its own folder mutants/<dotted module
name>/ (so a module's results and test map survive the others' runs, and a rerun tests only what
changed).

    .venv/bin/python tests/mutation/run.py run MODULE    # mutate and test one module
    .venv/bin/python tests/mutation/run.py report        # the counts; exit 1 below MIN_KILL_RATE

The report sets aside the equivalent mutants listed in tests/mutation/equivalent.toml (a mutant
that cannot change behaviour, named by its function and its changed line, with the reason), so
the kill rate is killed / (mutants - equivalent). Timeouts count as killed (the mutant made the
tests hang, which the suite notices), as mutmut counts them. Shared mutmut settings are in
pyproject.toml's [tool.mutmut].
"""

from __future__ import annotations

import os
import sys
import tomllib
from collections import Counter
from pathlib import Path
from typing import Any

from mutmut import configuration

ROOT = Path(__file__).resolve().parents[2]
EQUIVALENT = Path(__file__).with_name("equivalent.toml")
MIN_KILL_RATE = 0.90

#: the tests of the kernel-coordinate problem, its bounds, local search and QP and of the search
#: over them; new test files go into tests/kernel/, so that a rerun retests only the survivors
#: (mutmut retests every mutant of the functions an edited test file covers)
KERNEL_TESTS = [
    "tests/solvers/test_branch_bound.py",
    "tests/solvers/test_global_edges.py",
    "tests/kernel/",
]

#: module -> the tests its mutants run (pytest arguments: files, node ids, -k, -m); mutmut then
#: runs, per mutant, only the selected tests that executed the mutated function
MODULES: dict[str, list[str]] = {
    "forcedist/judging.py": ["tests/test_judge.py"],
    "forcedist/feasibility.py": [
        "tests/test_feasibility.py",
        "tests/solvers/test_closest_torque.py",
    ],
    "forcedist/validate.py": ["tests/test_validate.py"],
    "forcedist/exported/driver.py": ["tests/solvers/test_driver.py"],
    **dict.fromkeys(
        (
            "forcedist/kernel/problem.py",
            "forcedist/kernel/bounds.py",
            "forcedist/kernel/local.py",
            "forcedist/qp/dense.py",
            "forcedist/solvers/branch_bound.py",
        ),
        KERNEL_TESTS,
    ),
    "forcedist/springs.py": [
        "tests/test_spring_laws.py",
        *(
            f"tests/test_springs.py::test_law_matches_pchip_and_continuation[{law}-casadi-{via}]"
            for law in ("t1.csv", "t6.csv", "softening")
            for via in ("ad", "jet")
        ),
        "tests/test_springs.py::test_polynomial_law_is_exact_at_its_knots",
        "tests/test_springs.py::test_jet_equals_automatic_differentiation",
    ],
}


def mutants_dir(module: str) -> str:
    """mutants/<the module's dotted name>: one folder per module, whatever its file name."""
    return f"mutants/{module.removesuffix('.py').replace('/', '.')}"


def configure(module: str) -> None:
    """mutmut's configuration of pyproject.toml with this module's source, tests and folder."""
    overrides = {
        "only_mutate": [module],
        "pytest_add_cli_args_test_selection": MODULES[module],
        "mutants_dir": mutants_dir(module),
    }
    base = configuration._config_reader()  # pyright: ignore[reportPrivateUsage]

    def reader(key: str, default: Any) -> Any:
        return overrides[key] if key in overrides else base(key, default)

    configuration._config_reader = lambda: reader  # pyright: ignore[reportPrivateUsage]
    configuration.reset_config()


def run(module: str) -> None:
    # one thread per worker: the timeouts are CPU time, which BLAS threads would multiply
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    configure(module)
    from mutmut.__main__ import cli

    jobs = os.environ.get("MUTATION_JOBS", "1")
    cli.main(["run", "--max-children", jobs], standalone_mode=False)


def changed_lines(diff: str) -> tuple[str, str]:
    """The removed and the added lines of a mutant's diff, stripped and joined."""
    lines = diff.splitlines()[2:]
    old = " ".join(x[1:].strip() for x in lines if x.startswith("-"))
    new = " ".join(x[1:].strip() for x in lines if x.startswith("+"))
    return old, new


def function_of(name: str) -> str:
    """The function (``Class.method`` for a method) a mutant name belongs to."""
    mangled = name.rpartition(".")[2].partition("__mutmut_")[0]
    return mangled.removeprefix("x_").removeprefix("xǁ").replace("ǁ", ".")


def equivalents() -> list[dict[str, str]]:
    return tomllib.loads(EQUIVALENT.read_text())["equivalent"]


def report() -> int:
    from mutmut.mutation.data import SourceFileMutationData
    from mutmut.mutation.diff_apply import get_diff_for_mutant
    from mutmut.stats import status_by_exit_code

    listed = equivalents()
    used: set[int] = set()
    total = Counter[str]()
    print(f"{'module':36} {'mutants':>7} {'killed':>6} {'survived':>8} {'equiv':>5} {'timeout':>7}")
    survivors = []
    for module in MODULES:
        configure(module)
        data = SourceFileMutationData(path=Path(module))
        if not (Path(mutants_dir(module)) / (module + ".meta")).exists():
            print(f"{module:36} not run")
            total["not run"] += 1
            continue
        data.load()
        counts = Counter[str]()
        for name, code in data.exit_code_by_key.items():
            status = status_by_exit_code[code]
            counts["mutants"] += 1
            if status == "timeout":
                counts["timeout"] += 1
                status = "killed"
            if status == "survived":
                old, new = changed_lines(get_diff_for_mutant(name, path=module))
                match = [
                    i
                    for i, e in enumerate(listed)
                    if e["module"] == module
                    and e["function"] == function_of(name)
                    and e["before"] == old
                    and e["after"] == new
                ]
                if match:
                    used.update(match)
                    status = "equivalent"
                else:
                    survivors.append(f"{name}: {old!r} -> {new!r}")
            counts[status] += 1
        total.update(counts)
        print(
            f"{module:36} {counts['mutants']:7} {counts['killed']:6} {counts['survived']:8} "
            f"{counts['equivalent']:5} {counts['timeout']:7}"
            + "".join(
                f" {k}={v}"
                for k, v in counts.items()
                if k not in ("mutants", "killed", "survived", "equivalent", "timeout")
            )
        )
    for i, e in enumerate(listed):
        if i not in used:
            print(f"stale entry in {EQUIVALENT.name}: {e['function']}: {e['before']!r}")
    counted = total["mutants"] - total["equivalent"]
    rate = total["killed"] / counted if counted else 0.0
    print(
        f"{'all':36} {total['mutants']:7} {total['killed']:6} {total['survived']:8} "
        f"{total['equivalent']:5} {total['timeout']:7}"
    )
    print(f"kill rate {rate:.1%} (killed / (mutants - equivalent)); required {MIN_KILL_RATE:.0%}")
    for line in survivors:
        print("survived", line)
    return 0 if rate >= MIN_KILL_RATE and not total["not run"] else 1


def main(argv: list[str]) -> int:
    os.chdir(ROOT)
    if argv[:1] == ["run"] and len(argv) == 2 and argv[1] in MODULES:
        run(argv[1])
        return 0
    if argv == ["report"]:
        return report()
    print(f"usage: run.py run MODULE | report; MODULE one of {', '.join(MODULES)}")
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
