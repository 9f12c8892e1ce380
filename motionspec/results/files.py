"""Write a solved task to a directory.

OUT/summary.json                     status, timings, sizes, objective and cost terms per phase
OUT/spec.resolved.yaml               the spec exactly as solved (overrides applied, SI units)
OUT/trajectory.csv                   the stitched motion on one time line, with a phase column (several phases)
OUT/phases/<phase>/trajectory.csv    time, q/qd/qdd/tau per DOF, GRF, ZMP, COM, load, contact points
OUT/phases/<phase>/constraints.csv   every constraint row at the solution: value, bounds, violation
OUT/phases/<phase>/solution.json     the design vector by name (reusable as an initial guess)
OUT/phases/<phase>/iterations.csv    solver history: iteration, objective, primal infeasibility
"""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

import numpy as np

from motionspec.errors import MotionspecError
from motionspec.pipeline import PhaseOutcome, max_violation, overall_status
from motionspec.results.trajectory import trajectory_table, write_csv


class OutputExists(MotionspecError, FileExistsError):
    """The output directory already holds results."""


def prepare_output(out: Path, overwrite: bool) -> Path:
    """Create ``out``; refuse a non-empty existing directory unless ``overwrite``."""
    if out.exists() and not out.is_dir():
        raise OutputExists(f"{out} exists and is not a directory; choose another -o")
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise OutputExists(f"{out} already holds results; pass --overwrite to replace them or choose another -o")
    out.mkdir(parents=True, exist_ok=True)
    return out


def default_output(name: str, base: Path = Path("motionspec-results")) -> Path:
    """``motionspec-results/<name>``, or the first ``<name>-2``, ``-3``, ... that does not exist yet."""
    candidate = base / name
    i = 2
    while candidate.exists():
        candidate = base / f"{name}-{i}"
        i += 1
    return candidate


def phase_summary(outcome: PhaseOutcome, reference: dict[str, Any]) -> dict[str, Any]:
    r = outcome.result
    summary: dict[str, Any] = {
        "name": outcome.name,
        "status": r.status.value,
        "solver": r.solver,
        "solver_message": r.message,
        "iterations": r.iterations,
        "wall_time_s": {
            "build": outcome.timings.get("build_s", 0.0),
            "derivative_setup": outcome.timings.get("derivative_setup_s", 0.0),
            "solve": outcome.timings.get("solve_s", 0.0),
            "total": outcome.timings.get("total_s", 0.0),
        },
        "derivative_cache": outcome.cache,
        "structure_classes": outcome.n_classes,
        "n_variables": outcome.problem.n_free,
        "n_prescribed": outcome.problem.n_x - outcome.problem.n_free,
        "n_constraints": len(outcome.rows.labels),
        "control_points_per_dof": outcome.problem.n_params,
        "nodes": len(outcome.problem.s_nodes),
        "duration_s": outcome.problem.split(r.x)[1],
        "objective": r.objective,
        "costs": outcome.costs,
        "max_constraint_violation": max_violation(outcome.rows),
        "worst_violations": outcome.rows.worst(5, threshold=1e-6 if r.status.converged else 0.0),
    }
    if reference:
        summary["reference"] = reference
    if "anchors" in outcome.extra:
        summary["anchors"] = outcome.extra["anchors"]
    return summary


def write_results(out: Path, task, outcomes: list[PhaseOutcome], total_time: float, spec_path: str | None,
                  stitched=None) -> None:
    from motionspec import __version__

    summary = {
        "motionspec_version": __version__,
        "spec": spec_path,
        "task": task.name,
        "status": overall_status(outcomes).value,
        "total_wall_time_s": total_time,
        "python": platform.python_version(),
        "strategy": task.solve.strategy,
        "phases": [phase_summary(o, dict(task.phases[o.name].reference)) for o in outcomes],
    }
    if stitched is not None:
        from motionspec.graph.stitch import write_stitched

        summary["timeline"] = [{"slot": label, "start_s": t} for label, t in stitched.boundaries]
        summary["duration_s"] = float(stitched.columns["time"][-1])
        summary["seams"] = stitched.seams
        write_stitched(out / "trajectory.csv", stitched)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=_json_default) + "\n", encoding="utf-8")
    write_resolved_spec(out / "spec.resolved.yaml", task)
    for outcome in outcomes:
        write_phase(out / "phases" / outcome.name, outcome)


def write_phase(directory: Path, outcome: PhaseOutcome) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    problem, x = outcome.problem, outcome.result.x
    write_csv(directory / "trajectory.csv", trajectory_table(problem, x))
    rows = outcome.rows
    lines = ["term,row,value,lower,upper,violation"]
    for t, label, v, lo, hi, viol in zip(rows.terms, rows.labels, rows.values, rows.lower, rows.upper,
                                         rows.violations()):
        lines.append(f"{t},{label},{v:.17g},{lo:.17g},{hi:.17g},{viol:.3e}")
    (directory / "constraints.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    solution = {"names": problem.variable_names(), "x": [float(v) for v in x],
                "dof_names": problem.skeleton.dof_names, "control_points_per_dof": problem.n_params}
    (directory / "solution.json").write_text(json.dumps(solution, indent=1) + "\n", encoding="utf-8")
    history = ["iteration,objective,infeasibility"] + [f"{i},{f:.17g},{v:.3e}" for i, f, v in outcome.result.history]
    (directory / "iterations.csv").write_text("\n".join(history) + "\n", encoding="utf-8")


def write_resolved_spec(path: Path, task) -> None:
    from ruamel.yaml import YAML

    data = json.loads(task.model_dump_json(by_alias=True))
    yaml = YAML()
    yaml.default_flow_style = None
    with path.open("w", encoding="utf-8") as fh:
        fh.write("# The spec as solved: overrides applied, every quantity in SI units (rad, m, kg, s, N).\n")
        yaml.dump(data, fh)


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot serialize {type(value).__name__}")
