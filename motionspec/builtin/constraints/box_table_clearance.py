"""Constraint ``box_table_clearance``: the box does not pass through the table while it is set down."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, Scenery, Window, check_window, nodes_in
from motionspec.units import Length


class BoxTableClearance(ConstraintTerm):
    """The box's front-bottom corner never enters the table: softmin(x_c - x_edge, z_top - z_c) <= 0.

    The table occupies x >= ``edge_x`` (its near edge), z <= ``top_z``.  The
    corner is inside iff both differences are positive; a smooth minimum
    (log-sum-exp with ``smoothing``) of the two must therefore stay <= 0.
    Resting on the table top (z_c = z_top) satisfies it; so does any approach
    from above or from the near side.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    needs_load = True

    class Params(PluginParams):
        edge_x: Length = Field(description="Antero-posterior position of the table's near edge (m).")
        top_z: Length = Field(description="Height of the table top (m).")
        smoothing: Length = Field(0.005, gt=0, description="Width of the smooth minimum (m).")
        during: Window | None = Field(None, description="Normalized-time window; default: the whole phase.")

    def check(self, skeleton):
        return check_window(self.params.during)

    def scenery(self):
        """The table for the figures: from its near edge, 0.6 m deep (drawn only; the row needs no depth)."""
        return [Scenery("table", self.params.edge_x, 0.0, 0.6, self.params.top_z)]

    def rows(self, ctx):
        if ctx.load is None:
            raise ValueError("box_table_clearance needs a 'load:' section in the spec")
        depth, _, height = ctx.load.size
        eps = self.params.smoothing
        exp, log = ctx.ops.exp, ctx.ops.log
        for k in nodes_in(ctx, self.params.during):
            corner = ctx.load_point(k, (0.5 * depth, 0.0, -0.5 * height))
            a = (corner[0] - self.params.edge_x) / eps
            b = (self.params.top_z - corner[2]) / eps
            yield Row(f"corner@{k}", -eps * log(exp(-a) + exp(-b)), None, 0.0, s=ctx.s[k])
