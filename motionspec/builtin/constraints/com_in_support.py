"""Constraint ``com_in_support``: static balance, the centre of mass over the feet (paper 002, eq. 11)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row
from motionspec.units import Length


class ComInSupport(ConstraintTerm):
    """x_heel <= x_COM(t) <= x_toe for the body-load system at every node (eq. 11).

    Static postural stability (Lin et al. 1999): the horizontal position of the
    centre of mass of the body and the held load stays above the foot.
    """

    class Params(PluginParams):
        heel_x: Length = Field(description="Rear end of the support (m), e.g. the heel marker.")
        toe_x: Length = Field(description="Front end (m), e.g. the 5th metatarsal marker.")
        include_load: bool = Field(True, description="Count the held load in the centre of mass.")

    def check(self, skeleton):
        if self.params.heel_x >= self.params.toe_x:
            return [Issue(("heel_x",), "heel_x must be behind toe_x", "swap them")]
        return []

    def rows(self, ctx):
        for k in range(ctx.n_nodes):
            com, mass = ctx.com(k), ctx.skeleton.total_mass
            x = com[0]
            if self.params.include_load and ctx.load is not None:
                m_load = ctx.load.mass
                x = (mass * x + m_load * ctx.load_state(k).p[0]) / (mass + m_load)
            yield Row(f"com@{k}", x, self.params.heel_x, self.params.toe_x, s=ctx.s[k])
