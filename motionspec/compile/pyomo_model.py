"""Compile a ``PhaseProblem`` into a Pyomo ``ConcreteModel``.

Components (inspect with ``motionspec compile SPEC --phase NAME --pprint``):

* ``P[dof, j]`` — control points (design variables); ``T`` — duration if free;
* ``subject[i]`` — with ``problem.subject_parameters``, the subject's numbers (``skeleton.parameters``
  layout) as *fixed* variables: the dynamics, points, contact scale and load grip are built from them,
  so the oracle takes them as inputs (``nlp.build``) and one oracle serves every subject;
* ``q[k, dof]``, ``qs[k, dof]``, ``qss[k, dof]`` — q and its first and second
  s-derivatives at node k: *linear* named Expressions of P (the oracle's leaves);
* ``qd[k, dof] = qs / T``, ``qdd[k, dof] = qss / T^2``;
* ``kin[k, label]`` — named Expressions of every body's kinematics and joint
  forces at node k, produced by the generic dynamics code through
  ``ops.keep``;  ``tau[k, dof]`` the generalized forces;
* ``integrand[term, k]``, ``cost[term]`` — cost terms (framework-applied
  quadrature: cost = T sum_k w_k integrand_k);  ``objective`` their weighted sum;
* ``con_<term>[i]`` — the rows of each constraint term, labelled in ``rows``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyomo.core as pyo

from motionspec.compile.context import PhaseContext
from motionspec.compile.gc_pause import without_gc
from motionspec.compile.problem import PhaseProblem, term_call
from motionspec.dynamics.algebra import Ops, is_number
from motionspec.dynamics.inverse import DynamicsResult, inverse_dynamics


@dataclass
class RowInfo:
    term: str
    label: str
    lower: float | None
    upper: float | None


@dataclass
class CompiledPhase:
    problem: PhaseProblem
    model: Any  # the ConcreteModel, or the Block of a multi-phase model
    variables: list  # VarData in design-vector order
    rows: list[RowInfo]
    constraints: list  # ConstraintData in row order
    cost_terms: list[tuple[str, float, Any]]  # (key, weight, cost Expression)
    leaves: list = field(default_factory=list)  # linear leaf ExpressionData: q, qs, qss at nodes and samples
    context: Any = None  # the PyomoPhaseContext the terms were built with (edge rows read it too)
    parameters: list = field(default_factory=list)  # fixed VarData of the subject, in layout order
    parameter_names: list = field(default_factory=list)  # their names (``skeleton.parameters``)

    @property
    def objective_expr(self):
        return self.model.objective_expr

    def leaf_sites(self, prefix: tuple = ()) -> dict:
        """Leaf Expressions by site: node k (or ('s', s) for samples at other times), in a fixed layout."""
        m, problem = self.model, self.problem
        sites: dict = {}
        for k in range(len(problem.s_nodes)):
            sites[(*prefix, k)] = [c[k, i] for c in (m.q, m.qs, m.qss) for i in range(problem.n_dof)]
        for key in problem.contact_layout:
            sites[(*prefix, key[0])].append(m.w[key])
        for (_order, s, _i), data in m.sample.items():
            sites.setdefault((*prefix, "s", float(s)), []).append(data)
        return sites


class PyomoOps(Ops):
    """Backend functions for Pyomo, keeping intermediates as named ``kin[k, label]`` Expressions."""

    def __init__(self, model: pyo.ConcreteModel, node: int):
        super().__init__(pyo.sin, pyo.cos, pyo.sqrt, name="pyomo", exp=pyo.exp, log=pyo.log)
        self.model = model
        self.node = node

    def keep(self, label: str, value):
        if is_number(value):
            return value
        key = (self.node, label)
        self.model.kin[key] = value
        return self.model.kin[key]


class PyomoPhaseContext(PhaseContext):
    """Plugins' view of the Pyomo model: expressions at the nodes (see ``PhaseContext``)."""

    def __init__(self, problem: PhaseProblem, model: pyo.ConcreteModel, leaves: list, subject: dict | None = None):
        load = problem.load_with(model.load_mass) if problem.free_load_mass else problem.load
        super().__init__(problem.skeleton, load, problem.s_nodes, problem.transcription, model.T_expr,
                         Ops(pyo.sin, pyo.cos, pyo.sqrt, name="pyomo", exp=pyo.exp, log=pyo.log), problem.contact)
        if subject:
            self._use_subject_parameters(subject)
        self.model = model
        self._leaves = leaves
        self._dyn: dict[int, DynamicsResult] = {}
        self._node_of_s = {float(s): k for k, s in enumerate(problem.s_nodes)}

    def _use_subject_parameters(self, subject: dict) -> None:
        """Build from the subject parameters ``subject`` (name -> fixed VarData): the dynamics and points
        (``model_skeleton``), the held load's grip, the weight the contact forces and ``total_weight`` scale by."""
        from dataclasses import replace

        from motionspec.dynamics.loads import LevelLoad, TwoHandLoad, reference_load_mass
        from motionspec.skeleton.parameters import parametric_skeleton

        numeric = self.skeleton
        self.model_skeleton = parametric_skeleton(numeric, subject)
        body_mass = sum(b.mass for b in self.model_skeleton.bodies.values() if not is_number(b.mass))
        weight = (body_mass + reference_load_mass(self.load)) * numeric.gravity
        self.__dict__["total_weight"] = weight  # the cached property, as an expression
        if self.contact is not None:
            self.contact = replace(self.contact, weight=weight)
        load = self.load
        if isinstance(load, LevelLoad):
            self.model_load = replace(load, grip=self._grip(load.body, load.grip))
        elif isinstance(load, TwoHandLoad):
            self.model_load = replace(load, grips=tuple(self._grip(b, g) for b, g in zip(load.bodies, load.grips)))

    def _grip(self, body: str, position) -> tuple:
        """The parametric position of the skeleton point on ``body`` at ``position`` (the load's grip point)."""
        for name, point in self.skeleton.points.items():
            if point.body == body and tuple(map(float, point.position)) == tuple(map(float, position)):
                return self.model_skeleton.points[name].position
        raise ValueError(f"the load's grip {tuple(position)} on {body!r} is not a point of the skeleton")

    def _coordinate(self, order, k, i):
        m = self.model
        return (m.q, m.qd, m.qdd)[order][k, i]

    def _at(self, order, s, i):
        k = self._node_of_s.get(float(s))
        if k is not None:
            return self._coordinate(order, k, i)
        m = self.model
        key = (order, float(s), i)
        if key not in m.sample:
            row = self.transcription.basis(np.array([s]), order)[0]
            m.sample[key] = sum(float(c) * m.P[i, j] for j, c in enumerate(row) if c != 0.0)
            self._leaves.append(m.sample[key])
        value = m.sample[key]
        return value if order == 0 else value / m.T_expr**order

    def _parameters(self, i):
        return [self.model.P[i, j] for j in range(self.transcription.n_params)]

    def _dynamics(self, k):
        if k not in self._dyn:
            m, n = self.model, self.skeleton.n_dof
            q = [m.q[k, i] for i in range(n)]
            qd = [m.qd[k, i] for i in range(n)]
            qdd = [m.qdd[k, i] for i in range(n)]
            ops = PyomoOps(m, k)
            result = inverse_dynamics(self.model_skeleton, q, qd, qdd, self.loads, ops)
            result = self._apply(result, k, self._node_wrenches(result, k, ops))
            for i, tau in enumerate(result.tau):
                m.tau[k, i] = tau
            tau = [m.tau[k, i] for i in range(n)]
            self._dyn[k] = DynamicsResult(tau, result.kinematics, result.ground_force, result.ground_moment)
        return self._dyn[k]


    def _ops_at(self, s: float) -> "PyomoOps":
        return PyomoOps(self.model, ("s", float(s)))  # intermediates named kin[('s', s), label]

    def _node_wrenches(self, result: DynamicsResult, k: int, ops: "PyomoOps") -> list:
        """Contact wrenches at node k from the force variables of every body in contact (compile.contact)."""
        from motionspec.compile.contact import node_wrenches
        from motionspec.dynamics.contact import ContactWrench
        from motionspec.dynamics.kinematics import point_kinematics

        model = self.contact
        if model is None:
            return []
        active = model.active(float(self.s[k]))
        lambdas = [[self.model.w[k, b, j] for j in range(model.n_forces(b))] for b in active]
        points = self.model_skeleton.points
        corners = [[point_kinematics(result.kinematics, points[name].body, points[name].position).p
                    for name in model.supports[b]]
                   for b in active]
        wrenches = node_wrenches(model, active, lambdas, corners)
        return [ContactWrench(w.body, ops.keep_vec(f"{w.body}.grf", w.force), ops.keep_vec(f"{w.body}.grm", w.moment))
                for w in wrenches]


@without_gc  # a million objects, none garbage: the collector's traversals were half the build (compile.gc_pause)
def compile_phase(problem: PhaseProblem, block=None) -> CompiledPhase:
    """The Pyomo model of one phase (see module docstring), or its components in ``block``."""
    m = pyo.ConcreteModel(name=problem.name) if block is None else block
    variables = _design_variables(m, problem)
    leaves = _coordinates(m, problem)
    m.kin = pyo.Expression(pyo.Any)
    m.tau = pyo.Expression(pyo.Any)
    m.sample = pyo.Expression(pyo.Any)
    names, subject = _subject_parameters(m, problem)
    ctx = PyomoPhaseContext(problem, m, leaves, dict(zip(names, subject)))
    cost_terms = _costs(m, problem, ctx)
    rows, constraints = _constraints(m, problem, ctx)
    active = [(w, c) for _, w, c in cost_terms if w != 0.0]
    m.objective_expr = pyo.Expression(expr=sum(w * c for w, c in active) if active else 0.0)
    if block is None:
        m.objective = pyo.Objective(expr=m.objective_expr, sense=pyo.minimize)
    return CompiledPhase(problem, m, variables, rows, constraints, cost_terms, leaves, ctx, subject, names)


def _subject_parameters(m: pyo.ConcreteModel, problem: PhaseProblem) -> tuple[list[str], list]:
    """(names, fixed VarData) of the subject's numbers when the problem asks for them, else ([], [])."""
    if not problem.subject_parameters:
        return [], []
    from motionspec.skeleton.parameters import parameter_layout

    layout = parameter_layout(problem.skeleton)
    m.subject = pyo.Var(range(len(layout)), initialize=lambda _m, i: layout[i][1])
    m.subject.fix()
    return [name for name, _ in layout], [m.subject[i] for i in range(len(layout))]


def _design_variables(m: pyo.ConcreteModel, problem: PhaseProblem) -> list:
    n, p = problem.n_dof, problem.n_params
    P0 = problem.x0[: n * p].reshape(n, p)
    lo, hi = problem.x_lower, problem.x_upper

    def bounds(_m, i, j):
        k = i * p + j
        return (None if not np.isfinite(lo[k]) else float(lo[k]), None if not np.isfinite(hi[k]) else float(hi[k]))

    m.P = pyo.Var(range(n), range(p), initialize=lambda _m, i, j: float(P0[i, j]), bounds=bounds)
    variables = [m.P[i, j] for i in range(n) for j in range(p)]
    layout = problem.contact_layout
    W0 = problem.x0[n * p: n * p + len(layout)]
    start = n * p

    def force_bounds(_m, i):
        return (float(lo[start + i]), None if not np.isfinite(hi[start + i]) else float(hi[start + i]))

    # contact forces: non-negative weights (units of W) of the friction-pyramid edges at the support points
    m.W = pyo.Var(range(len(layout)), initialize=lambda _m, i: float(W0[i]), bounds=force_bounds)
    variables += [m.W[i] for i in range(len(layout))]
    # one leaf per force variable at its node, so the oracle groups it with that node (nlp.build)
    position = {key: i for i, key in enumerate(layout)}
    m.w = pyo.Expression(list(layout), rule=lambda _m, k, b, j: m.W[position[k, b, j]])
    if problem.free_duration:
        lo, hi = problem.duration_bounds  # type: ignore[misc]
        m.T = pyo.Var(bounds=(lo, hi), initialize=float(problem.x0[problem.duration_index]))
        variables.append(m.T)
        m.T_expr = pyo.Expression(expr=m.T)
    else:
        m.T_expr = pyo.Expression(expr=float(problem.duration))
    if problem.free_load_mass:  # the load mass (kg) as a design variable: enters the dynamics of every node
        lo_m, hi_m = problem.load_mass_bounds  # type: ignore[misc]
        m.load_mass = pyo.Var(bounds=(lo_m, hi_m), initialize=float(problem.x0[problem.load_mass_index]))
        variables.append(m.load_mass)
    return variables


def _coordinates(m: pyo.ConcreteModel, problem: PhaseProblem) -> list:
    """q, q', q'' at the nodes as linear Expressions of P; q-dot and q-ddot scaled by T."""
    n, p, N = problem.n_dof, problem.n_params, len(problem.s_nodes)
    bases = [problem.transcription.basis(problem.s_nodes, d) for d in range(3)]

    def linear(basis):
        return lambda _m, k, i: sum(float(basis[k, j]) * m.P[i, j] for j in range(p) if basis[k, j] != 0.0)

    m.q = pyo.Expression(range(N), range(n), rule=linear(bases[0]))
    m.qs = pyo.Expression(range(N), range(n), rule=linear(bases[1]))
    m.qss = pyo.Expression(range(N), range(n), rule=linear(bases[2]))
    T = m.T_expr
    m.qd = pyo.Expression(range(N), range(n), rule=lambda _m, k, i: m.qs[k, i] / T)
    m.qdd = pyo.Expression(range(N), range(n), rule=lambda _m, k, i: m.qss[k, i] / T**2)
    return [c[k, i] for c in (m.q, m.qs, m.qss) for k in range(N) for i in range(n)]


def _component_name(prefix: str, key: str) -> str:
    return f"{prefix}_{re.sub(r'[^0-9A-Za-z_]', '_', key)}"


def _costs(m: pyo.ConcreteModel, problem: PhaseProblem, ctx: PyomoPhaseContext):
    m.integrand = pyo.Expression(pyo.Any)
    m.cost = pyo.Expression(pyo.Any)
    out = []
    for term in problem.costs:
        if term.plugin.mode == "integral":
            with term_call(term, problem.name, "integrand"):  # also a value Pyomo cannot take as an expression
                for k, w in enumerate(problem.quadrature):
                    m.integrand[term.key, k] = term.plugin.integrand(ctx, k)
            # Framework-applied quadrature: T * sum_k w_k f_k, one product per node (keeps nodes separable).
            m.cost[term.key] = sum(float(w) * m.T_expr * m.integrand[term.key, k]
                                   for k, w in enumerate(problem.quadrature) if w != 0.0)
        else:
            with term_call(term, problem.name, "value"):
                m.cost[term.key] = term.plugin.value(ctx)
        out.append((term.key, float(term.factor), m.cost[term.key]))
    return out


def _constraints(m: pyo.ConcreteModel, problem: PhaseProblem, ctx: PyomoPhaseContext):
    rows: list[RowInfo] = []
    datas: list = []
    for term in problem.constraints:
        bodies = []
        with term_call(term, problem.name, "rows"):
            for row in term.plugin.rows(ctx):
                if row.lower is None and row.upper is None:
                    continue
                bodies.append(row)
                rows.append(RowInfo(term.key, row.label, row.lower, row.upper))
            name = _component_name("con", term.key)
            component = pyo.Constraint(range(len(bodies)), rule=lambda _m, i, b=bodies: (b[i].lower, b[i].expr,
                                                                                          b[i].upper))
            m.add_component(name, component)  # builds the rows: a row Pyomo cannot take fails here
        datas += [component[i] for i in range(len(bodies))]
    return rows, datas
