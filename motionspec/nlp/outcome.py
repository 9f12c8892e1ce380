"""``PhaseOutcome``: one solved phase — its problem, the solver's result and the rows and costs evaluated there.

A plain record, below the pipeline that fills it, so that the solve
strategies of the graph (``graph.simultaneous``) and the result writers can
build and read outcomes without importing ``motionspec.pipeline``
(re-exported there).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from motionspec.compile.problem import PhaseProblem
from motionspec.compile.rows import RowTable
from motionspec.nlp.solvers import SolverResult
from motionspec.nlp.status import Status


@dataclass
class PhaseOutcome:
    problem: PhaseProblem
    result: SolverResult
    rows: RowTable
    costs: dict[str, dict[str, float]]
    timings: dict[str, float]
    cache: str = "off"  # off | miss | hit (disk) | memory (an oracle of this process, same structure)
    n_classes: int = 0
    extra: dict[str, Any] = field(default_factory=dict)
    _trajectory: tuple[bytes, dict[str, np.ndarray]] | None = field(default=None, init=False, repr=False,
                                                                     compare=False)

    @property
    def name(self) -> str:
        return self.problem.name

    @property
    def status(self) -> Status:
        return self.result.status

    def trajectory(self) -> dict[str, np.ndarray]:
        """``compile.sampling.trajectory_table`` at the solution, computed once per solution.

        The result files, the plausibility checks and the stitcher each read it, and each evaluation runs the
        numeric dynamics and a contact QP per sample (0.1-0.2 s for the lift).  A fresh copy every call, so a
        caller may change what it gets.
        """
        from motionspec.compile.sampling import trajectory_table

        x = np.asarray(self.result.x, dtype=float)
        if self._trajectory is None or self._trajectory[0] != x.tobytes():
            self._trajectory = (x.tobytes(), trajectory_table(self.problem, x))
        return {name: column.copy() for name, column in self._trajectory[1].items()}
