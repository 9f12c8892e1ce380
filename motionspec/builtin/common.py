"""Parameter pieces shared by built-in plugins."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

from pydantic import Field

from motionspec.registry.plugin import Issue, unknown_names

# A time within a phase: 'start', 'end', or a fraction of the phase duration in [0, 1].
PhaseTime = Literal["start", "end"] | Annotated[float, Field(ge=0.0, le=1.0)]


def fraction(at: "str | float") -> float:
    """Normalized time of a ``PhaseTime``."""
    if at == "start":
        return 0.0
    if at == "end":
        return 1.0
    return float(at)


def check_dofs(names: Sequence[str] | None, skeleton, field: str = "joints", actuated: bool = False) -> list[Issue]:
    if names is None:
        return []
    known = skeleton.actuated_dofs if actuated else skeleton.dof_names
    issues = unknown_names(list(names), known, field, "actuated DOF" if actuated else "DOF")
    return issues


def check_points(names: Sequence[str], skeleton, field: str, kind: str | None = None) -> list[Issue]:
    known = [p.name for p in skeleton.points.values() if kind is None or p.kind == kind]
    return unknown_names(list(names), known, field, f"{kind} point" if kind else "point")


def dof_quantity(value: "str | float", joint) -> float:
    """A joint value in SI: radians for revolute DOFs, metres for prismatic ones."""
    from motionspec.skeleton.model import JointKind
    from motionspec.units import to_si

    return to_si(value, "radian" if joint.kind is JointKind.REVOLUTE else "meter")


# A window of a phase in normalized time, e.g. [0, 0.2] for the double-support part of a step.
Window = tuple[Annotated[float, Field(ge=0.0, le=1.0)], Annotated[float, Field(ge=0.0, le=1.0)]]


def nodes_in(ctx, window: "Window | None") -> list[int]:
    """Indices of the nodes inside a normalized-time window (all nodes when None)."""
    if window is None:
        return list(range(ctx.n_nodes))
    lo, hi = window
    return [k for k in range(ctx.n_nodes) if lo - 1e-9 <= ctx.s[k] <= hi + 1e-9]


def check_window(window: "Window | None", field: str = "during") -> list[Issue]:
    if window is not None and window[0] > window[1]:
        return [Issue((field,), f"window start {window[0]} is after its end {window[1]}", "swap the two values")]
    return []
