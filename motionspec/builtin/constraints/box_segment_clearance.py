"""Constraint ``box_segment_clearance``: the load clear of body segments modelled as thick lines (paper 002, eq. 12)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, unknown_names
from motionspec.units import Length


class Segment(PluginParams):
    body: str = Field(description="Body whose segment line this is.")
    start: tuple[float, float, float] = Field(description="Segment line start in the body frame (m).")
    end: tuple[float, float, float] = Field(description="Segment line end in the body frame (m).")
    width: Length = Field(gt=0, description="Trunk rectangle width or limb cylinder diameter l (m).")


class BoxSegmentClearance(ConstraintTerm):
    """||P_body - P_box|| >= (H_box + l) / 2 for points P_body on each segment line (eq. 12).

    The trunk (a rectangle) and the thigh and shank (cylinders) are their
    segment lines thickened by l; the box is a circle of diameter H_box.  The
    line is sampled at ``samples`` evenly spaced points (ends included), each a
    smooth squared-distance row.
    """

    needs_load = True

    class Params(PluginParams):
        segments: list[Segment] = Field(min_length=1)
        box_diameter: Length | None = Field(None, gt=0, description="Default: the box height (m).")
        samples: int = Field(5, ge=2, le=50)

    def check(self, skeleton):
        return unknown_names([s.body for s in self.params.segments], list(skeleton.bodies), "segments", "body")

    def rows(self, ctx):
        d_box = self.params.box_diameter if self.params.box_diameter is not None else ctx.load.size[2]
        n = self.params.samples
        for j, seg in enumerate(self.params.segments):
            r = 0.5 * (d_box + seg.width)
            for i in range(n):
                u = i / (n - 1)
                local = tuple(a + u * (b - a) for a, b in zip(seg.start, seg.end))
                for k in range(ctx.n_nodes):
                    p = ctx.body_point(k, seg.body, local).p
                    b = ctx.load_state(k).p
                    dx, dz = b[0] - p[0], b[2] - p[2]
                    yield Row(f"{seg.body}{j}.{i}@{k}", dx * dx + dz * dz, r * r, None, s=ctx.s[k])
