"""Cost ``discomfort``: joint displacement from the middle of the phase's boundary postures (paper 000, eq. 22)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import CostTerm, Issue, PluginParams, check_dofs


class Discomfort(CostTerm):
    """Sum over joints of ((q_i - q^_i) / (q_i^U - q_i^L))^2, integrated over the phase (eq. 22, 2nd term).

    q^_i is the average of the phase's initial and final value of joint i —
    the boundary postures the transition connects (imposed by graph edges) —
    so the term keeps a transition from wandering away from the two postures
    it blends.  Normalized by each joint's range of motion.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to include; default: every actuated DOF.")

    def dofs(self, skeleton) -> list[str]:
        return list(self.params.joints) if self.params.joints is not None else skeleton.actuated_dofs

    def check(self, skeleton):
        issues = check_dofs(self.params.joints, skeleton)
        if issues:
            return issues
        for i, name in enumerate(self.dofs(skeleton)):
            if skeleton.joint(name).limits is None:
                issues.append(Issue(("joints", i) if self.params.joints else (), f"DOF {name!r} has no range of motion",
                                    "list only DOFs with limits"))
        return issues

    def integrand(self, ctx, k):
        last = ctx.n_nodes - 1
        total = 0.0
        for name in self.dofs(ctx.skeleton):
            lo, hi = ctx.skeleton.joint(name).limits
            middle = 0.5 * (ctx.q(0, name) + ctx.q(last, name))
            d = (ctx.q(k, name) - middle) / (hi - lo)
            total = total + d * d
        return total
