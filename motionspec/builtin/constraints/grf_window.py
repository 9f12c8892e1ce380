"""Constraint ``grf_window``: a foot's vertical ground reaction near given values (paper 001, eq. 20)."""

from __future__ import annotations

from pydantic import Field, model_validator

from motionspec.plugin import (ConstraintTerm, Issue, PhaseInfo, PhaseTime, PluginParams, Row, Skeleton,
                              check_node_time, fraction, node_at)
from motionspec.units import Force


class GrfTarget(PluginParams):
    """One target: at a node time, the foot's vertical force in newtons, or its share of both feet's."""

    at: PhaseTime = Field(description="'start', 'end', or a fraction of the phase duration (a node time).")
    fz: Force | None = Field(None, description="Target vertical force of the foot (N).")
    share: float | None = Field(None, ge=0, le=1, description="Target as a fraction of the total vertical ground "
                                "force at that instant (0.5: an even split between two feet).")

    @model_validator(mode="after")
    def _one_target(self):
        if (self.fz is None) == (self.share is None):
            raise ValueError("give the target either as 'fz' (N) or as 'share' (of the total vertical force)")
        return self


class GrfWindow(ConstraintTerm):
    """|F_z,foot(t) - target(t)| <= tolerance at the listed times (eq. 20: +-40 N at 0, T/3, T/2, 2T/3, T).

    F_z,foot is the vertical force the floor exerts on the foot's contact
    bodies (``bodies``, e.g. a rear foot and a forefoot) at a node.  Paper 001
    takes the targets from force plates; ``share`` states a split instead (half
    of the total at rest: a symmetric stance), which needs no measurement.
    """

    class Params(PluginParams):
        bodies: list[str] = Field(min_length=1, description="The foot's contact bodies (in ground_contact).")
        targets: list[GrfTarget] = Field(min_length=1, description="Times and target forces.")
        tolerance: Force = Field(40.0, gt=0, description="Allowed deviation (N; paper 001: 40 N).")

    def check(self, skeleton: Skeleton, phase: PhaseInfo) -> list[Issue]:  # noqa: ARG002
        issues = []
        for i, body in enumerate(self.params.bodies):
            if phase.contact and body not in phase.contact:
                issues.append(Issue(("bodies", i), f"{body!r} is not in the phase's ground_contact "
                                    f"({', '.join(phase.contact)})", "name a contact body of this phase"))
        for i, target in enumerate(self.params.targets):
            issues += check_node_time(target.at, phase, ("targets", i, "at"))
        return issues

    def rows(self, ctx):
        tol = self.params.tolerance
        for target in self.params.targets:
            s, k = fraction(target.at), node_at(ctx, target.at)
            fz = sum(ctx.contact_wrench(k, body)[0][2] for body in self.params.bodies)
            if target.share is not None:
                goal = target.share * ctx.ground_wrench(k)[0][2]
                yield Row(f"fz@{target.at}", fz - goal, -tol, tol, s=s)
            else:
                yield Row(f"fz@{target.at}", fz, target.fz - tol, target.fz + tol, s=s)
