"""Benchmark: the complete 2D box delivery (paper 000, Table 2).

Runs, each in a fresh process (imports timed apart):

* simultaneous (all phases in one NLP: the spec's default 'auto' strategy), cold (no derivative cache) and
  warm (the cache filled by the cold run: no Pyomo model built, the functions and initial guess loaded);
* sequential, cold (no derivative cache) and warm (cache filled by the cold run), 3 carrying steps;
* sequential, cold, with 1, 3 and 7 carrying steps (the step repeats on itself: same solve time);
* with --slsqp: the sequential strategy with scipy-slsqp, for the per-subtask ratio;
* with --casadi: the "hand-written CasADi" baseline of issue 11 -- the one NLP (our Pyomo model of every phase and
  seam, translated whole into one CasADi SX graph, as a user writing it in CasADi would have it) solved by CasADi's
  own ``nlpsol('ipopt')`` with its exact Hessian and our IPOPT options with the spec's, cold (nothing to cache); its end to end
  counts the initial guess, the graph, nlpsol's setup and the solve, not the Pyomo build (reported apart), as
  ``benchmarks/lift_routes.py`` does for the lift.

Prints per-phase solve times next to the paper's SNOPT CPU times and the end-to-end totals
against the paper's 6.71 s.  Run:  python benchmarks/delivery.py [--slsqp]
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
SPEC = ROOT / "specs" / "box_delivery_2d.yaml"
PAPER = {"lift": 0.99, "transition_1": 0.62, "carry": 2.39, "transition_2": 0.79, "unload": 1.92}


def run(overrides: list[str], cache_dir: str | None) -> dict:
    """In a child process: solve the delivery with overrides; timings per phase and in total."""
    import time

    t = time.perf_counter()
    import casadi  # noqa: F401
    import cyipopt  # noqa: F401
    import pyomo.environ  # noqa: F401
    import scipy.optimize  # noqa: F401

    from motionspec.compile import pyomo_model  # noqa: F401
    from motionspec.nlp import build  # noqa: F401
    from motionspec.nlp.cache import OracleCache
    from motionspec.pipeline import solve_task
    from motionspec.spec.loader import load_spec

    task = load_spec(SPEC, overrides)
    imports = time.perf_counter() - t
    t = time.perf_counter()
    outcomes = solve_task(task, cache=OracleCache(Path(cache_dir)) if cache_dir else None)
    total = time.perf_counter() - t
    phases = {o.name: {"status": o.status.value, "iterations": o.result.iterations, "objective": o.result.objective,
                       "n_x": o.problem.n_x, "n_g": len(o.rows.labels), **o.timings} for o in outcomes}
    return {"imports_s": imports, "total_s": total, "phases": phases}


def run_casadi(overrides: list[str]) -> dict:
    """In a child process: the one NLP of the delivery by ``casadi.nlpsol('ipopt')`` (see the docstring)."""
    import resource
    import time

    t = time.perf_counter()
    import casadi  # noqa: F401
    import cyipopt  # noqa: F401
    import numpy as np
    import pyomo.environ  # noqa: F401
    from lift_routes import one_graph_nlpsol  # the lift's baseline, on the benchmarks' path in the child

    from motionspec.graph import simultaneous
    from motionspec.graph.model import PhaseGraph
    from motionspec.spec.loader import load_spec

    task = load_spec(SPEC, ["solve.strategy=simultaneous", *overrides])
    graph = PhaseGraph.from_task(task)
    imports = time.perf_counter() - t
    t = time.perf_counter()
    problems = simultaneous.build_problems(task, graph, simultaneous.own_conditions(task, graph))
    x0s = {n: problems[n].x0 for n in graph.order}
    tables, _, links = simultaneous._numeric_rows(task, graph, problems, x0s)
    guess_s = time.perf_counter() - t
    t = time.perf_counter()
    compiled, _ = simultaneous.compile_task(task, graph, problems)
    pyomo_s = time.perf_counter() - t
    solver, graph_s, setup_s = one_graph_nlpsol(compiled, "delivery", task.solver.options)
    t = time.perf_counter()
    order = graph.order
    solution = solver(x0=np.concatenate([x0s[n] for n in order]),
                      lbx=np.concatenate([problems[n].x_lower for n in order]),
                      ubx=np.concatenate([problems[n].x_upper for n in order]),
                      lbg=np.concatenate([tables[n].lower for n in order] + [links.lower]),
                      ubg=np.concatenate([tables[n].upper for n in order] + [links.upper]))
    solve_s = time.perf_counter() - t
    stats = solver.stats()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {"status": "optimal" if stats["return_status"] == "Solve_Succeeded" else str(stats["return_status"]),
            "iterations": int(stats["iter_count"]), "objective": float(solution["f"]), "imports_s": imports,
            "initial_guess_s": guess_s, "pyomo_build_s": pyomo_s, "graph_s": graph_s, "nlpsol_setup_s": setup_s,
            "solve_s": solve_s, "total_s": guess_s + graph_s + setup_s + solve_s,
            "process_cpu_s": usage.ru_utime + usage.ru_stime, "peak_rss_mb": usage.ru_maxrss / 1024.0,
            "n_x": len(compiled.variables), "n_g": len(compiled.constraints)}


def _child(overrides: list[str], cache_dir: str | None, function: str = "run") -> dict:
    arguments = f"{overrides!r}, {cache_dir!r}" if function == "run" else f"{overrides!r}"
    code = (f"import json, resource, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import delivery as b; "
            f"r = b.{function}({arguments}); u = resource.getrusage(resource.RUSAGE_SELF); "
            f"r.setdefault('process_cpu_s', u.ru_utime + u.ru_stime); print(json.dumps(r))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def _table(title: str, result: dict) -> None:
    print(f"\n{title}: {result['total_s']:.2f} s end to end (+ {result['imports_s']:.2f} s imports); paper 6.71 s")
    print(f"  {'phase':<13} {'status':<10} {'vars':>4} {'rows':>5} {'iter':>5} {'build':>6} {'deriv':>6} "
          f"{'solve':>6} {'total':>6} {'paper':>6}")
    for name, p in result["phases"].items():
        print(f"  {name:<13} {p['status']:<10} {p['n_x']:>4} {p['n_g']:>5} {p['iterations']:>5} {p['build_s']:6.2f} "
              f"{p['derivative_setup_s']:6.2f} {p['solve_s']:6.2f} {p['total_s']:6.2f} {PAPER.get(name, 0):6.2f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--slsqp", action="store_true", help="also run the scipy-slsqp route (slow)")
    parser.add_argument("--no-simultaneous", action="store_true")
    parser.add_argument("--no-sequential", action="store_true", help="skip the sequential routes")
    parser.add_argument("--casadi", action="store_true", help="also run CasADi's nlpsol on the one NLP (baseline)")
    args = parser.parse_args(argv)
    report = {}
    if args.casadi:
        r = report["casadi"] = _child([], None, "run_casadi")
        print(f"\nCasADi nlpsol('ipopt'), the one NLP as one SX graph, cold: {r['total_s']:.2f} s end to end "
              f"(+ {r['imports_s']:.2f} s imports, + {r['pyomo_build_s']:.2f} s Pyomo build not counted): initial guess "
              f"{r['initial_guess_s']:.2f}, graph {r['graph_s']:.2f}, nlpsol setup {r['nlpsol_setup_s']:.2f}, solve "
              f"{r['solve_s']:.2f} s; {r['iterations']} iterations, {r['status']}, objective {r['objective']:.6f}; "
              f"process CPU {r['process_cpu_s']:.1f} s, peak RSS {r['peak_rss_mb']:.0f} MB")
    sequential = ["solve.strategy=sequential"]
    if not args.no_sequential:
        with tempfile.TemporaryDirectory() as cache:
            report["cold"] = _child(sequential, cache)
            report["warm"] = _child(sequential, cache)
        _table("sequential, cold", report["cold"])
        _table("sequential, warm cache", report["warm"])
        print("\ncarrying steps vs time (sequential, cold):")
        for steps in (1, 3, 7):
            with tempfile.TemporaryDirectory() as cache:
                r = _child([*sequential, f"graph.timeline[2].repeat={steps}"], cache)
            report[f"steps_{steps}"] = r
            print(f"  {steps} steps: {r['total_s']:.2f} s, carry solve {r['phases']['carry']['solve_s']:.2f} s, "
                  + ", ".join(f"{n} {p['status']}" for n, p in r["phases"].items()))
    if not args.no_simultaneous:
        with tempfile.TemporaryDirectory() as cache:
            report["simultaneous"] = _child(["solve.strategy=simultaneous"], cache)
            report["simultaneous_warm"] = _child(["solve.strategy=simultaneous"], cache)
        for key, title in (("simultaneous", "cold"), ("simultaneous_warm", "warm cache")):
            r = report[key]
            p = next(iter(r["phases"].values()))
            print(f"\nsimultaneous (the default), {title}: {r['total_s']:.2f} s end to end (+ {r['imports_s']:.2f} s "
                  f"imports), build {p['build_s']:.2f} s, derivatives {p['derivative_setup_s']:.2f} s, solve "
                  f"{p['solve_s']:.2f} s, {p['iterations']} iterations, status {p['status']}, objective total "
                  f"{sum(q['objective'] for q in r['phases'].values()):.4f}; process CPU {r['process_cpu_s']:.1f} s")
        if "casadi" in report:
            print(f"  end to end / CasADi's nlpsol: {r['total_s'] / report['casadi']['total_s']:.2f} (warm), "
                  f"{report['simultaneous']['total_s'] / report['casadi']['total_s']:.2f} (cold)")
    if args.slsqp:
        report["slsqp"] = _child([*sequential, "solver.name=scipy-slsqp"], None)
        _table("sequential, scipy-slsqp", report["slsqp"])
        if "cold" in report:
            print("\nper subtask, solve-phase total: slsqp / ipopt cold")
            for name, p in report["slsqp"]["phases"].items():
                print(f"  {name:<13} {p['total_s'] / report['cold']['phases'][name]['total_s']:6.1f}x")
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
