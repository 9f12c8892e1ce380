"""Joint-angle limits hold between the nodes too (issue 10, item 4): convex-hull rows, grid rows, derivatives."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS


def _problem(spec: str, overrides=(), phase: str = "lift"):
    from motionspec.compile.problem import build_problem
    from motionspec.spec.loader import load_spec

    return build_problem(load_spec(SPECS / spec, list(overrides)), phase, scales={})  # no anchors needed


def _limit_term(problem, name="joint_limits"):
    return next(t for t in problem.constraints if t.name == name)


def _overshooting_parameters(problem, dof: str, limit: float) -> np.ndarray:
    """Control points whose curve stays inside [.., limit] at every node but not between them.

    An interior control point above the limit pulls the cubic above it between nodes; we look for a
    value that keeps every node inside, so that node rows accept it and only the curve is outside.
    """
    P, T = problem.split(problem.x0)
    P = np.array(P)
    i = problem.skeleton.dof_index[dof]
    B = problem.transcription.basis(problem.s_nodes)
    fine = np.linspace(0.0, 1.0, 2001)
    Bf = problem.transcription.basis(fine)
    P[i] = limit - 0.05  # a flat curve just inside the limit
    for bump in np.linspace(0.01, 2.0, 400):
        trial = P[i].copy()
        trial[1] = limit + bump
        if (B @ trial).max() <= limit and (Bf @ trial).max() > limit + 1e-3:
            P[i] = trial
            return problem.join(P, T)
    pytest.fail("no overshooting control points found")


def test_hull_rows_catch_a_curve_that_leaves_its_range_between_nodes():
    from motionspec.compile.rows import evaluate_rows

    problem = _problem("lift_2d.yaml", ["phases.lift.nodes=5"])
    lo, hi = problem.skeleton.joint("knee_r").limits
    x = _overshooting_parameters(problem, "knee_r", hi)

    nodes = _problem("lift_2d.yaml", ["phases.lift.nodes=5",
                                      "phases.lift.constraints[0].params={between_nodes: nodes}"])
    rows = evaluate_rows(nodes, x)
    knee = [i for i, (term, label) in enumerate(zip(rows.terms, rows.labels))
            if term == "joint_limits" and label.startswith("knee_r@")]
    assert rows.violations()[knee].max() == 0.0  # the paper's form: every node is inside

    rows = evaluate_rows(problem, x)
    knee = [i for i, (term, label) in enumerate(zip(rows.terms, rows.labels))
            if term == "joint_limits" and label.startswith("knee_r@")]
    assert [rows.labels[i] for i in knee] == [f"knee_r@P{j}" for j in range(problem.n_params)]
    assert rows.violations()[knee].max() > 0.0  # hull rows see the overshoot


def test_hull_rows_are_fewer_than_node_rows_and_conservative():
    """One row per control point and DOF, and inside the hull means inside on any grid."""
    from motionspec.compile.rows import evaluate_rows

    problem = _problem("lift_2d.yaml")
    rows = evaluate_rows(problem, problem.x0)
    limited = [j for j in problem.skeleton.joints if j.limits is not None]
    count = sum(1 for t in rows.terms if t == "joint_limits")
    assert count == len(limited) * problem.n_params < len(limited) * len(problem.s_nodes)
    rng = np.random.default_rng(3)
    fine = problem.transcription.basis(np.linspace(0, 1, 997))
    for joint in limited:
        lo, hi = joint.limits
        for _ in range(20):
            p = rng.uniform(lo, hi, size=problem.n_params)
            q = fine @ p
            assert q.min() >= lo - 1e-12 and q.max() <= hi + 1e-12


def test_grid_rows_on_a_transcription_without_the_hull_property():
    """hermite7 has no convex-hull property: 'hull' falls back to rows at grid times plus the nodes."""
    from motionspec.compile.rows import evaluate_rows

    problem = _problem("lift_2d_moo.yaml")
    assert not problem.transcription.convex_hull
    term = _limit_term(problem, "angle_limits")
    rows = evaluate_rows(problem, problem.x0)
    labels = [label for t, label in zip(rows.terms, rows.labels) if t == term.key]
    per_angle = len(problem.s_nodes) + len(set(np.linspace(0, 1, 101).round(9)) - set(problem.s_nodes.round(9)))
    assert len(labels) == len(term.plugin.bounds()) * per_angle
    assert "alpha_knee@s=0.01" in labels and "alpha_knee@0" in labels
    # a grid row's value is the angle at that time
    ctx = problem.numeric_context(problem.x0)
    value = rows.values[rows.labels.index("alpha_knee@s=0.01")]
    angle = problem.skeleton.derived_angles["alpha_knee"]
    assert value == pytest.approx(angle.value(lambda dof: ctx.q_at(0.01, dof)), abs=1e-12)


def test_derived_angle_hull_rows_bound_the_angle_curve():
    """A derived angle is linear in q, so its control points are the angle of the DOFs' control points."""
    from motionspec.compile.rows import evaluate_rows

    problem = _problem("lift_2d_moo.yaml", ["phases.lift.transcription={bspline: {control_points: 6}}"])
    assert problem.transcription.convex_hull
    rng = np.random.default_rng(5)
    x = problem.x0 + rng.normal(scale=0.3, size=problem.n_x)
    rows = evaluate_rows(problem, x)
    term = _limit_term(problem, "angle_limits")
    ctx = problem.numeric_context(x)
    fine = np.linspace(0, 1, 1001)
    for name, (lo, hi) in term.plugin.bounds().items():
        picked = [v for t, label, v in zip(rows.terms, rows.labels, rows.values)
                  if t == term.key and label.startswith(f"{name}@P")]
        assert len(picked) == problem.n_params
        angle = problem.skeleton.derived_angles[name]
        curve = np.array([angle.value(lambda dof, s=s: ctx.q_at(s, dof)) for s in fine])
        assert min(picked) - 1e-12 <= curve.min() and curve.max() <= max(picked) + 1e-12


@pytest.mark.parametrize("overrides", [
    [],  # hull rows: rows on the design variables themselves, no leaf site
    ["phases.lift.duration={free: {lower: 0.8, upper: 2.0}}"],
    ["phases.lift.constraints[0].params={between_nodes: grid, grid_points: 9}"],
], ids=["hull", "hull-free-duration", "grid"])
def test_exact_derivatives_of_limit_rows(overrides):
    from derivative_checks import check_derivatives

    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle

    problem = _problem("lift_2d.yaml", ["phases.lift.nodes=5", *overrides])
    compiled = compile_phase(problem)
    oracle = build_oracle(compiled)
    rng = np.random.default_rng(1)
    x = problem.x0 + rng.normal(scale=0.05, size=problem.n_x)
    if problem.free_duration:
        x[-1] = 1.3
    from motionspec.compile.rows import evaluate_rows

    np.testing.assert_allclose(oracle.constraints(x), evaluate_rows(problem, x).values, rtol=1e-10, atol=1e-10)
    check_derivatives(oracle, x, rng)


def test_hermite_grid_rows_have_exact_derivatives():
    from derivative_checks import check_derivatives

    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows
    from motionspec.nlp.build import build_oracle

    problem = _problem("lift_2d_moo.yaml", ["phases.lift.nodes=7",
                                            "phases.lift.constraints[2].params.grid_points=11"])
    compiled = compile_phase(problem)
    oracle = build_oracle(compiled)
    rng = np.random.default_rng(4)
    x = problem.x0 + rng.normal(scale=0.05, size=problem.n_x) * (problem.x_lower < problem.x_upper)
    np.testing.assert_allclose(oracle.constraints(x), evaluate_rows(problem, x).values, rtol=1e-10, atol=1e-10)
    check_derivatives(oracle, x, rng)


@pytest.fixture(scope="module")
def solved_lift(tmp_path_factory, run_cli):
    out = tmp_path_factory.mktemp("limits") / "out"
    cache = tmp_path_factory.mktemp("cache")
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "-q",
                     env={"MOTIONSPEC_CACHE_DIR": str(cache)})
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def test_bundled_lift_keeps_every_joint_inside_its_range_on_the_output_grid(solved_lift):
    """On main before the fix the elbow reached -0.04 deg between nodes (limit 0); the delivery's hip -30.11."""
    from motionspec.results.trajectory import read_csv
    from motionspec.spec.loader import load_spec
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(load_spec(SPECS / "lift_2d.yaml").skeleton)
    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    duration = table["time"][-1]
    assert len(table["time"]) >= 100 * duration  # the output grid is at least 100 Hz
    tolerance = math.radians(0.01)  # the issue asks for 0.1 deg; the hull rows give the solver's tolerance
    for joint in skeleton.joints:
        if joint.limits is None:
            continue
        q = table[f"q.{joint.name}"]
        lo, hi = joint.limits
        assert q.min() >= lo - tolerance and q.max() <= hi + tolerance, (joint.name, np.degrees([q.min(), q.max()]))
    summary = json.loads((solved_lift / "summary.json").read_text())
    assert summary["phases"][0]["status"] == "optimal"


def test_the_initial_guess_builds_no_rows_between_its_poses(monkeypatch):
    """Placing the guess's free DOFs solves a static pose per suggested time; rows between those times are
    never about one of them, so a ``between_nodes`` term must not build them (a full inverse dynamics each:
    5.5 s of a cold delivery's CPU went into rows that were then dropped)."""
    from motionspec.compile.context import NumericPhaseContext

    calls = []
    original = NumericPhaseContext.tau_at
    monkeypatch.setattr(NumericPhaseContext, "tau_at", lambda self, s, dof: calls.append(s) or original(self, s, dof))
    problem = _problem("box_delivery_2d.yaml", phase="carry")
    between = next(t for t in problem.constraints if t.name == "torque_limits").plugin.params.between_nodes
    assert between and np.all(np.isfinite(problem.x0)) and calls == []
