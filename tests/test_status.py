"""Solver statuses map to the documented small set; solver options carry over between routes."""

from motionspec.nlp.status import IPOPT_STATUS, Status, from_ipopt


def test_ipopt_codes():
    assert from_ipopt(0) is Status.OPTIMAL
    assert from_ipopt(1) is Status.ACCEPTABLE
    assert from_ipopt(2) is Status.INFEASIBLE
    assert from_ipopt(-1) is Status.ITERATION_LIMIT
    assert from_ipopt(-199) is Status.ERROR
    assert set(IPOPT_STATUS.values()) == set(Status)


def test_converged():
    assert Status.OPTIMAL.converged and Status.ACCEPTABLE.converged
    assert not any(s.converged for s in (Status.INFEASIBLE, Status.ITERATION_LIMIT, Status.ERROR))


def test_slsqp_takes_ipopt_style_options_and_reports_what_it_ignores():
    from motionspec.nlp.solvers import _slsqp_options

    opts, ignored = _slsqp_options({"max_iter": 50, "tol": 1e-6, "ftol": 1e-8, "mu_strategy": "adaptive"})
    assert opts == {"maxiter": 50, "ftol": 1e-8}
    assert ignored == ["tol", "mu_strategy"]
