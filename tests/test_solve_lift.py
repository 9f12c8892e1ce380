"""End to end: 'motionspec solve specs/lift_2d.yaml' and the physical consistency of what it writes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SPECS
from contact_physics import assert_contact_physics, contact_bodies, mujoco_torques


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
    # 14 DOF x 6 control points (the paper's 4 cannot rest at both ends) + the contact forces: 2 support points
    # x 2 friction-pyramid edges of each of the four contact bodies at 21 nodes
    assert phase["n_variables"] == 84 + 4 * 4 * 21
    assert phase["iterations"] > 0 and phase["objective"] > 0
    assert set(phase["wall_time_s"]) == {"initial_guess", "build", "derivative_setup", "solve", "total"}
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


def test_torques_match_mujoco_with_each_foot_carrying_its_own_reaction(solved):
    """tau.* = MuJoCo's inverse dynamics minus J^T of the box's and each contact body's reported wrench."""
    mujoco = pytest.importorskip("mujoco")
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    _, _, table, _ = solved
    task = load_spec(SPECS / "lift_2d.yaml")
    lift_skeleton = build_skeleton(task.skeleton)
    box = build_load(task.load, lift_skeleton)
    # the body alone: the level-held box enters as the external force it exerts (the export's box on a hinge
    # would be a 15th DOF; tests/test_exports.py checks that model against ours)
    model = mujoco.MjModel.from_xml_string(lift_skeleton.to_mjcf([]))
    data = mujoco.MjData(model)
    dofs = lift_skeleton.dof_names
    for i in range(0, len(table["time"]), 7):
        expected = mujoco_torques(model, data, table, i, dofs, box, lift_skeleton.gravity)
        ours = np.array([table[f"tau.{d}"][i] for d in dofs])
        np.testing.assert_allclose(ours, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
        assert np.abs(ours[:3]).max() < 1e-6  # the floating base residual is carried by the feet


def test_every_foot_obeys_contact_physics_at_every_sample(solved):
    """Unilateral, within friction, centre of pressure inside its own heel-ball or ball-toe support."""
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    _, _, table, _ = solved
    skeleton = build_skeleton(load_spec(SPECS / "lift_2d.yaml").skeleton)
    assert contact_bodies(table) == ["forefoot_l", "forefoot_r", "hindfoot_l", "hindfoot_r"]
    assert_contact_physics(table, skeleton, mu=0.5)
    weight = skeleton.total_mass * skeleton.gravity
    assert table["grf.forefoot_r.z"].max() > 0.05 * weight  # the forefoot carries load (its moment about the
    # toe joint is in tau.mtp_r, which the MuJoCo test checks; with its centre of pressure near the ball it is small)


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
    """Every revolute DOF within 10 deg of the posture the spec computes by inverse kinematics."""
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    _, _, table, _ = solved
    task = load_spec(SPECS / "lift_2d.yaml")
    sk = build_skeleton(task.skeleton)
    load = build_load(task.load, sk)
    postures = [t for t in task.phases["lift"].constraints if t.name == "posture"]
    assert [t.params.at for t in postures] == ["start", "end"]
    for term, i in zip(postures, (0, -1)):
        for dof, (target, tolerance) in term.plugin().targets(sk, load).items():
            assert abs(table[f"q.{dof}"][i] - target) <= tolerance + 1e-6, dof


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
