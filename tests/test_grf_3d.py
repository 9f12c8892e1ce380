"""Motion capture and ground reactions on the 3D preset ``spatial-40dof``: its marker set, inverse kinematics from
C3D, the estimate on a 3D motion (exact where the answer is determined) and the force-plate round trip."""

from __future__ import annotations

import numpy as np
import pytest

STATURE, MASS = 1.75, 75.0


@pytest.fixture(scope="module")
def skeleton():
    from motionspec import Skeleton

    return Skeleton.from_preset("spatial-40dof", stature=STATURE, mass=MASS)


@pytest.fixture(scope="module")
def bending(skeleton):
    """The upper body bending, turning and swinging its arms over 2 s, feet flat; exact derivatives, 100 Hz."""
    from motionspec.motion.synthetic import SWAY_3D, swaying_motion

    return swaying_motion(skeleton, SWAY_3D, duration=2.0, rate=100.0)


@pytest.fixture(scope="module")
def box(skeleton):
    from motionspec.skeleton.build import build_load
    from motionspec.spec.models import LoadSpec

    return build_load(LoadSpec(name="box", mass=5.0, depth=0.2, width=0.3, height=0.2, grip={"point": "grip_r"}),
                      skeleton)


def _relative(e) -> np.ndarray:
    c = list(e.components)
    return np.abs(e.total - e.implied)[:, c].max(axis=1) / np.abs(e.implied[:, c]).max(axis=1)


def test_the_3d_marker_set_scales_with_the_subject_and_fixes_all_40_coordinates(skeleton):
    from motionspec import Skeleton
    from motionspec.motion.ik import MarkerModel, check_markers, marker_names
    from motionspec.skeleton.landmarks import standing_pose

    names = marker_names(skeleton)
    assert len(names) == 40 and {"asis_r", "psis_l", "c7", "t10", "strn", "clav", "fhd_r", "sho_l", "elb_r",
                                 "wra_l", "wrb_r", "fin_l", "kne_r", "ank_l", "hee_r", "mt2_l", "hlx_r"} <= set(names)
    assert "shoulder_r" not in names and "lumbar" not in names  # the landmarks of kind marker are not in the set
    assert all(skeleton.points[n].kind == "marker" for n in names)
    assert check_markers(skeleton, names, "test") == (names, names)  # determined: the Jacobian has full column rank
    tall = Skeleton.from_preset("spatial-40dof", stature=1.95, mass=MASS)
    small_at, tall_at = (MarkerModel(s, names).positions(standing_pose(s)) for s in (skeleton, tall))
    np.testing.assert_allclose(tall_at, small_at * 1.95 / STATURE, atol=1e-12)  # every offset a stature fraction
    model = MarkerModel(skeleton, names)
    squat = standing_pose(skeleton)
    for dof, value in skeleton.roles.postures["squat"].items():
        squat[skeleton.dof_index[dof]] = value
    for q in (standing_pose(skeleton), squat):
        s = np.linalg.svd(model.jacobian(q), compute_uv=False)
        assert s[-1] / s[0] > 1e-3
        step = 1e-6  # the CasADi Jacobian is the derivative of the positions
        fd = np.column_stack([(model.stacked(q + step * e) - model.stacked(q - step * e)) / (2 * step)
                              for e in np.eye(skeleton.n_dof)])
        np.testing.assert_allclose(model.jacobian(q), fd, atol=1e-7)


def test_each_foot_has_paper_004s_14_contact_points_spanning_its_contact_polygons(skeleton):
    from motionspec import Skeleton
    from motionspec.skeleton.landmarks import standing_pose

    q = standing_pose(skeleton)
    tall = Skeleton.from_preset("spatial-40dof", stature=1.95, mass=MASS)
    for foot in skeleton.roles.feet:
        names = foot.contact_set
        assert len(names) == 14 and {skeleton.points[n].body for n in names} == set(foot.bodies)
        at = np.array([skeleton.point_position(n, q) for n in names])
        np.testing.assert_allclose(at[:, 2], 0.0, atol=1e-12)  # on the floor, standing
        corners = np.array([skeleton.point_position(n, q) for support in foot.supports for n in support])
        for corner in corners:  # every corner of the contact polygons is a point of the set
            assert np.min(np.linalg.norm(at - corner, axis=1)) < 1e-12
        big = np.array([tall.point_position(n, standing_pose(tall)) for n in names])
        np.testing.assert_allclose(big, at * 1.95 / STATURE, atol=1e-12)  # scaled with the subject


def test_the_first_ik_frame_starts_on_the_markers_of_a_displaced_3d_subject(skeleton):
    """The start moves the model along the floating base's world axes (``Skeleton.axis_in_world``): a joint's axis
    in its DH parent frame is not a world direction (read as one, the start was 0.65 m off here)."""
    from motionspec.motion.ik import MarkerModel, _starts, marker_names
    from motionspec.skeleton.landmarks import standing_pose

    names = marker_names(skeleton)
    model = MarkerModel(skeleton, names)
    q = standing_pose(skeleton)
    for dof, shift in (("pelvis_tx", 0.5), ("pelvis_ty", -0.3), ("pelvis_tz", 0.05)):
        q[skeleton.dof_index[dof]] += shift
    measured = model.positions(q)
    starts = _starts(skeleton, model, measured, np.ones(len(names), dtype=bool))
    assert len(starts) == 1 + len(skeleton.roles.postures)
    for start in starts:
        np.testing.assert_allclose(model.positions(start).mean(axis=0), measured.mean(axis=0), atol=1e-12)


def test_the_estimate_carries_the_implied_3d_wrench_at_every_frame(skeleton, bending, box):
    from motionspec.motion.grf import GrfOptions, estimate_grf

    dt = bending.time[1] - bending.time[0]  # the fixture's derivatives are those of its q
    np.testing.assert_allclose(np.gradient(bending.q, dt, axis=1)[:, 1:-1], bending.qd[:, 1:-1], atol=1e-3)  # O(h^2)
    for load in (None, box):
        e = estimate_grf(skeleton, bending, load)
        assert list(e.components) == [0, 1, 2, 3, 4, 5]  # the 3D base spans every component
        assert len(e.feet.names) == 28 and len(e.hands.names) == (6 if load is not None else 0)
        assert e.feasible.all()
        assert _relative(e).max() < 1e-6
        assert np.abs(e.residual_after).max() < 1e-6 * e.weight and np.abs(e.residual_before).max() > 500.0
        f = e.point_forces
        assert np.all(f[..., 2] >= -1e-6 * e.weight) and np.all(f[..., 2] <= (0.4 + 1e-6) * e.weight)
        tangential = np.abs(f[..., :2])
        assert np.all(tangential <= 0.5 / np.sqrt(2.0) * f[..., 2:3] + 1e-6 * e.weight)  # the inscribed pyramid
        if load is not None:
            np.testing.assert_allclose(e.hand_wrenches.sum(axis=1), e.load_wrench, atol=1e-7 * e.weight)
    cone = estimate_grf(skeleton, bending, box, GrfOptions(friction_model="cone"))
    assert cone.feasible.all() and _relative(cone).max() < 1e-6
    lumbar = skeleton.dof_index["lumbar_flexion"]  # above the feet: the moment does not depend on the split
    np.testing.assert_allclose(cone.tau[lumbar], e.tau[lumbar], atol=1e-6 * np.abs(e.tau[lumbar]).max())


def test_a_trajectory_csv_of_the_3d_model_gives_the_same_estimate(skeleton, bending, tmp_path):
    from motionspec.motion.grf import estimate_grf
    from motionspec.motion.source import read_motion
    from motionspec.results.io import write_columns

    cols = {"time": bending.time}
    for prefix, values in (("q", bending.q), ("qd", bending.qd), ("qdd", bending.qdd)):
        cols.update({f"{prefix}.{d}": values[i] for i, d in enumerate(skeleton.dof_names)})
    write_columns(tmp_path / "bend.csv", cols)
    motion = read_motion(tmp_path / "bend.csv", skeleton)
    assert motion.derivatives == "as written in the file"
    a, b = estimate_grf(skeleton, motion), estimate_grf(skeleton, bending)
    np.testing.assert_allclose(a.body_wrenches, b.body_wrenches, atol=1e-6 * a.weight)


@pytest.fixture(scope="module")
def recorded(skeleton, bending, box, tmp_path_factory):
    pytest.importorskip("ezc3d")
    from motionspec.motion.filtering import FilterOptions
    from motionspec.motion.grf import estimate_grf
    from motionspec.motion.source import read_motion
    from motionspec.motion.synthetic import write_recording

    estimate = estimate_grf(skeleton, bending, box)
    path = write_recording(tmp_path_factory.mktemp("c3d3d") / "bend.c3d", skeleton, bending, estimate)
    return estimate, read_motion(path, skeleton, FilterOptions(cutoff_hz=None))


def test_the_3d_round_trip_through_c3d_recovers_the_angles_and_the_plates(skeleton, bending, recorded):
    from motionspec.motion.forceplates import compare

    estimate, back = recorded
    fit = back.ik
    assert fit.ok.all() and len(fit.marker_names) == 40 and not fit.held
    rotations = [i for i, d in enumerate(skeleton.dof_names) if d not in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    assert np.degrees(np.abs(fit.q[rotations] - bending.q[rotations])).max() < 0.5
    assert np.abs(fit.q[:3] - bending.q[:3]).max() < 1e-4
    assert np.nanmax(fit.distances) < 1e-5  # 32-bit floats in the file
    summary, _ = compare(skeleton, back, estimate)  # the plates carry the synthetic per-foot wrench
    assert {p["foot"] for p in summary["plates"]} == {"right", "left"}
    for foot in ("right", "left"):
        for axis in "xyz":
            assert summary["feet"][foot][f"grf.{axis}"]["rmse"] < 1e-6 * estimate.weight
        for axis in "xy":
            assert summary["feet"][foot][f"cop.{axis}"]["rmse"] < 1e-6
    for name, row in summary["total"].items():
        assert row["rmse"] < 1e-6 * estimate.weight, name


def test_an_opensim_mot_of_the_3d_model_is_filtered_differentiated_and_estimated(skeleton, bending, tmp_path):
    from motionspec.motion.grf import estimate_grf
    from motionspec.motion.mot import mot_text
    from motionspec.motion.source import read_motion
    from motionspec.skeleton.model import JointKind

    columns = {j.name: np.degrees(bending.q[i]) if j.kind is JointKind.REVOLUTE else bending.q[i]
               for i, j in enumerate(skeleton.joints)}
    (tmp_path / "bend.mot").write_text(mot_text(bending.time, columns, in_degrees=True), encoding="utf-8")
    motion = read_motion(tmp_path / "bend.mot", skeleton)  # the paper's filter (5 Hz) and central differences
    assert "order 4, 5 Hz" in motion.derivatives
    np.testing.assert_allclose(motion.q, bending.q, atol=2e-3)
    e, exact = estimate_grf(skeleton, motion), estimate_grf(skeleton, bending)
    assert e.feasible.all() and _relative(e).max() < 1e-6
    lumbar = skeleton.dof_index["lumbar_flexion"]
    peak = np.abs(exact.tau[lumbar]).max()
    error = np.abs(e.tau[lumbar] - exact.tau[lumbar])  # what the filter costs: 1.3 N m of 48 N m away from the
    assert error[10:-10].max() < 0.05 * peak  # ends (0.1 s), 6.5 N m at the ends (the filter's edge effects)


def test_a_box_held_in_both_hands_is_shared_by_their_contact_points(skeleton, bending):
    """The two-hand load of the 3D lift (``load.grip.point: [grip_r, grip_l]``): the palms of both hands carry the
    box's own equations, and the ground the rest, exactly."""
    from motionspec.motion.grf import estimate_grf
    from motionspec.skeleton.build import build_load
    from motionspec.spec.models import LoadSpec

    load = build_load(LoadSpec(name="box", mass=10.0, depth=0.3, width=0.4, height=0.3,
                               grip={"point": ["grip_r", "grip_l"]}), skeleton)
    e = estimate_grf(skeleton, bending, load)
    assert e.feasible.all() and _relative(e).max() < 1e-6
    assert e.hands.groups == ["hand_r", "hand_l"]
    np.testing.assert_allclose(e.hand_wrenches.sum(axis=1), e.load_wrench, atol=1e-7 * e.weight)
    assert np.all(e.hand_wrenches[:, :, 2] < -0.2 * 10.0 * 9.81)  # each hand carries a good share of the weight
