"""Phase ends another phase continues from have the feet in contact at rest (``graph.conditions.ContactAtRest``).

The delivery's lift and carry, solved alone, handed over states whose feet, flat on the floor, were
sliding (6 and 15 cm/s): the contact rows bound a foot's height at the nodes, not its velocity at a
phase's end.  A transition inheriting such a state exactly (the sequential strategy) had to stop the
foot within its first node interval and ended locally infeasible (docs/delivery.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECS

SPEC = SPECS / "box_delivery_2d.yaml"


@pytest.fixture(scope="module")
def task():
    from motionspec.spec.loader import load_spec

    return load_spec(SPEC, ["solve.strategy=sequential"])


def _support_speeds(outcome, k: int) -> dict[str, float]:
    """|v| (m/s) of every support point of the bodies in contact at node ``k`` of a solved phase."""
    ctx = outcome.problem.numeric_context(outcome.result.x)
    model = ctx.contact
    speeds = {}
    for body in ctx.contact_bodies(k):
        for name in model.supports[model.bodies.index(body)]:
            speeds[name] = float(np.linalg.norm(np.asarray(ctx.point(k, name).v, dtype=float)))
    return speeds


def _graph(task):
    from motionspec.graph.model import PhaseGraph
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)
    return skeleton, PhaseGraph.from_task(task, skeleton)


def test_rows_only_at_the_ends_other_phases_continue_from(task):
    """Sources of edges get the rows, targets (which take those states) do not; a periodic phase once."""
    from motionspec.graph.sequential import handover_conditions

    skeleton, graph = _graph(task)
    at = {name: [t.plugin.params.at for t in handover_conditions(graph, name, skeleton)
                 if t.name == "graph.contact_at_rest"] for name in graph.order}
    assert at == {"lift": ["end"], "carry": ["end"], "transition_1": [], "unload": ["start"], "transition_2": []}


@pytest.mark.parametrize("phase, nodes", [("lift", [-1]), ("carry", [0, -1])])
def test_a_phase_hands_over_its_feet_at_rest(task, phase, nodes):
    """Solved as the sequential strategy solves it, before the phases continuing from it, a phase hands over
    its feet on the floor still; the carry at both ends (its periodicity carries the rows at its end to its
    start).  Before these rows: 0.06 m/s at the lift's end, 0.15 m/s at the carry's start."""
    from motionspec.graph.sequential import handover_conditions
    from motionspec.nlp.status import Status
    from motionspec.pipeline import solve_phase

    skeleton, graph = _graph(task)
    outcome = solve_phase(task, phase, extra_constraints=handover_conditions(graph, phase, skeleton))
    assert outcome.status is Status.OPTIMAL
    n = len(outcome.problem.s_nodes)
    for k in nodes:
        speeds = _support_speeds(outcome, k % n)
        assert speeds and max(speeds.values()) < 1e-5, (phase, k, speeds)
