"""Constraint ``joint_limits``: q^L <= q(t) <= q^U for all t (paper 000, eq. 10), not only at the nodes."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import (
    BetweenNodes, ConstraintTerm, Issue, PluginParams, check_dofs, dof_quantity, limit_rows,
)


class JointLimits(ConstraintTerm):
    """Keep every joint coordinate inside its range of motion over the whole phase (eq. 10).

    Limits come from the skeleton (preset ranges of motion); ``override`` replaces
    them per DOF, e.g. ``override: {knee_r: ['0 deg', '120 deg']}``.  The paper
    imposes eq. 10 at its evaluation times only, and the curve may leave the
    range between them (0.1 deg on the bundled delivery).  ``between_nodes: hull``
    (the default) bounds the B-spline's control points instead, which keeps the
    whole curve inside (convex-hull property; conservative, and fewer rows than
    nodes); transcriptions without that property (``hermite7``) get rows at
    ``grid_points`` uniform times plus the nodes; ``nodes`` is the paper's form.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to limit; default: every DOF that has limits.")
        override: dict[str, tuple[str | float, str | float]] = Field(
            default_factory=dict, description="Per-DOF [lower, upper]; angles with units ('-10 deg') or SI."
        )
        between_nodes: BetweenNodes = Field(
            "hull", description="hull: bound the B-spline control points, so the limits hold at every instant "
            "(other transcriptions: as grid); grid: at the nodes and grid_points uniform times; nodes: at the "
            "nodes only (paper 000).")
        grid_points: int = Field(101, ge=2, le=2001, description="Uniform times per phase for 'grid' (plus the nodes).")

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
            yield from limit_rows(ctx, name, lambda q, name=name: q(name), lo, hi, self.params.between_nodes,
                                  self.params.grid_points)
