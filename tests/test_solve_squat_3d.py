"""End to end in 3D: 'motionspec solve specs/squat_3d.yaml' (spatial-40dof) and the physics of what it writes.

About a minute on a quiet 2-core machine (derivative generation ~12 s, ~0.3 s per IPOPT iteration).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS
from contact_physics import contact_bodies, mujoco_torques

pytestmark = pytest.mark.slow
SPEC = SPECS / "squat_3d.yaml"
MU = 0.5


@pytest.fixture(scope="module")
def solved_dir(tmp_path_factory, run_cli):
    """The results directory of the squat, solved with the ground reactions estimated after it (``analysis``)."""
    out = tmp_path_factory.mktemp("squat3d") / "out"
    cache = tmp_path_factory.mktemp("cache")
    result = run_cli("solve", str(SPEC), "-o", str(out), "--set", "analysis={grf: {}}",
                     env={"MOTIONSPEC_CACHE_DIR": str(cache)})
    assert result.returncode == 0, result.stdout + result.stderr
    return out


@pytest.fixture(scope="module")
def solved(solved_dir):
    from motionspec.results.trajectory import read_csv
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    summary = json.loads((solved_dir / "summary.json").read_text())
    table = read_csv(solved_dir / "phases" / "squat" / "trajectory.csv")
    return summary, table, build_skeleton(load_spec(SPEC).skeleton)


def test_the_analysis_step_estimates_the_3d_ground_reaction_of_the_solved_squat(solved, solved_dir):
    """``analysis: {grf: {}}`` on a 3D solve (docs/grf.md, "After a solve"): the estimate from the motion alone
    carries the six-component wrench the solve found, at every frame (the split between the feet is not unique)."""
    summary, table, _ = solved
    entry = summary["analysis"]["grf"]
    assert entry["status"] == "ok" and "grf/grf.csv" in summary["files"] and entry["infeasible_frames"] == 0
    from motionspec.results.trajectory import read_csv

    grf = read_csv(solved_dir / "grf" / "grf.csv")
    scale = max(np.abs(table["grf.z"]).max(), 1.0)
    for name in ("grf.x", "grf.y", "grf.z", "grm.x", "grm.y", "grm.z"):
        np.testing.assert_allclose(grf[name], table[name], atol=1e-6 * scale, err_msg=name)
    for side in "rl":  # each foot in its own contact: the estimate loads both
        assert np.all(grf[f"grf.rearfoot_{side}.z"] + grf[f"grf.forefoot_{side}.z"] > 0.2 * scale)


def test_solves_optimal_and_bends_the_knees(solved):
    summary, table, _ = solved
    (phase,) = summary["phases"]
    assert summary["status"] == "optimal" and phase["status"] == "optimal"
    assert phase["max_constraint_violation"] < 1e-6
    for side in "rl":
        assert abs(table[f"q.knee_flexion_{side}"][0]) <= math.radians(1.0) + 1e-6
        assert abs(table[f"q.knee_flexion_{side}"][-1] - math.radians(40.0)) <= math.radians(2.0) + 1e-6


def test_torques_match_mujoco_with_each_foot_body_carrying_its_own_reaction(solved):
    mujoco = pytest.importorskip("mujoco")
    _, table, sk = solved
    model = mujoco.MjModel.from_xml_string(sk.to_mjcf())
    data = mujoco.MjData(model)
    for i in range(0, len(table["time"]), 10):
        expected = mujoco_torques(model, data, table, i, sk.dof_names, gravity=sk.gravity)
        ours = np.array([table[f"tau.{d}"][i] for d in sk.dof_names])
        np.testing.assert_allclose(ours, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
        assert np.abs(ours[:6]).max() < 1e-6  # the six-DOF base residual is carried by the feet


def test_every_foot_body_pushes_within_friction_with_its_pressure_centre_in_its_polygon(solved):
    _, table, sk = solved
    weight = sk.total_mass * sk.gravity
    bodies = contact_bodies(table)
    assert bodies == ["forefoot_l", "forefoot_r", "rearfoot_l", "rearfoot_r"]
    for axis in "xyz":
        total = sum(table[f"grf.{b}.{axis}"] for b in bodies)
        np.testing.assert_allclose(total, table[f"grf.{axis}"], atol=1e-6 * weight)
    for body in bodies:
        f = np.array([table[f"grf.{body}.{a}"] for a in "xyz"])
        assert f[2].min() > -1e-4 * weight, body
        loaded = f[2] > 0.01 * weight
        assert (np.abs(f[:2, loaded]) <= (MU + 0.01) * f[2, loaded]).all(), body  # inside the friction pyramid
        corners = np.array([[table[f"{p}.{a}"] for a in "xy"] for p in sk.roles.support_of(body)])  # (n, 2, samples)
        cop = np.array([table[f"cop.{body}.{a}"] for a in "xy"])
        for k in np.flatnonzero(loaded):  # left of every counter-clockwise edge (5 mm tolerance)
            c = corners[:, :, k]
            edges = np.roll(c, -1, axis=0) - c
            rel = cop[:, k] - c
            cross = (edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]) / np.linalg.norm(edges, axis=1)
            assert cross.min() > -0.005, (body, k, cross.min())


def test_no_net_vertical_impulse_and_a_symmetric_motion(solved):
    _, table, sk = solved
    weight = sk.total_mass * sk.gravity
    # at rest at both ends: the vertical impulse of floor and gravity is zero (trapezoid on the output grid)
    t, fz = np.asarray(table["time"]), np.asarray(table["grf.z"])
    impulse = float(np.sum(0.5 * (fz[1:] + fz[:-1]) * np.diff(t)))
    assert impulse == pytest.approx(weight * (t[-1] - t[0]), rel=1e-4)
    for body in ("rearfoot", "forefoot"):  # a symmetric task on a symmetric model: both feet alike
        np.testing.assert_allclose(table[f"grf.{body}_r.z"], table[f"grf.{body}_l.z"], atol=1e-3 * weight)
    assert np.abs(table["q.pelvis_ty"]).max() < 1e-6


def test_the_feet_stay_where_they_stand(solved):
    """Flat and still: every sole corner of both feet within a few millimetres of its standing position
    (forward, sideways and height) over the whole squat, between the nodes too."""
    from motionspec.skeleton.landmarks import point_positions, standing_pose

    _, table, sk = solved
    standing = point_positions(sk, standing_pose(sk))
    for side in ("r", "l"):
        for name in (f"heel_lateral_{side}", f"heel_medial_{side}", f"ball_lateral_{side}", f"ball_medial_{side}"):
            for i, axis in enumerate("xyz"):
                drift = np.abs(np.asarray(table[f"{name}.{axis}"]) - standing[name][i]).max()
                assert drift < 0.01, (name, axis, drift)


def test_dynamic_strength_compiles_on_the_3d_model_and_holds_on_the_squat(solved):
    """spatial-40dof's dynamic strength (skeleton.strength): the ``dynamic_strength`` rows compile on the
    squat task and equal (tau - S) / P evaluated from the motion at the nodes; on the solved squat every
    torque is within its surface (a slow 40-degree knee bend needs a small share of it)."""
    from motionspec.builtin.constraints.dynamic_strength import DynamicStrength
    from motionspec.compile.problem import build_problem
    from motionspec.compile.sampling import trajectory_table
    from motionspec.results.ergonomics import dynamic_limits, strength_percent
    from motionspec.spec.loader import load_spec_text

    text = SPEC.read_text().replace("      - name: torque_limits\n",
                                    "      - name: torque_limits\n      - name: dynamic_strength\n")
    problem = build_problem(load_spec_text(text), "squat")
    term = DynamicStrength(DynamicStrength.Params())
    dofs = term.dofs(problem.skeleton)
    assert len(dofs) == 2 + 2 * 9 and "knee_flexion_r" in dofs and "hip_abduction_r" not in dofs
    ctx = problem.numeric_context(problem.x0)
    rows = {r.label: r for r in term.rows(ctx)}
    nodes = trajectory_table(problem, problem.x0, np.asarray(ctx.s, dtype=float))  # q, q-dot at the nodes
    limits = dynamic_limits(nodes, problem.skeleton, dofs)
    for dof in dofs:
        peak = problem.skeleton.joint(dof).strength.strongest
        for k in range(ctx.n_nodes):
            tau = float(ctx.tau(k, dof))  # the model's torque (the table's projects the contact wrenches)
            assert rows[f"{dof}@{k}:upper"].expr == pytest.approx((tau - limits[dof][1][k]) / peak, abs=1e-9)
            assert rows[f"{dof}@{k}:lower"].expr == pytest.approx((tau - limits[dof][0][k]) / peak, abs=1e-9)

    _, table, sk = solved
    limits = dynamic_limits(table, sk, dofs)
    percent = {dof: strength_percent(table[f"tau.{dof}"], limits[dof]) for dof in dofs}
    worst = max(dofs, key=lambda d: np.nanmax(percent[d]))
    assert np.nanmax(percent[worst]) < 100.0, worst
    assert np.nanmax(percent["knee_flexion_r"]) > 1.0  # the knees do work


def test_snapshots_show_the_squat_from_the_side_and_from_the_front(solved_dir):
    """The snapshot figure of the solved 3D squat: sagittal (x-z), frontal (y-z) and top (x-y) rows of the
    same instants; each foot's contact polygons are drawn through their corners' positions in trajectory.csv."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from motionspec.results.figures import build_figures, load_motion

    motion = load_motion(solved_dir)
    figures = build_figures(motion)
    try:
        panels = [ax for ax in figures["snapshots"].axes if ax.get_label().startswith("snapshots:")
                  and ax.get_label() != "snapshots:time"]
        rows = {view: [ax for ax in panels if ax.get_label().startswith(f"snapshots:{view}:t=")]
                for view in ("sagittal", "frontal", "top")}
        assert [len(r) for r in rows.values()] == [6, 6, 6] and len(panels) == 18
        table, sk = motion.table, motion.skeleton
        for view, (across, up) in (("sagittal", "xz"), ("frontal", "yz"), ("top", "xy")):
            for ax in rows[view]:
                i = int(np.argmin(np.abs(table["time"] - float(ax.get_label().split("=")[1]))))
                lines = [np.column_stack([ln.get_xdata(), ln.get_ydata()]) for ln in ax.get_lines()
                         if ln.get_transform() == ax.transData]
                for foot in sk.roles.feet:
                    for support in foot.supports:
                        corners = np.array([[table[f"{p}.{across}"][i], table[f"{p}.{up}"][i]] for p in support])
                        assert any(len(e) == len(support) + 1 and np.allclose(e[:-1], corners, atol=1e-6)
                                   for e in lines), (view, support)
                        x0, x1 = ax.get_xlim()
                        assert x0 < corners[:, 0].min() and corners[:, 0].max() < x1
    finally:
        for fig in figures.values():
            plt.close(fig)
