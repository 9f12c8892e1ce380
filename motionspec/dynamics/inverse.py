"""Recursive Newton-Euler inverse dynamics in the world frame, generic over the scalar type.

Forward pass: body kinematics (``kinematics.forward_kinematics``).  Backward
pass, leaves to root: the force ``f_B`` and moment ``n_B`` (about the body
origin) that the parent joint transmits to body B,

    f_B = m_B (a_cB - g) - f_ext,B + sum_children f_C
    n_B = N_B + (c_B - p_B) x m_B (a_cB - g) - n_ext,B + sum_children (n_C + (p_C - p_B) x f_C)

and the generalized force of the joint is its world axis dotted with n_B
(revolute) or f_B (prismatic); ``DynamicsResult.joints`` keeps (f_B, n_B) of
every joint, the joint reaction a spine-load model needs (``results.ergonomics``;
with ground contact: ``contact.joint_reaction``).
The wrench the world transmits to the root is
the ground reaction a floating base needs; its components along the base DOFs
are the floating-base residuals.  Equivalent to the paper's recursive
Lagrangian eqs. (4)-(8); verified against MuJoCo and Pinocchio in the tests.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from motionspec.dynamics.algebra import (
    ZERO3,
    Ops,
    Scalar,
    Vec3,
    add,
    cross,
    is_zero,
    dot,
    matvec,
    mul,
    sub,
    tmatvec,
    vadd,
    vscale,
    vsub,
)
from motionspec.dynamics.joints import WORLD, JointKind
from motionspec.dynamics.kinematics import KinematicState, forward_kinematics

if TYPE_CHECKING:
    from motionspec.dynamics.loads import Load
    from motionspec.skeleton.model import Skeleton


@dataclass(frozen=True)
class JointWrench:
    """What a joint transmits from its parent to its child body: force (N, world) and moment about the child
    body's origin, the joint centre (N m, world)."""

    force: Vec3
    moment: Vec3


@dataclass(frozen=True)
class DynamicsResult:
    tau: list[Scalar]  # generalized forces in dof order (N m or N)
    kinematics: KinematicState
    ground_force: Vec3  # force the environment exerts on the root (N, world)
    ground_moment: Vec3  # its moment about the world origin (N m)
    joints: Mapping[str, JointWrench] = field(default_factory=dict)  # joint -> (f_B, n_B), contact not applied
    contact: tuple = ()  # the ContactWrenches apply_contact_wrenches applied (contact.joint_reaction adds them)


def inverse_dynamics(
    skeleton: "Skeleton",
    q: Sequence[Scalar],
    qd: Sequence[Scalar],
    qdd: Sequence[Scalar],
    loads: Sequence["Load"],
    ops: Ops,
    kinematics: KinematicState | None = None,
) -> DynamicsResult:
    """Generalized forces for q, qd, qdd with external loads (see module docstring)."""
    kin = kinematics or forward_kinematics(skeleton, q, qd, qdd, ops)
    force: dict[str, Vec3] = {}
    moment: dict[str, Vec3] = {}
    for name, body in skeleton.bodies.items():
        force[name], moment[name] = _body_wrench(kin, name, body, skeleton.gravity)
    for load in loads:
        for w in load.wrenches(kin, skeleton.gravity):
            force[w.body] = vsub(force[w.body], w.force)
            moment[w.body] = vsub(moment[w.body], w.moment)

    tau: list[Scalar] = [0.0] * skeleton.n_dof
    ground_force: Vec3 = ZERO3
    ground_moment: Vec3 = ZERO3
    joints: dict[str, JointWrench] = {}
    for index in range(skeleton.n_dof - 1, -1, -1):
        joint = skeleton.joints[index]
        child = joint.child
        f_c = ops.keep_vec(f"{child}.f", force[child])
        n_c = ops.keep_vec(f"{child}.n", moment[child])
        joints[joint.name] = JointWrench(f_c, n_c)
        axis = kin.axes[joint.name]
        tau[index] = dot(axis, n_c) if joint.kind is JointKind.REVOLUTE else dot(axis, f_c)
        p_c = kin.bodies[child].p
        if joint.parent == WORLD:
            ground_force = vadd(ground_force, f_c)
            ground_moment = vadd(ground_moment, vadd(n_c, cross(p_c, f_c)))
            continue
        parent = joint.parent
        lever = vsub(p_c, kin.bodies[parent].p)
        force[parent] = vadd(force[parent], f_c)
        moment[parent] = vadd(moment[parent], vadd(n_c, cross(lever, f_c)))
    return DynamicsResult(tau, kin, ground_force, ground_moment, joints)


def _body_wrench(kin: KinematicState, name: str, body, gravity: float) -> tuple[Vec3, Vec3]:
    """Net force m (a_c - g) and moment about the body origin needed to move one body."""
    if is_zero(body.mass):  # a structural zero (masses may be subject parameters)
        return ZERO3, ZERO3
    s = kin.bodies[name]
    r_c = matvec(s.R, body.com)
    a_c = vadd(s.a, vadd(cross(s.dw, r_c), cross(s.w, cross(s.w, r_c))))
    f = vscale(body.mass, (a_c[0], a_c[1], add(a_c[2], gravity)))
    w_b = tmatvec(s.R, s.w)
    dw_b = tmatvec(s.R, s.dw)
    spin_b = vadd(matvec(body.inertia, dw_b), cross(w_b, matvec(body.inertia, w_b)))
    n = vadd(matvec(s.R, spin_b), cross(r_c, f))
    return f, n


def zero_moment_point(ground_force: Vec3, ground_moment: Vec3, height: Scalar = 0.0) -> tuple[Scalar, Scalar]:
    """(x, y) of the ZMP on the horizontal plane z = ``height`` from the ground wrench.

    With M_O = p x F + M_p and M_p vertical: x = (h F_x - M_Oy) / F_z, y = (M_Ox + h F_y) / F_z.
    """
    fx, fy, fz = ground_force
    mx, my, _ = ground_moment
    x = sub(mul(height, fx), my)
    y = add(mx, mul(height, fy))
    return x / fz, y / fz


def center_of_mass(kin: KinematicState, loads: Sequence["Load"] = ()) -> tuple[Vec3, Scalar]:
    """Whole-body centre of mass (m, world) and total mass, optionally including rigid loads."""
    from motionspec.dynamics.loads import HeldLoads

    weighted: Vec3 = ZERO3
    total_mass: Scalar = 0.0
    for name, body in kin.skeleton.bodies.items():
        if is_zero(body.mass):  # a structural zero (masses may be subject parameters)
            continue
        s = kin.bodies[name]
        c = vadd(s.p, matvec(s.R, body.com))
        weighted = vadd(weighted, vscale(body.mass, c))
        total_mass = add(total_mass, body.mass)
    for load in loads:
        if isinstance(load, HeldLoads):
            weighted = vadd(weighted, vscale(load.mass, load.state(kin).p))
            total_mass = add(total_mass, load.mass)
    com = tuple(w if is_zero(w) else w / total_mass for w in weighted)
    return com, total_mass  # type: ignore[return-value]
