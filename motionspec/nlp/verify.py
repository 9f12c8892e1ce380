"""Check, on every solve, that the derivative oracle computes the problem the plugins define.

The oracle is a translation (Pyomo -> CasADi, grouped by structure class and
mapped over nodes); the numeric rows are the same plugin code evaluated with
numpy.  Both are computed anyway, so comparing them at the initial guess and
at the solution costs one oracle evaluation and catches any translation or
grouping error (the sign-flipped rows of issue 8) before a wrong "optimal"
reaches a result file.  Values are compared, not labels.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motionspec.errors import InternalError

# Two evaluations of the same double-precision expression differ by rounding only.
RELATIVE_TOLERANCE = 1e-7


class OracleMismatch(InternalError):
    """The oracle and the numeric evaluation of the plugins disagree: the solver saw another problem."""

    def __init__(self, message: str, terms: Sequence[str]):
        self.terms = list(terms)
        super().__init__(message)


def mismatch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a - b| in units of the tolerance (> 1 means disagreement); NaN on one side only counts."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = RELATIVE_TOLERANCE * (1.0 + np.maximum(np.abs(a), np.abs(b)))
    gap = np.abs(a - b) / scale
    return np.where(np.isnan(a) & np.isnan(b), 0.0, np.where(np.isnan(gap), np.inf, gap))


def check_constraints(oracle_values: np.ndarray, numeric_values: np.ndarray, terms: Sequence[str],
                      labels: Sequence[str], where: str, phase: str) -> None:
    """Raise ``OracleMismatch`` naming the terms whose rows differ between the two evaluations."""
    if len(oracle_values) != len(numeric_values):
        raise OracleMismatch(f"phase {phase!r}: the oracle has {len(oracle_values)} constraint rows, the plugins "
                             f"produce {len(numeric_values)} ({where})", sorted(set(terms)))
    gap = mismatch(oracle_values, numeric_values)
    bad = np.flatnonzero(gap > 1.0)
    if bad.size == 0:
        return
    worst = bad[np.argsort(-gap[bad])][:3]
    named = sorted({terms[i] for i in bad})
    examples = "; ".join(f"{terms[i]} row {labels[i]!r}: oracle {oracle_values[i]:.9g}, plugin {numeric_values[i]:.9g}"
                         for i in worst)
    raise OracleMismatch(
        f"phase {phase!r}: the derivative oracle disagrees with the constraint term(s) {', '.join(named)} "
        f"at the {where} ({bad.size} rows; {examples}). The solver would have solved a different problem, "
        "so no result is reported", named)


def check_objective(oracle_value: float, costs: dict[str, dict[str, float]], where: str, phase: str) -> None:
    """Raise ``OracleMismatch`` when the oracle's objective is not the weighted sum of the cost terms."""
    numeric = float(sum(c["weighted"] for c in costs.values()))
    if mismatch(np.array([oracle_value]), np.array([numeric]))[0] <= 1.0:
        return
    parts = ", ".join(f"{k} = {c['weighted']:.9g}" for k, c in costs.items())
    raise OracleMismatch(
        f"phase {phase!r}: the derivative oracle's objective {oracle_value:.9g} differs from the weighted sum "
        f"{numeric:.9g} of the cost terms ({parts}) at the {where}; one of these terms is translated wrongly",
        list(costs))


def verify_phase(oracle, problem, x: np.ndarray, rows, costs: dict, where: str) -> None:
    """Compare oracle and numeric plugin evaluation of one phase at ``x`` (rows and costs given at x)."""
    check_constraints(oracle.constraints(x), rows.values, rows.terms, rows.labels, where, problem.name)
    check_objective(oracle.objective(x), costs, where, problem.name)


# IPOPT's default constr_viol_tol: the absolute violation IPOPT itself accepts for "optimal".
DEFAULT_FEASIBILITY_TOLERANCE = 1e-4


def feasibility_tolerance(options: dict) -> float:
    """The absolute row violation a converged solution may have: the solver's own constr_viol_tol."""
    value = options.get("constr_viol_tol", DEFAULT_FEASIBILITY_TOLERANCE)
    try:
        return float(value)
    except (TypeError, ValueError):
        return DEFAULT_FEASIBILITY_TOLERANCE


def judge_written_solution(result, rows, options: dict) -> None:
    """Downgrade a converged ``result`` whose written rows violate their bounds (the exit code follows).

    The status a user sees comes from the rows written to ``constraints.csv``,
    not from the solver's word: a solver can report success on a scaled or
    relaxed problem while a row of the real one is violated.
    """
    from motionspec.nlp.status import Status

    if not result.status.converged or not len(rows.values):
        return
    tolerance = feasibility_tolerance(options)
    bound = np.fmax(np.abs(np.where(np.isfinite(rows.lower), rows.lower, 0.0)),
                    np.abs(np.where(np.isfinite(rows.upper), rows.upper, 0.0)))
    slack = tolerance + 1e-8 * np.maximum(1.0, bound)  # IPOPT relaxes bounds by 1e-8 relative
    violation = rows.violations()
    bad = np.flatnonzero((violation > slack) | ~np.isfinite(rows.values))
    if bad.size == 0:
        return
    worst = bad[np.argsort(-np.nan_to_num(violation[bad], nan=np.inf))][:3]
    named = "; ".join(f"{rows.terms[i]} row {rows.labels[i]!r} by {violation[i]:.3g}" for i in worst)
    result.message = (f"{result.solver} reported '{result.status.value}' ({result.message}), but {bad.size} written "
                      f"constraint row(s) exceed the feasibility tolerance {tolerance:g}: {named}")
    result.status = Status.CONSTRAINTS_VIOLATED
