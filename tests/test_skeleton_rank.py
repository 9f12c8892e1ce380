"""No DOF of any preset moves nothing: the landmark Jacobian has full column rank at random states.

A DOF (or a combination of DOFs) that moves no joint centre, contact point,
grip or marker is a null-space DOF: the optimizer may set it to anything, and
the angles and moments it feeds are arbitrary.  The old ``sagittal-14dof`` had
one — spine, both hips and the pelvis rotation sat at the hip centre, so
pelvis +a, spine -a, hips +a moved no point.

The landmarks are every body's frame origin (its joint centre), every segment
COM and every named point of the model.  Joint centres are needed: a COM alone
would hide the old null space, because the pelvis' own COM (5 cm above the hip
centre) swings with it — that combination moves one COM and nothing else, which
gave a smallest singular value of 0.025 m/rad, while without the COMs it is
1e-16 (the new model: 0.05 and 0.056).  So the test checks both sets: joint
centres + points, and with the COMs.
The Jacobian comes from the generic kinematics (velocity of each landmark for
qd = a unit vector), not from finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_states
from motionspec import Skeleton, registry
from motionspec.dynamics.kinematics import point_kinematics

SIGMA_MIN = 1e-3  # m/rad (revolute columns) or m/m (prismatic), for a 1.75 m subject
STATURE, MASS = 1.75, 70.0


def _landmarks(skeleton: Skeleton, with_coms: bool) -> list[tuple[str, tuple[float, float, float]]]:
    """(body, local position) of every joint centre, named point and (optionally) segment COM."""
    marks = [(body.name, (0.0, 0.0, 0.0)) for body in skeleton.bodies.values()]
    marks += [(p.body, tuple(p.position)) for p in skeleton.points.values()]
    if with_coms:
        marks += [(body.name, tuple(body.com)) for body in skeleton.bodies.values() if body.mass > 0.0]
    return marks


def landmark_jacobian(skeleton: Skeleton, q: np.ndarray, with_coms: bool = True) -> np.ndarray:
    """d(world landmark positions)/dq, shape (3 x landmarks, n_dof): column i = velocities for qd = e_i."""
    n = skeleton.n_dof
    kin = skeleton.kinematics(np.repeat(np.asarray(q, dtype=float)[:, None], n, axis=1), np.eye(n))
    rows = []
    for body, position in _landmarks(skeleton, with_coms):
        v = point_kinematics(kin, body, position).v
        rows += [np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in v]
    return np.vstack(rows)


def smallest_singular_values(skeleton: Skeleton, with_coms: bool, n_states: int = 25) -> np.ndarray:
    return np.array([np.linalg.svd(landmark_jacobian(skeleton, q, with_coms), compute_uv=False)[-1]
                     for q, _, _ in random_states(skeleton, n_states, seed=3)])


PRESETS = registry.skeletons.names()  # every installed preset


def test_every_bundled_preset_is_covered():
    assert {"sagittal-14dof", "sagittal-5link"} <= set(PRESETS)


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize("with_coms", [False, True], ids=["joints+points", "joints+points+coms"])
@pytest.mark.parametrize("preset", PRESETS)
def test_landmark_jacobian_has_full_column_rank(preset, with_coms, sex):
    sk = Skeleton.from_preset(preset, stature=STATURE, mass=MASS, sex=sex)
    sigma = smallest_singular_values(sk, with_coms)
    assert sigma.min() > SIGMA_MIN, f"{preset}: a DOF combination moves no landmark (sigma_min {sigma.min():.2e})"


def test_pelvis_tilt_moves_the_lumbar_joint_and_the_trunk():
    """The old null-space move (pelvis +10 deg, lumbar -10 deg, hips +10 deg) now displaces the upper body."""
    sk = Skeleton.from_preset("sagittal-14dof", stature=STATURE, mass=MASS, sex="male")
    q0 = np.zeros(sk.n_dof)
    q1 = q0.copy()
    a = np.radians(10.0)
    for dof, sign in (("pelvis_tilt", 1), ("lumbar", -1), ("hip_r", 1), ("hip_l", 1)):
        q1[sk.dof_index[dof]] = sign * a
    moved = np.linalg.norm(sk.point_position("vertex", q1) - sk.point_position("vertex", q0))
    lever = sk.joint("lumbar").placement.translation[2]
    assert moved == pytest.approx(2.0 * lever * np.sin(a / 2.0), rel=1e-9)  # the lumbar joint's chord
