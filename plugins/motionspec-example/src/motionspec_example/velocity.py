"""Cost ``example.velocity_squared``: a smoothness term on joint angular velocities."""

from pydantic import Field

from motionspec import CostTerm, PluginParams
from motionspec.registry.plugin import unknown_names


class VelocitySquared(CostTerm):
    """Sum of squared joint velocities (rad^2/s^2), integrated over the phase.

    Penalizes fast joint motion, a common smoothness proxy.  ``scale`` (rad/s)
    makes the term dimensionless: (q-dot / scale)^2.
    """

    class Params(PluginParams):
        joints: list[str] = Field(min_length=1, description="DOFs whose velocities are penalized.")
        scale: float = Field(1.0, gt=0, description="Reference angular velocity (rad/s).")

    def check(self, skeleton):
        return unknown_names(self.params.joints, skeleton.dof_names, "joints")

    def integrand(self, ctx, k):
        return sum((ctx.qd(k, name) / self.params.scale) ** 2 for name in self.params.joints)
