"""The sequential strategy's hand-overs: the feet in contact at rest at every end an edge hands over
(``graph.conditions.ContactAtRest``), and both transitions reaching the states handed to them.

The delivery's lift and carry, solved alone, handed over states whose feet, flat on the floor, were
sliding (6 and 15 cm/s): the contact rows bound a foot's height at the nodes, not its velocity at a
phase's end.  With that, with the lift's and the unload's free end velocities, and with the carry's
start out of reach of 12 control points, both transitions ended locally infeasible (docs/delivery.md);
``SEQUENTIAL`` are the spec overrides with which every phase of the sequential route is optimal.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECS

SPEC = SPECS / "box_delivery_2d.yaml"
# What the sequential strategy needs besides the rest rows (docs/delivery.md, "Sequential against
# simultaneous"): the lift and the unload standing still where a transition continues (rest at both ends,
# so 5 control points: with 4 none would be free), 16 control points for transition_1, and its torques within
# the full strength at the nodes only (with the bundled spec's rows between the nodes at 90 % of it, transition_1
# between the fixed ends of its neighbours was locally infeasible after 619 iterations; 2026-12-20).
SEQUENTIAL = ["solve.strategy=sequential",
              "phases.lift.transcription.bspline.control_points=5", "phases.lift.constraints[10].params.at=[start, end]",
              "phases.unload.transcription.bspline.control_points=5",
              "phases.unload.constraints[11].params.at=[start, end]",
              "phases.transition_1.transcription.bspline.control_points=16",
              "phases.transition_1.constraints[1].params={between_nodes: false, fraction: 1.0}"]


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


def _sources(task):
    """The phases the transitions continue from, each solved as the sequential strategy solves it."""
    from motionspec.graph.sequential import handover_conditions
    from motionspec.pipeline import solve_phase

    skeleton, graph = _graph(task)
    return {name: solve_phase(task, name, extra_constraints=handover_conditions(graph, name, skeleton))
            for name in ("lift", "carry", "unload")}


@pytest.fixture(scope="module")
def sources(task):
    return _sources(task)


@pytest.fixture(scope="module")
def sequential_task():
    from motionspec.spec.loader import load_spec

    return load_spec(SPEC, SEQUENTIAL)


@pytest.fixture(scope="module")
def sequential_sources(sequential_task):
    return _sources(sequential_task)


@pytest.mark.parametrize("phase, nodes", [("lift", [-1]), ("carry", [0, -1]), ("unload", [0])])
def test_a_phase_hands_over_its_feet_at_rest(sources, phase, nodes):
    """Solved as the sequential strategy solves it, before the phases continuing from it, a phase hands over
    its feet on the floor still; the carry at both ends (its periodicity carries the rows at its end to its
    start).  Before these rows: 0.06 m/s at the lift's end, 0.15 m/s at the carry's start."""
    from motionspec.nlp.status import Status

    outcome = sources[phase]
    assert outcome.status is Status.OPTIMAL
    n = len(outcome.problem.s_nodes)
    for k in nodes:
        speeds = _support_speeds(outcome, k % n)
        assert speeds and max(speeds.values()) < 1e-5, (phase, k, speeds)


@pytest.mark.parametrize("phase", ["transition_1", "transition_2"])
def test_the_transitions_reach_the_states_their_neighbours_hand_over(sequential_task, sequential_sources, phase):
    """With ``SEQUENTIAL``, each transition, both ends fixed at the states the lift, the carry and the unload
    solved alone hand over (the sequential strategy, eq. 23), is optimal.  With the bundled spec both end
    locally infeasible, or transition_2 at its iteration limit (docs/delivery.md, "Sequential against
    simultaneous"); these overrides are what the sequential route needs, the rest rows alone are not."""
    from motionspec.graph.sequential import boundary_term, handover_conditions
    from motionspec.nlp.status import Status
    from motionspec.pipeline import solve_phase

    task, sources = sequential_task, sequential_sources
    skeleton, graph = _graph(task)
    extra = handover_conditions(graph, phase, skeleton)
    extra += [boundary_term(edge, sources[edge.source], skeleton) for edge in graph.edges_into(phase)]
    outcome = solve_phase(task, phase, extra_constraints=extra)
    assert outcome.status is Status.OPTIMAL, outcome.result.message
    # relative to the row's size: a torque row of 298 N m ends 2e-6 N m outside (IPOPT scales the rows, here
    # with the spec's nlp_scaling_max_gradient 10), a position row of metres 1e-9 m
    rows = outcome.rows
    size = np.maximum(1.0, np.abs(np.where(np.isfinite(rows.upper), rows.upper, rows.lower)))
    assert float(np.max(rows.violations() / size)) < 1e-6, rows.worst(3)
