"""One solve of a study (``Job``) and ``run_case``, which solves it through the public API and returns its row.

``run_case`` is what every executor runs, in whatever process: it reads the spec with the job's
overrides, solves it with ``motionspec.api.solve_loaded`` (from ``warm_start``, a finished case's
folder, when the job names one), and writes ``case.json`` last, so a case folder with a finished
``case.json`` is a complete case and anything else is an unfinished one.  It never raises: a failed
solve, a bad spec or a broken measured file is a row with ``status: failed`` and the error.
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

CASE_FILE = "case.json"


@dataclass(frozen=True)
class Job:
    """One solve: ``key`` (the case folder's name), ``label`` (``case003``, ``anchor.effort``), the swept
    ``values``, every ``--set`` override, where to write, and optionally a warm start."""

    key: str
    label: str
    values: dict
    overrides: list[str]
    spec_path: str
    directory: str
    measured: list[str] = field(default_factory=list)
    allow_paths: list[str] = field(default_factory=list)
    warm_start: str | None = None   # a finished case's folder: its solution is the initial guess
    warm_from: str | None = None    # that case's label, recorded in the row
    kind: str = "case"              # "case", "anchor" or "resolve" (the front check's second solve)
    multistart: int = 1             # starts: the first from the usual guess, the others from perturbed ones
    store_derivatives: bool = True  # False: read the derivative cache only (no other solve shares the structure)


MULTISTART_SCALE = 0.1  # a later start moves the angles, duration, load mass by up to 10 % of their ranges (pipeline.perturbed_guess)


def run_case(job: Job) -> dict:
    """Solve ``job`` and write its results and ``case.json``; the row (never raises an ``Exception``)."""
    start = time.perf_counter()
    out = Path(job.directory)
    try:
        from motionspec.api.run import read_task, solve_loaded

        task, source = read_task(job.spec_path, job.overrides, job.allow_paths)
        result = solve_loaded(task, out, source=source, overwrite=True, progress=False,
                              warm_start=job.warm_start, started=start,
                              cache=True if job.store_derivatives else "read")
        summary, starts, kept = result.summary, [_objective(result)], 0
        for i in range(1, job.multistart):
            better = _other_start(task, source, out, i, starts)
            if better is not None:
                summary, kept = better, i
        row = {**_identity(job), **result_row(summary, task)}
        if job.multistart > 1:
            row.update(multistart=job.multistart, start=kept,
                       start_objectives=";".join("" if v is None else f"{v:.10g}" for v in starts))
        if job.measured:
            row["rmse_deg"] = rmse_against(out, job.measured)
    except Exception as exc:  # noqa: BLE001 - a failed case is recorded, the study goes on
        row = {**_identity(job), "status": "failed", "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=3)}
    row["wall_time_s"] = time.perf_counter() - start
    write_row(out, row)
    return row


def _objective(result) -> float | None:
    """A start's objective if it converged (a start that did not is never the one kept)."""
    if not result.converged:
        return None
    return sum(p.objective for p in result.summary.phases if p.objective is not None)


def _other_start(task, source, out: Path, i: int, starts: list):
    """Solve start ``i`` (perturbed guess) beside ``out``; if it is better than the best so far (beyond
    round-off), it becomes ``out`` and its summary is returned, else None.  Appends its objective to ``starts``."""
    import os
    import shutil

    from motionspec.api.run import solve_loaded

    trial_dir = out.with_name(f"{out.name}.start{i}")
    trial = solve_loaded(task, trial_dir, source=source, overwrite=True, progress=False, perturb=(i, MULTISTART_SCALE))
    value = _objective(trial)
    best = min((v for v in starts if v is not None), default=None)
    starts.append(value)
    summary = None
    if value is not None and (best is None or value < best - 1e-9 * max(1.0, abs(best))):
        summary = trial.summary
        retired = out.with_name(f"{out.name}.replaced")
        shutil.rmtree(retired, ignore_errors=True)
        os.replace(out, retired)
        os.replace(trial_dir, out)
        shutil.rmtree(retired, ignore_errors=True)
    else:
        shutil.rmtree(trial_dir, ignore_errors=True)
    return summary


def _identity(job: Job) -> dict:
    row = {"case": job.label, "key": job.key, **job.values}
    if job.kind != "case":
        row["kind"] = job.kind
    if job.warm_from:
        row["warm_start"] = job.warm_from
    return row


def result_row(summary, task) -> dict:
    """The figures of one solved case: status, objective, iterations, every cost term (value and normalized),
    the weights of a weighted sum, every plausibility check (value, status, numeric details) and the
    headline figures (``peak_lumbar_moment_n_m``; with the ergonomic indices the NIOSH lifting index,
    lumbar compression and shear, the peak percent of strength: ``FIGURES``; the phase's duration, the
    optimal one where it is free; the load mass and weight, the maximum acceptable where it is free); a
    term or check is prefixed by its phase with several."""
    many = len(summary.phases) > 1
    row = {"status": summary.status.value,
           "objective": sum(p.objective for p in summary.phases if p.objective is not None),
           "iterations": sum(p.iterations for p in summary.phases),
           "solve_s": sum(p.wall_time_s.solve or 0.0 for p in summary.phases),
           "derivative_cache": ",".join(sorted({p.derivative_cache for p in summary.phases}))}
    lumbar = []
    for phase in summary.phases:
        prefix = f"{phase.name}." if many else ""
        objective = task.objective_of(phase.name)
        if objective.weighted_sum is not None:
            for term, weight in objective.weighted_sum.terms.items():
                row[f"weight.{prefix}{term}"] = float(weight)
        for term, cost in phase.costs.items():
            row[f"{prefix}{term}"] = cost.get("value")
            if "normalized" in cost:
                row[f"{prefix}{term}.normalized"] = cost["normalized"]
        row[f"{prefix}max_constraint_violation"] = phase.max_constraint_violation
        for check in phase.checks:
            name = f"check.{prefix}{check.name}"
            row[name] = check.value
            row[f"{name}.status"] = check.status
            for extra, value in (check.model_extra or {}).items():
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    row[f"{name}.{extra}"] = value
            if check.name == "lumbar_moment" and isinstance((check.model_extra or {}).get("peak_n_m"), (int, float)):
                lumbar.append(check.model_extra["peak_n_m"])
        row.update(_phase_figures(phase.model_dump(mode="json"), prefix))
    row["checks_warned"] = sum(c.status != "ok" for p in summary.phases for c in p.checks)
    if lumbar:
        row["peak_lumbar_moment_n_m"] = max(lumbar)
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


# Headline figures of a phase's ``summary.json`` entry (results.ergonomics), as (column, path in the entry).
FIGURES = [("duration_s", ("duration_s",)), ("load_mass_kg", ("load_mass_kg",)),
           ("load_weight_n", ("load_weight_N",)), ("load_mass_free", ("load_mass_free",)),
           ("niosh_lifting_index", ("ergonomics", "niosh", "lifting_index")),
           ("niosh_rwl_kg", ("ergonomics", "niosh", "rwl_kg")),
           ("niosh_governing", ("ergonomics", "niosh", "governing")),
           ("lumbar_compression_n", ("ergonomics", "lumbar", "peak_compression_n")),
           ("lumbar_shear_n", ("ergonomics", "lumbar", "peak_shear_n")),
           ("lumbar_time_above_action_limit_s", ("ergonomics", "lumbar", "time_above_action_limit_s")),
           ("lumbar_verdict", ("ergonomics", "lumbar", "verdict"))]


def _phase_figures(entry: dict, prefix: str) -> dict:
    """The ``FIGURES`` a phase's summary entry holds (absent ones left out), and the joint nearest its strength."""
    row = {}
    for column, path in FIGURES:
        value = entry
        for part in path:
            value = value.get(part) if isinstance(value, dict) else None
        if isinstance(value, (int, float, str)):
            row[f"{prefix}{column}"] = value
    joints = ((entry.get("ergonomics") or {}).get("strength") or {}).get("joints") or {}
    percents = {j: v.get("peak_percent") for j, v in joints.items()
                if isinstance(v, dict) and isinstance(v.get("peak_percent"), (int, float))}
    if percents:
        joint = max(percents, key=percents.get)
        row[f"{prefix}strength_peak_percent"] = percents[joint]
        row[f"{prefix}strength_peak_joint"] = joint
    return row


def write_row(directory: Path, row: dict) -> None:
    """``case.json``: strict JSON, atomically (``results.io``); creates the folder."""
    from motionspec.results.io import write_json

    directory.mkdir(parents=True, exist_ok=True)
    write_json(directory / CASE_FILE, row, indent=1)


class MeasuredFileError(ValueError):
    """A measured motion could not be compared; the message names the file, never quotes more than a line of it."""


def rmse_against(out: Path, measured: list[str]) -> float:
    """Mean overall RMSE (deg) of a case's prediction against the measured files (each read safely)."""
    import numpy as np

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
