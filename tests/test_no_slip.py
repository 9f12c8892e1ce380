"""``ground_contact.no_slip``: the support points of loaded bodies do not slide (rows, values, derivatives)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECS

FEET = "{hindfoot_r: always, forefoot_r: always, hindfoot_l: always, forefoot_l: always}"


def _problem(spec: str, phase: str, overrides=()):
    from motionspec.compile.problem import build_problem
    from motionspec.spec.loader import load_spec

    return build_problem(load_spec(SPECS / spec, list(overrides)), phase, scales={})


def test_rest_components_hold_each_degree_of_freedom_of_a_foot_once():
    from motionspec.compile.contact import ContactModel, rest_components

    model = ContactModel(("hindfoot_r", "forefoot_r"), (((0.0, 1.0),), ((0.0, 1.0),)),
                         (("heel_r", "ball_r"), ("ball_r", "toe_r")), 0.5, 0.004, (0, 2, 4), 700.0)
    # a flat foot: 4 DOFs (hindfoot x, z, pitch; the toes' joint), 4 components
    assert rest_components(model, ("hindfoot_r", "forefoot_r")) == [
        ("hindfoot_r", "heel_r", 0), ("hindfoot_r", "heel_r", 2), ("hindfoot_r", "ball_r", 2),
        ("forefoot_r", "toe_r", 2)]
    assert rest_components(model, ("forefoot_r",)) == [
        ("forefoot_r", "ball_r", 0), ("forefoot_r", "ball_r", 2), ("forefoot_r", "toe_r", 2)]
    spatial = ContactModel(("foot",), (((0.0, 1.0),),), (("p1", "p2", "p3"),), 0.5, 0.004, tuple(range(6)), 700.0)
    assert rest_components(spatial, ("foot",)) == []


def test_no_slip_rows_bound_the_loaded_points_velocities_where_the_bodies_carry_force():
    """The carry's right forefoot pushes off in [0, 0.1] and lands at s = 1: rows at its nodes in contact (s = 0.1
    too, where it leaves the floor unloaded), at the midpoint between two of them, and none in the swing; the values are the points' velocities in m/s (central differences of their positions)."""
    from motionspec.compile.rows import evaluate_rows

    problem = _problem("box_delivery_2d.yaml", "carry", ["phases.carry.nodes=11"])
    rows = evaluate_rows(problem, problem.x0)
    mine = {label: (lo, hi, v) for term, label, lo, hi, v in
            zip(rows.terms, rows.labels, rows.lower, rows.upper, rows.values) if label.startswith("no_slip.")}
    forefoot_r = sorted(label.split("@")[1] for label in mine if label.startswith("no_slip.forefoot_r.toe_r.vz"))
    assert forefoot_r == ["0", "0+", "1", "10"]
    assert {lo for lo, _, _ in mine.values()} == {-0.01} and {hi for _, hi, _ in mine.values()} == {0.01}
    # the left foot flat until s = 0.6: its heel holds the foot's x; alone on its forefoot after, the ball does
    assert "no_slip.hindfoot_l.heel_l.vx@6" in mine and "no_slip.hindfoot_l.heel_l.vx@6+" not in mine
    assert "no_slip.forefoot_l.ball_l.vx@7" in mine and "no_slip.forefoot_l.ball_l.vx@6" not in mine

    ctx = problem.numeric_context(problem.x0)
    T, h = ctx.duration, 1e-6
    for label, s in (("no_slip.forefoot_l.ball_l.vx@7+", 0.75), ("no_slip.hindfoot_l.ball_l.vz@2", 0.2)):
        axis = "xyz".index(label.split(".")[3][1])
        p = [ctx.point_state_at(s + d, label.split(".")[2]).p[axis] for d in (h, -h)]
        assert mine[label][2] == pytest.approx((p[0] - p[1]) / (2 * h * T), rel=1e-6, abs=1e-9)


def test_exact_derivatives_of_no_slip_rows():
    from derivative_checks import check_derivatives

    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows
    from motionspec.nlp.build import build_oracle

    problem = _problem("lift_2d.yaml", "lift", ["phases.lift.nodes=5",
                                                f"phases.lift.ground_contact={{bodies: {FEET}, no_slip: 1 cm/s}}"])
    oracle = build_oracle(compile_phase(problem))
    rng = np.random.default_rng(3)
    x = problem.x0 + rng.normal(scale=0.05, size=problem.n_x) * (problem.x_lower < problem.x_upper)
    rows = evaluate_rows(problem, x)
    assert sum(label.startswith("no_slip.") for label in rows.labels) == 4 * (5 + 4) * 2  # 4 per foot, 9 instants
    np.testing.assert_allclose(oracle.constraints(x), rows.values, rtol=1e-10, atol=1e-10)
    check_derivatives(oracle, x, rng)


def test_no_slip_on_a_spatial_model_is_a_spec_error():
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec

    feet = "{rearfoot_r: always, forefoot_r: always, rearfoot_l: always, forefoot_l: always}"
    with pytest.raises(SpecError, match="no_slip"):
        load_spec(SPECS / "max_lift_3d.yaml", [f"phases.lift.ground_contact={{bodies: {feet}, no_slip: 1 cm/s}}"])
