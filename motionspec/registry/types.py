"""The types of the plugin contract: what a plugin receives and may return.

Plugin authors import these from :mod:`motionspec.plugin` (the public module);
they live here, next to the base classes, so that the registry can use them
without depending on the public facade.

Two views of a phase reach a plugin:

* ``Context`` (``integrand``, ``value``, ``rows``): the quantities of one
  phase at its evaluation nodes, as numbers or as symbolic expressions;
* ``PhaseInfo`` (``check``): what is known about the phase before anything is
  compiled — its skeleton, load, contact bodies, transcription, node count and
  graph neighbours — so a plugin can reject a combination with a spec line.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, TypeAlias, runtime_checkable

if TYPE_CHECKING:
    from motionspec.dynamics.kinematics import PointState
    from motionspec.skeleton.model import Skeleton


@runtime_checkable
class Expression(Protocol):
    """A symbolic expression of the backend (Pyomo, CasADi) or a numpy array of node values.

    Plugins combine expressions with the arithmetic operators only (and the
    functions of ``ctx.ops``); they never inspect them.
    """

    def __add__(self, other: Scalar, /) -> Expression: ...
    def __radd__(self, other: Scalar, /) -> Expression: ...
    def __sub__(self, other: Scalar, /) -> Expression: ...
    def __rsub__(self, other: Scalar, /) -> Expression: ...
    def __mul__(self, other: Scalar, /) -> Expression: ...
    def __rmul__(self, other: Scalar, /) -> Expression: ...
    def __truediv__(self, other: Scalar, /) -> Expression: ...
    def __rtruediv__(self, other: Scalar, /) -> Expression: ...
    def __pow__(self, other: Scalar, /) -> Expression: ...
    def __neg__(self) -> Expression: ...


Scalar: TypeAlias = float | Expression
"""A number or a symbolic expression of the backend (SI units)."""

Vec3: TypeAlias = tuple[Scalar, Scalar, Scalar]
"""A vector in world coordinates (x anterior, y left, z up), SI units."""


class MathOps(Protocol):
    """The elementary functions of the current backend (``ctx.ops``): use them instead of ``math``/``numpy``."""

    name: str
    sin: Callable[[Scalar], Scalar]
    cos: Callable[[Scalar], Scalar]
    sqrt: Callable[[Scalar], Scalar]
    exp: Callable[[Scalar], Scalar]
    log: Callable[[Scalar], Scalar]


@runtime_checkable
class HeldLoad(Protocol):
    """The load held in this phase (the spec's ``load:`` section, built for the skeleton)."""

    @property
    def name(self) -> str:
        """The load's name (``load.name`` in the spec)."""

    @property
    def body(self) -> str:
        """The skeleton body that carries it (the grip point's body)."""

    @property
    def mass(self) -> Scalar:
        """Mass (kg); a number unless a study makes it a design variable."""

    @property
    def size(self) -> Vec3 | None:
        """Box extents (depth, width, height) along the load frame axes (m)."""


class GroundContactInfo(Protocol):
    """What a plugin may read about a phase's ground contact (``ctx.contact``)."""

    @property
    def bodies(self) -> tuple[str, ...]:
        """The contact bodies of the phase's ``ground_contact``, in the spec's order."""

    @property
    def windows(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """Per body, the normalized-time windows (s0, s1) in which it touches the floor."""

    @property
    def supports(self) -> tuple[tuple[str, ...], ...]:
        """Per body, the skeleton points bounding where it can press (its centre of pressure stays inside)."""

    @property
    def friction(self) -> float:
        """Coefficient of static friction mu."""

    @property
    def weight(self) -> float:
        """(body + load) weight (N) the contact rows are scaled by."""


@runtime_checkable
class Context(Protocol):
    """The phase context ``ctx`` that ``integrand``, ``value`` and ``rows`` receive.

    Every quantity is SI in the world frame (x anterior, y left, z up), at node
    ``k`` in ``0 .. n_nodes - 1`` or at a normalized time ``s`` in [0, 1].  The
    same plugin code runs on numbers (results, reports) and on expressions
    (the NLP), so combine values with operators and ``ctx.ops`` only.
    """

    @property
    def skeleton(self) -> Skeleton:
        """The subject's skeleton: DOF names, joints with limits and effort limits, bodies, points."""

    @property
    def load(self) -> HeldLoad | None:
        """The held load, or None when the spec has no ``load:`` section."""

    @property
    def contact(self) -> GroundContactInfo | None:
        """The phase's ground contact (bodies, when they touch the floor, supports, friction), or None when
        the phase has no ``ground_contact`` section."""

    def contact_bodies(self, k: int) -> Sequence[str]:
        """The bodies touching the floor at node k."""

    def contact_wrench(self, k: int, body: str) -> tuple[Vec3, Vec3]:
        """(force N, moment about the world origin N m) the floor exerts on ``body`` at node k (zero when the
        body is off the floor).  The wrenches of the bodies in contact add up to ``ground_wrench``."""

    @property
    def s(self) -> Sequence[float]:
        """Normalized times of the nodes, in [0, 1] (both ends included); a numpy array of floats."""

    @property
    def n_nodes(self) -> int:
        """Number of evaluation nodes."""

    poses_only: bool
    """True while the initial guess places its poses: the nodes are separate static poses, not one motion, and
    nothing lies between them (``between_times`` is empty)."""

    @property
    def duration(self) -> Scalar:
        """Phase duration T (s): a number, or a design variable for a free duration."""

    @property
    def ops(self) -> MathOps:
        """sin, cos, sqrt, exp, log of the backend."""

    @property
    def total_weight(self) -> Scalar:
        """(body + load mass) x g (N): a constant of the phase for making constraints dimensionless; in the
        NLP of a subject-parametric phase an expression of the subject's parameters (use it in expressions,
        not in bounds)."""

    def effort_limits(self, dof: str) -> tuple[Scalar, Scalar] | None:
        """The (lower, upper) effort limits of ``dof`` (N m or N) for use in expressions: numbers, or in the
        NLP of a subject-parametric phase the subject's parameters.  Bounds read the numbers of
        ``ctx.skeleton.joint(dof).effort_limits``."""

    def time(self, k: int) -> Scalar:
        """Time of node k from the phase start (s)."""

    def q(self, k: int, dof: str) -> Scalar:
        """Joint coordinate at node k (rad for revolute DOFs, m for prismatic ones)."""

    def qd(self, k: int, dof: str) -> Scalar:
        """Joint velocity at node k (rad/s or m/s)."""

    def qdd(self, k: int, dof: str) -> Scalar:
        """Joint acceleration at node k (rad/s^2 or m/s^2)."""

    def q_at(self, s: float, dof: str) -> Scalar:
        """Joint coordinate at normalized time s (need not be a node)."""

    def qd_at(self, s: float, dof: str) -> Scalar:
        """Joint velocity at normalized time s."""

    def qdd_at(self, s: float, dof: str) -> Scalar:
        """Joint acceleration at normalized time s."""

    def between_times(self, k: int) -> list[tuple[str, float]]:
        """(label suffix, s) between node k and k+1 for rows 'between the nodes': the midpoint, the knots; empty
        after the last node and where the nodes are separate static poses (``poses_only``: the initial guess)."""

    def tau_at(self, s: float, dof: str) -> Scalar:
        """Generalized force at normalized time s between two nodes (the result samples' contact wrenches)."""

    @property
    def convex_hull(self) -> bool:
        """True when every q(s) is a convex combination of its ``control_points`` (B-splines): bounds on
        the control points then hold for the whole curve, not only at the nodes."""

    def control_points(self, dof: str) -> Sequence[Scalar]:
        """The transcription's parameters of ``dof`` in order (B-spline control points, Hermite node
        values): design variables in the NLP, numbers on a solution.  Rows on them are linear."""

    def angle(self, k: int, name: str, order: int = 0) -> Scalar:
        """A derived angle of the skeleton (``skeleton.derived_angles``) or its order-th time derivative."""

    def tau(self, k: int, dof: str) -> Scalar:
        """Generalized force of ``dof`` at node k (N m or N; floating-base DOFs: the ground's residual)."""

    def point(self, k: int, name: str) -> PointState:
        """Position, velocity, acceleration of a named skeleton point (``skeleton.points``)."""

    def body_point(self, k: int, body: str, local: Vec3) -> PointState:
        """Position, velocity, acceleration of a point fixed at ``local`` (m, body frame) on any body."""

    def ground_wrench(self, k: int) -> tuple[Vec3, Vec3]:
        """(force N, moment about the world origin N m) the ground must apply to body + load (all feet)."""

    def zmp(self, k: int) -> tuple[Scalar, Scalar]:
        """(x, y) of the zero-moment point (centre of pressure of the whole reaction) on the floor z = 0."""

    def com(self, k: int) -> Vec3:
        """Whole-body centre of mass, without the load."""

    def load_point(self, k: int, local: Vec3) -> Vec3:
        """World position of a point given in the load frame (raises ValueError without a load)."""

    def load_state(self, k: int) -> PointState:
        """Kinematics of the load's centre of mass (raises ValueError without a load)."""


@dataclass(frozen=True)
class PhaseInfo:
    """What ``check()`` knows about the phase a term is used in, before anything is compiled.

    ``load`` is the same object ``ctx.load`` will be (None without a
    ``load:`` section); ``contact`` the bodies of the phase's
    ``ground_contact``; ``s`` the normalized node times (``ctx.s``).
    ``edges_in`` lists the phase ends whose state is imposed on this phase
    (``"lift.end"`` for an edge ``lift.end -> carry.start``), ``edges_out``
    the phase ends this phase's state is imposed on; both from the spec's
    ``graph.edges``.  Fields the spec leaves invalid are empty (0, "", ()).
    """

    name: str
    skeleton: Skeleton
    load: HeldLoad | None = None
    contact: tuple[str, ...] = ()
    transcription: str = ""  # "bspline" or "hermite7"
    n_nodes: int = 0
    s: tuple[float, ...] = ()
    edges_in: tuple[str, ...] = ()
    edges_out: tuple[str, ...] = ()
