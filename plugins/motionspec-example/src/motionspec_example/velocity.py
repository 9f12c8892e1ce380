"""Cost ``example.velocity_squared``: a smoothness term on joint angular velocities."""

from pydantic import Field

from motionspec.plugin import Context, CostTerm, Issue, PluginParams, Scalar, Skeleton, check_dofs
from motionspec.units import AngularVelocity


class VelocitySquared(CostTerm):
    """Sum of squared joint velocities (rad^2/s^2), integrated over the phase.

    Penalizes fast joint motion, a common smoothness proxy.  ``scale`` (rad/s)
    makes the term dimensionless: (q-dot / scale)^2.
    """

    class Params(PluginParams):
        joints: list[str] = Field(min_length=1, description="DOFs whose velocities are penalized.")
        scale: AngularVelocity = Field(1.0, gt=0, description="Reference angular velocity (rad/s).")

    def check(self, skeleton: Skeleton) -> list[Issue]:
        return check_dofs(self.params.joints, skeleton, field="joints")

    def integrand(self, ctx: Context, k: int) -> Scalar:
        return sum((ctx.qd(k, name) / self.params.scale) ** 2 for name in self.params.joints)
