"""Trajectory tables of a solved phase (SI units): sampled in ``compile.sampling``, written and read here."""

from __future__ import annotations

import numpy as np

from motionspec.compile.sampling import DEFAULT_RATE_HZ, sample_grid, trajectory_table  # noqa: F401 - re-exported
from motionspec.errors import MotionspecError
from motionspec.results.io import write_columns as write_csv  # noqa: F401 - the trajectory writer, by its old name


class TableError(MotionspecError, ValueError):
    """A CSV table cannot be read: missing, empty, ragged (truncated) or not numbers."""


def read_csv(path) -> dict[str, np.ndarray]:
    """Any CSV table the tool writes (trajectory.csv, per phase or stitched, constraints.csv, iterations.csv,
    sweep.csv) as {column name: array}, names exactly as in the header.

    Numeric columns become float arrays (an empty cell is NaN: JSON-free files write "no value" as an
    empty cell); a column with text (the stitched ``phase``, constraints' ``term`` and ``row``) stays an
    array of strings.  A file of a results directory is first checked against the directory's manifest
    (``IncompleteResults`` if it was truncated or changed); any table must be rectangular.
    """
    import csv
    from pathlib import Path

    from motionspec.results.manifest import verify_member

    verify_member(Path(path))
    try:
        text = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise TableError(f"{path}: cannot be read ({exc})") from None
    rows = list(csv.reader(text))
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise TableError(f"{path}: empty; the first line must name the columns")
    names = rows[0]
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(names):
            raise TableError(f"{path}:{number}: {len(row)} values for {len(names)} columns "
                             "(a truncated or damaged file)")
    columns = list(zip(*rows[1:])) if len(rows) > 1 else [()] * len(names)
    return {name: _column(values) for name, values in zip(names, columns)}


def _column(values) -> np.ndarray:
    """Floats where every cell is a number or empty (NaN), else the cells as strings."""
    try:
        return np.array([float(v) if v.strip() else np.nan for v in values], dtype=float)
    except ValueError:
        return np.array(values, dtype=str)
