"""Constraint rows and cost values of a phase evaluated with numbers (no Pyomo).

The same plugin code that builds the Pyomo rows runs here on a numeric
context, so labels, bounds and order match the compiled model exactly (a
test checks it).  Used for the solver's bounds on warm (cached) runs, for the
violation report, and for every cost term's value at the solution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionspec.compile.problem import PhaseProblem, term_call


@dataclass
class RowTable:
    terms: list[str]
    labels: list[str]
    lower: np.ndarray
    upper: np.ndarray
    values: np.ndarray

    def violations(self) -> np.ndarray:
        """Amount by which each row is outside its bounds (0 if inside)."""
        below = np.where(np.isfinite(self.lower), self.lower - self.values, 0.0)
        above = np.where(np.isfinite(self.upper), self.values - self.upper, 0.0)
        return np.maximum(0.0, np.maximum(below, above))

    def worst(self, count: int = 5, threshold: float = 0.0) -> list[dict]:
        v = self.violations()
        order = np.argsort(-v)[:count]
        return [
            {"term": self.terms[i], "row": self.labels[i], "violation": float(v[i]), "value": float(self.values[i]),
             "lower": _finite(self.lower[i]), "upper": _finite(self.upper[i])}
            for i in order if v[i] > threshold
        ]


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def evaluate_rows(problem: PhaseProblem, x: np.ndarray) -> RowTable:
    ctx = problem.numeric_context(x)
    terms, labels, lower, upper, values = [], [], [], [], []
    for term in problem.constraints:
        with term_call(term, problem.name, "rows"):  # also a row whose bounds or value are not numbers
            for row in term.plugin.rows(ctx):
                if row.lower is None and row.upper is None:
                    continue
                bounds = (-np.inf if row.lower is None else float(row.lower),
                          np.inf if row.upper is None else float(row.upper))
                value = float(row.expr)
                terms.append(term.key)
                labels.append(row.label)
                lower.append(bounds[0])
                upper.append(bounds[1])
                values.append(value)
    return RowTable(terms, labels, np.array(lower), np.array(upper), np.array(values))


def evaluate_costs(problem: PhaseProblem, x: np.ndarray) -> dict[str, dict[str, float]]:
    """Each cost term's value (framework quadrature applied) and its weighted contribution."""
    ctx = problem.numeric_context(x)
    out = {}
    for term in problem.costs:
        if term.plugin.mode == "integral":
            with term_call(term, problem.name, "integrand"):
                values = np.array([float(term.plugin.integrand(ctx, k)) for k in range(ctx.n_nodes)])
            value = float(ctx.duration * problem.quadrature @ values)
        else:
            with term_call(term, problem.name, "value"):
                value = float(term.plugin.value(ctx))
        out[term.key] = {"value": value, "weight": term.weight, "scale": term.scale, "weighted": term.factor * value}
    return out
