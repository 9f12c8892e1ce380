"""Ground reactions (and the forces of a held load on the hands) estimated from a motion, frame by frame.

The method of paper 004 (Appendix A).  At each frame the skeleton's
contact-point sets (``Foot.contact_set``, ``Hand.contact_set``) may carry
point forces f_i; they minimize

    sum_i ||f_i||^2

subject to

* the floating-base equations of motion of the subject: the foot forces and
  the forces the load exerts on the hands supply the wrench the motion needs
  (inverse dynamics, ``dynamics.inverse``: the ground wrench on the root about
  the world origin, in the components the floating base spans: F_x, F_z, M_y
  in the sagittal plane);
* while the load is held, its own equations of motion: the hand forces add up
  to the wrench the load exerts on its body (``Load.wrenches``: its weight and
  inertial force, for a level box through its centre);
* per foot point: active only when within ``height`` (0.02 m) of the floor and
  slower than ``speed`` (0.8 m/s), else zero; unilateral (f_z >= 0); normal
  force at most ``cap`` body weights (0.4); Coulomb friction, mu = 0.5, as a
  pyramid (|f_x| <= mu f_z, and |f_y| <= mu f_z / sqrt 2 in 3D: the pyramid
  inscribed in the cone) or as the cone itself (``friction_model="cone"``, a
  second-order cone);
* per hand point: a grip pushes and pulls; each component at most ``cap``.

The objective and the constraints separate into the feet's problem and the
hands' problem, but both go into one QP per frame, as in the paper.  It is
solved by Clarabel (an interior-point solver for QPs and second-order cones,
already a dependency through ``qpsolvers[clarabel]``), called directly: no
per-frame conversion layer, and the cone form needs a conic solver.  An
interior-point method has no warm start; each frame is solved from scratch
(about 0.2 ms).

When contact cannot supply the wrench (flight, too few active points, a
centre of pressure beyond the active points, friction beyond mu), the frame is
solved again as a least-residual problem: the equations get a slack s, and
``||s||^2 + 1e-6 sum ||f||^2`` is minimized under the same contact conditions.
The frame is flagged (``feasible`` False) and its residual reported: the
forces are never silently zero.

Joint moments are recomputed from the motion without the load, with every
estimated wrench applied to its body (``dynamics.contact.apply_contact_wrenches``),
so they are the moments "force plates and the hand forces would give".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from motionspec.errors import MotionspecError

PLANAR_AXES = (0, 2)  # force components of a sagittal model's points: x and z
FRICTION_MODELS = ("pyramid", "cone")
SLACK_TIE_BREAK = 1e-6  # weight of sum ||f||^2 against ||s||^2 in the least-residual problem
SOLVED = ("Solved",)


class GrfError(MotionspecError, ValueError):
    """Ground reactions cannot be estimated for this skeleton or with these options (exit 1)."""


@dataclass(frozen=True)
class GrfOptions:
    """The estimation's thresholds and limits (paper 004's values by default; SI units)."""

    height: float = 0.02  # m: a point higher above the floor carries no force
    speed: float = 0.8  # m/s: a point moving faster carries no force
    cap: float = 0.4  # body weights: the largest normal force of one foot point (each component of a hand point)
    friction: float = 0.5  # Coulomb coefficient mu
    friction_model: str = "pyramid"  # or "cone"
    floor: float = 0.0  # m: height of the floor
    held: tuple[tuple[float, float], ...] | None = None  # s: when the load is held; None: the whole motion

    def check(self) -> None:
        for name in ("height", "speed", "cap", "friction"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise GrfError(f"option {name} must be a positive number, got {value!r}")
        if self.friction_model not in FRICTION_MODELS:
            raise GrfError(f"friction model {self.friction_model!r} is not one of {', '.join(FRICTION_MODELS)}")
        for start, end in self.held or ():
            if not start <= end:
                raise GrfError(f"a holding window must end after it starts, got {start:g} to {end:g} s")


@dataclass
class PointSet:
    """Where forces may act: point names, their bodies and positions on them, grouped by contact body."""

    names: list[str]
    bodies: list[str]  # per point
    positions: list[tuple[float, float, float]]  # body frame

    @property
    def groups(self) -> list[str]:
        """The distinct bodies, in order of first appearance."""
        return list(dict.fromkeys(self.bodies))


@dataclass
class GrfEstimate:
    """The estimate over the frames (``n`` of them); wrenches are (force, moment about the world origin)."""

    time: np.ndarray  # (n,)
    components: tuple[int, ...]  # indices into dynamics.contact.COMPONENTS that the floating base spans
    feet: PointSet
    hands: PointSet
    point_positions: np.ndarray  # (n, n_foot_points, 3) m, world
    point_forces: np.ndarray  # (n, n_foot_points, 3) N, world
    hand_forces: np.ndarray  # (n, n_hand_points, 3) N, world: the load on the hand
    active: np.ndarray  # (n, n_foot_points) bool
    held: np.ndarray  # (n,) bool
    implied: np.ndarray  # (n, 6): the ground wrench the motion needs (with the load while held)
    body_wrenches: np.ndarray  # (n, n_foot_bodies, 6)
    hand_wrenches: np.ndarray  # (n, n_hand_bodies, 6)
    load_wrench: np.ndarray  # (n, 6): what the held load exerts on the hands (zero when not held)
    residual_before: np.ndarray  # (n_base, n): floating-base generalized forces without contact
    residual_after: np.ndarray  # (n_base, n): with the estimated wrenches
    tau: np.ndarray  # (n_dof, n): generalized forces with the estimated wrenches
    feasible: np.ndarray  # (n,) bool: contact supplied the wrench (False: least-residual frame)
    weight: float  # N: the subject's body weight
    base_dofs: list[str]
    dof_names: list[str]
    options: GrfOptions = field(default_factory=GrfOptions)
    solve_time_s: float = 0.0  # the per-frame QPs only

    @property
    def total(self) -> np.ndarray:
        """(n, 6) the estimated total ground wrench."""
        return self.body_wrenches.sum(axis=1)

    @property
    def unmatched(self) -> np.ndarray:
        """(n, 6) implied minus estimated ground wrench plus the hands' shortfall (zero where feasible)."""
        return (self.implied - self.total) + (self.load_wrench - self.hand_wrenches.sum(axis=1))


# ------------------------------------------------------------------ the point sets of a skeleton
def foot_points(skeleton) -> PointSet:
    """Every foot's contact-point set (``Foot.force_points``), feet in declaration order."""
    names = [n for foot in skeleton.roles.feet for n in foot.force_points()]
    return _point_set(skeleton, names)


def hand_points(skeleton) -> PointSet:
    """Every hand's contact-point set (``Hand.contact_set``; a hand without one: its grip points)."""
    names = []
    for hand in skeleton.roles.hands:
        names += list(hand.contact_set) or [p.name for p in skeleton.points_of_kind("grip") if p.body == hand.body]
    return _point_set(skeleton, names)


def _point_set(skeleton, names: Sequence[str]) -> PointSet:
    points = [skeleton.points[n] for n in names]
    return PointSet(list(names), [p.body for p in points], [tuple(float(x) for x in p.position) for p in points])


# ------------------------------------------------------------------ the estimation
def estimate_grf(skeleton, motion, load=None, options: GrfOptions | None = None) -> GrfEstimate:
    """Per-frame point forces for ``motion`` (a ``motion.source.Motion`` of ``skeleton``; see the module docstring).

    ``load``: the load (``skeleton.build.build_load``) held while ``options.held`` says (all along by default),
    or None.
    """
    import time as clock

    from motionspec.dynamics.algebra import numpy_ops
    from motionspec.dynamics.contact import ContactWrench, apply_contact_wrenches, spanned_components
    from motionspec.dynamics.inverse import inverse_dynamics
    from motionspec.skeleton.model import stack

    options = options or GrfOptions()
    options.check()
    if not skeleton.floating_dofs:
        raise GrfError(f"skeleton {skeleton.name!r} has no floating base (its feet are fixed to the world), so the "
                       "ground reaction is its base joint's reaction, not a distribution over the feet; use a "
                       "model with a floating base (sagittal-14dof)")
    feet = foot_points(skeleton)
    if not feet.names:
        raise GrfError(f"skeleton {skeleton.name!r} declares no feet with contact points (SkeletonRoles.feet)")
    hands = hand_points(skeleton) if load is not None else PointSet([], [], [])
    if load is not None and not hands.names:
        raise GrfError(f"skeleton {skeleton.name!r} declares no hands (SkeletonRoles.hands) to hold the load")
    n = motion.n_samples
    q, qd, qdd = (list(np.asarray(a, dtype=float)) for a in (motion.q, motion.qd, motion.qdd))
    ops = numpy_ops()
    free = inverse_dynamics(skeleton, q, qd, qdd, (), ops)
    kin = free.kinematics
    held = _held_mask(motion.time, options.held) if load is not None else np.zeros(n, dtype=bool)
    base = skeleton.floating_dofs
    index = [skeleton.dof_index[d] for d in base]
    implied = _ground(free, n)
    before = stack(free.tau, (n,))[index]
    if load is not None:  # the load's push on the hands reaches the floor through the body
        loaded = inverse_dynamics(skeleton, q, qd, qdd, (load,), ops, kinematics=kin)
        implied = np.where(held[:, None], _ground(loaded, n), implied)
        before = np.where(held[None, :], stack(loaded.tau, (n,))[index], before)
    load_wrench = _ground(free, n) - implied  # what the held load exerts on the body, about the world origin
    p_feet, v_feet = _point_states(kin, feet, n)
    p_hands, _ = _point_states(kin, hands, n)
    active = (p_feet[:, :, 2] - options.floor <= options.height) & (np.linalg.norm(v_feet, axis=2) <= options.speed)
    components = spanned_components(skeleton)
    weight = skeleton.total_mass * skeleton.gravity
    solver = FrameQP(components, options, weight)
    point_forces = np.zeros((n, len(feet.names), 3))
    hand_forces = np.zeros((n, len(hands.names), 3))
    feasible = np.ones(n, dtype=bool)
    started = clock.perf_counter()
    for k in range(n):
        hand_p = p_hands[k] if held[k] else p_hands[k, :0]
        f_feet, f_hands, ok = solver.solve(p_feet[k, active[k]], implied[k], hand_p, load_wrench[k])
        point_forces[k, active[k]] = f_feet
        if held[k]:
            hand_forces[k] = f_hands
        feasible[k] = ok
    solve_time = clock.perf_counter() - started
    body_wrenches = _group_wrenches(feet, p_feet, point_forces)
    hand_wrenches = _group_wrenches(hands, p_hands, hand_forces)
    contact = [ContactWrench(b, tuple(body_wrenches[:, i, j] for j in range(3)),
                             tuple(body_wrenches[:, i, j] for j in range(3, 6))) for i, b in enumerate(feet.groups)]
    contact += [ContactWrench(b, tuple(hand_wrenches[:, i, j] for j in range(3)),
                              tuple(hand_wrenches[:, i, j] for j in range(3, 6))) for i, b in enumerate(hands.groups)]
    after = apply_contact_wrenches(skeleton, free, contact)
    tau = stack(after.tau, (n,))
    return GrfEstimate(np.asarray(motion.time, dtype=float), components, feet, hands, p_feet, point_forces,
                       hand_forces,
                       active, held, implied, body_wrenches, hand_wrenches, load_wrench, before, tau[index], tau,
                       feasible, weight, list(base), list(skeleton.dof_names), options, solve_time)


def _ground(result, n: int) -> np.ndarray:
    """(n, 6) the ground wrench of an inverse-dynamics result (force, moment about the world origin)."""
    from motionspec.skeleton.model import stack

    return np.vstack([stack(result.ground_force, (n,)), stack(result.ground_moment, (n,))]).T


def _held_mask(time: np.ndarray, windows) -> np.ndarray:
    time = np.asarray(time, dtype=float)
    if windows is None:
        return np.ones(len(time), dtype=bool)
    mask = np.zeros(len(time), dtype=bool)
    for start, end in windows:
        mask |= (time >= start - 1e-9) & (time <= end + 1e-9)
    return mask


def _point_states(kin, points: PointSet, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, n_points, 3) world positions and velocities of the points."""
    from motionspec.dynamics.kinematics import point_kinematics
    from motionspec.skeleton.model import stack

    p = np.zeros((n, len(points.names), 3))
    v = np.zeros_like(p)
    for i, (body, local) in enumerate(zip(points.bodies, points.positions)):
        state = point_kinematics(kin, body, local)
        p[:, i] = stack(state.p, (n,)).T
        v[:, i] = stack(state.v, (n,)).T
    return p, v


def _group_wrenches(points: PointSet, positions: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """(n, n_groups, 6): per body, the sum of its point forces and of their moments about the world origin."""
    groups = points.groups
    out = np.zeros((forces.shape[0], len(groups), 6))
    moments = np.cross(positions, forces)
    for i, body in enumerate(points.bodies):
        g = groups.index(body)
        out[:, g, :3] += forces[:, i]
        out[:, g, 3:] += moments[:, i]
    return out


# ------------------------------------------------------------------ one frame's QP
class FrameQP:
    """The QP of one frame (module docstring), in units of the body weight W (forces) and W m (moments)."""

    def __init__(self, components: Sequence[int], options: GrfOptions, weight: float):
        import clarabel

        self.components = list(components)
        self.planar = set(self.components) <= {0, 2, 4}
        self.axes = list(PLANAR_AXES) if self.planar else [0, 1, 2]
        self.options = options
        self.weight = float(weight)
        self.settings = clarabel.DefaultSettings()
        self.settings.verbose = False
        self._clarabel = clarabel
        self._cache: dict = {}

    # the wrench rows of one group of points: [I; [p]x] restricted to the spanned components and force axes
    def _wrench_rows(self, positions: np.ndarray) -> np.ndarray:
        k = len(positions)
        block = np.zeros((6, k, 3))
        block[0, :, 0] = block[1, :, 1] = block[2, :, 2] = 1.0
        x, y, z = positions[:, 0], positions[:, 1], positions[:, 2]
        block[3, :, 1], block[3, :, 2] = -z, y  # (p x f)_x = y f_z - z f_y
        block[4, :, 0], block[4, :, 2] = z, -x  # (p x f)_y = z f_x - x f_z
        block[5, :, 0], block[5, :, 1] = -y, x  # (p x f)_z = x f_y - y f_x
        return block[self.components][:, :, self.axes].reshape(len(self.components), k * len(self.axes))

    def solve(self, feet: np.ndarray, ground: np.ndarray, hands: np.ndarray, load: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, bool]:
        """Point forces (N, world, (k, 3)) at the active foot points ``feet`` and the held hand points ``hands``
        (world positions) for the ground wrench ``ground`` and the load's wrench ``load`` (6-vectors about the
        world origin); False when the least-residual problem had to be solved."""
        W = self.weight
        rhs = np.concatenate([ground[self.components], load[self.components] if len(hands) else []]) / W
        carried = len(feet) > 0 or not np.any(rhs[:len(self.components)])
        x = self._solve(feet, hands, rhs, slack=False) if carried else None
        ok = x is not None
        if x is None:
            x = self._solve(feet, hands, rhs, slack=True)
        d = len(self.axes)
        f = np.zeros((len(feet) + len(hands), 3))
        f[:, self.axes] = x[:(len(feet) + len(hands)) * d].reshape(-1, d) * W
        return f[:len(feet)], f[len(feet):], ok

    def _solve(self, feet: np.ndarray, hands: np.ndarray, rhs: np.ndarray, slack: bool) -> np.ndarray | None:
        from scipy import sparse

        d, nc = len(self.axes), len(self.components)
        nf, nh = len(feet) * d, len(hands) * d
        n_rows = nc * (1 + (len(hands) > 0))
        nv = nf + nh + (n_rows if slack else 0)
        if nv == 0:
            return np.zeros(0)
        G, h, cones, P = self._structure(len(feet), len(hands), slack)
        eq = np.zeros((n_rows, nv))
        if len(feet):
            eq[:nc, :nf] = self._wrench_rows(feet)
        if len(hands):
            eq[nc:, nf:nf + nh] = self._wrench_rows(hands)
        if slack:
            eq[:, nf + nh:] = np.eye(n_rows)
        A = sparse.csc_matrix(np.vstack([eq, G]))
        solver = self._clarabel.DefaultSolver(P, np.zeros(nv), A, np.concatenate([rhs, h]), cones, self.settings)
        solution = solver.solve()
        if str(solution.status) not in SOLVED and not slack:
            return None
        x = np.asarray(solution.x, dtype=float)
        if not slack and np.max(np.abs(eq @ x - rhs), initial=0.0) > 1e-7:
            return None  # "solved" to a looser tolerance than the equations need: treat as not carried
        return x

    def _structure(self, k: int, n_hand: int, slack: bool):
        """The parts of a frame's QP that depend only on how many points take part (cached): the inequality
        rows G x <= h (or the cones), the cone list (equations first) and P."""
        key = (k, n_hand, slack)
        if key in self._cache:
            return self._cache[key]
        from scipy import sparse

        clarabel = self._clarabel
        d, nc = len(self.axes), len(self.components)
        nf, nh = k * d, n_hand * d
        n_rows = nc * (1 + (n_hand > 0))
        nv = nf + nh + (n_rows if slack else 0)
        z = self.axes.index(2)
        mu, cap = self.options.friction, self.options.cap
        rows, b, cones = [], [], [clarabel.ZeroConeT(n_rows)]
        if k:
            normal = np.zeros((k, nv))
            normal[np.arange(k), np.arange(k) * d + z] = 1.0
            rows += [-normal, normal]  # f_z >= 0, f_z <= cap
            b += [np.zeros(k), np.full(k, cap)]
            tangents = [a for a in range(d) if a != z]
            if self.options.friction_model == "pyramid":
                mu_t = mu if self.planar else mu / np.sqrt(2.0)
                for t in tangents:
                    tangent = np.zeros((k, nv))
                    tangent[np.arange(k), np.arange(k) * d + t] = 1.0
                    rows += [tangent - mu_t * normal, -tangent - mu_t * normal]
                    b += [np.zeros(k), np.zeros(k)]
                cones.append(clarabel.NonnegativeConeT(2 * k * (1 + len(tangents))))
            else:
                cones.append(clarabel.NonnegativeConeT(2 * k))
                for i in range(k):  # (mu f_z, f_t...) in the second-order cone: s = b - A x in K
                    cone = np.zeros((d, nv))
                    cone[0, i * d + z] = -mu
                    for j, t in enumerate(tangents):
                        cone[1 + j, i * d + t] = -1.0
                    rows.append(cone)
                    b.append(np.zeros(d))
                    cones.append(clarabel.SecondOrderConeT(d))
        if n_hand:
            box = np.zeros((nh, nv))
            box[np.arange(nh), nf + np.arange(nh)] = 1.0
            rows += [box, -box]
            b += [np.full(nh, cap), np.full(nh, cap)]
            cones.append(clarabel.NonnegativeConeT(2 * nh))
        diag = np.ones(nv)
        if slack:
            diag[:nf + nh] = SLACK_TIE_BREAK
        G = np.vstack(rows) if rows else np.zeros((0, nv))
        h = np.concatenate(b) if b else np.zeros(0)
        self._cache[key] = (G, h, cones, sparse.diags(diag, format="csc"))
        return self._cache[key]
