"""Recursive world-frame kinematics of a kinematic tree, generic over the scalar type.

For each body B the recursion yields its orientation ``R_WB``, the world
position of its origin ``p_WB``, its angular velocity and acceleration
``w``, ``dw`` and the linear velocity and acceleration of its origin ``v``,
``a`` — the spatial form of the paper's A_i, B_i, C_i matrices (eqs. 1-3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from motionspec.dynamics.algebra import (
    IDENTITY3,
    ZERO3,
    Mat3,
    Ops,
    Scalar,
    Vec3,
    add,
    axis_rotation,
    cross,
    matmul,
    matvec,
    vadd,
    vscale,
    vsub,
)
from motionspec.dynamics.joints import WORLD, JointKind

if TYPE_CHECKING:
    from motionspec.skeleton.model import Joint, Skeleton


@dataclass(frozen=True)
class BodyState:
    R: Mat3  # orientation of the body frame in world
    p: Vec3  # world position of the body origin (m)
    v: Vec3  # velocity of the body origin (m/s)
    a: Vec3  # acceleration of the body origin (m/s^2)
    w: Vec3  # angular velocity (rad/s), world components
    dw: Vec3  # angular acceleration (rad/s^2), world components


@dataclass(frozen=True)
class PointState:
    p: Vec3
    v: Vec3
    a: Vec3


@dataclass(frozen=True)
class KinematicState:
    skeleton: "Skeleton"
    bodies: dict[str, BodyState]
    axes: dict[str, Vec3]  # world direction of each joint axis
    ops: Ops


WORLD_STATE = BodyState(IDENTITY3, ZERO3, ZERO3, ZERO3, ZERO3, ZERO3)


def forward_kinematics(
    skeleton: "Skeleton", q: Sequence[Scalar], qd: Sequence[Scalar], qdd: Sequence[Scalar], ops: Ops
) -> KinematicState:
    """Positions, velocities and accelerations of every body for coordinates q, qd, qdd."""
    bodies: dict[str, BodyState] = {WORLD: WORLD_STATE}
    axes: dict[str, Vec3] = {}
    for i, joint in enumerate(skeleton.joints):
        parent = bodies[joint.parent]
        child, axis_w = _propagate(joint, parent, q[i], qd[i], qdd[i], ops)
        bodies[joint.child] = _keep_state(ops, joint.child, child)
        axes[joint.name] = axis_w
    del bodies[WORLD]
    return KinematicState(skeleton, bodies, axes, ops)


def _propagate(joint: "Joint", parent: BodyState, q, qd, qdd, ops: Ops) -> tuple[BodyState, Vec3]:
    """State of the child body from the parent state across one joint."""
    place = joint.placement
    R_J = matmul(parent.R, place.rotation)
    p_J = vadd(parent.p, matvec(parent.R, place.translation))
    axis_w = matvec(R_J, joint.axis)
    angle_or_shift = add(q, joint.offset)
    if joint.kind is JointKind.REVOLUTE:
        R = matmul(R_J, axis_rotation(joint.axis, ops.cos(angle_or_shift), ops.sin(angle_or_shift)))
        p = p_J
        w_rel = vscale(qd, axis_w)
        w = vadd(parent.w, w_rel)
        dw = vadd(vadd(parent.dw, vscale(qdd, axis_w)), cross(parent.w, w_rel))
        r = vsub(p, parent.p)
        v = vadd(parent.v, cross(parent.w, r))
        a = vadd(parent.a, vadd(cross(parent.dw, r), cross(parent.w, cross(parent.w, r))))
    else:
        R = R_J
        p = vadd(p_J, vscale(angle_or_shift, axis_w))
        w, dw = parent.w, parent.dw
        r = vsub(p, parent.p)
        v_rel = vscale(qd, axis_w)
        v = vadd(vadd(parent.v, cross(parent.w, r)), v_rel)
        a = vadd(
            vadd(parent.a, vadd(cross(parent.dw, r), cross(parent.w, cross(parent.w, r)))),
            vadd(vscale(2.0, cross(parent.w, v_rel)), vscale(qdd, axis_w)),
        )
    return BodyState(R, p, v, a, w, dw), axis_w


def _keep_state(ops: Ops, body: str, s: BodyState) -> BodyState:
    R = tuple(ops.keep_vec(f"{body}.R[{i}]", row) for i, row in enumerate(s.R))
    return BodyState(
        R,  # type: ignore[arg-type]
        ops.keep_vec(f"{body}.p", s.p),
        ops.keep_vec(f"{body}.v", s.v),
        ops.keep_vec(f"{body}.a", s.a),
        ops.keep_vec(f"{body}.w", s.w),
        ops.keep_vec(f"{body}.dw", s.dw),
    )


def point_kinematics(kin: KinematicState, body: str, r_local: Vec3) -> PointState:
    """World position, velocity and acceleration of a point fixed at ``r_local`` on ``body``."""
    s = kin.bodies[body]
    r = matvec(s.R, r_local)
    p = vadd(s.p, r)
    v = vadd(s.v, cross(s.w, r))
    a = vadd(s.a, vadd(cross(s.dw, r), cross(s.w, cross(s.w, r))))
    return PointState(p, v, a)


def point_position(kin: KinematicState, body: str, r_local: Vec3) -> Vec3:
    s = kin.bodies[body]
    return vadd(s.p, matvec(s.R, r_local))
