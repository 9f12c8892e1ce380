"""Ground contact wrenches on individual bodies, generic over the scalar type.

A floating-base model's inverse dynamics (``inverse.inverse_dynamics``) leaves
the wrench the environment must supply as the residual of its base DOFs.
Contact splits that wrench between the bodies that touch the ground: each
body b carries a wrench (F_b, M_b), M_b about the world origin, and

    tau_j -= a_j . (M_b - o_j x F_b)      (revolute joint j between the root and b)
    tau_j -= a_j . F_b                    (prismatic)

so the joints between the root and a stance foot carry its share.  When the
wrenches sum to the residual, the base DOFs' generalized forces vanish.

A wrench acting on the floor z = h is a force at its centre of pressure
(CoP) plus a free moment about the vertical: with F_z > 0,

    x_cop = (h F_x - M_y) / F_z,     y_cop = (M_x + h F_y) / F_z,

(``inverse.zero_moment_point`` of one body's wrench), which is linear in the
wrench once multiplied by F_z: the CoP and friction conditions of
``compile.contact`` are therefore linear in the wrench.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from motionspec.dynamics.algebra import Scalar, Vec3, cross, dot, sub, vsub
from motionspec.dynamics.joints import WORLD, JointKind

if TYPE_CHECKING:
    from motionspec.dynamics.inverse import DynamicsResult, JointWrench
    from motionspec.skeleton.model import Skeleton

COMPONENTS = ("fx", "fy", "fz", "mx", "my", "mz")  # wrench components: force (N), moment about the origin (N m)


@dataclass(frozen=True)
class ContactWrench:
    """The wrench the ground exerts on ``body``: force (N, world) and moment about the world origin (N m)."""

    body: str
    force: Vec3
    moment: Vec3

    def component(self, index: int) -> Scalar:
        return self.force[index] if index < 3 else self.moment[index - 3]


def apply_contact_wrenches(skeleton: "Skeleton", result: "DynamicsResult",
                           wrenches: Sequence[ContactWrench]) -> "DynamicsResult":
    """``result`` with each contact wrench carried by the joints between the root and its body; the wrenches
    are kept (``DynamicsResult.contact``) for :func:`joint_reaction`."""
    from motionspec.dynamics.inverse import DynamicsResult

    kin = result.kinematics
    tau = list(result.tau)
    index = skeleton.dof_index
    for wrench in wrenches:
        for joint in path_to(skeleton, wrench.body):
            i = index[joint.name]
            axis = kin.axes[joint.name]
            if joint.kind is JointKind.REVOLUTE:
                delta = vsub(wrench.moment, cross(kin.bodies[joint.child].p, wrench.force))
            else:
                delta = wrench.force
            tau[i] = sub(tau[i], dot(axis, delta))
    return DynamicsResult(tau, kin, result.ground_force, result.ground_moment, result.joints,
                          (*result.contact, *wrenches))


def joint_reaction(skeleton: "Skeleton", result: "DynamicsResult", name: str) -> "JointWrench":
    """What joint ``name`` transmits to its child with the contact wrenches applied: the recursion's reaction
    (``DynamicsResult.joints``) minus every contact wrench on a body beyond the joint (about the joint centre).
    Computed on demand, so a symbolic model builds nothing for reactions it never uses."""
    from motionspec.dynamics.inverse import JointWrench

    base = result.joints[name]
    force, moment = base.force, base.moment
    centre = result.kinematics.bodies[skeleton.joint(name).child].p
    for wrench in result.contact:
        if any(j.name == name for j in path_to(skeleton, wrench.body)):
            force = vsub(force, wrench.force)
            moment = vsub(moment, vsub(wrench.moment, cross(centre, wrench.force)))
    return JointWrench(force, moment)


def path_to(skeleton: "Skeleton", body: str) -> list:
    """Joints from the root to ``body``."""
    path = []
    while body != WORLD:
        joint = skeleton.parent_joint_of(body)
        path.append(joint)
        body = joint.parent
    return path[::-1]


SAGITTAL = frozenset({0, 2, 4})  # fx, fz, my: the wrench of a planar (sagittal) model


def is_sagittal(components) -> bool:
    """Whether wrench ``components`` (indices into ``COMPONENTS``) are those of a sagittal model at most."""
    return set(components) <= SAGITTAL


def spanned_components(skeleton: "Skeleton") -> tuple[int, ...]:
    """Indices into ``COMPONENTS`` of the wrench the floating base can receive from the ground.

    A world-axis prismatic base DOF spans a force component, a world-axis
    revolute one a moment component (the sagittal model: fx, fz, my); any
    other base (a 3D base, tilted axes) spans all six.  Contact wrenches have
    only these components: the others are structurally zero in the residual.
    """
    base = skeleton.floating_dofs
    if not base:
        return ()
    kin = skeleton.kinematics(np.zeros(skeleton.n_dof))
    spanned: set[int] = set()
    for name in base:
        joint = skeleton.joint(name)
        axis = np.asarray([float(np.asarray(a)) for a in kin.axes[name]])
        hit = np.flatnonzero(np.abs(np.abs(axis) - 1.0) < 1e-12)
        if len(hit) != 1 or len(base) >= 6:
            return tuple(range(6))
        spanned.add(int(hit[0]) + (0 if joint.kind is JointKind.PRISMATIC else 3))
    return tuple(sorted(spanned))
