"""Constraint ``angle_limits``: bounds on derived angles, e.g. included joint angles (paper 002, eq. 7)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import (
    BetweenNodes, ConstraintTerm, Issue, PluginParams, Window, check_window, limit_rows, unknown_names,
)
from motionspec.units import to_si


class AngleLimits(ConstraintTerm):
    """lower <= alpha(t) <= upper over the phase for derived angles of the skeleton (eq. 7).

    A derived angle is linear in the coordinates (``skeleton.derived_angles``:
    segment angles against the horizontal, included joint angles), so paper
    002's Table 2 limits are written as they are published.  ``between_nodes``
    as for ``joint_limits``: on a B-spline the angle's own control points are
    bounded (the limits hold at every instant); on ``hermite7`` (no convex-hull
    property) or inside a ``during`` window, rows at ``grid_points`` uniform
    times plus the nodes.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        limits: dict[str, tuple[str | float, str | float]] = Field(
            min_length=1, description="Derived angle -> [lower, upper] ('38 deg' or rad).")
        during: Window | None = Field(None, description="Normalized-time window; default: the whole phase.")
        between_nodes: BetweenNodes = Field(
            "hull", description="hull: bound the angle's B-spline control points (whole phase; otherwise as grid); "
            "grid: at the nodes and grid_points uniform times; nodes: at the nodes only (paper 002).")
        grid_points: int = Field(101, ge=2, le=2001, description="Uniform times in the window for 'grid'.")

    def bounds(self) -> dict[str, tuple[float, float]]:
        return {n: (to_si(lo, "radian"), to_si(hi, "radian")) for n, (lo, hi) in self.params.limits.items()}

    def check(self, skeleton):
        issues = unknown_names(list(self.params.limits), list(skeleton.derived_angles), "limits", "derived angle")
        issues += check_window(self.params.during)
        for name, pair in self.params.limits.items():
            try:
                lo, hi = (to_si(v, "radian") for v in pair)
            except ValueError as exc:
                issues.append(Issue(("limits", name), str(exc)))
                continue
            if lo > hi:
                issues.append(Issue(("limits", name), f"lower {pair[0]!r} is above upper {pair[1]!r}", "swap them"))
        return issues

    def rows(self, ctx):
        for name, (lo, hi) in self.bounds().items():
            angle = ctx.skeleton.derived_angles[name]
            yield from limit_rows(ctx, name, angle.value, lo, hi, self.params.between_nodes,
                                  self.params.grid_points, self.params.during)
