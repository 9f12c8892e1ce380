"""Constraint ``periodic`` (deprecated): a gait step that repeats on itself (paper 000, eqs. 19-21).

The graph owns periodicity now: a timeline entry ``{phase: carry, repeat: 3,
mirror: true}`` or a self-edge ``{from: carry.end, to: carry.start, type:
mirror}`` joins a phase's end to its (mirrored) start for every strategy, and
the stitcher repeats it.  A spec naming ``periodic`` is rejected by ``check``
with that syntax; the class keeps its rows for code that builds it directly.
"""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, check_dofs
from motionspec.units import AngularAcceleration

REPLACEMENT = ("write the periodicity in the graph: '{phase: <this phase>, repeat: N, mirror: true}' in "
               "graph.timeline (a repeated walking step), or a self-edge '{from: <phase>.end, to: <phase>.start, "
               "type: mirror}' in graph.edges; then remove this constraint (see docs/delivery.md)")


class Periodic(ConstraintTerm):
    """Deprecated: the step's end is its start with left and right swapped (eqs. 19-21); use the graph instead.

    q_i(0) = s_i q_m(i)(T) and q-dot_i(0) = s_i q-dot_m(i)(T), with m and s the
    skeleton's left/right mirror map and signs (identity for the upper body:
    continuity), and |q-ddot_i(0) - s_i q-ddot_m(i)(T)| <= epsilon.  The
    ``advancing`` DOFs (default: the skeleton's walking DOF) have no position
    condition: the body advances one step.
    """

    class Params(PluginParams):
        mirror: bool = Field(True, description="Swap left and right DOFs (a walking step); false: plain cycle.")
        advancing: list[str] | None = Field(None, description="DOFs that advance over the step (no position "
                                            "condition); default: the skeleton's walking (forward) DOF.")
        qdd_tolerance: AngularAcceleration = Field(0.05, ge=0, description="epsilon for accelerations (rad/s^2, m/s^2), as the graph's.")

    def check(self, skeleton):
        issues = check_dofs(self.params.advancing, skeleton, field="advancing")
        return [Issue((), "the 'periodic' constraint is deprecated: the graph joins a repeated phase to itself",
                      REPLACEMENT), *issues]

    def advancing(self, skeleton) -> list[str]:
        if self.params.advancing is not None:
            return list(self.params.advancing)
        return [skeleton.roles.forward] if skeleton.roles.forward is not None else []

    def rows(self, ctx):
        sk = ctx.skeleton
        names = sk.dof_names
        perm = sk.mirror_permutation() if self.params.mirror else list(range(sk.n_dof))
        signs = sk.mirror_signs() if self.params.mirror else [1.0] * sk.n_dof
        advancing = self.advancing(sk)
        eps = self.params.qdd_tolerance
        for i, name in enumerate(names):
            other = names[perm[i]]

            def joined(value_at):
                here, there = value_at(0.0, name), value_at(1.0, other)
                return here - there if signs[i] > 0 else here + there

            if name not in advancing:
                yield Row(f"q.{name}", joined(ctx.q_at), 0.0, 0.0)
            yield Row(f"qd.{name}", joined(ctx.qd_at), 0.0, 0.0)
            yield Row(f"qdd.{name}", joined(ctx.qdd_at), -eps, eps)
