"""Constraint ``symmetry``: a motion that is its own mirror image (paper 001, Section 2.3, item 9)."""

from __future__ import annotations

from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, Skeleton, check_dofs


class Symmetry(ConstraintTerm):
    """Left and right DOFs equal and the DOFs the mirror negates zero, at every instant.

    A symmetric lift (paper 001's) moves both sides alike: q_i(t) = s_i q_m(i)(t)
    with m the skeleton's left/right map and s its signs, so each left DOF
    equals its right counterpart and a DOF that is its own mirror with s = -1
    (the pelvis' lateral shift, list and rotation, the spine's bending and
    rotation) stays 0.  The rows tie the transcription's parameters (control
    points), which makes the condition exact at every instant for any
    transcription that is linear in its parameters, not only at the nodes.
    The ground reactions stay free per foot: paper 001 finds them different
    under the two feet of a symmetric lift.
    """

    class Params(PluginParams):
        joints: list[str] | None = Field(None, description="DOFs to tie (with their mirror counterparts); "
                                         "default: every DOF.")
        tolerance: float = Field(0.0, ge=0, description="Allowed difference of the tied parameters (rad, m).")

    def check(self, skeleton: Skeleton) -> list[Issue]:
        issues = check_dofs(self.params.joints, skeleton)
        if not issues and not skeleton.mirror_pairs:
            issues.append(Issue((), f"skeleton {skeleton.name!r} has no left/right pairs to tie",
                                "remove the constraint, or use a skeleton with mirror pairs"))
        return issues

    def pairs(self, skeleton) -> list[tuple[str, str, float]]:
        """(DOF, mirror DOF, sign) once per tie: each pair once, each negated self-mirror DOF once."""
        names = skeleton.dof_names
        perm, signs = skeleton.mirror_permutation(), skeleton.mirror_signs()
        chosen = set(self.params.joints if self.params.joints is not None else names)
        out, seen = [], set()
        for i, name in enumerate(names):
            other = names[perm[i]]
            if (name not in chosen and other not in chosen) or name in seen:
                continue
            if other == name and signs[i] > 0:
                continue  # its own mirror image: nothing to tie
            seen.update((name, other))
            out.append((name, other, float(signs[i])))
        return out

    def rows(self, ctx):
        tol = self.params.tolerance
        for name, other, sign in self.pairs(ctx.skeleton):
            mine, theirs = ctx.control_points(name), ctx.control_points(other)
            for j, (a, b) in enumerate(zip(mine, theirs)):
                expr = a if other == name else (a - b if sign > 0 else a + b)
                yield Row(f"{name}[{j}]", expr, -tol, tol)
