"""Constraint ``zmp_in_support``: zero-moment point inside the foot support region (paper 000, eq. 14)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, Window, check_points, check_window, nodes_in
from motionspec.units import Length


class ZmpInSupport(ConstraintTerm):
    """Keep the ZMP between the rear-most and front-most support points at every node (eq. 14).

    Use one entry per support configuration with ``during`` windows for gait:
    single support (stance heel to stance toe), double support (trailing heel
    to leading toe).

    In the sagittal plane the support region is the interval between a rear
    point (a heel) and a front point (a toe).  The ZMP x = -M_Oy / F_z is
    written multiplied through by F_z / (m g) — sign-preserving while the
    ground pushes up — so the constraint has no division and is in metres:
    (x_zmp - x_rear - margin) F_z / (m g) >= 0 and (x_front - margin - x_zmp) F_z / (m g) >= 0,
    and the floor must push: F_z / (m g) >= ``min_normal_force`` (no flight, and the ZMP exists).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        rear: str = Field(description="Contact point bounding the support region from behind (e.g. heel_r).")
        front: str = Field(description="Contact point bounding it in front (e.g. toe_r).")
        margin: Length = Field(0.0, ge=0, description="Keep the ZMP this far inside the region (m).")
        during: Window | None = Field(None, description="Normalized-time window; default: the whole phase.")
        min_normal_force: float = Field(0.05, ge=0, description="Least vertical ground force, fraction of weight.")

    def check(self, skeleton):
        return (check_points([self.params.rear], skeleton, "rear") + check_points([self.params.front], skeleton, "front")
                + check_window(self.params.during))

    def rows(self, ctx):
        weight = ctx.total_weight
        m = self.params.margin
        for k in nodes_in(ctx, self.params.during):
            force, moment = ctx.ground_wrench(k)
            x_rear = ctx.point(k, self.params.rear).p[0]
            x_front = ctx.point(k, self.params.front).p[0]
            moment_y = moment[1]
            fz = force[2]
            yield Row(f"rear@{k}", (-moment_y - (x_rear + m) * fz) / weight, 0.0, None, s=ctx.s[k])
            yield Row(f"front@{k}", ((x_front - m) * fz + moment_y) / weight, 0.0, None, s=ctx.s[k])
            yield Row(f"fz@{k}", fz / weight, self.params.min_normal_force, None, s=ctx.s[k])
