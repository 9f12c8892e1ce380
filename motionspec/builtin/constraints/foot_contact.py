"""Constraint ``foot_contact``: contact points held at given ground positions (paper 000, eq. 12)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, PluginParams, Row, Window, check_points, check_window, nodes_in
from motionspec.units import Length


class Target(PluginParams):
    point: str = Field(description="A skeleton point of kind 'contact' (e.g. heel_r).")
    x: Length = Field(description="Required antero-posterior position (m).")
    z: Length = Field(0.0, description="Required height (m); 0 is the floor.")
    y: Length | None = Field(None, description="Required medio-lateral position (m; a 3D model: without it the "
                             "foot may slide sideways); default: free.")


class FootContact(ConstraintTerm):
    """Hold foot contact points within ``tolerance`` of given positions at every node (eq. 12).

    The paper writes p_foot(q, t) = p^E; imposed as exact equalities at every
    node on a floating base driven by splines this is over-determined (more
    equalities than spline coefficients can satisfy), so it is imposed as a
    band |p - p^E| <= tolerance (default 2 mm, below marker accuracy).  The
    band keeps the NLP regular and the feet measurably still.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    bound_params = ('targets',)  # their numbers (subject-scaled targets) enter row bounds only

    class Params(PluginParams):
        targets: list[Target] = Field(min_length=1)
        tolerance: Length = Field(0.002, gt=0, description="Half-width of the allowed band (m).")
        during: Window | None = Field(None, description="Normalized-time window of contact; default: the whole phase.")

    def check(self, skeleton):
        return check_points([t.point for t in self.params.targets], skeleton, "targets", kind="contact") + \
            check_window(self.params.during)

    def rows(self, ctx):
        tol = self.params.tolerance
        for target in self.params.targets:
            for k in nodes_in(ctx, self.params.during):
                p = ctx.point(k, target.point).p
                yield Row(f"{target.point}.x@{k}", p[0], target.x - tol, target.x + tol, s=ctx.s[k])
                yield Row(f"{target.point}.z@{k}", p[2], target.z - tol, target.z + tol, s=ctx.s[k])
                if target.y is not None:
                    yield Row(f"{target.point}.y@{k}", p[1], target.y - tol, target.y + tol, s=ctx.s[k])
