"""The Python API (docs/api.md): solve a spec, or read a results directory back, as typed objects and tables.

``solve(spec, set={...}, out=None, progress=True) -> Result`` and ``load_result(directory) -> Result``;
``motionspec`` exports both (and ``Result``) lazily.  pandas is imported only when a table is asked for,
so ``motionspec solve`` on the command line, a thin layer over ``solve``, never loads it.
"""

from motionspec.api.result import NoTrajectory, PhaseResult, Plausibility, Result, load_result
from motionspec.api.run import PhaseNotFound, solve
from motionspec.api.summary import Check, PhaseSummary, Summary

__all__ = ["solve", "load_result", "Result", "PhaseResult", "Plausibility", "Summary", "PhaseSummary", "Check",
           "PhaseNotFound", "NoTrajectory"]
