"""The phase graph: solve order, edge parity, both strategies on a small two-phase task, plots."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SPECS

TWO_PHASES = (SPECS / "lift_2d.yaml").read_text().replace("\nsolver:", """
  hold:
    description: stand still holding the box
    duration: 0.8 s
    transcription: {bspline: {control_points: 6}}
    nodes: 7
    ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]
    costs: [{name: torque_squared}]
    constraints:
      - name: foot_contact
        params:
          targets: [{point: heel_r, x: heel_x}, {point: ball_r, x: ball_x},
                    {point: heel_l, x: heel_x}, {point: ball_l, x: ball_x}]
          tolerance: 5 mm   # the lift may end its feet anywhere in its own 2 mm band
      - {name: zmp_in_support, params: {rear: heel_r, front: toe_r}}
graph:
  edges:
    - {from: lift.end, to: hold.start}
  timeline: [lift, hold]
solver:""").replace("nodes: 21", "nodes: 9")


@pytest.fixture(scope="module")
def two_phase_spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("graph") / "two.yaml"
    path.write_text(TWO_PHASES)
    return path


def test_solve_order_and_parity():
    from motionspec.graph.model import PhaseGraph
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / "box_delivery_2d.yaml")
    graph = PhaseGraph.from_task(task)
    assert graph.order == ["lift", "carry", "transition_1", "unload", "transition_2"]
    assert [(s.phase, s.mirrored) for s in graph.timeline if s.phase == "carry"] == [
        ("carry", False), ("carry", True), ("carry", False)]
    into_t2 = {e.source: e for e in graph.edges_into("transition_2")}
    assert into_t2["carry"].mirror is False  # three steps: the last one is not mirrored
    even = load_spec(SPECS / "box_delivery_2d.yaml", ["graph.timeline[2].repeat=2"])
    assert {e.source: e for e in PhaseGraph.from_task(even).edges_into("transition_2")}["carry"].mirror is True


@pytest.mark.parametrize("strategy", ["sequential", "simultaneous"])
def test_both_strategies_join_the_phases(run_cli, tmp_path, two_phase_spec, strategy):
    out = tmp_path / strategy
    result = run_cli("solve", str(two_phase_spec), "-o", str(out), "-q", "--no-cache",
                     "--set", f"solve.strategy={strategy}")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["strategy"] == strategy and summary["status"] == "optimal"
    (seam,) = summary["seams"]
    assert seam["max_jump"]["q"] < 1e-6 and seam["max_jump"]["qd"] < 1e-6
    if strategy == "simultaneous":
        assert seam["max_jump"]["qdd"] < 1e-6  # acceleration continuity is imposed
    lines = (out / "trajectory.csv").read_text().splitlines()
    assert lines[0].startswith("phase,time,percent,q.pelvis_tx")
    assert {line.split(",", 1)[0] for line in lines[1:]} == {"lift", "hold"}


def test_plots_are_written_and_not_blank(run_cli, tmp_path, two_phase_spec):
    import matplotlib.image as mpimg

    out = tmp_path / "out"
    assert run_cli("solve", str(two_phase_spec), "-o", str(out), "-q", "--no-cache").returncode == 0
    result = run_cli("plot", str(out))
    assert result.returncode == 0, result.stderr
    for name in ("joint_angles", "joint_torques", "snapshots", "ground_reaction"):
        png = out / "plots" / f"{name}.png"
        svg = out / "plots" / f"{name}.svg"
        assert png.stat().st_size > 10_000 and svg.stat().st_size > 5_000
        image = mpimg.imread(png)
        assert np.std(image[..., :3]) > 0.02  # something is drawn


def test_plot_refuses_a_directory_without_results(run_cli, tmp_path):
    result = run_cli("plot", str(tmp_path))
    assert result.returncode == 1 and "no summary.json" in result.stderr


def test_simultaneous_route_reuses_its_derivatives_from_the_cache(run_cli, tmp_path, two_phase_spec):
    """Issue 11: the one NLP's functions and initial guess are stored once and reused (no Pyomo model built);
    the reused run solves the same problem to the same solution, and a change of structure is a miss."""
    env = {"MOTIONSPEC_CACHE_DIR": str(tmp_path / "cache")}
    args = ["--set", "solve.strategy=simultaneous"]

    def solve(name, *more):
        out = tmp_path / name
        result = run_cli("solve", str(two_phase_spec), "-o", str(out), "-q", *args, *more, env=env)
        assert result.returncode == 0, result.stdout + result.stderr
        return json.loads((out / "summary.json").read_text()), (out / "trajectory.csv").read_text()

    cold, cold_motion = solve("cold")
    warm, warm_motion = solve("warm")
    assert {p["derivative_cache"] for p in cold["phases"]} == {"miss"}
    assert {p["derivative_cache"] for p in warm["phases"]} == {"hit"}
    for a, b in zip(cold["phases"], warm["phases"]):
        assert (a["name"], a["iterations"], a["n_constraints"]) == (b["name"], b["iterations"], b["n_constraints"])
        assert b["objective"] == pytest.approx(a["objective"], rel=1e-9, abs=1e-12)
    assert warm_motion == cold_motion
    other, _ = solve("other", "--set", "phases.hold.nodes=8")
    assert {p["derivative_cache"] for p in other["phases"]} == {"miss"}
