"""Benchmark: the 2D lift by the default route (IPOPT, exact derivatives) against scipy-slsqp.

Each route runs in a fresh Python process (so "cold" really is cold and peak
memory is per route) at 20, 40 and 80 nodes:

* ipopt-cold   — no derivative cache: build the Pyomo model, translate, generate derivatives, solve
* ipopt-warm   — derivative cache filled by ipopt-cold: load functions, solve
* slsqp        — same compiled NLP, values only, scipy SLSQP with finite differences
* casadi       — the "hand-written CasADi" baseline: the same NLP as one CasADi SX graph (our Pyomo model
                 translated whole, as a user writing it in CasADi would have it) solved by CasADi's own
                 ``nlpsol('ipopt')`` with its exact Hessian and our IPOPT options with the spec's; its e2e counts the initial
                 guess, the graph, nlpsol's setup and the solve, not the Pyomo build (reported apart)

"e2e" is everything ``solve_phase`` does for the phase (initial guess, build,
derivatives, solve, evaluation of the result, the oracle check), after the
libraries are imported and the spec is loaded; "imports" (heavy libraries,
motionspec and ``load_spec``) is reported apart since both routes pay it, and
"process CPU" is the child's whole user + system CPU time — interpreter start,
imports, spec loading and the solve (result files are not written here).

``--spec`` runs another single-phase spec whose phase is ``lift`` (e.g. the
maximum-weight lift, specs/max_lift_2d.yaml, whose box mass and duration are
design variables).  Prints build / derivative-setup / solve seconds, iterations, objective, peak
RSS, and the speed-up of each IPOPT route over SLSQP; checks that the
objectives agree.  Run:  python benchmarks/lift_routes.py [--nodes 20 40 80] [--no-slsqp]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "lift_2d.yaml"


def run_route(route: str, nodes: int, cache_dir: str, spec: str = str(SPEC)) -> dict:
    """Executed in a child process: one route, one node count; returns timings as a dict."""
    import resource
    import time

    t_import = time.perf_counter()
    import casadi  # noqa: F401  heavy imports are timed apart from the route
    import cyipopt  # noqa: F401
    import pyomo.environ  # noqa: F401
    import scipy.optimize  # noqa: F401

    from motionspec.compile import pyomo_model  # noqa: F401
    from motionspec.nlp import build  # noqa: F401
    from motionspec.nlp.cache import OracleCache
    from motionspec.pipeline import solve_phase
    from motionspec.spec.loader import load_spec

    solver = "scipy-slsqp" if route == "slsqp" else "ipopt"
    task = load_spec(Path(spec), [f"phases.lift.nodes={nodes}", f"solver.name={solver}"])
    imports_s = time.perf_counter() - t_import
    if route == "casadi":
        return {**run_nlpsol(task), "route": route, "nodes": nodes, "imports_s": imports_s,
                "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                "process_cpu_s": _process_cpu(resource)}
    cache = OracleCache(Path(cache_dir)) if route != "slsqp" else None
    start = time.perf_counter()
    outcome = solve_phase(task, "lift", cache=cache)
    end_to_end = time.perf_counter() - start
    t = outcome.timings
    return {
        "route": route, "nodes": nodes, "status": outcome.status.value, "iterations": outcome.result.iterations,
        "objective": outcome.result.objective, "build_s": t["build_s"], "derivative_setup_s": t["derivative_setup_s"],
        "solve_s": t["solve_s"], "end_to_end_s": end_to_end, "cache": outcome.cache, "imports_s": imports_s,
        "n_variables": outcome.problem.n_x, "n_constraints": len(outcome.rows.labels),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "process_cpu_s": _process_cpu(resource),
    }


def run_nlpsol(task, phase: str = "lift") -> dict:
    """The phase as one CasADi graph solved by ``casadi.nlpsol('ipopt')`` (the baseline route, see the docstring;
    ``benchmarks/spatial40.py`` runs it on the 40-DOF probe)."""
    import time

    import numpy as np

    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows

    t = time.perf_counter()
    problem = build_problem(task, phase)
    bounds = evaluate_rows(problem, problem.x0)
    guess_s = time.perf_counter() - t
    t = time.perf_counter()
    compiled = compile_phase(problem)
    pyomo_s = time.perf_counter() - t
    solver, graph_s, setup_s = one_graph_nlpsol(compiled, phase, task.solver.options)
    t = time.perf_counter()
    solution = solver(x0=problem.x0, lbx=problem.x_lower, ubx=problem.x_upper, lbg=bounds.lower, ubg=bounds.upper)
    solve_s = time.perf_counter() - t
    stats = solver.stats()
    status = "optimal" if stats["return_status"] == "Solve_Succeeded" else str(stats["return_status"])
    return {"status": status, "iterations": int(stats["iter_count"]), "objective": float(solution["f"]),
            "build_s": graph_s, "pyomo_build_s": pyomo_s, "derivative_setup_s": setup_s, "solve_s": solve_s,
            "end_to_end_s": guess_s + graph_s + setup_s + solve_s, "cache": "n/a",
            "n_variables": int(np.size(problem.x0)), "n_constraints": len(bounds.labels)}


def one_graph_nlpsol(compiled, name: str, options: dict) -> tuple:
    """(solver, graph seconds, nlpsol setup seconds): a compiled model (one phase's or a task's one NLP)
    translated whole into one CasADi SX graph, as a user writing it in CasADi would have it, and CasADi's
    ``nlpsol('ipopt')`` on it with its exact Hessian and our IPOPT options with the spec's."""
    import time

    import casadi as ca

    from motionspec.nlp.solvers import IPOPT_DEFAULTS
    from motionspec.nlp.translate import PyomoToCasadi

    t = time.perf_counter()
    x = ca.SX.sym("x", len(compiled.variables))
    translate = PyomoToCasadi({id(v): x[i] for i, v in enumerate(compiled.variables)})
    f = translate(compiled.objective_expr)
    g = ca.vertcat(*[translate(c.body) for c in compiled.constraints])
    graph_s = time.perf_counter() - t
    t = time.perf_counter()
    solver = ca.nlpsol(name, "ipopt", {"x": x, "f": f, "g": g},
                       {"ipopt": {**IPOPT_DEFAULTS, **options}, "print_time": False})
    return solver, graph_s, time.perf_counter() - t


def _process_cpu(resource) -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _child(route: str, nodes: int, cache_dir: str, spec: str = str(SPEC)) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import lift_routes as b; "
            f"print(json.dumps(b.run_route({route!r}, {nodes}, {cache_dir!r}, {spec!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="+", default=[20, 40, 80])
    parser.add_argument("--tolerance", type=float, default=0.01, help="relative objective agreement required")
    parser.add_argument("--no-slsqp", action="store_true", help="leave out the slow SLSQP route")
    parser.add_argument("--spec", default=str(SPEC), help="a single-phase spec whose phase is named 'lift' "
                        "(default specs/lift_2d.yaml; e.g. specs/max_lift_2d.yaml)")
    args = parser.parse_args(argv)
    spec = str(Path(args.spec).resolve())
    rows, ok = [], True
    for nodes in args.nodes:
        with tempfile.TemporaryDirectory() as cache_dir:
            cold = _child("ipopt-cold", nodes, cache_dir, spec)
            warm = _child("ipopt-warm", nodes, cache_dir, spec)
        casadi = _child("casadi", nodes, tempfile.gettempdir(), spec)
        slsqp = _child("slsqp", nodes, tempfile.gettempdir(), spec) if not args.no_slsqp else None
        for r in (cold, warm, casadi, slsqp):
            if r is not None:
                r["speedup_vs_slsqp"] = slsqp["end_to_end_s"] / r["end_to_end_s"] if slsqp else float("nan")
                r["ratio_to_casadi"] = r["end_to_end_s"] / casadi["end_to_end_s"]
                rows.append(r)
        others = [("casadi", casadi)] + ([("slsqp", slsqp)] if slsqp else [])
        for name, other in others:
            agree = abs(cold["objective"] - other["objective"]) <= args.tolerance * abs(other["objective"])
            ok &= agree and cold["status"] == "optimal"
            print(f"nodes {nodes}: objectives ipopt {cold['objective']:.6g} {name} {other['objective']:.6g} "
                  f"({'agree' if agree else 'DISAGREE'} within {args.tolerance:.0%})", flush=True)
    header = f"{'route':<11} {'nodes':>5} {'vars':>4} {'rows':>5} {'imports':>7} {'build':>6} {'deriv':>6} " \
             f"{'solve':>6} {'e2e s':>6} {'cpu s':>6} {'iter':>4} {'RSS MB':>7} {'x slsqp':>7} {'/casadi':>7}"
    print(header)
    for r in rows:
        print(f"{r['route']:<11} {r['nodes']:>5} {r['n_variables']:>4} {r['n_constraints']:>5} {r['imports_s']:7.2f} "
              f"{r['build_s']:6.2f} "
              f"{r['derivative_setup_s']:6.2f} {r['solve_s']:6.2f} {r['end_to_end_s']:6.2f} "
              f"{r['process_cpu_s']:6.2f} {r['iterations']:>4} "
              f"{r['peak_rss_mb']:7.0f} {r['speedup_vs_slsqp']:7.1f} {r['ratio_to_casadi']:7.2f}")
    print(json.dumps(rows))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
