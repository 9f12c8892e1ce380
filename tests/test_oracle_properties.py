"""Property tests of the derivative oracle on rows and costs no builtin term builds.

A third-party term may relate any nodes in any order (``q(k) - q(mid)``,
wrap-around differences, products of three nodes).  Hypothesis draws such
terms; for each, the oracle's values must equal Pyomo's own evaluation and
the numpy evaluation of the same plugin code, and its gradient, Jacobian and
Hessian of the Lagrangian must equal central finite differences along random
directions.  The first test is the regression of issue 8: rows ``q(k) - q(mid)``
before and after ``mid`` fell into one structure class and the oracle
returned the rows after ``mid`` with their sign flipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SPECS
from derivative_checks import check_derivatives

N_NODES = 6
DOFS = ("lumbar", "knee_r", "hip_r", "pelvis_tz")
FUNCTIONS = ("id", "sin", "cos", "square")


@dataclass(frozen=True)
class Leaf:
    """A coordinate at a node: ``relative`` nodes are (k + node) mod N, the others the fixed node."""

    relative: bool
    node: int
    dof: str
    order: int  # 0: q, 1: q-dot, 2: q-ddot

    def at(self, ctx, k: int):
        node = (k + self.node) % ctx.n_nodes if self.relative else self.node
        return (ctx.q, ctx.qd, ctx.qdd)[self.order](node, self.dof)


@dataclass(frozen=True)
class Piece:
    coefficient: float
    function: str
    leaves: tuple[Leaf, ...]  # multiplied together

    def value(self, ctx, k: int):
        product = 1.0
        for leaf in self.leaves:
            product = product * leaf.at(ctx, k)
        ops = ctx.ops
        inner = {"id": lambda v: v, "sin": ops.sin, "cos": ops.cos, "square": lambda v: v * v}[self.function]
        return self.coefficient * inner(product)


def _expression(pieces, ctx, k):
    total = 0.0
    for piece in pieces:
        total = total + piece.value(ctx, k)
    return total


def _terms(row_pieces, cost_pieces):
    from motionspec.compile.problem import Term
    from motionspec.registry.plugin import ConstraintTerm, CostTerm, Row

    class RandomRows(ConstraintTerm):
        """Rows drawn by hypothesis, one per node."""

        def rows(self, ctx):
            for k in range(ctx.n_nodes):
                yield Row(f"r{k}", _expression(row_pieces, ctx, k), -1.0, 1.0)

    class RandomCost(CostTerm):
        """An integrand drawn by hypothesis."""

        def integrand(self, ctx, k):
            return _expression(cost_pieces, ctx, k)

    return [Term("random_cost", "random_cost", "cost", RandomCost())], \
        [Term("random_rows", "random_rows", "constraint", RandomRows())]


@pytest.fixture(scope="module")
def base_problem():
    from motionspec.compile.problem import build_problem
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / "lift_2d.yaml", [f"phases.lift.nodes={N_NODES}",
                                             "phases.lift.duration={free: {lower: 0.8, upper: 2.0}}"])
    return build_problem(task, "lift")


def _compile(problem, costs, constraints):
    from copy import copy

    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle

    problem = copy(problem)
    problem.costs, problem.constraints = costs, constraints
    compiled = compile_phase(problem)
    return problem, compiled, build_oracle(compiled)


def _check_values(problem, compiled, oracle, x):
    import pyomo.environ as pyo

    from motionspec.compile.rows import evaluate_costs, evaluate_rows

    for var, value in zip(compiled.variables, x):
        var.set_value(float(value))
    pyomo_g = np.array([pyo.value(c.body) for c in compiled.constraints])
    numeric = evaluate_rows(problem, x).values
    g = oracle.constraints(x)
    np.testing.assert_allclose(g, pyomo_g, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(g, numeric, rtol=1e-9, atol=1e-9)
    f = oracle.objective(x)
    assert f == pytest.approx(pyo.value(compiled.objective_expr), rel=1e-9, abs=1e-9)
    assert f == pytest.approx(sum(c["weighted"] for c in evaluate_costs(problem, x).values()), rel=1e-9, abs=1e-9)


def _point(problem, rng):
    x = problem.x0 + rng.normal(scale=0.2, size=problem.n_x)
    if problem.free_duration:
        x[-1] = 1.3
    return x


def test_rows_relative_to_a_middle_node_keep_their_sign(base_problem):
    """Issue 8: q(k) - q(mid) for k before and after mid must not share one structure class."""
    from motionspec.compile.problem import Term
    from motionspec.compile.rows import evaluate_rows
    from motionspec.registry.plugin import ConstraintTerm, Row

    class FromMiddle(ConstraintTerm):
        """Every node's lumbar angle within 0.1 rad of the middle node's."""

        def rows(self, ctx):
            mid = ctx.n_nodes // 2
            for k in range(ctx.n_nodes):
                if k != mid:
                    yield Row(f"d{k}", ctx.q(k, "lumbar") - ctx.q(mid, "lumbar"), -0.1, 0.1)

    problem, _, oracle = _compile(base_problem, [], [Term("from_middle", "from_middle", "constraint", FromMiddle())])
    x = _point(problem, np.random.default_rng(0))
    np.testing.assert_allclose(oracle.constraints(x), evaluate_rows(problem, x).values, rtol=1e-12, atol=1e-12)


def test_rows_that_differ_only_in_a_constant_do_not_share_a_class(base_problem):
    """Fingerprints are exact: ``hash(-1.0) == hash(-2.0)`` in Python, and a hashed fingerprint put the rows
    ``-1 * q(k)`` and ``-2 * q(k)`` into one structure class, evaluated with one constant."""
    from motionspec.compile.problem import Term
    from motionspec.compile.rows import evaluate_rows
    from motionspec.registry.plugin import ConstraintTerm, Row

    class Scaled(ConstraintTerm):
        """The lumbar angle scaled by -1 at odd nodes and by -2 at even ones (0.0 and -0.0 added alike)."""

        def rows(self, ctx):
            for k in range(ctx.n_nodes):
                yield Row(f"s{k}", ctx.q(k, "lumbar") * (-1.0 if k % 2 else -2.0), -5.0, 5.0)

    problem, _, oracle = _compile(base_problem, [], [Term("scaled", "scaled", "constraint", Scaled())])
    x = _point(problem, np.random.default_rng(1))
    np.testing.assert_allclose(oracle.constraints(x), evaluate_rows(problem, x).values, rtol=1e-12, atol=1e-12)
    assert len([c for c in oracle.classes if c.n_rows]) >= 2


leaves = st.builds(Leaf, st.booleans(), st.integers(0, N_NODES - 1), st.sampled_from(DOFS), st.integers(0, 2))
pieces = st.builds(Piece, st.floats(-2.0, 2.0, allow_nan=False).filter(lambda c: abs(c) > 1e-3),
                   st.sampled_from(FUNCTIONS), st.lists(leaves, min_size=1, max_size=3).map(tuple))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(row_pieces=st.lists(pieces, min_size=1, max_size=3), cost_pieces=st.lists(pieces, min_size=1, max_size=3),
       seed=st.integers(0, 2**16))
def test_oracle_equals_pyomo_and_finite_differences(base_problem, row_pieces, cost_pieces, seed):
    """Random rows touching one to three nodes in any order, random sums and random cost integrands."""
    costs, constraints = _terms(row_pieces, cost_pieces)
    problem, compiled, oracle = _compile(base_problem, costs, constraints)
    rng = np.random.default_rng(seed)
    x = _point(problem, rng)
    _check_values(problem, compiled, oracle, x)
    check_derivatives(oracle, x, rng)


def test_a_wrong_oracle_is_an_internal_error_naming_the_term(base_problem, monkeypatch):
    """The per-solve check compares the oracle with the plugins' numeric rows and names the term."""
    from motionspec.compile.rows import evaluate_costs, evaluate_rows
    from motionspec.nlp.verify import OracleMismatch, verify_phase

    costs, constraints = _terms([Piece(1.0, "sin", (Leaf(True, 0, "lumbar", 0), Leaf(True, 1, "knee_r", 0)))],
                                [Piece(0.5, "square", (Leaf(True, 0, "hip_r", 1),))])
    problem, _, oracle = _compile(base_problem, costs, constraints)
    x = _point(problem, np.random.default_rng(3))
    verify_phase(oracle, problem, x, evaluate_rows(problem, x), evaluate_costs(problem, x), "solution")
    from motionspec.nlp.oracle import Oracle

    rows_class = next(c for c in oracle.classes if c.n_rows)
    rows_class.C[0] += 0.05  # a translation error in one member
    # an oracle is composed from its classes at its first evaluation (``nlp.fused``): one built from the wrong class
    wrong = Oracle(oracle.n_x, oracle.n_g, oracle.classes, oracle.term_keys, oracle.parameter_names)
    wrong.set_weights(oracle.factors)
    with pytest.raises(OracleMismatch, match="random_rows") as info:
        verify_phase(wrong, problem, x, evaluate_rows(problem, x), evaluate_costs(problem, x), "solution")
    assert info.value.exit_code == 70 and info.value.terms == ["random_rows"]


def test_cost_weights_are_inputs_of_one_oracle():
    """An oracle built for one set of weights, re-weighted, equals the oracle built for the other weights."""
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle
    from motionspec.nlp.cache import oracle_key
    from motionspec.spec.loader import load_spec

    def oracle_for(effort: float, jerk: float):
        task = load_spec(SPECS / "lift_2d_moo.yaml", ["phases.lift.nodes=9", "objective.weighted_sum.normalize=none",
                                                     f"objective.weighted_sum.terms={{effort: {effort}, "
                                                     f"load_jerk: {jerk}}}"])
        problem = build_problem(task, "lift")
        return task, problem, build_oracle(compile_phase(problem))

    task_a, problem, reused = oracle_for(1.0, 0.0)
    task_b, _, fresh = oracle_for(0.3, 0.7)
    assert oracle_key(task_a, "lift") == oracle_key(task_b, "lift"), "weights must not change the structure key"
    reused.set_weights({"effort": 0.3, "load_jerk": 0.7})
    rng = np.random.default_rng(5)
    x = problem.x0 + rng.normal(scale=0.05, size=problem.n_x)
    lam = rng.normal(size=fresh.n_g)
    assert reused.objective(x) == pytest.approx(fresh.objective(x), rel=1e-12)
    np.testing.assert_allclose(reused.gradient(x), fresh.gradient(x), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(reused.hessian(x, lam, 0.6), fresh.hessian(x, lam, 0.6), rtol=1e-10, atol=1e-12)
    with pytest.raises(ValueError, match="cost terms"):
        reused.set_weights({"effort": 1.0})


def test_objective_and_rows_at_one_point_share_one_evaluation(base_problem, monkeypatch):
    """IPOPT asks for f and g at the same x: the classes are evaluated once; new weights or a new point
    evaluate again (a stale value would be a wrong objective)."""
    costs, constraints = _terms([Piece(1.0, "sin", (Leaf(True, 0, "lumbar", 0),))],
                                [Piece(0.5, "square", (Leaf(True, 0, "hip_r", 1),))])
    problem, _, oracle = _compile(base_problem, costs, constraints)
    calls = {"value": 0, "first": 0}
    fused, value, first, second = oracle._fused()  # every class in one CasADi call per callback (``nlp.fused``)

    def counting(kind, function):
        def call(*args):
            calls[kind] += 1
            return function(*args)
        return call

    oracle._fused_at = (fused, counting("value", value), counting("first", first), second)
    x = _point(problem, np.random.default_rng(5))
    f, g = oracle.objective(x), oracle.constraints(x).copy()
    assert calls["value"] == 1
    assert oracle.objective(x.copy()) == f and np.array_equal(oracle.constraints(x), g)
    assert calls["value"] == 1
    oracle.set_weights({key: 2.0 * factor for key, factor in oracle.factors.items()})
    assert oracle.objective(x) == pytest.approx(2.0 * f, rel=1e-12)
    assert calls["value"] == 2
    y = x + 0.01
    assert oracle.objective(y) != f
    assert calls["value"] == 3
    grad, jac = oracle.gradient(y), oracle.jacobian(y)  # the gradient and the Jacobian: one call too
    assert calls["first"] == 1
    grad[:] = jac[:] = np.nan  # the caller's arrays, not the oracle's memory
    assert np.isfinite(oracle.gradient(y)).all() and np.isfinite(oracle.jacobian(y)).all() and calls["first"] == 1
