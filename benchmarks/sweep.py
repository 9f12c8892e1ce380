"""Benchmark: cases per minute of the bundled 11-weight MOO sweep and of a subject sweep on the study executors (issue 15).

Runs ``specs/lift_2d_moo.yaml``'s sweep (11 cases plus its 2 anchors, 13 solves) into a fresh folder
with, in turn, 1 and 2 persistent local workers and a 2-worker Dask ``LocalCluster`` (processes, one
thread each), the front check off so that every configuration solves the same 13 problems; then once
more with 2 local workers and the front check on (its re-solves counted).  The derivative cache is the
user's (warm after the first run), as in everyday use.

Per configuration: wall time, solves per minute, and per solve the mean time inside the worker
(``wall_time_s``: spec read, solve, results written) against the solver's own time (``solve_s``); the
difference is the per-case overhead of a persistent worker.  The load average is printed: on a shared
machine it moves every number.

The subject sweep (``--subjects N``, default 100; 0 skips it): ``specs/lift_2d.yaml`` for N random
subjects of the ANSUR II population (``population: {sample: N, seed: 1}``, women and men in equal
numbers), with 1 and 2 local workers and, unless ``--skip-dask``, the 2-worker LocalCluster.
``--split``: every solve runs through ``benchmarks/case_split.timed_run_case``, which times the steps of
a case inside the worker (spec, pint, IK, build, derivatives or cache load, solve, result files,
plausibility, ergonomics, table row); the mean seconds per solve of each step are printed per
configuration (local executor only; the timers add about a microsecond per wrapped call).
Run:  python benchmarks/sweep.py [--skip-dask] [--skip-moo] [--subjects N] [--split]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "lift_2d_moo.yaml"
LIFT = ROOT / "specs" / "lift_2d.yaml"


def cases():
    from motionspec.spec.loader import load_spec
    from motionspec.sweep import build_cases

    section = load_spec(SPEC).sweep
    return build_cases(section.set_options(), section.couple_options())


def subject_cases(n: int, seed: int = 1):
    """``n`` random subjects of the ANSUR II population, for the 2D lift."""
    from motionspec.spec.models import PopulationSpec
    from motionspec.sweep import build_cases

    return build_cases([], [], population=PopulationSpec(sample=n, seed=seed))


def measure(name: str, executor, workers: int, front: bool = False, spec: Path = SPEC, case_list=None,
            split: bool = False) -> dict:
    from motionspec.study.runner import read_row
    from motionspec.sweep import run_sweep

    fn = None
    if split:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from case_split import timed_run_case as fn

    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        out = Path(tmp) / "s"
        load = os.getloadavg()[0]
        t = time.perf_counter()
        rows = run_sweep(str(spec), case_list if case_list is not None else cases(), out, workers=workers,
                         executor=executor, front=front, fn=fn)
        wall = time.perf_counter() - t
        solves = [read_row(p) for p in (out / "cases").iterdir()]
        resolved = sum(1 for r in rows if r.get("front") == "resolved")
        dominated = sum(1 for r in rows if r.get("front") == "dominated")
        n_resolves = sum(int(r.get("resolves") or 0) for r in rows)
    inside = [r["wall_time_s"] for r in solves]
    parts = sorted({k for r in solves for k in r if k.startswith("split.")})
    splits = {k[len("split."):]: statistics.mean(float(r.get(k) or 0.0) for r in solves) for k in parts}
    warm = [r for r in solves if r.get("derivative_cache") == "memory"]
    warm_splits = {k[len("split."):]: statistics.mean(float(r.get(k) or 0.0) for r in warm) for k in parts} if warm else {}
    caches = {}
    for r in solves:
        caches[r.get("derivative_cache")] = caches.get(r.get("derivative_cache"), 0) + 1
    solve = [r["solve_s"] for r in solves]
    n = len(solves) + n_resolves
    return {"name": name, "wall_s": wall, "solves": n, "per_min": 60 * n / wall, "inside_s": statistics.mean(inside),
            "solve_s": statistics.mean(solve), "load": load, "resolved": resolved, "dominated": dominated,
            "statuses": sorted({r["status"] for r in rows}), "split": splits, "warm_split": warm_splits,
            "caches": caches}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-dask", action="store_true")
    parser.add_argument("--skip-moo", action="store_true", help="Leave out the 11-weight MOO sweep.")
    parser.add_argument("--subjects", type=int, default=100, help="Subjects of the lift sweep (0: none).")
    parser.add_argument("--split", action="store_true", help="Time the steps of every solve (local executor).")
    parser.add_argument("--one-worker", action="store_true", help="Only the 1-worker local configuration.")
    args = parser.parse_args()
    from motionspec.sweep import make_executor

    groups = []
    if not args.skip_moo:
        groups.append(("MOO sweep", SPEC, None, True))
    if args.subjects:
        groups.append((f"{args.subjects}-subject lift", LIFT, subject_cases(args.subjects), False))
    for title, spec, case_list, with_front in groups:
        # The parent's one-time imports (Pyomo, CasADi, the pipeline: what run_sweep preloads before it forks)
        # on a warm-up sweep, so that the first configuration timed does not pay them alone.
        measure("local, 1 worker (warm-up)", make_executor("local", {"workers": 1}), 1, spec=spec,
                case_list=(case_list or cases())[:1])
        results = [measure("local, 1 worker", make_executor("local", {"workers": 1}), 1, spec=spec, case_list=case_list,
                           split=args.split)]
        if not args.one_worker:
            results.append(measure("local, 2 workers", make_executor("local", {"workers": 2}), 2, spec=spec,
                                   case_list=case_list, split=args.split))
        if not args.skip_dask and not args.one_worker:
            from distributed import LocalCluster

            with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
                executor = make_executor("dask", {"scheduler": cluster.scheduler_address})
                warm_up = (case_list or cases())[:4]  # the workers' first imports, not the whole sweep again
                measure("dask LocalCluster, 2 workers (warm-up)", executor, 2, spec=spec, case_list=warm_up)
                results.append(measure("dask LocalCluster, 2 workers", executor, 2, spec=spec, case_list=case_list))
        if with_front and not args.one_worker:
            results.append(measure("local, 2 workers, front check", make_executor("local", {"workers": 2}), 2,
                                   front=True))
        report(title, results)


def report(title: str, results: list[dict]) -> None:
    print(f"\n{title}")
    print(f"{'configuration':38} {'solves':>6} {'wall s':>7} {'per min':>7} {'in worker s':>11} {'solve s':>7} "
          f"{'overhead':>8} {'load':>5}  status, front")
    for r in results:
        overhead = (r["inside_s"] - r["solve_s"]) / r["solve_s"]
        print(f"{r['name']:38} {r['solves']:6d} {r['wall_s']:7.1f} {r['per_min']:7.1f} {r['inside_s']:11.2f} "
              f"{r['solve_s']:7.2f} {overhead:8.0%} {r['load']:5.1f}  {','.join(r['statuses'])}, "
              f"{r['resolved']} resolved, {r['dominated']} dominated")
    for r in results:
        for which, split in (("every solve", r["split"]), ("solves with the oracle in memory", r["warm_split"])):
            if not split:
                continue
            print(f"\n{r['name']}: mean seconds per solve in the worker, {which} (derivative cache: {r['caches']})")
            total = split.get("total", 0.0)
            solve = split.get("solve (IPOPT)", 0.0)
            for part, seconds in sorted(split.items(), key=lambda item: -item[1]):
                if part != "total":
                    print(f"  {part:42} {seconds:7.3f} s {seconds / total:6.1%} of the case "
                          f"{seconds / solve if solve else float('nan'):6.1%} of the solve")
            print(f"  {'total':42} {total:7.3f} s; overhead (total - solve) / solve = {(total - solve) / solve:.1%}")
    base = results[0]["per_min"]
    for r in results[1:]:
        speedup = r["per_min"] / base
        print(f"scaling against 1 local worker: {r['name']}: {speedup:.2f}x, efficiency {speedup / 2:.0%} of the ideal 2x")


if __name__ == "__main__":
    sys.exit(main())
