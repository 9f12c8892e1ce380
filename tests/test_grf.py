"""Ground reactions from motion (paper 004): exact where the answer is determined, flagged where it is not."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest


@pytest.fixture(scope="module")
def lift(solved_lift):
    from motionspec.motion.source import read_motion, spec_of
    from motionspec.results.trajectory import read_csv
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(spec_of(solved_lift))
    skeleton = build_skeleton(task.skeleton)
    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    return skeleton, build_load(task.load, skeleton), read_motion(solved_lift, skeleton), table


def _relative(estimate) -> np.ndarray:
    """Per frame: the largest difference between estimated and implied ground wrench over its largest part."""
    c = list(estimate.components)
    return np.abs(estimate.total - estimate.implied)[:, c].max(axis=1) / np.abs(estimate.implied[:, c]).max(axis=1)


def _foot_total(estimate, skeleton, foot) -> np.ndarray:
    """(n, 6) the wrench on one foot's bodies."""
    index = [estimate.feet.groups.index(b) for b in foot.bodies if b in estimate.feet.groups]
    return estimate.body_wrenches[:, index].sum(axis=1)


def test_on_the_predicted_lift_the_estimate_carries_the_implied_wrench_at_every_frame(lift):
    from motionspec.motion.grf import estimate_grf

    skeleton, load, motion, table = lift
    e = estimate_grf(skeleton, motion, load)
    assert e.feasible.all()
    assert _relative(e).max() < 1e-6
    # the implied wrench is the one the solve wrote (same inverse dynamics, box coupled all along)
    np.testing.assert_allclose(e.implied[:, 2], table["grf.z"], rtol=1e-12)
    assert np.abs(e.residual_before).max() > 100.0  # the floor carries the body: a large residual without contact
    assert np.abs(e.residual_after).max() < 1e-6 * e.weight
    # hands: their forces are the box's own equations of motion (weight and inertia), up on the load
    np.testing.assert_allclose(e.hand_wrenches.sum(axis=1), e.load_wrench, atol=1e-7 * e.weight)
    assert np.all(e.hand_wrenches[:, 0, 2] < 0)  # the box pushes down on the hands
    # the lumbar joint is not between the pelvis and the feet: its moment cannot depend on the split
    i = skeleton.dof_index[skeleton.roles.lumbar_joint]
    np.testing.assert_allclose(e.tau[i], table["tau.lumbar"], atol=1e-8 * np.abs(table["tau.lumbar"]).max())
    # every point force inside the contact conditions
    f = e.point_forces
    assert np.all(f[..., 2] >= -1e-6 * e.weight) and np.all(f[..., 2] <= (0.4 + 1e-6) * e.weight)
    assert np.all(np.abs(f[..., 0]) <= 0.5 * f[..., 2] + 1e-6 * e.weight)
    assert np.all(f[~e.active] == 0.0)


def test_in_single_support_the_stance_foot_carries_the_whole_implied_wrench(lift):
    """The lift with the left foot lifted 10+ cm (hip and knee flexed): the right foot's wrench is the total."""
    from motionspec.motion.grf import estimate_grf

    skeleton, load, motion, _ = lift
    q = motion.q.copy()
    q[skeleton.dof_index["hip_l"]] += np.radians(30.0)
    q[skeleton.dof_index["knee_l"]] += np.radians(60.0)
    one_leg = replace(motion, q=q)
    e = estimate_grf(skeleton, one_leg, load)
    right, left = skeleton.roles.feet
    assert e.feasible.all()
    assert not e.active[:, [i for i, n in enumerate(e.feet.names) if n in left.force_points()]].any()
    np.testing.assert_array_equal(_foot_total(e, skeleton, left), 0.0)
    stance = _foot_total(e, skeleton, right)
    c = list(e.components)
    assert np.max(np.abs(stance - e.implied)[:, c] / np.abs(e.implied[:, c]).max(axis=1, keepdims=True)) < 1e-6


def test_in_flight_every_frame_is_flagged_with_the_whole_wrench_as_residual(lift):
    from motionspec.motion.grf import estimate_grf

    skeleton, load, motion, _ = lift
    q = motion.q.copy()
    q[skeleton.dof_index["pelvis_tz"]] += 0.10
    e = estimate_grf(skeleton, replace(motion, q=q), load)
    assert not e.feasible.any() and not e.active.any()
    np.testing.assert_allclose(e.unmatched, e.implied, atol=1e-6 * e.weight)
    assert np.abs(e.residual_after).max() > 100.0  # reported, not hidden


def test_friction_beyond_mu_is_flagged_and_the_nearest_forces_kept(lift):
    """A forward push of 1 g on the pelvis needs F_x ~ W > mu F_z: least residual, forces on the pyramid."""
    from motionspec.motion.grf import estimate_grf

    skeleton, load, motion, _ = lift
    qdd = motion.qdd.copy()
    qdd[skeleton.dof_index["pelvis_tx"]] += 9.81
    e = estimate_grf(skeleton, replace(motion, qdd=qdd), load)
    assert not e.feasible.any()
    total = e.total
    np.testing.assert_allclose(np.abs(total[:, 0]), 0.5 * total[:, 2], rtol=1e-4)  # on the friction limit
    # least residual: the shortfall is shared between F_x and F_z (more F_z buys friction), never hidden
    assert np.all(np.linalg.norm(e.unmatched[:, list(e.components)], axis=1) > 0.1 * e.weight)
    assert np.abs(e.residual_after).max() > 0.1 * e.weight


def test_the_cone_and_the_pyramid_agree_in_the_plane(lift):
    from motionspec.motion.grf import GrfOptions, estimate_grf

    skeleton, load, motion, _ = lift
    pyramid = estimate_grf(skeleton, motion, load)
    cone = estimate_grf(skeleton, motion, load, GrfOptions(friction_model="cone"))
    np.testing.assert_allclose(cone.point_forces, pyramid.point_forces, atol=1e-4 * pyramid.weight)  # solver tolerance


def test_thresholds_deactivate_points(lift):
    """With a height threshold below the points' height nothing touches; with a tiny speed threshold the
    rolling forefoot of a moving foot drops out."""
    from motionspec.motion.grf import GrfOptions, estimate_grf

    skeleton, load, motion, _ = lift
    low = estimate_grf(skeleton, motion, load, GrfOptions(floor=-0.05))
    assert not low.active.any() and not low.feasible.any()
    q = motion.q.copy()
    q[skeleton.dof_index["pelvis_tx"]] += 0.3 * motion.time  # the whole body sliding at 0.3 m/s
    qd = motion.qd.copy()
    qd[skeleton.dof_index["pelvis_tx"]] += 0.3
    sliding = replace(motion, q=q, qd=qd)
    assert estimate_grf(skeleton, sliding, load).active.any()
    assert not estimate_grf(skeleton, sliding, load, GrfOptions(speed=0.2)).active.any()


def test_a_fixed_base_model_is_refused_with_a_reason():
    from motionspec import Skeleton
    from motionspec.motion.grf import GrfError, estimate_grf

    sk = Skeleton.from_preset("sagittal-5link", stature=1.75, mass=70.0)
    with pytest.raises(GrfError, match="no floating base"):
        estimate_grf(sk, None)


def test_bad_options_are_refused():
    from motionspec.motion.grf import GrfError, GrfOptions

    with pytest.raises(GrfError, match="friction"):
        GrfOptions(friction=-0.1).check()
    with pytest.raises(GrfError, match="friction model"):
        GrfOptions(friction_model="ellipse").check()
