"""Multistart of one phase (``solver.multistart``): the starting points, and which start is kept.

A maximum-weight lift has several local optima, and which one IPOPT reaches depends on where it starts
(and on its settings; docs/max_lift.md, "Robustness of the optimum").  Solving the same NLP from a few
perturbed starts says how robust the optimum is and keeps the best one found.  Only x0 changes between
starts, so the pipeline builds the oracle once and solves it from each point (``pipeline.solve_phase``).

The perturbation is measured in each variable's own natural range, so one ``spread`` means the same for
angles, the duration and the load mass: a control point of a revolute DOF moves by up to spread x the
joint's range of motion (pi for a joint without limits) and stays inside the range; a free duration or load
mass by up to spread x its bounds' range, inside the bounds.  The floating base's translations and the
contact forces are not moved: their "range" (the base's +-10 m, a force's [0, inf)) says nothing about a
plausible motion, and both follow the angles through the feet's contact rows and the dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motionspec.skeleton.model import JointKind


VARIABLES = ("angles", "duration", "load_mass")


def start_points(problem, starts: int, seed: int, spread: float, vary=VARIABLES) -> list[np.ndarray]:
    """``starts`` initial points of ``problem``: its own guess first (unchanged), then perturbed ones (``vary``:
    which of ``VARIABLES``); start i draws from ``numpy.random.default_rng((seed, i))``, so a start does not
    depend on how many others there are."""
    x0 = np.asarray(problem.x0, dtype=float)
    return [x0.copy()] + [perturbed(problem, np.random.default_rng((int(seed), i)), spread, vary)
                          for i in range(1, starts)]


def perturbed(problem, rng: np.random.Generator, spread: float, vary=VARIABLES) -> np.ndarray:
    """``problem.x0`` moved by ``spread`` times each variable's range (see the module docstring), drawn from
    ``rng``: one start of ``start_points``, and each later start of a sweep's ``multistart``."""
    x0 = np.asarray(problem.x0, dtype=float)
    width, lower, upper = _ranges(problem, tuple(vary))
    x = x0 + spread * width * rng.uniform(-1.0, 1.0, x0.shape)
    # kept inside the ranges, except where the guess itself is outside (then not pushed further out)
    return np.clip(x, np.minimum(lower, x0), np.maximum(upper, x0))


def _ranges(problem, vary: tuple[str, ...] = VARIABLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(full width each variable is perturbed by at spread 1, lower, upper): zero width where it stays."""
    n = problem.n_x
    width = np.zeros(n)
    lower, upper = np.array(problem.x_lower, dtype=float), np.array(problem.x_upper, dtype=float)
    joints = {j.name: j for j in problem.skeleton.joints}
    for d, name in enumerate(problem.skeleton.dof_names):
        joint = joints.get(name)
        if "angles" not in vary or joint is None or joint.kind is not JointKind.REVOLUTE:
            continue
        index = slice(d * problem.n_params, (d + 1) * problem.n_params)
        if joint.limits is not None:
            width[index] = joint.limits[1] - joint.limits[0]
            lower[index] = np.maximum(lower[index], joint.limits[0])
            upper[index] = np.minimum(upper[index], joint.limits[1])
        else:
            width[index] = math.pi
    for what, i in (("duration", problem.duration_index), ("load_mass", problem.load_mass_index)):
        if what in vary and i is not None:
            width[i] = problem.x_upper[i] - problem.x_lower[i]
    width[~(problem.x_lower < problem.x_upper)] = 0.0  # fixed variables (equal bounds) stay
    return width, lower, upper


@dataclass
class Start:
    """One start's solve: its number (0: the usual guess), the solver's result and, if converged, the rows there."""

    index: int
    result: object  # SolverResult
    rows: object | None = None  # RowTable at result.x, evaluated for converged starts (the written-row judgement)

    def record(self, problem) -> dict:
        """What ``summary.json`` lists for this start."""
        r = self.result
        out = {"start": self.index, "status": r.status.value, "iterations": r.iterations,
               "objective": r.objective if math.isfinite(r.objective) else None, "solve_s": r.solve_time_s}
        if problem.free_duration:
            out["duration_s"] = problem.split(r.x)[1]
        if problem.free_load_mass:
            mass = problem.load_mass(r.x)
            out["load_mass_kg"] = mass
            out["load_weight_N"] = mass * problem.skeleton.gravity
        return out


def best(starts: list[Start]) -> Start:
    """The converged start with the lowest objective; an earlier start is kept unless a later one is lower by
    more than round-off (1e-9 relative), so one start's result is today's and ties keep the usual guess.
    Without any converged start, the first (the usual guess): its failure is what a single start reports."""
    kept = starts[0]
    for start in starts:
        if not start.result.status.converged:
            continue
        f = start.result.objective
        if not kept.result.status.converged or f < kept.result.objective - 1e-9 * max(1.0, abs(kept.result.objective)):
            kept = start
    return kept
