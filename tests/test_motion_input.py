"""Motions read from a results directory, a trajectory CSV and an OpenSim .mot; filtering and derivatives."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def lift(solved_lift):
    from motionspec.motion.source import spec_of
    from motionspec.results.trajectory import read_csv
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(spec_of(solved_lift))
    return build_skeleton(task.skeleton), read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")


def test_a_results_directory_gives_its_trajectory_and_exact_derivatives(solved_lift, lift):
    from motionspec.motion.source import read_motion

    skeleton, table = lift
    motion = read_motion(solved_lift, skeleton)
    assert motion.dof_names == tuple(skeleton.dof_names)
    for kind, values in (("q", motion.q), ("qd", motion.qd), ("qdd", motion.qdd)):
        expected = np.array([table[f"{kind}.{d}"] for d in skeleton.dof_names])
        np.testing.assert_array_equal(values, expected)
    assert motion.derivatives == "as written in the file"


def test_a_mot_file_in_degrees_reads_back_to_the_same_coordinates(tmp_path, lift):
    from motionspec.motion.filtering import FilterOptions
    from motionspec.motion.mot import mot_text
    from motionspec.motion.source import read_motion
    from motionspec.skeleton.model import JointKind

    skeleton, table = lift
    columns = {j.name: np.degrees(table[f"q.{j.name}"]) if j.kind is JointKind.REVOLUTE else table[f"q.{j.name}"]
               for j in skeleton.joints}
    path = tmp_path / "lift.mot"
    path.write_text(mot_text(table["time"], columns, in_degrees=True))
    motion = read_motion(path, skeleton, FilterOptions(cutoff_hz=None))
    q = np.array([table[f"q.{d}"] for d in skeleton.dof_names])
    np.testing.assert_allclose(motion.q, q, rtol=0, atol=1e-12)
    assert "central differences" in motion.derivatives and "not filtered" in motion.derivatives
    # finite differences of the 100 Hz samples against the spline derivatives of the prediction
    qd = np.array([table[f"qd.{d}"] for d in skeleton.dof_names])
    assert np.max(np.abs(motion.qd - qd)) < 0.02 * np.max(np.abs(qd))


def test_unknown_and_missing_mot_coordinates_are_named(tmp_path, lift):
    from motionspec.motion.mot import mot_text
    from motionspec.motion.source import MotionError, read_motion

    skeleton, table = lift
    columns = {d: table[f"q.{d}"] for d in skeleton.dof_names}
    columns["knee_angle_r"] = columns.pop("knee_r")
    path = tmp_path / "other_model.mot"
    path.write_text(mot_text(table["time"], columns, in_degrees=False))
    with pytest.raises(MotionError, match="knee_angle_r"):
        read_motion(path, skeleton)
    del columns["knee_angle_r"]
    path.write_text(mot_text(table["time"], columns, in_degrees=False))
    with pytest.raises(MotionError, match="no column for the DOFs knee_r"):
        read_motion(path, skeleton)


def test_a_mot_file_without_a_header_or_with_a_short_table_is_refused(tmp_path, lift):
    from motionspec.motion.source import MotionError, read_motion

    skeleton, _ = lift
    path = tmp_path / "bad.mot"
    path.write_text("time\tknee_r\n0\t1\n")
    with pytest.raises(MotionError, match="endheader"):
        read_motion(path, skeleton)
    path.write_text("x\nnRows=5\nendheader\ntime\tknee_r\n0\t1\n")
    with pytest.raises(MotionError, match="nRows=5"):
        read_motion(path, skeleton)
    with pytest.raises(MotionError, match="no such file"):
        read_motion(tmp_path / "absent.mot", skeleton)


def test_the_filter_has_no_lag_and_removes_noise_above_the_cutoff():
    from motionspec.motion.filtering import FilterOptions, derivatives, lowpass

    rate = 200.0
    t = np.arange(0.0, 4.0, 1.0 / rate)
    clean = np.sin(2 * np.pi * 1.0 * t)
    noisy = clean + 0.05 * np.sin(2 * np.pi * 30.0 * t)
    smooth = lowpass(noisy[None, :], rate, FilterOptions(5.0, 4))[0]
    inner = slice(100, -100)  # away from the ends
    assert np.max(np.abs(smooth - clean)[inner]) < 2e-3  # 30 Hz gone, 1 Hz kept, no phase shift
    qd, qdd = derivatives(smooth, t)
    assert np.max(np.abs(qdd - (-(2 * np.pi) ** 2 * clean))[inner]) < 0.02 * (2 * np.pi) ** 2
    unfiltered_qdd = derivatives(noisy, t)[1]
    assert np.max(np.abs(unfiltered_qdd - (-(2 * np.pi) ** 2 * clean))[inner]) > 10 * (2 * np.pi) ** 2


def test_bad_sampling_and_bad_cutoffs_are_clear_errors():
    from motionspec.motion.filtering import FilterOptions, SignalError, lowpass, sample_rate

    with pytest.raises(SignalError, match="not uniform"):
        sample_rate(np.array([0.0, 0.01, 0.03, 0.04]))
    with pytest.raises(SignalError, match="Nyquist"):
        lowpass(np.zeros((1, 100)), 100.0, FilterOptions(60.0, 4))
    with pytest.raises(SignalError, match="too few"):
        lowpass(np.zeros((1, 10)), 100.0, FilterOptions(5.0, 4))
