"""The sequential (subtask) strategy: solve phases in dependency order, edges become boundary constraints."""

from __future__ import annotations

import numpy as np

from motionspec.compile.problem import Term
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


def boundary_term(edge: Edge, source_outcome, skeleton) -> Term:
    """A ``boundary_from`` constraint for the target of ``edge`` with the source's solved state."""
    from motionspec.builtin.constraints.boundary_from import BoundaryFrom

    state = boundary_state(source_outcome, edge.source_end)
    names = skeleton.dof_names
    perm = skeleton.mirror_permutation() if edge.mirror else np.arange(len(names))
    positioned = [i for i, n in enumerate(names) if n not in edge.shift]

    def mapped(kind: str, indices) -> dict[str, float]:
        return {names[i]: float(state[kind][names[perm[i]]]) for i in indices}

    every = range(len(names))
    params = BoundaryFrom.Params(
        at=edge.target_end, source=f"{edge.source}.{edge.source_end}" + (" (mirrored)" if edge.mirror else ""),
        q=mapped("q", positioned), qd=mapped("qd", every), qdd=mapped("qdd", every) if edge.acceleration else {},
        qdd_tolerance=1e-3,
    )
    key = f"from_{edge.source}_{edge.source_end}"
    return Term(key, "boundary_from", "constraint", BoundaryFrom(params))


def solve_sequential(task, graph: PhaseGraph, solve_phase, **kwargs) -> dict:
    """Solve every phase once, sources first; return {phase: outcome}."""
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)
    outcomes: dict = {}
    for name in graph.order:
        extra = [boundary_term(e, outcomes[e.source], skeleton) for e in graph.edges_into(name)]
        outcomes[name] = solve_phase(task, name, extra_constraints=extra, **kwargs)
    return outcomes
