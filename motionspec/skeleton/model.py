"""The kinematic tree: bodies, one-DOF joints between them, and named points.

Every joint moves its child body relative to a constant *placement* in the
parent frame: a rotation about (revolute) or a translation along (prismatic) a
constant unit axis.  A chain of joints through massless bodies models a
floating base (two prismatic + one revolute DOF in the sagittal plane, six DOF
in 3D).  The formulation is spatial (3x3 rotations, 3-vectors); planar models
are the special case where every axis is normal to the sagittal plane.

Conventions (SI throughout): world x anterior, y to the subject's left, z up;
gravity along -z.  Angles in radians, lengths in metres, masses in kilograms.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from motionspec.dynamics.algebra import Mat3, Vec3
from motionspec.dynamics.joints import WORLD, JointKind
from motionspec.dynamics.spatial import Placement
from motionspec.errors import SkeletonError

if TYPE_CHECKING:
    from motionspec.dynamics.loads import Load

STANDARD_GRAVITY = 9.80665


@dataclass(frozen=True)
class Body:
    """A rigid segment: mass (kg), centre of mass (m, body frame), inertia about the COM (kg m^2, body frame)."""

    name: str
    mass: float
    com: Vec3 = (0.0, 0.0, 0.0)
    inertia: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Joint:
    """One degree of freedom moving ``child`` relative to ``parent``.

    child frame = parent frame * placement * motion(axis, q + offset).
    ``limits`` bound q (rad or m); ``effort_limits`` bound the generalized force
    (N m or N) as (lower, upper); ``strength`` (a ``skeleton.strength.JointStrength``, or None) is
    its dynamic strength, a function of q, q-dot and the strength percentile.  ``actuated`` is False for floating-base DOFs,
    whose generalized force is the residual the ground must supply.
    """

    name: str
    kind: JointKind
    parent: str
    child: str
    placement: Placement = field(default_factory=Placement)
    axis: Vec3 = (0.0, 0.0, 1.0)
    offset: float = 0.0
    limits: tuple[float, float] | None = None
    effort_limits: tuple[float, float] | None = None
    actuated: bool = True
    strength: Any = field(default=None, compare=False)  # skeleton.strength.JointStrength: dynamic strength


@dataclass(frozen=True)
class DerivedAngle:
    """An angle linear in the coordinates: offset + sum_dof coefficient * q_dof (rad).

    Planar segment angles (against the horizontal) and included joint angles
    are of this form; so are their velocities and accelerations (offset dropped).
    """

    offset: float
    coefficients: Mapping[str, float]
    description: str = ""

    def value(self, q_of) -> Any:
        """offset + sum c q, with ``q_of(dof)`` returning the coordinate (or its derivative with offset 0)."""
        total: Any = self.offset
        for dof, c in self.coefficients.items():
            total = total + c * q_of(dof)
        return total


@dataclass(frozen=True)
class Point:
    """A named point fixed on a body (contact point, grip, collision circle centre, contact-set point).

    ``contact``: a support point the solve's contact rows use (heel, ball,
    toe); ``contact_set``: one of the denser points where the ground or a held
    load may push when forces are estimated from a motion (``Foot.contact_set``,
    ``Hand.contact_set``; see ``motion.grf``), left out of the solve's rows.
    """

    name: str
    body: str
    position: Vec3
    kind: str = "marker"  # contact | contact_set | grip | collision | marker
    radius: float | None = None


@dataclass(frozen=True)
class Foot:
    """One foot as the framework draws and reports it: its ground-contact bodies and its sole, rear to front.

    ``bodies`` are the body names a phase's ``ground_contact`` may load;
    ``sole`` names points (heel, ball, toe ...) from the rear to the front —
    the stick figure draws the sole through them and the ground-reaction plot
    shades the span from the first to the last.  ``supports`` gives, per
    body, the points whose hull on the floor is where that body can press:
    its centre of pressure stays inside it (rear and front point in 2D, a
    convex polygon, counter-clockwise seen from above, in 3D); by default the
    whole sole for a one-body foot.  ``contact_set`` names the points, on
    the foot's bodies, where ground forces act when they are estimated from a
    motion (paper 004's discrete contact points; ``motion.grf``); by default
    every support point and sole point.
    """

    name: str
    bodies: tuple[str, ...]
    sole: tuple[str, ...] = ()
    supports: tuple[tuple[str, ...], ...] = ()
    contact_set: tuple[str, ...] = ()

    def support_of(self, body: str) -> tuple[str, ...]:
        """The support points of one of this foot's bodies."""
        if self.supports:
            return self.supports[self.bodies.index(body)]
        return self.sole if len(self.bodies) == 1 else ()

    def force_points(self) -> tuple[str, ...]:
        """The contact-set points, or the support and sole points without one (each name once)."""
        if self.contact_set:
            return self.contact_set
        return tuple(dict.fromkeys((*self.sole, *(p for s in self.supports for p in s))))


@dataclass(frozen=True)
class Hand:
    """A hand (or both hands lumped) that can hold the load: its body and the points where the load pushes.

    ``contact_set`` names points on ``body`` (paper 004: 11 per hand); while
    the load is held, the forces at these points carry the load's own
    equations of motion (``motion.grf``).  ``wrist`` names the point where the
    hand meets the forearm: the figures draw the hand from it through the
    contact set (the forearm ends there, not at the grip in the load).
    """

    name: str
    body: str
    contact_set: tuple[str, ...] = ()
    wrist: str | None = None


@dataclass(frozen=True)
class Head:
    """How the figures draw the head: a circle touching ``top`` on the line from ``base`` (the neck's root).

    ``size`` is the head's diameter as a fraction of the ``base``-to-``top``
    distance (so it scales with the subject); the neck is drawn from ``base``
    to the bottom of the circle.
    """

    base: str
    top: str
    size: float


@dataclass(frozen=True)
class SkeletonRoles:
    """What the framework needs to know about a model beyond its tree, declared by the model (preset or tree).

    * ``floating_base``: the unactuated DOFs that place the model in the world
      (empty for a fixed base such as feet fixed on the floor);
    * ``forward``: the floating-base translation along the walking direction
      (a prismatic DOF moving a body of the world along a world axis); the
      stitcher moves each slot along it and a repeated step may advance in it;
      None for a model that does not walk;
    * ``mirror_names``: (left, right) pairs of point, body and derived-angle
      names swapped with the DOF ``mirror_pairs`` of the skeleton when a gait
      step is mirrored (e.g. ``heel_l``/``heel_r``, ``hindfoot_l``/``hindfoot_r``);
    * ``mirror_negate``: DOFs whose sign flips under the left/right mirror
      (lateral translation, roll and yaw of a 3D base; none in the sagittal plane);
    * ``segments``: the stick figure, as (from, to) pairs of body names (the
      body frame's origin) or point names;
    * ``feet``: the feet (contact bodies, soles and contact-point sets);
    * ``hands``: the hands that hold a load, with their contact-point sets;
    * ``plot_angles`` / ``plot_torques``: the DOFs the summary figures show
      (paper figures usually show a few, not all);
    * ``lumbar_level``: where that joint sits, in words, for the ergonomic reports (a
      model whose lumbar joint is not at L5/S1 says so here);
    * ``lumbar_joint``: the DOF reported as the lumbar joint (L5/S1), whose moment
      the plausibility report compares with the static one; None when the
      model has no lumbar joint;
    * ``landmark_aliases``: (alias, point) pairs giving everyday names to points
      for the spec's landmark references (``knuckle`` for ``grip``:
      ``knuckle_height``; see ``skeleton.landmarks``);
    * ``postures``: named reference postures (DOF -> value, SI) that an
      inverse-kinematics posture starts from and stays near (``squat``,
      ``stand_holding`` ...; see ``skeleton.ik``), so a spec names a style
      instead of typing angles;
    * ``signs``: what a positive value of a DOF means (``"flexion"``,
      ``"dorsiflexion"``, ``"forward"`` ...); its torque is positive in the
      same sense.  The figures print it in their axis labels
      (``knee_r (deg, + = flexion)``); a DOF without one is labelled with
      its joint axis;
    * ``head``: how the figures draw the head (``Head``), None for none;
    * ``marker_set``: the points that stand for a lab's skin markers, fitted
      to measured marker trajectories by inverse kinematics (``motion.ik``);
      empty: every point of kind ``marker`` (a model whose ``marker`` points
      are also joint centres and landmarks, as ``spatial-40dof``'s, names its
      set here).
    """

    floating_base: tuple[str, ...] = ()
    forward: str | None = None
    mirror_names: tuple[tuple[str, str], ...] = ()
    mirror_negate: tuple[str, ...] = ()
    segments: tuple[tuple[str, str], ...] = ()
    feet: tuple[Foot, ...] = ()
    hands: tuple[Hand, ...] = ()
    plot_angles: tuple[str, ...] = ()
    plot_torques: tuple[str, ...] = ()
    lumbar_joint: str | None = None
    lumbar_level: str = ""  # where ``lumbar_joint`` sits anatomically (e.g. not at L5/S1), said in the reports
    landmark_aliases: tuple[tuple[str, str], ...] = ()
    postures: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    signs: Mapping[str, str] = field(default_factory=dict)
    head: Head | None = None
    marker_set: tuple[str, ...] = ()

    @property
    def contact_bodies(self) -> tuple[str, ...]:
        """Every foot's contact bodies, in declaration order."""
        return tuple(b for foot in self.feet for b in foot.bodies)

    def support_of(self, body: str) -> tuple[str, ...]:
        """The support points of a contact body (``Foot.supports``); () for a body of no foot."""
        for foot in self.feet:
            if body in foot.bodies:
                return foot.support_of(body)
        return ()


class Skeleton:
    """A validated kinematic tree with inertial data and named points.

    Joints are stored in topological order (every parent body before its
    children), which is the order of the generalized coordinates ``dof_names``.
    """

    def __init__(
        self,
        name: str,
        bodies: Iterable[Body],
        joints: Iterable[Joint],
        points: Iterable[Point] = (),
        *,
        gravity: float = STANDARD_GRAVITY,
        mirror_pairs: Sequence[tuple[str, str]] = (),
        description: str = "",
        sources: Sequence[str] = (),
        derived_angles: Mapping[str, "DerivedAngle"] | None = None,
        roles: SkeletonRoles | None = None,
    ):
        self.name = name
        self.description = description
        self.sources = tuple(sources)
        self.gravity = float(gravity)
        self.bodies: dict[str, Body] = {}
        for body in bodies:
            if body.name in self.bodies or body.name == WORLD:
                raise SkeletonError(f"duplicate or reserved body name {body.name!r}")
            if body.mass < 0:
                raise SkeletonError(f"body {body.name!r} has negative mass {body.mass}")
            self.bodies[body.name] = body
        self.joints: tuple[Joint, ...] = _topological(list(joints), self.bodies)
        self.points: dict[str, Point] = {}
        for point in points:
            if point.body not in self.bodies:
                raise SkeletonError(f"point {point.name!r} is on unknown body {point.body!r}")
            if point.name in self.points:
                raise SkeletonError(f"duplicate point name {point.name!r}")
            self.points[point.name] = point
        self.mirror_pairs = tuple(mirror_pairs)
        for left, right in self.mirror_pairs:
            for dof in (left, right):
                if dof not in self.dof_index:
                    raise SkeletonError(f"mirror pair names unknown DOF {dof!r}")
        self.derived_angles: dict[str, DerivedAngle] = {}
        for angle_name, angle in (derived_angles or {}).items():
            self.add_derived_angle(angle_name, angle)
        self.roles = _checked_roles(self, roles if roles is not None else default_roles(self))

    def add_derived_angle(self, name: str, angle: "DerivedAngle") -> None:
        """Register an angle that is a linear function of the coordinates (e.g. a segment or included angle)."""
        if name in self.dof_index:
            raise SkeletonError(f"derived angle {name!r} has the name of a DOF")
        for dof in angle.coefficients:
            if dof not in self.dof_index:
                raise SkeletonError(f"derived angle {name!r} refers to unknown DOF {dof!r}")
        self.derived_angles[name] = angle

    # ------------------------------------------------------------------ lookup
    @classmethod
    def from_preset(cls, name: str, *, stature: float, mass: float, sex: str = "male", **options: Any) -> "Skeleton":
        """Build a registered preset (entry-point group ``motionspec.skeletons``) for one subject.

        ``stature`` in metres, ``mass`` in kilograms, ``sex`` ``"male"`` or ``"female"``.
        """
        from motionspec.registry import skeletons

        preset = skeletons.get(name)
        params = preset.Params.model_validate({"stature": stature, "mass": mass, "sex": sex, **options})
        return preset(params).build()

    @property
    def dof_names(self) -> list[str]:
        return [j.name for j in self.joints]

    @property
    def n_dof(self) -> int:
        return len(self.joints)

    @property
    def dof_index(self) -> dict[str, int]:
        return {j.name: i for i, j in enumerate(self.joints)}

    @property
    def total_mass(self) -> float:
        return float(sum(b.mass for b in self.bodies.values()))

    @property
    def actuated_dofs(self) -> list[str]:
        return [j.name for j in self.joints if j.actuated]

    @property
    def floating_dofs(self) -> list[str]:
        return [j.name for j in self.joints if not j.actuated]

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise SkeletonError(f"unknown DOF {name!r}; known: {', '.join(self.dof_names)}")

    def points_of_kind(self, kind: str) -> list[Point]:
        return [p for p in self.points.values() if p.kind == kind]

    def parent_joint_of(self, body: str) -> Joint:
        for j in self.joints:
            if j.child == body:
                return j
        raise SkeletonError(f"body {body!r} has no parent joint")

    def mirror_permutation(self) -> np.ndarray:
        """Index map swapping left/right DOFs (the next gait step), identity elsewhere."""
        perm = np.arange(self.n_dof)
        index = self.dof_index
        for left, right in self.mirror_pairs:
            perm[index[left]], perm[index[right]] = index[right], index[left]
        return perm

    def mirror_signs(self) -> np.ndarray:
        """+1 per DOF, -1 for the DOFs whose sign flips under the mirror: mirrored q_i = sign_i q_perm(i)."""
        signs = np.ones(self.n_dof)
        for dof in self.roles.mirror_negate:
            signs[self.dof_index[dof]] = -1.0
        return signs

    def mirror_name(self, name: str) -> str:
        """The left/right counterpart of a DOF, point, body or derived-angle name (itself if it has none)."""
        for left, right in (*self.mirror_pairs, *self.roles.mirror_names):
            if name == left:
                return right
            if name == right:
                return left
        return name

    def forward_axis(self) -> np.ndarray | None:
        """World direction (unit 3-vector) in which the ``forward`` DOF moves the model; None without one."""
        if self.roles.forward is None:
            return None
        return self.axis_in_world(self.roles.forward)

    def axis_in_world(self, dof: str, q=None) -> np.ndarray:
        """World direction (unit 3-vector) of a DOF's axis at the numeric pose ``q`` (default: q = 0).

        The joint's axis is given in its parent's frame, which need not be
        aligned with the world (a DH chain's link frames are not): the
        direction comes from the forward kinematics.  A floating-base
        translation listed before every rotation has the same direction at every q.
        """
        from motionspec.dynamics.algebra import numpy_ops
        from motionspec.dynamics.kinematics import forward_kinematics

        self.joint(dof)  # an unknown DOF: SkeletonError
        q = np.zeros(self.n_dof) if q is None else np.asarray(q, dtype=float)
        zeros = [0.0] * self.n_dof
        kin = forward_kinematics(self, list(q), zeros, zeros, numpy_ops())
        return np.asarray(kin.axes[dof], dtype=float).ravel()

    # ------------------------------------------------------------- numerics
    def _coords(self, q, qd=None, qdd=None):
        q = np.asarray(q, dtype=float)
        if q.shape[0] != self.n_dof:
            raise ValueError(f"expected {self.n_dof} coordinates ({', '.join(self.dof_names)}), got {q.shape[0]}")
        qd = np.zeros_like(q) if qd is None else np.asarray(qd, dtype=float)
        qdd = np.zeros_like(q) if qdd is None else np.asarray(qdd, dtype=float)
        return q, qd, qdd

    def kinematics(self, q, qd=None, qdd=None):
        """World-frame kinematics of every body for numeric q (shape (n,) or (n, nodes))."""
        from motionspec.dynamics.algebra import numpy_ops
        from motionspec.dynamics.kinematics import forward_kinematics

        q, qd, qdd = self._coords(q, qd, qdd)
        return forward_kinematics(self, list(q), list(qd), list(qdd), numpy_ops())

    def inverse_dynamics(self, q, qd, qdd, loads: Sequence["Load"] = (), contact: Sequence = ()) -> np.ndarray:
        """Generalized forces (N m / N) in ``dof_names`` order for numeric q, qd, qdd.

        Without ``contact`` the floating-base entries are the residual
        generalized forces the environment must supply and the legs move as in
        the air.  ``contact`` lists ``dynamics.contact.ContactWrench`` objects
        (force and moment about the world origin on a body): the joints between
        the root and each body carry its wrench, and when the wrenches add up
        to the ground reaction the residual vanishes.  Inputs may carry a
        trailing node axis, shape (n_dof, n_nodes); the output then has the
        same shape.
        """
        from motionspec.dynamics.algebra import numpy_ops
        from motionspec.dynamics.contact import apply_contact_wrenches
        from motionspec.dynamics.inverse import inverse_dynamics

        q, qd, qdd = self._coords(q, qd, qdd)
        result = inverse_dynamics(self, list(q), list(qd), list(qdd), loads, numpy_ops())
        if contact:
            result = apply_contact_wrenches(self, result, list(contact))
        return stack(result.tau, q.shape[1:])

    def point_position(self, name: str, q) -> np.ndarray:
        """World position (m) of a named point."""
        from motionspec.dynamics.kinematics import point_kinematics

        q = np.asarray(q, dtype=float)
        kin = self.kinematics(q)
        point = self.points[name]
        return stack(point_kinematics(kin, point.body, point.position).p, q.shape[1:])

    def to_mjcf(self, loads: Sequence["Load"] = (), *, model_name: str | None = None, motion=None) -> str:
        """MJCF XML of this model (joint order = ``dof_names``; full-precision numbers); ``motion`` =
        (time, q of shape (n_dof, N)) adds the samples as keyframes."""
        from motionspec.skeleton.mjcf import skeleton_to_mjcf

        return skeleton_to_mjcf(self, loads, model_name=model_name, motion=motion)

    def summary(self) -> Mapping[str, Any]:
        return {
            "name": self.name,
            "n_dof": self.n_dof,
            "dofs": self.dof_names,
            "total_mass_kg": self.total_mass,
            "bodies": {b.name: b.mass for b in self.bodies.values()},
        }

    def __repr__(self) -> str:
        return f"Skeleton({self.name!r}, {self.n_dof} DOF, {len(self.bodies)} bodies, {self.total_mass:.3f} kg)"


def default_roles(skeleton: Skeleton) -> SkeletonRoles:
    """Roles of a model that declares none (an inline tree): what can be read off the tree itself.

    Floating base = the unactuated DOFs; no walking direction; the stick
    figure joins every massive parent body's origin to its children's and to
    its grip and marker points; one foot per body carrying contact points.
    """
    segments = [(j.parent, j.child) for j in skeleton.joints
                if j.parent != WORLD and skeleton.bodies[j.parent].mass > 0]
    segments += [(p.body, p.name) for p in skeleton.points.values() if p.kind in ("grip", "marker")]
    feet = []
    for body in dict.fromkeys(p.body for p in skeleton.points.values() if p.kind == "contact"):
        sole = tuple(p.name for p in skeleton.points.values() if p.kind == "contact" and p.body == body)
        feet.append(Foot(body, (body,), sole))
    return SkeletonRoles(floating_base=tuple(skeleton.floating_dofs), segments=tuple(segments), feet=tuple(feet),
                         plot_angles=tuple(skeleton.actuated_dofs), plot_torques=tuple(skeleton.actuated_dofs))


def _checked_roles(skeleton: Skeleton, roles: SkeletonRoles) -> SkeletonRoles:
    """``roles`` if every name it uses exists in ``skeleton`` (a preset's own bug otherwise)."""
    dofs = skeleton.dof_index
    places = set(skeleton.bodies) | set(skeleton.points)
    named = set(dofs) | places | set(skeleton.derived_angles)
    for dof in (*roles.floating_base, *roles.mirror_negate, *roles.plot_angles, *roles.plot_torques,
                *((roles.lumbar_joint,) if roles.lumbar_joint else ())):
        if dof not in dofs:
            raise SkeletonError(f"skeleton roles name unknown DOF {dof!r}")
    for name in (n for pair in roles.mirror_names for n in pair):
        if name not in named:
            raise SkeletonError(f"mirror names name unknown point, body or angle {name!r}")
    for name in (n for pair in roles.segments for n in pair):
        if name not in places:
            raise SkeletonError(f"stick-figure segment names unknown body or point {name!r}")
    for foot in roles.feet:
        for name in (*foot.bodies, *foot.sole, *(p for support in foot.supports for p in support)):
            if name not in places:
                raise SkeletonError(f"foot {foot.name!r} names unknown body or point {name!r}")
        if foot.supports and len(foot.supports) != len(foot.bodies):
            raise SkeletonError(f"foot {foot.name!r} needs one support per contact body")
        for name in foot.contact_set:
            if name not in skeleton.points or skeleton.points[name].body not in foot.bodies:
                raise SkeletonError(f"foot {foot.name!r}: contact-set point {name!r} is not a point of its bodies")
    for hand in roles.hands:
        if hand.body not in skeleton.bodies:
            raise SkeletonError(f"hand {hand.name!r} names unknown body {hand.body!r}")
        for name in hand.contact_set:
            if name not in skeleton.points or skeleton.points[name].body != hand.body:
                raise SkeletonError(f"hand {hand.name!r}: contact-set point {name!r} is not a point of {hand.body!r}")
    for hand in roles.hands:
        if hand.wrist is not None and (hand.wrist not in skeleton.points or skeleton.points[hand.wrist].body
                                       != hand.body):
            raise SkeletonError(f"hand {hand.name!r}: wrist {hand.wrist!r} is not a point of {hand.body!r}")
    for name in roles.marker_set:
        if name not in skeleton.points:
            raise SkeletonError(f"marker set names unknown point {name!r}")
    for dof in roles.signs:
        if dof not in dofs:
            raise SkeletonError(f"sign convention names unknown DOF {dof!r}")
    if roles.head is not None:
        for name in (roles.head.base, roles.head.top):
            if name not in places:
                raise SkeletonError(f"head names unknown body or point {name!r}")
    for alias, point in roles.landmark_aliases:
        if point not in skeleton.points:
            raise SkeletonError(f"landmark alias {alias!r} names unknown point {point!r}")
    for style, values in roles.postures.items():
        for dof in values:
            if dof not in dofs:
                raise SkeletonError(f"reference posture {style!r} names unknown DOF {dof!r}")
    if roles.forward is not None:
        joint = skeleton.joint(roles.forward)
        if joint.kind is not JointKind.PRISMATIC or joint.parent != WORLD or roles.forward not in roles.floating_base:
            raise SkeletonError(f"forward DOF {roles.forward!r} must be a floating-base prismatic joint on the world")
    return roles


def stack(values, shape: tuple[int, ...]) -> np.ndarray:
    """Numeric results (floats where structurally zero, arrays elsewhere) as one array of ``shape`` per value."""
    return np.array([np.broadcast_to(np.asarray(v, dtype=float), shape) for v in values])


def _topological(joints: list[Joint], bodies: Mapping[str, Body]) -> tuple[Joint, ...]:
    """Order joints parent-first; reject unknown bodies, bodies with two parents, cycles."""
    names = [j.name for j in joints]
    duplicates = {n for n in names if names.count(n) > 1}
    if duplicates:
        raise SkeletonError(f"duplicate joint names: {', '.join(sorted(duplicates))}")
    seen_child: dict[str, str] = {}
    for j in joints:
        for body in (j.parent, j.child):
            if body != WORLD and body not in bodies:
                raise SkeletonError(f"joint {j.name!r} refers to unknown body {body!r}")
        if j.child == WORLD:
            raise SkeletonError(f"joint {j.name!r} cannot move the world")
        if j.child in seen_child:
            raise SkeletonError(f"body {j.child!r} has two parent joints: {seen_child[j.child]!r} and {j.name!r}")
        seen_child[j.child] = j.name
        axis = np.asarray(j.axis, dtype=float)
        if abs(np.linalg.norm(axis) - 1.0) > 1e-12:
            raise SkeletonError(f"joint {j.name!r} axis must be a unit vector, got {tuple(axis)}")
        if j.limits is not None and j.limits[0] > j.limits[1]:
            raise SkeletonError(f"joint {j.name!r} has lower limit above upper limit {j.limits}")
    # Stable order: keep the declared order, deferring a joint until its parent body is placed.
    ordered: list[Joint] = []
    placed = {WORLD}
    pending = list(joints)
    while pending:
        ready = [j for j in pending if j.parent in placed]
        if not ready:
            break
        first = ready[0]
        ordered.append(first)
        placed.add(first.child)
        pending.remove(first)
    if len(ordered) != len(joints):
        missing = sorted(set(names) - {j.name for j in ordered})
        raise SkeletonError(f"joints not connected to the world (cycle or detached branch): {', '.join(missing)}")
    detached = sorted(set(bodies) - set(seen_child))
    if detached:
        raise SkeletonError(f"bodies without a parent joint: {', '.join(detached)}")
    return tuple(ordered)
