"""End to end: 'motionspec solve specs/lift_2d.yaml' and the physical consistency of what it writes."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS


@pytest.fixture(scope="module")
def solved(tmp_path_factory, run_cli):
    out = tmp_path_factory.mktemp("lift") / "out"
    cache = tmp_path_factory.mktemp("cache")
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), env={"MOTIONSPEC_CACHE_DIR": str(cache)})
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    from motionspec.results.trajectory import read_csv

    table = read_csv(out / "phases" / "lift" / "trajectory.csv")
    return out, summary, table, result


def test_summary_reports_an_optimal_solve(solved):
    _, summary, _, result = solved
    assert summary["status"] == "optimal"
    (phase,) = summary["phases"]
    assert phase["name"] == "lift" and phase["status"] == "optimal"
    assert phase["n_variables"] == 84  # 14 DOF x 6 control points (the paper's 4 cannot rest at both ends)
    assert phase["iterations"] > 0 and phase["objective"] > 0
    assert set(phase["wall_time_s"]) == {"build", "derivative_setup", "solve", "total"}
    assert phase["costs"]["torque_squared"]["value"] == pytest.approx(phase["objective"], rel=1e-9)
    assert phase["reference"]["design_variables"] == 56
    assert summary["total_wall_time_s"] > 0
    assert "iter" in result.stdout and "optimal" in result.stdout


def test_every_constraint_holds(solved):
    out, _, _, _ = solved
    lines = (out / "phases" / "lift" / "constraints.csv").read_text().splitlines()[1:]
    worst = max(float(line.rsplit(",", 1)[1]) for line in lines)
    assert len(lines) > 500
    assert worst < 1e-6


def _row(table, prefix, names, i):
    return np.array([table[f"{prefix}{n}"][i] for n in names])


def test_torques_match_mujoco_with_the_ground_reaction_at_the_feet(solved):
    """tau.* = MuJoCo's inverse dynamics minus J^T of half the ground reaction on each hind-foot at the ZMP."""
    mujoco = pytest.importorskip("mujoco")
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    _, _, table, _ = solved
    task = load_spec(SPECS / "lift_2d.yaml")
    lift_skeleton = build_skeleton(task.skeleton)
    box = build_load(task.load, lift_skeleton)
    model = mujoco.MjModel.from_xml_string(lift_skeleton.to_mjcf([box]))
    data = mujoco.MjData(model)
    dofs = lift_skeleton.dof_names
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for i in range(0, len(table["time"]), 7):
        data.qpos[:], data.qvel[:], data.qacc[:] = (_row(table, p, dofs, i) for p in ("q.", "qd.", "qdd."))
        mujoco.mj_inverse(model, data)
        force = np.array([table[f"grf.{a}"][i] for a in "xyz"])
        moment = np.array([table[f"grm.{a}"][i] for a in "xyz"])
        zmp = np.array([table["zmp.x"][i], table["zmp.y"][i], 0.0])
        free = moment - np.cross(zmp, force)
        expected = data.qfrc_inverse.copy()
        # the box is held level: its weight and inertial force act at its centre on the forearm-hand
        box_force = -box.mass * (np.array([table[f"box.a{a}"][i] for a in "xyz"]) - [0.0, 0.0, -lift_skeleton.gravity])
        box_centre = np.array([table[f"box.{a}"][i] for a in "xyz"])
        mujoco.mj_jac(model, data, jacp, jacr, box_centre, model.body(box.body).id)
        expected -= jacp.T @ box_force
        for foot in ("hindfoot_r", "hindfoot_l"):
            mujoco.mj_jac(model, data, jacp, jacr, zmp, model.body(foot).id)
            expected -= jacp.T @ (0.5 * force) + jacr.T @ (0.5 * np.array([0.0, 0.0, free[2]]))
        ours = _row(table, "tau.", dofs, i)
        np.testing.assert_allclose(ours, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
        assert np.abs(ours[:3]).max() < 1e-6  # the floating base residual is carried by the feet


def test_feet_stay_on_the_floor_and_the_zmp_under_them(solved):
    _, _, table, _ = solved
    for side in "rl":
        for point, x in ((f"heel_{side}", -0.0613), (f"ball_{side}", 0.1334)):
            assert np.abs(table[f"{point}.x"] - x).max() < 0.01  # 2 mm band at the nodes, spline in between
            assert np.abs(table[f"{point}.z"]).max() < 0.01
    assert (table["zmp.x"] >= table["heel_r.x"] - 0.01).all()
    assert (table["zmp.x"] <= table["toe_r.x"] + 0.01).all()
    assert (table["grf.z"] > 0).all()


def test_start_and_end_postures_within_tolerance(solved):
    _, _, table, _ = solved
    start = {"lumbar": 42, "hip_r": 104, "knee_r": 87, "elbow": 15}  # specs/lift_2d.yaml
    end = {"lumbar": 8, "hip_r": 2, "knee_r": 4, "elbow": 67}
    for values, i in ((start, 0), (end, -1)):
        for dof, deg in values.items():
            assert abs(math.degrees(table[f"q.{dof}"][i]) - deg) <= 10.0 + 1e-6


def test_box_rises_from_the_floor(solved):
    _, _, table, _ = solved
    assert table["box.z"][0] < 0.2 and table["box.z"][-1] > 0.8
    assert table["time"][-1] == pytest.approx(1.2)


def test_resolved_spec_is_a_valid_spec(solved):
    from motionspec.spec.loader import load_spec

    out, _, _, _ = solved
    task = load_spec(out / "spec.resolved.yaml")
    assert task.phases["lift"].nodes == 21


def test_existing_output_is_not_overwritten(solved, run_cli):
    out, _, _, _ = solved
    again = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out))
    assert again.returncode == 1
    assert "--overwrite" in again.stderr
