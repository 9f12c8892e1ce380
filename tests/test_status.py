"""Solver statuses map to the documented small set."""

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
