"""Benchmark: what the subject as NLP parameters costs per evaluation (issue 15, docs/performance.md).

Builds the oracle of ``specs/lift_2d.yaml`` twice in one process — the subject's numbers as constants
of the generated functions, and as parameters (``PhaseProblem.subject_parameters``) — and prints each
class's CasADi instruction counts (value, first, second derivatives), the time of 50 evaluations of
f + g, gradient + Jacobian and the Hessian at the initial guess (median of ``--rounds`` rounds), and
IPOPT on each, alternating (``--solves`` each).  Both oracles must give the same values.
Run:  python benchmarks/subject_parameters.py [--rounds 5] [--solves 4]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

LIFT = Path(__file__).resolve().parents[1] / "specs" / "lift_2d.yaml"


def setups():
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows
    from motionspec.nlp.build import build_oracle
    from motionspec.spec.loader import load_spec

    task = load_spec(LIFT)
    out = {}
    for name, flag in (("constants", False), ("parameters", True)):
        problem = build_problem(task, "lift", subject_parameters=flag)
        oracle = build_oracle(compile_phase(problem))
        oracle.set_weights({t.key: t.factor for t in problem.costs})
        out[name] = (oracle, problem, evaluate_rows(problem, problem.x0))
    return task, out


def evaluations(oracles: dict, x: np.ndarray, rounds: int) -> dict:
    lam = np.random.default_rng(0).normal(size=next(iter(oracles.values())).n_g)
    times: dict = {name: {} for name in oracles}

    def first(o):
        o._first_at = None  # no reuse of the last point's first derivatives
        return o.gradient(x), o.jacobian(x)

    for _ in range(rounds):
        for name, o in oracles.items():
            for label, call in (("f + g", lambda: (o.objective(x), o.constraints(x))), ("grad + jac", lambda: first(o)),
                                ("hessian", lambda: o.hessian(x, lam, 1.0))):
                start = time.perf_counter()
                for _ in range(50):
                    call()
                times[name].setdefault(label, []).append((time.perf_counter() - start) / 50)
    return times


def main() -> None:
    from motionspec.nlp.oracle import single_threaded_blas
    from motionspec.nlp.solvers import NLP, SOLVERS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--solves", type=int, default=4)
    args = parser.parse_args()
    task, built = setups()
    oracles = {name: o for name, (o, _, _) in built.items()}
    x = built["constants"][1].x0
    a, b = oracles["constants"], oracles["parameters"]
    print(f"same values at the guess: objective {abs(a.objective(x) - b.objective(x)):.3g}, "
          f"rows {np.max(np.abs(a.constraints(x) - b.constraints(x))):.3g}")
    for name, o in oracles.items():
        counts = [(c.n_members, c.value.n_instructions(), c.first.n_instructions(),
                   (c.second or c.lifted).n_instructions()) for c in o.classes]  # a lifted class has no `second`
        print(f"{name}: {len(o.parameter_names)} parameters; per class (members, value, first, second or lifted "
              f"instructions): {counts}")
    with single_threaded_blas():
        times = evaluations(oracles, x, args.rounds)
        for name, parts in times.items():
            print(name, ", ".join(f"{label} {1e3 * np.median(v):.2f} ms" for label, v in parts.items()))
        solves = {name: [] for name in built}
        for _ in range(args.solves):
            for name, (o, p, rows) in built.items():
                nlp = NLP(o, p.x0, p.x_lower, p.x_upper, rows.lower, rows.upper)
                result = SOLVERS["ipopt"](nlp, dict(task.solver.options), lambda *_: None)
                solves[name].append((result.solve_time_s, result.iterations, result.objective))
    for name, v in solves.items():
        print(f"IPOPT with {name}: " + ", ".join(f"{t:.2f} s ({it} it.)" for t, it, _ in v)
              + f"; median {np.median([t for t, _, _ in v]):.3f} s; objective {v[0][2]!r}")


if __name__ == "__main__":
    main()
