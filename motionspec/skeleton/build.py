"""Build a ``Skeleton`` and the held load from their spec sections."""

from __future__ import annotations

from typing import TYPE_CHECKING

from motionspec.dynamics.spatial import Placement
from motionspec.skeleton.model import WORLD, Body, Joint, JointKind, Point, Skeleton

if TYPE_CHECKING:
    from motionspec.spec.models import LoadSpec, SkeletonSpec, TreeSpec


def build_skeleton(spec: "SkeletonSpec") -> Skeleton:
    """The skeleton a spec describes: a registered preset for its subject, or the inline tree."""
    if spec.tree is not None:
        return skeleton_from_tree(spec.tree)
    from motionspec.registry import skeletons

    preset = skeletons.get(spec.preset)  # type: ignore[arg-type]
    params = preset.Params.model_validate({**spec.subject.model_dump(), **spec.options})  # type: ignore[union-attr]
    return preset(params).build()


def skeleton_from_tree(tree: "TreeSpec") -> Skeleton:
    bodies = [Body(b.name, b.mass, tuple(b.com), b.inertia.matrix()) for b in tree.bodies]  # type: ignore[arg-type]
    joints = []
    for j in tree.joints:
        if j.dh is not None:
            placement = Placement.from_modified_dh(j.dh.a, j.dh.alpha, j.dh.d, j.dh.theta)
        elif j.origin is not None:
            placement = Placement.from_xyz_rpy(j.origin.xyz, j.origin.rpy)
        else:
            placement = Placement()
        joints.append(
            Joint(
                j.name,
                JointKind(j.type),
                j.parent,
                j.child,
                placement=placement,
                axis=tuple(float(a) for a in j.axis),  # type: ignore[arg-type]
                limits=j.limits,
                effort_limits=j.effort_limits,
                actuated=j.actuated,
            )
        )
    points = [Point(p.name, p.body, tuple(p.position), p.kind, p.radius) for p in tree.points]  # type: ignore[arg-type]
    return Skeleton(tree.name, bodies, joints, points, gravity=tree.gravity, mirror_pairs=tree.mirror_pairs)


def tree_problems(tree: "TreeSpec") -> list[tuple[tuple, str, str]]:
    """(path, message, hint) for every reference problem in an inline tree, before building it."""
    from motionspec.registry.suggest import did_you_mean

    problems = []
    body_names = [b.name for b in tree.bodies]
    for i, name in enumerate(body_names):
        if body_names.index(name) != i or name == WORLD:
            problems.append((("bodies", i, "name"), f"body name {name!r} is repeated or reserved", "rename it"))
    parents_of: dict[str, int] = {}
    dof_names = [j.name for j in tree.joints]
    for i, j in enumerate(tree.joints):
        if dof_names.index(j.name) != i:
            problems.append((("joints", i, "name"), f"joint name {j.name!r} is repeated", "rename it"))
        for key in ("parent", "child"):
            ref = getattr(j, key)
            if ref != WORLD and ref not in body_names:
                problems.append((("joints", i, key), f"unknown body {ref!r}", did_you_mean(ref, [WORLD, *body_names], "body")))
        if j.child in parents_of:
            problems.append((("joints", i, "child"), f"body {j.child!r} already has parent joint "
                             f"{tree.joints[parents_of[j.child]].name!r}", "a tree gives each body one parent joint"))
        parents_of[j.child] = i
    for i, p in enumerate(tree.points):
        if p.body not in body_names:
            problems.append((("points", i, "body"), f"unknown body {p.body!r}", did_you_mean(p.body, body_names, "body")))
    for i, pair in enumerate(tree.mirror_pairs):
        for k, dof in enumerate(pair):
            if dof not in dof_names:
                problems.append((("mirror_pairs", i, k), f"unknown DOF {dof!r}", did_you_mean(dof, dof_names, "DOF")))
    return problems


def build_load(spec: "LoadSpec", skeleton: Skeleton):
    """The box: held level at its grip point (or between two), or welded to the grip point's body
    (``grip.orientation``)."""
    import numpy as np

    from motionspec.dynamics.loads import LevelLoad, TwoHandLoad, box_load

    points = [skeleton.points[name] for name in spec.grip.points]
    point = points[0]
    size = (spec.depth, spec.width, spec.height)
    mass = spec.mass_kg  # a free mass starts at its initial value (``PhaseProblem.load_with`` replaces it)
    box = box_load(mass, size, point.body, name=spec.name)
    if len(points) == 2:
        return TwoHandLoad(spec.name, (points[0].body, points[1].body),
                           (tuple(points[0].position), tuple(points[1].position)), mass, tuple(spec.grip.offset),
                           box.inertia, size)
    if spec.grip.orientation == "level":
        return LevelLoad(spec.name, point.body, point.position, mass, tuple(spec.grip.offset), box.inertia, size)
    placement = Placement.from_xyz_rpy(np.asarray(point.position) + np.asarray(spec.grip.offset), spec.grip.rpy)
    return box_load(mass, size, point.body, placement, name=spec.name)
