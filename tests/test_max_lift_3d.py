"""End to end: 'specs/max_lift_3d.yaml' (paper 001) solves, and its motion keeps the paper's constraints.

One solve (module fixture, ~40 s of CPU); every check reads what the result files say, sampled densely
between the nodes, not the NLP's own rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECS

SPEC = SPECS / "max_lift_3d.yaml"


@pytest.fixture(scope="module")
def lift3d(tmp_path_factory):
    import motionspec

    return motionspec.solve(SPEC, out=tmp_path_factory.mktemp("max3d") / "lift", progress=False, cache=False)


@pytest.fixture(scope="module")
def task():
    from motionspec.spec.loader import load_spec

    return load_spec(SPEC)


@pytest.fixture(scope="module")
def skeleton(task):
    from motionspec.skeleton.build import build_skeleton

    return build_skeleton(task.skeleton)


def test_weight_and_time_are_decided_inside_their_bounds(lift3d):
    assert lift3d.status.value == "optimal"
    phase = lift3d.phases["lift"].summary
    assert phase.load_mass_free and 5.5 < phase.load_mass_kg < 59.5
    assert 0.61 < phase.duration_s < 2.99
    assert phase.max_constraint_violation < 1e-6


def test_the_motion_is_its_own_mirror_image(lift3d, skeleton):
    """Section 2.3 (9): left DOFs equal the right ones and the lateral DOFs stay 0 at every sample."""
    table = lift3d.phases["lift"].trajectory
    for left, right in skeleton.mirror_pairs:
        np.testing.assert_allclose(table[f"q.{left}"], table[f"q.{right}"], atol=1e-7, err_msg=left)
    for dof in skeleton.roles.mirror_negate:
        np.testing.assert_allclose(table[f"q.{dof}"], 0.0, atol=1e-7, err_msg=dof)
    np.testing.assert_allclose(table["box.y"], 0.0, atol=1e-6)


def test_the_box_is_held_square_and_level_between_the_hands(lift3d, task):
    """Eqs. 15-16: the grips the box's width apart and at equal heights, between the nodes too."""
    table = lift3d.phases["lift"].trajectory
    gap = np.stack([table[f"grip_r.{a}"].to_numpy() - table[f"grip_l.{a}"].to_numpy() for a in "xyz"])
    assert np.abs(np.linalg.norm(gap, axis=0) - task.load.width).max() < 0.01
    assert np.abs(gap[2]).max() < 1e-6 and np.abs(gap[0]).max() < 1e-6  # mirror images
    centre = 0.5 * np.stack([table[f"grip_r.{a}"].to_numpy() + table[f"grip_l.{a}"].to_numpy() for a in "xyz"])
    np.testing.assert_allclose(centre, np.stack([table[f"box.{a}"].to_numpy() for a in "xyz"]), atol=1e-9)


def test_the_box_goes_from_the_floor_to_one_metre(lift3d, task):
    table = lift3d.phases["lift"].trajectory
    q = lift3d.summary.quantities
    assert table["box.z"].iloc[0] == pytest.approx(0.5 * task.load.height, abs=0.011)
    assert table["box.z"].iloc[-1] == pytest.approx(1.0, abs=0.021)
    assert table["box.x"].iloc[0] == pytest.approx(q["box_floor_x"]["value"], abs=0.011)


def test_the_ground_carries_body_and_box_and_each_foot_half_at_rest(lift3d, skeleton):
    """Momentum: the mean vertical ground force over a lift from rest to rest is the weight of body + optimal
    box; eq. 20 at 0 and T: each foot within 40 N of half the vertical force."""
    phase = lift3d.phases["lift"]
    table = phase.trajectory
    time = table.index.to_numpy() if "time" not in table else table["time"].to_numpy()
    weight = (skeleton.total_mass + phase.summary.load_mass_kg) * skeleton.gravity
    assert np.trapezoid(table["grf.z"].to_numpy(), time) / (time[-1] - time[0]) == pytest.approx(weight, rel=3e-3)
    for side in ("r", "l"):
        foot = table[f"grf.rearfoot_{side}.z"].to_numpy() + table[f"grf.forefoot_{side}.z"].to_numpy()
        for i in (0, -1):
            assert abs(foot[i] - 0.5 * table["grf.z"].iloc[i]) <= 40.0 + 1e-3


def test_no_plausibility_check_sees_forces_off_the_feet(lift3d):
    checks = {c.name: c.status for c in lift3d.checks.phases["lift"]}
    for name in ("cop_in_support", "friction_fore_aft", "friction_lateral", "vertical_force_min",
                 "limits_between_nodes"):
        assert checks[name] == "ok", (name, checks)


def test_the_weight_is_decided_by_the_dynamic_strength(lift3d):
    """W is where a joint reaches its dynamic strength (an active row); between the nodes the torque
    overshoots it by a few percent at most (the rows hold at the nodes; the report says so)."""
    rows = lift3d.phases["lift"].constraints
    strength = rows[rows["term"] == "dynamic_strength"]
    assert len(strength) and (strength["value"].abs() < 1e-4).any()
    check = next(c for c in lift3d.checks.phases["lift"] if c.name == "torque_within_strength")
    assert check.value < 1.03
    peak = lift3d.ergonomics.phases["lift"].strength
    assert peak.joints[peak.peak_joint].basis == "dynamic"


@pytest.fixture(scope="module")
def oracle3d():
    """The 3D maximum-weight lift on 7 nodes, compiled and differentiated (no solve)."""
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle
    from motionspec.spec.loader import load_spec

    problem = build_problem(load_spec(SPEC, ["phases.lift.nodes=7"]), "lift")
    return problem, build_oracle(compile_phase(problem))


def test_derivatives_through_weight_and_time_match_finite_differences(oracle3d):
    """Exact derivatives through W and T (and two random directions): the gradient, the Jacobian and the
    Hessian of the Lagrangian times a direction against central differences."""
    import scipy.sparse as sp

    problem, oracle = oracle3d
    rng = np.random.default_rng(4)
    x = problem.x0 + rng.normal(scale=0.02, size=problem.n_x)
    x[problem.duration_index], x[problem.load_mass_index] = 1.25, 21.0
    lam, sigma, h = rng.normal(size=oracle.n_g), 0.7, 1e-6
    r, c = oracle.jacobian_structure()
    hr, hc = oracle.hessian_structure()

    def jac(y):
        return sp.coo_matrix((oracle.jacobian(y), (r, c)), shape=(oracle.n_g, oracle.n_x)).tocsr()

    def grad_lagrangian(y):
        return sigma * oracle.gradient(y) + jac(y).T @ lam

    lower = sp.coo_matrix((oracle.hessian(x, lam, sigma), (hr, hc)), shape=(oracle.n_x,) * 2).tocsr()
    H = lower + sp.tril(lower, -1).T
    directions = [np.eye(oracle.n_x)[problem.duration_index], np.eye(oracle.n_x)[problem.load_mass_index]]
    directions += [rng.normal(size=oracle.n_x) * 0.1 for _ in range(2)]
    for d in directions:
        fd_f = (oracle.objective(x + h * d) - oracle.objective(x - h * d)) / (2 * h)
        assert oracle.gradient(x) @ d == pytest.approx(fd_f, rel=1e-5, abs=1e-8)
        fd_g = (oracle.constraints(x + h * d) - oracle.constraints(x - h * d)) / (2 * h)
        np.testing.assert_allclose(jac(x) @ d, fd_g, rtol=1e-5, atol=1e-5 * (1 + np.abs(fd_g).max()))
        fd_h = (grad_lagrangian(x + h * d) - grad_lagrangian(x - h * d)) / (2 * h)
        np.testing.assert_allclose(H @ d, fd_h, rtol=1e-4, atol=1e-4 * (1 + np.abs(fd_h).max()))
