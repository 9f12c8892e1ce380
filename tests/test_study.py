"""Studies (issue 15): content-addressed cases, resume after SIGKILL (parent or worker), failed cases retried
only on request, the local and Dask executors, the aggregate table, warm starts.

Most tests run a fake job function (a few milliseconds, or a sleep) through the real study machinery;
the real solves are 2-3 cases of ``specs/lift_2d.yaml`` (about 2 s each).  The weighted-sum front check
on the bundled MOO sweep is tested in ``tests/test_moo.py`` (the 11-case sweep it already runs).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import SPECS

LIFT = SPECS / "lift_2d.yaml"

# A job function for the tests, in a module of its own so that a driver process, the test process and
# Dask's workers all import the same code.  FAKE_DELAY_S sets how long a case "solves"; a case whose
# label is in FAKE_KILL kills its own process on its first attempt (a marker file remembers it).
FAKE = r'''
import os, signal, time
from pathlib import Path
from motionspec.study.case import write_row

def fake_case(job):
    out = Path(job.directory)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"attempt.{os.getpid()}.{time.monotonic_ns()}").touch()
    kill = os.environ.get("FAKE_KILL", "").split(",")
    marker = out.parent.parent / f"killed.{job.label}"
    if job.label in kill and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    if job.label in os.environ.get("FAKE_FAIL", "").split(","):
        row = {"case": job.label, "key": job.key, **job.values, "status": "failed", "error": "ValueError: fake"}
    else:
        time.sleep(float(os.environ.get("FAKE_DELAY_S", "0")))
        (out / f"completed.{os.getpid()}.{time.monotonic_ns()}").touch()
        row = {"case": job.label, "key": job.key, **job.values, "status": "optimal", "objective": 1.0}
    write_row(out, row)
    return row
'''


@pytest.fixture
def fake(tmp_path, monkeypatch):
    (tmp_path / "fake_jobs.py").write_text(FAKE)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    import fake_jobs

    return fake_jobs.fake_case


def _cases(n: int):
    from motionspec.sweep import Case

    return [Case(f"case{i:03d}", {"phases.lift.nodes": float(15 + i)}, [f"phases.lift.nodes={15 + i}"])
            for i in range(n)]


def _events(out: Path) -> list[dict]:
    from motionspec.results.io import read_json_lines

    return read_json_lines(out / "journal.jsonl")


def _solved(out: Path) -> dict[str, int]:
    """Case label -> how many solves of it ran to the end, over every run (the fake job's 'completed' files;
    a solve cut off by a kill leaves only its 'attempt' file)."""
    counts: dict[str, int] = {}
    for folder in (out / "cases").iterdir():
        label = json.loads((folder / "case.json").read_text())["case"]
        counts[label] = len(list(folder.glob("completed.*")))
    return counts


def _told(job):
    """A job function that solves nothing and says whether the worker was told to store derivatives."""
    from motionspec.study.case import write_row

    row = {"case": job.label, "key": job.key, **job.values, "status": "optimal", "objective": 1.0,
           "store": job.store_derivatives}
    write_row(Path(job.directory), row)
    return row


# ------------------------------------------------------------------ identity
def test_a_case_stores_derivatives_only_when_another_case_shares_its_structure(tmp_path):
    from motionspec.sweep import Case, run_sweep

    # the subjects of the 2D lift share one structure (its subject is NLP parameters: nlp.subject); so do
    # the solver options (no part of the NLP); a node count of its own shares nothing
    cases = [Case("tall", {"skeleton.subject.stature": 1.8}, ["skeleton.subject.stature=1.8 m"]),
             Case("short", {"skeleton.subject.stature": 1.6}, ["skeleton.subject.stature=1.6 m"]),
             Case("tol6", {"solver.options.tol": 1e-6}, ["solver.options.tol=1e-6"]),
             Case("tol7", {"solver.options.tol": 1e-7}, ["solver.options.tol=1e-7"]),
             Case("nodes", {"phases.lift.nodes": 15}, ["phases.lift.nodes=15"])]
    rows = run_sweep(str(LIFT), cases, tmp_path / "s", workers=1, fn=_told, front=False)
    assert {r["case"]: r["store"] for r in rows} == {"tall": True, "short": True, "tol6": True, "tol7": True,
                                                     "nodes": False}


def test_a_case_is_named_by_its_resolved_spec():
    from motionspec.spec.loader import load_spec
    from motionspec.study.keys import case_key

    def key(*overrides):
        return case_key(load_spec(LIFT, list(overrides)))

    assert key("phases.lift.nodes=21") == key()  # the spec's own value: the same case
    assert key("skeleton.subject.stature=1.75 m") == key("skeleton.subject.stature=175 cm")
    assert key("phases.lift.nodes=25") != key()
    assert key("sweep.workers=3") == key()  # the sweep section says which cases, not what a case is
    assert len(key()) == 16 and int(key(), 16) >= 0


# ------------------------------------------------------------------ resume, exactly once
def test_a_worker_killed_mid_sweep_is_replaced_and_every_case_is_solved_once(tmp_path, fake, monkeypatch):
    from motionspec.sweep import run_sweep

    monkeypatch.setenv("FAKE_KILL", "case002")
    out = tmp_path / "s"
    rows = run_sweep(str(LIFT), _cases(5), out, workers=2, fn=fake)
    assert [r["status"] for r in rows] == ["optimal"] * 5
    assert (tmp_path / "s" / "killed.case002").exists()  # the worker did die
    assert _solved(out) == {f"case{i:03d}": 1 for i in range(5)}
    attempts = {r["case"]: len(list((out / "cases" / r["key"]).glob("attempt.*"))) for r in rows}
    assert attempts == {"case000": 1, "case001": 1, "case002": 2, "case003": 1, "case004": 1}  # the lost job again


DRIVER = r"""
import sys
from pathlib import Path
import fake_jobs
import motionspec.sweep as sweep

cases = [sweep.Case(f"case{i:03d}", {"phases.lift.nodes": float(15 + i)}, [f"phases.lift.nodes={15 + i}"])
         for i in range(6)]
sweep.run_sweep(sys.argv[1], cases, Path(sys.argv[2]), workers=2, fn=fake_jobs.fake_case)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers die with their parent via prctl")
def test_a_sweep_whose_parent_is_killed_resumes_and_solves_every_case_once(tmp_path, fake, monkeypatch):
    from motionspec.sweep import run_sweep

    out = tmp_path / "s"
    (tmp_path / "driver.py").write_text(DRIVER)
    env = {**os.environ, "FAKE_DELAY_S": "0.4"}
    proc = subprocess.Popen([sys.executable, str(tmp_path / "driver.py"), str(LIFT), str(out)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60
    while len(list(out.glob("cases/*/case.json"))) < 2:
        assert proc.poll() is None and time.monotonic() < deadline, proc.stdout.read()
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    finished = [json.loads(p.read_text())["case"] for p in out.glob("cases/*/case.json")]
    assert 2 <= len(finished) < 6
    time.sleep(0.5)  # the workers get SIGTERM from the kernel when their parent dies
    monkeypatch.setenv("FAKE_DELAY_S", "0")
    rows = run_sweep(str(LIFT), _cases(6), out, workers=2, fn=fake)
    assert [r["status"] for r in rows] == ["optimal"] * 6
    assert _solved(out) == {f"case{i:03d}": 1 for i in range(6)}  # finished cases were not solved again


def test_failed_cases_are_recorded_and_retried_only_on_request(tmp_path, fake, monkeypatch):
    from motionspec.sweep import run_sweep

    out = tmp_path / "s"
    monkeypatch.setenv("FAKE_FAIL", "case001")
    rows = run_sweep(str(LIFT), _cases(3), out, workers=1, fn=fake)
    assert [r["status"] for r in rows] == ["optimal", "failed", "optimal"] and rows[1]["error"] == "ValueError: fake"
    assert _solved(out) == {"case000": 1, "case001": 0, "case002": 1}
    again = run_sweep(str(LIFT), _cases(3), out, workers=1, fn=fake)
    assert again[1]["status"] == "failed" and len(_events(out)) == 6  # nothing ran
    monkeypatch.setenv("FAKE_FAIL", "")
    retried = run_sweep(str(LIFT), _cases(3), out, workers=1, fn=fake, retry_failed=True)
    assert [r["status"] for r in retried] == ["optimal"] * 3
    assert _solved(out) == {"case000": 1, "case001": 1, "case002": 1}
    assert [e["case"] for e in _events(out)[6:]] == ["case001", "case001"]  # only the failed case ran


# ------------------------------------------------------------------ real solves: table, warm start
def test_a_local_sweep_writes_the_aggregate_table_and_warm_starts_from_the_nearest_case(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    from motionspec.sweep import build_cases, run_sweep

    cases = build_cases(["load.mass=4,5,6"], [])
    rows = run_sweep(str(LIFT), cases, tmp_path / "s", workers=1, warm_start=True)
    assert [r["status"] for r in rows] == ["optimal"] * 3
    assert "warm_start" not in rows[0] and rows[1]["warm_start"] == "case000" and rows[2]["warm_start"] == "case001"
    table = pd.read_parquet(tmp_path / "s" / "sweep.parquet")
    csv = pd.read_csv(tmp_path / "s" / "sweep.csv")
    assert list(table["case"]) == list(csv["case"]) == ["case000", "case001", "case002"]
    for column in ("load.mass", "status", "objective", "iterations", "torque_squared", "check.lumbar_moment",
                   "check.lumbar_moment.status", "peak_lumbar_moment_n_m", "checks_warned", "wall_time_s"):
        assert column in table.columns, column
    assert table["load.mass"].tolist() == [4.0, 5.0, 6.0]
    peak = table["peak_lumbar_moment_n_m"].tolist()
    assert peak[0] < peak[1] < peak[2]  # a heavier box, a larger lumbar moment
    compression = table["lumbar_compression_n"].tolist()  # the ergonomic indices (results.ergonomics)
    assert compression[0] < compression[1] < compression[2]
    assert table["niosh_lifting_index"].is_monotonic_increasing and table["load_mass_kg"].tolist() == [4, 5, 6]
    assert table["load_weight_n"].tolist() == pytest.approx([9.81 * m for m in (4, 5, 6)], rel=1e-3)
    assert (table["duration_s"] > 0).all() and table["duration_s"].nunique() == 1  # the spec's fixed duration
    assert (table["strength_peak_percent"] > 0).all() and all(isinstance(j, str) and j for j in table["strength_peak_joint"])
    folders = sorted(p.name for p in (tmp_path / "s" / "cases").iterdir())
    assert folders == sorted(table["key"])


def test_nearest_case_in_scaled_parameters():
    from motionspec.study.runner import _ranges, nearest

    rows = [{"case": "a", "m": 4.0, "h": 1.0}, {"case": "b", "m": 8.0, "h": 1.6}, {"case": "c", "m": 4.5, "h": 1.8}]
    ranges = _ranges(rows)
    assert nearest({"m": 7.0, "h": 1.5}, rows, ranges)["case"] == "b"
    assert nearest({"m": 4.2, "h": 1.1}, rows, ranges)["case"] == "a"
    assert nearest({"m": 4.2}, [], ranges) is None


# ------------------------------------------------------------------ Dask
@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_dask_executor_survives_a_killed_worker_and_solves_every_case_once(tmp_path, fake, cluster):
    import cloudpickle
    import fake_jobs

    from motionspec.sweep import make_executor, run_sweep

    for module in (fake_jobs, sys.modules[__name__]):  # the workers do not have the tests' folders on their path
        cloudpickle.register_pickle_by_value(module)
    out = tmp_path / "s"
    executor = make_executor("dask", {"scheduler": cluster.scheduler_address})

    def killing_job(job):  # runs on a worker: told there to kill its process on case001's first attempt
        os.environ["FAKE_KILL"] = "case001"
        return fake(job)

    try:
        rows = run_sweep(str(LIFT), _cases(4), out, executor=executor, fn=killing_job)
    finally:
        for module in (fake_jobs, sys.modules[__name__]):
            cloudpickle.unregister_pickle_by_value(module)

    assert [r["status"] for r in rows] == ["optimal"] * 4
    assert (out / "killed.case001").exists()
    assert _solved(out) == {f"case{i:03d}": 1 for i in range(4)}
    assert len(list((out / "cases" / rows[1]["key"]).glob("attempt.*"))) == 2  # dask ran it again


def test_dask_executor_runs_real_cases_through_the_api(tmp_path, cluster):
    from motionspec.sweep import build_cases, make_executor, run_sweep

    executor = make_executor("dask", {"scheduler": cluster.scheduler_address})
    rows = run_sweep(str(LIFT), build_cases(["load.mass=4,6"], []), tmp_path / "s", executor=executor)
    assert [r["status"] for r in rows] == ["optimal"] * 2
    summary = json.loads((tmp_path / "s" / "cases" / rows[0]["key"] / "summary.json").read_text())
    assert summary["status"] == "optimal" and rows[0]["objective"] == pytest.approx(summary["phases"][0]["objective"])


def _page_faults_of_fresh_arrays(n: int = 100) -> int:
    """Minor page faults while allocating, touching and freeing ``n`` arrays of 4 MiB (runs on a worker)."""
    import resource

    import numpy as np

    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(n):
        np.ones(1 << 19).sum()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_dask_tasks_take_large_arrays_from_the_heap_despite_the_nannys_malloc_setting():
    """Dask's nanny sets MALLOC_TRIM_THRESHOLD_, which sends every large array to a fresh mmap (a page fault per
    4 KiB page); a motionspec task raises the mmap threshold first (``on_worker``), as a solve's arrays need.
    A cluster of its own: a worker that ran a motionspec task before keeps the setting."""
    distributed = pytest.importorskip("distributed")

    from motionspec.study.dask_executor import on_worker

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as c, \
            distributed.Client(c.scheduler_address) as client:
        worker = next(iter(client.nthreads()))
        plain = client.submit(_page_faults_of_fresh_arrays, pure=False, workers=[worker]).result()
        if client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"), workers=[worker])[worker] is None:
            pytest.skip("this Dask's nanny leaves glibc's malloc settings alone")
        tuned = client.submit(on_worker, _page_faults_of_fresh_arrays, 100, pure=False, workers=[worker]).result()
    assert plain > 100 * 256  # each array faults in again (1024 pages of 4 KiB; the kernel maps some together)
    assert tuned < plain / 20, (plain, tuned)


def test_an_unknown_executor_or_a_missing_scheduler_is_a_clear_error(run_cli, tmp_path):
    from motionspec.errors import MotionspecError, PluginError
    from motionspec.sweep import make_executor

    with pytest.raises(PluginError, match="unknown executor 'dusk'"):
        make_executor("dusk", {})
    with pytest.raises(MotionspecError, match="scheduler"):
        make_executor("dask", {})
    result = run_cli("sweep", str(LIFT), "-o", str(tmp_path / "s"), "--executor", "dask")
    assert result.returncode == 2 and "--scheduler" in result.stderr


def test_solve_loaded_warm_starts_from_a_results_directory(tmp_path):
    """A solve started at another solve's solution of the same problem needs fewer iterations and ends there."""
    from motionspec.api.run import read_task, solve_loaded

    task, source = read_task(LIFT)
    cold = solve_loaded(task, tmp_path / "cold", source=source, progress=False)
    events = []
    warm = solve_loaded(task, tmp_path / "warm", source=source, warm_start=tmp_path / "cold",
                        progress=lambda phase, event, data: events.append(event))
    assert "warm_start" in events and warm.converged
    assert warm.summary.phases[0].iterations < cold.summary.phases[0].iterations
    assert warm.summary.phases[0].objective == pytest.approx(cold.summary.phases[0].objective, rel=1e-5)
    other, _ = read_task(LIFT, ["phases.lift.nodes=15"])  # the same design variables: the nodes differ only
    assert solve_loaded(other, tmp_path / "other", warm_start=tmp_path / "cold", progress=False).converged


def test_progress_counts_rate_and_eta(monkeypatch):
    from motionspec.study import progress as module

    clock = [100.0]
    monkeypatch.setattr(module.time, "monotonic", lambda: clock[0])
    p = module.StudyProgress(10)
    p.finish(failed=False, here=False)  # resumed: no rate
    assert p.rate_per_min is None and p.line() == "0 running, 0 failed"
    for _ in range(2):
        p.start()
    clock[0] += 30.0
    p.finish(failed=True)
    p.finish(failed=False)
    assert (p.done, p.failed, p.running, p.resumed) == (3, 1, 0, 1)
    assert p.rate_per_min == pytest.approx(4.0) and p.eta_s == pytest.approx(105.0)
    assert p.line() == "0 running, 1 failed, 4.0 cases/min, ETA 1m45s"


def test_multistart_keeps_the_best_converged_start_and_says_which_won(tmp_path):
    from motionspec.sweep import build_cases, run_sweep

    cases = build_cases(["load.mass=5"], [])
    single = run_sweep(str(LIFT), cases, tmp_path / "one", workers=1)[0]
    row = run_sweep(str(LIFT), cases, tmp_path / "three", workers=1, multistart=3)[0]
    objectives = [float(v) if v else None for v in row["start_objectives"].split(";")]
    assert row["multistart"] == 3 and len(objectives) == 3 and row["status"] == "optimal"
    assert objectives[0] == pytest.approx(single["objective"], rel=1e-6)  # start 0 is the usual solve
    best = min(v for v in objectives if v is not None)
    assert objectives[row["start"]] == pytest.approx(best, rel=1e-8)  # the kept start (round-off does not count)
    assert row["objective"] == pytest.approx(objectives[row["start"]], rel=1e-9)
    assert row["key"] != single["key"]  # a multistart case is another case
    assert [p.name for p in (tmp_path / "three" / "cases").iterdir()] == [row["key"]]  # the other starts removed
    summary = json.loads((tmp_path / "three" / "cases" / row["key"] / "summary.json").read_text())
    assert summary["phases"][0]["objective"] == pytest.approx(row["objective"], rel=1e-12)


def test_front_check_compares_points_of_one_problem_only():
    """A sweep over the subject's strength (not the weights) has a different problem per case: a lower
    weighted objective of another case must not mark this one beaten (it did: 5 of 6 cases re-solved and
    flagged in the max-lift strength sweep)."""
    from motionspec.study.case import Job
    from motionspec.study.runner import _is_weight_key, _problem_of

    jobs = [Job(f"k{i}", f"case{i}", {"skeleton.subject.strength_z": z, "objective.weighted_sum.terms.effort": w},
                [], "spec.yaml", "dir") for i, (z, w) in enumerate([(0.0, 0.1), (0.0, 0.9), (1.0, 0.1)])]
    problem_of = _problem_of(jobs)
    rows = [{"skeleton.subject.strength_z": j.values["skeleton.subject.strength_z"],
             "objective.weighted_sum.terms.effort": j.values["objective.weighted_sum.terms.effort"]} for j in jobs]
    assert problem_of(rows[0]) == problem_of(rows[1])  # only the weights differ: one problem, one front
    assert problem_of(rows[0]) != problem_of(rows[2])
    assert _is_weight_key("phases.lift.objective.weighted_sum.terms.load_jerk")
    assert _is_weight_key("phases.lift.costs[0].weight")
    assert not _is_weight_key("load.mass") and not _is_weight_key("skeleton.subject.strength_z")
