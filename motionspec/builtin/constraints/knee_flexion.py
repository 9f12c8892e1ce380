"""Constraint ``knee_flexion``: the swing knee flexed at mid-swing (paper 000, eq. 17)."""

from __future__ import annotations

import math

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PhaseTime, PluginParams, Row, check_dofs, fraction
from motionspec.units import Angle


class KneeFlexion(ConstraintTerm):
    """|q_knee(t_ms) - angle| <= tolerance at mid-swing, so the swing foot does not drag (eq. 17).

    The paper uses 60 +- 10 deg at 75 % of the gait cycle, which is the middle
    of a single step from one heel strike to the next (``at: 0.5``).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    class Params(PluginParams):
        joint: str = Field(description="The swing leg's knee DOF (e.g. knee_l).")
        at: PhaseTime = Field(0.5, description="Mid-swing as a fraction of the phase.")
        angle: Angle = Field(math.radians(60.0), description="Target flexion (default 60 deg).")
        tolerance: Angle = Field(math.radians(10.0), ge=0, description="Allowed deviation (default 10 deg).")

    def check(self, skeleton):
        return check_dofs([self.params.joint], skeleton, field="joint")

    def rows(self, ctx):
        s = fraction(self.params.at)
        p = self.params
        yield Row(f"{p.joint}@{p.at}", ctx.q_at(s, p.joint), p.angle - p.tolerance, p.angle + p.tolerance, s=s)
