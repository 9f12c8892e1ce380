"""Constraint ``zmp_in_support``: zero-moment point inside the foot support region (paper 000, eq. 14)."""

from __future__ import annotations

from pydantic import Field

from motionspec.builtin.common import check_points
from motionspec.registry.plugin import ConstraintTerm, PluginParams, Row
from motionspec.units import Length


class ZmpInSupport(ConstraintTerm):
    """Keep the ZMP between the rear-most and front-most support points at every node (eq. 14).

    In the sagittal plane the support region is the interval between a rear
    point (a heel) and a front point (a toe).  The ZMP x = -M_Oy / F_z is
    written multiplied through by F_z / (m g) — sign-preserving while the
    ground pushes up — so the constraint has no division and is in metres:
    (x_zmp - x_rear - margin) F_z / (m g) >= 0 and (x_front - margin - x_zmp) F_z / (m g) >= 0.
    """

    class Params(PluginParams):
        rear: str = Field(description="Contact point bounding the support region from behind (e.g. heel_r).")
        front: str = Field(description="Contact point bounding it in front (e.g. toe_r).")
        margin: Length = Field(0.0, ge=0, description="Keep the ZMP this far inside the region (m).")

    def check(self, skeleton):
        return check_points([self.params.rear], skeleton, "rear") + check_points([self.params.front], skeleton, "front")

    def rows(self, ctx):
        weight = ctx.total_weight
        m = self.params.margin
        for k in range(ctx.n_nodes):
            force, moment = ctx.ground_wrench(k)
            x_rear = ctx.point(k, self.params.rear).p[0]
            x_front = ctx.point(k, self.params.front).p[0]
            moment_y = moment[1]
            fz = force[2]
            yield Row(f"rear@{k}", (-moment_y - (x_rear + m) * fz) / weight, 0.0, None, s=ctx.s[k])
            yield Row(f"front@{k}", ((x_front - m) * fz + moment_y) / weight, 0.0, None, s=ctx.s[k])
