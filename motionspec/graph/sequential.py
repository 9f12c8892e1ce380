"""The sequential (subtask) strategy: solve phases in dependency order, edges become boundary constraints."""

from __future__ import annotations

from motionspec.graph.conditions import boundary_term as _boundary_values
from motionspec.graph.model import Edge, PhaseGraph


def boundary_state(outcome, end: str) -> dict[str, dict[str, float]]:
    """q, q-dot, q-ddot by DOF at a solved phase's start or end."""
    problem = outcome.problem
    ctx = problem.numeric_context(outcome.result.x)
    s = 0.0 if end == "start" else 1.0
    names = problem.skeleton.dof_names
    return {
        "q": {n: ctx.q_at(s, n) for n in names},
        "qd": {n: ctx.qd_at(s, n) for n in names},
        "qdd": {n: ctx.qdd_at(s, n) for n in names},
    }


def boundary_term(edge: Edge, source_outcome, skeleton):
    """The constraint term fixing ``edge``'s target end at the source's solved (mirrored) state (eq. 23)."""
    return _boundary_values(edge, boundary_state(source_outcome, edge.source_end), skeleton)


def solve_sequential(task, graph: PhaseGraph, solve_phase, **kwargs) -> dict:
    """Solve every phase once, sources first; return {phase: outcome}.

    Each phase gets the graph's conditions: its own periodicity, then one
    boundary term per edge into it.
    """
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)

    def solve_one(name: str, solved: dict):
        extra = handover_conditions(graph, name, skeleton)
        extra += [boundary_term(e, solved[e.source], skeleton) for e in graph.edges_into(name)]
        return solve_phase(task, name, extra_constraints=extra, **kwargs)

    return solve_in_order(graph.order, solve_one)


def handover_conditions(graph: PhaseGraph, name: str, skeleton) -> list:
    """The graph's terms inside phase ``name`` when solved on its own before the phases that continue from it:
    its periodicity, and its feet in contact at rest at the ends an edge hands over (``ContactAtRest``).

    The simultaneous strategy joins q, q-dot and q-ddot of both sides of a seam instead and does not add
    the rest rows (measured on the delivery: with them its one NLP stopped at its iteration limit, 1000,
    where it is optimal after 474 without).
    """
    from motionspec.graph.conditions import at_rest_terms

    return graph.conditions(name, skeleton) + at_rest_terms(name, graph.edges, graph.own.get(name))


def solve_in_order(names, solve_one) -> dict:
    """``{name: solve_one(name, solved so far)}`` in order; an interrupt keeps the phases already solved.

    On ``Interrupted`` (SIGINT/SIGTERM) the outcomes solved before are put in front of the exception's
    ``outcomes`` (which end with the interrupted phase's current iterate, if a solver was running) and
    it is re-raised: the caller writes what was solved.
    """
    from motionspec.errors import Interrupted

    outcomes: dict = {}
    for name in names:
        try:
            outcomes[name] = solve_one(name, outcomes)
        except Interrupted as exc:
            exc.outcomes[:0] = list(outcomes.values())
            raise
    return outcomes
