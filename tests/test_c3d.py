"""Motion capture in: the marker set, C3D files (ezc3d), per-frame inverse kinematics, the force-plate comparison.

The key check is the round trip of issue 13: the bundled predicted lift written to C3D with the model's own
markers and force plates carrying the estimated per-foot forces, read back, fitted, and compared.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("ezc3d")


@pytest.fixture(scope="module")
def lift(solved_lift):
    from motionspec.motion.grf import estimate_grf
    from motionspec.motion.source import read_motion, spec_of
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(spec_of(solved_lift))
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton)
    motion = read_motion(solved_lift, skeleton)
    return skeleton, load, motion, estimate_grf(skeleton, motion, load)


@pytest.fixture(scope="module")
def recorded(lift, tmp_path_factory):
    """The lift written to C3D (markers + one plate per foot) and read back as a motion."""
    from motionspec.motion.source import read_motion
    from motionspec.motion.synthetic import write_recording

    skeleton, _, motion, estimate = lift
    path = write_recording(tmp_path_factory.mktemp("c3d") / "lift.c3d", skeleton, motion, estimate)
    return path, read_motion(path, skeleton)


def test_the_marker_set_scales_with_the_subject_and_fixes_every_coordinate():
    from motionspec import Skeleton
    from motionspec.motion.ik import MarkerModel, marker_names
    from motionspec.skeleton.landmarks import landmarks, standing_pose

    small = Skeleton.from_preset("sagittal-14dof", stature=1.55, mass=50.0)
    tall = Skeleton.from_preset("sagittal-14dof", stature=1.95, mass=100.0)
    names = marker_names(small)
    assert len(names) == 22 and {"asis", "psis", "hee_r", "hlx_l"} <= set(names)
    a, b = landmarks(small), landmarks(tall)
    for name in ("asis", "c7", "kne_r", "hee_l"):  # heights grow with stature (same male tables: in proportion)
        assert b[f"{name}_height"] / a[f"{name}_height"] == pytest.approx(1.95 / 1.55, rel=1e-9)
    for skeleton in (small, tall):  # the markers determine q: the Jacobian has full column rank, in a squat too
        model = MarkerModel(skeleton, names)
        for q in (standing_pose(skeleton), standing_pose(skeleton) + 0.4):
            s = np.linalg.svd(model.jacobian(q), compute_uv=False)
            assert s[-1] / s[0] > 1e-3


def test_the_marker_jacobian_is_the_derivative_of_the_positions(lift):
    from motionspec.motion.ik import MarkerModel, marker_names

    skeleton, _, motion, _ = lift
    model = MarkerModel(skeleton, marker_names(skeleton))
    q = motion.q[:, 40]
    h = 1e-6
    numeric = np.column_stack([(model.positions(q + h * e).ravel() - model.positions(q - h * e).ravel()) / (2 * h)
                               for e in np.eye(skeleton.n_dof)])
    assert np.max(np.abs(model.jacobian(q) - numeric)) < 1e-7


def test_round_trip_ik_recovers_the_joint_angles(lift, recorded):
    skeleton, _, motion, _ = lift
    _, back = recorded
    fit = back.ik
    assert fit.ok.all() and back.n_samples == motion.n_samples
    error_deg = np.degrees(np.abs(fit.q - motion.q)[[skeleton.dof_index[j.name] for j in skeleton.joints
                                                     if j.kind.name == "REVOLUTE"]])
    assert error_deg.max() < 0.5  # issue 13's bound; measured: 2e-5 deg (the C3D stores 32-bit floats)
    assert np.nanmax(fit.distances) < 1e-6  # m: every marker on its measured position
    summary = fit.summary()
    assert summary["flagged_frames"] == 0 and set(summary["markers"]) == set(fit.marker_names)


def test_round_trip_force_plates_reproduce_the_synthetic_forces(lift, recorded):
    from motionspec.motion.forceplates import compare

    skeleton, _, motion, estimate = lift
    _, back = recorded
    summary, columns = compare(skeleton, replace(motion, recording=back.recording, ik=back.ik), estimate)
    assert [p["foot"] for p in summary["plates"]] == ["right", "left"]
    weight = estimate.weight
    for foot in ("right", "left"):
        for key in ("grf.x", "grf.z"):
            assert summary["feet"][foot][key]["rmse"] < 1e-6 * weight  # float32 analogs
            assert summary["feet"][foot][key]["pearson_r"] > 0.999999
        assert summary["feet"][foot]["cop.x"]["rmse"] < 1e-6  # m
    for key in ("grf.x", "grf.z", "grm.y"):
        assert summary["total"][key]["rmse"] < 1e-6 * weight
    assert summary["lumbar"]["rmse"] < 1e-4  # N m: same forces, same lumbar moment
    # ezc3d's own centre of pressure of the right plate is the one computed from its wrench
    plate = back.recording.plates[0]
    loaded = np.isfinite(columns["measured.cop.right.x"])
    assert np.max(np.abs(plate.cop[loaded, 0] - columns["measured.cop.right.x"][loaded])) < 1e-6


def test_the_whole_pipeline_from_c3d_reports_the_filtering_error(lift, recorded):
    """From the C3D the motion is filtered (5 Hz) and differentiated, so the estimate differs from the plates'
    forces (which come from the solve's exact derivatives): reported, and small against the body weight."""
    from motionspec.motion.forceplates import compare
    from motionspec.motion.grf import estimate_grf

    skeleton, load, _, estimate = lift
    _, back = recorded
    summary, _ = compare(skeleton, back, estimate_grf(skeleton, back, load))
    assert summary["total"]["grf.z"]["rmse"] < 0.1 * estimate.weight  # measured: 37 N (5 % BW)
    assert summary["total"]["grf.z"]["pearson_r"] > 0.9
    assert summary["lumbar"]["rmse"] < 20.0  # N m; measured 8.1 N m, rRMSE 4.4 % (paper 004: 13.9 N m, 4.4 %)


def test_the_lumbar_moment_from_forces_carries_the_forces_disagreement(lift):
    """A couple the motion does not need reaches the lumbar joint whole; a force through the joint centre
    adds nothing about it."""
    from motionspec.motion.forceplates import lumbar_from_forces
    from motionspec.skeleton.model import stack

    skeleton, _, motion, estimate = lift
    base = lumbar_from_forces(skeleton, motion, estimate, estimate.total)
    lumbar = estimate.dof_names.index("lumbar")
    assert np.max(np.abs(base - estimate.tau[lumbar])) < 1e-6  # feasible frames: no shortfall
    couple = estimate.total.copy()
    couple[:, 4] += 10.0
    axis_y = skeleton.kinematics(motion.q).axes["lumbar"][1]
    assert np.allclose(lumbar_from_forces(skeleton, motion, estimate, couple) - base, 10.0 * np.asarray(axis_y))
    kin = skeleton.kinematics(motion.q)
    p = stack(kin.bodies["trunk"].p, (motion.n_samples,)).T  # (n, 3) the lumbar joint centre
    through = estimate.total.copy()
    force = np.array([30.0, 0.0, -50.0])
    through[:, :3] += force
    through[:, 3:] += np.cross(p, force)
    assert np.allclose(lumbar_from_forces(skeleton, motion, estimate, through), base, atol=1e-9)


def test_a_c3d_without_the_sets_markers_names_them(lift, tmp_path):
    from motionspec.motion.c3d import read_c3d, write_c3d
    from motionspec.motion.ik import IkError
    from motionspec.motion.source import read_motion

    skeleton, _, motion, _ = lift
    from motionspec.motion.synthetic import marker_trajectories

    names, markers = marker_trajectories(skeleton, motion.q)
    renamed = ["RASI" if n == "asis" else n for n in names]
    keep = [i for i, n in enumerate(names) if n != "hlx_l"]
    path = write_c3d(tmp_path / "bad.c3d", 100.0, [renamed[i] for i in keep], markers[:, keep])
    assert "RASI" in read_c3d(path).labels
    with pytest.raises(IkError, match=r"needs markers the file does not have: asis, hlx_l"):
        read_motion(path, skeleton)


def test_markers_can_be_renamed_or_left_out_and_a_dof_without_markers_is_held_at_zero(lift, tmp_path):
    from motionspec.motion.c3d import write_c3d
    from motionspec.motion.ik import IkError, IkOptions
    from motionspec.motion.source import read_motion
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, _, motion, _ = lift
    names, markers = marker_trajectories(skeleton, motion.q)
    path = write_c3d(tmp_path / "lab.c3d", 100.0, ["RASI" if n == "asis" else n for n in names], markers)
    renamed = read_motion(path, skeleton, ik_options=IkOptions(labels=(("asis", "RASI"), ("tib_r", ""))))
    assert renamed.ik.ok.all() and "tib_r" not in renamed.ik.marker_names and "RASI" in renamed.ik.labels
    assert np.degrees(np.abs(renamed.ik.q - motion.q)).max() < 0.5
    toeless = read_motion(path, skeleton, ik_options=IkOptions(labels=(("asis", "RASI"), ("hlx_r", ""))))
    assert toeless.ik.held == ["mtp_r"] and np.abs(toeless.ik.q[skeleton.dof_index["mtp_r"]]).max() < 1e-12
    others = [i for i, d in enumerate(skeleton.dof_names) if d != "mtp_r"]
    assert np.degrees(np.abs(toeless.ik.q[others] - motion.q[others])).max() < 0.5
    with pytest.raises(IkError, match="loses rank"):  # without the pelvis markers the base is not fixed
        read_motion(path, skeleton, ik_options=IkOptions(labels=(("asis", ""), ("psis", ""), ("c7", ""),
                                                                 ("strn", ""), ("vertex", ""))))
    with pytest.raises(IkError, match=r"asis \(as LASI\)"):
        read_motion(path, skeleton, ik_options=IkOptions(labels=(("asis", "LASI"),)))


def test_frames_where_ik_fails_are_flagged_and_bridged(lift, tmp_path):
    from motionspec.motion.c3d import write_c3d
    from motionspec.motion.source import read_motion
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, _, motion, _ = lift
    names, markers = marker_trajectories(skeleton, motion.q)
    markers[50:53, 3:] = np.nan  # only three markers seen: 6 coordinates for 14 DOFs
    markers[80, names.index("hee_r")] += [0.0, 0.0, 0.2]  # a swapped marker: 20 cm off
    back = read_motion(write_c3d(tmp_path / "gaps.c3d", 100.0, names, markers), skeleton)
    fit = back.ik
    assert list(np.flatnonzero(~fit.ok)) == [50, 51, 52, 80]
    assert "3 of 22 markers seen" in fit.reasons[50] and "RMS marker distance" in fit.reasons[80]
    assert np.isnan(fit.distances[50, 3:]).all()
    good = fit.ok
    assert np.degrees(np.abs(fit.q[:, good] - motion.q[:, good])).max() < 0.5
    assert np.all(np.isfinite(back.q))  # bridged for the filter, still flagged in ik.csv


def test_grf_command_on_a_c3d_writes_the_comparison_and_exits_1_on_missing_markers(lift, recorded, solved_lift,
                                                                                   run_cli, tmp_path):
    import json

    path, _ = recorded
    spec = solved_lift / "spec.resolved.yaml"
    done = run_cli("grf", str(path), "--spec", str(spec), "-o", str(tmp_path / "out"), "--no-plot")
    assert done.returncode == 0, done.stderr
    assert {"ik.csv", "forceplates.csv", "grf.csv"} <= {p.name for p in (tmp_path / "out").iterdir()}
    summary = json.loads((tmp_path / "out" / "grf.json").read_text())
    assert summary["ik"]["flagged_frames"] == 0 and summary["force_plates"]["lumbar"]["rmse"] < 20.0
    assert "force plates: lumbar moment" in done.stdout
    from motionspec.motion.c3d import write_c3d
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, _, motion, _ = lift
    names, markers = marker_trajectories(skeleton, motion.q)
    bad = write_c3d(tmp_path / "bad.c3d", 100.0, names[1:], markers[:, 1:])
    failed = run_cli("grf", str(bad), "--spec", str(spec), "-o", str(tmp_path / "bad"))
    assert failed.returncode == 1 and "asis" in failed.stderr
    no_box = run_cli("grf", str(path), "--spec", str(spec), "-o", str(tmp_path / "auto"), "--hold", "auto")
    assert no_box.returncode == 1 and "labels starting with 'box'" in no_box.stderr


def test_with_marker_noise_the_fit_is_the_least_squares_one(lift):
    """Gaussian noise sigma per coordinate: a least-squares fit of n_dof coordinates to m*d measured ones leaves
    a mean squared marker distance of d sigma^2 (1 - n_dof / (m d)) (the fitted DOFs absorb their share)."""
    from motionspec.motion.ik import solve_ik
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, _, motion, _ = lift
    names, markers = marker_trajectories(skeleton, motion.q)
    sigma = 0.002
    noisy = markers + np.random.default_rng(1).normal(scale=sigma, size=markers.shape)
    fit = solve_ik(skeleton, motion.time, noisy, names)
    assert fit.ok.all()
    m, d = len(names), 2
    expected = d * sigma ** 2 * (1.0 - skeleton.n_dof / (m * d))
    assert np.mean(fit.distances ** 2) == pytest.approx(expected, rel=0.08)  # measured: 1.17 sigma RMS
    error = np.degrees(np.sqrt(np.mean((fit.q - motion.q) ** 2, axis=1)))[skeleton.dof_index["knee_r"]]
    assert error < 1.0  # deg RMS; measured 0.4 (the toe joint, one marker 5 cm away: 3.7)


def test_load_phases_from_the_hand_load_distance():
    """Pre-grip (hands on the resting load), transfer (carried), post-deposit, return (hands away)."""
    from motionspec.motion.phases import detect_phases

    t = np.arange(100) * 0.01
    grip = np.zeros((100, 3))
    load = np.zeros((100, 3))
    grip[:, 0] = np.clip((t - 0.1) / 0.1, 0.0, 1.0)  # the hands come to the load at x = 1 by 0.2 s
    load[:, 0] = 1.0 + 0.05
    rise = np.clip((t - 0.3) / 0.3, 0.0, 1.0) * 0.25  # carried up by 0.25 m between 0.3 and 0.6 s
    load[:, 2] = rise
    grip[:, 2] = np.where(t >= 0.2, rise, 0.0)
    grip[t > 0.8, 0] = 0.5  # and leave it at 0.8 s
    phases = detect_phases(t, grip, load)
    # in the hands from 0.20 s (within 3 cm of the closest 5 cm); lifted 1 cm at 0.312 s, 1 cm below the top
    # at 0.588 s; hands away after 0.80 s
    assert phases.windows("pre-grip") == ((0.2, 0.31),) and phases.windows("transfer") == ((0.32, 0.58),)
    assert phases.windows("post-deposit") == ((0.59, 0.8),)
    assert phases.windows("return") == ((0.0, 0.19), (0.81, 0.99))


def test_hold_auto_detects_the_transfer_from_the_load_markers_of_a_c3d(lift, tmp_path):
    """The lift with 0.2 s of pre-grip before it (the box resting, the hands on it), 0.2 s of post-deposit and a
    return (the arm swings away); box markers from the load's position; the C3D is fitted and the transfer found."""
    from motionspec.motion.c3d import write_c3d
    from motionspec.motion.phases import phases_of_recording
    from motionspec.motion.source import read_motion
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, load, motion, _ = lift
    kin = skeleton.kinematics(motion.q)
    centre = np.array([np.broadcast_to(np.asarray(c, dtype=float), (motion.n_samples,))
                       for c in load.state(kin).p]).T
    still = 20
    away = np.linspace(0.0, 1.0, 30)
    shoulder = skeleton.dof_index["shoulder"]
    back = np.tile(motion.q[:, -1:], (1, 30))
    back[shoulder] -= 0.6 * away  # the arm swings back off the box
    q = np.hstack([np.tile(motion.q[:, :1], (1, still)), motion.q, np.tile(motion.q[:, -1:], (1, still)), back])
    box = np.vstack([np.tile(centre[:1], (still, 1)), centre, np.tile(centre[-1:], (still + 30, 1))])
    names, markers = marker_trajectories(skeleton, q)
    box_markers = np.stack([box + [0.1, 0.0, 0.1], box + [-0.1, 0.0, 0.1]], axis=1)
    path = write_c3d(tmp_path / "cycle.c3d", 100.0, [*names, "box1", "box2"], np.concatenate([markers, box_markers],
                                                                                          axis=1))
    moved = read_motion(path, skeleton)
    phases = phases_of_recording(skeleton, moved, "box")
    (start, end), = phases.windows("transfer")
    moving = np.flatnonzero(np.linalg.norm(box - box[0], axis=1) > 0.01)
    assert start == pytest.approx(moving[0] / 100.0, abs=0.011)
    assert end == pytest.approx(np.flatnonzero(np.linalg.norm(box - box[-1], axis=1) > 0.01)[-1] / 100.0, abs=0.011)
    assert phases.windows("pre-grip")[0][0] == 0.0 and phases.windows("return")[-1][1] == pytest.approx(
        (q.shape[1] - 1) / 100.0)


def test_ik_keeps_the_joint_limits(lift):
    """Markers of a knee bent beyond its range (hyperextended 20 deg; the range ends at -10 deg) are fitted at the
    limit, the other coordinates still close, and the frame flagged by its residual when it exceeds the
    tolerance."""
    from motionspec.motion.ik import IkOptions, solve_ik
    from motionspec.motion.synthetic import marker_trajectories

    skeleton, _, motion, _ = lift
    q = motion.q[:, :5].copy()
    knee = skeleton.dof_index["knee_r"]
    q[knee] = np.radians(-20.0)
    names, markers = marker_trajectories(skeleton, q)
    fit = solve_ik(skeleton, motion.time[:5], markers, names, IkOptions(tolerance=0.005))
    low = skeleton.joint("knee_r").limits[0]
    assert np.allclose(fit.q[knee], low, atol=1e-9)
    assert np.all(fit.q >= np.array([j.limits[0] for j in skeleton.joints])[:, None] - 1e-12)
    assert not fit.ok.any() and "above the tolerance" in fit.reasons[0]


def test_a_foot_off_the_plates_is_left_out_of_the_comparison(lift, recorded):
    """A plate no foot stands on is given to none; the foot without a plate is not compared, nor the totals
    (its force is not measured), instead of counting it as zero."""
    import copy

    from motionspec.motion.forceplates import compare

    skeleton, _, motion, estimate = lift
    _, back = recorded
    moved = copy.deepcopy(back.recording)
    moved.plates[1].corners = moved.plates[1].corners + [2.0, 0.0, 0.0]  # 2 m ahead of the left foot
    summary, _ = compare(skeleton, replace(motion, recording=moved, ik=back.ik), estimate)
    assert [p["foot"] for p in summary["plates"]] == ["right", None]
    assert set(summary["feet"]) == {"right"} and summary["frames_seen"] == {"right": 121, "left": 0}
    assert summary["total"]["grf.z"]["rmse"] is None and summary["lumbar"]["samples"] == 0


def test_a_lab_with_y_up_is_turned_into_the_models_frame(lift, recorded, solved_lift, run_cli, tmp_path):
    """``--vertical y``: the same recording written in a lab with x forward, y up, z to the right gives the same
    fit and the same estimate; read as z up it fails naming the option; it is refused for coordinate tables."""
    from motionspec.motion.c3d import read_c3d, world_from_lab
    from motionspec.motion.synthetic import write_recording
    from motionspec.results.trajectory import read_csv

    skeleton, _, motion, estimate = lift
    rotation = world_from_lab("y")
    assert np.linalg.det(rotation) == pytest.approx(1.0) and np.allclose(rotation @ rotation.T, np.eye(3))
    path, _ = recorded
    lab = write_recording(tmp_path / "lab_y.c3d", skeleton, motion, estimate, vertical="y")
    world, raw = read_c3d(path), read_c3d(lab)  # raw: the y-up file's own axes
    np.testing.assert_allclose(raw.markers[..., 1], world.markers[..., 2], atol=1e-6)  # up is the lab's y
    np.testing.assert_allclose(raw.markers[..., 2], -world.markers[..., 1], atol=1e-6)  # its z to the right
    turned = read_c3d(lab, "y")
    np.testing.assert_allclose(turned.markers, world.markers, atol=1e-9)
    for a, b in zip(turned.plates, world.plates):
        np.testing.assert_allclose(a.force, b.force, atol=1e-6)
        np.testing.assert_allclose(a.moment, b.moment, atol=1e-6)
        np.testing.assert_allclose(a.corners, b.corners, atol=1e-9)
    spec = solved_lift / "spec.resolved.yaml"
    done = run_cli("grf", str(lab), "--spec", str(spec), "--vertical", "y", "-o", str(tmp_path / "y"), "--no-plot")
    assert done.returncode == 0, done.stderr
    plain = run_cli("grf", str(path), "--spec", str(spec), "-o", str(tmp_path / "z"), "--no-plot")
    assert plain.returncode == 0, plain.stderr
    a, b = read_csv(tmp_path / "y" / "grf.csv"), read_csv(tmp_path / "z" / "grf.csv")
    for name in ("grf.z", "grf.x", "grm.y", "tau.lumbar"):
        np.testing.assert_allclose(a[name], b[name], atol=1e-6 * estimate.weight, err_msg=name)
    wrong = run_cli("grf", str(lab), "--spec", str(spec), "-o", str(tmp_path / "wrong"))
    assert wrong.returncode == 1 and "--vertical y" in wrong.stderr
    table = run_cli("grf", str(solved_lift / "phases" / "lift" / "trajectory.csv"), "--spec", str(spec),
                    "--vertical", "y", "-o", str(tmp_path / "table"))
    assert table.returncode == 1 and "C3D marker and force-plate data only" in table.stderr
    assert run_cli("grf", str(lab), "--spec", str(spec), "--vertical", "x").returncode == 2
