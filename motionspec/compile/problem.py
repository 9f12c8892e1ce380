"""``PhaseProblem``: one phase resolved from the spec — skeleton, load, transcription, terms, variables.

Pure numbers and plugin objects, no Pyomo: it fixes the layout of the design
vector x = [P (DOF-major: dof 0 control points, dof 1 ...), W (contact
wrenches at the nodes, ``compile.contact``), T if free, the load mass if
free], its
bounds and initial guess, so the Pyomo model, the derivative oracle, the
solvers and the result writers all agree on what x means.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from motionspec.compile.contact import ContactModel
from motionspec.registry.plugin import term_guess
from motionspec.skeleton.model import Skeleton
from motionspec.transcription.base import Transcription, node_grid, transcription_for, trapezoid_weights


@dataclass
class Term:
    """An enabled cost or constraint entry of the phase, with its plugin instance."""

    key: str  # label or plugin name, unique within the phase
    name: str  # plugin name
    kind: str  # "cost" | "constraint"
    plugin: Any
    weight: float = 1.0
    scale: float = 1.0  # normalization: the objective uses weight * J / scale
    places_guess: bool = True  # its rows help place the initial guess's free DOFs (not the contact physics)

    @property
    def factor(self) -> float:
        return self.weight / self.scale


@contextmanager
def plugin_call(kind: str, name: str, key: str, phase: str, method: str) -> Iterator[None]:
    """Report any exception raised inside a plugin's ``method`` as a ``PluginError`` (exit 4).

    The message names the plugin, the term's label and the phase, so a user
    can tell which entry of which phase to disable and whom to report it to.
    motionspec's own errors pass through unchanged (a plugin raising a
    ``SpecError`` or a ``PluginError`` chose its message).
    """
    from motionspec.errors import MotionspecError, PluginError

    try:
        yield
    except MotionspecError:
        raise
    except Exception as exc:
        raise PluginError(
            f"{kind} plugin {name!r} (term {key!r}, phase {phase!r}) raised {type(exc).__name__} in {method}(): "
            f"{exc}\nThis is a bug in the plugin or a use it does not support; disable the term ('enabled: false') "
            "or report it to the plugin's authors (MOTIONSPEC_DEBUG=1 shows the traceback)."
        ) from exc


def term_call(term: Term, phase: str, method: str):
    """``plugin_call`` for an enabled term of a phase."""
    return plugin_call(term.kind, term.name, term.key, phase, method)


@dataclass
class PhaseProblem:
    name: str
    skeleton: Skeleton
    load: Any
    transcription: Transcription
    s_nodes: np.ndarray
    quadrature: np.ndarray  # weights over s in [0, 1]
    duration: float  # fixed value, or the initial guess when free
    duration_bounds: tuple[float, float] | None  # None: fixed
    costs: list[Term]
    constraints: list[Term]
    contact: ContactModel | None = None  # ground contact: bodies, windows, friction (compile.contact)
    load_mass_bounds: tuple[float, float] | None = None  # (kg) a free load mass; None: fixed (``load.mass``)
    x0: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # compile the subject's numbers as parameters of the NLP (``skeleton.parameters``), not as constants
    subject_parameters: bool = False

    # ----------------------------------------------------------- layout
    @property
    def n_dof(self) -> int:
        return self.skeleton.n_dof

    @property
    def n_params(self) -> int:
        return self.transcription.n_params

    @property
    def free_duration(self) -> bool:
        return self.duration_bounds is not None

    @property
    def free_load_mass(self) -> bool:
        return self.load_mass_bounds is not None

    @property
    def duration_index(self) -> int | None:
        """Position of T in the design vector (None when the duration is fixed)."""
        return self.n_dof * self.n_params + self.n_w if self.free_duration else None

    @property
    def load_mass_index(self) -> int | None:
        """Position of the load mass in the design vector (None when it is fixed)."""
        return self.n_x - 1 if self.free_load_mass else None

    @cached_property
    def contact_layout(self) -> list[tuple[int, int, int]]:
        """(node, body index, force index) of each contact-force variable (``ContactModel.layout``)."""
        return self.contact.layout(self.s_nodes) if self.contact is not None else []

    @property
    def n_w(self) -> int:
        return len(self.contact_layout)

    @property
    def n_x(self) -> int:
        return self.n_dof * self.n_params + self.n_w + int(self.free_duration) + int(self.free_load_mass)

    @property
    def n_free(self) -> int:
        """Design variables the optimizer moves (prescribed parameters have equal bounds)."""
        return int(np.sum(self.x_lower < self.x_upper))

    def variable_names(self) -> list[str]:
        names = [f"P[{dof},{j}]" for dof in self.skeleton.dof_names for j in range(self.n_params)]
        if self.contact is not None:
            names += self.contact.variable_names(self.s_nodes)
        if self.free_duration:
            names.append("T")
        if self.free_load_mass:
            names.append("load_mass")
        return names

    def split(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """(P with shape (n_dof, n_params), T) from a design vector."""
        x = np.asarray(x, dtype=float)
        P = x[: self.n_dof * self.n_params].reshape(self.n_dof, self.n_params)
        T = float(x[self.duration_index]) if self.free_duration else self.duration
        return P, T

    def load_mass(self, x: np.ndarray) -> float | None:
        """The load mass (kg) a design vector holds: the variable when free, else the spec's (None: no load)."""
        if self.free_load_mass:
            return float(np.asarray(x, dtype=float)[self.load_mass_index])
        return float(self.load.mass) if self.load is not None else None

    def load_for(self, x: np.ndarray):
        """The load with the mass of design vector ``x`` (the load itself when its mass is fixed)."""
        return self.load_with(self.load_mass(x)) if self.free_load_mass else self.load

    def load_with(self, mass):
        """The load with ``mass`` (a number or a design variable); constraints keep the starting mass's scale."""
        from motionspec.dynamics.loads import with_mass

        return with_mass(self.load, mass, reference=float(self.load.mass))

    def wrench_values(self, x: np.ndarray) -> np.ndarray:
        """The contact-force part of a design vector (friction-pyramid edge weights, units of the subject's weight)."""
        start = self.n_dof * self.n_params
        return np.asarray(x, dtype=float)[start: start + self.n_w]

    def join(self, P: np.ndarray, T: float | None = None, W: np.ndarray | None = None,
             mass: float | None = None) -> np.ndarray:
        parts = [np.asarray(P, dtype=float).ravel(), np.zeros(self.n_w) if W is None else np.asarray(W, float)]
        if self.free_duration:
            parts.append(np.array([self.duration if T is None else T]))
        if self.free_load_mass:
            parts.append(np.array([float(self.load.mass) if mass is None else mass]))
        return np.concatenate(parts)

    def numeric_context(self, x: np.ndarray):
        from motionspec.compile.context import NumericPhaseContext

        P, T = self.split(x)
        return NumericPhaseContext(self.skeleton, self.load_for(x), self.s_nodes, self.transcription, P, T, self.contact,
                                   contact_values=self.wrench_values(x) if self.contact is not None else None)


def build_problem(task, phase_name: str, initial_guess: np.ndarray | Callable[[int], np.ndarray] | None = None,
                  scales: dict[str, float] | None = None, extra_constraints: list[Term] = (),
                  subject_parameters: bool = False) -> PhaseProblem:
    """Resolve one phase of a validated ``TaskSpec``; compute its initial guess and cost scales unless given.

    ``initial_guess`` is a design vector, or a function of the phase's number of design variables that
    returns one (the phases of one cached NLP take consecutive parts of its vector).
    ``extra_constraints`` are framework-made terms (boundary conditions from graph edges).
    ``subject_parameters``: compile the subject's numbers as NLP parameters (``nlp.subject``).
    """
    from motionspec.compile.contact import GroundContact, contact_model
    from motionspec.skeleton.build import build_load, build_skeleton

    phase = task.phases[phase_name]
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None else None
    transcription = transcription_for(phase.transcription)
    if isinstance(phase.duration, float):
        duration, bounds = phase.duration, None
    else:
        free = phase.duration.free
        duration, bounds = free.initial, (free.lower, free.upper)
    contact = contact_model(phase.ground_contact, skeleton, float(load.mass) if load is not None else 0.0)
    contact_terms = [Term("ground_contact", "ground_contact", "constraint", GroundContact(), places_guess=False)
                     ] if contact else []
    problem = PhaseProblem(
        phase_name, skeleton, load, transcription, node_grid(phase.nodes), trapezoid_weights(phase.nodes),
        duration, bounds, _terms(phase.costs, "cost", phase_name),
        _terms(phase.constraints, "constraint", phase_name) + contact_terms + list(extra_constraints), contact,
        task.load.mass_bounds if task.load is not None else None, subject_parameters=subject_parameters,
    )
    _set_variables(problem, initial_guess)
    objective = task.objective_of(phase_name)
    if objective.weighted_sum is not None:
        for term in problem.costs:
            term.weight = float(objective.weighted_sum.terms.get(term.key, 0.0))
    normalize = objective.normalization()
    if scales is not None:
        for term in problem.costs:
            term.scale = scales.get(term.key, 1.0)
    elif isinstance(normalize, dict):
        for term in problem.costs:
            term.scale = float(normalize.get(term.key, 1.0))
    elif normalize == "initial_guess":
        _normalize_at_guess(problem)
    elif normalize == "anchor":
        raise ValueError("anchor normalization needs the anchors solved first (pipeline.solve_phase does it)")
    return problem


def _normalize_at_guess(problem: PhaseProblem) -> None:
    """scale_i = |J_i(x0)|, so each term is 1 at the initial guess (terms that vanish there keep scale 1)."""
    from motionspec.compile.rows import evaluate_costs

    values = evaluate_costs(problem, problem.x0)
    for term in problem.costs:
        value = abs(values[term.key]["value"])
        term.scale = value if value > 1e-12 else 1.0


def _terms(entries, kind: str, phase: str = "?") -> list[Term]:
    """The enabled entries as ``Term`` objects with unique keys; ``phase`` names them in plugin errors."""
    out, seen = [], set()
    for entry in entries:
        if not entry.enabled:
            continue
        key = entry.key
        if key in seen:
            key = f"{key}#{len(seen)}"
        seen.add(key)
        with plugin_call(kind, entry.name, key, phase, "__init__"):
            plugin = entry.plugin()
        out.append(Term(key, entry.name, kind, plugin, getattr(entry, "weight", 1.0)))
    return out


def _set_variables(problem: PhaseProblem, initial_guess: np.ndarray | Callable[[int], np.ndarray] | None) -> None:
    """Bounds (none on control points, the duration's on T) and the initial guess."""
    if callable(initial_guess):
        initial_guess = initial_guess(problem.n_x)
    if initial_guess is not None and len(initial_guess) == problem.n_x:
        problem.x0 = np.asarray(initial_guess, dtype=float)
    else:
        P = initial_parameters(problem)
        problem.x0 = problem.join(P, W=_initial_wrenches(problem, P))
    lower = np.full(problem.n_x, -np.inf)
    upper = np.full(problem.n_x, np.inf)
    if problem.contact is not None:  # contact forces: non-negative, zero at a body's last node before lift-off
        forces = slice(problem.n_dof * problem.n_params, problem.n_dof * problem.n_params + problem.n_w)
        lower[forces] = 0.0
        upper[forces] = np.where(problem.contact.leaving(problem.s_nodes), 0.0, np.inf)
        problem.x0[forces] = np.clip(problem.x0[forces], lower[forces], upper[forces])
    if problem.free_duration:
        lower[problem.duration_index], upper[problem.duration_index] = problem.duration_bounds  # type: ignore
    if problem.free_load_mass:
        lower[problem.load_mass_index], upper[problem.load_mass_index] = problem.load_mass_bounds  # type: ignore
    for j in problem.transcription.fixed_parameters():  # prescribed values (e.g. Hermite end postures)
        index = np.arange(problem.n_dof) * problem.n_params + j
        lower[index] = upper[index] = problem.x0[index]
    problem.x_lower, problem.x_upper = lower, upper


def _initial_wrenches(problem: PhaseProblem, P: np.ndarray) -> np.ndarray:
    """Contact forces of the initial motion: the total ground wrench split statically over the supports."""
    from motionspec.compile.context import NumericPhaseContext

    if problem.contact is None:
        return np.zeros(0)
    ctx = NumericPhaseContext(problem.skeleton, problem.load, problem.s_nodes, problem.transcription, P,
                              problem.duration, problem.contact)
    return ctx.static_contact_values()


def initial_parameters(problem: PhaseProblem) -> np.ndarray:
    """Each DOF interpolated linearly through the values constraint plugins suggest (posture targets).

    DOFs nobody suggests (typically the floating base) are placed, at each
    suggested time, where the phase's constraints are best satisfied with the
    suggested joints held still (``_place_free_dofs``: feet on their marks,
    hands clear of the body); elsewhere they start at 0, or at the middle of
    their range when it excludes 0.
    """
    sk = problem.skeleton
    hints: dict[str, list[tuple[float, float]]] = {d: [] for d in sk.dof_names}
    for term in problem.constraints:
        with term_call(term, problem.name, "guess"):  # also a hint for a DOF the skeleton does not have
            for s, values in term_guess(term.plugin, sk, problem.load):
                for dof, value in values.items():
                    hints[dof].append((float(s), float(value)))
    default = np.array([_neutral(j) for j in sk.joints])
    free = [i for i, d in enumerate(sk.dof_names) if not hints[d]]
    times = sorted({s for pts in hints.values() for s, _ in pts})
    if free and times:
        for s in times:
            q = default.copy()
            for i, dof in enumerate(sk.dof_names):
                if hints[dof]:
                    q[i] = np.interp(s, *zip(*sorted(hints[dof])))
            q[free] = _place_free_dofs(problem, s, q, free, np.array(times))
            for i in free:
                hints[sk.dof_names[i]].append((s, float(q[i])))
    grid = np.linspace(0.0, 1.0, 41)
    P = np.zeros((sk.n_dof, problem.n_params))
    for i, dof in enumerate(sk.dof_names):
        points = sorted(hints[dof])
        values = np.interp(grid, *zip(*points)) if points else np.full_like(grid, default[i])
        P[i] = problem.transcription.parameters_through(grid, values)
    return P


def _neutral(joint) -> float:
    lo, hi = joint.limits if joint.limits else (0.0, 0.0)
    return 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)


def _place_free_dofs(problem: PhaseProblem, s: float, q: np.ndarray, free: list[int], times: np.ndarray) -> np.ndarray:
    """Values of the free DOFs that minimize the constraint violations of a static pose at time s.

    The pose is evaluated on a grid of just the suggested ``times`` (so rows
    tied to any of them can be generated) and only rows about time s count.
    """
    from scipy.optimize import least_squares

    from motionspec.compile.context import NumericPhaseContext

    def violations(values: np.ndarray) -> np.ndarray:
        pose = q.copy()
        pose[free] = values
        P = np.repeat(pose[:, None], problem.n_params, axis=1)  # a constant trajectory: at rest
        ctx = NumericPhaseContext(problem.skeleton, problem.load, times, problem.transcription, P,
                                  problem.duration, problem.contact, vectorized=False)
        ctx.poses_only = True  # rows between these times are never about s: not built (full dynamics each)
        out = []
        for term in (t for t in problem.constraints if t.places_guess):
            with term_call(term, problem.name, "rows"):
                rows = [(row, float(row.expr)) for row in term.plugin.rows(ctx)
                        if row.s is not None and abs(row.s - s) <= 1e-9]  # rows about time s alone
            for row, value in rows:
                if row.lower is not None and value < row.lower:
                    out.append(row.lower - value)
                elif row.upper is not None and value > row.upper:
                    out.append(value - row.upper)
                else:
                    out.append(0.0)
        return np.array(out) if out else np.zeros(1)

    # A guess needs millimetre accuracy, not machine precision.
    return least_squares(violations, q[free], method="trf", xtol=1e-6, ftol=1e-6, gtol=1e-8).x
