"""Constraint ``load_position``: the held load's centre at a given place at a given time."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import (ConstraintTerm, Issue, PhaseInfo, PhaseTime, PluginParams, Row, Skeleton,
                              check_node_time, fraction, node_at)
from motionspec.units import Length


class LoadPosition(ConstraintTerm):
    """Box centre within ``tolerance`` of (x, z), and of y when given, at one time of the phase.

    Pins where the load is picked up (a box on the floor) or set down (on a
    table): the posture bounds alone let the hands start anywhere within
    their tolerance, which would lift the box off the floor before the lift.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    bound_params = ('x', 'y', 'z')  # their numbers (subject-scaled targets) enter row bounds only
    needs_load = True

    class Params(PluginParams):
        at: PhaseTime = Field(description="'start', 'end', or a fraction of the phase duration.")
        x: Length = Field(description="Antero-posterior position of the load centre (m).")
        z: Length = Field(description="Height of the load centre (m).")
        y: Length | None = Field(None, description="Medio-lateral position of the load centre (m; a 3D model); "
                                 "default: free.")
        tolerance: Length = Field(0.01, gt=0, description="Allowed distance per axis (m).")

    def check(self, skeleton: Skeleton, phase: PhaseInfo) -> list[Issue]:  # noqa: ARG002
        """The load kinematics are evaluated at nodes, so ``at`` must be one of the phase's node times."""
        return check_node_time(self.params.at, phase)

    def rows(self, ctx):
        s = fraction(self.params.at)
        k = node_at(ctx, self.params.at)
        p = ctx.load_state(k).p
        tol = self.params.tolerance
        yield Row(f"x@{self.params.at}", p[0], self.params.x - tol, self.params.x + tol, s=s)
        yield Row(f"z@{self.params.at}", p[2], self.params.z - tol, self.params.z + tol, s=s)
        if self.params.y is not None:
            yield Row(f"y@{self.params.at}", p[1], self.params.y - tol, self.params.y + tol, s=s)

