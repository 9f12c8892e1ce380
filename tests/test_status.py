"""Solver statuses map to the documented small set; solver options carry over between routes."""

from motionspec.nlp.status import IPOPT_STATUS, Status, from_ipopt


def test_ipopt_codes():
    assert from_ipopt(0) is Status.OPTIMAL
    assert from_ipopt(1) is Status.ACCEPTABLE
    assert from_ipopt(2) is Status.INFEASIBLE
    assert from_ipopt(-1) is Status.ITERATION_LIMIT
    assert from_ipopt(-199) is Status.ERROR
    # Every status but the one motionspec itself assigns after checking the written rows.
    assert set(IPOPT_STATUS.values()) == set(Status) - {Status.CONSTRAINTS_VIOLATED}


def test_converged():
    assert Status.OPTIMAL.converged and Status.ACCEPTABLE.converged
    assert not any(s.converged for s in (Status.INFEASIBLE, Status.ITERATION_LIMIT, Status.ERROR,
                                         Status.CONSTRAINTS_VIOLATED))


def test_a_converged_status_with_violated_written_rows_is_downgraded():
    import numpy as np

    from motionspec.compile.rows import RowTable
    from motionspec.nlp.solvers import SolverResult
    from motionspec.nlp.verify import judge_written_solution

    rows = RowTable(["a", "b"], ["a@0", "b@0"], np.array([0.0, -np.inf]), np.array([1.0, 2.0]),
                    np.array([0.5, 2.0 + 5e-5]))
    result = SolverResult(np.zeros(1), Status.OPTIMAL, "ok", 3, 0.0, 0.1, "ipopt")
    judge_written_solution(result, rows, {})
    assert result.status is Status.OPTIMAL  # within constr_viol_tol = 1e-4
    judge_written_solution(result, rows, {"constr_viol_tol": 1e-6})
    assert result.status is Status.CONSTRAINTS_VIOLATED
    assert "b row 'b@0'" in result.message and "reported 'optimal'" in result.message
    nan_rows = RowTable(["c"], ["c@0"], np.array([0.0]), np.array([1.0]), np.array([np.nan]))
    result = SolverResult(np.zeros(1), Status.ACCEPTABLE, "ok", 3, 0.0, 0.1, "ipopt")
    judge_written_solution(result, nan_rows, {})
    assert result.status is Status.CONSTRAINTS_VIOLATED


def test_slsqp_takes_ipopt_style_options_and_reports_what_it_ignores():
    from motionspec.nlp.solvers import _slsqp_options

    opts, ignored = _slsqp_options({"max_iter": 50, "tol": 1e-6, "ftol": 1e-8, "mu_strategy": "adaptive"})
    assert opts == {"maxiter": 50, "ftol": 1e-8}
    assert ignored == ["tol", "mu_strategy"]
