"""The public plugin API: everything a cost, constraint or skeleton plugin needs, in one module.

Third-party plugins and motionspec's own built-ins (``motionspec.builtin``)
import from here and from :mod:`motionspec.units` only; every other module of
motionspec is internal and may change without notice.  See ``docs/plugins.md``.

Contents:

* base classes: ``CostTerm``, ``ConstraintTerm``, ``SkeletonPreset``,
  ``PluginParams`` (a plugin's ``Params`` model), ``Row`` (a constraint row),
  ``Issue`` (a problem ``check`` reports);
* the typed views a plugin receives: ``Context`` (``ctx`` of ``integrand``,
  ``value``, ``rows``) and ``PhaseInfo`` (the ``phase`` of ``check``), with
  ``Scalar`` (a number or a symbolic expression of the backend), ``Vec3``,
  ``PointState``, ``HeldLoad``, ``MathOps``;
* the skeleton types: ``Skeleton``, ``Joint``, ``JointKind``, ``Body``, ``Point``;
* parameter pieces and helpers the built-ins use: ``PhaseTime``/``fraction``,
  ``Window``/``nodes_in``/``check_window``, ``check_dofs``, ``check_points``,
  ``unknown_names``, ``dof_quantity``, ``BetweenNodes``/``limit_rows`` (bounds that
  hold between the nodes too);
* inverse kinematics of a task posture: ``PostureGoal``, ``solve_posture``,
  ``PostureNotFound`` (``motionspec.skeleton.ik``), and the subject's
  ``landmarks``/``standing_pose`` (``motionspec.skeleton.landmarks``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from motionspec.dynamics.kinematics import PointState
from motionspec.registry.plugin import (
    ConstraintTerm,
    CostTerm,
    Issue,
    Plugin,
    PluginParams,
    Row,
    Scenery,
    SkeletonPreset,
    unknown_names,
)
from motionspec.registry.routes import SolverCapabilities, SolverPlugin, TranscriptionPlugin
from motionspec.registry.types import (
    Context, Expression, GroundContactInfo, HeldLoad, MathOps, PhaseInfo, Scalar, Vec3,
)
from motionspec.skeleton.ik import PostureGoal, PostureNotFound, PostureSolution, solve_posture
from motionspec.skeleton.landmarks import landmarks, standing_pose
from motionspec.skeleton.model import Body, Joint, JointKind, Point, Skeleton

__all__ = [
    "BetweenNodes", "Body", "ConstraintTerm", "Context", "CostTerm", "Expression", "GroundContactInfo", "HeldLoad",
    "Issue", "Joint", "JointKind",
    "MathOps", "PhaseInfo", "PhaseTime", "Plugin", "PluginParams", "Point", "PointState", "PostureGoal",
    "PostureNotFound", "PostureSolution", "Row", "Scalar", "Scenery",
    "Skeleton", "SkeletonPreset", "SolverCapabilities", "SolverPlugin", "TranscriptionPlugin", "Vec3", "Window",
    "check_dofs", "check_node_time", "check_points", "check_window",
    "dof_quantity", "fraction", "landmarks", "limit_rows", "node_at", "nodes_in", "solve_posture", "standing_pose",
    "unknown_names",
]

# ------------------------------------------------------------------ times
PhaseTime = Literal["start", "end"] | Annotated[float, Field(ge=0.0, le=1.0)]
"""A time within a phase: 'start', 'end', or a fraction of the phase duration in [0, 1]."""


def fraction(at: str | float) -> float:
    """Normalized time in [0, 1] of a ``PhaseTime``."""
    if at == "start":
        return 0.0
    if at == "end":
        return 1.0
    return float(at)


Window = tuple[Annotated[float, Field(ge=0.0, le=1.0)], Annotated[float, Field(ge=0.0, le=1.0)]]
"""A window of a phase in normalized time, e.g. [0, 0.2] for the double-support part of a step."""


def nodes_in(ctx: Context, window: Window | None) -> list[int]:
    """Indices of the nodes inside a normalized-time window (all nodes when None)."""
    if window is None:
        return list(range(ctx.n_nodes))
    lo, hi = window
    return [k for k in range(ctx.n_nodes) if lo - 1e-9 <= ctx.s[k] <= hi + 1e-9]


def check_node_time(at: str | float, phase: PhaseInfo, field: tuple = ("at",)) -> list[Issue]:
    """An issue when ``at`` is not one of the phase's node times (for rows evaluated at a node, e.g. the load's
    or the contact's state), naming the nearest node times."""
    s = fraction(at)
    if not phase.s or min(abs(node - s) for node in phase.s) <= 1e-9:
        return []
    near = [t for t in (max((n for n in phase.s if n < s), default=None),
                        min((n for n in phase.s if n > s), default=None)) if t is not None]
    return [Issue(field, f"at = {s:g} is not a node time of phase {phase.name!r} ({phase.n_nodes} nodes)",
                  f"use 'start', 'end' or a node time such as {' or '.join(f'{t:.6g}' for t in near)}, "
                  "or change the phase's 'nodes'")]


def node_at(ctx: Context, at: str | float) -> int:
    """The index of the node at ``at`` (a node time: ``check_node_time`` says so before compiling)."""
    import numpy as np

    s = fraction(at)
    k = int(np.argmin(np.abs(np.asarray(ctx.s, dtype=float) - s)))
    if abs(float(ctx.s[k]) - s) > 1e-9:
        raise ValueError(f"at = {s:g} is not a node time; use 'start', 'end' or a node time")
    return k


def check_window(window: Window | None, field: str = "during") -> list[Issue]:
    """An issue when a window's start is after its end."""
    if window is not None and window[0] > window[1]:
        return [Issue((field,), f"window start {window[0]} is after its end {window[1]}", "swap the two values")]
    return []


# ------------------------------------------------------------------ names
def check_dofs(names: Sequence[str] | None, skeleton: Skeleton, field: str = "joints",
               actuated: bool = False) -> list[Issue]:
    """Issues for names in ``names`` that are not DOFs (``actuated``: not actuated DOFs) of the skeleton."""
    if names is None:
        return []
    known = skeleton.actuated_dofs if actuated else skeleton.dof_names
    return unknown_names(list(names), known, field, "actuated DOF" if actuated else "DOF")


def check_points(names: Sequence[str], skeleton: Skeleton, field: str, kind: str | None = None) -> list[Issue]:
    """Issues for names that are not points of the skeleton (of ``kind``: contact, grip, collision, marker)."""
    known = [p.name for p in skeleton.points.values() if kind is None or p.kind == kind]
    return unknown_names(list(names), known, field, f"{kind} point" if kind else "point")


# ------------------------------------------------------------------ values
def dof_quantity(value: str | float, joint: Joint) -> float:
    """A joint value in SI: radians for revolute DOFs ('35 deg'), metres for prismatic ones ('0.93 m')."""
    from motionspec.units import to_si

    return to_si(value, "radian" if joint.kind is JointKind.REVOLUTE else "meter")


# ------------------------------------------------------------------ bounds between the nodes
BetweenNodes = Literal["hull", "grid", "nodes"]
"""Where a bound on a coordinate holds: ``hull`` everywhere (rows on the control points of a
transcription with the convex-hull property, B-splines; others fall back to ``grid``), ``grid``
at the nodes and at ``grid_points`` extra uniform times, ``nodes`` at the nodes only."""


def limit_rows(ctx: Context, name: str, value: Callable[[Callable[[str], Scalar]], Scalar], lower: float,
               upper: float, between_nodes: BetweenNodes = "hull", grid_points: int = 101,
               window: Window | None = None) -> Iterator[Row]:
    """Rows ``lower <= value(q) <= upper`` for a quantity *linear* in the joint coordinates.

    ``value(q_of)`` computes the quantity from a reader ``q_of(dof)`` (for a joint: ``lambda q: q(dof)``;
    for a derived angle: ``angle.value``).  Because it is linear (with a constant offset) and a
    B-spline's basis sums to 1, the quantity's own control points are ``value`` of the DOFs'
    control points, and bounding those (``hull``) bounds the curve at every s: conservative, cheap
    and linear.  ``grid`` uses ``ctx.q_at`` at ``grid_points`` uniform times in the window plus the
    nodes.  A ``window`` other than the whole phase uses ``grid`` for ``hull`` (a control point also
    shapes the curve outside the window).
    """
    if between_nodes == "hull" and ctx.convex_hull and window is None:
        points = {dof: ctx.control_points(dof) for dof in ctx.skeleton.dof_names}
        count = len(next(iter(points.values())))
        for j in range(count):
            s = 0.0 if j == 0 else (1.0 if j == count - 1 else None)  # clamped ends: P_0 = q(0), P_n = q(1)
            yield Row(f"{name}@P{j}", value(lambda dof, j=j: points[dof][j]), lower, upper, s=s)
        return
    nodes = nodes_in(ctx, window)
    for k in nodes:
        yield Row(f"{name}@{k}", value(lambda dof, k=k: ctx.q(k, dof)), lower, upper, s=float(ctx.s[k]))
    if between_nodes == "nodes":
        return
    lo, hi = window if window is not None else (0.0, 1.0)
    taken = np.array([float(ctx.s[k]) for k in nodes])
    grid = [lo + (hi - lo) * i / (grid_points - 1) for i in range(grid_points)]
    apart = (np.min(np.abs(np.array(grid)[:, None] - taken[None, :]), axis=1) > 1e-9 if taken.size
             else np.ones(len(grid), dtype=bool))  # away from every node
    for s, keep in zip(grid, apart):
        if keep:
            yield Row(f"{name}@s={s:.6g}", value(lambda dof, s=s: ctx.q_at(s, dof)), lower, upper, s=s)
