"""Base classes of the solver and transcription plugins, and the capabilities they declare.

A solver (entry-point group ``motionspec.solvers``) or a transcription
(``motionspec.transcriptions``) is registered like a cost: a class with a
docstring and a pydantic ``Params`` model.  The framework never compares a
name with a string; it asks the class what it can do:

* ``SolverPlugin.capabilities`` — whether the solver uses derivatives (then
  the oracle generates gradient, Jacobian and Hessian, and is worth caching),
  exact second derivatives, variable bounds, inequality rows;
* ``TranscriptionPlugin.build()`` — the ``Transcription`` (constant linear
  maps from parameters to q, q', q'' at any s) a phase's
  ``transcription: {<name>: {...params}}`` selects.

These live in the registry package (not next to the solvers) so the registry
can name its base classes without importing the numerical packages.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from motionspec.registry.plugin import Plugin

if TYPE_CHECKING:
    from motionspec.transcription.base import Transcription


@dataclass(frozen=True)
class SolverCapabilities:
    """What a solver route can use and handle; the pipeline decides from these, never from the solver's name.

    ``derivatives``: it calls the oracle's gradient and Jacobian (the oracle
    then generates them, and the derivative cache applies); otherwise the
    oracle supplies values only and the route differentiates itself (finite
    differences).  ``exact_hessian``: it calls the Lagrangian Hessian.
    ``bounds``: variable bounds x_L <= x <= x_U.  ``inequalities``: rows with
    g_L < g_U (not just equalities).
    """

    derivatives: bool
    exact_hessian: bool = False
    bounds: bool = True
    inequalities: bool = True


Progress = Callable[[int, float, float], None]  # (iteration, objective, primal infeasibility)


class SolverPlugin(Plugin):
    """An NLP solver route: ``solve(nlp, options, progress)`` returns a ``SolverResult``.

    ``nlp`` is an ``motionspec.nlp.solvers.NLP`` (oracle, x0, bounds);
    ``options`` the spec's ``solver.options`` (the route maps or rejects
    them); ``progress(iteration, objective, infeasibility)`` is called per
    iteration when given.
    """

    kind: ClassVar[str] = "solver"
    capabilities: ClassVar[SolverCapabilities] = SolverCapabilities(derivatives=False)

    def solve(self, nlp: Any, options: dict[str, Any], progress: Progress | None = None) -> Any:
        raise TypeError(f"{type(self).__name__} does not define solve()")


class TranscriptionPlugin(Plugin):
    """A trajectory parameterization: ``build()`` returns the ``Transcription`` for ``self.params``."""

    kind: ClassVar[str] = "transcription"

    def build(self) -> "Transcription":
        raise TypeError(f"{type(self).__name__} does not define build()")
