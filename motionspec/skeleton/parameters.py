"""The subject's numbers in a skeleton, as a fixed list of named parameters (issue 15, subject sweeps).

A preset scaled to a subject differs from the same preset scaled to another
subject only in numbers: body masses, centres of mass and inertias, the joints'
placement translations and effort limits, the points' positions.  The
*parameter layout* lists those numbers in a fixed order, by name
(``body.thigh_r.mass``, ``joint.knee_r.translation2``, ``point.grip.position0``).
Entries that are exactly zero are left out: they stay structural zeros of the
dynamics (``dynamics.algebra`` skips them), and which entries are zero is
part of the layout, so two subjects share a layout only if they share the zero
pattern.  Rotations, axes, joint limits, gravity and the points' radii are not
parameters (the rotations and axes are the same for every subject of a
preset; limits and radii enter row bounds only, which are numbers on every solve).

``parametric_skeleton`` gives the same skeleton with each listed number
replaced by a given symbol (a fixed Pyomo variable in ``compile.pyomo_model``),
so the generated derivative functions take the subject as an input instead of
holding it as constants, and one oracle serves every subject.
"""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any

from motionspec.dynamics.spatial import Placement
from motionspec.skeleton.model import Skeleton


def parameter_layout(skeleton: Skeleton) -> list[tuple[str, float]]:
    """(name, value) of every nonzero subject number of ``skeleton``, in a fixed order."""
    out: list[tuple[str, float]] = []

    def add(name: str, value: float) -> None:
        if float(value) != 0.0:
            out.append((name, float(value)))

    for body in skeleton.bodies.values():
        add(f"body.{body.name}.mass", body.mass)
        if body.mass == 0:
            continue  # a massless body's COM and inertia never enter the dynamics
        for i, v in enumerate(body.com):
            add(f"body.{body.name}.com{i}", v)
        for i, row in enumerate(body.inertia):
            for j, v in enumerate(row):
                add(f"body.{body.name}.inertia{i}{j}", v)
    for joint in skeleton.joints:
        for i, v in enumerate(joint.placement.translation):
            add(f"joint.{joint.name}.translation{i}", v)
        for i, v in enumerate(joint.effort_limits or ()):
            add(f"joint.{joint.name}.effort{i}", v)
    for point in skeleton.points.values():
        for i, v in enumerate(point.position):
            add(f"point.{point.name}.position{i}", v)
    return out


def parametric_skeleton(skeleton: Skeleton, symbols: dict[str, Any]) -> Skeleton:
    """A copy of ``skeleton`` with every number of its layout replaced by ``symbols[name]`` (zeros kept).

    The copy is for building expressions only (its ``total_mass`` and numeric methods are not meaningful).
    """

    def pick(name: str, value: float):
        return symbols[name] if float(value) != 0.0 else value

    bodies = {}
    for name, body in skeleton.bodies.items():
        if body.mass == 0:
            bodies[name] = body
            continue
        com = tuple(pick(f"body.{name}.com{i}", v) for i, v in enumerate(body.com))
        inertia = tuple(tuple(pick(f"body.{name}.inertia{i}{j}", v) for j, v in enumerate(row))
                        for i, row in enumerate(body.inertia))
        bodies[name] = replace(body, mass=pick(f"body.{name}.mass", body.mass), com=com, inertia=inertia)
    joints = []
    for joint in skeleton.joints:
        translation = tuple(pick(f"joint.{joint.name}.translation{i}", v)
                            for i, v in enumerate(joint.placement.translation))
        limits = joint.effort_limits
        if limits is not None:
            limits = tuple(pick(f"joint.{joint.name}.effort{i}", v) for i, v in enumerate(limits))
        placement = Placement(joint.placement.rotation, translation)  # type: ignore[arg-type]
        joints.append(replace(joint, placement=placement, effort_limits=limits))
    points = {name: replace(point, position=tuple(pick(f"point.{name}.position{i}", v)
                                                  for i, v in enumerate(point.position)))
              for name, point in skeleton.points.items()}
    out = copy.copy(skeleton)  # no re-validation: the structure is the numeric skeleton's
    out.bodies, out.joints, out.points = bodies, tuple(joints), points
    return out


def layout_names(skeleton: Skeleton) -> list[str]:
    """The names of ``parameter_layout`` (what a structure key hashes: the zero pattern, not the values)."""
    return [name for name, _ in parameter_layout(skeleton)]
