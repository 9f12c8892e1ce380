"""Constraint ``load_clearance``: the load stays clear of a fixed circle, e.g. under a shelf (paper 002, eq. 13)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row
from motionspec.units import Length


class LoadClearance(ConstraintTerm):
    """||P_box - P_circle|| >= (H_box + D) / 2 at every node (eq. 13).

    Paper 002 places an imaginary circle of diameter D = H_box under the
    shelf's edge, tangent to it; the box (a circle of diameter H_box) must pass
    around it.  Written on squared distances.
    """

    needs_load = True

    class Params(PluginParams):
        x: Length = Field(description="Circle centre, antero-posterior (m).")
        z: Length = Field(description="Circle centre, height (m).")
        diameter: Length = Field(gt=0, description="Circle diameter D (m).")
        box_diameter: Length | None = Field(None, gt=0, description="Default: the box height (m).")

    def rows(self, ctx):
        p = self.params
        d_box = p.box_diameter if p.box_diameter is not None else ctx.load.size[2]
        r = 0.5 * (d_box + p.diameter)
        for k in range(ctx.n_nodes):
            b = ctx.load_state(k).p
            dx, dz = b[0] - p.x, b[2] - p.z
            yield Row(f"circle@{k}", dx * dx + dz * dz, r * r, None, s=ctx.s[k])
