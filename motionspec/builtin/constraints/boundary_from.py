"""Constraint ``boundary_from``: a phase end equal to another phase's boundary state (paper 000, eq. 23)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, check_dofs


class BoundaryFrom(ConstraintTerm):
    """q(t_b) = q^B and q-dot(t_b) = q-dot^B at this phase's start or end (eq. 23).

    The framework adds one for every graph edge into a phase, with the values
    of the source phase's solution (mirrored for the next gait step).  Optional
    ``qdd`` values are matched within ``qdd_tolerance`` (acceleration
    continuity, which the paper left out and which removes torque jumps).
    """

    class Params(PluginParams):
        at: Literal["start", "end"] = Field(description="Which end of this phase.")
        source: str = Field("", description="Where the values come from (for reports), e.g. 'lift.end'.")
        q: dict[str, float] = Field(description="DOF -> value (SI).")
        qd: dict[str, float] = Field(default_factory=dict, description="DOF -> velocity (SI).")
        qdd: dict[str, float] = Field(default_factory=dict, description="DOF -> acceleration (SI).")
        qdd_tolerance: float = Field(1.0, ge=0, description="Allowed acceleration mismatch (SI).")

    def check(self, skeleton):
        return (check_dofs(list(self.params.q), skeleton, "q") + check_dofs(list(self.params.qd), skeleton, "qd")
                + check_dofs(list(self.params.qdd), skeleton, "qdd"))

    def guess(self, skeleton):
        return [(0.0 if self.params.at == "start" else 1.0, dict(self.params.q))]

    def rows(self, ctx):
        s = 0.0 if self.params.at == "start" else 1.0
        tol = self.params.qdd_tolerance
        for name, value in self.params.q.items():
            yield Row(f"q.{name}", ctx.q_at(s, name), value, value, s=s)
        for name, value in self.params.qd.items():
            yield Row(f"qd.{name}", ctx.qd_at(s, name), value, value, s=s)
        for name, value in self.params.qdd.items():
            yield Row(f"qdd.{name}", ctx.qdd_at(s, name), value - tol, value + tol, s=s)
