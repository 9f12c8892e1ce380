"""Anchor points of a weighted-sum objective (Marler & Arora 2005; paper 002, eq. 6).

Each cost term is minimized alone (weight 1, the others 0).  For term i,
J_i^min = J_i(x*_i) (its utopia value) and J_i^max = max_j J_i(x*_j) over the
other terms' optima.  The normalized objective sum_i w_i (J_i - J_i^min) /
(J_i^max - J_i^min) then maps every single-objective optimum to 0 on its own
axis and (for two terms) 1 on the other's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from motionspec.spec.models import ObjectiveSpec, WeightedSum


@dataclass
class Anchors:
    terms: list[str]
    values: dict[str, dict[str, float]]  # anchor (term minimized) -> {term: J}
    status: dict[str, str]
    multistart: dict[str, dict] = field(default_factory=dict)  # anchor -> its starts (solver.multistart)

    def minimum(self, term: str) -> float:
        return self.values[term][term]

    def maximum(self, term: str) -> float:
        return max(self.values[other][term] for other in self.terms if other != term)

    def scales(self) -> dict[str, float]:
        out = {}
        for t in self.terms:
            span = self.maximum(t) - self.minimum(t)
            out[t] = span if span > 1e-12 * max(1.0, abs(self.minimum(t))) else 1.0
        return out

    def normalized(self, values: dict[str, float]) -> dict[str, float]:
        scales = self.scales()
        return {t: (values[t] - self.minimum(t)) / scales[t] for t in self.terms}

    def as_dict(self) -> dict:
        return {"values": self.values, "status": self.status, "min": {t: self.minimum(t) for t in self.terms},
                "max": {t: self.maximum(t) for t in self.terms}, **({"multistart": self.multistart} if self.multistart else {})}


def single_objective_task(task, phase: str, term: str):
    """A copy of the task whose phase minimizes ``term`` alone."""
    copy = task.model_copy(deep=True)
    keys = list(task.objective_of(phase).weighted_sum.terms)
    copy.phases[phase].objective = ObjectiveSpec(
        weighted_sum=WeightedSum(terms={k: 1.0 if k == term else 0.0 for k in keys}, normalize="none"))
    copy._source = task._source
    return copy


def solve_anchors(task, phase: str, solve_phase, **kwargs) -> Anchors:
    """Minimize each weighted-sum term alone; every term's value at every anchor."""
    terms = list(task.objective_of(phase).weighted_sum.terms)
    values, status, starts = {}, {}, {}
    for term in terms:
        outcome = solve_phase(single_objective_task(task, phase, term), phase, **kwargs)
        values[term] = {t: c["value"] for t, c in outcome.costs.items() if t in terms}
        status[term] = outcome.status.value
        if "multistart" in outcome.extra:
            starts[term] = outcome.extra["multistart"]
    return Anchors(terms, values, status, starts)
