"""Solve the phases of a task: problem -> Pyomo model -> oracle -> solver -> evaluated outcome.

Each step is timed separately (build, derivative setup, solve) because those
are the numbers a user tuning nodes or control points needs.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from motionspec.compile.problem import PhaseProblem, build_problem
from motionspec.compile.rows import RowTable, evaluate_costs, evaluate_rows
from motionspec.errors import InternalError, Interrupted
from motionspec.nlp.solvers import NLP, SOLVERS, solver_capabilities
from motionspec.nlp.cache import oracle_key
from motionspec.nlp.subject import check_reused, structure_key, subject_parametric, subject_values
from motionspec.nlp.oracle import single_threaded_blas
from motionspec.nlp.outcome import PhaseOutcome
from motionspec.nlp.status import Status
from motionspec.nlp.verify import judge_written_solution, verify_phase

PhaseProgress = Callable[[str, str, dict], None]  # (phase, event, data)


def solve_phase(task, phase_name: str, *, progress: PhaseProgress | None = None, cache=None,
                extra_constraints: list = (), anchors=None, initial_guesses=None) -> PhaseOutcome:
    """Build, differentiate and solve one phase; evaluate constraints and costs at the result.

    With anchor normalization the single-objective anchors are solved first
    (or taken from ``anchors``, e.g. shared by the cases of a sweep).
    ``initial_guesses``: phase name -> (variable names, design vector), e.g. another case's
    ``solution.json`` (a warm start), used when the names are this phase's, or a function of the
    phase's own guess (``perturbed_guess``); clipped to the bounds.
    The oracle caches keep the phase's own initial guess, so a warm start never becomes another solve's.
    """
    say = progress or (lambda *_: None)
    start = time.perf_counter()
    solver = task.solver.name
    scales = None
    if task.objective_of(phase_name).normalization() == "anchor":
        if anchors is None:
            from motionspec.nlp.anchors import solve_anchors

            say(phase_name, "anchors", {})
            anchors = solve_anchors(task, phase_name, solve_phase, progress=progress, cache=cache,
                                    extra_constraints=extra_constraints)
        scales = anchors.scales()
    derivatives = solver_capabilities(solver).derivatives  # generated derivatives are what the cache stores
    # The guess key hashes the whole spec; a subject-parametric phase's oracle is keyed without the subject
    # (nlp.subject), so another subject reuses it with its own parameters and its own initial guess.
    guess_key = oracle_key(task, phase_name, extra_constraints)
    parametric = subject_parametric(task, phase_name, extra_constraints)
    structure = (structure_key(task, phase_name, extra_constraints) if parametric else guess_key, derivatives)
    reused = _reusable_oracle(structure, cache)
    own_guess = reused is not None and (reused[2] or structure[0]) == guess_key
    t = time.perf_counter()
    problem = build_problem(task, phase_name, initial_guess=reused[1] if own_guess else None,
                            scales=scales, extra_constraints=list(extra_constraints), subject_parameters=parametric)
    guess_s = time.perf_counter() - t
    bounds = _rows_at_guess(structure, guess_key, problem)
    if reused is not None and not own_guess:
        reused = _checked_for_subject(reused, problem, bounds, guess_key, phase_name, say)
    elif reused is not None and parametric:
        reused[0].set_parameters(subject_values(problem))  # the same spec's subject: the check at the guess stays
    if reused is not None:
        oracle, _, _, cache_state, load_s = reused
        say(phase_name, "cache", {"hit": True, "source": cache_state})
        timings = {"build_s": 0.0, "derivative_setup_s": load_s}
    else:
        oracle, timings = _oracle(problem, bounds, solver, say)
        cache_state = "off"
        if cache is not None and derivatives:
            cache.store(structure[0], oracle, problem.x0, {t.key: t.scale for t in problem.costs}, guess_key)
            cache_state = "miss"
    _remember(structure, oracle, problem.x0, guess_key, bounds)
    if _warm_start(problem, (initial_guesses or {}).get(phase_name)):
        bounds = evaluate_rows(problem, problem.x0)
        say(phase_name, "warm_start", {})
    oracle.set_weights({t.key: t.factor for t in problem.costs})  # weights are inputs of the oracle
    timings["initial_guess_s"] = guess_s
    verify_phase(oracle, problem, problem.x0, bounds, evaluate_costs(problem, problem.x0), "initial guess")
    n_classes = len(oracle.classes)
    say(phase_name, "solve", {"solver": solver, "n_x": problem.n_x, "n_g": len(bounds.labels)})
    result, rows, starts, interrupted = _solve_starts(task, phase_name, problem, oracle, bounds, say)
    timings["solve_s"] = sum(s.result.solve_time_s for s in starts)
    if rows is None:
        rows = evaluate_rows(problem, result.x)
    costs = evaluate_costs(problem, result.x)
    verify_phase(oracle, problem, result.x, rows, costs, "solution")
    judge_written_solution(result, rows, dict(task.solver.options))
    extra = {}
    if task.solver.multistart is not None:
        spec = task.solver.multistart
        extra["multistart"] = {"starts": spec.starts, "seed": spec.seed, "spread": spec.spread, "vary": list(spec.vary),
                               "kept": next(s.index for s in starts if s.result is result),
                               "runs": [s.record(problem) for s in starts]}
    if anchors is not None:
        normalized = anchors.normalized({t: costs[t]["value"] for t in anchors.terms})
        for term, value in normalized.items():
            costs[term]["normalized"] = value
        extra["anchors"] = anchors.as_dict()
    timings["total_s"] = time.perf_counter() - start
    outcome = PhaseOutcome(problem, result, rows, costs, timings, cache_state, n_classes, extra)
    say(phase_name, "done", {"outcome": outcome})
    if interrupted is not None:
        interrupted.outcomes.append(outcome)
        raise interrupted
    return outcome


def _solve_starts(task, phase_name: str, problem: PhaseProblem, oracle, bounds: RowTable, say):
    """Solve the phase's NLP from each start of ``solver.multistart`` (one start, ``problem.x0``, without it) with
    the one oracle: (the kept start's result, its rows if evaluated, every ``Start``, the ``Interrupted`` or None).

    A converged start's status is judged on its written rows (``judge_written_solution``) before the starts are
    compared, so a start that violates a row is never kept.  SIGINT/SIGTERM stops at the current start, whose
    iterate is the result (as with one start); the starts not begun are skipped.
    """
    from motionspec.nlp.multistart import Start, best, start_points

    spec = task.solver.multistart
    points = [problem.x0] if spec is None else start_points(problem, spec.starts, spec.seed, spec.spread, spec.vary)
    options = dict(task.solver.options)
    starts: list[Start] = []

    def on_iteration(it: int, obj: float, inf_pr: float) -> None:
        say(phase_name, "iteration", {"iteration": it, "objective": obj, "infeasibility": inf_pr})

    for i, x0 in enumerate(points):
        if len(points) > 1:
            say(phase_name, "start", {"index": i, "total": len(points)})
        nlp = NLP(oracle, x0, problem.x_lower, problem.x_upper, bounds.lower, bounds.upper)
        with single_threaded_blas():
            try:
                result = SOLVERS[task.solver.name](nlp, options, on_iteration)
            except Interrupted as exc:  # issue 9: keep the current iterate, then stop (re-raised by the caller)
                starts.append(Start(i, exc.result))
                return exc.result, None, starts, exc
        start = Start(i, result)
        if len(points) > 1 and result.status.converged:
            start.rows = evaluate_rows(problem, result.x)
            judge_written_solution(result, start.rows, options)
        starts.append(start)
        if len(points) > 1:
            say(phase_name, "start_done", {"index": i, "total": len(points), "result": result})
    kept = best(starts)
    return kept.result, kept.rows, starts, None


def _warm_start(problem: PhaseProblem, guess) -> bool:
    """Start ``problem`` from ``guess`` = (names, x) if it is a design vector of this phase, or from
    ``guess(problem)`` if it is a function of the phase (and its own guess, ``problem.x0``); True if so."""
    if guess is None:
        return False
    if callable(guess):
        x = guess(problem)
        problem.x0 = np.clip(np.asarray(x, dtype=float), problem.x_lower, problem.x_upper)
        return True
    names, x = guess
    if list(names) != list(problem.variable_names()) or len(x) != problem.n_x:
        return False
    problem.x0 = np.clip(np.asarray(x, dtype=float), problem.x_lower, problem.x_upper)
    return True


def perturbed_guess(seed: int, scale: float):
    """An initial-guess function for ``initial_guesses`` (a sweep's ``multistart``): the phase's own guess
    perturbed as a later start of ``solver.multistart`` is (``nlp.multistart.perturbed``: the joint angles'
    control points by up to ``scale`` times each joint's range, a free duration or load mass by ``scale``
    times its bounds' range), seeded."""

    def guess(problem: PhaseProblem) -> np.ndarray:
        from motionspec.nlp.multistart import perturbed

        return perturbed(problem, np.random.default_rng(seed), scale)

    return guess


class _PerThread:
    """An ``OrderedDict`` of its own for each thread (the operations ``_RECENT`` needs).

    An oracle holds the weights and subject parameters in force and the values of its last point: two
    threads solving at once with one oracle (a Dask worker with ``--nthreads`` above 1) would each solve
    with the other's weights, silently.  Each thread reuses only the oracles it built or loaded itself.
    """

    def __init__(self):
        self._local = threading.local()

    def _mine(self) -> OrderedDict:
        if not hasattr(self._local, "entries"):
            self._local.entries = OrderedDict()
        return self._local.entries

    def __contains__(self, key) -> bool:
        return key in self._mine()

    def __getitem__(self, key):
        return self._mine()[key]

    def __setitem__(self, key, value) -> None:
        self._mine()[key] = value

    def __len__(self) -> int:
        return len(self._mine())

    def __getattr__(self, name: str):  # get, move_to_end, popitem, clear
        if name.startswith("_"):  # not ours (e.g. ``_local`` on a copy made without __init__): no recursion
            raise AttributeError(name)
        return getattr(self._mine(), name)


# The oracles of the last few phases solved in this thread, by structure key: the anchors of a weighted
# sum, the weighted solve and the cases of a sweep worker differ only in weights, which the oracle takes
# as inputs, so they share one build.  Small: a delivery phase's oracle holds tens of MB of SX.
_RECENT = _PerThread()
RECENT_ORACLES = 2


def _reusable_oracle(structure: tuple[str, bool], cache) -> tuple | None:
    """(oracle, initial guess, its guess key, cache state, load seconds) of an oracle of the same structure, if
    one exists: built earlier in this process ("memory"), else from the disk cache ("hit", derivative routes
    only).  The guess key (None in an entry keyed by the whole spec) says which spec the guess belongs to."""
    if structure in _RECENT:
        oracle, x0, guess_key, _ = _RECENT[structure]
        return oracle, x0, guess_key, "memory", 0.0
    key, derivatives = structure
    entry = cache.load(key) if cache is not None and derivatives else None
    return (entry.oracle, entry.x0, entry.guess_key, "hit", entry.load_s) if entry is not None else None


def _checked_for_subject(reused: tuple, problem: PhaseProblem, bounds: RowTable, guess_key: str, phase: str, say
                         ) -> tuple | None:
    """``reused`` (an oracle built for another subject) with this subject's parameters, if it computes this
    subject's rows and costs at the guess and at a random point near it (``nlp.subject.check_reused``);
    None (build anew) if not."""
    oracle = reused[0]
    values = subject_values(problem)
    if len(values) != len(oracle.parameter_names):
        say(phase, "cache", {"hit": False, "rejected": "another subject-parameter layout"})
        return None
    oracle.set_parameters(values)
    oracle.set_weights({t.key: t.factor for t in problem.costs})
    problem_found = check_reused(oracle, problem, bounds, evaluate_costs(problem, problem.x0), int(guess_key[:8], 16))
    if problem_found is not None:
        import warnings

        from motionspec.nlp.cache import CacheWarning

        warnings.warn(f"derivative cache: the oracle of phase {phase!r} built for another subject does not compute "
                      f"this subject's problem, so it is built anew; a term declaring subject_parametric reads the "
                      f"subject as a number ({problem_found})", CacheWarning, stacklevel=2)
        say(phase, "cache", {"hit": False, "rejected": problem_found})
        return None
    return reused


def _rows_at_guess(structure: tuple[str, bool], guess_key: str, problem: PhaseProblem) -> RowTable:
    """The numeric rows at the phase's initial guess: those of the last solve of the same spec (guess key)
    when its guess is this one (labels, bounds and values are functions of what the key hashes and of the
    guess, like the oracle itself; a sweep worker's weight cases skip one evaluation), else evaluated."""
    recent = _RECENT.get(structure)
    if (recent is not None and recent[3] is not None and recent[2] == guess_key
            and np.array_equal(recent[1], problem.x0)):
        return _copy_rows(recent[3])
    return evaluate_rows(problem, problem.x0)


def _copy_rows(rows: RowTable) -> RowTable:
    return RowTable(list(rows.terms), list(rows.labels), rows.lower.copy(), rows.upper.copy(), rows.values.copy())


def _remember(structure: tuple[str, bool], oracle, x0: np.ndarray, guess_key: str | None,
              rows: RowTable | None = None) -> None:
    _RECENT[structure] = (oracle, np.array(x0, dtype=float), guess_key, None if rows is None else _copy_rows(rows))
    _RECENT.move_to_end(structure)
    while len(_RECENT) > RECENT_ORACLES:
        _RECENT.popitem(last=False)


def _oracle(problem: PhaseProblem, bounds: RowTable, solver: str, say):
    """Compile the Pyomo model and generate the oracle (values only for the finite-difference route)."""
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.nlp.build import build_oracle

    from motionspec.compile.gc_pause import paused_gc

    timings = {}
    with paused_gc():  # one pause for both: no collection of the whole model between them
        say(problem.name, "build", {})
        t = time.perf_counter()
        compiled = compile_phase(problem)
        timings["build_s"] = time.perf_counter() - t
        if [(r.term, r.label) for r in compiled.rows] != list(zip(bounds.terms, bounds.labels)):
            raise InternalError("the Pyomo rows and the numeric rows of a phase disagree")
        say(problem.name, "derivatives", {})
        t = time.perf_counter()
        oracle = build_oracle(compiled, derivatives=solver_capabilities(solver).derivatives)
        timings["derivative_setup_s"] = time.perf_counter() - t
    return oracle, timings


def solve_task(task, *, progress: PhaseProgress | None = None, cache=None, phases: list[str] | None = None,
               initial_guesses=None) -> list[PhaseOutcome]:
    """Solve a task: its phase graph in dependency order (or the named phases alone: no edges between
    phases, but each keeps the graph's conditions inside it, such as a repeated step's periodicity).

    ``initial_guesses`` (see ``solve_phase``) warm-start the phases solved one at a time; the
    simultaneous strategy starts from its own guess.

    Besides each phase's events, ``progress`` hears about the whole task (what an ETA needs): ``plan``
    (``phases`` in solve order, their ``sizes`` (``phase_size``), the ``strategy``, the solver's ``max_iter``)
    first; for phases solved one at a time ``phase_start`` and ``phase_end`` around each (``index`` from 1,
    ``total``; ``elapsed_s`` at the end); ``finished`` with every ``outcome`` and the ``elapsed_s`` last.
    """
    from motionspec.graph.model import PhaseGraph, phase_conditions

    say = progress or (lambda *_: None)
    start = time.perf_counter()
    graph = None if phases else PhaseGraph.from_task(task)
    order = list(phases) if phases else graph.order
    strategy = "sequential" if phases else task.solve.resolved(task)
    say(task.name, "plan", {"phases": order, "sizes": {name: phase_size(task, name) for name in order},
                            "strategy": strategy, "max_iter": _max_iter(task)})
    one_at_a_time = _announced(solve_phase, say, order)
    if phases:
        from motionspec.graph.sequential import solve_in_order  # keeps solved phases when interrupted

        outcomes = solve_in_order(phases, lambda name, _solved: one_at_a_time(
            task, name, progress=progress, cache=cache, extra_constraints=phase_conditions(task, name),
            initial_guesses=initial_guesses))
    elif strategy == "simultaneous":
        from motionspec.graph.simultaneous import solve_simultaneous

        if task.solver.multistart is not None:  # load_spec refuses it (spec.checks); a task built in code too
            raise ValueError("solver.multistart applies to phases solved one at a time, and this task is solved as "
                             "one NLP (the simultaneous strategy): remove 'multistart' or set "
                             "'solve: {strategy: sequential}'")

        outcomes = solve_simultaneous(task, graph, progress=progress, cache=cache)
    else:
        from motionspec.graph.sequential import solve_sequential

        outcomes = solve_sequential(task, graph, one_at_a_time, progress=progress, cache=cache,
                                    initial_guesses=initial_guesses)
    solved = [outcomes[name] for name in order]
    say(task.name, "finished", {"outcomes": solved, "elapsed_s": time.perf_counter() - start})
    return solved


def _max_iter(task) -> int | None:
    """The solver's iteration limit: the spec's ``max_iter``, else IPOPT's default here (None for another solver)."""
    from motionspec.nlp.solvers import IPOPT_DEFAULTS

    value = task.solver.options.get("max_iter", IPOPT_DEFAULTS["max_iter"] if task.solver.name == "ipopt" else None)
    return int(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def phase_size(task, name: str) -> int:
    """A phase's size for estimating how long it takes against the others: its evaluation nodes.  The
    skeleton's dynamics at every node are most of a phase's rows, derivative work and time per iteration
    (the phases of a task share the skeleton); constraint terms add less, and how many iterations a phase
    needs is not known beforehand (measured on the two-phase lift and hold of tests/test_graph.py: the
    hold's 7 nodes estimated at 3.8 s from the lift's 9 nodes in 4.9 s; it took 3.5 s)."""
    return int(task.phases[name].nodes)


def _announced(solve_one, say, order: list[str]):
    """``solve_one`` (``solve_phase``) with ``phase_start`` / ``phase_end`` events around it: phase k of n."""

    def solve(task, name, **kwargs):
        index = order.index(name) + 1
        say(name, "phase_start", {"index": index, "total": len(order)})
        t = time.perf_counter()
        outcome = solve_one(task, name, **kwargs)
        say(name, "phase_end", {"index": index, "total": len(order), "elapsed_s": time.perf_counter() - t})
        return outcome

    return solve


def converged(outcomes: list[PhaseOutcome]) -> bool:
    return all(o.status.converged for o in outcomes)


def overall_status(outcomes: list[PhaseOutcome]) -> Status:
    for status in (Status.INTERRUPTED, Status.ERROR, Status.CONSTRAINTS_VIOLATED, Status.INFEASIBLE, Status.ITERATION_LIMIT,
                   Status.ACCEPTABLE):
        if any(o.status is status for o in outcomes):
            return status
    return Status.OPTIMAL


def max_violation(rows: RowTable) -> float:
    v = rows.violations()
    return float(np.max(v)) if v.size else 0.0
