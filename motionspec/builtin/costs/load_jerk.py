"""Cost ``load_jerk``: smoothness of the load's motion (paper 002, eq. 4)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import CostTerm, PluginParams


class LoadJerk(CostTerm):
    """Integral of (x-dddot^2 + z-dddot^2) of the load centre (m^2/s^5): maximum load-motion smoothness (eq. 4).

    The jerk at node k is the central difference of the load's exact
    (analytic) acceleration at the neighbouring nodes — one-sided at the ends —
    so the term is second-order accurate in the node spacing.
    """

    needs_load = True

    class Params(PluginParams):
        scale: float = Field(1.0, gt=0, description="Divides the jerk (m/s^3) before squaring, for units.")

    def integrand(self, ctx, k):
        n = ctx.n_nodes
        lo, hi = max(k - 1, 0), min(k + 1, n - 1)
        dt = (ctx.s[hi] - ctx.s[lo]) * ctx.duration
        a_hi, a_lo = ctx.load_state(hi).a, ctx.load_state(lo).a
        jx = (a_hi[0] - a_lo[0]) / dt / self.params.scale
        jz = (a_hi[2] - a_lo[2]) / dt / self.params.scale
        return jx * jx + jz * jz
