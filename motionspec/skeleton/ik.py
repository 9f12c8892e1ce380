"""Boundary postures by inverse kinematics of the task geometry.

A lift starts where the box is; a subject of 155 cm reaches a box on the
floor with other joint angles than one of 190 cm.  Instead of typing a start
posture in degrees for one subject, a spec gives the task geometry (where the
load is) and a reference posture (a style such as ``squat``), and the posture
is the one nearest the reference (least squares in the joint angles, rad)
that

* keeps the feet where the subject stands (``landmarks.standing_pose``): the
  first sole point (heel) at its standing position, every other sole point on
  the floor;
* puts the load centre (the grip point without a load) at the target; a load held between two hands
  has its grips its width apart, level and square (as the constraint ``grasp``);
* keeps the load's circle (radius half its depth) clear of the body's
  collision circles (paper 000, eq. 15);
* holds the static centre of mass of body and load at least ``com_margin``
  inside the feet (heel to toe), so the posture can be held still;
* respects the joint ranges; with ``symmetric`` both legs (and arms) take the same angles, and a 3D model's
  DOFs that the left/right mirror negates (``roles.mirror_negate``) are zero: the posture is its own mirror image.

Solved with IPOPT through CasADi's ``nlpsol`` with exact derivatives of the
model's own kinematics (a few milliseconds per start), from the reference and
from jittered starts; the best feasible solution wins.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from motionspec.dynamics.kinematics import point_position
from motionspec.skeleton.landmarks import point_positions, standing_pose
from motionspec.skeleton.model import JointKind, Skeleton

FEASIBLE = 1e-6  # largest constraint violation (m, m^2) of an accepted posture
STARTS = 6  # the reference and five jittered starts
JITTER = 0.1  # rad, standard deviation of the jittered starts


class PostureNotFound(ValueError):
    """No start reaches a posture that satisfies every condition (the target is out of reach)."""


@dataclass(frozen=True)
class PostureGoal:
    """What an inverse-kinematics posture must satisfy (SI)."""

    reference: Mapping[str, float]  # DOF -> value to stay near; unlisted revolute DOFs: 0
    load_at: Sequence[float]  # world position (x, y, z) of the load centre (the grip point without a load)
    grip_point: str = "grip"
    com_margin: float = 0.02
    clearance: bool = True
    symmetric: bool = True
    fixed: Mapping[str, float] = field(default_factory=dict)  # DOF -> exact value


@dataclass(frozen=True)
class PostureSolution:
    q: np.ndarray  # coordinates in dof_names order
    com_x: float  # static centre of mass of body + load (m)
    violation: float  # largest constraint violation
    starts: int  # how many starts were tried


# Solutions of this process by a digest of their inputs: checking a spec and building its phase ask for the
# same postures (with skeletons and loads built apart), and each solve costs 0.03-0.06 s.  A sweep's parent
# checks every case's spec (two postures per subject) before it forks its workers, which inherit these: with
# 32 kept, the workers of a 100-subject sweep solved the first 84 subjects' postures again (0.6 s per case,
# measured; docs/performance.md, "Sweeps").  A solution is a few hundred bytes.
_SOLVED: "OrderedDict[bytes, PostureSolution]" = OrderedDict()
SOLVED_KEPT = 4096


def solve_posture(skeleton: Skeleton, goal: PostureGoal, load=None) -> PostureSolution:
    """The posture nearest ``goal.reference`` meeting the goal; ``PostureNotFound`` if none is found.

    Solved once per process for equal inputs (the same skeleton, goal and load by content, not identity);
    the returned ``q`` is read-only, since the solution is shared.
    """
    key = _inputs_digest(skeleton, goal, load)
    if key is not None and key in _SOLVED:
        _SOLVED.move_to_end(key)
        return _SOLVED[key]
    solution = _solve(skeleton, goal, load)
    solution.q.flags.writeable = False
    if key is not None:
        _SOLVED[key] = solution
        while len(_SOLVED) > SOLVED_KEPT:
            _SOLVED.popitem(last=False)
    return solution


def _inputs_digest(skeleton: Skeleton, goal: PostureGoal, load) -> bytes | None:
    """SHA-256 of the pickled inputs (equal bytes: equal content), or None when one is not plain data.

    Only ever compared, never unpickled.  A load enters by its geometry and ``reference_load_mass``, the
    one number of it the posture uses (the static centre of mass): the same load with its mass a design
    variable (the Pyomo model), a number at the initial guess or at the solution (the numeric re-evaluation
    of the rows) gives the same digest, as it gives the same posture.
    """
    import dataclasses
    import hashlib
    import pickle

    from motionspec.dynamics.loads import reference_load_mass

    held = load
    if load is not None and dataclasses.is_dataclass(load):
        held = (type(load), reference_load_mass(load), [(f.name, getattr(load, f.name)) for f in dataclasses.fields(load)
                                                        if f.name not in ("mass", "inertia", "reference_mass")])
    try:
        data = pickle.dumps((type(skeleton), vars(skeleton), goal, held), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - anything unpicklable just goes without the memo
        return None
    return hashlib.sha256(data).digest()


def _solve(skeleton: Skeleton, goal: PostureGoal, load) -> PostureSolution:
    import casadi

    problem = _Problem(skeleton, goal, load)
    solver = casadi.nlpsol("posture_ik", "ipopt", problem.nlp(),
                           {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                            "ipopt.max_iter": 300, "ipopt.tol": 1e-10})
    best = None
    rng = np.random.default_rng(0)
    for start in range(STARTS):
        x0 = problem.start.copy()
        if start:
            x0[problem.revolute] += rng.normal(scale=JITTER, size=len(problem.revolute))
        result = solver(x0=np.clip(x0, problem.lower, problem.upper), lbx=problem.lower, ubx=problem.upper,
                        lbg=problem.lbg, ubg=problem.ubg)
        q = np.asarray(result["x"], dtype=float).ravel()
        violation = problem.violation(np.asarray(result["g"], dtype=float).ravel())
        cost = float(result["f"])
        if violation < FEASIBLE and (best is None or cost < best[0] - 1e-12):
            best = (cost, q, violation)
    if best is None:
        raise PostureNotFound(
            f"no posture of {skeleton.description or skeleton.name} puts the load at "
            f"({', '.join(f'{v:.3f}' for v in goal.load_at)}) m with the feet standing, the load clear of the body "
            f"and the centre of mass {goal.com_margin * 100:.3g} cm inside the feet; move the target nearer, "
            "choose another reference posture, or give the posture in degrees ('values:')")
    _, q, violation = best
    return PostureSolution(q, problem.com_x(q), violation, STARTS)


class _Problem:
    """The IK problem's CasADi expressions and bounds."""

    def __init__(self, skeleton: Skeleton, goal: PostureGoal, load):
        import casadi

        from motionspec.dynamics.algebra import ops_for
        from motionspec.dynamics.kinematics import forward_kinematics

        self.skeleton, self.goal, self.load = skeleton, goal, load
        n = skeleton.n_dof
        self.x = casadi.SX.sym("q", n)
        q = [self.x[i] for i in range(n)]
        self.kin = forward_kinematics(skeleton, q, [0.0] * n, [0.0] * n, ops_for(self.x[0]))
        self.standing = standing_pose(skeleton)
        self.stand = point_positions(skeleton, self.standing)  # every named point, standing (numbers)
        self.revolute = np.array([i for i, j in enumerate(skeleton.joints) if j.kind is JointKind.REVOLUTE])
        self.reference = np.zeros(n)
        for dof, value in goal.reference.items():
            self.reference[skeleton.dof_index[dof]] = value
        self.lower = np.array([j.limits[0] if j.limits else -np.inf for j in skeleton.joints])
        self.upper = np.array([j.limits[1] if j.limits else np.inf for j in skeleton.joints])
        for dof, value in goal.fixed.items():
            self.lower[skeleton.dof_index[dof]] = self.upper[skeleton.dof_index[dof]] = value
        self.start = self._placed_reference()
        self._rows: list[tuple[object, float, float]] = []
        self._feet_rows()
        self._load_rows()
        self._balance_rows()
        self._symmetry_rows()
        self.lbg = np.array([r[1] for r in self._rows])
        self.ubg = np.array([r[2] for r in self._rows])

    # ---------------------------------------------------------------- the NLP
    def nlp(self) -> dict:
        import casadi

        d = self.x[self.revolute.tolist()] - self.reference[self.revolute]
        return {"x": self.x, "f": casadi.dot(d, d), "g": casadi.vertcat(*[r[0] for r in self._rows])}

    def violation(self, g: np.ndarray) -> float:
        low = np.where(np.isfinite(self.lbg), self.lbg - g, 0.0)
        high = np.where(np.isfinite(self.ubg), g - self.ubg, 0.0)
        return float(max(0.0, low.max(initial=0.0), high.max(initial=0.0)))

    def _row(self, expr, lower: float, upper: float) -> None:
        self._rows.append((expr, lower, upper))

    def _point(self, name: str):
        p = self.skeleton.points[name]
        return point_position(self.kin, p.body, p.position)

    def _placed_reference(self) -> np.ndarray:
        """The reference posture moved (along the floating base) so its first heel is on its standing spot."""
        q = self.standing.copy()
        q[self.revolute] = self.reference[self.revolute]
        heel = self._heel()
        if heel is None:
            return q
        shift = self.stand[heel] - self.skeleton.point_position(heel, q)
        for dof in self.skeleton.roles.floating_base:
            joint = self.skeleton.joint(dof)
            if joint.kind is JointKind.PRISMATIC:
                axis = self.skeleton.axis_in_world(dof, q)
                q[self.skeleton.dof_index[dof]] += float(axis @ shift)
        return q

    def _feet(self):
        feet = [f for f in self.skeleton.roles.feet if f.sole]
        return feet[:1] if self.goal.symmetric and self.skeleton.mirror_pairs else feet

    def _heel(self) -> str | None:
        feet = self._feet()
        return feet[0].sole[0] if feet else None

    # ---------------------------------------------------------------- conditions
    def _feet_rows(self) -> None:
        """The heel where it stands; every other sole point on the floor (its standing height)."""
        planar = self._planar()
        for foot in self._feet():
            heel = self.stand[foot.sole[0]]
            p = self._point(foot.sole[0])
            for axis in ((0, 2) if planar else (0, 1, 2)):
                self._row(p[axis], heel[axis], heel[axis])
            for name in foot.sole[1:]:
                z = float(self.stand[name][2])
                self._row(self._point(name)[2], z, z)
            if not planar:  # the foot's direction: its last sole point at its standing side position
                y = float(self.stand[foot.sole[-1]][1])
                self._row(self._point(foot.sole[-1])[1], y, y)

    def _load_centre(self):
        if self.load is not None and hasattr(self.load, "state"):
            return self.load.state(self.kin).p
        return self._point(self.goal.grip_point)

    def _load_rows(self) -> None:
        centre = self._load_centre()
        axes = (0, 2) if self._planar() else (0, 1, 2)
        for axis in axes:
            self._row(centre[axis], float(self.goal.load_at[axis]), float(self.goal.load_at[axis]))
        size = getattr(self.load, "size", None)
        self._grasp_rows(size)
        if not self.goal.clearance or size is None:
            return
        r_box = 0.5 * float(size[0])
        for point in self.skeleton.points_of_kind("collision"):
            c = point_position(self.kin, point.body, point.position)
            dx, dz = centre[0] - c[0], centre[2] - c[2]
            self._row(dx * dx + dz * dz, (r_box + float(point.radius or 0.0)) ** 2, np.inf)

    def _grasp_rows(self, size) -> None:
        """A load held between two hands: the grips its width apart, level and square (constraint ``grasp``)."""
        grips = getattr(self.load, "grips", None)
        if grips is None or size is None:
            return
        a, b = (point_position(self.kin, body, grip) for body, grip in zip(self.load.bodies, grips))
        gap = [a[i] - b[i] for i in range(3)]
        self._row(gap[0] * gap[0] + gap[1] * gap[1] + gap[2] * gap[2], float(size[1]) ** 2, float(size[1]) ** 2)
        self._row(gap[0], 0.0, 0.0)
        self._row(gap[2], 0.0, 0.0)

    def _com_expr(self, kin, load_centre):
        moment, mass = 0.0, 0.0
        for body in self.skeleton.bodies.values():
            if body.mass > 0.0:
                moment = moment + body.mass * point_position(kin, body.name, body.com)[0]
                mass += body.mass
        from motionspec.dynamics.loads import reference_load_mass

        load_mass = reference_load_mass(self.load)
        return (moment + load_mass * load_centre[0]) / (mass + load_mass)

    def _balance_rows(self) -> None:
        """Static COM of body + load between the rearmost and frontmost sole points, ``com_margin`` inside."""
        soles = [name for foot in self.skeleton.roles.feet for name in foot.sole]
        if not soles:
            return
        xs = [float(self.stand[n][0]) for n in soles]
        margin = self.goal.com_margin
        self._row(self._com_expr(self.kin, self._load_centre()), min(xs) + margin, max(xs) - margin)

    def _symmetry_rows(self) -> None:
        """Left and right DOFs equal; in 3D also every DOF the mirror negates (lateral shift, roll, yaw) zero,
        so the posture is its own mirror image."""
        if not self.goal.symmetric:
            return
        index = self.skeleton.dof_index
        for left, right in self.skeleton.mirror_pairs:
            self._row(self.x[index[left]] - self.x[index[right]], 0.0, 0.0)
        for dof in self.skeleton.roles.mirror_negate:
            self._row(self.x[index[dof]], 0.0, 0.0)

    def _planar(self) -> bool:
        return all(abs(float(p[1])) < 1e-12 for p in self.stand.values())

    def com_x(self, q: np.ndarray) -> float:
        """The static centre of mass (x, m) of body + load at ``q``."""
        import casadi

        f = casadi.Function("com", [self.x], [self._com_expr(self.kin, self._load_centre())])
        return float(f(q))
