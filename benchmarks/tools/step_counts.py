"""What one iteration of the exported local solve costs (issue 22, "a faster step"): on the
feasible requests of the bench's random suite of one model, single start (``multistart=false``),
the callgrind instructions of each ``fd_solve`` and of its ``fd_step`` calls (gcc -O2, the
package's ``timing_callgrind`` build), the iterations of the Python driver of the same functions
(equal to C's), and the operations of the step function by kind, read from its CasADi
instruction list (what the generated C does per call):

    .venv/bin/python benchmarks/tools/step_counts.py [--model awiwi-index] [--solver realtime]
        [--option k=v ...] [--save answers.npz] [--compare answers.npz]

``--save`` writes the solver's answers with its default options (every start; forces and
objective per request of the random suite, feasible and not) and ``--compare`` prints the
largest change of the forces and of the objective against a saved file: a change of the step
must keep the answers. One JSON object on stdout; needs valgrind and a C compiler.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import tempfile
from collections import Counter
from pathlib import Path

import casadi as ca
import numpy as np

from forcedist.bench.config import load_config
from forcedist.bench.suites import make_suite
from forcedist.codegen import compiled_package
from forcedist.codegen.build import compiler, make_command
from forcedist.codegen.package import write_vectors
from forcedist.exported import resolve_export
from forcedist.models import get_model
from forcedist.solve import make_solver

#: the step function's SX operations by kind (the rest: inputs, outputs, constants, copies)
KINDS = {
    "flops": ("OP_ADD", "OP_SUB", "OP_MUL", "OP_NEG", "OP_SQ", "OP_TWICE", "OP_FABS"),
    "selects": ("OP_IF_ELSE_ZERO", "OP_FMIN", "OP_FMAX"),
    "comparisons": ("OP_LT", "OP_LE", "OP_EQ", "OP_NE", "OP_NOT", "OP_AND", "OP_OR"),
    "divisions": ("OP_DIV", "OP_INV"),
    "sqrt": ("OP_SQRT",),
    "exp": ("OP_EXP",),
    "log": ("OP_LOG",),
}


def operations(fn: ca.Function) -> dict[str, int]:
    """The operations of an SX function by kind (:data:`KINDS`)."""
    counts = Counter(fn.instruction_id(k) for k in range(fn.n_instructions()))
    out = {kind: sum(counts[getattr(ca, op)] for op in ops) for kind, ops in KINDS.items()}
    known = {getattr(ca, op) for ops in KINDS.values() for op in ops}
    skip = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER, ca.OP_ASSIGN}
    out["other"] = sum(n for op, n in counts.items() if op not in known | skip)
    return out


def _dump_costs(dump: Path, callee: str) -> tuple[int, int, int]:
    """(total instructions, inclusive instructions of the calls to ``callee``, their number)
    of one callgrind dump (names are compressed: ``(id) name`` once, then ``(id)``)."""
    names: dict[str, str] = {}
    total = inclusive = calls = 0
    lines = dump.read_text().splitlines()
    for i, line in enumerate(lines):
        if line.startswith(("summary:", "totals:")):
            total = int(line.split()[1])
        found = re.match(r"c?fn=\((\d+)\)(?: (.+))?", line)
        if found and found.group(2):
            names[found.group(1)] = found.group(2)
        if found and line.startswith("cfn=") and names.get(found.group(1)) == callee:
            calls += int(lines[i + 1].split()[0].removeprefix("calls="))
            inclusive += int(lines[i + 2].split()[1])
    return total, inclusive, calls


def callgrind(pkg, pairs, work: Path) -> list[tuple[int, int, int]]:
    """Per request: (fd_solve instructions, fd_step instructions, fd_step calls)."""
    suite = work / "suite.txt"
    write_vectors(suite, pkg.functions, pairs, expected=False)
    subprocess.run(
        make_command("timing_callgrind", f"CC={compiler()}"), cwd=pkg.directory, check=True
    )
    out = work / "cg.out"
    subprocess.run(
        [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            str(pkg.directory / "timing_callgrind"),
            str(suite),
        ],
        check=True,
        capture_output=True,
    )
    dumps = sorted(work.glob("cg.out.*"), key=lambda p: int(p.suffix[1:]))
    return [_dump_costs(d, f"{pkg.prefix}_step") for d in dumps]


def answers(name: str, model, requests) -> tuple[np.ndarray, np.ndarray]:
    """The forces and (7.6) objectives of solver ``name`` (default options), request by
    request."""
    solver = make_solver(name, model)
    forces, objective = [], []
    for req in requests:
        result = solver.run(req)
        assert result.metrics is not None
        forces.append(result.f)
        objective.append(result.metrics.objective)
    return np.stack(forces), np.array(objective)


def stats(values) -> dict[str, float]:
    return {"median": float(np.median(values)), "max": float(np.max(values))}


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--model", default="awiwi-index")
    parser.add_argument("--solver", default="realtime", help="an exported (7.6) solver")
    parser.add_argument("--option", action="append", default=[], help="solver option k=v")
    parser.add_argument("--save", type=Path, help="write the default solver's answers here")
    parser.add_argument("--compare", type=Path, help="compare its answers with this file")
    args = parser.parse_args()
    model, cfg = get_model(args.model), load_config()
    options = {"multistart": "false", **dict(pair.split("=", 1) for pair in args.option)}
    r = resolve_export(args.solver, options)
    pkg = compiled_package(model, r.key, r.formulation_options, r.options)
    fns = pkg.functions
    suite = make_suite("random", model, dict(cfg.suite("random")), cfg.seed)
    feasible = [c.request for c in suite.cases if c.feasible]
    iterations = []
    for req in feasible:
        q = model.q_nominal if req.q is None else req.q
        iterations.append(fns.run(req.tau_des, req.K_des, q, None)[2])
    with tempfile.TemporaryDirectory(prefix="fd-step-counts-") as tmp:
        counts = np.array(callgrind(pkg, [(q, None) for q in feasible], Path(tmp)))
    row = {
        "model": model.name,
        "solver": r.key,
        "options": options,
        "requests": len(feasible),
        "iterations": stats(iterations),
        "instructions_per_solve": stats(counts[:, 0]),
        "instructions_per_step_call": stats(counts[:, 1] / counts[:, 2]),
        "instructions_per_iteration": stats(counts[:, 0] / np.maximum(iterations, 1)),
        "step_operations": operations(fns.step),
    }
    if args.save or args.compare:
        forces, objective = answers(args.solver, model, [c.request for c in suite.cases])
        if args.save:
            np.savez(args.save, forces=forces, objective=objective)
        if args.compare:
            old = np.load(args.compare)
            row["max_abs_df"] = float(np.max(np.abs(forces - old["forces"])))
            scale = np.maximum(np.abs(old["objective"]), 1e-3)
            row["max_rel_dobjective"] = float(np.max(np.abs(objective - old["objective"]) / scale))
    print(json.dumps(row, indent=1))


if __name__ == "__main__":
    main()
