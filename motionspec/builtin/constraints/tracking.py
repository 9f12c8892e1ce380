"""Constraint ``tracking``: joints kept near given values throughout (paper 000, eq. 18)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from motionspec.plugin import (
    ConstraintTerm, Issue, JointKind, PluginParams, Row, Window, check_dofs, check_window, dof_quantity,
    nodes_in,
)
from motionspec.units import DofValue


class Tracking(ConstraintTerm):
    """|q_i(t) - q_i^E| <= epsilon at every node for the listed DOFs (eq. 18).

    Carrying keeps the upper body at the measured mean posture (spine,
    shoulder, elbow holding the box) within epsilon = 10 deg; the legs stay free.
    With ``quantity: qd`` it bounds velocities instead (a walking speed band on
    the forward translation).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    bound_params = ('values', 'tolerance')  # their numbers enter row bounds only

    class Params(PluginParams):
        values: dict[str, DofValue] = Field(min_length=1, description="DOF -> value to stay near (SI or units).")
        tolerance: DofValue = Field(0.17453292519943295, description="epsilon (default 10 deg); units allowed.")
        quantity: Literal["q", "qd"] = Field("q", description="Track positions (q) or velocities (qd).")
        during: Window | None = Field(None, description="Normalized-time window; default: the whole phase.")

    def _si(self, value, joint) -> float:
        from motionspec.units import to_si

        if self.params.quantity == "q":
            return dof_quantity(value, joint)
        return to_si(value, "radian / second" if joint.kind is JointKind.REVOLUTE else "meter / second")

    def check(self, skeleton):
        issues = check_dofs(list(self.params.values), skeleton, field="values") + check_window(self.params.during)
        for name, value in self.params.values.items():
            if name not in skeleton.dof_index:
                continue
            try:
                self._si(value, skeleton.joint(name))
            except ValueError as exc:  # includes NaN, inf and absurd magnitudes (motionspec.units.to_si)
                issues.append(Issue(("values", name), str(exc)))
            try:
                tolerance = self._si(self.params.tolerance, skeleton.joint(name))
            except ValueError as exc:
                issues.append(Issue(("tolerance",), str(exc)))
                continue
            if tolerance < 0:
                issues.append(Issue(("tolerance",), f"the tolerance must not be negative, got {self.params.tolerance!r}",
                                    "write a positive band, e.g. '10 deg'"))
        return list({(i.path, i.message): i for i in issues}.values())  # one tolerance problem, not one per DOF

    def guess(self, skeleton):
        if self.params.quantity != "q":
            return []
        values = {n: dof_quantity(v, skeleton.joint(n)) for n, v in self.params.values.items()}
        return [(0.0, values), (1.0, values)]

    def rows(self, ctx):
        read = ctx.q if self.params.quantity == "q" else ctx.qd
        for name, value in self.params.values.items():
            joint = ctx.skeleton.joint(name)
            target, tol = self._si(value, joint), self._si(self.params.tolerance, joint)
            for k in nodes_in(ctx, self.params.during):
                yield Row(f"{self.params.quantity}.{name}@{k}", read(k, name), target - tol, target + tol, s=ctx.s[k])
