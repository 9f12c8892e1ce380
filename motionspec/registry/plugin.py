"""Base classes every cost, constraint and skeleton plugin derives from.

A plugin is a class with a docstring (what it computes and why), a nested
pydantic ``Params`` model (its parameters, extra keys forbidden, units in the
field descriptions) and one method that produces expressions from a narrow
phase context.  The framework applies weights, normalization and quadrature;
a plugin never sees the solver.

Plugin authors import these from :mod:`motionspec.plugin`, the public module;
the types of the contract (``Context``, ``PhaseInfo``, ``Scalar``) are in
:mod:`motionspec.registry.types`.
"""

from __future__ import annotations

import inspect
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

from pydantic import BaseModel, ConfigDict

from motionspec.registry.types import Context, HeldLoad, PhaseInfo, Scalar

if TYPE_CHECKING:
    from motionspec.skeleton.model import Skeleton


class PluginParams(BaseModel):
    """Base of every plugin's ``Params``: unknown keys are errors, NaN and infinities are refused."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, defer_build=True)


@dataclass(frozen=True)
class Issue:
    """A problem a plugin found in its parameters against the skeleton.

    ``path`` is relative to the plugin's ``params`` (e.g. ``("joints", 2)``).
    """

    path: tuple[str | int, ...]
    message: str
    hint: str = ""


class Plugin:
    """Common behaviour: hold validated params, check them against a skeleton."""

    kind: ClassVar[str] = "plugin"
    Params: ClassVar[type[PluginParams]] = PluginParams
    needs_load: ClassVar[bool] = False  # True: reads the held load; 'motionspec check' reports a spec without 'load:'
    # A cost or constraint term that reads the subject (its lengths, masses, inertias, effort limits, weight)
    # only through the context's expressions (``ctx.tau``, ``ctx.point``, ``ctx.total_weight``,
    # ``ctx.effort_limits`` ...) or in row bounds, never as a number in an expression, may declare
    # ``subject_parametric = True``: a phase whose terms all do is compiled with the subject as NLP
    # parameters and shares one derivative-cache entry with every other subject (docs/performance.md,
    # "Subject parameters").  ``bound_params`` names the parameters whose numbers enter row bounds only
    # (targets the spec may write as '0.54 stature'): they are left out of that entry's key too.  A wrong
    # declaration is caught by the check of the oracle at a random point (the phase is then built anew).
    subject_parametric: ClassVar[bool] = False
    bound_params: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: PluginParams | None = None):
        self.params = params if params is not None else self.Params()

    def check(self, skeleton: Skeleton, phase: PhaseInfo) -> Iterable[Issue]:  # noqa: ARG002 - default: none
        """Problems with ``self.params`` in this phase (unknown DOF names, a missing load, ...).

        ``phase`` describes the whole phase (load, contact bodies,
        transcription, node count, graph edges).  A plugin may also define
        the older one-argument form ``check(self, skeleton)``; ``check_term``
        calls whichever form the plugin defines.
        """
        return ()

    @classmethod
    def summary(cls) -> str:
        doc = (cls.__doc__ or "").strip()
        return doc.splitlines()[0] if doc else "(no description)"


class CostTerm(Plugin):
    """A cost term.

    ``mode = "integral"``: implement ``integrand(ctx, k)`` — the value at node k;
    the framework integrates it over the phase with its quadrature weights.
    ``mode = "value"``: implement ``value(ctx)`` — a scalar (e.g. -log(W + 10)).
    """

    kind: ClassVar[str] = "cost"
    mode: ClassVar[Literal["integral", "value"]] = "integral"

    def integrand(self, ctx: Context, k: int) -> Scalar:
        raise TypeError(f"{type(self).__name__} declares mode 'integral' but does not define integrand()")

    def value(self, ctx: Context) -> Scalar:
        raise TypeError(f"{type(self).__name__} declares mode 'value' but does not define value()")


@dataclass(frozen=True)
class Row:
    """One constraint row: lower <= expr <= upper (None = unbounded), with a readable label.

    ``s`` is the normalized time the row refers to (``ctx.s[k]`` for a node
    row), when it refers to one; the framework uses it to build initial
    guesses from the rows at a given time and to report violations by time.
    """

    label: str
    expr: Scalar
    lower: float | None = None
    upper: float | None = None
    s: float | None = None


@dataclass(frozen=True)
class Scenery:
    """A fixed object of the task a figure should draw (a table, a shelf), in the phase's own frame (m).

    A rectangle in the sagittal plane: ``x`` and ``z`` of its lower-left corner, its ``width`` along x
    and ``height`` along z.  The plots move it with the phase when the stitcher shifts the phase.
    """

    label: str
    x: float
    z: float
    width: float
    height: float


class ConstraintTerm(Plugin):
    """A constraint: ``rows(ctx)`` yields ``Row`` objects (bounds in SI).

    ``guess(skeleton, load)`` may return [(s, {dof: value})] hints for the
    initial guess (e.g. prescribed postures); the framework interpolates them.
    ``load`` is the held load (``ctx.load``, None without one); the older
    one-argument form ``guess(self, skeleton)`` is still called as such.
    ``scenery()`` may return the fixed objects the constraint is about (the
    table a box is set on), which the figures draw; the framework knows no
    plugin by name, so this is how a term's geometry reaches the plots.
    """

    kind: ClassVar[str] = "constraint"

    def rows(self, ctx: Context) -> Iterable[Row]:
        raise TypeError(f"{type(self).__name__} does not define rows()")

    def guess(self, skeleton: Skeleton, load: HeldLoad | None = None) -> list[tuple[float, dict[str, float]]]:  # noqa: ARG002
        return []

    def scenery(self) -> list[Scenery]:
        return []


class SkeletonPreset(Plugin):
    """A parametric skeleton: ``build()`` returns the ``Skeleton`` for ``self.params``."""

    kind: ClassVar[str] = "skeleton"

    def build(self) -> Skeleton:
        raise TypeError(f"{type(self).__name__} does not define build()")


def unknown_names(
    given: Sequence[str], known: Sequence[str], field: str, what: str = "DOF"
) -> list[Issue]:
    """Issues for every name in ``given`` not in ``known``, with a close match suggested."""
    from motionspec.registry.suggest import did_you_mean

    issues = []
    for i, name in enumerate(given):
        if name not in known:
            issues.append(Issue((field, i), f"unknown {what} {name!r}", did_you_mean(name, known, what)))
    return issues


def check_term(plugin: Plugin, phase: PhaseInfo) -> list[Issue]:
    """Run ``plugin.check`` with the arguments its signature takes.

    ``check(self, skeleton, phase)`` receives the ``PhaseInfo``;
    ``check(self, skeleton)`` (plugins written before ``PhaseInfo`` existed)
    receives the skeleton only.
    """
    return _call_either_form(plugin.check, phase.skeleton, phase)


def term_guess(plugin: ConstraintTerm, skeleton: Skeleton, load: HeldLoad | None) -> list:
    """``plugin.guess`` with the arguments its signature takes (``(skeleton, load)`` or ``(skeleton)``)."""
    return _call_either_form(plugin.guess, skeleton, load)


def _call_either_form(method, skeleton: Skeleton, extra) -> list:
    """``method(skeleton, extra)``, or ``method(skeleton)`` for a plugin written before ``extra`` was passed."""
    if _positional_arity(method) >= 2:
        return list(method(skeleton, extra))
    return list(method(skeleton))


def _positional_arity(method: object) -> int:
    """How many positional arguments a bound method accepts (a large number for ``*args``)."""
    try:
        parameters = inspect.signature(method).parameters.values()  # type: ignore[arg-type]
    except (TypeError, ValueError):  # a C callable without a signature: assume the current form
        return 2
    if any(p.kind is p.VAR_POSITIONAL for p in parameters):
        return 1_000
    return sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in parameters)
