"""Cost ``torque_squared``: normalized joint torque squared (paper 000, eq. 9)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import CostTerm, Issue, PluginParams, check_dofs


class TorqueSquared(CostTerm):
    """Sum over joints of (tau_i / (tau_i^U - tau_i^L))^2, integrated over the phase (eq. 9).

    Normalizing by each joint's torque range makes strong and weak joints
    comparable, so the optimizer does not simply offload the hips onto the
    ankles.  The limits are the skeleton's effort limits (peak isometric
    torques for the presets).  Units of the integrand: 1; of the cost: s.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to include; default: every actuated DOF.")
        normalize: bool = Field(True, description="Divide each torque by its range tau^U - tau^L.")

    def dofs(self, skeleton) -> list[str]:
        return list(self.params.joints) if self.params.joints is not None else skeleton.actuated_dofs

    def check(self, skeleton):
        issues = check_dofs(self.params.joints, skeleton, actuated=True)
        if self.params.normalize and not issues:
            for i, name in enumerate(self.dofs(skeleton)):
                if skeleton.joint(name).effort_limits is None:
                    where = ("joints", i) if self.params.joints is not None else ()
                    issues.append(Issue(where, f"DOF {name!r} has no effort limits to normalize by",
                                        "set 'normalize: false' or give the joint effort_limits"))
        return issues

    def integrand(self, ctx, k):
        total = 0.0
        for name in self.dofs(ctx.skeleton):
            tau = ctx.tau(k, name)
            if self.params.normalize:
                lo, hi = ctx.effort_limits(name)  # the subject's parameters in the NLP
                tau = tau / (hi - lo)
            total = total + tau * tau
        return total
