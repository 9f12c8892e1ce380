"""Benchmark: whole-process CPU and wall time of the commands a user types, against the import baseline.

    python benchmarks/process_times.py [--runs 7] [--spec specs/lift_2d.yaml] [--checkout DIR ...] [--json]

Each case is a fresh child process (``python -m motionspec ...`` with this checkout, or each
``--checkout``, first on ``PYTHONPATH``); the cases run one after the other in every round (so a
change of machine load hits them alike; with several checkouts, e.g. main and a branch, all of them
in every round) and the table shows the median over ``--runs`` rounds of

* **CPU**: the child's user + system time from ``os.wait4`` (interpreter start included);
* **wall**: time from starting the child to reaping it.

The cases:

* ``baseline``: ``python -c "import numpy, casadi, cyipopt"`` — what any CasADi + IPOPT script
  pays before it does anything (cyipopt imports scipy.optimize for its scipy interface);
* ``baseline + pint``: the same and ``pint.UnitRegistry()`` — the unit registry every spec with units
  needs (pint's import and the parse of its definitions; pint also imports dask when dask is installed,
  as with motionspec's ``dask`` and ``test`` extras): how much of "ours" is that dependency;
* ``--help``: ``motionspec --help``;
* ``solve, no cache``: ``motionspec solve SPEC --no-cache`` (build, translate, differentiate,
  solve, write the results);
* ``solve, cold``: the same with an empty derivative cache directory (``MOTIONSPEC_CACHE_DIR``),
  so the entry is also stored;
* ``solve, warm``: the same with the entry already in the cache (filled once before the rounds).

"x baseline" is CPU over the baseline's CPU; "ours" is CPU minus the baseline's: what is left
that is not the unavoidable libraries' import ("ours, paired": the median over the rounds of each
round's difference to that round's baseline, less sensitive to the machine's load drifting).  For
the solves the table also lists the IPOPT iterations, the objective and the cache status read from
each run's ``summary.json``, and the benchmark fails (exit 1) if they differ between runs or
checkouts, or a command fails.

The children run with compiled bytecode, as an installed package does: ``PYTHONDONTWRITEBYTECODE``
is dropped and ``PYTHONPYCACHEPREFIX`` points into the benchmark's temporary directory (nothing is
written into a checkout), and the cache-filling solve before the rounds (a cold solve) compiles
every module the cases import.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE_CODE = "import numpy, casadi, cyipopt"
PINT_CODE = BASELINE_CODE + ", pint; pint.UnitRegistry()"


def run_child(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(CPU user + system, wall) seconds of one child process; raises if it fails.

    The child runs in the temporary directory, so the current directory (first on ``sys.path`` for
    ``-c`` and ``-m``) never shadows the checkout on ``PYTHONPATH``.
    """
    start = time.perf_counter()
    child = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             cwd=tempfile.gettempdir())
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    stderr = child.stderr.read().decode(errors="replace")
    child.stderr.close()
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited with {child.returncode}:\n{stderr[-2000:]}")
    return usage.ru_utime + usage.ru_stime, wall


def cases(spec: Path) -> list[tuple[str, list[str], str | None]]:
    """(name, argv after ``python``, cache setting) per case; the cache setting is None, 'off', 'cold' or 'warm'."""
    solve = ["-m", "motionspec", "solve", str(spec), "--quiet", "--overwrite"]
    return [
        ("--help", ["-m", "motionspec", "--help"], None),
        ("solve, no cache", [*solve, "--no-cache"], "off"),
        ("solve, cold", solve, "cold"),
        ("solve, warm", solve, "warm"),
    ]


def summary_of(out: Path) -> dict:
    s = json.loads((out / "summary.json").read_text())
    return {"status": s["status"],
            "iterations": [p["iterations"] for p in s["phases"]],
            "objective": [p["objective"] for p in s["phases"]],
            "cache": sorted({p["derivative_cache"] for p in s["phases"]})}


def checkout_env(checkout: Path, pycache: Path) -> dict[str, str]:
    """The environment of a child that imports ``checkout``'s motionspec (checked), with bytecode kept in ``pycache``."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore", "PYTHONPYCACHEPREFIX": str(pycache),
           "PYTHONPATH": os.pathsep.join([str(checkout), *filter(None, [os.environ.get("PYTHONPATH")])])}
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    where = subprocess.run([sys.executable, "-c", "import motionspec; print(motionspec.__file__)"], env=env,
                           capture_output=True, text=True, check=True, cwd=tempfile.gettempdir()).stdout.strip()
    if not Path(where).resolve().is_relative_to(checkout):
        raise RuntimeError(f"the children import motionspec from {where}, not from {checkout}")
    return env


def measure(spec: Path, runs: int, checkouts: list[Path]) -> tuple[dict[str, dict], bool]:
    """Every case of every checkout once per round (the baseline first); medians per (checkout, case)."""
    references = {"baseline": BASELINE_CODE, "baseline + pint": PINT_CODE}
    results: dict[str, dict] = {name: {"cpu": [], "wall": [], "runs": []} for name in references}
    table = cases(spec)
    ok = True
    with tempfile.TemporaryDirectory(prefix="motionspec-bench-") as tmp:
        work = Path(tmp)
        envs = {c: checkout_env(c, work / "pycache") for c in checkouts}
        for n, checkout in enumerate(checkouts):
            fill = next(c for c in table if c[2] == "warm")
            run_child([sys.executable, *fill[1], "-o", str(work / "fill")],
                      {**envs[checkout], "MOTIONSPEC_CACHE_DIR": str(work / f"cache-warm-{n}")})
            for name, _, _ in table:
                results[label(checkout, name, checkouts)] = {"cpu": [], "wall": [], "runs": []}
        for i in range(runs):
            for name, code in references.items():
                cpu, wall = run_child([sys.executable, "-c", code], envs[checkouts[0]])
                results[name]["cpu"].append(cpu)
                results[name]["wall"].append(wall)
            for n, checkout in enumerate(checkouts):
                for name, argv, cache in table:
                    child_env = dict(envs[checkout])
                    extra: list[str] = []
                    out = work / f"out-{i}-{n}-{cache}"
                    cold_dir = work / f"cache-cold-{i}-{n}"
                    if cache is not None:
                        extra = ["-o", str(out)]
                        child_env["MOTIONSPEC_CACHE_DIR"] = str(work / f"cache-warm-{n}" if cache == "warm" else cold_dir)
                    cpu, wall = run_child([sys.executable, *argv, *extra], child_env)
                    r = results[label(checkout, name, checkouts)]
                    r["cpu"].append(cpu)
                    r["wall"].append(wall)
                    if cache is not None:
                        r["runs"].append(summary_of(out))
                        shutil.rmtree(out)
                        shutil.rmtree(cold_dir, ignore_errors=True)
            print(f"round {i + 1}/{runs}: " + ", ".join(f"{n} {r['cpu'][-1]:.2f}" for n, r in results.items()),
                  file=sys.stderr, flush=True)
    for name, r in results.items():
        r["cpu_s"] = statistics.median(r["cpu"])
        r["wall_s"] = statistics.median(r["wall"])
        r["paired_s"] = statistics.median(c - b for c, b in zip(r["cpu"], results["baseline"]["cpu"]))
        distinct = {json.dumps({k: v for k, v in run.items() if k != "cache"}) for run in r["runs"]}
        if len(distinct) > 1:
            print(f"{name}: the runs differ: {sorted(distinct)}", file=sys.stderr)
            ok = False
    solved = {json.dumps({k: v for k, v in r["runs"][0].items() if k != "cache"}) for r in results.values() if r["runs"]}
    if len(solved) > 1:
        print(f"the checkouts' solutions differ: {sorted(solved)}", file=sys.stderr)
        ok = False
    return results, ok


def label(checkout: Path, name: str, checkouts: list[Path]) -> str:
    return name if len(checkouts) == 1 else f"{checkout.name}: {name}"


def print_table(results: dict[str, dict], runs: int) -> None:
    base = results["baseline"]["cpu_s"]
    print(f"median of {runs} rounds; baseline: python -c {BASELINE_CODE!r}")
    print("| case | CPU s | wall s | x baseline | ours (CPU - baseline) s | ours, paired s | iterations | objective "
          "| cache |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, r in results.items():
        run = r["runs"][0] if r["runs"] else None
        extra = (f"{', '.join(map(str, run['iterations']))} | {', '.join(f'{v!r}' for v in run['objective'])} | "
                 f"{', '.join(run['cache'])}") if run else "| |"
        print(f"| {name} | {r['cpu_s']:.2f} | {r['wall_s']:.2f} | {r['cpu_s'] / base:.2f} | "
              f"{r['cpu_s'] - base:+.2f} | {r['paired_s']:+.2f} | {extra} |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="rounds; every case runs once per round")
    parser.add_argument("--spec", type=Path, default=ROOT / "specs" / "lift_2d.yaml")
    parser.add_argument("--checkout", type=Path, action="append",
                        help="measure the motionspec of this checkout (repeatable: every checkout runs in every "
                             "round, e.g. main against a branch); default: this one")
    parser.add_argument("--json", action="store_true", help="also print every measurement as JSON")
    args = parser.parse_args(argv)
    checkouts = [c.resolve() for c in args.checkout or [ROOT]]
    load_before = os.getloadavg()[0]
    results, ok = measure(args.spec.resolve(), args.runs, checkouts)
    print(f"load average (1 min) before {load_before:.2f}, after {os.getloadavg()[0]:.2f}")
    print_table(results, args.runs)
    if args.json:
        print(json.dumps(results))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
