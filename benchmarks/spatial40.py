"""Benchmark: the 40-DOF spatial-tree probe of issue 11 -- 40 nodes, 8 B-spline control points per DOF.

The probe is a bundled 3D task on the preset ``spatial-40dof`` made bigger through the public spec API
(``load_spec`` with ``--set``-style overrides, as ``motionspec solve --set`` takes them):

* default ``specs/squat_3d.yaml``: a 1 s squat, normalized joint torque squared, joint ranges, torque limits,
  both feet flat where they stand, the start posture and the end knee angle, rest at both ends
  (``phases.squat.nodes=40``, ``phases.squat.transcription.bspline.control_points=8``,
  ``solver.options.max_iter=1000``);
* ``--spec specs/max_lift_3d.yaml``: the maximum-weight lift (box mass and duration free, dynamic strength,
  box clearance, grasp, ...) with the same node and control-point counts.

Each run is a fresh process (cold: no derivative cache), solved by ``motionspec.pipeline.solve_phase``, and
reports:

* the cold setup split (exclusive timers around the pipeline's steps, ``benchmarks/case_split.Timers``, in
  seconds of the process's CPU time, or of wall time with ``--clock wall``): initial guess, Pyomo build,
  fingerprint walk and grouping, CasADi translation of the representatives, CasADi derivatives, sparsity maps,
  the rows and the oracle check -- and the seconds from ``solve_phase``'s start to IPOPT's first iteration,
  wall and CPU;
* IPOPT's ``print_timing_statistics`` (written to a file through ``output_file``): the function, gradient,
  Jacobian and Hessian callbacks against the linear solver and the rest of IPOPT, per iteration;
* iterations, status, objective, peak RSS.

The baseline runs in the same benchmark: every ``--checkout DIR`` (another motionspec tree, e.g. the lead's
main) runs the same probe with ``PYTHONPATH=DIR``, alternating with this tree, ``--repeat`` times; the table
gives medians.  ``--nlpsol`` adds the same NLP as one CasADi SX graph solved by CasADi's own
``nlpsol('ipopt')`` (``benchmarks/lift_routes.run_nlpsol``; slow to set up at this size).
Run:  python benchmarks/spatial40.py [--checkout /work/main] [--repeat 3] [--spec specs/max_lift_3d.yaml]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "squat_3d.yaml"
NODES = 40
CONTROL_POINTS = 8
MAX_ITER = 1000  # IPOPT's limit for the probe (squat_3d's own 300 would stop it early)

# (module, attribute, part) as in benchmarks/case_split.TARGETS; attributes missing in a checkout are skipped.
TARGETS = [
    ("motionspec.pipeline", "build_problem", "initial guess"),
    ("motionspec.pipeline", "evaluate_rows", "numeric rows and costs"),
    ("motionspec.pipeline", "evaluate_costs", "numeric rows and costs"),
    ("motionspec.pipeline", "verify_phase", "oracle check"),
    ("motionspec.compile.pyomo_model", "compile_phase", "Pyomo build"),
    ("motionspec.nlp.build", "build_oracle", "fingerprint, grouping"),
    ("motionspec.nlp.build", "_representative_function", "CasADi translation"),
    ("motionspec.nlp.build", "_make_class", "CasADi derivatives"),
    ("motionspec.nlp.oracle", "Oracle._jac_pattern", "sparsity maps"),
    ("motionspec.nlp.oracle", "Oracle._hess_pattern", "sparsity maps"),
]
SETUP_PARTS = ["initial guess", "Pyomo build", "fingerprint, grouping", "CasADi translation", "CasADi derivatives",
               "sparsity maps", "numeric rows and costs", "oracle check"]

# IPOPT's print_timing_statistics lines: "name....: cpu (sys: s wall: w)".
TIMING_LINES = {
    "objective_eval": "Objective function", "objective_grad": "Objective function gradient",
    "constraints": "Equality constraints", "inequalities": "Inequality constraints",
    "eq_jacobian": "Equality constraint Jacobian", "ineq_jacobian": "Inequality constraint Jacobian",
    "hessian": "Lagrangian Hessian", "linear_solver": "LinearSystemFactorization",
    "back_solve": "LinearSystemBackSolve", "symbolic": "LinearSystemSymbolicFactorization",
    "structure": "LinearSystemStructureConverter", "scaling": "LinearSystemScaling", "total": "OverallAlgorithm",
    "evaluations": "Function Evaluations", "pd_system": "PDSystemSolverTotal",
}


def parse_timing(text: str) -> dict[str, dict[str, float]]:
    """IPOPT's timing statistics: {"cpu": {key: s}, "wall": {key: s}} by the keys of ``TIMING_LINES``."""
    out = {"cpu": {}, "wall": {}}
    for key, label in TIMING_LINES.items():
        match = re.search(rf"^\s*{re.escape(label)}\.+:\s*([\d.]+)\s*\(sys:\s*([\d.]+)\s*wall:\s*([\d.]+)\)",
                          text, re.MULTILINE)
        if match:
            out["cpu"][key], out["wall"][key] = float(match.group(1)), float(match.group(3))
    return out


def probe_task(spec: str):
    """The probe's task: ``spec`` with 40 nodes and 8 control points in its (single) phase."""
    from motionspec.spec.loader import load_spec

    task = load_spec(Path(spec))
    (phase,) = task.phases
    overrides = [f"phases.{phase}.nodes={NODES}", f"phases.{phase}.transcription.bspline.control_points={CONTROL_POINTS}",
                 f"solver.options.max_iter={MAX_ITER}"]
    return load_spec(Path(spec), overrides), phase


def _install_timers(clock: str = "cpu"):
    """Exclusive timers (``case_split.Timers``, CPU or wall ``clock``) around the TARGETS that exist in this
    checkout."""
    import importlib
    import time

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from case_split import Timers

    timers = Timers(time.process_time if clock == "cpu" else time.perf_counter)
    for module_name, attribute, part in TARGETS:
        owner = importlib.import_module(module_name)
        name = attribute
        if "." in attribute:
            cls_name, name = attribute.split(".")
            owner = getattr(owner, cls_name, None)
        if owner is not None and hasattr(owner, name):
            setattr(owner, name, timers.wrap(getattr(owner, name), part))
    return timers


def run_probe(spec: str, max_iter: int | None, clock: str = "cpu") -> dict:
    """Executed in a child process: one cold solve of the probe; returns its measurements."""
    import resource
    import time

    t = time.perf_counter()
    import casadi  # noqa: F401  heavy imports timed apart
    import cyipopt  # noqa: F401

    import motionspec.compile  # noqa: F401  (pyomo_setup before scipy, as the CLI does)
    from motionspec.pipeline import solve_phase

    task, phase = probe_task(spec)
    imports_s = time.perf_counter() - t
    timers = _install_timers(clock)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "ipopt.out"
        options = task.solver.options
        options.update({"print_timing_statistics": "yes", "output_file": str(log), "file_print_level": 3})
        if max_iter is not None:
            options["max_iter"] = max_iter
        first, first_cpu = [], []
        start, start_cpu = time.perf_counter(), time.process_time()

        def progress(_phase, event, data):
            if event == "iteration" and not first:
                first.append(time.perf_counter() - start)
                first_cpu.append(time.process_time() - start_cpu)

        outcome = solve_phase(task, phase, progress=progress, cache=None)
        total = time.perf_counter() - start
        timing = parse_timing(log.read_text(encoding="utf-8", errors="replace"))
    usage = resource.getrusage(resource.RUSAGE_SELF)
    parts = timers.take()
    from motionspec import pipeline

    oracle = next(reversed(pipeline._RECENT.values()))[0]  # the oracle just solved with
    lifted = sum(getattr(c, "lifted", None) is not None for c in oracle.classes)
    iterations = outcome.result.iterations
    import motionspec

    return {"motionspec": motionspec.__file__, "status": outcome.status.value, "iterations": iterations, "objective": outcome.result.objective,
            "n_x": outcome.problem.n_x, "n_g": len(outcome.rows.labels), "classes": outcome.n_classes, "lifted_classes": lifted,
            "imports_s": imports_s, "total_s": total, "to_first_iteration_s": first[0] if first else float("nan"),
            "to_first_iteration_cpu_s": first_cpu[0] if first_cpu else float("nan"), "clock": clock,
            "solve_s": outcome.result.solve_time_s, "parts": parts, "ipopt": timing,
            "peak_rss_mb": usage.ru_maxrss / 1024.0, "cpu_s": usage.ru_utime + usage.ru_stime}


def run_casadi(spec: str) -> dict:
    """Executed in a child process: the probe as one SX graph through ``nlpsol('ipopt')`` (lift_routes' code)."""
    import resource

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import lift_routes

    task, phase = probe_task(spec)
    r = lift_routes.run_nlpsol(task, phase)
    usage = resource.getrusage(resource.RUSAGE_SELF)
    import motionspec

    return {**r, "motionspec": motionspec.__file__, "peak_rss_mb": usage.ru_maxrss / 1024.0, "cpu_s": usage.ru_utime + usage.ru_stime}


def _child(function: str, tree: Path, *args) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import spatial40 as b; "
            f"print(json.dumps(b.{function}(*{args!r})))")
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPATH": str(tree)}
    # cwd = the tree: ``python -c`` puts the working directory first on sys.path, before PYTHONPATH
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tree)
    if out.returncode != 0:
        raise RuntimeError(f"{function} in {tree} failed:\n{out.stderr[-3000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if Path(result["motionspec"]).resolve().parents[1] != tree.resolve():
        raise RuntimeError(f"the child imported {result['motionspec']}, not the tree {tree}")
    return result


def per_iteration(r: dict, clock: str = "cpu") -> dict[str, float]:
    """Milliseconds per iteration (IPOPT's CPU or wall clock): the callbacks (function, gradient, Jacobian,
    Hessian), the linear solver (IPOPT's primal-dual system solves: MUMPS' factorizations and back-solves, which
    IPOPT does not time as "LinearSystemFactorization" for MUMPS) and the rest of IPOPT.  IPOPT evaluates
    lazily, so its algorithm phases (e.g. CheckConvergence) contain callbacks: the rest is the overall time
    minus all callbacks minus the linear solver."""
    t, n = r["ipopt"][clock], max(1, r["iterations"])
    calls = {"f+g values": t.get("objective_eval", 0) + t.get("constraints", 0) + t.get("inequalities", 0),
             "gradient": t.get("objective_grad", 0),
             "Jacobian": t.get("eq_jacobian", 0) + t.get("ineq_jacobian", 0), "Hessian": t.get("hessian", 0)}
    total = t.get("total", r["solve_s"])
    evaluations = t.get("evaluations", sum(calls.values()))
    out = {k: 1e3 * v / n for k, v in calls.items()}
    if "pd_system" in t:
        out["linear solver"] = 1e3 * t["pd_system"] / n
        out["rest of IPOPT"] = 1e3 * (total - evaluations - t["pd_system"]) / n
    else:  # an older run's JSON: IPOPT and MUMPS together
        out["IPOPT and linear solver"] = 1e3 * (total - evaluations) / n
    out["total"] = 1e3 * total / n
    return out


def _median(runs: list[dict], get) -> float:
    return statistics.median(get(r) for r in runs)


def report(name: str, runs: list[dict]) -> list[str]:
    setup = {p: _median(runs, lambda r, p=p: r["parts"].get(p, 0.0)) for p in SETUP_PARTS}
    it = {k: _median(runs, lambda r, k=k: per_iteration(r)[k]) for k in per_iteration(runs[0])}
    r0 = runs[0]
    lines = [f"## {name}: {len(runs)} run(s), {r0['n_x']} variables, {r0['n_g']} rows; statuses "
             f"{sorted({r['status'] for r in runs})}, iterations {[r['iterations'] for r in runs]}, objectives "
             f"{sorted({round(r['objective'], 8) for r in runs})}"]
    lines.append(f"setup parts in seconds of {'CPU' if r0.get('clock', 'wall') == 'cpu' else 'wall'} time")
    lines.append("| to first iteration s | CPU to first iteration s | " + " | ".join(f"{p} s" for p in SETUP_PARTS)
                 + " | solve s | total s "
                 "| iterations | ms / iteration | peak RSS MB | process CPU s |")
    lines.append("| " + " | ".join(["---"] * (len(SETUP_PARTS) + 8)) + " |")
    lines.append(f"| {_median(runs, lambda r: r['to_first_iteration_s']):.2f} "
                 f"| {_median(runs, lambda r: r.get('to_first_iteration_cpu_s', float('nan'))):.2f} | "
                 + " | ".join(f"{setup[p]:.2f}" for p in SETUP_PARTS)
                 + f" | {_median(runs, lambda r: r['solve_s']):.1f} | {_median(runs, lambda r: r['total_s']):.1f} "
                 f"| {_median(runs, lambda r: r['iterations']):.0f} | {it['total']:.0f} "
                 f"| {_median(runs, lambda r: r['peak_rss_mb']):.0f} | {_median(runs, lambda r: r['cpu_s']):.1f} |")
    lines.append("per iteration (ms of CPU, IPOPT's timing statistics): "
                 + ", ".join(f"{k} {v:.1f}" for k, v in it.items()))
    wall = {k: _median(runs, lambda r, k=k: per_iteration(r, "wall")[k]) for k in it}
    lines.append("per iteration (ms of wall time): " + ", ".join(f"{k} {v:.1f}" for k, v in wall.items()))
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default=str(SPEC), help="a single-phase spec on spatial-40dof (default squat_3d)")
    parser.add_argument("--checkout", action="append", default=[], help="another motionspec tree as baseline")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--max-iter", type=int, default=None, help="cap IPOPT's iterations (per-iteration cost only)")
    parser.add_argument("--nlpsol", action="store_true", help="also CasADi's nlpsol('ipopt') on one SX graph")
    parser.add_argument("--clock", choices=["cpu", "wall"], default="cpu", help="the setup parts' clock")
    args = parser.parse_args(argv)
    spec = str(Path(args.spec).resolve())
    trees = [ROOT] + [Path(c).resolve() for c in args.checkout]
    runs: dict[str, list[dict]] = {str(t): [] for t in trees}
    load = [os.getloadavg()[0]]
    for round_ in range(args.repeat):
        for tree in trees if round_ % 2 == 0 else trees[::-1]:
            r = _child("run_probe", tree, spec, args.max_iter, args.clock)
            runs[str(tree)].append(r)
            print(f"round {round_ + 1} {tree}: {r['status']} {r['iterations']} its, total {r['total_s']:.1f} s, "
                  f"first iteration at {r['to_first_iteration_s']:.1f} s ({r['to_first_iteration_cpu_s']:.1f} s CPU), "
                  f"{per_iteration(r)['total']:.0f} ms/it (Hessian {per_iteration(r)['Hessian']:.0f})", flush=True)
            load.append(os.getloadavg()[0])
    casadi = _child("run_casadi", ROOT, spec) if args.nlpsol else None
    print(f"\nspec {spec}, {NODES} nodes, {CONTROL_POINTS} control points; 1-minute load average "
          f"{min(load):.1f}-{max(load):.1f}")
    for tree in trees:
        print("\n".join(report(tree, runs[str(tree)])))
    if casadi is not None:
        print(f"## CasADi nlpsol('ipopt'), one SX graph: {casadi['status']}, {casadi['iterations']} its, guess+graph "
              f"{casadi['end_to_end_s'] - casadi['derivative_setup_s'] - casadi['solve_s']:.1f} s, nlpsol setup "
              f"{casadi['derivative_setup_s']:.1f} s, solve {casadi['solve_s']:.1f} s "
              f"({1e3 * casadi['solve_s'] / max(1, casadi['iterations']):.0f} ms/it), RSS {casadi['peak_rss_mb']:.0f} MB")
    print(json.dumps({"runs": runs, "casadi": casadi, "load": load}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
