"""Constraint ``rest``: zero joint velocities at the phase's ends."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PhaseTime, PluginParams, Row, check_dofs, fraction


class Rest(ConstraintTerm):
    """q-dot_i(t) = 0 for the listed DOFs at the listed times: the subject starts or ends at rest.

    Lifting starts from standing still and ends holding the box still, which
    is how the measured trials begin and end.  With ``accelerations: true``
    q-ddot_i = 0 there too: the motion leaves (or reaches) rest smoothly, so the
    ground reaction at that instant is the static one instead of jumping (zero
    velocity alone lets the lift start with a jolt: 1.28 x the static vertical
    force at t = 0 in the bundled lift).  A clamped cubic B-spline spends three
    control points per DOF on both conditions at an end: give it enough.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        at: list[PhaseTime] = Field(default_factory=lambda: ["start", "end"], min_length=1)
        joints: list[str] | None = Field(None, description="DOFs at rest; default: all.")
        accelerations: bool = Field(False, description="Also q-ddot = 0 at those times: a smooth start or stop "
                                    "(the ground reaction there is the static one).")

    def check(self, skeleton):
        return check_dofs(self.params.joints, skeleton)

    def rows(self, ctx):
        names = self.params.joints if self.params.joints is not None else ctx.skeleton.dof_names
        for at in self.params.at:
            s = fraction(at)
            for name in names:
                yield Row(f"{name}@{at}", ctx.qd_at(s, name), 0.0, 0.0, s=s)
                if self.params.accelerations:
                    yield Row(f"{name}.qdd@{at}", ctx.qdd_at(s, name), 0.0, 0.0, s=s)
