"""Constraint ``periodic``: a gait step that repeats on itself (paper 000, eqs. 19-21)."""

from __future__ import annotations

from pydantic import Field

from motionspec.builtin.common import check_dofs
from motionspec.registry.plugin import ConstraintTerm, PluginParams, Row
from motionspec.units import AngularAcceleration


class Periodic(ConstraintTerm):
    """The step's end is its start with left and right legs swapped (eqs. 19-21).

    q_i(0) = q_m(i)(T) and q-dot_i(0) = q-dot_m(i)(T), with m the left/right
    mirror of the skeleton (identity for the upper body: continuity), and
    |q-ddot_i(0) - q-ddot_m(i)(T)| <= epsilon.  The forward translation is
    excluded from the position condition: the body advances one step.  The
    next step of the stitched motion is this one mirrored and moved forward.
    """

    class Params(PluginParams):
        mirror: bool = Field(True, description="Swap left and right DOFs (a walking step); false: plain cycle.")
        advancing: list[str] = Field(default_factory=lambda: ["pelvis_tx"],
                                     description="DOFs that advance over the step (no position condition).")
        qdd_tolerance: AngularAcceleration = Field(1.0, ge=0, description="epsilon for accelerations (rad/s^2, m/s^2).")

    def check(self, skeleton):
        return check_dofs(self.params.advancing, skeleton, field="advancing")

    def rows(self, ctx):
        sk = ctx.skeleton
        names = sk.dof_names
        perm = sk.mirror_permutation() if self.params.mirror else list(range(sk.n_dof))
        eps = self.params.qdd_tolerance
        for i, name in enumerate(names):
            other = names[perm[i]]
            if name not in self.params.advancing:
                yield Row(f"q.{name}", ctx.q_at(0.0, name) - ctx.q_at(1.0, other), 0.0, 0.0)
            yield Row(f"qd.{name}", ctx.qd_at(0.0, name) - ctx.qd_at(1.0, other), 0.0, 0.0)
            yield Row(f"qdd.{name}", ctx.qdd_at(0.0, name) - ctx.qdd_at(1.0, other), -eps, eps)
