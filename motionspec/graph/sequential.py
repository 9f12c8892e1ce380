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
    outcomes: dict = {}
    for name in graph.order:
        extra = graph.conditions(name, skeleton)
        extra += [boundary_term(e, outcomes[e.source], skeleton) for e in graph.edges_into(name)]
        outcomes[name] = solve_phase(task, name, extra_constraints=extra, **kwargs)
    return outcomes
