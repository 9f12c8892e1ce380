"""Benchmark: the paper-002 lift (five-link, Hermite, effort + load jerk) by IPOPT and by scipy-slsqp,
and the 11-case weight sweep with 1 and 2 worker processes.

Run:  python benchmarks/moo.py
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "lift_2d_moo.yaml"


def solve(solver: str, scales: dict | None = None) -> dict:
    """Child process: one MOO solve, timed after the imports.

    Without ``scales`` the route solves its own anchors first (the pipeline a user runs); with them
    the weighted sum is normalized by those fixed scales, so both routes solve the same problem.
    """
    import casadi  # noqa: F401
    import cyipopt  # noqa: F401
    import pyomo.environ  # noqa: F401
    import scipy.optimize  # noqa: F401

    from motionspec.compile import pyomo_model  # noqa: F401
    from motionspec.nlp import build  # noqa: F401
    from motionspec.pipeline import solve_phase
    from motionspec.spec.loader import load_spec

    overrides = [f"solver.name={solver}"]
    if scales is not None:
        overrides.append(f"objective.weighted_sum.normalize={json.dumps(scales)}")
    task = load_spec(SPEC, overrides)
    start = time.perf_counter()
    outcome = solve_phase(task, "lift")
    anchors = outcome.extra.get("anchors")
    return {"solver": solver, "status": outcome.status.value, "objective": outcome.result.objective,
            "anchors": anchors, "max_violation": float(outcome.rows.violations().max(initial=0.0)),
            "iterations": outcome.result.iterations, "end_to_end_s": time.perf_counter() - start,
            "solve_s": outcome.timings["solve_s"],
            "costs": {k: v["value"] for k, v in outcome.costs.items()}}


def _child(solver: str, scales: dict | None = None) -> dict:
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT / 'benchmarks')!r}); import moo as b; "
            f"print(json.dumps(b.solve({solver!r}, {scales!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def sweep(workers: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "motionspec", "sweep", str(SPEC), "-o", out, "--workers", str(workers),
                        "--set", "objective.weighted_sum.terms.effort=0:0.1:1", "--couple", "load_jerk=1-effort"],
                       check=True, capture_output=True)
        return time.perf_counter() - start


def _line(r: dict, what: str) -> str:
    return (f"{r['solver']:<12} {r['status']:<10} objective {r['objective']:.6g}  iterations {r['iterations']:>4}  "
            f"max violation {r['max_violation']:.1e}  solve {r['solve_s']:.2f} s  end to end ({what}) "
            f"{r['end_to_end_s']:.2f} s")


def main() -> int:
    ipopt, slsqp = _child("ipopt"), _child("scipy-slsqp")
    print("each route with its own anchors:")
    for r in (ipopt, slsqp):
        print("  " + _line(r, "with the two anchor solves"))
        print(f"  {'':<12} anchors {json.dumps(r['anchors'] and r['anchors']['status'])}")
    print(f"  speed-up of ipopt over scipy-slsqp: {slsqp['end_to_end_s'] / ipopt['end_to_end_s']:.1f}x")
    mins, maxs = ipopt["anchors"]["min"], ipopt["anchors"]["max"]
    scales = {t: maxs[t] - mins[t] for t in mins}
    same = [_child("ipopt", scales), _child("scipy-slsqp", scales)]
    print("the same weighted problem (IPOPT's anchor spans as fixed scales):")
    for r in same:
        print("  " + _line(r, "one solve"))
    a, b = same
    print(f"  speed-up {b['end_to_end_s'] / a['end_to_end_s']:.1f}x; objective difference "
          f"{abs(a['objective'] - b['objective']) / abs(a['objective']):.2%}")
    one, two = sweep(1), sweep(2)
    print(f"11-case sweep: {one:.1f} s with 1 worker, {two:.1f} s with 2 workers ({one / two:.2f}x)")
    print(json.dumps({"ipopt": ipopt, "slsqp": slsqp, "same_problem": same, "sweep_1_worker_s": one,
                      "sweep_2_workers_s": two}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
