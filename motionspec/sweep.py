"""Sweeps: one spec, many cases (e.g. the weights 0:0.1:1 of a weighted sum), run in parallel processes.

A case is a set of ``--set`` overrides.  ``--set KEY=start:step:stop`` sweeps a
value; ``--couple NAME=EXPR`` sets a sibling key from the swept ones
(``load_jerk=1-effort``: the key next to the swept ``...terms.effort``).  Every
case is solved in a worker process and written to ``OUT/cases/<id>/``; a failed
case is recorded and the others continue; a re-run skips finished cases
(resume).  Each case has its own process: a worker that is killed (or runs
out of memory) fails its case only.  Ctrl-C or SIGTERM stops the sweep: the
workers are sent SIGTERM (their solves stop within about a second), the
finished cases are kept and tabulated, and a re-run resumes the others.
With anchor normalization the anchors are solved once for all cases and
passed as fixed scales.  ``OUT/sweep.csv`` tabulates every case.

The number of cases is bounded (``max_cases``, the CLI's ``--max-cases``,
default 10 000) and counted from the ranges before any case is built, so a
step typo that would mean 10^7 cases is refused at once.  Files are written
atomically (a temporary sibling, then a rename) as strict JSON / CSV: a NaN
or infinite value is written as null / an empty cell.
"""

from __future__ import annotations

import ast
import itertools
import json
import math
import operator
import os
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import motionspec.compile  # noqa: F401 - before a spec's units import scipy (see motionspec.compile.pyomo_setup)
from motionspec.errors import Interrupted, SpecError
from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.ranges import range_count


@dataclass
class Case:
    id: str
    values: dict[str, float]  # swept and coupled keys -> value
    overrides: list[str]


DEFAULT_MAX_CASES = 10_000


def parse_range(text: str, max_count: int | None = None) -> list[float]:
    """'0:0.1:1' -> [0, 0.1, ..., 1] (inclusive); 'a,b,c' -> the list; a number -> [it].

    With ``max_count`` a range of more values is refused before it is built.
    """
    if ":" in text:
        n = range_count(text)
        if max_count is not None and n > max_count:
            raise ValueError(f"{text!r} stands for {n} values, more than the {max_count} cases allowed")
        start, step, _ = (float(v) for v in text.split(":"))
        return [round(start + i * step, 12) for i in range(n)]
    values = [float(v) for v in text.split(",")]
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"{text!r}: swept values must be finite numbers")
    return values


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
    if len(expr) > 1000:
        raise ValueError("the expression is longer than 1000 characters")
    try:
        value = float(walk(ast.parse(expr, mode="eval")))
    except ZeroDivisionError:
        raise ValueError(f"{expr!r} divides by zero for {names}") from None
    except (OverflowError, RecursionError, MemoryError):
        raise ValueError(f"{expr!r} is too large or too deeply nested to evaluate") from None
    if not math.isfinite(value):
        raise ValueError(f"{expr!r} is not a finite number for {names}")
    return value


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


def build_cases(sets: list[str], couples: list[str], max_cases: int = DEFAULT_MAX_CASES) -> list[Case]:
    """The cartesian product of the swept values, with the coupled keys computed for each.

    The number of cases is the product of the value counts, computed first:
    more than ``max_cases`` is a ``SpecError`` before anything is built.
    """
    swept: dict[str, str] = {}
    fixed: list[str] = []
    problems = []
    counts: dict[str, int] = {}
    for text in sets:
        key, _, value = text.partition("=")
        if not _ or not key:
            problems.append(Diagnostic(f"--set {text}", None, None, (), "expected KEY=VALUE or KEY=start:step:stop"))
            continue
        if _is_swept(value):
            try:
                counts[key.strip()] = range_count(value) if ":" in value else len(parse_range(value))
                swept[key.strip()] = value
            except ValueError as exc:
                problems.append(Diagnostic(f"--set {text}", None, None, (), str(exc), "write start:step:stop"))
        else:
            fixed.append(text)
    if problems:
        raise SpecError(problems)
    total = math.prod(counts.values())
    if total > max_cases:
        sizes = " x ".join(f"{counts[k]} ({k})" for k in counts)
        raise SpecError([Diagnostic("--set", None, None, (), f"the sweep has {total} cases ({sizes}), more than "
                                    f"the limit of {max_cases}",
                                    "check the steps of the ranges (a typo such as 0:0.0000001:1?); if you do mean "
                                    "that many, raise the limit with --max-cases N")])
    values_of = {key: parse_range(value, max_cases) for key, value in swept.items()}
    return _combine(values_of, fixed, couples)


def _combine(swept: dict[str, list[float]], fixed: list[str], couples: list[str]) -> list[Case]:
    """One case per combination of the swept values, the coupled keys evaluated for each."""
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


def run_case(spec_path: str, case: Case, directory: str, extra: list[str], measured: list[str],
             allow_paths: list[str] = ()) -> dict:
    """Worker: solve one case and write its results; never raises (failures are a result)."""
    start = time.perf_counter()
    out = Path(directory)
    try:
        from motionspec.pipeline import overall_status, solve_task
        from motionspec.results.files import prepare_output, write_results
        from motionspec.spec.loader import load_spec

        task = load_spec(spec_path, case.overrides + extra, allow_paths=allow_paths)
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
            row["rmse_deg"] = _rmse_against(out, measured)
    except Exception as exc:  # noqa: BLE001 - a failed case is recorded, the sweep goes on
        row = {"case": case.id, **case.values, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=3), "wall_time_s": time.perf_counter() - start}
    write_json(out / "case.json", row)
    return row


class MeasuredFileError(ValueError):
    """A measured motion could not be compared; the message names the file, never quotes more than a line of it."""


def _rmse_against(out: Path, measured: list[str]) -> float:
    """Mean overall RMSE (deg) of a case's prediction against the measured files (each read safely)."""
    from motionspec.analysis.compare import compare, load_prediction
    from motionspec.results.io import read_csv

    predicted = load_prediction(out)
    errors = []
    for m in measured:
        try:
            check_measured_file(m)
            errors.append(compare(predicted, read_csv(m), m).overall_rmse_deg)
        except (OSError, ValueError) as exc:
            raise MeasuredFileError(short_message(str(exc))) from None
    return float(np.mean(errors))


def check_measured_file(path: str) -> None:
    """A measured file must be a regular file of bounded size and UTF-8 (``motionspec.units.read_data_file``)."""
    from motionspec.units import read_data_file

    read_data_file(path)


def short_message(text: str, limit: int = 300) -> str:
    """One line of at most ``limit`` characters, control characters escaped: safe to put in a table or JSON."""
    line = text.encode("unicode_escape", "backslashreplace").decode("ascii") if not text.isprintable() else text
    return line if len(line) <= limit else line[:limit] + "..."


def anchor_overrides(spec_path: str, extra: list[str], allow_paths: list[str] = ()) -> tuple[list[str], dict | None]:
    """Solve the anchors once: fixed-scale overrides for every case, and the anchor table."""
    from motionspec.nlp.anchors import solve_anchors
    from motionspec.pipeline import solve_phase
    from motionspec.spec.loader import load_spec

    task = load_spec(spec_path, extra, allow_paths=allow_paths)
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
              measured: list[str] = (), report: Callable[[dict, int, int], None] | None = None,
              allow_paths: list[str] = ()) -> list[dict]:
    """Run (or resume) every case; return the rows in case order.

    ``measured`` files are checked (regular, bounded, readable) before any case runs.
    """
    problems = []
    for m in measured:
        try:
            check_measured_file(m)
        except (OSError, ValueError) as exc:
            problems.append(Diagnostic(str(m), None, None, (), f"cannot use this measured file: "
                                       f"{short_message(getattr(exc, 'strerror', None) or str(exc))}",
                                       "name a CSV of measured joint angles (time and angle columns)"))
    if problems:
        raise SpecError(problems)
    out.mkdir(parents=True, exist_ok=True)
    fixed, anchors = anchor_overrides(spec_path, list(extra), list(allow_paths))
    if anchors:
        write_json(out / "anchors.json", anchors)
    rows: dict[str, dict] = {}
    todo = []
    for case in cases:
        previous = _finished(out / "cases" / case.id / "case.json")
        if previous is not None:
            rows[case.id] = previous
        else:
            todo.append(case)
    total = len(cases)
    for row in rows.values():
        if report:
            report(row, len(rows), total)
    args = [(spec_path, c, str(out / "cases" / c.id), list(extra) + fixed, list(measured), list(allow_paths))
            for c in todo]
    workers = min(workers, len(args), 4 * (os.cpu_count() or 1))  # never more processes than cases

    def finished(row: dict) -> None:
        rows[row["case"]] = row
        if report:
            report(row, len(rows), total)

    try:
        if workers <= 1:
            for a in args:
                finished(run_case(*a))
        else:
            run_in_workers(args, workers, finished)
    except Interrupted:  # SIGINT/SIGTERM: the table of the finished cases; a re-run resumes the others
        write_table(out / "sweep.csv", [rows[c.id] for c in cases if c.id in rows])
        raise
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


GRACE_S = 5.0  # how long stopped workers get to finish their solver iteration before they are killed


def run_in_workers(args: list[tuple], workers: int, finished: Callable[[dict], None]) -> None:
    """Run ``run_case(*a)`` for each ``a`` in its own process, at most ``workers`` at once; ``finished(row)`` each.

    A case's row is what its worker wrote to ``case.json``.  A worker that dies without one (killed,
    out of memory) makes its case a failed row, and the sweep goes on.  On SIGINT/SIGTERM in this
    process (``Interrupted``) or any other exception, every running worker is sent SIGTERM (its solve
    stops within about a second), killed after ``GRACE_S``, and the exception is re-raised.  Workers
    ignore SIGINT (Ctrl-C reaches the whole process group; this process decides) and, on Linux, get
    SIGTERM if this process dies, even by SIGKILL.
    """
    import multiprocessing
    from multiprocessing.connection import wait

    _preload()  # imported once here, not in every forked worker
    context = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else None)
    pending = list(args)
    running: dict = {}  # sentinel -> (process, args, start time)
    try:
        while pending or running:
            while pending and len(running) < workers:
                a = pending.pop(0)
                (Path(a[2]) / "case.json").unlink(missing_ok=True)  # a stale row must not stand for this run
                process = context.Process(target=_worker, args=(os.getpid(), *a), name=f"motionspec-{a[1].id}",
                                          daemon=True)
                process.start()
                running[process.sentinel] = (process, a, time.perf_counter())
            for sentinel in wait(list(running)):
                process, a, started = running.pop(sentinel)
                process.join()
                finished(_worker_row(process.exitcode, a, time.perf_counter() - started))
    except BaseException:
        stop_workers([process for process, _, _ in running.values()])
        raise


def _preload() -> None:
    import motionspec.compile.pyomo_model  # noqa: F401 - Pyomo
    import motionspec.nlp.build  # noqa: F401 - CasADi
    import motionspec.pipeline  # noqa: F401
    import motionspec.results.files  # noqa: F401


def _worker(parent: int, *args) -> None:
    """A worker process: one case; Ctrl-C is the parent's to handle; SIGTERM stops it (exit 143)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(parent)
    try:
        run_case(*args)
    except Interrupted as exc:
        os._exit(exc.exit_code)


def _die_with_parent(parent: int) -> None:
    """Linux: SIGTERM this process when its parent dies (prctl PR_SET_PDEATHSIG); elsewhere nothing."""
    import signal
    import sys

    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(143)


def _worker_row(exitcode: int | None, args: tuple, elapsed: float) -> dict:
    """The row a finished worker wrote, or a failed row naming how its process ended (written to case.json)."""
    import signal

    _, case, directory, *_ = args
    path = Path(directory) / "case.json"
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(row, dict) and row.get("case") == case.id:
            return row
    except (OSError, UnicodeDecodeError, ValueError):
        pass
    if exitcode is not None and exitcode < 0:
        try:
            how = f"was killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"was killed by signal {-exitcode}"
    else:
        how = f"exited with code {exitcode} without a result"
    row = {"case": case.id, **case.values, "status": "failed", "error": f"the worker process {how}",
           "wall_time_s": elapsed}
    write_json(path, row)
    return row


def stop_workers(processes: list, grace_s: float = GRACE_S) -> None:
    """SIGTERM each live worker, wait up to ``grace_s`` for all, SIGKILL the rest."""
    for process in processes:
        if process.is_alive():
            process.terminate()
    deadline = time.monotonic() + grace_s
    for process in processes:
        process.join(max(0.0, deadline - time.monotonic()))
        if process.is_alive():
            process.kill()
            process.join()


def _finished(path: Path) -> dict | None:
    """The row of a case solved by an earlier run, or None: not run, failed, or an unreadable case.json (re-run)."""
    try:
        row = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):  # missing, or truncated by a killed run
        return None
    if not isinstance(row, dict) or row.get("case") is None or row.get("status") in (None, "failed"):
        return None
    return row


def write_json(path: Path, value) -> None:
    """Strict JSON (NaN and infinities as null), written atomically (``results.io``); creates the folder."""
    from motionspec.results.io import write_json as write

    path.parent.mkdir(parents=True, exist_ok=True)
    write(path, value, indent=1)


def _cell(value):
    """A CSV cell: floats with 10 significant digits, NaN and infinities empty."""
    if isinstance(value, float):
        return f"{value:.10g}" if math.isfinite(value) else ""
    return value


def write_table(path: Path, rows: list[dict]) -> None:
    """sweep.csv: one row per case, the union of every case's keys as columns (tracebacks stay in case.json)."""
    from motionspec.results.io import write_csv

    columns = list(dict.fromkeys(k for r in rows for k in r if k != "traceback"))
    path.parent.mkdir(parents=True, exist_ok=True)
    write_csv(path, columns, ([_cell(r.get(c)) for c in columns] for r in rows))
