"""Result files as pandas DataFrames (pandas is imported here, when a table is first asked for).

Every table is read by ``results.io.read_csv`` (the manifest check, numbers as floats, text columns as
strings), so the API reads exactly what the command line's readers read.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path

ANGLE_KINDS = ("q", "qd", "qdd")  # of a revolute DOF: rad, rad/s, rad/s^2 (deg, deg/s, deg/s^2 in degrees)
DEGREES = 180.0 / math.pi


def frame(path: Path, index: str | None = None):
    """The CSV file ``path`` as a DataFrame, indexed by the column ``index`` if given (kept out of the columns)."""
    import pandas as pd

    from motionspec.results.io import read_csv

    table = pd.DataFrame(dict(read_csv(path)))
    return table.set_index(index) if index is not None else table


def angular_columns(columns: Iterable[str], revolute: set[str]) -> list[str]:
    """The columns holding angles or their rates: ``q./qd./qdd.<dof>`` of a revolute DOF and ``angle.<name>``."""
    out = []
    for column in columns:
        kind, _, name = column.partition(".")
        if (kind in ANGLE_KINDS and name in revolute) or (kind == "angle" and name):
            out.append(column)
    return out


def in_degrees(table, revolute: set[str]):
    """A copy of ``table`` with angles in degrees (and their rates in deg/s, deg/s^2); other columns as they are."""
    out = table.copy()
    columns = angular_columns(out.columns, revolute)
    out[columns] = out[columns] * DEGREES
    return out
