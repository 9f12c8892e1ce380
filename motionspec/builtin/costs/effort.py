"""Cost ``effort``: joint moments relative to joint strengths, squared (paper 002, eq. 3)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import CostTerm, Issue, PluginParams, check_dofs


class Effort(CostTerm):
    """Sum over joints of (M_i / S_i)^2, integrated over the phase (eq. 3): physical effort.

    S_i is the joint's strength in N m: given per DOF in ``strengths`` (the
    spec states their source), or by default the larger magnitude of the
    skeleton's effort limits (peak isometric torques of the preset).
    """

    class Params(PluginParams):
        strengths: dict[str, float] = Field(default_factory=dict, description="DOF -> strength S_i (N m).")
        joints: list[str] | None = Field(None, description="DOFs to include; default: every actuated DOF.")

    def dofs(self, skeleton) -> list[str]:
        return list(self.params.joints) if self.params.joints is not None else skeleton.actuated_dofs

    def strength(self, skeleton, dof: str) -> float:
        if dof in self.params.strengths:
            return self.params.strengths[dof]
        lo, hi = skeleton.joint(dof).effort_limits
        return max(abs(lo), abs(hi))

    def check(self, skeleton):
        issues = check_dofs(self.params.joints, skeleton, actuated=True)
        issues += check_dofs(list(self.params.strengths), skeleton, field="strengths", actuated=True)
        for name, value in self.params.strengths.items():
            if value <= 0:
                issues.append(Issue(("strengths", name), f"strength must be positive, got {value}"))
        if not issues:
            for name in self.dofs(skeleton):
                if name not in self.params.strengths and skeleton.joint(name).effort_limits is None:
                    issues.append(Issue(("strengths",), f"no strength for {name!r}", f"add '{name}: <N m>'"))
        return issues

    def integrand(self, ctx, k):
        total = 0.0
        for name in self.dofs(ctx.skeleton):
            ratio = ctx.tau(k, name) / self.strength(ctx.skeleton, name)
            total = total + ratio * ratio
        return total
