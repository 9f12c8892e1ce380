"""Constraint ``grasp``: both hands on the sides of a box held between them (paper 001, eqs. 15-16)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PhaseInfo, PluginParams, Row, Skeleton, check_points
from motionspec.units import Length


class Grasp(ConstraintTerm):
    """The two grip points ``distance`` apart (eq. 15) and at the same height (eq. 16), at every node.

    Eq. 15 keeps the distance between the hands equal to the box width (rows on
    the squared distance, smooth everywhere, within ``tolerance``); eq. 16 keeps
    the box parallel to the ground by holding both hands at the same height.
    ``aligned`` also puts them at the same antero-posterior position (x), so the
    line between the hands is the box's medio-lateral axis: a box held square
    in front of the body.  The load between two grip points (``load.grip.point:
    [grip_r, grip_l]``) has its centre midway between them.
    """

    class Params(PluginParams):
        points: tuple[str, str] = Field(("grip_r", "grip_l"), description="The right and left grip points.")
        distance: Length | None = Field(None, gt=0, description="Distance between the grip points (m); default: "
                                        "the load's width (eq. 15).")
        tolerance: Length = Field(0.005, ge=0, description="Allowed deviation of the distance and of the height "
                                  "difference (m).")
        aligned: bool = Field(True, description="Also equal antero-posterior positions (a box held square).")

    def check(self, skeleton: Skeleton, phase: PhaseInfo) -> list[Issue]:
        issues = check_points(list(self.params.points), skeleton, "points", kind="grip")
        if self.params.distance is None and (phase.load is None or phase.load.size is None):
            issues.append(Issue(("distance",), "grasp needs the distance between the hands, and this phase holds no valid "
                                "load whose width gives it", "add a 'load:' section or give 'distance: 0.35 m'"))
        return issues

    def distance(self, ctx) -> float:
        return self.params.distance if self.params.distance is not None else float(ctx.load.size[1])

    def rows(self, ctx):
        right, left = self.params.points
        d, tol = self.distance(ctx), self.params.tolerance
        low, high = max(d - tol, 0.0) ** 2, (d + tol) ** 2
        for k in range(ctx.n_nodes):
            a, b = ctx.point(k, right).p, ctx.point(k, left).p
            gap = [a[i] - b[i] for i in range(3)]
            s = ctx.s[k]
            yield Row(f"distance@{k}", gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2], low, high, s=s)
            yield Row(f"level@{k}", gap[2], -tol, tol, s=s)
            if self.params.aligned:
                yield Row(f"square@{k}", gap[0], -tol, tol, s=s)
