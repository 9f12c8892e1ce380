"""Subject sweeps share one oracle: which phases may, their structure key, and the check that they do.

A phase is *subject-parametric* when its skeleton is a preset, its load (if any) is held level at one
or two grip points, and every cost and constraint term declares ``subject_parametric = True``
(``registry.plugin.Plugin``).  Such a phase is compiled with the subject's numbers as NLP parameters
(``skeleton.parameters``, ``compile.pyomo_model``), and its derivative-cache entry is keyed by the
*structure key*: today's key (``nlp.cache.oracle_key``) without the subject (stature, mass, sex,
strength percentile) and without the numbers of the terms' ``bound_params`` (targets a spec may scale
with the stature), with the parameter layout's names (its zero pattern) instead.  ``oracle_key``
itself becomes the *guess key*: the initial guess stored with an entry is used only by the spec it
was computed for; another subject computes its own.

A term that bakes a subject number into an expression while declaring itself parametric would give
the next subject the first one's problem.  ``check_reused`` compares the reused oracle with the
plugins' numeric rows and costs at the guess and at a random point near it (a baked constant makes
them differ as functions of x, so at a random point with probability 1, even where it multiplies a
velocity that is zero at the guess); on a mismatch the phase is built anew.
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np

BOUND = "<bound>"  # what a bound parameter's numbers are replaced by in the structure key


def subject_parametric(task, phase_name: str, extra_constraints=()) -> bool:
    """Whether ``phase_name`` may be compiled with the subject as parameters (see module docstring)."""
    if task.skeleton.tree is not None or task.skeleton.preset is None:
        return False
    if task.load is not None and len(task.load.grip.points) == 1 and task.load.grip.orientation != "level":
        return False  # a load welded to the hand: its placement holds the grip point's position
    phase = task.phases[phase_name]
    classes = [e.plugin_class for e in (*phase.costs, *phase.constraints) if e.enabled]
    classes += [type(t.plugin) for t in extra_constraints]
    return all(c is not None and getattr(c, "subject_parametric", False) for c in classes)


def structure_key(task, phase_name: str, extra_constraints=()) -> str:
    """The derivative-cache key of a phase's oracle: ``oracle_key`` for a phase that is not
    subject-parametric, else the same material without the subject (see module docstring)."""
    from motionspec.nlp.cache import key_of, key_sections, oracle_key

    if not subject_parametric(task, phase_name, extra_constraints):
        return oracle_key(task, phase_name, extra_constraints)
    sections, classes = key_sections(task, phase_name, extra_constraints)
    phase, dumped = task.phases[phase_name], sections["phase"]
    entries = [*phase.costs, *phase.constraints]
    for entry, data in zip(entries, [*dumped.get("costs", []), *dumped.get("constraints", [])]):
        data["params"] = _masked_params(data.get("params", {}), entry.plugin_class)
    sections["skeleton"].pop("subject", None)
    sections["layout"] = _skeleton_structure(json.dumps(task.skeleton.model_dump(mode="json"), sort_keys=True))
    sections["extra"] = [(key, name, _masked_params(params, type(t.plugin)))
                         for (key, name, params), t in zip(sections["extra"], extra_constraints)]
    return key_of(sections, classes, "subject-parametric")


def _masked_params(params: dict, plugin_class) -> dict:
    """A term's dumped parameters with those it declares ``bound_params`` masked (``_masked``)."""
    bound = getattr(plugin_class, "bound_params", ())
    return {name: _masked(value) if name in bound else value for name, value in (params or {}).items()}


def _masked(value):
    """``value`` with every number and quantity (``"0.93 meter"``, ``"-5 deg"``) replaced by ``BOUND``; names
    (point, DOF and posture names start with a letter), flags and None are kept: they shape the rows."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, str):
        return BOUND if value[:1].isdigit() or value[:1] in "+-." else value
    if isinstance(value, (int, float)):
        return BOUND
    if isinstance(value, list):
        return [_masked(v) for v in value]
    if isinstance(value, dict):
        return {k: _masked(v) for k, v in value.items()}
    return value


@lru_cache(maxsize=64)
def _skeleton_structure(skeleton_json: str) -> list:
    """What the structure key keeps of a skeleton section's subject, memoized: the parameter layout's names
    (the zero pattern) and the numbers that stay constants of the functions — each joint's placement
    rotation, axis and offset, and gravity — so two subjects differing in those never share an entry
    (the check at a random point would catch it too; this does not depend on it)."""
    from motionspec.skeleton.build import build_skeleton
    from motionspec.skeleton.parameters import layout_names
    from motionspec.spec.models import SkeletonSpec

    skeleton = build_skeleton(SkeletonSpec.model_validate(json.loads(skeleton_json)))
    constants = [[j.name, [list(map(float, row)) for row in j.placement.rotation], list(map(float, j.axis)),
                  float(j.offset)] for j in skeleton.joints]
    return [layout_names(skeleton), constants, float(skeleton.gravity)]


def subject_values(problem) -> np.ndarray:
    """The numbers of the problem's subject in layout order (what ``Oracle.set_parameters`` takes)."""
    from motionspec.skeleton.parameters import parameter_layout

    return np.array([value for _, value in parameter_layout(problem.skeleton)], dtype=float)


RANDOM_SCALE = 0.02  # the random point: each free variable moved by up to 2 % of its range (or of max(1, |x|))


def check_reused(oracle, problem, rows, costs, seed: int) -> str | None:
    """None if ``oracle`` computes ``problem`` at its guess (``rows``, ``costs`` given there) and at a random
    point near it, else the mismatch's message.  A wrong layout (another zero pattern) is a mismatch too."""
    from motionspec.compile.rows import evaluate_costs, evaluate_rows
    from motionspec.nlp.verify import OracleMismatch, verify_phase
    from motionspec.skeleton.parameters import layout_names

    if list(oracle.parameter_names) != layout_names(problem.skeleton):
        return "the oracle's subject parameters are not this subject's layout"
    try:
        verify_phase(oracle, problem, problem.x0, rows, costs, "initial guess")
        x = _random_point(problem, seed)
        verify_phase(oracle, problem, x, evaluate_rows(problem, x), evaluate_costs(problem, x), "random point")
    except OracleMismatch as exc:
        return str(exc)
    return None


def _random_point(problem, seed: int) -> np.ndarray:
    """The guess with each free variable moved by uniform noise (``RANDOM_SCALE``), within the bounds."""
    x0 = np.array(problem.x0, dtype=float)
    lower, upper = problem.x_lower, problem.x_upper
    size = np.maximum(1.0, np.abs(x0))
    span = upper - lower
    span = np.where(np.isfinite(span) & (span < 1e3 * size), span, size)
    noise = np.random.default_rng(seed).uniform(-1.0, 1.0, x0.shape)
    return np.clip(x0 + np.where(lower < upper, RANDOM_SCALE * span * noise, 0.0), lower, upper)
