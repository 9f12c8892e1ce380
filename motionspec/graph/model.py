"""``PhaseGraph``: phases as nodes, boundary-condition edges, the timeline — checked as a whole.

An edge ``from: A.end, to: B.start`` imposes A's solved end state on B's
start, so B is solved after A.  The timeline says how phase instances follow
each other in the stitched motion; a phase with a mirroring ``periodic``
constraint repeats as alternating mirrored gait steps.  Every problem is
reported at once, with its spec location, before anything is solved.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx

from motionspec.errors import SpecError
from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.yamlio import PathKey


@dataclass(frozen=True)
class Edge:
    index: int
    source: str  # phase
    source_end: str  # "start" | "end"
    target: str
    target_end: str
    mirror: bool  # resolved (auto -> from the timeline parity)
    shift: tuple[str, ...]  # position matched up to a constant (frame offset)
    acceleration: bool

    @property
    def label(self) -> str:
        return f"{self.source}.{self.source_end} -> {self.target}.{self.target_end}"


@dataclass(frozen=True)
class Slot:
    """One phase instance of the stitched motion."""

    phase: str
    repeat: int  # 0-based index among the phase's repeats
    mirrored: bool


class PhaseGraph:
    def __init__(self, phases: list[str], edges: list[Edge], timeline: list[Slot], order: list[str]):
        self.phases = phases
        self.edges = edges
        self.timeline = timeline
        self.order = order  # solve order (sources before targets)

    def edges_into(self, phase: str) -> list[Edge]:
        return [e for e in self.edges if e.target == phase]

    @classmethod
    def from_task(cls, task) -> "PhaseGraph":
        """Build and check the graph of a validated task; raise ``SpecError`` listing every problem."""
        problems: list[tuple[PathKey, str, str]] = []
        phases = list(task.phases)
        mirrored = {name for name in phases if _mirrors(task.phases[name])}
        timeline = _timeline(task, mirrored, problems)
        repeats = {slot.phase: slot.repeat + 1 for slot in timeline}
        edges = _edges(task, mirrored, repeats, problems)
        _check_ends(edges, problems)
        _check_seams(task, timeline, edges, mirrored, problems)
        order = _order(phases, edges, problems)
        if problems:
            raise SpecError([_locate(task, path, msg, hint) for path, msg, hint in problems], _file(task))
        return cls(phases, edges, timeline, order)


def _mirrors(phase) -> bool:
    return any(t.enabled and t.name == "periodic" and t.params.mirror for t in phase.constraints)


def _timeline(task, mirrored: set[str], problems) -> list[Slot]:
    entries = task.graph.timeline  # no timeline: the phases are not stitched
    slots = []
    seen = set()
    for i, entry in enumerate(entries):
        if entry.phase in seen:
            problems.append((("graph", "timeline", i), f"phase {entry.phase!r} appears twice in the timeline",
                             "use 'repeat: N' on one entry for repeated steps"))
        seen.add(entry.phase)
        if entry.repeat > 1 and not any(t.enabled and t.name == "periodic" for t in task.phases[entry.phase].constraints):
            problems.append((("graph", "timeline", i, "repeat"), f"phase {entry.phase!r} repeats but has no 'periodic' "
                             "constraint, so its end does not join its start", "add '- name: periodic' to its constraints"))
        for r in range(entry.repeat):
            slots.append(Slot(entry.phase, r, entry.phase in mirrored and r % 2 == 1))
    return slots


def _edges(task, mirrored: set[str], repeats: dict[str, int], problems) -> list[Edge]:
    edges = []
    for i, spec in enumerate(task.graph.edges):
        (src, src_end), (dst, dst_end) = (end.rsplit(".", 1) for end in (spec.source, spec.target))
        if src == dst:
            problems.append((("graph", "edges", i), f"edge {spec.source} -> {spec.target} links a phase to itself",
                             "a step that repeats on itself uses the 'periodic' constraint, not an edge"))
            continue
        # the source end's instance: the first repeat for a start, the last for an end
        last = repeats.get(src, 1) - 1 if src_end == "end" else 0
        parity = src in mirrored and last % 2 == 1
        if spec.type == "auto":
            mirror = parity
        else:
            mirror = spec.type == "mirror"
            if src in mirrored and mirror != parity:
                want = "mirror" if parity else "continuity"
                problems.append((("graph", "edges", i, "type"), f"with {src!r} repeated {repeats.get(src, 1)} times its "
                                 f"{src_end} instance is {'mirrored' if parity else 'not mirrored'}",
                                 f"use 'type: {want}' or 'type: auto'"))
        edges.append(Edge(i, src, src_end, dst, dst_end, mirror, tuple(spec.shift), spec.acceleration))
    return edges


def _check_ends(edges: list[Edge], problems) -> None:
    fed: dict[tuple[str, str], Edge] = {}
    for e in edges:
        key = (e.target, e.target_end)
        if key in fed:
            problems.append((("graph", "edges", e.index, "to"), f"{e.target}.{e.target_end} already gets its boundary "
                             f"state from edge {fed[key].label}", "an end takes its state from one edge"))
        fed[key] = e


def _check_seams(task, timeline: list[Slot], edges: list[Edge], mirrored: set[str], problems) -> None:
    """Consecutive phases of the timeline must be joined by an edge, or the stitched motion would jump."""
    linked = {frozenset(((e.source, e.source_end), (e.target, e.target_end))) for e in edges}
    for a, b in zip(timeline, timeline[1:]):
        if a.phase == b.phase:
            continue
        if frozenset(((a.phase, "end"), (b.phase, "start"))) not in linked:
            index = next(i for i, entry in enumerate(task.graph.timeline) if entry.phase == b.phase)
            path = ("graph", "timeline", index)
            problems.append((path, f"the timeline puts {b.phase!r} after {a.phase!r} but no edge joins "
                             f"{a.phase}.end and {b.phase}.start", f"add an edge {{from: {a.phase}.end, to: "
                             f"{b.phase}.start}} (or the reverse, whichever phase should be solved first)"))


def _order(phases: list[str], edges: list[Edge], problems) -> list[str]:
    g = nx.DiGraph()
    g.add_nodes_from(phases)
    for e in edges:
        g.add_edge(e.source, e.target, index=e.index)
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        rank = {p: i for i, p in enumerate(phases)}
        return list(nx.lexicographical_topological_sort(g, key=rank.get))
    names = " -> ".join([cycle[0][0]] + [v for _, v in cycle])
    first = g.edges[cycle[0][0], cycle[0][1]]["index"]
    problems.append((("graph", "edges", first), f"the edges form a cycle ({names}): no phase of it can be solved first",
                     "reverse one edge so that one phase of the cycle takes its boundary state from the others"))
    return phases


def _locate(task, path: PathKey, message: str, hint: str) -> Diagnostic:
    smap = task.source
    if smap is None:
        return Diagnostic(None, None, None, path, message, hint)
    line, col = smap.locate(path)
    return Diagnostic(smap.file_for(path), line, col, path, message, hint)


def _file(task) -> str | None:
    return task.source.file if task.source is not None else None
