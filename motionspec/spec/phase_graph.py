"""The phase graph as the spec declares it — phases, edges, timeline — resolved and checked as a whole.

An edge ``from: A.end, to: B.start`` imposes A's solved end state on B's
start, so B is solved after A.  A self-edge ``from: A.end, to: A.start`` joins
a phase to itself (periodicity); a timeline entry ``{phase: A, repeat: N}``
with N > 1 implies one (advancing along the skeleton's walking DOF), and with
``mirror: true`` its odd repeats are left/right mirrored gait steps.  Every
problem is reported at once, with its spec location, before anything is
solved.

This is the spec layer's part of the graph (``load_spec`` runs it, so
``motionspec check`` reports a bad graph); ``motionspec.graph.model.PhaseGraph``
is built from its result and turns the edges into equations
(``graph.conditions``).
"""

from __future__ import annotations

from dataclasses import dataclass


from motionspec.diagnostics import Diagnostic
from motionspec.errors import SpecError
from motionspec.registry.suggest import did_you_mean
from motionspec.spec.yamlio import PathKey

BETWEEN_PHASES_QDD_TOLERANCE = 1e-3  # rad/s^2 (m/s^2): q-ddot match of an edge with 'acceleration: true'
# rad/s^2 (m/s^2): eq. 21's epsilon for a phase joined to itself; 1.0 let the vertical ground reaction jump by
# 46 N (6 % of body weight) between two carrying steps, 0.05 keeps it below 4 N
PERIODIC_QDD_TOLERANCE = 0.05


@dataclass(frozen=True)
class Edge:
    index: int  # position in graph.edges; -1: implied by a repeated timeline entry
    source: str  # phase
    source_end: str  # "start" | "end"
    target: str
    target_end: str
    mirror: bool  # resolved (auto -> from the timeline parity)
    shift: tuple[str, ...]  # position matched up to a constant (frame offset, a step's advance)
    acceleration: bool  # q-ddot matched too (resolved: default on for a phase's own edge)
    qdd_tolerance: float = BETWEEN_PHASES_QDD_TOLERANCE

    @property
    def label(self) -> str:
        return f"{self.source}.{self.source_end} -> {self.target}.{self.target_end}"

    @property
    def own(self) -> bool:
        """A phase joined to itself (periodicity), not to another phase."""
        return self.source == self.target


@dataclass(frozen=True)
class Slot:
    """One phase instance of the stitched motion."""

    phase: str
    repeat: int  # 0-based index among the phase's repeats
    mirrored: bool


@dataclass(frozen=True)
class ResolvedGraph:
    """What ``resolve_graph`` finds: the phases, their edges, the stitched timeline and the solve order."""

    phases: list[str]
    edges: list[Edge]  # between two phases
    timeline: list[Slot]
    order: list[str]  # solve order (sources before targets)
    own: dict[str, Edge]  # phase -> the edge joining it to itself


def resolve_graph(task, skeleton=None) -> ResolvedGraph:
    """Resolve and check the graph of a validated task; raise ``SpecError`` listing every problem."""
    if skeleton is None:
        from motionspec.skeleton.build import build_skeleton

        skeleton = build_skeleton(task.skeleton)
    problems: list[tuple[PathKey, str, str]] = []
    phases = list(task.phases)
    explicit = _explicit_own(task, problems)
    mirrored = _mirrored(task, explicit, problems)
    timeline = _timeline(task, mirrored, problems)
    repeats = {slot.phase: slot.repeat + 1 for slot in timeline}
    edges = _edges(task, mirrored, repeats, problems)
    own = _own_edges(task, explicit, mirrored, skeleton)
    _check_shifts(task, skeleton, problems)
    _check_ends(edges, problems)
    _check_seams(task, timeline, edges, mirrored, problems)
    order = _order(phases, edges, problems)
    if problems:
        raise SpecError([_locate(task, path, msg, hint) for path, msg, hint in problems], _file(task))
    return ResolvedGraph(phases, edges, timeline, order, own)


def graph_diagnostics(task) -> list[Diagnostic]:
    """Every problem of the task's graph (empty if it is sound); what ``load_spec`` reports."""
    try:
        resolve_graph(task)
    except SpecError as exc:
        return exc.diagnostics
    return []


def _split(spec) -> tuple[str, str, str, str]:
    (src, src_end), (dst, dst_end) = (end.rsplit(".", 1) for end in (spec.source, spec.target))
    return src, src_end, dst, dst_end


def _explicit_own(task, problems) -> dict[str, tuple[int, object]]:
    """Self-edges of the spec by phase: {phase: (index, EdgeSpec)}."""
    found: dict[str, tuple[int, object]] = {}
    for i, spec in enumerate(task.graph.edges):
        src, src_end, dst, dst_end = _split(spec)
        if src != dst:
            continue
        if src_end == dst_end:
            problems.append((("graph", "edges", i), f"edge {spec.source} -> {spec.target} joins an end to itself",
                             f"a phase joined to itself goes from one end to the other: "
                             f"{{from: {src}.end, to: {src}.start}}"))
        elif src in found:
            problems.append((("graph", "edges", i), f"phase {src!r} is already joined to itself by edge "
                             f"{found[src][0]}", "keep one self-edge per phase"))
        else:
            found[src] = (i, spec)
    return found


def _mirrored(task, explicit: dict, problems) -> set[str]:
    """Phases whose odd repeats are mirrored: the timeline entry's ``mirror``, else its self-edge's type."""
    out = set()
    entries = {entry.phase: (i, entry) for i, entry in enumerate(task.graph.timeline)}
    for name in task.phases:
        edge_type = explicit[name][1].type if name in explicit else "auto"
        i, entry = entries.get(name, (None, None))
        said = entry is not None and "mirror" in entry.model_fields_set
        if said and edge_type != "auto" and (edge_type == "mirror") != entry.mirror:
            index = explicit[name][0]
            problems.append((("graph", "edges", index, "type"), f"edge {index} joins {name!r} to itself with "
                             f"type {edge_type!r} but the timeline says 'mirror: {str(entry.mirror).lower()}'",
                             "use 'type: auto' on the edge (it follows the timeline) or make them agree"))
        if (entry.mirror if said else edge_type == "mirror"):
            out.add(name)
    return out


def _timeline(task, mirrored: set[str], problems) -> list[Slot]:
    entries = task.graph.timeline  # no timeline: the phases are not stitched
    slots = []
    seen = set()
    for i, entry in enumerate(entries):
        if entry.phase in seen:
            problems.append((("graph", "timeline", i), f"phase {entry.phase!r} appears twice in the timeline",
                             "use 'repeat: N' on one entry for repeated steps"))
        seen.add(entry.phase)
        for r in range(entry.repeat):
            slots.append(Slot(entry.phase, r, entry.phase in mirrored and r % 2 == 1))
    return slots


def _edges(task, mirrored: set[str], repeats: dict[str, int], problems) -> list[Edge]:
    """Edges between two phases, their mirror resolved from the timeline parity."""
    edges = []
    for i, spec in enumerate(task.graph.edges):
        src, src_end, dst, dst_end = _split(spec)
        if src == dst:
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
                problems.append((("graph", "edges", i, "type"), f"with {src!r} repeated {repeats.get(src, 1)} "
                                 f"times its {src_end} instance is {'mirrored' if parity else 'not mirrored'}",
                                 f"use 'type: {want}' or 'type: auto'"))
        tolerance = spec.qdd_tolerance if spec.qdd_tolerance is not None else BETWEEN_PHASES_QDD_TOLERANCE
        edges.append(Edge(i, src, src_end, dst, dst_end, mirror, tuple(spec.shift), bool(spec.acceleration),
                          tolerance))
    return edges


def _own_edges(task, explicit: dict, mirrored: set[str], skeleton) -> dict[str, Edge]:
    """Each phase's edge to itself: its self-edge, or the one a repeated timeline entry implies.

    Implied: end -> start, mirrored as the timeline says, advancing along the
    skeleton's walking DOF, q-ddot within eq. 21's epsilon.
    """
    own = {}
    for name, (i, spec) in explicit.items():
        src, src_end, _, dst_end = _split(spec)
        if src_end == dst_end:
            continue
        tolerance = spec.qdd_tolerance if spec.qdd_tolerance is not None else PERIODIC_QDD_TOLERANCE
        acceleration = True if spec.acceleration is None else spec.acceleration
        own[name] = Edge(i, name, src_end, name, dst_end, name in mirrored, tuple(spec.shift), acceleration, tolerance)
    advancing = (skeleton.roles.forward,) if skeleton.roles.forward is not None else ()
    for entry in task.graph.timeline:
        if entry.repeat > 1 and entry.phase not in own and entry.phase not in explicit:
            own[entry.phase] = Edge(-1, entry.phase, "end", entry.phase, "start", entry.phase in mirrored, advancing,
                                    True, PERIODIC_QDD_TOLERANCE)
    return own


def _check_shifts(task, skeleton, problems) -> None:
    for i, spec in enumerate(task.graph.edges):
        for k, dof in enumerate(spec.shift):
            if dof not in skeleton.dof_index:
                problems.append((("graph", "edges", i, "shift", k), f"unknown DOF {dof!r}",
                                 did_you_mean(dof, skeleton.dof_names, "DOF")))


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
    """Solve order: sources before targets, ties in spec order; a cycle is a problem (networkx)."""
    if not edges:
        return list(phases)  # nothing to order: no networkx import (0.17 s) for a one-phase task
    import networkx as nx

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
