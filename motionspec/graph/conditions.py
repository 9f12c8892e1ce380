"""The graph's boundary conditions as equations: continuity, left/right mirror, periodicity, shifted DOFs.

An edge ``from: A.<end>, to: B.<end>`` says: at B's end, each matched
quantity equals the (mirrored) quantity of A's end,

    kind_i(B, s_B) = sign_i * kind_perm(i)(A, s_A)      kind in q, q-dot, q-ddot

with ``perm``/``sign`` the skeleton's left/right mirror (identity and +1 for a
continuity edge), the ``shift`` DOFs left out of the position condition (the
two ends may differ by a constant there: a frame offset, or the step a
repeated gait cycle advances) and q-ddot matched within a tolerance when the
edge asks for it.  ``matches`` lists these equations once; three builders turn
them into rows:

* ``PhaseLink`` — a phase joined to itself (a self-edge, or a phase the
  timeline repeats): rows inside the phase, used by every strategy
  (paper 000, eqs. 19-21);
* ``BoundaryValues`` — the sequential strategy: the target end equal to the
  source's solved values (eq. 23);
* ``graph.simultaneous`` — rows between two phases' blocks of one model.

These terms are the framework's, not plugins: no registry name is involved,
and a third party's phase gets the same conditions by declaring the same edges.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from pydantic import Field

from motionspec.registry.plugin import ConstraintTerm, PluginParams, Row

End = Literal["start", "end"]
KINDS = ("q", "qd", "qdd")


@dataclass(frozen=True)
class Match:
    """kind.dof at the target end = sign * kind.source_dof at the source end, within [lower, upper] (SI)."""

    kind: str
    dof: str
    source_dof: str
    sign: float = 1.0
    lower: float = 0.0
    upper: float = 0.0

    @property
    def label(self) -> str:
        return f"{self.kind}.{self.dof}"


def matches(edge, skeleton, *, acceleration: bool, qdd_tolerance: float) -> list[Match]:
    """The equations of ``edge`` for ``skeleton``, kind-major (all q, then q-dot, then q-ddot), DOF order.

    ``acceleration``: also match q-ddot, within +-``qdd_tolerance``.
    """
    names = skeleton.dof_names
    if edge.mirror:
        perm, signs = skeleton.mirror_permutation(), skeleton.mirror_signs()
    else:
        perm, signs = range(len(names)), [1.0] * len(names)
    out = []
    for kind in KINDS if acceleration else KINDS[:2]:
        tol = qdd_tolerance if kind == "qdd" else 0.0
        for i, name in enumerate(names):
            if kind == "q" and name in edge.shift:
                continue
            out.append(Match(kind, name, names[int(perm[i])], float(signs[i]), -tol if tol else 0.0, tol))
    return out


def _at(end: str) -> float:
    return 0.0 if end == "start" else 1.0


class PhaseLink(ConstraintTerm):
    """One end of a phase equal to its (mirrored) other end: a gait step that repeats on itself (eqs. 19-21).

    The graph adds it for a self-edge ``{from: step.end, to: step.start}`` or a
    timeline entry ``{phase: step, repeat: N}``; rows are ordered by DOF
    (q, q-dot, q-ddot of each DOF in turn).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        edge: str = Field(description="The edge this comes from (for reports), e.g. 'carry.end -> carry.start'.")
        at: End = Field(description="The end the condition is imposed on.")
        source_at: End = Field(description="The end its values come from.")
        matches: list[tuple[str, str, str, float, float, float]] = Field(
            description="(kind, dof, source dof, sign, lower, upper) per row (``Match``).")
        mirror: bool = Field(False, description="The source end is mirrored (left and right swapped).")
        wrenches: bool = Field(False, description="Also join the contact bodies' ground wrenches (with q-ddot).")

    def rows(self, ctx):
        from motionspec.compile.contact import wrench_seam_rows

        p = self.params
        s, source = _at(p.at), _at(p.source_at)
        by_dof = {n: i for i, n in enumerate(ctx.skeleton.dof_names)}
        ordered = sorted(p.matches, key=lambda m: (by_dof[m[1]], KINDS.index(m[0])))
        for kind, dof, other, sign, lower, upper in ordered:
            value_at = getattr(ctx, f"{kind}_at")
            here, there = value_at(s, dof), value_at(source, other)
            yield Row(f"{kind}.{dof}", here - there if sign > 0 else here + there, lower, upper)
        if p.wrenches:
            node = {"start": 0, "end": ctx.n_nodes - 1}
            rename = ctx.skeleton.mirror_name if p.mirror else (lambda name: name)
            for label, expr in wrench_seam_rows(ctx, node[p.at], ctx, node[p.source_at], rename, p.mirror):
                yield Row(label, expr, 0.0, 0.0)


class BoundaryValues(ConstraintTerm):
    """A phase end equal to numbers: another phase's solved boundary state through an edge (eq. 23)."""

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    bound_params = ('values',)  # their numbers enter row bounds only

    class Params(PluginParams):
        at: End = Field(description="Which end of this phase.")
        source: str = Field(description="Where the values come from (for reports), e.g. 'lift.end'.")
        values: list[tuple[str, str, float, float]] = Field(description="(kind, dof, lower, upper) per row (SI).")

    def guess(self, skeleton):
        return [(_at(self.params.at), {dof: 0.5 * (lo + hi) for kind, dof, lo, hi in self.params.values
                                       if kind == "q"})]

    def rows(self, ctx):
        s = _at(self.params.at)
        for kind, dof, lower, upper in self.params.values:
            yield Row(f"{kind}.{dof}", getattr(ctx, f"{kind}_at")(s, dof), lower, upper, s=s)


class ContactAtRest(ConstraintTerm):
    """At a phase end another phase continues from, the bodies in contact with the floor do not slide.

    Inside a phase the support points of a body in contact stay within the contact's tolerance of the
    floor at every node, which bounds how fast they can move there; at the phase's ends nothing does.
    Solved alone, the delivery's lift ended with both feet flat on the floor sliding at 6 cm/s and the
    carry began with its just-landed foot sliding at 15 cm/s; a transition joined to those ends inherits
    q and q-dot (the sequential strategy: exactly) and so started with its stance foot sliding, which it
    could not stop within its first node interval: both transitions were locally infeasible
    (docs/delivery.md, "Sequential against simultaneous").  The sequential strategy adds this term at
    the *source* end of every edge (once per phase end; for a phase joined to itself only at its own
    edge's source end, since the periodicity carries it to the other: rows at both would be redundant
    and IPOPT then stopped at its iteration limit on the carry), so the target, which takes that end's
    q and q-dot, gets no second copy.  Planar models (``compile.contact.at_rest_rows``).
    """

    class Params(PluginParams):
        at: End = Field(description="The phase end whose contact bodies are at rest.")
        edges: list[str] = Field(description="The edges continuing from that end (for reports).")

    def rows(self, ctx):
        from motionspec.compile.contact import at_rest_rows

        k = 0 if self.params.at == "start" else ctx.n_nodes - 1
        for label, value in at_rest_rows(ctx, k):
            yield Row(label, value, 0.0, 0.0, s=_at(self.params.at))


def at_rest_terms(phase: str, edges, own=None) -> list:
    """The ``ContactAtRest`` terms of ``phase``: one per end that an edge (``edges``, between phases) leaves."""
    from motionspec.compile.problem import Term

    ends: dict[str, list[str]] = {}
    for edge in edges:
        if edge.source == phase:
            ends.setdefault(edge.source_end, []).append(edge.label)
    if own is not None and ends:  # the periodicity joins the two ends: one of them carries the rows
        ends = {own.source_end: sorted(label for labels in ends.values() for label in labels)}
    return [Term(f"at_rest_{end}", "graph.contact_at_rest", "constraint", ContactAtRest(ContactAtRest.Params(
        at=end, edges=labels))) for end, labels in sorted(ends.items())]


def link_term(edge, skeleton):
    """The framework term of a phase's own edge (its periodicity)."""
    from motionspec.compile.problem import Term

    found = matches(edge, skeleton, acceleration=edge.acceleration, qdd_tolerance=edge.qdd_tolerance)
    params = PhaseLink.Params(edge=edge.label, at=edge.target_end, source_at=edge.source_end,
                              matches=[(m.kind, m.dof, m.source_dof, m.sign, m.lower, m.upper) for m in found],
                              mirror=edge.mirror, wrenches=bool(edge.acceleration))
    return Term("periodicity", "graph.periodicity", "constraint", PhaseLink(params))


def boundary_term(edge, state: dict[str, dict[str, float]], skeleton):
    """The sequential strategy's term for ``edge``'s target: its end equal to the source end's ``state``.

    ``state`` is {kind: {dof: value}} at the source end (``sequential.boundary_state``).
    """
    from motionspec.compile.problem import Term

    values = []
    for m in matches(edge, skeleton, acceleration=edge.acceleration, qdd_tolerance=edge.qdd_tolerance):
        value = m.sign * float(state[m.kind][m.source_dof])
        values.append((m.kind, m.dof, value + m.lower, value + m.upper))
    source = f"{edge.source}.{edge.source_end}" + (" (mirrored)" if edge.mirror else "")
    params = BoundaryValues.Params(at=edge.target_end, source=source, values=values)
    return Term(f"from_{edge.source}_{edge.source_end}", "boundary", "constraint", BoundaryValues(params))
