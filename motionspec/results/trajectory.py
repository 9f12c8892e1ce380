"""Trajectory tables of a solved phase (SI units): sampled in ``compile.sampling``, written and read here."""

from __future__ import annotations

import numpy as np

from motionspec.compile.sampling import DEFAULT_RATE_HZ, sample_grid, trajectory_table  # noqa: F401 - re-exported
from motionspec.errors import MotionspecError
from motionspec.results.io import write_columns as write_csv  # noqa: F401 - the trajectory writer, by its old name


class TableError(MotionspecError, ValueError):
    """A CSV table cannot be read: missing, empty, ragged (truncated) or not numbers."""


def read_csv(path) -> dict[str, np.ndarray]:
    """A result CSV (e.g. trajectory.csv) as {column name: array}, names exactly as in the header.

    A file of a results directory is first checked against the directory's manifest
    (``IncompleteResults`` if it was truncated or changed); any table must be rectangular.
    """
    from pathlib import Path

    from motionspec.results.manifest import verify_member

    verify_member(Path(path))
    try:
        text = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise TableError(f"{path}: cannot be read ({exc})") from None
    if not text or not text[0].strip():
        raise TableError(f"{path}: empty; the first line must name the columns")
    names = text[0].split(",")
    for number, line in enumerate(text[1:], start=2):
        if line.count(",") != len(names) - 1:
            raise TableError(f"{path}:{number}: {line.count(',') + 1} values for {len(names)} columns "
                             "(a truncated or damaged file)")
    try:
        data = np.loadtxt(text[1:], delimiter=",", ndmin=2) if len(text) > 1 else np.zeros((0, len(names)))
    except ValueError as exc:
        raise TableError(f"{path}: not a table of numbers ({exc})") from None
    return {name: data[:, i] for i, name in enumerate(names)}
