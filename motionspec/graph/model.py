"""``PhaseGraph``: phases as nodes, boundary-condition edges, the timeline — and the equations they imply.

The spec layer resolves and checks the graph section (``spec.phase_graph``:
edges, self-edges, mirrored repeats, the timeline, the solve order; every
problem reported at once with its spec location).  ``PhaseGraph`` holds the
result for the solve strategies and turns a phase's own edge into its
periodicity terms itself (``graph.conditions``); no constraint plugin is
recognised by its name.
"""

from __future__ import annotations

from motionspec.spec.phase_graph import (  # noqa: F401 - re-exported: the graph's public names
    BETWEEN_PHASES_QDD_TOLERANCE,
    PERIODIC_QDD_TOLERANCE,
    Edge,
    Slot,
    resolve_graph,
)


class PhaseGraph:
    def __init__(self, phases: list[str], edges: list[Edge], timeline: list[Slot], order: list[str],
                 own: dict[str, Edge] | None = None):
        self.phases = phases
        self.edges = edges  # between two phases
        self.timeline = timeline
        self.order = order  # solve order (sources before targets)
        self.own = own or {}  # phase -> the edge joining it to itself

    def edges_into(self, phase: str) -> list[Edge]:
        return [e for e in self.edges if e.target == phase]

    def conditions(self, phase: str, skeleton) -> list:
        """The framework's constraint terms inside ``phase`` (its periodicity), for every strategy."""
        from motionspec.graph.conditions import link_term

        return [link_term(self.own[phase], skeleton)] if phase in self.own else []

    @classmethod
    def from_task(cls, task, skeleton=None) -> "PhaseGraph":
        """Build and check the graph of a validated task; raise ``SpecError`` listing every problem."""
        found = resolve_graph(task, skeleton)
        return cls(found.phases, found.edges, found.timeline, found.order, found.own)


def phase_conditions(task, phase: str) -> list:
    """The graph's terms inside one phase (its periodicity), for solving or compiling that phase alone."""
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)
    return PhaseGraph.from_task(task, skeleton).conditions(phase, skeleton)
