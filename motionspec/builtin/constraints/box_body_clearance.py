"""Constraint ``box_body_clearance``: the held box stays clear of the body (paper 000, eq. 15)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, check_points
from motionspec.units import Length


class BoxBodyClearance(ConstraintTerm):
    """Distance from the box centre to each body circle >= r_box + r_circle at every node (eq. 15).

    The body is filled with collision circles (skeleton points of kind
    'collision' with a radius: hip, thigh, knee, shank, ankle, low and high
    spine); the box is a circle of radius ``box_radius`` (default: half the
    box depth, its sagittal extent).  Written on squared distances, so it is
    smooth everywhere.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    needs_load = True

    class Params(PluginParams):
        circles: list[str] | None = Field(None, description="Collision points to keep clear; default: all.")
        box_radius: Length | None = Field(None, gt=0, description="Radius of the box circle (m); default depth/2.")

    def names(self, skeleton) -> list[str]:
        if self.params.circles is not None:
            return list(self.params.circles)
        return [p.name for p in skeleton.points_of_kind("collision")]

    def check(self, skeleton):
        issues = check_points(self.params.circles or [], skeleton, "circles", kind="collision")
        for i, name in enumerate(self.params.circles or []):
            point = skeleton.points.get(name)
            if point is not None and not point.radius:
                issues.append(Issue(("circles", i), f"point {name!r} has no radius", "give it a radius in the skeleton"))
        return issues

    def rows(self, ctx):
        load = ctx.load
        if load is None:
            raise ValueError("box_body_clearance needs a 'load:' section in the spec")
        r_box = self.params.box_radius if self.params.box_radius is not None else 0.5 * load.size[0]
        for name in self.names(ctx.skeleton):
            radius = ctx.skeleton.points[name].radius
            for k in range(ctx.n_nodes):
                c = ctx.point(k, name).p
                b = ctx.load_state(k).p
                dx, dz = b[0] - c[0], b[2] - c[2]
                yield Row(f"{name}@{k}", dx * dx + dz * dz, (r_box + radius) ** 2, None, s=ctx.s[k])
