"""External loads on the skeleton: a load held by one body or between two hands (the box) and point forces.

A load turns a kinematic state into the wrench it exerts *on* a body, as a
force (N, world components) and a moment (N m) about the body origin.  Mass
may be an expression (a design variable such as the box weight).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from motionspec.dynamics.algebra import (
    Mat3,
    Scalar,
    Vec3,
    cross,
    matmul,
    matvec,
    mul,
    tmatvec,
    vadd,
    vneg,
    vscale,
    vsub,
)
from motionspec.dynamics.kinematics import KinematicState, PointState, point_kinematics
from motionspec.dynamics.spatial import Placement


@dataclass(frozen=True)
class AppliedWrench:
    body: str
    force: Vec3
    moment: Vec3  # about the body origin


@dataclass(frozen=True)
class RigidLoad:
    """A rigid object welded to ``body`` (e.g. a box held in both hands).

    ``placement`` gives the load frame in the body frame; ``com`` and
    ``inertia`` (about the COM) are in the load frame.  Its weight and inertial
    force act on the body: F = -m (a_c - g), M = -(I dw + w x I w).
    """

    name: str
    body: str
    mass: Scalar
    placement: Placement = field(default_factory=Placement)
    com: Vec3 = (0.0, 0.0, 0.0)
    inertia: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    size: Vec3 | None = None  # box extents (m) along the load frame axes, for geometry
    reference_mass: float | None = None  # a number for scaling constraints when ``mass`` is a design variable

    def com_in_body(self) -> Vec3:
        return tuple(float(x) for x in self.placement.apply(self.com))  # type: ignore[return-value]

    def point(self, kin: KinematicState, local: Vec3) -> Vec3:
        """World position of a point given in the load frame."""
        from motionspec.dynamics.kinematics import point_position

        return point_position(kin, self.body, tuple(float(x) for x in self.placement.apply(local)))

    def state(self, kin: KinematicState) -> PointState:
        """World kinematics of the load's centre of mass."""
        return point_kinematics(kin, self.body, self.com_in_body())

    def wrenches(self, kin: KinematicState, gravity: float) -> list[AppliedWrench]:
        body = kin.bodies[self.body]
        c = self.state(kin)
        inertial_force = vscale(self.mass, c.a)
        weight = (0.0, 0.0, mul(-gravity, self.mass))
        force = vneg(vsub(inertial_force, weight))
        R_WL = matmul(body.R, self.placement.rotation)
        w_l = tmatvec(R_WL, body.w)
        dw_l = tmatvec(R_WL, body.dw)
        spin = vadd(matvec(self.inertia, dw_l), cross(w_l, matvec(self.inertia, w_l)))
        moment_com = vneg(matvec(R_WL, spin))
        lever = vsub(c.p, body.p)
        moment = vadd(moment_com, cross(lever, force))
        return [AppliedWrench(self.body, force, moment)]


@dataclass(frozen=True)
class PointForce:
    """A force (N, world) and optional pure moment (N m, world) applied at a point on ``body``."""

    name: str
    body: str
    point: Vec3
    force: Vec3
    moment: Vec3 = (0.0, 0.0, 0.0)

    def wrenches(self, kin: KinematicState, gravity: float) -> list[AppliedWrench]:  # noqa: ARG002
        body = kin.bodies[self.body]
        lever = matvec(body.R, self.point)
        return [AppliedWrench(self.body, self.force, vadd(self.moment, cross(lever, self.force)))]


@dataclass(frozen=True)
class LevelLoad:
    """A load carried at a point of ``body`` that keeps its orientation in the world (a box held level).

    The hands (through wrists the model does not have) keep the box from
    rotating: it translates with the grip point, so it has no angular velocity
    and its rotational inertia does not load the arm.  Its weight and inertial
    force act at its centre, ``offset`` (world axes) from the grip point:
    F = -m (a_c - g), applied to ``body``.
    """

    name: str
    body: str
    grip: Vec3  # grip point in the body frame
    mass: Scalar
    offset: Vec3 = (0.0, 0.0, 0.0)  # load centre minus grip point, world axes
    inertia: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    size: Vec3 | None = None
    reference_mass: float | None = None  # a number for scaling constraints when ``mass`` is a design variable

    def state(self, kin: KinematicState) -> PointState:
        grip = point_kinematics(kin, self.body, self.grip)
        return PointState(vadd(grip.p, self.offset), grip.v, grip.a)

    def point(self, kin: KinematicState, local: Vec3) -> Vec3:
        """World position of a point given in the (world-aligned) load frame."""
        return vadd(self.state(kin).p, local)

    def wrenches(self, kin: KinematicState, gravity: float) -> list[AppliedWrench]:
        body = kin.bodies[self.body]
        c = self.state(kin)
        force = vneg(vsub(vscale(self.mass, c.a), (0.0, 0.0, mul(-gravity, self.mass))))
        return [AppliedWrench(self.body, force, cross(vsub(c.p, body.p), force))]


@dataclass(frozen=True)
class TwoHandLoad:
    """A load held level between two hands (a box gripped at its sides), shared equally by them.

    The load centre is midway between the two grip points plus ``offset``
    (world axes); it translates and keeps its orientation in the world, like
    ``LevelLoad`` (the hands keep the box level; paper 001, eq. 16, makes the
    hands equal in height).  Its weight and inertial force F = -m (a_c - g)
    are split equally: each hand carries F/2 at its own grip point, which
    meets paper 001's load-sharing condition (the two hands' loads within 2 N)
    exactly.  Because the centre is the midpoint, the two halves also carry
    the load's moment about its centre (zero); the box's rotational inertia
    does not load the arms (it does not rotate).
    """

    name: str
    bodies: tuple[str, str]  # (right, left) hand bodies
    grips: tuple[Vec3, Vec3]  # each grip point in its body's frame
    mass: Scalar
    offset: Vec3 = (0.0, 0.0, 0.0)  # load centre minus the grips' midpoint, world axes
    inertia: Mat3 = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    size: Vec3 | None = None
    reference_mass: float | None = None  # a number for scaling constraints when ``mass`` is a design variable

    @property
    def body(self) -> str:
        """The first (right) hand's body: where a single-body consumer (an export's box node) attaches it."""
        return self.bodies[0]

    def grip_states(self, kin: KinematicState) -> tuple[PointState, PointState]:
        """World kinematics of the two grip points."""
        return tuple(point_kinematics(kin, b, g) for b, g in zip(self.bodies, self.grips))  # type: ignore[return-value]

    def state(self, kin: KinematicState) -> PointState:
        right, left = self.grip_states(kin)
        mid = [vscale(0.5, vadd(a, b)) for a, b in ((right.p, left.p), (right.v, left.v), (right.a, left.a))]
        return PointState(vadd(mid[0], self.offset), mid[1], mid[2])

    def point(self, kin: KinematicState, local: Vec3) -> Vec3:
        """World position of a point given in the (world-aligned) load frame."""
        return vadd(self.state(kin).p, local)

    def wrenches(self, kin: KinematicState, gravity: float) -> list[AppliedWrench]:
        c = self.state(kin)
        force = vneg(vsub(vscale(self.mass, c.a), (0.0, 0.0, mul(-gravity, self.mass))))
        half = vscale(0.5, force)
        out = []
        for body, grip in zip(self.bodies, self.grip_states(kin)):
            out.append(AppliedWrench(body, half, cross(vsub(grip.p, kin.bodies[body].p), half)))
        return out


HeldLoads = (RigidLoad, LevelLoad, TwoHandLoad)  # the loads with a mass and a centre (``state``)
Load = RigidLoad | LevelLoad | TwoHandLoad | PointForce


def box_load(
    mass: Scalar,
    size: Sequence[float],
    body: str,
    placement: Placement | None = None,
    name: str = "box",
) -> RigidLoad:
    """A uniform solid cuboid of extents ``size`` = (x, y, z) metres in its own frame."""
    sx, sy, sz = (float(s) for s in size)
    m = mass if not isinstance(mass, (int, float)) else float(mass)
    inertia = (
        (mul(m, (sy**2 + sz**2) / 12.0), 0.0, 0.0),
        (0.0, mul(m, (sx**2 + sz**2) / 12.0), 0.0),
        (0.0, 0.0, mul(m, (sx**2 + sy**2) / 12.0)),
    )
    return RigidLoad(name, body, m, placement or Placement(), (0.0, 0.0, 0.0), inertia, (sx, sy, sz))


def with_mass(load: RigidLoad | LevelLoad | TwoHandLoad, mass: Scalar, reference: float | None = None):
    """The same load with another mass (a number or a design variable); its inertia scales with the mass.

    ``reference`` (kg) is the number constraints are scaled with (``reference_mass``); by default the
    current mass.
    """
    from dataclasses import replace

    base = float(load.mass)
    ratio = mass if base == 0.0 else mul(mass, 1.0 / base)
    inertia = tuple(tuple(0.0 if float(x) == 0.0 else mul(ratio, float(x)) for x in row) for row in load.inertia)
    return replace(load, mass=mass, inertia=inertia, reference_mass=base if reference is None else reference)


def reference_load_mass(load) -> float:
    """The load mass (kg) constraints and static estimates use: its ``reference_mass`` when the mass is a
    design variable (the same number on every backend), else the mass itself (0 without a load)."""
    if load is None:
        return 0.0
    reference = getattr(load, "reference_mass", None)
    if reference is not None:
        return float(reference)
    mass = load.mass
    return float(mass) if isinstance(mass, (int, float, np.floating)) and not isinstance(mass, bool) else 0.0


def numeric_inertia(load: RigidLoad) -> np.ndarray:
    return np.array([[float(x) for x in row] for row in load.inertia])
