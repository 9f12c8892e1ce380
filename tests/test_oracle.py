"""The derivative oracle: values against Pyomo's own evaluation, derivatives against finite differences."""

from __future__ import annotations

import gc

import numpy as np
import pytest
import scipy.sparse as sp

from conftest import SPECS


def _compiled(overrides=(), nodes=7, spec="lift_2d.yaml", subject_parameters=False):
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / spec, [f"phases.lift.nodes={nodes}", *overrides])
    problem = build_problem(task, "lift", subject_parameters=subject_parameters)
    return problem, compile_phase(problem)


OTHER_SUBJECT = ["skeleton.subject.stature=1.58 m", "skeleton.subject.mass=52 kg", "skeleton.subject.sex=female"]


@pytest.fixture(scope="module", params=["fixed", "free", "free-mass", "other-subject"])
def lift(request):
    """The lift with a fixed duration, a free one, and the maximum-weight lift (free duration and box mass,
    the effort and log-weight costs): the derivatives through T and the mass are exact too.  And the oracle
    built with the subject as parameters for the spec's subject, given another subject's parameters
    (``Oracle.set_parameters``), against that subject's own model: one oracle serves every subject."""
    from motionspec.nlp.build import build_oracle
    from motionspec.nlp.subject import subject_values

    if request.param == "other-subject":
        _, built_for = _compiled(subject_parameters=True)
        oracle = build_oracle(built_for)
        problem, compiled = _compiled(OTHER_SUBJECT, subject_parameters=True)
        assert oracle.parameter_names == compiled.parameter_names and len(oracle.parameter_names) > 100
        oracle.set_parameters(subject_values(problem))
        return problem, compiled, oracle
    overrides = [] if request.param == "fixed" else ["phases.lift.duration={free: {lower: 0.8, upper: 2.0}}"]
    spec = "max_lift_2d.yaml" if request.param == "free-mass" else "lift_2d.yaml"
    problem, compiled = _compiled(overrides, spec=spec)
    return problem, compiled, build_oracle(compiled)


def _points(problem, count=3):
    rng = np.random.default_rng(0)
    for _ in range(count):
        x = problem.x0 + rng.normal(scale=0.05, size=problem.n_x)
        if problem.free_duration:
            x[problem.duration_index] = 1.3
        if problem.free_load_mass:
            x[problem.load_mass_index] = 23.0 + rng.normal()
        yield x


def _set(compiled, x):
    for var, value in zip(compiled.variables, x):
        var.set_value(float(value))


def test_values_match_pyomo(lift):
    """Pyomo's own evaluation walks the named-Expression DAG without memoization (slow), so a sample of
    rows from every constraint term is compared, plus the objective."""
    import pyomo.environ as pyo

    problem, compiled, oracle = lift
    rng = np.random.default_rng(2)
    terms = sorted({r.term for r in compiled.rows})
    sample = [int(rng.choice([i for i, r in enumerate(compiled.rows) if r.term == t])) for t in terms]
    for x in _points(problem, 1):
        _set(compiled, x)
        reference = np.array([pyo.value(compiled.constraints[i].body) for i in sample])
        np.testing.assert_allclose(oracle.constraints(x)[sample], reference, rtol=1e-10, atol=1e-10)


def test_objective_matches_numeric_evaluation(lift):
    """The oracle's objective equals the numpy evaluation of the same cost plugins (framework quadrature)."""
    from motionspec.compile.rows import evaluate_costs

    problem, _, oracle = lift
    for x in _points(problem, 2):
        total = sum(c["weighted"] for c in evaluate_costs(problem, x).values())
        assert oracle.objective(x) == pytest.approx(total, rel=1e-10)


def test_numeric_rows_match_the_model(lift):
    """The numpy evaluation of the plugins gives the same rows as the compiled model."""
    from motionspec.compile.rows import evaluate_rows

    problem, compiled, oracle = lift
    for x in _points(problem, 2):
        rows = evaluate_rows(problem, x)
        assert [(r.term, r.label) for r in compiled.rows] == list(zip(rows.terms, rows.labels))
        np.testing.assert_allclose(rows.values, oracle.constraints(x), rtol=1e-9, atol=1e-9)


def _dense_jacobian(oracle, x):
    r, c = oracle.jacobian_structure()
    return sp.coo_matrix((oracle.jacobian(x), (r, c)), shape=(oracle.n_g, oracle.n_x)).toarray()


def test_first_derivatives_match_finite_differences(lift):
    problem, _, oracle = lift
    h = 1e-6
    for x in _points(problem, 2):
        J = _dense_jacobian(oracle, x)
        grad = oracle.gradient(x)
        for j in range(oracle.n_x):
            e = np.zeros(oracle.n_x)
            e[j] = h
            fd_g = (oracle.constraints(x + e) - oracle.constraints(x - e)) / (2 * h)
            fd_f = (oracle.objective(x + e) - oracle.objective(x - e)) / (2 * h)
            np.testing.assert_allclose(J[:, j], fd_g, rtol=1e-5, atol=1e-5 * (1 + np.abs(fd_g).max()))
            assert grad[j] == pytest.approx(fd_f, rel=1e-5, abs=1e-8)


def test_hessian_of_lagrangian_matches_finite_differences(lift):
    problem, _, oracle = lift
    rng = np.random.default_rng(1)
    lam = rng.normal(size=oracle.n_g)
    sigma = 0.7
    h = 1e-6
    for x in _points(problem, 1):
        r, c = oracle.hessian_structure()
        assert (r >= c).all(), "IPOPT expects the lower triangle"
        lower = sp.coo_matrix((oracle.hessian(x, lam, sigma), (r, c)), shape=(oracle.n_x,) * 2).toarray()
        H = lower + lower.T - np.diag(np.diag(lower))

        def grad_lagrangian(y):
            return sigma * oracle.gradient(y) + _dense_jacobian(oracle, y).T @ lam

        for j in range(oracle.n_x):
            e = np.zeros(oracle.n_x)
            e[j] = h
            fd = (grad_lagrangian(x + e) - grad_lagrangian(x - e)) / (2 * h)
            np.testing.assert_allclose(H[:, j], fd, rtol=1e-4, atol=1e-4 * (1 + np.abs(fd).max()))


def test_interior_nodes_share_one_structure_class():
    """Derivative code is generated per structure, not per node: the class count does not grow."""
    from motionspec.nlp.build import build_oracle

    counts = {}
    for nodes in (5, 9, 17):
        _, compiled = _compiled(nodes=nodes)
        oracle = build_oracle(compiled)
        counts[nodes] = (len(oracle.classes), sum(c.n_members for c in oracle.classes))
    # Node classes (end nodes, interior nodes) plus node-free ones (rows on the control points): a constant count.
    assert len({c[0] for c in counts.values()}) == 1 and counts[5][0] <= 3
    assert {n: counts[n][1] - counts[5][1] for n in counts} == {5: 0, 9: 4, 17: 12}


def test_translation_keeps_visited_nodes_alive():
    """Expressions built on the fly must not be freed while the memo holds their id (the probe's bug)."""
    import casadi as ca
    import pyomo.environ as pyo

    from motionspec.nlp.translate import PyomoToCasadi

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(2))
    sx = [ca.SX.sym(f"x{i}") for i in range(2)]
    translate = PyomoToCasadi({id(m.x[i]): sx[i] for i in range(2)})
    results = []
    for k in range(200):
        expr = (m.x[0] + k) * m.x[1]  # a temporary: dropped after translation
        results.append(translate(expr))
        del expr
        if k % 25 == 0:
            gc.collect()
    f = ca.Function("f", sx, results)
    values = np.array(f(2.0, 3.0)).ravel() if len(results) == 1 else np.array([float(v) for v in f(2.0, 3.0)])
    np.testing.assert_allclose(values, [(2.0 + k) * 3.0 for k in range(200)])


def test_lifted_squares_give_the_hessian_of_the_whole_objective(lift, monkeypatch):
    """The squares of the costs (torque squared, effort: a prefactor with T in it when the duration is free) are
    differentiated by the lifted chain rule; the Hessian equals CasADi's Hessian of the whole objective, and
    the lifted classes are the ones with cost pieces."""
    from motionspec.nlp import build

    problem, compiled, oracle = lift
    assert any(c.lifted is not None for c in oracle.classes)
    assert all(c.second is None for c in oracle.classes if c.lifted is not None)
    monkeypatch.setattr(build, "LIFT_SQUARES", False)
    plain = build.build_oracle(compiled)
    assert all(c.lifted is None for c in plain.classes)
    rng = np.random.default_rng(3)
    lam = rng.normal(size=oracle.n_g)
    for x in _points(problem, 2):
        for sigma in (0.7, 0.0):
            def dense(o):
                r, c = o.hessian_structure()
                return sp.coo_matrix((o.hessian(x, lam, sigma), (r, c)), shape=(o.n_x,) * 2).toarray()

            expected = dense(plain)
            np.testing.assert_allclose(dense(oracle), expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_lifted_first_derivatives_serve_the_hessian_at_their_point_only(lift, monkeypatch):
    """A lifted class's gradient (F_z + J_r^T mu) and Jacobian equal the plain oracle's, and the Hessian reuses
    the r, J_r and mu of the first derivatives only at their own point: after the gradient at one point, the
    Hessian at another (or after new weights) is that point's, as IPOPT's calls in any order need."""
    from motionspec.nlp import build

    problem, compiled, oracle = lift
    monkeypatch.setattr(build, "LIFT_SQUARES", False)
    plain = build.build_oracle(compiled)
    saved = dict(oracle.factors)  # the fixture is shared: its weights are restored below
    lam = np.random.default_rng(4).normal(size=oracle.n_g)
    x, other = list(_points(problem, 2))
    try:
        for o in (oracle, plain):
            o.set_weights({k: 1.0 + i for i, k in enumerate(o.term_keys)})
        scale = np.abs(plain.gradient(x)).max()
        np.testing.assert_allclose(oracle.gradient(x), plain.gradient(x), rtol=1e-10, atol=1e-12 * scale)
        np.testing.assert_allclose(oracle.jacobian(x), plain.jacobian(x), rtol=1e-10, atol=1e-10)
        expected = plain.hessian(other, lam, 0.6)
        oracle.gradient(x)  # the first derivatives at x, kept
        got = oracle.hessian(other, lam, 0.6)
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
        oracle.gradient(other)
        for o in (oracle, plain):
            o.set_weights({k: 2.0 for k in o.term_keys})
        expected = plain.hessian(other, lam, 0.6)
        np.testing.assert_allclose(oracle.hessian(other, lam, 0.6), expected, rtol=1e-10,
                                   atol=1e-10 * np.abs(expected).max())
    finally:
        oracle.set_weights(saved)


def test_square_lifting_lifts_squares_only():
    """``x * x`` (one node twice) and ``x ** 2`` of variable bases are lifted, each base once however many
    squares it has; ``(2 a) * a``, a product of two different nodes and a constant square are not; F(z, r(z)) is
    the plain translation."""
    import casadi as ca
    import pyomo.environ as pyo

    from motionspec.nlp.translate import PyomoToCasadi, SquareLifting

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(2))
    m.p = pyo.Param(initialize=3.0)
    z = ca.SX.sym("z", 2)
    symbols = {id(m.x[i]): z[i] for i in range(2)}
    a = pyo.sin(m.x[0]) * m.x[1]
    expr = a * a + (m.x[0] + 1) ** 2 + a * a + m.x[0] * m.x[1] + m.p * m.p + 2 * a * a
    lifting = SquareLifting(PyomoToCasadi(symbols))
    lifted = lifting(expr)
    assert len(lifting.lifted) == 2  # a (in two squares) and x0 + 1
    u, r = ca.vertcat(*lifting.lifted), ca.vertcat(*lifting.residuals)
    composed = ca.Function("f", [z], [ca.substitute(lifted, u, r)])
    plain = ca.Function("f", [z], [PyomoToCasadi(symbols)(expr)])
    for point in ([0.3, -1.2], [1.1, 0.4]):
        assert float(composed(point)) == pytest.approx(float(plain(point)), rel=1e-14)


def test_translation_gives_the_instructions_of_casadis_operators(monkeypatch):
    """``PyomoToCasadi`` builds with ``SX.binary`` / ``SX.unary`` (no SWIG overload resolution per node): the
    functions are the ones CasADi's own operators and functions build from the same Pyomo expressions,
    instruction for instruction."""
    import operator

    import casadi as ca
    import pyomo.environ as pyo

    from motionspec.nlp import translate as tr

    m = pyo.ConcreteModel()
    m.x = pyo.Var(range(3), initialize=0.5)
    m.c = pyo.Var(initialize=1.5)
    m.c.fix()
    exprs = [
        m.x[0] + m.x[1] + 2.0 * m.x[2] - 1.0,
        m.x[0] * m.x[1] / (m.x[2] + 3.0) - m.x[1] / 4.0,
        m.x[0] ** 2 + m.x[1] ** m.x[2] + 2.0 ** m.x[0] + m.x[2] ** 0.5,
        -(m.x[0] * m.c) + m.c * m.c,
        pyo.sin(m.x[0]) * pyo.cos(m.x[1]) + pyo.exp(m.x[2]) - pyo.log(m.x[0]) + pyo.sqrt(m.x[1]),
        pyo.tanh(m.x[0]) + pyo.atan(m.x[1]) + pyo.log10(m.x[2]) + abs(m.x[0] - m.x[1]) + pyo.sin(m.c),
    ]
    x = [ca.SX.sym(f"x{i}") for i in range(3)]

    def functions():
        translate = tr.PyomoToCasadi({id(m.x[i]): x[i] for i in range(3)})
        return [ca.Function("f", x, [translate(e)]).serialize() for e in exprs]

    ours = functions()
    point = [0.7, 1.3, 0.4]
    for i, v in enumerate(point):
        m.x[i].value = v
    for expr, blob in zip(exprs, ours):  # and the values are Pyomo's
        assert float(ca.Function.deserialize(blob)(*point)) == pytest.approx(pyo.value(expr), rel=1e-14)
    by_operator = {ca.OP_ADD: operator.add, ca.OP_MUL: operator.mul, ca.OP_DIV: operator.truediv, ca.OP_POW: operator.pow}
    by_function = {op: tr._UNARY[name] for name, op in tr._UNARY_OP.items()}
    by_function[ca.OP_FABS] = ca.fabs
    monkeypatch.setattr(tr, "_BINARY", lambda op, a, b: by_operator[op](a, b))
    monkeypatch.setattr(tr, "_UNARY_SX", lambda op, a: by_function[op](a))
    assert functions() == ours
