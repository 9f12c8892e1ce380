"""Benchmark: the 3D maximum-weight lift (paper 001; specs/max_lift_3d.yaml), end to end.

Each route runs in a fresh process (``motionspec solve`` as a user runs it, result files written):

* cold: no derivative cache (everything built and differentiated);
* warm: the cache the cold run filled (no Pyomo model, derivative functions and initial guess loaded);
* baseline: ``python -c "import numpy, casadi, cyipopt"`` -- what any CasADi/IPOPT program pays first;
* with ``--nodes N ...``: cold runs with other node counts (accuracy vs time);
* with ``--lbfgs``: cold, IPOPT's limited-memory Hessian instead of the exact one (max_iter 1000).

Prints per route: wall and CPU seconds (user + system of the process), peak resident memory, the
phase's split (initial guess, build, derivative setup, solve), iterations, W and T, and the ratios
against the issue's 20 s target and the paper's 7.8 min (SNOPT).  Run:
    python benchmarks/max_lift_3d.py [--nodes 9 17] [--lbfgs]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "max_lift_3d.yaml"
TARGET_S = 20.0
PAPER_S = 7.8 * 60


# Runs a module as ``python -m`` would, then writes its own peak RSS (kB) to the file named by argv[1].
WRAPPER = ("import resource, runpy, sys\n"
           "out = sys.argv.pop(1); sys.argv[0] = sys.argv[1]; module = sys.argv.pop(1)\n"
           "try:\n    runpy.run_module(module, run_name='__main__', alter_sys=True)\n"
           "finally:\n    open(out, 'w').write(str(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss))\n")


def measured(command: list[str], env: dict) -> dict:
    """Wall, CPU (user + sys) and peak RSS of one child process (``command``: a module and its arguments)."""
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as rss:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        # in ROOT: ``python -c`` puts the working directory first on sys.path, so this tree's motionspec is
        # measured (with its own spec), whatever directory the benchmark is started from
        done = subprocess.run([sys.executable, "-c", WRAPPER, rss.name, *command], capture_output=True, text=True,
                              env=env, cwd=ROOT)
        wall = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        peak_kb = float(rss.read() or 0.0)
    if done.returncode not in (0, 3):
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "peak_rss_mb": peak_kb / 1024.0, "exit": done.returncode}


def solve(out: Path, cache: str | None, overrides: list[str]) -> dict:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    command = ["motionspec", "solve", str(SPEC), "-o", str(out), "--quiet"]
    if cache is None:
        command.append("--no-cache")
    else:
        env["MOTIONSPEC_CACHE_DIR"] = cache
    for item in overrides:
        command += ["--set", item]
    run = measured(command, env)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    phase = summary["phases"][0]
    run.update(status=phase["status"], iterations=phase["iterations"], W_N=phase.get("load_weight_N"),
               T_s=phase.get("duration_s"), objective=phase.get("objective"), n_x=phase["n_variables"],
               n_g=phase["n_constraints"], **{k: v for k, v in phase["wall_time_s"].items()})
    return run


def baseline() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        module = Path(tmp) / "imports_only.py"
        module.write_text("import numpy, casadi, cyipopt\n", encoding="utf-8")
        return measured(["imports_only"], {**os.environ, "PYTHONPATH": tmp})


def line(name: str, r: dict) -> str:
    split = " ".join(f"{k} {r.get(k, 0.0):.2f}" for k in ("initial_guess", "build", "derivative_setup", "solve"))
    return (f"{name:<22} {r['status']:<9} wall {r['wall_s']:6.1f} s  cpu {r['cpu_s']:6.1f} s  "
            f"rss {r['peak_rss_mb']:6.0f} MB  its {r['iterations']:4d}  W {r['W_N'] or 0:7.1f} N  "
            f"T {r['T_s'] or 0:5.3f} s  [{split}]  vars {r['n_x']} rows {r['n_g']}  "
            f"x target {r['wall_s'] / TARGET_S:4.2f}  x paper {r['wall_s'] / PAPER_S:5.3f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, nargs="*", default=[], help="also solve cold with these node counts")
    parser.add_argument("--lbfgs", action="store_true", help="also solve cold with the limited-memory Hessian")
    args = parser.parse_args(argv)
    report = {"baseline": baseline()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cache = str(tmp / "cache")
        report["cold"] = solve(tmp / "cold", cache, [])
        report["warm"] = solve(tmp / "warm", cache, [])
        for n in args.nodes:
            report[f"nodes_{n}"] = solve(tmp / f"n{n}", None, [f"phases.lift.nodes={n}"])
        if args.lbfgs:
            report["lbfgs"] = solve(tmp / "lbfgs", None, ["solver.options.hessian_approximation=limited-memory"])
    b = report["baseline"]
    print(f"baseline (import numpy, casadi, cyipopt): wall {b['wall_s']:.2f} s, cpu {b['cpu_s']:.2f} s, "
          f"rss {b['peak_rss_mb']:.0f} MB;  load average {os.getloadavg()[0]:.2f}")
    for name, r in report.items():
        if name != "baseline":
            print(line(name, r))
    print(f"warm / cold (wall): {report['warm']['wall_s'] / report['cold']['wall_s']:.2f}")
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
