"""Predicted against measured joint angles: RMSE (degrees) and Pearson r per joint and overall.

Both are resampled on normalized time (0 = start, 1 = end of the motion) so
trials of different durations compare, as in papers 000 and 002.  "Overall" is
the mean of the per-joint values (the papers' overall RMS joint angle error).

A measured table is read in one of two formats, told apart by its columns:

* motionspec's own output (a ``trajectory.csv`` of a phase or the stitched
  one): angles in ``q.<dof>`` and ``angle.<name>`` columns, in **radians**
  (SI, as motionspec writes them), whatever ``degrees`` says;
* a table of measured angles: ``time`` and columns named like the DOFs or the
  derived angles (``knee``, ``alpha_hip``), in **degrees** unless
  ``degrees=False``.

Translational DOFs (a floating base's ``pelvis_tx``) are not angles and are
left out when the results directory says which DOFs they are.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motionspec.errors import MotionspecError
from motionspec.results.io import is_number

GRID = np.linspace(0.0, 1.0, 101)
OWN_PREFIXES = ("q", "angle")  # angle columns of motionspec's trajectory tables: 'q.<dof>', 'angle.<name>'
OWN_FORMAT = "motionspec trajectory ('q.<dof>', 'angle.<name>' columns), angles in radians"
MEASURED_DEGREES = "measured angles (columns named like the DOFs), angles in degrees"
MEASURED_RADIANS = "measured angles (columns named like the DOFs), angles in radians (--radians)"


class MeasuredDataError(MotionspecError, ValueError):
    """A measured or predicted table cannot be compared (missing file, no time column, no common angle)."""


@dataclass
class Comparison:
    source: str
    rmse_deg: dict[str, float]
    pearson_r: dict[str, float]
    assumed: str = ""  # the format and unit the measured table was read as
    # angle -> (predicted, measured) in degrees on GRID (normalized time): what the metrics were computed from
    curves: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)
    overall_rmse_deg: float = field(init=False)
    overall_r: float = field(init=False)

    def __post_init__(self):
        self.overall_rmse_deg = float(np.mean(list(self.rmse_deg.values())))
        self.overall_r = float(np.mean(list(self.pearson_r.values())))


def resample(time: np.ndarray, values: np.ndarray, grid: np.ndarray = GRID) -> np.ndarray:
    tau = (time - time[0]) / (time[-1] - time[0])
    return np.interp(grid, tau, values)


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    da, db = a - a.mean(), b - b.mean()
    denominator = np.sqrt(np.sum(da**2) * np.sum(db**2))
    return float(np.sum(da * db) / denominator) if denominator > 0 else float("nan")


def predicted_angles(trajectory: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Angle columns of a trajectory table by name: 'q.<dof>' as <dof>, 'angle.<name>' as <name>."""
    out = {}
    for column, values in trajectory.items():
        kind, _, name = column.partition(".")
        if kind in OWN_PREFIXES and name:
            out[name] = values
    return out


def is_own_format(table: dict[str, np.ndarray]) -> bool:
    """True for a table motionspec wrote (it has 'q.<dof>' or 'angle.<name>' columns)."""
    return any(column.partition(".")[0] in OWN_PREFIXES and column.partition(".")[2] for column in table)


def measured_angles(table: dict[str, np.ndarray], degrees: bool = True, source: str = "measured",
                    wanted=None) -> tuple[dict[str, np.ndarray], str]:
    """The angle columns of a measured table in radians, by name, and the format and unit assumed.

    A text column (a label, a note) is left out, unless it is named like one of the ``wanted`` angles: then
    it is a ``MeasuredDataError`` quoting its first cell that is not a number (a typo in a measured angle).
    """
    if is_own_format(table):
        return predicted_angles(table), OWN_FORMAT
    angles = {}
    for name, values in table.items():
        values = np.asarray(values)
        if name == "time":
            continue
        if values.dtype.kind != "f":
            if name in (wanted or ()):
                _numbers(table, name, source)  # raises, pointing at the cell
            continue  # a text column not named like an angle: a label or a note
        angles[name] = values
    if degrees:
        return {name: np.radians(values) for name, values in angles.items()}, MEASURED_DEGREES
    return angles, MEASURED_RADIANS


def compare(predicted: dict[str, np.ndarray], measured: dict[str, np.ndarray], source: str,
            degrees: bool = True) -> Comparison:
    """Metrics over the angles both tables have.

    ``measured`` is motionspec's own trajectory format (radians) or a table of
    angles named like the DOFs (degrees unless ``degrees=False``); see the module docstring.
    """
    if "time" not in measured:
        raise MeasuredDataError(f"{source}: no 'time' column (s); the first line must name the columns, "
                                "e.g. 'time,knee,hip'")
    pred = predicted_angles(predicted)
    _numbers(measured, "time", source)
    angles, assumed = measured_angles(measured, degrees, source, wanted=pred)
    names = [c for c in angles if c in pred]
    if not names:
        raise MeasuredDataError(
            f"{source}: no measured column matches a predicted angle (read as {assumed}; measured columns: "
            f"{', '.join(c for c in measured if c != 'time') or 'none'}; predicted angles: {', '.join(sorted(pred))})")
    rm, rr, curves = {}, {}, {}
    for name in names:
        own = (f"q.{name}", f"angle.{name}") if assumed == OWN_FORMAT else (name,)
        _numbers(measured, next(c for c in own if c in measured), source)  # no gap in a compared angle
        p = np.degrees(resample(predicted["time"], pred[name]))
        m = np.degrees(resample(measured["time"], angles[name]))
        rm[name], rr[name] = rmse(p, m), pearson(p, m)
        curves[name] = (p, m)
    return Comparison(source, rm, rr, assumed, curves)


def summarize(results: list[Comparison]) -> dict[str, dict[str, float]]:
    """Mean, median, min, max of the overall RMSE and r across trials (the papers' table form)."""
    stats = {}
    for key in ("overall_rmse_deg", "overall_r"):
        values = np.array([getattr(r, key) for r in results])
        stats[key] = {"mean": float(values.mean()), "median": float(np.median(values)), "min": float(values.min()),
                      "max": float(values.max()), "n": int(len(values))}
    return stats


def read_table(path: str | Path) -> dict[str, np.ndarray]:
    """A CSV table as {column: array} (``results.io.read_csv``: numbers as floats, text columns as strings).

    Reads every table motionspec writes (a phase's or the stitched ``trajectory.csv`` with its text
    ``phase`` column, ``constraints.csv``, ...) as well as measured tables; :func:`compare` then says
    which columns it uses and refuses a text column named like an angle.
    """
    from motionspec.results.io import TableError, read_csv

    if not Path(path).is_file():
        raise MeasuredDataError(f"{path}: file not found")
    try:
        table = read_csv(path)
    except TableError as exc:
        raise MeasuredDataError(str(exc)) from None
    if len(next(iter(table.values()))) < 2:
        raise MeasuredDataError(f"{path}: needs a header line of column names and at least two rows of numbers")
    return table


def _numbers(table: dict[str, np.ndarray], column: str, source: str) -> np.ndarray:
    """``table[column]`` if every cell is a number; else ``MeasuredDataError`` pointing at the first that is
    not one (an empty cell too: a gap cannot be resampled).  Lines come from ``read_csv``'s ``Table.lines``."""
    values = np.asarray(table[column])
    if values.dtype.kind == "f":
        bad = np.flatnonzero(np.isnan(values))
    else:
        bad = np.array([i for i, v in enumerate(values) if not is_number(str(v))], dtype=int)
    if not bad.size:
        return values
    lines = getattr(table, "lines", None)
    where = f"{source}:{lines[bad[0]]}" if lines is not None and len(lines) == len(values) else (
        f"{source}, row {bad[0] + 1}")
    cell = str(values[bad[0]])
    what = f"holds {cell!r}, not a number" if values.dtype.kind != "f" else "has an empty or nan cell"
    raise MeasuredDataError(f"{where}: column {column!r} {what}"
                            + (f" (and {bad.size - 1} more)" if bad.size > 1 else "") + "; fix or remove those rows")


def load_prediction(out: Path) -> dict[str, np.ndarray]:
    """The predicted motion of a results directory (the stitched one if there is one), angles only in 'q.'.

    The 'q.' columns of translational DOFs are dropped when the directory's
    ``spec.resolved.yaml`` tells which DOFs those are.
    """
    from motionspec.results.manifest import verify_results

    out = Path(out)
    verify_results(out)  # refuses an incomplete or changed directory
    stitched = out / "trajectory.csv"
    if stitched.exists():
        table = read_table(stitched)
    else:
        phases = sorted((out / "phases").iterdir()) if (out / "phases").is_dir() else []
        if not phases:
            raise MeasuredDataError(f"{out} holds no results (no trajectory.csv, no phases/); "
                                    "pass a directory written by 'motionspec solve'")
        if len(phases) != 1:
            raise MeasuredDataError(f"{out} has several phases and no stitched trajectory; "
                                    "give the phases a 'graph: timeline:' to stitch them")
        table = read_table(phases[0] / "trajectory.csv")
    linear = translational_dofs(out)
    return {c: v for c, v in table.items() if not (c.startswith("q.") and c[2:] in linear)}


def resolved_skeleton(out: Path):
    """The skeleton a results directory was solved with, rebuilt from ``out/spec.resolved.yaml``."""
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.models import SkeletonSpec
    from motionspec.spec.yamlio import read_yaml_file

    raw, _ = read_yaml_file(Path(out) / "spec.resolved.yaml")
    return build_skeleton(SkeletonSpec.model_validate(raw["skeleton"]))


def translational_dofs(out: Path) -> set[str]:
    """Prismatic DOFs of the skeleton in ``out/spec.resolved.yaml`` (none if it cannot be read)."""
    from motionspec.skeleton.model import JointKind
    from motionspec.spec.yamlio import YamlError

    try:
        skeleton = resolved_skeleton(out)
    except (MotionspecError, YamlError, ValueError, KeyError, TypeError, OSError):
        return set()  # without the skeleton every 'q.' column is compared
    return {j.name for j in skeleton.joints if j.kind is JointKind.PRISMATIC}
