"""Sweeps: one spec, many cases (e.g. the weights 0:0.1:1 of a weighted sum), run in parallel processes.

A case is a set of ``--set`` overrides.  ``--set KEY=start:step:stop`` sweeps a
value; ``--couple NAME=EXPR`` sets a sibling key from the swept ones
(``load_jerk=1-effort``: the key next to the swept ``...terms.effort``).  Every
case is solved in a worker process and written to ``OUT/cases/<id>/``; a failed
case is recorded and the others continue; a re-run skips finished cases
(resume).  With anchor normalization the anchors are solved once for all
cases and passed as fixed scales.  ``OUT/sweep.csv`` tabulates every case.
"""

from __future__ import annotations

import ast
import csv
import itertools
import json
import operator
import time
import traceback
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionspec.errors import SpecError
from motionspec.spec.diagnostics import Diagnostic


@dataclass
class Case:
    id: str
    values: dict[str, float]  # swept and coupled keys -> value
    overrides: list[str]


def parse_range(text: str) -> list[float]:
    """'0:0.1:1' -> [0, 0.1, ..., 1] (inclusive); 'a,b,c' -> the list; a number -> [it]."""
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{text!r} is not start:step:stop")
        start, step, stop = (float(v) for v in parts)
        if step <= 0:
            raise ValueError(f"the step of {text!r} must be positive")
        n = int(np.floor((stop - start) / step + 1e-9)) + 1
        return [round(start + i * step, 12) for i in range(n)]
    return [float(v) for v in text.split(",")]


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def evaluate(expr: str, names: dict[str, float]) -> float:
    """A small arithmetic expression over the swept names: numbers, names, + - * /, parentheses."""
    def walk(node):
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id not in names:
                raise ValueError(f"{expr!r} uses {node.id!r}, which is not swept (swept: {', '.join(names)})")
            return names[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](walk(node.left), walk(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -walk(node.operand)
        raise ValueError(f"cannot read {expr!r}: use numbers, swept names and + - * /")
    return float(walk(ast.parse(expr, mode="eval")))


def merge_options(base: list[str], overrides: list[str]) -> list[str]:
    """``KEY=VALUE`` options of ``base`` with those of ``overrides`` replacing the same KEY."""
    keys = {text.partition("=")[0].strip() for text in overrides}
    return [text for text in base if text.partition("=")[0].strip() not in keys] + list(overrides)


def _is_swept(value: str) -> bool:
    """'start:step:stop' or a comma list of numbers sweeps; YAML flow values, quoted text and other text are fixed."""
    text = value.strip()
    if text.startswith(("{", "[", "'", '"')):
        return False
    if ":" in text:
        return True
    parts = text.split(",")
    if len(parts) < 2:
        return False
    try:
        [float(p) for p in parts]
    except ValueError:
        return False
    return True


def build_cases(sets: list[str], couples: list[str]) -> list[Case]:
    """The cartesian product of the swept values, with the coupled keys computed for each."""
    swept: dict[str, list[float]] = {}
    fixed: list[str] = []
    problems = []
    for text in sets:
        key, _, value = text.partition("=")
        if not _ or not key:
            problems.append(Diagnostic(f"--set {text}", None, None, (), "expected KEY=VALUE or KEY=start:step:stop"))
            continue
        if _is_swept(value):
            try:
                swept[key.strip()] = parse_range(value)
            except ValueError as exc:
                problems.append(Diagnostic(f"--set {text}", None, None, (), str(exc), "write start:step:stop"))
        else:
            fixed.append(text)
    if problems:
        raise SpecError(problems)
    short = {key.rsplit(".", 1)[-1]: key for key in swept}
    cases = []
    for i, combo in enumerate(itertools.product(*swept.values()) if swept else [()]):
        values = dict(zip(swept, combo))
        names = {k.rsplit(".", 1)[-1]: v for k, v in values.items()}
        for text in couples:
            name, _, expr = text.partition("=")
            name = name.strip()
            try:
                value = evaluate(expr, names)
            except (ValueError, SyntaxError) as exc:
                raise SpecError([Diagnostic(f"--couple {text}", None, None, (), str(exc),
                                            "e.g. --couple load_jerk=1-effort")]) from None
            sibling = next(iter(short.values())).rsplit(".", 1)[0] + "." + name if short else name
            values[sibling] = round(value, 12)
        overrides = fixed + [f"{k}={v!r}" for k, v in values.items()]
        cases.append(Case(f"case{i:03d}", values, overrides))
    return cases


def run_case(spec_path: str, case: Case, directory: str, extra: list[str], measured: list[str]) -> dict:
    """Worker: solve one case and write its results; never raises (failures are a result)."""
    start = time.perf_counter()
    out = Path(directory)
    try:
        from motionspec.pipeline import overall_status, solve_task
        from motionspec.results.files import prepare_output, write_results
        from motionspec.spec.loader import load_spec

        task = load_spec(spec_path, case.overrides + extra)
        outcomes = solve_task(task)
        prepare_output(out, overwrite=True)
        write_results(out, task, outcomes, time.perf_counter() - start, spec_path)
        row = {"case": case.id, **case.values, "status": overall_status(outcomes).value,
               "objective": sum(o.result.objective for o in outcomes),
               "iterations": sum(o.result.iterations for o in outcomes), "wall_time_s": time.perf_counter() - start}
        for o in outcomes:
            for term, c in o.costs.items():
                row[f"{term}"] = c["value"]
                if "normalized" in c:
                    row[f"{term}.normalized"] = c["normalized"]
        if measured:
            from motionspec.analysis.compare import compare, load_prediction
            from motionspec.results.trajectory import read_csv

            predicted = load_prediction(out)
            errors = [compare(predicted, read_csv(m), m).overall_rmse_deg for m in measured]
            row["rmse_deg"] = float(np.mean(errors))
    except Exception as exc:  # noqa: BLE001 - a failed case is recorded, the sweep goes on
        row = {"case": case.id, **case.values, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=3), "wall_time_s": time.perf_counter() - start}
    (out / "case.json").parent.mkdir(parents=True, exist_ok=True)
    (out / "case.json").write_text(json.dumps(row, indent=1, default=float) + "\n", encoding="utf-8")
    return row


def anchor_overrides(spec_path: str, extra: list[str]) -> tuple[list[str], dict | None]:
    """Solve the anchors once: fixed-scale overrides for every case, and the anchor table."""
    from motionspec.nlp.anchors import solve_anchors
    from motionspec.pipeline import solve_phase
    from motionspec.spec.loader import load_spec

    task = load_spec(spec_path, extra)
    overrides, table = [], None
    for name in task.phases:
        objective = task.objective_of(name)
        if objective.normalization() != "anchor":
            continue
        anchors = solve_anchors(task, name, solve_phase)
        scales = anchors.scales()
        prefix = f"phases.{name}.objective" if "objective" in task.phases[name].model_fields_set else "objective"
        overrides.append(f"{prefix}.weighted_sum.normalize={json.dumps(scales)}")
        table = {name: anchors.as_dict()}
    return overrides, table


def run_sweep(spec_path: str, cases: list[Case], out: Path, workers: int, extra: list[str] = (),
              measured: list[str] = (), report: Callable[[dict, int, int], None] | None = None) -> list[dict]:
    """Run (or resume) every case; return the rows in case order."""
    out.mkdir(parents=True, exist_ok=True)
    fixed, anchors = anchor_overrides(spec_path, list(extra))
    if anchors:
        (out / "anchors.json").write_text(json.dumps(anchors, indent=1) + "\n", encoding="utf-8")
    rows: dict[str, dict] = {}
    todo = []
    for case in cases:
        done = out / "cases" / case.id / "case.json"
        if done.exists() and json.loads(done.read_text()).get("status") not in (None, "failed"):
            rows[case.id] = json.loads(done.read_text())
        else:
            todo.append(case)
    total = len(cases)
    for row in rows.values():
        if report:
            report(row, len(rows), total)
    args = [(spec_path, c, str(out / "cases" / c.id), list(extra) + fixed, list(measured)) for c in todo]
    if workers <= 1:
        for a in args:
            row = run_case(*a)
            rows[row["case"]] = row
            if report:
                report(row, len(rows), total)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = [pool.submit(run_case, *a) for a in args]
            for future in as_completed(futures):
                row = future.result()
                rows[row["case"]] = row
                if report:
                    report(row, len(rows), total)
    ordered = [rows[c.id] for c in cases]
    if anchors:
        for row in ordered:  # normalized values (eq. 6) from the shared anchors
            for table in anchors.values():
                for term, low in table["min"].items():
                    span = table["max"][term] - low
                    if term in row and span:
                        row[f"{term}.normalized"] = (row[term] - low) / span
    write_table(out / "sweep.csv", ordered)
    return ordered


def write_table(path: Path, rows: list[dict]) -> None:
    """sweep.csv: one row per case, the union of every case's keys as columns (tracebacks stay in case.json)."""
    columns = list(dict.fromkeys(k for r in rows for k in r if k != "traceback"))
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, columns, restval="", extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        writer.writerows({k: f"{v:.10g}" if isinstance(v, float) else v for k, v in r.items()} for r in rows)
