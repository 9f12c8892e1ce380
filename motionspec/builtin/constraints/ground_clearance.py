"""Constraint ``ground_clearance``: points stay on or above the floor (paper 000, eq. 13)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, Window, check_points, check_window, nodes_in
from motionspec.units import Length


class GroundClearance(ConstraintTerm):
    """Keep the listed points at least ``min_height`` above the floor at every node (eq. 13).

    Points in contact are pinned by ``foot_contact``; this keeps every other
    foot point from penetrating the ground (y_j >= 0 in the paper).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        points: list[str] | None = Field(None, description="Points to keep above the floor; default: all contact points.")
        min_height: Length = Field(0.0, description="Required height above z = 0 (m).")
        during: Window | None = Field(None, description="Normalized-time window; default: the whole phase.")

    def names(self, skeleton) -> list[str]:
        if self.params.points is not None:
            return list(self.params.points)
        return [p.name for p in skeleton.points_of_kind("contact")]

    def check(self, skeleton):
        return check_points(self.params.points or [], skeleton, "points") + check_window(self.params.during)

    def rows(self, ctx):
        for name in self.names(ctx.skeleton):
            for k in nodes_in(ctx, self.params.during):
                yield Row(f"{name}@{k}", ctx.point(k, name).p[2], self.params.min_height, None, s=ctx.s[k])
