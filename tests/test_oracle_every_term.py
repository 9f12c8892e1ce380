"""Every builtin cost and constraint, alone in a phase: oracle values and derivatives are exact.

Each builtin is taken from a bundled spec that uses it (with fewer nodes),
or built here with explicit parameters when no bundled spec names it; the
oracle's rows and objective must equal the numpy evaluation of the plugin,
and its gradient, Jacobian and Lagrangian Hessian must equal central finite
differences.  A builtin that is neither used nor listed fails the coverage test.
The simultaneous multi-phase oracle is checked the same way on the delivery.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from conftest import SPECS
from derivative_checks import check_derivatives

SPEC_FILES = ("lift_2d.yaml", "lift_2d_moo.yaml", "box_delivery_2d.yaml", "max_lift_2d.yaml", "max_lift_3d.yaml")
NODES = 6

# Builtins no bundled spec uses: (spec, phase, params).
EXPLICIT = {
    "rest": ("lift_2d.yaml", "lift", {"at": ["start", "end"]}),
    "boundary_from": ("lift_2d.yaml", "lift", {"at": "start", "q": {"knee_r": 0.3, "lumbar": -0.2},
                                               "qd": {"knee_r": 0.1}, "qdd": {"hip_r": 0.5}}),
    "periodic": ("box_delivery_2d.yaml", "carry", {}),
    "velocity_corridor": ("lift_2d_moo.yaml", "lift", lambda: {"file": _corridor_file(), "z": 1.5}),
}


def _corridor_file() -> str:
    """A direct mean/SD corridor for two included angles of the five-link model."""
    import tempfile
    from pathlib import Path

    tau = np.linspace(0.0, 1.0, 11)
    lines = ["angle,tau,mean,sd"]
    for angle, amplitude in (("alpha_knee", 2.0), ("alpha_hip", -1.5)):
        lines += [f"{angle},{t:.3f},{amplitude * np.sin(np.pi * t):.6f},{0.3 + 0.2 * t:.6f}" for t in tau]
    path = Path(tempfile.mkdtemp()) / "corridor.csv"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


def _builtin_names() -> list[tuple[str, str]]:
    from motionspec import registry

    return sorted((reg.kind, e.name) for reg in (registry.costs, registry.constraints)
                  for e in reg.entries() if e.distribution == "motionspec")


@lru_cache(maxsize=None)
def _task(spec: str, phase: str):
    from motionspec.spec.loader import load_spec

    return load_spec(SPECS / spec, [f"phases.{phase}.nodes={NODES}"])


@lru_cache(maxsize=None)
def _usages() -> dict[str, tuple[str, str]]:
    from motionspec.spec.loader import load_spec

    found: dict[str, tuple[str, str]] = {}
    for spec in SPEC_FILES:
        for phase_name, phase in load_spec(SPECS / spec).phases.items():
            for entry in [*phase.costs, *phase.constraints]:
                if entry.enabled:
                    found.setdefault(entry.name, (spec, phase_name))
    return found


def _problem_with_only(kind: str, name: str):
    from motionspec import registry
    from motionspec.compile.problem import Term, build_problem

    if name in _usages():
        spec, phase = _usages()[name]
        problem = build_problem(_task(spec, phase), phase, scales={})
        problem.costs = [t for t in problem.costs if t.name == name]
        problem.constraints = [t for t in problem.constraints if t.name == name]
    else:
        spec, phase, params = EXPLICIT[name]
        params = params() if callable(params) else params
        problem = build_problem(_task(spec, phase), phase, scales={})
        cls = (registry.costs if kind == "cost" else registry.constraints).get(name)
        term = Term(name, name, kind, cls(cls.Params(**params)))
        problem.costs, problem.constraints = ([term], []) if kind == "cost" else ([], [term])
    return problem


def test_every_builtin_is_covered():
    missing = [name for _, name in _builtin_names() if name not in _usages() and name not in EXPLICIT]
    assert not missing, f"add these builtins to EXPLICIT (or a bundled spec): {missing}"


@pytest.mark.parametrize("kind,name", _builtin_names(), ids=lambda v: v)
def test_builtin_oracle_is_exact(kind, name):
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_costs, evaluate_rows
    from motionspec.nlp.build import build_oracle

    problem = _problem_with_only(kind, name)
    oracle = build_oracle(compile_phase(problem))
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    x = problem.x0 + rng.normal(scale=0.02, size=problem.n_x)
    rows = evaluate_rows(problem, x)
    assert kind == "cost" or len(rows.values) > 0, f"{name} produced no rows"
    np.testing.assert_allclose(oracle.constraints(x), rows.values, rtol=1e-9, atol=1e-9)
    total = sum(c["weighted"] for c in evaluate_costs(problem, x).values())
    assert oracle.objective(x) == pytest.approx(total, rel=1e-9, abs=1e-12)
    if kind == "cost":
        assert total != 0.0, f"{name} is zero at a perturbed guess: the check would prove nothing"
    check_derivatives(oracle, x, rng)


def test_simultaneous_oracle_is_exact():
    """The one-NLP delivery (phase blocks plus edge rows): derivatives against finite differences."""
    from motionspec.graph.model import PhaseGraph
    from motionspec.graph.simultaneous import compile_task
    from motionspec.nlp.build import build_oracle
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / "box_delivery_2d.yaml",
                     [f"phases.{p}.nodes={NODES}" for p in ("lift", "transition_1", "carry", "transition_2", "unload")])
    graph = PhaseGraph.from_task(task)
    compiled, problems = compile_task(task, graph)
    oracle = build_oracle(compiled)
    rng = np.random.default_rng(7)
    x0 = np.concatenate([problems[n].x0 for n in graph.order])
    check_derivatives(oracle, x0 + rng.normal(scale=0.02, size=x0.size), rng, directions=2)


@pytest.mark.parametrize("phase", ["lift", "carry"])
def test_contact_at_rest_oracle_is_exact(phase):
    """The sequential strategy's ``ContactAtRest`` rows (feet still at a handed-over end): the oracle's values
    equal the numeric rows and its derivatives finite differences."""
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows
    from motionspec.graph.model import PhaseGraph
    from motionspec.graph.sequential import handover_conditions
    from motionspec.nlp.build import build_oracle
    from motionspec.skeleton.build import build_skeleton

    task = _task("box_delivery_2d.yaml", phase)
    skeleton = build_skeleton(task.skeleton)
    terms = [t for t in handover_conditions(PhaseGraph.from_task(task, skeleton), phase, skeleton)
             if t.name == "graph.contact_at_rest"]
    problem = build_problem(task, phase, scales={}, extra_constraints=terms)
    problem.costs, problem.constraints = [], [t for t in problem.constraints if t.name == "graph.contact_at_rest"]
    oracle = build_oracle(compile_phase(problem))
    rng = np.random.default_rng(11)
    x = problem.x0 + rng.normal(scale=0.02, size=problem.n_x)
    rows = evaluate_rows(problem, x)
    assert len(rows.values) >= 7 and np.max(np.abs(rows.values)) > 1e-4  # the check would prove nothing at 0
    np.testing.assert_allclose(oracle.constraints(x), rows.values, rtol=1e-9, atol=1e-9)
    check_derivatives(oracle, x, rng)
