"""World poses of a skeleton's bodies over a motion, and the hinge that keeps a level-held load level.

The exports (MJCF keyframes, the ``.osim`` model, the GLB animation) need numbers, not the symbolic
recursion: :func:`body_poses` runs the numeric kinematics once over every sample and returns, per
body, rotation matrices ``R_WB`` (shape (N, 3, 3)) and origins ``p_WB`` (shape (N, 3)).

A ``LevelLoad`` (``grip.orientation: level``) translates with the grip point and never rotates: the
hands keep it level through wrists the model does not have.  A model file has no such constraint, so
the exporters put the load on a hinge at the grip whose angle undoes the hand's rotation
(R_WH · Rot(u, θ) = I).  One hinge can do that only if the hand rotates about one fixed world axis u —
every revolute joint between the world and the hand parallel, as in the sagittal presets;
:func:`level_hinge` checks it and :meth:`LevelHinge.angles` gives θ over a motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionspec.errors import SkeletonError
from motionspec.skeleton.model import WORLD, JointKind, Skeleton


def body_poses(skeleton: Skeleton, q: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """body -> (R_WB, p_WB) for ``q`` of shape (n_dof, N): rotations (N, 3, 3), origins (N, 3)."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        q = q[:, None]
    kin = skeleton.kinematics(q)
    n = q.shape[1]
    out = {}
    for name, state in kin.bodies.items():
        R = np.array([[np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in row] for row in state.R])
        p = np.array([np.broadcast_to(np.asarray(x, dtype=float), (n,)) for x in state.p])
        out[name] = (np.moveaxis(R, -1, 0), p.T)
    return out


def _path(skeleton: Skeleton, body: str) -> list:
    """The joints from the world down to ``body``."""
    joints = []
    while body != WORLD:
        joint = skeleton.parent_joint_of(body)
        joints.append(joint)
        body = joint.parent
    return joints[::-1]


@dataclass(frozen=True)
class LevelHinge:
    """The hinge at a level-held load's grip: ``axis`` (unit, the same in the world and in the hand's frame)."""

    body: str
    axis: np.ndarray

    def angles(self, skeleton: Skeleton, q: np.ndarray) -> np.ndarray:
        """θ (rad) at each sample of ``q`` (n_dof, N) such that the load stays level; unwrapped over time."""
        R = body_poses(skeleton, q)[self.body][0]
        u = self.axis
        v = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 0.0, 1.0])
        v /= np.linalg.norm(v)
        Rv = R @ v
        if np.max(np.abs(R @ u - u)) > 1e-9:
            raise SkeletonError(f"the hand {self.body!r} does not rotate about the fixed axis {tuple(u)}; a level-held "
                                "load can be exported only for a planar arm")
        phi = np.unwrap(np.arctan2(np.cross(v, Rv) @ u, Rv @ v))
        return -phi


def level_hinge(skeleton: Skeleton, body: str) -> LevelHinge:
    """The hinge for a load held level by ``body``; ``SkeletonError`` if the hand's rotations are not about one
    fixed axis (then no single hinge keeps it level)."""
    axes = []
    R = np.eye(3)
    for joint in _path(skeleton, body):
        R = R @ np.asarray(joint.placement.rotation, dtype=float)  # placements: rotations about u only (checked)
        if joint.kind is JointKind.REVOLUTE:
            axes.append(R @ np.asarray(joint.axis, dtype=float))
    u = axes[0] if axes else np.array([0.0, 1.0, 0.0])
    u = u / np.linalg.norm(u)
    if any(np.linalg.norm(np.cross(u, a)) > 1e-9 for a in axes) or np.max(np.abs(R @ u - u)) > 1e-9:
        raise SkeletonError(f"the joints between the world and {body!r} do not all turn about one axis; a level-held "
                            "load can be exported only for a planar arm")
    return LevelHinge(body, u)


def grip_midpoints(poses: dict, load) -> np.ndarray:
    """(N, 3) world positions midway between the two grips of a load held between two hands
    (``TwoHandLoad``), from ``body_poses``: the load frame's origin (its centre minus ``offset``)."""
    grips = [poses[body][1] + np.einsum("nij,j->ni", poses[body][0], np.asarray(grip, dtype=float))
             for body, grip in zip(load.bodies, load.grips)]
    return 0.5 * (grips[0] + grips[1])
