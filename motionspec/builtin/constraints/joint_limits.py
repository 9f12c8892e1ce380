"""Constraint ``joint_limits``: q^L <= q(t) <= q^U at every node (paper 000, eq. 10)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, check_dofs, dof_quantity


class JointLimits(ConstraintTerm):
    """Keep every joint coordinate inside its range of motion at every node (eq. 10).

    Limits come from the skeleton (preset ranges of motion); ``override`` replaces
    them per DOF, e.g. ``override: {knee_r: ['0 deg', '120 deg']}``.
    """

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to limit; default: every DOF that has limits.")
        override: dict[str, tuple[str | float, str | float]] = Field(
            default_factory=dict, description="Per-DOF [lower, upper]; angles with units ('-10 deg') or SI."
        )

    def limits(self, skeleton) -> dict[str, tuple[float, float]]:
        names = self.params.joints if self.params.joints is not None else skeleton.dof_names
        out = {}
        for name in names:
            joint = skeleton.joint(name)
            if name in self.params.override:
                lo, hi = (dof_quantity(v, joint) for v in self.params.override[name])
                out[name] = (lo, hi)
            elif joint.limits is not None:
                out[name] = joint.limits
        return out

    def check(self, skeleton):
        issues = check_dofs(self.params.joints, skeleton)
        issues += check_dofs(list(self.params.override), skeleton, field="override")
        if issues:
            return issues
        for name, pair in self.params.override.items():
            try:
                lo, hi = (dof_quantity(v, skeleton.joint(name)) for v in pair)
            except ValueError as exc:
                issues.append(Issue(("override", name), str(exc)))
                continue
            if lo > hi:
                issues.append(Issue(("override", name), f"lower limit {pair[0]!r} is above upper limit {pair[1]!r}",
                                    "swap the two values"))
        return issues

    def rows(self, ctx):
        for name, (lo, hi) in self.limits(ctx.skeleton).items():
            for k in range(ctx.n_nodes):
                yield Row(f"{name}@{k}", ctx.q(k, name), lo, hi, s=ctx.s[k])
