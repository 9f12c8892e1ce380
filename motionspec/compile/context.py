"""``PhaseContext``: the narrow view of one phase that cost and constraint plugins receive.

The same plugin code runs on two backends:

* ``PyomoPhaseContext`` — quantities are Pyomo expressions; kinematic and
  dynamic intermediates become named ``Expression`` components (the probe's
  lesson: shared Python sub-expressions blow up the NL writer and the
  translation);
* ``NumericPhaseContext`` — quantities are numbers, all nodes evaluated at
  once with numpy (results, reports, constraint checks on a solution).

Plugins never see variables or the solver, only these quantities (SI, world
frame: x anterior, y left, z up).  Both contexts satisfy the public protocol
``motionspec.plugin.Context`` (defined in ``motionspec.registry.types``); the
members not in that protocol (``_dynamics``, ``series``, ...) are internal.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from functools import cached_property

import numpy as np

from motionspec.compile.contact import ContactModel
from motionspec.dynamics.algebra import Ops
from motionspec.dynamics.inverse import DynamicsResult, center_of_mass, inverse_dynamics, zero_moment_point
from motionspec.dynamics.kinematics import PointState, point_kinematics
from motionspec.dynamics.loads import reference_load_mass
from motionspec.registry.types import HeldLoad, Scalar, Vec3
from motionspec.skeleton.model import Skeleton


class PhaseContext(ABC):
    """What a plugin may read about one phase at its evaluation nodes (k = 0 .. n_nodes-1).

    Implements ``motionspec.registry.types.Context``.
    """

    def __init__(self, skeleton: Skeleton, load: HeldLoad | None, s_nodes: np.ndarray, transcription,
                 duration: Scalar, ops: Ops, contact: ContactModel | None = None):
        self.skeleton = skeleton  # numbers: what plugins compute bounds and checks with
        # what the dynamics and points are built from: the skeleton itself, or (``PyomoPhaseContext`` with
        # subject parameters) the same skeleton with the subject's numbers as parameters
        self.model_skeleton = skeleton
        self.contact = contact  # the phase's ground contact (bodies, windows, friction), or None
        self._wrenches: dict = {}  # node key -> {body: ContactWrench}
        self._at_dynamics: dict = {}  # normalized time (not a node) -> dynamics; ('loaded', s) -> with contact
        self.load = load  # numbers (its size, mass, grip) for plugins
        self.model_load = load  # what the dynamics are built with (the grip on ``model_skeleton``)
        self.s = np.asarray(s_nodes, dtype=float)
        self.transcription = transcription
        self.duration = duration
        self.ops = ops
        self._dofs = skeleton.dof_index
        self._points: dict[tuple, PointState] = {}
        # True: the nodes are separate static poses (the initial guess's placement), not samples of one
        # motion, so there is nothing "between the nodes" (``between_times``)
        self.poses_only = False

    # ---------------------------------------------------------------- sizes
    @property
    def n_nodes(self) -> int:
        return len(self.s)

    @property
    def loads(self) -> list:
        return [self.model_load] if self.model_load is not None else []

    @cached_property
    def total_weight(self) -> Scalar:
        """(body + load) weight in N: a constant of the phase for making constraints dimensionless (an
        expression of the subject parameters in a Pyomo context that has them)."""
        return (self.skeleton.total_mass + reference_load_mass(self.load)) * self.skeleton.gravity

    def effort_limits(self, dof: str) -> tuple[Scalar, Scalar] | None:
        """The (lower, upper) effort limits of ``dof`` (N m or N) as the model holds them: numbers, or the
        subject parameters in a Pyomo context that has them.  For expressions; bounds read
        ``ctx.skeleton.joint(dof).effort_limits`` (numbers)."""
        return self.model_skeleton.joint(dof).effort_limits

    def time(self, k: int) -> Scalar:
        """Time of node k from the phase start (s)."""
        return self.s[k] * self.duration

    # --------------------------------------------------------- coordinates
    def q(self, k: int, dof: str) -> Scalar:
        return self._coordinate(0, k, self._dofs[dof])

    def qd(self, k: int, dof: str) -> Scalar:
        return self._coordinate(1, k, self._dofs[dof])

    def qdd(self, k: int, dof: str) -> Scalar:
        return self._coordinate(2, k, self._dofs[dof])

    def angle(self, k: int, name: str, order: int = 0) -> Scalar:
        """A derived angle of the skeleton (e.g. an included joint angle) or its time derivative at node k."""
        angle = self.skeleton.derived_angles[name]
        read = (self.q, self.qd, self.qdd)[order]
        value = angle.value(lambda dof: read(k, dof))
        return value if order == 0 else value - angle.offset

    def q_at(self, s: float, dof: str) -> Scalar:
        """q at normalized time s (need not be a node)."""
        return self._at(0, s, self._dofs[dof])

    def qd_at(self, s: float, dof: str) -> Scalar:
        return self._at(1, s, self._dofs[dof])

    def qdd_at(self, s: float, dof: str) -> Scalar:
        return self._at(2, s, self._dofs[dof])

    @property
    def convex_hull(self) -> bool:
        """Whether q(s) lies in the convex hull of ``control_points(dof)`` (the transcription's property)."""
        return bool(getattr(self.transcription, "convex_hull", False))

    def control_points(self, dof: str) -> list[Scalar]:
        """The transcription's parameters of ``dof`` (design variables, or numbers on a numeric context)."""
        return self._parameters(self._dofs[dof])

    # ------------------------------------------------------------- dynamics
    def tau(self, k: int, dof: str) -> Scalar:
        """Generalized force of ``dof`` at node k (floating-base DOFs: the ground's residual)."""
        return self._pick(self._dynamics(k).tau[self._dofs[dof]], k)

    def point(self, k: int, name: str) -> PointState:
        """World position, velocity and acceleration of a named skeleton point."""
        key = (self._node_key(k), name)
        if key not in self._points:
            point = self.model_skeleton.points[name]
            self._points[key] = point_kinematics(self._dynamics(k).kinematics, point.body, point.position)
        state = self._points[key]
        return PointState(self._pick_vec(state.p, k), self._pick_vec(state.v, k), self._pick_vec(state.a, k))

    def body_point(self, k: int, body: str, local: Vec3) -> PointState:
        """World position, velocity and acceleration of a point fixed at ``local`` (body frame) on ``body``."""
        state = point_kinematics(self._dynamics(k).kinematics, body, local)
        return PointState(self._pick_vec(state.p, k), self._pick_vec(state.v, k), self._pick_vec(state.a, k))

    def ground_wrench(self, k: int) -> tuple[Vec3, Vec3]:
        """(force, moment about the world origin) the ground must apply to the body + load."""
        dyn = self._dynamics(k)
        return self._pick_vec(dyn.ground_force, k), self._pick_vec(dyn.ground_moment, k)

    def zmp(self, k: int) -> tuple[Scalar, Scalar]:
        """(x, y) of the zero-moment point on the floor z = 0."""
        force, moment = self.ground_wrench(k)
        return zero_moment_point(force, moment)

    def com(self, k: int) -> Vec3:
        """Whole-body centre of mass (without the load)."""
        com, _ = center_of_mass(self._dynamics(k).kinematics)
        return self._pick_vec(com, k)

    def load_point(self, k: int, local: Vec3) -> Vec3:
        """World position of a point fixed in the load frame (e.g. a box corner (d/2, 0, -h/2))."""
        if self.load is None:
            raise ValueError("this phase has no load (add a 'load:' section to the spec)")
        return self._pick_vec(self.model_load.point(self._dynamics(k).kinematics, local), k)

    def load_state(self, k: int) -> PointState:
        """Kinematics of the load's centre of mass."""
        if self.load is None:
            raise ValueError("this phase has no load (add a 'load:' section to the spec)")
        state = self.model_load.state(self._dynamics(k).kinematics)
        return PointState(self._pick_vec(state.p, k), self._pick_vec(state.v, k), self._pick_vec(state.a, k))

    def contact_bodies(self, k: int) -> tuple[str, ...]:
        """The bodies touching the floor at node k (the phase's ``ground_contact`` windows)."""
        if self.contact is None:
            return ()
        return tuple(self.contact.bodies[b] for b in self.contact.active(float(self.s[k])))

    def contact_wrench(self, k: int, body: str) -> tuple[Vec3, Vec3]:
        """(force N, moment about the world origin N m) the floor exerts on ``body`` at node k; zero off the floor."""
        self._dynamics(k)
        wrench = self._wrenches.get(self._node_key(k), {}).get(body)
        if wrench is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return self._pick_vec(wrench.force, k), self._pick_vec(wrench.moment, k)

    def ground_wrench_at(self, s: float) -> tuple[Vec3, Vec3]:
        """(force, moment about the origin) the ground must apply at normalized time s (need not be a node)."""
        dyn = self._dynamics_at(s)
        return dyn.ground_force, dyn.ground_moment

    def point_at(self, s: float, name: str) -> Vec3:
        """World position of a named skeleton point at normalized time s (need not be a node)."""
        point = self.model_skeleton.points[name]
        return point_kinematics(self._dynamics_at(s).kinematics, point.body, point.position).p

    def point_state_at(self, s: float, name: str) -> PointState:
        """World position, velocity and acceleration of a named skeleton point at normalized time s."""
        point = self.model_skeleton.points[name]
        return point_kinematics(self._dynamics_at(s).kinematics, point.body, point.position)

    def between_times(self, k: int) -> list[tuple[str, float]]:
        """(label suffix, s) of the instants between node k and k+1 that rows 'between the nodes' use: the
        midpoint ('<k>+') and every interior knot of the transcription strictly inside ('<k>^<j>'): q-ddot of a
        cubic B-spline is piecewise linear, so torques and ground reactions peak at its knots.  None when the
        context's nodes are separate poses (``poses_only``: the initial guess places each pose by its own rows)."""
        if k + 1 >= self.n_nodes or self.poses_only:
            return []
        s0, s1 = float(self.s[k]), float(self.s[k + 1])
        out = [(f"{k}+", 0.5 * (s0 + s1))]
        knots = np.unique(np.asarray(getattr(self.transcription, "knots", ()), dtype=float))
        out += [(f"{k}^{j}", float(t)) for j, t in enumerate(knots) if s0 + 1e-9 < t < s1 - 1e-9]
        return sorted(out, key=lambda item: item[1])

    def tau_at(self, s: float, dof: str) -> Scalar:
        """Generalized force of ``dof`` at normalized time s between two nodes, with the contact wrenches
        there defined as the result files define them (``contact.between_wrenches``)."""
        return self._loaded_at(s).tau[self._dofs[dof]]

    def _loaded_at(self, s: float) -> DynamicsResult:
        """``_dynamics_at(s)`` with the contact wrenches between the nodes applied, memoized."""
        key = ("loaded", float(s))
        if key not in self._at_dynamics:
            from motionspec.compile.contact import between_wrenches
            from motionspec.dynamics.contact import apply_contact_wrenches

            result = self._dynamics_at(s)
            wrenches = between_wrenches(self, float(s))
            self._at_dynamics[key] = apply_contact_wrenches(self.skeleton, result, wrenches) if wrenches else result
        return self._at_dynamics[key]

    def _dynamics_at(self, s: float) -> DynamicsResult:
        """Inverse dynamics (no contact applied) from q, q-dot, q-ddot at normalized time s, memoized."""
        key = float(s)
        if key not in self._at_dynamics:
            names = self.skeleton.dof_names
            q, qd, qdd = ([read(key, d) for d in names] for read in (self.q_at, self.qd_at, self.qdd_at))
            self._at_dynamics[key] = inverse_dynamics(self.model_skeleton, q, qd, qdd, self.loads, self._ops_at(key))
        return self._at_dynamics[key]

    def _ops_at(self, s: float) -> Ops:
        """The backend functions for quantities at a time that is not a node."""
        return self.ops

    def _apply(self, result: DynamicsResult, key, wrenches) -> DynamicsResult:
        """Record the contact wrenches of node ``key`` and let the joints carry them."""
        from motionspec.dynamics.contact import apply_contact_wrenches

        self._wrenches[key] = {w.body: w for w in wrenches}
        return apply_contact_wrenches(self.skeleton, result, wrenches) if wrenches else result

    # ------------------------------------------------------------ backend
    @abstractmethod
    def _coordinate(self, order: int, k: int, i: int):
        """d^order q_i / dt^order at node k."""

    @abstractmethod
    def _at(self, order: int, s: float, i: int):
        """d^order q_i / dt^order at normalized time s."""

    @abstractmethod
    def _dynamics(self, k: int) -> DynamicsResult:
        """Inverse dynamics (with kinematics) at node k."""

    @abstractmethod
    def _parameters(self, i: int) -> list:
        """The transcription parameters of DOF i, in order."""

    def _node_key(self, k: int):
        return k

    def _pick(self, value, k: int):
        return value

    def _pick_vec(self, v: Sequence, k: int) -> Vec3:
        return tuple(self._pick(x, k) for x in v)  # type: ignore[return-value]


class NumericPhaseContext(PhaseContext):
    """Numbers from the parameters P (n_dof x n_params) and duration T.

    ``vectorized`` evaluates all nodes at once with numpy arrays (fast for many
    nodes); otherwise each node is evaluated on demand with Python floats
    (fast for one or two nodes, as when placing an initial guess).
    """

    def __init__(self, skeleton, load, s_nodes, transcription, params: np.ndarray, duration: float,
                 contact: ContactModel | None = None, vectorized: bool = True,
                 contact_table: np.ndarray | None = None, project_contact: bool = False,
                 contact_values: np.ndarray | None = None):
        from motionspec.dynamics.algebra import numpy_ops, ops_for

        super().__init__(skeleton, load, s_nodes, transcription, float(duration), numpy_ops(), contact)
        self.vectorized = vectorized
        self.contact_table = contact_table  # (n, n_bodies, 6) wrenches at samples (with project_contact)
        self.project_contact = project_contact  # move the given wrenches onto the contact conditions (samples)
        self.contact_values = contact_values  # the design vector's contact forces (at the nodes); else a static split
        self._per_node: dict[int, DynamicsResult] = {}
        self._basis_rows: dict[tuple[int, float], np.ndarray] = {}  # (order, s) -> basis row at s
        self._whole: dict = {}  # vectorized: point states over all nodes (arrays), computed once each
        if not vectorized:
            self.ops = ops_for(0.0)
        self.params = np.asarray(params, dtype=float)
        T = self.duration
        scale = (1.0, 1.0 / T, 1.0 / T**2)
        self.coords = [self.params @ transcription.basis(self.s, d).T * scale[d] for d in range(3)]

    def _coordinate(self, order, k, i):
        return float(self.coords[order][i, k])

    def _at(self, order, s, i):
        key = (order, float(s))
        row = self._basis_rows.get(key)
        if row is None:  # one basis evaluation per time and order, not per DOF (rows between the nodes)
            row = self._basis_rows[key] = self.transcription.basis(np.array([s]), order)[0]
        return float(row @ self.params[i]) / self.duration**order

    def body_point(self, k: int, body: str, local: Vec3) -> PointState:
        """As ``PhaseContext.body_point``; vectorized, the kinematics of all nodes are computed once per point."""
        if not self.vectorized:
            return super().body_point(k, body, local)
        key = ("body_point", body, tuple(float(v) for v in local))
        state = self._whole.get(key)
        if state is None:
            state = self._whole[key] = point_kinematics(self._all.kinematics, body, local)
        return PointState(self._pick_vec(state.p, k), self._pick_vec(state.v, k), self._pick_vec(state.a, k))

    def load_state(self, k: int) -> PointState:
        """As ``PhaseContext.load_state``; vectorized, computed once for all nodes."""
        if not self.vectorized or self.load is None:
            return super().load_state(k)
        state = self._whole.get("load_state")
        if state is None:
            state = self._whole["load_state"] = self.load.state(self._all.kinematics)
        return PointState(self._pick_vec(state.p, k), self._pick_vec(state.v, k), self._pick_vec(state.a, k))

    def _parameters(self, i):
        return [float(v) for v in self.params[i]]

    @cached_property
    def _all(self) -> DynamicsResult:
        q, qd, qdd = (list(c) for c in self.coords)
        result = inverse_dynamics(self.skeleton, q, qd, qdd, self.loads, self.ops)
        return self._apply(result, "all", self._numeric_wrenches(result, self.s, self.contact_table, slice(None)))

    def _dynamics(self, k):
        if self.vectorized:
            return self._all
        if k not in self._per_node:
            q, qd, qdd = ([float(v) for v in c[:, k]] for c in self.coords)
            result = inverse_dynamics(self.skeleton, q, qd, qdd, self.loads, self.ops)
            table = None if self.contact_table is None else self.contact_table[k:k + 1]
            wrenches = self._numeric_wrenches(result, self.s[k:k + 1], table, slice(k, k + 1))
            wrenches = [type(w)(w.body, tuple(float(v[0]) for v in w.force), tuple(float(v[0]) for v in w.moment))
                        for w in wrenches]
            self._per_node[k] = self._apply(result, k, wrenches)
        return self._per_node[k]

    def _ops_at(self, s: float) -> Ops:
        from motionspec.dynamics.algebra import ops_for

        return ops_for(0.0)  # q_at and friends give floats

    def _numeric_wrenches(self, result: DynamicsResult, s: np.ndarray, table: np.ndarray | None, nodes: slice
                          ) -> list:
        """Per-body contact wrench arrays over ``s``: from the force variables (``contact_values``, at the
        nodes ``nodes``), else the given sample wrenches moved onto the contact conditions, else a static split."""
        from motionspec.compile.contact import (
            node_offsets, project_table, static_table, support_positions, table_wrenches, value_table, wrenches_of,
        )

        if self.contact is None:
            return []
        supports = support_positions(self.contact, self.skeleton, result.kinematics, len(s))
        if self.contact_values is not None:
            offsets = node_offsets(self.contact, self.s)
            first, last = range(len(self.s))[nodes][0], range(len(self.s))[nodes][-1]
            values = self.contact_values[offsets[first]:offsets[last + 1]]
            return wrenches_of(self.contact, value_table(self.contact, s, values, supports))
        if table is None:
            table = static_table(self.contact, s, supports, result.ground_force, result.ground_moment)
        elif self.project_contact:
            table = project_table(self.contact, s, table, supports, result.ground_force, result.ground_moment)
        return table_wrenches(self.contact, s, table, result.ground_force, result.ground_moment)

    def static_contact_values(self) -> np.ndarray:
        """The contact forces (layout order) of a static split of the ground wrench this motion needs."""
        from motionspec.compile.contact import static_values, support_positions

        q, qd, qdd = (list(c) for c in self.coords)
        result = inverse_dynamics(self.skeleton, q, qd, qdd, self.loads, self.ops)
        supports = support_positions(self.contact, self.skeleton, result.kinematics, len(self.s))
        return static_values(self.contact, self.s, supports, result.ground_force, result.ground_moment)

    def wrench_table(self) -> np.ndarray:
        """(n_nodes, n_bodies, 6) every contact body's wrench (N, N m about the origin) at every node, all at once."""
        from motionspec.compile.contact import wrench_table

        return wrench_table(self.contact, self.contact_wrenches(), self.n_nodes)

    def contact_wrenches(self) -> dict:
        """{body: ContactWrench} with arrays over all nodes (vectorized context; empty without contact)."""
        self._all
        return self._wrenches["all"]

    def _node_key(self, k):
        return "all" if self.vectorized else k

    def _pick(self, value, k):
        if isinstance(value, np.ndarray):
            return float(value[k]) if value.ndim else float(value)
        return float(value)

    # whole-trajectory arrays for result files
    def series(self, name: str) -> np.ndarray:
        """An (n_nodes,) array of a named quantity: 'q.<dof>', 'tau.<dof>', ... (see results)."""
        kind, _, key = name.partition(".")
        n = self.n_nodes
        if kind in ("q", "qd", "qdd"):
            return self.coords[("q", "qd", "qdd").index(kind)][self._dofs[key]]
        if kind == "tau":
            return np.broadcast_to(np.asarray(self._all.tau[self._dofs[key]], dtype=float), (n,)).copy()
        raise KeyError(name)
