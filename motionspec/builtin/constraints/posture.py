"""Constraint ``posture``: joint values within a tolerance of given values at given times (paper 000, eq. 16)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import (
    ConstraintTerm, Issue, JointKind, PhaseTime, PluginParams, Row, check_dofs, dof_quantity, fraction,
)
from motionspec.units import Angle, Length


class Posture(ConstraintTerm):
    """|q_i(t) - q_i^E| <= epsilon for the listed DOFs at one time of the phase (eq. 16).

    Used for measured start and end postures (epsilon = 10 deg in the paper).
    Revolute values are angles ('35 deg'), prismatic values lengths ('0.93 m').
    """

    class Params(PluginParams):
        at: PhaseTime = Field(description="'start', 'end', or a fraction of the phase duration.")
        values: dict[str, str | float] = Field(min_length=1, description="DOF -> target value (angle or length).")
        tolerance: Angle = Field(0.17453292519943295, ge=0, description="epsilon for revolute DOFs (default 10 deg).")
        position_tolerance: Length = Field(0.02, ge=0, description="epsilon for prismatic DOFs (m).")

    def check(self, skeleton):
        issues = check_dofs(list(self.params.values), skeleton, field="values")
        if issues:
            return issues
        for name, value in self.params.values.items():
            try:
                dof_quantity(value, skeleton.joint(name))
            except ValueError as exc:
                issues.append(Issue(("values", name), str(exc)))
        return issues

    def targets(self, skeleton) -> dict[str, tuple[float, float]]:
        """DOF -> (target, tolerance) in SI."""
        out = {}
        for name, value in self.params.values.items():
            joint = skeleton.joint(name)
            tol = self.params.tolerance if joint.kind is JointKind.REVOLUTE else self.params.position_tolerance
            out[name] = (dof_quantity(value, joint), tol)
        return out

    def guess(self, skeleton) -> list[tuple[float, dict[str, float]]]:
        """The targets double as the initial guess at this time."""
        return [(fraction(self.params.at), {name: t for name, (t, _) in self.targets(skeleton).items()})]

    def rows(self, ctx):
        s = fraction(self.params.at)
        for name, (target, tol) in self.targets(ctx.skeleton).items():
            yield Row(f"{name}@{self.params.at}", ctx.q_at(s, name), target - tol, target + tol, s=s)
