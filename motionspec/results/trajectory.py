"""Trajectory tables of a solved phase (SI units): sampled in ``compile.sampling``, written and read by ``results.io``.

``read_csv`` and ``TableError`` live in ``results.io`` beside the writers; their import path here still works.
"""

from __future__ import annotations

from motionspec.compile.sampling import DEFAULT_RATE_HZ, sample_grid, trajectory_table  # noqa: F401 - re-exported
from motionspec.results.io import TableError, read_csv  # noqa: F401 - re-exported (their former home)
from motionspec.results.io import write_columns as write_csv  # noqa: F401 - the trajectory writer, by its old name
