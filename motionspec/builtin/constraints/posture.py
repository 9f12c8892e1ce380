"""Constraint ``posture``: joint values within a tolerance of given values at given times (paper 000, eq. 16)."""

from __future__ import annotations

from pydantic import Field, model_validator

from motionspec.plugin import (
    ConstraintTerm, Issue, JointKind, PhaseInfo, PhaseTime, PluginParams, PostureGoal, PostureNotFound, Row,
    check_dofs, dof_quantity, fraction, solve_posture, unknown_names,
)
from motionspec.units import Angle, DofValue, Length


class PostureIK(PluginParams):
    """A posture computed by inverse kinematics of the task geometry (``motionspec.skeleton.ik``)."""

    x: Length = Field(description="Forward position of the load centre (the grip point without a load), e.g. "
                                  "'toe_x + 0.5 load_depth + 8 cm'.")
    z: Length = Field(description="Height of the load centre, e.g. '0.54 stature' or '0.5 load_height'.")
    y: Length = Field(0.0, description="Lateral position of the load centre (3D models).")
    reference: str | dict[str, DofValue] = Field(
        description="The posture to stay nearest to: a reference posture of the preset ('squat', "
                    "'stand_holding', 'semi_squat', 'stand'; 'motionspec skeleton landmarks' lists them) or "
                    "DOF -> value (unlisted angles 0).")
    com_margin: Length = Field(0.02, ge=0, description="Static centre of mass of body + load at least this far "
                                                       "inside the feet (heel to toe).")
    clearance: bool = Field(True, description="Keep the load's circle clear of the body's collision circles (eq. 15).")
    symmetric: bool = Field(True, description="Both legs at the same angles.")


class Posture(ConstraintTerm):
    """|q_i(t) - q_i^E| <= epsilon for the listed DOFs at one time of the phase (eq. 16).

    Used for measured start and end postures (epsilon = 10 deg in the paper).
    The target posture is either typed (``values``: revolute values angles
    '35 deg', prismatic values lengths '0.93 m') or computed for the subject
    by inverse kinematics of the task geometry (``ik``: where the load is, a
    reference style; every revolute DOF, or those in ``dofs``, is then bounded),
    so one spec serves every stature.
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)
    bound_params = ('ik', 'values')  # their numbers (subject-scaled targets) enter row bounds only

    class Params(PluginParams):
        at: PhaseTime = Field(description="'start', 'end', or a fraction of the phase duration.")
        values: dict[str, DofValue] | None = Field(None, min_length=1,
                                                   description="DOF -> target value (angle or length).")
        ik: PostureIK | None = Field(None, description="Compute the target posture by inverse kinematics instead.")
        dofs: list[str] | None = Field(None, min_length=1,
                                       description="With 'ik': the DOFs to bound (default: every revolute DOF).")
        tolerance: Angle = Field(0.17453292519943295, ge=0, description="epsilon for revolute DOFs (default 10 deg).")
        position_tolerance: Length = Field(0.02, ge=0, description="epsilon for prismatic DOFs (m).")

        @model_validator(mode="after")
        def _one_source(self):
            if (self.values is None) == (self.ik is None):
                raise ValueError("give the posture either as 'values' (DOF -> angle) or as 'ik' (the load position "
                                 "and a reference posture), not both and not neither")
            if self.dofs is not None and self.ik is None:
                raise ValueError("'dofs' selects DOFs of an 'ik' posture; with 'values' list the DOFs there")
            return self

    _ik_memo: tuple | None = None

    def check(self, skeleton, phase: PhaseInfo):
        if self.params.ik is not None:
            return self._check_ik(skeleton, phase.load)
        issues = check_dofs(list(self.params.values), skeleton, field="values")
        if issues:
            return issues
        for name, value in self.params.values.items():
            try:
                dof_quantity(value, skeleton.joint(name))
            except ValueError as exc:
                issues.append(Issue(("values", name), str(exc)))
        return issues

    def _check_ik(self, skeleton, load) -> list[Issue]:
        ik = self.params.ik
        issues = check_dofs(self.params.dofs or [], skeleton, field="dofs")
        if isinstance(ik.reference, str) and ik.reference not in skeleton.roles.postures:
            (unknown,) = unknown_names([ik.reference], list(skeleton.roles.postures), "reference", "reference posture")
            return [Issue(("ik", "reference"), unknown.message, unknown.hint)]
        if isinstance(ik.reference, dict):
            issues += check_dofs(list(ik.reference), skeleton, field="ik.reference")
        if load is None and PostureGoal.grip_point not in skeleton.points:
            issues.append(Issue(("ik",), "the inverse kinematics places the load, and this phase has no valid "
                                f"'load:' section (nor does skeleton {skeleton.name!r} have a point "
                                f"{PostureGoal.grip_point!r} to place instead)",
                                "fix the 'load:' section, or give the posture as 'values:'"))
        if issues:
            return issues
        try:
            self.targets(skeleton, load)
        except PostureNotFound as exc:
            message, _, hint = str(exc).partition("; ")
            return [Issue(("ik",), message, hint)]
        return []

    def _reference(self, skeleton) -> dict[str, float]:
        ref = self.params.ik.reference
        if isinstance(ref, str):
            return dict(skeleton.roles.postures[ref])
        return {name: dof_quantity(value, skeleton.joint(name)) for name, value in ref.items()}

    def _ik_posture(self, skeleton, load):
        """The IK solution for this skeleton and load (solved once per pair)."""
        memo = self._ik_memo
        if memo is not None and memo[0] is skeleton and memo[1] is load:
            return memo[2]
        ik = self.params.ik
        goal = PostureGoal(self._reference(skeleton), (ik.x, ik.y, ik.z), com_margin=ik.com_margin,
                           clearance=ik.clearance, symmetric=ik.symmetric)
        solution = solve_posture(skeleton, goal, load)
        self._ik_memo = (skeleton, load, solution)
        return solution

    def targets(self, skeleton, load=None) -> dict[str, tuple[float, float]]:
        """DOF -> (target, tolerance) in SI."""
        if self.params.ik is not None:
            q = self._ik_posture(skeleton, load).q
            names = self.params.dofs or [j.name for j in skeleton.joints if j.kind is JointKind.REVOLUTE]
            values = {name: float(q[skeleton.dof_index[name]]) for name in names}
        else:
            values = {name: dof_quantity(v, skeleton.joint(name)) for name, v in self.params.values.items()}
        out = {}
        for name, value in values.items():
            joint = skeleton.joint(name)
            tol = self.params.tolerance if joint.kind is JointKind.REVOLUTE else self.params.position_tolerance
            out[name] = (value, tol)
        return out

    def guess(self, skeleton, load=None) -> list[tuple[float, dict[str, float]]]:
        """The targets double as the initial guess at this time (the whole IK posture, base included)."""
        values = {name: t for name, (t, _) in self.targets(skeleton, load).items()}
        if self.params.ik is not None:
            q = self._ik_posture(skeleton, load).q
            values = {name: float(q[i]) for i, name in enumerate(skeleton.dof_names)}
        return [(fraction(self.params.at), values)]

    def rows(self, ctx):
        s = fraction(self.params.at)
        for name, (target, tol) in self.targets(ctx.skeleton, ctx.load).items():
            yield Row(f"{name}@{self.params.at}", ctx.q_at(s, name), target - tol, target + tol, s=s)
