"""``PhaseOutcome``: one solved phase — its problem, the solver's result and the rows and costs evaluated there.

A plain record, below the pipeline that fills it, so that the solve
strategies of the graph (``graph.simultaneous``) and the result writers can
build and read outcomes without importing ``motionspec.pipeline``
(re-exported there).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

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

    @property
    def name(self) -> str:
        return self.problem.name

    @property
    def status(self) -> Status:
        return self.result.status
