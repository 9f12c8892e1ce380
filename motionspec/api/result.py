"""``Result``: a results directory (``motionspec solve``'s files) read as Python objects.

A ``Result`` is a view of one directory: ``load_result`` checks it against its manifest once, then each
table is read the first time it is asked for and kept.  ``motionspec.solve`` writes the directory first
and returns ``load_result`` of it, so what the API returns is what the files hold, to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from motionspec.api.summary import Check, PhaseSummary, Summary
from motionspec.api.tables import frame, in_degrees
from motionspec.errors import MotionspecError
from motionspec.nlp.status import Status


class NoTrajectory(MotionspecError, LookupError):
    """Several phases were solved without a timeline: there is no one motion to return."""


@dataclass(frozen=True)
class Plausibility:
    """The plausibility report of a solve (docs/plausibility.md): each phase's checks, the stitched motion's
    (seams), and every warning as one line."""

    warnings: list[str]
    phases: dict[str, list[Check]]
    motion: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """No check warns."""
        return not self.warnings

    def to_frame(self):
        """Every check as a row: scope (a phase name or 'motion'), name, status, value, threshold, unit, explanation."""
        import pandas as pd

        scoped = [(name, c) for name, checks in self.phases.items() for c in checks] + [
            ("motion", c) for c in self.motion]
        return pd.DataFrame([{"scope": scope, "name": c.name, "status": c.status, "value": c.value,
                              "threshold": c.threshold, "unit": c.unit, "explanation": c.explanation}
                             for scope, c in scoped],
                            columns=["scope", "name", "status", "value", "threshold", "unit", "explanation"])


class RevoluteDofs:
    """The revolute DOFs of the directory's skeleton, found once (rebuilding it takes a few milliseconds)."""

    def __init__(self, directory: Path):
        self._directory = directory
        self._names: set[str] | None = None

    def __call__(self) -> set[str]:
        if self._names is None:
            from motionspec.analysis.compare import resolved_skeleton
            from motionspec.skeleton.model import JointKind

            skeleton = resolved_skeleton(self._directory)
            self._names = {j.name for j in skeleton.joints if j.kind is JointKind.REVOLUTE}
        return self._names


class PhaseResult:
    """One solved phase's files (``OUT/phases/<name>/``): trajectory, constraint rows, solver history, solution."""

    def __init__(self, directory: Path, summary: PhaseSummary, revolute: RevoluteDofs):
        self.directory = Path(directory)
        self.summary = summary
        self._revolute = revolute

    @property
    def name(self) -> str:
        return self.summary.name

    @property
    def status(self) -> Status:
        return self.summary.status

    @property
    def objective(self) -> float | None:
        return self.summary.objective

    @property
    def checks(self) -> list[Check]:
        return self.summary.checks

    @cached_property
    def trajectory(self):
        """``trajectory.csv`` indexed by time (s): q/qd/qdd/tau per DOF, ground reaction, ZMP, COM, load, points (SI)."""
        return frame(self.directory / "trajectory.csv", index="time")

    def trajectory_deg(self):
        """:attr:`trajectory` with angles in degrees (q, qd, qdd of revolute DOFs, derived angles)."""
        return in_degrees(self.trajectory, self._revolute())

    @cached_property
    def constraints(self):
        """Every constraint row at the solution: term, row, value, lower, upper, violation."""
        return frame(self.directory / "constraints.csv")

    @cached_property
    def iterations(self):
        """The solver's history indexed by iteration: objective, primal infeasibility."""
        table = frame(self.directory / "iterations.csv", index="iteration")
        table.index = table.index.astype(int)
        return table

    @cached_property
    def solution(self):
        """The design vector as a Series indexed by variable name (``solution.json``)."""
        import pandas as pd

        from motionspec.results.io import read_json

        data = read_json(self.directory / "solution.json")
        return pd.Series(data["x"], index=data["names"], dtype=float, name=self.name)

    def __repr__(self) -> str:
        return f"PhaseResult({self.name!r}, status={self.status.value!r}, objective={self.objective!r})"


class Result:
    """A solved task.  ``status`` and ``summary`` come from ``summary.json``; ``phases[name]`` gives each phase's
    tables; ``trajectory`` is the whole motion (stitched over the timeline, or the single phase's); ``plot``
    draws the figures ``motionspec plot`` draws.  Angles are in radians, like every number in the files,
    except where a method says degrees."""

    def __init__(self, directory: Path, summary: dict[str, Any], keep: Any = None):
        self.directory = Path(directory)
        self._raw = summary
        self._keep = keep  # a temporary directory holding the files lives as long as the result
        self._revolute = RevoluteDofs(self.directory)

    @cached_property
    def summary(self) -> Summary:
        return Summary.model_validate(self._raw)

    @property
    def status(self) -> Status:
        """The task's status: the worst of its phases' (``optimal`` when every phase is)."""
        return self.summary.status

    @property
    def converged(self) -> bool:
        """Every phase converged (optimal or acceptable): the command line exits 0, else 3."""
        return all(p.converged for p in self.summary.phases)

    @cached_property
    def phases(self) -> dict[str, PhaseResult]:
        """Each solved phase by name, in solve order."""
        return {p.name: PhaseResult(self.directory / "phases" / p.name, p, self._revolute)
                for p in self.summary.phases}

    @cached_property
    def trajectory(self):
        """The motion indexed by time (s), SI units: the stitched ``trajectory.csv`` (with its ``phase`` and
        ``percent`` columns) when there is one, else the only phase's table."""
        stitched = self.directory / "trajectory.csv"
        if stitched.exists():
            return frame(stitched, index="time")
        if len(self.phases) == 1:
            return next(iter(self.phases.values())).trajectory
        raise NoTrajectory(f"{self.directory} holds {len(self.phases)} phases and no stitched trajectory (the spec "
                           "has no 'graph: timeline:', or only some phases were solved); use "
                           f"result.phases[name].trajectory for one of {', '.join(self.phases)}")

    def trajectory_deg(self):
        """:attr:`trajectory` with angles in degrees (q, qd, qdd of revolute DOFs, derived angles)."""
        return in_degrees(self.trajectory, self._revolute())

    @cached_property
    def constraints(self):
        """Every phase's constraint rows at the solution, a ``phase`` column first."""
        import pandas as pd

        tables = [p.constraints.assign(phase=name) for name, p in self.phases.items()]
        table = pd.concat(tables, ignore_index=True)
        return table[["phase", *[c for c in table.columns if c != "phase"]]]

    @cached_property
    def checks(self) -> Plausibility:
        """The plausibility report: warnings, each phase's checks, the stitched motion's."""
        s = self.summary
        return Plausibility(list(s.checks.warnings), {p.name: list(p.checks) for p in s.phases}, list(s.checks.motion))

    @cached_property
    def ergonomics(self):
        """The ergonomic indices (``api.ergonomics.Ergonomics``): NIOSH lifting index, lumbar compression and
        shear, percent of strength; per phase, for the task and over time (docs/ergonomics.md)."""
        from motionspec.api.ergonomics import Ergonomics

        return Ergonomics(self.directory, self.summary)

    def plot(self, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
        """Write the figures of ``motionspec plot`` (angles, torques, snapshots, ground reaction) into
        ``directory/plots/`` and return their paths."""
        from motionspec.results.plots import plot_results

        return plot_results(self.directory, tuple(formats))

    def export(self, format: str, path: str | Path | None = None, *, phase: str | None = None) -> Path:
        """Write the motion for another tool and return the file's path (docs/exports.md).

        ``format``: ``mot`` (joint angles, degrees, OpenSim names), ``sto`` (ground reactions and centres of
        pressure, OpenSim's ExternalLoads layout, and beside it ``<name>_external_loads.xml``, the OpenSim
        ExternalLoads file that applies them), ``osim`` (the scaled model and its load), ``glb`` (an
        animated 3D scene), ``mjcf`` (the MuJoCo model with the motion as keyframes) or ``csv`` (the
        trajectory table).  ``path``: the file to write, by default ``directory/exports/<task>.<ext>``.
        ``phase``: export that phase's motion instead of the whole one (needed when several phases were
        solved without a timeline).  Raises ``ExportError`` with what to do when it cannot.
        """
        from motionspec.results.export import export

        return export(self.directory, format, path, phase=phase)

    def compare(self, measured, *, radians: bool = False) -> list:
        """RMSE (degrees) and Pearson r of this motion against measured joint angles, per angle and overall:
        one ``analysis.compare.Comparison`` per file (``measured``: a path or several), as ``motionspec
        compare`` computes them.  A measured table has ``time`` (s) and columns named like the DOFs or derived
        angles, in degrees unless ``radians``; a ``trajectory.csv`` motionspec wrote is read as radians."""
        from motionspec.api.report import compare_measured

        return compare_measured(self, measured, radians)

    def report(self, path: str | Path | None = None, *, measured=None, radians: bool = False) -> Path:
        """Write one self-contained HTML page of this result (task, solver, plausibility checks, ergonomic
        indices, figures and an animated 3D view that needs no network) and return its path; by default
        ``directory/report.html`` (docs/report.md).  ``measured``: files of measured joint angles (as for
        :meth:`compare`) to compare with in a section of the page (RMSE / r table and the curves overlaid)."""
        from motionspec.api.report import write_report

        return write_report(self, path, measured=measured, radians=radians)

    def _repr_html_(self) -> str:
        from motionspec.api.html import result_html

        return result_html(self)

    def __repr__(self) -> str:
        s = self.summary
        objectives = ", ".join(f"{name}: {value:.6g}" if value is not None else f"{name}: none"
                               for name, value in s.objectives.items())
        return f"<motionspec Result {s.task!r}: {s.status.value}; objective {objectives}; {self.directory}>"


def load_result(directory: str | Path) -> Result:
    """The results ``motionspec solve`` (or ``motionspec.solve``) wrote into ``directory``.

    ``IncompleteResults`` if the directory is not a complete, unchanged results directory (its manifest
    lists every file with its size and SHA-256).
    """
    from motionspec.results.manifest import verify_results

    return Result(Path(directory), verify_results(Path(directory)))
