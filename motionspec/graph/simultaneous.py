"""The simultaneous strategy: every phase in one NLP, the edges as constraints.

Each phase is compiled into its own Block of one Pyomo model; each edge adds
rows equating the two ends' q (up to the shifted DOFs), q-dot and q-ddot —
acceleration continuity, which the subtask method cannot impose and whose
absence causes the torque jumps at transitions the paper reports.  A
repeated gait step appears once (the graph's periodicity of that phase makes
it repeat).  The equations come from ``graph.conditions``, as in the
sequential strategy.
Initial guess: each phase's own, with the boundary states of the phases it is
joined to (at their initial guesses) as hints.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pyomo.core as pyo

from motionspec.compile.problem import PhaseProblem, build_problem
from motionspec.compile.pyomo_model import CompiledPhase, RowInfo, compile_phase
from motionspec.compile.rows import evaluate_costs, evaluate_rows
from motionspec.errors import Interrupted
from motionspec.graph.model import PhaseGraph
from motionspec.nlp.oracle import single_threaded_blas
from motionspec.nlp.solvers import NLP, SOLVERS, solver_capabilities
from motionspec.nlp.verify import judge_written_solution


@dataclass
class CompiledTask:
    model: pyo.ConcreteModel
    phases: list[CompiledPhase]
    rows: list[RowInfo]
    constraints: list
    offsets: list[int]  # start of each phase's variables in x
    variables: list = field(default_factory=list)

    @property
    def objective_expr(self):
        return self.model.objective_expr

    @property
    def parameters(self) -> list:
        """Subject parameters of the one NLP: every phase's (none: the phases are compiled with the subject as
        constants; the one NLP's cache key holds the whole spec, ``task_key``)."""
        return [v for c in self.phases for v in c.parameters]

    @property
    def parameter_names(self) -> list:
        return [f"{c.problem.name}.{name}" for c in self.phases for name in c.parameter_names]

    @property
    def cost_terms(self) -> list:
        """Every phase's cost terms, keyed ``phase.term`` (the oracle's weight inputs)."""
        return [(f"{c.problem.name}.{key}", factor, expr) for c in self.phases for key, factor, expr in c.cost_terms]

    def leaf_sites(self) -> dict:
        sites = {}
        for i, phase in enumerate(self.phases):
            sites.update(phase.leaf_sites(prefix=(i,)))
        return sites


def _hint_terms(task, graph: PhaseGraph, guesses: dict[str, PhaseProblem], skeleton):
    """Boundary hints (not constraints) for phases fed by edges, from their sources' initial guesses."""
    from motionspec.graph.sequential import boundary_term

    class _Guess:  # the shape boundary_term reads: .problem and .result.x
        def __init__(self, problem):
            self.problem = problem
            self.result = type("R", (), {"x": problem.x0})()

    hints: dict[str, list] = {}
    for edge in graph.edges:
        hints.setdefault(edge.target, []).append(boundary_term(edge, _Guess(guesses[edge.source]), skeleton))
    return hints


def own_conditions(task, graph: PhaseGraph) -> dict[str, list]:
    """Every phase's conditions from the graph that stay inside it (e.g. a repeated step's periodicity)."""
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)
    return {name: graph.conditions(name, skeleton) for name in graph.order}


def build_problems(task, graph: PhaseGraph, own: dict[str, list], x0: np.ndarray | None = None
                   ) -> dict[str, PhaseProblem]:
    """Every phase's problem; its initial guess is its part of ``x0`` when given (a cached one), else its own,
    with the boundary states of the phases it is joined to as hints."""
    from motionspec.skeleton.build import build_skeleton

    if x0 is not None:
        used = [0]

        def part(size: int) -> np.ndarray:  # the next ``size`` entries of x0
            used[0] += size
            return x0[used[0] - size:used[0]]

        problems = {name: build_problem(task, name, initial_guess=part, extra_constraints=own[name])
                    for name in graph.order}
        if used[0] != len(x0):
            raise ValueError(f"a cached initial guess of {len(x0)} values for {used[0]} design variables")
        return problems
    problems = {name: build_problem(task, name, extra_constraints=own[name])
                for name in graph.order if not graph.edges_into(name)}
    hints = _hint_terms(task, graph, {**problems}, build_skeleton(task.skeleton)) if problems else {}
    for name in graph.order:
        if name not in problems:
            seeded = build_problem(task, name, extra_constraints=own[name] + hints.get(name, []))
            problems[name] = build_problem(task, name, initial_guess=seeded.x0, extra_constraints=own[name])
    return problems


def compile_task(task, graph: PhaseGraph, problems: dict[str, PhaseProblem] | None = None
                 ) -> tuple[CompiledTask, dict[str, PhaseProblem]]:
    """The one Pyomo model of every phase and edge (the phases' problems built here unless given)."""
    from motionspec.skeleton.build import build_skeleton

    skeleton = build_skeleton(task.skeleton)
    problems = problems if problems is not None else build_problems(task, graph, own_conditions(task, graph))
    m = pyo.ConcreteModel(name=task.name)
    compiled, offsets, variables, rows, datas = [], [], [], [], []
    for name in graph.order:
        block = pyo.Block()
        m.add_component(name, block)
        phase = compile_phase(problems[name], block=block)
        offsets.append(len(variables))
        variables += phase.variables
        rows += phase.rows
        datas += phase.constraints
        compiled.append(phase)
    link_rows, link_datas = _links(m, graph, {c.problem.name: c for c in compiled}, skeleton)
    rows += link_rows
    datas += link_datas
    m.objective_expr = pyo.Expression(expr=sum(c.objective_expr for c in compiled))
    m.objective = pyo.Objective(expr=m.objective_expr, sense=pyo.minimize)
    return CompiledTask(m, compiled, rows, datas, offsets, variables), problems


def _links(m, graph: PhaseGraph, compiled: dict[str, CompiledPhase], skeleton):
    """Edge rows: target end = (mirrored) source end in q (except shifted DOFs), q-dot and q-ddot (equalities)."""

    def coordinate(phase: str, kind: str, node: int, dof: int):
        return getattr(compiled[phase].model, kind)[node, dof]

    nodes = {name: len(c.problem.s_nodes) for name, c in compiled.items()}
    rows, bodies = link_rows(graph, nodes, skeleton, coordinate, {name: c.context for name, c in compiled.items()})
    m.links = pyo.Constraint(range(len(bodies)), rule=lambda _m, i: (rows[i].lower, bodies[i], rows[i].upper))
    return rows, [m.links[i] for i in range(len(bodies))]


def link_rows(graph: PhaseGraph, nodes: dict[str, int], skeleton, coordinate, contexts: dict):
    """(RowInfo, body) of every edge; ``coordinate(phase, 'q'|'qd'|'qdd', node, dof index)`` gives the values
    (Pyomo expressions for the model, numbers for the per-solve check of the oracle), ``contexts`` each phase's
    context, for the contact wrenches joined at the seam (``compile.contact.wrench_seam_rows``)."""
    from motionspec.compile.contact import wrench_seam_rows
    from motionspec.graph.conditions import matches

    index = skeleton.dof_index
    rows, bodies = [], []
    for edge in graph.edges:
        ka = 0 if edge.source_end == "start" else nodes[edge.source] - 1
        kb = 0 if edge.target_end == "start" else nodes[edge.target] - 1
        for match in matches(edge, skeleton, acceleration=True, qdd_tolerance=0.0):
            here = coordinate(edge.target, match.kind, kb, index[match.dof])
            there = coordinate(edge.source, match.kind, ka, index[match.source_dof])
            bodies.append(here - there if match.sign > 0 else here + there)
            rows.append(RowInfo(f"edge_{edge.index}", match.label, match.lower, match.upper))
        rename = skeleton.mirror_name if edge.mirror else (lambda name: name)
        for label, expr in wrench_seam_rows(contexts[edge.target], kb, contexts[edge.source], ka, rename,
                                            edge.mirror):
            bodies.append(expr)
            rows.append(RowInfo(f"edge_{edge.index}", label, 0.0, 0.0))
    return rows, bodies


def _numeric(problems: dict, xs: dict) -> tuple[dict, dict]:
    """Every phase's rows and costs evaluated with numbers at its part ``xs[phase]`` of the design vector."""
    return ({name: evaluate_rows(problems[name], x) for name, x in xs.items()},
            {name: evaluate_costs(problems[name], x) for name, x in xs.items()})


def _numeric_rows(task, graph: PhaseGraph, problems: dict, xs: dict) -> tuple[dict, dict, object]:
    """(rows by phase, costs by phase, the edge rows as a ``RowTable``) evaluated with numbers at ``xs``."""
    from motionspec.compile.rows import RowTable
    from motionspec.skeleton.build import build_skeleton

    tables, costs = _numeric(problems, xs)
    contexts = {name: problems[name].numeric_context(xs[name]) for name in graph.order}

    def coordinate(phase: str, kind: str, node: int, dof: int) -> float:
        return float(contexts[phase].coords[("q", "qd", "qdd").index(kind)][dof, node])

    nodes = {name: len(problems[name].s_nodes) for name in graph.order}
    infos, values = link_rows(graph, nodes, build_skeleton(task.skeleton), coordinate, contexts)
    links = RowTable([r.term for r in infos], [r.label for r in infos],
                     np.array([-np.inf if r.lower is None else r.lower for r in infos]),
                     np.array([np.inf if r.upper is None else r.upper for r in infos]), np.array(values, dtype=float))
    return tables, costs, links


def _verify(oracle, task, graph: PhaseGraph, problems: dict, xs: dict, where: str) -> tuple[dict, dict, object]:
    """The one-NLP oracle against the plugins' numeric rows of every phase plus the numeric edge rows.

    Returns (rows by phase, costs by phase, the edge rows as a ``RowTable``), for the outcomes and the seams."""
    from motionspec.nlp.verify import check_constraints, check_objective

    tables, costs, links = _numeric_rows(task, graph, problems, xs)
    terms = [t for name in graph.order for t in tables[name].terms] + links.terms
    labels = [f"{name}: {label}" for name in graph.order for label in tables[name].labels] + links.labels
    numeric = np.concatenate([tables[name].values for name in graph.order] + [links.values])
    x = np.concatenate([xs[name] for name in graph.order])
    check_constraints(oracle.constraints(x), numeric, terms, labels, where, task.name)
    check_objective(oracle.objective(x), {f"{name}.{key}": c for name in graph.order for key, c in costs[name].items()},
                    where, task.name)
    return tables, costs, links


def _worst_rows(rows: dict, links, count: int = 5) -> list[dict]:
    """The ``count`` rows of the one NLP farthest outside their bounds, every phase's and the seams', each
    ``term`` prefixed with its phase (what the console shows for the task, not for its first phase)."""
    candidates = [{**w, "term": f"{name}: {w['term']}"} for name, table in rows.items() for w in table.worst(count)]
    candidates += links.worst(count)
    return sorted(candidates, key=lambda w: -w["violation"])[:count]


def task_key(task, graph: PhaseGraph, own: dict[str, list]) -> str:
    """The derivative-cache key of the one NLP: every phase's own key (``nlp.cache.oracle_key``, with the
    conditions that stay inside it) and the graph section, whose edges and timeline make the seam rows."""
    import hashlib
    import json

    from motionspec.nlp.cache import oracle_key

    material = json.dumps(["simultaneous", [oracle_key(task, name, own[name]) for name in graph.order],
                           task.graph.model_dump(mode="json") if task.graph is not None else None], sort_keys=True)
    return hashlib.sha256(material.encode()).hexdigest()


def _prepared(task, graph: PhaseGraph, cache, say):
    """(problems, oracle, timings, cache state, the model's row labels or None on a hit): from the derivative
    cache on a hit, else built (and stored)."""
    from motionspec.compile.gc_pause import paused_gc
    from motionspec.nlp.build import build_oracle

    derivatives = solver_capabilities(task.solver.name).derivatives
    own = own_conditions(task, graph)
    key = task_key(task, graph, own) if cache is not None and derivatives else None
    entry = cache.load(key) if key is not None else None
    say(task.name, "build", {})
    t = time.perf_counter()
    if entry is not None:
        problems = build_problems(task, graph, own, x0=entry.x0)
        say(task.name, "cache", {"hit": True, "source": "hit"})
        timings = {"build_s": time.perf_counter() - t, "derivative_setup_s": entry.load_s}
        return problems, entry.oracle, timings, "hit", None
    with paused_gc():  # one pause for every phase's model and the oracle: no full collection between them
        compiled, problems = compile_task(task, graph, build_problems(task, graph, own))
        build_s = time.perf_counter() - t
        say(task.name, "derivatives", {})
        t = time.perf_counter()
        oracle = build_oracle(compiled, derivatives=derivatives)
    timings = {"build_s": build_s, "derivative_setup_s": time.perf_counter() - t}
    state = "off"
    if key is not None:
        x0 = np.concatenate([problems[n].x0 for n in graph.order])
        state = "miss" if cache.store(key, oracle, x0, {}) else "off"
    return problems, oracle, timings, state, [(r.term, r.label) for r in compiled.rows]


def _check_row_order(model_rows: list | None, graph: PhaseGraph, tables: dict, links) -> None:
    """The model's rows are the numeric rows (whose bounds the solver gets) in the same order."""
    from motionspec.errors import InternalError

    if model_rows is None:  # a cache hit: the key fixes the structure the order was checked on
        return
    numeric = [(t, label) for name in graph.order for t, label in zip(tables[name].terms, tables[name].labels)]
    if model_rows != numeric + list(zip(links.terms, links.labels)):
        raise InternalError("the Pyomo rows and the numeric rows of the one NLP disagree")


def solve_simultaneous(task, graph: PhaseGraph, progress=None, cache=None) -> dict:
    """One NLP for the whole graph; per-phase outcomes sharing the solver's result.

    With a derivative ``cache`` (``nlp.cache.OracleCache``) the one NLP's functions and initial guess are
    stored under ``task_key`` and reused when the spec's structure is unchanged: no Pyomo model is built.
    """
    from motionspec.nlp.outcome import PhaseOutcome

    say = progress or (lambda *_: None)
    start = time.perf_counter()
    problems, oracle, timings, cache_state, model_rows = _prepared(task, graph, cache, say)
    oracle.set_weights({f"{name}.{t.key}": t.factor for name in graph.order for t in problems[name].costs})
    x0 = np.concatenate([problems[n].x0 for n in graph.order])
    lower = np.concatenate([problems[n].x_lower for n in graph.order])
    upper = np.concatenate([problems[n].x_upper for n in graph.order])
    offsets = list(np.cumsum([0] + [problems[n].n_x for n in graph.order])[:-1])
    tables, _, links = _verify(oracle, task, graph, problems, {n: problems[n].x0 for n in graph.order},
                               "initial guess")
    _check_row_order(model_rows, graph, tables, links)
    g_lower = np.concatenate([tables[n].lower for n in graph.order] + [links.lower])
    g_upper = np.concatenate([tables[n].upper for n in graph.order] + [links.upper])
    ends = offsets[1:] + [len(x0)]
    say(task.name, "solve", {"solver": task.solver.name, "n_x": len(x0), "n_g": len(g_lower)})
    interrupted = None
    with single_threaded_blas():
        try:
            result = SOLVERS[task.solver.name](NLP(oracle, x0, lower, upper, g_lower, g_upper),
                                               dict(task.solver.options),
                                               lambda it, f, v: say(task.name, "iteration",
                                                                    {"iteration": it, "objective": f,
                                                                     "infeasibility": v}))
        except Interrupted as exc:  # issue 9: every phase keeps its part of the current iterate (re-raised below)
            interrupted, result = exc, exc.result
    total = time.perf_counter() - start
    xs = {n: result.x[lo:hi] for n, lo, hi in zip(graph.order, offsets, ends)}
    rows, costs, links = _verify(oracle, task, graph, problems, xs, "solution")
    judge_written_solution(result, links, dict(task.solver.options))  # the seams hold, or no phase is optimal
    outcomes = {}
    timings = {**timings, "solve_s": result.solve_time_s, "total_s": total}
    for name in graph.order:
        objective = float(sum(c["weighted"] for c in costs[name].values()))
        phase_result = type(result)(xs[name], result.status, result.message, result.iterations, objective,
                                    result.solve_time_s, result.solver, result.history)
        judge_written_solution(phase_result, rows[name], dict(task.solver.options))
        outcomes[name] = PhaseOutcome(problems[name], phase_result, rows[name], costs[name], dict(timings), cache_state,
                                      len(oracle.classes), {"shared_nlp": True})
    say(task.name, "done", {"outcome": next(iter(outcomes.values())), "objective": float(result.objective),
                            "worst": _worst_rows(rows, links)})
    if interrupted is not None:
        interrupted.outcomes.extend(outcomes.values())
        raise interrupted
    return outcomes
