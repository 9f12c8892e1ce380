"""Constraint ``torque_limits``: tau^L <= tau(t) <= tau^U at every node (paper 000, eq. 11), optionally at the
midpoints between the nodes too."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, check_dofs


class TorqueLimits(ConstraintTerm):
    """Keep every joint torque within the joint's strength at every node (eq. 11).

    Limits are the skeleton's effort limits (for presets: peak isometric
    torques scaled to the subject), optionally scaled by ``fraction`` to
    model a weaker subject or a safety margin.

    With ``between_nodes`` the same bounds hold between the nodes too
    (``ctx.tau_at``), where a torque can otherwise peak above them on the
    output grid (docs/plausibility.md, ``torque_within_strength``): at the
    midpoint of every two nodes and at every interior knot of a B-spline
    transcription (q-ddot is piecewise linear there, so torques peak at the
    knots; rows at the midpoints alone left a 143 % peak at a knot 10 ms from
    them in the delivery, docs/delivery.md).  The
    contact wrenches there are the interpolated node wrenches, each body given
    an equal share of what the interpolation misses: the result samples'
    definition while no contact condition binds (``contact.between_wrenches``).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to limit; default: every actuated DOF with limits.")
        fraction: float = Field(1.0, gt=0, le=10, description="Multiplies the effort limits (1 = full strength).")
        between_nodes: bool = Field(False, description="Also between the nodes: at their midpoints and at the "
                                    "B-spline's interior knots (the torque peaks between nodes on the output grid).")

    def check(self, skeleton):
        issues = check_dofs(self.params.joints, skeleton, actuated=True)
        if not issues and self.params.joints is not None:
            for i, name in enumerate(self.params.joints):
                if skeleton.joint(name).effort_limits is None:
                    issues.append(Issue(("joints", i), f"DOF {name!r} has no effort limits", "remove it from the list"))
        return issues

    def rows(self, ctx):
        sk = ctx.skeleton
        names = self.params.joints if self.params.joints is not None else sk.actuated_dofs
        for name in names:
            limits = sk.joint(name).effort_limits
            if limits is None:
                continue
            lo, hi = (self.params.fraction * v for v in limits)
            for k in range(ctx.n_nodes):
                yield Row(f"{name}@{k}", ctx.tau(k, name), lo, hi, s=ctx.s[k])
                for label, s in (ctx.between_times(k) if self.params.between_nodes else ()):
                    yield Row(f"{name}@{label}", ctx.tau_at(s, name), lo, hi, s=s)

