"""Results are atomic and complete: written aside and swapped in, verified by a manifest, locked, checked early."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import SPECS

LIFT = SPECS / "lift_2d.yaml"


@pytest.fixture(scope="module")
def solved():
    """A quickly solved lift (few iterations: the status does not matter for the files)."""
    from motionspec.pipeline import solve_task
    from motionspec.spec.loader import load_spec

    task = load_spec(LIFT, ["solver.options.max_iter=3"])
    return task, solve_task(task)


@pytest.fixture(scope="module")
def complete(tmp_path_factory, run_cli):
    """A results directory written by the command line."""
    out = tmp_path_factory.mktemp("complete") / "out"
    cache = tmp_path_factory.mktemp("cache")
    result = run_cli("solve", str(LIFT), "-o", str(out), "-q", "--set", "solver.options.max_iter=3",
                     env={"MOTIONSPEC_CACHE_DIR": str(cache)})
    assert result.returncode in (0, 3), result.stderr
    return out


def _copy(src, dst):
    import shutil

    shutil.copytree(src, dst)
    return dst


def _write(out, solved, overwrite=False):
    from motionspec.results.files import prepare_output, write_results

    task, outcomes = solved
    prepare_output(out, overwrite, phases=list(task.phases))
    write_results(out, task, outcomes, 1.0, str(LIFT))


def test_a_written_directory_verifies_and_lists_every_file(tmp_path, solved):
    from motionspec.results.manifest import verify_results

    out = tmp_path / "out"
    _write(out, solved)
    summary = verify_results(out)
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {"summary.json"}
    assert set(summary["files"]) == on_disk
    assert "phases/lift/trajectory.csv" in on_disk
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no staging folder, no lock left behind


def test_the_trajectory_table_is_evaluated_once_per_phase(tmp_path, solved, monkeypatch):
    """trajectory.csv and the plausibility checks read one table (each evaluation runs a contact QP per sample);
    a caller that changes its copy changes nothing for the others."""
    import motionspec.compile.sampling as sampling

    calls = []
    table = sampling.trajectory_table
    monkeypatch.setattr(sampling, "trajectory_table", lambda *args: calls.append(args) or table(*args))
    task, outcomes = solved
    fresh = [dataclasses.replace(o) for o in outcomes]  # no table computed yet (it is not a field of the copy)
    from motionspec.results.files import prepare_output, write_results

    prepare_output(tmp_path / "out", False, phases=list(task.phases))
    write_results(tmp_path / "out", task, fresh, 1.0, str(LIFT))
    assert len(calls) == len(fresh)
    copy = fresh[0].trajectory()
    copy["time"][:] = -1.0
    assert fresh[0].trajectory()["time"][0] == 0.0 and len(calls) == len(fresh)


def test_an_exception_during_the_write_leaves_no_summary(tmp_path, solved, monkeypatch):
    import motionspec.results.files as files

    def broken(directory, outcome):
        (directory).mkdir(parents=True, exist_ok=True)
        (directory / "trajectory.csv").write_text("time\n0\n")
        raise KeyboardInterrupt  # like Ctrl-C in the middle of writing

    monkeypatch.setattr(files, "write_phase", broken)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        _write(out, solved)
    assert not (out / "summary.json").exists() and not any(out.iterdir())
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_a_failed_overwrite_leaves_the_previous_results_complete(tmp_path, solved, monkeypatch):
    import motionspec.results.files as files
    import motionspec.results.io as io
    from motionspec.results.manifest import verify_results

    out = tmp_path / "out"
    _write(out, solved)
    before = verify_results(out)

    def full(path, text):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(io, "write_text", full)  # every CSV and JSON file is written through it
    with pytest.raises(files.OutputError, match="No space left") as err:
        _write(out, solved, overwrite=True)
    assert err.value.exit_code == 2
    assert verify_results(out) == before


def test_a_truncated_trajectory_is_refused_by_the_readers(tmp_path, complete, run_cli):
    from motionspec.analysis.compare import load_prediction
    from motionspec.results.manifest import IncompleteResults, verify_results
    from motionspec.results.trajectory import read_csv

    out = _copy(complete, tmp_path / "out")
    trajectory = out / "phases" / "lift" / "trajectory.csv"
    lines = trajectory.read_text().splitlines(keepends=True)
    trajectory.write_text("".join(lines[:21]))  # the issue's 21 of 121 rows, cut at a line end
    for reader in (verify_results, load_prediction):
        with pytest.raises(IncompleteResults, match="truncated"):
            reader(out)
    with pytest.raises(IncompleteResults, match="phases/lift/trajectory.csv"):
        read_csv(trajectory)
    for command in (("plot", str(out), "--format", "png"), ("compare", str(out), str(complete / "phases" / "lift"
                                                                                     / "trajectory.csv"))):
        result = run_cli(*command)
        assert result.returncode == 1, result.stdout + result.stderr
        assert "truncated" in result.stderr and "Traceback" not in result.stderr
    assert not (out / "plots").exists()


def test_a_ragged_csv_is_a_clear_error(tmp_path):
    from motionspec.results.trajectory import TableError, read_csv

    path = tmp_path / "trial.csv"
    path.write_text("time,knee\n0,1\n0.1")
    with pytest.raises(TableError, match=r"trial.csv:3: 1 values for 2 columns"):
        read_csv(path)


def test_a_directory_without_a_manifest_is_refused(tmp_path, complete):
    from motionspec.results.manifest import IncompleteResults, verify_results

    out = _copy(complete, tmp_path / "out")
    summary = json.loads((out / "summary.json").read_text())
    del summary["files"]
    (out / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(IncompleteResults, match="no file manifest"):
        verify_results(out)


def test_overwrite_removes_the_old_phase_folders(tmp_path, complete, run_cli):
    out = _copy(complete, tmp_path / "out")
    (out / "phases" / "old_phase").mkdir()
    (out / "phases" / "old_phase" / "trajectory.csv").write_text("time\n0\n")
    (out / "trajectory.csv").write_text("phase,time\nold,0\n")  # an earlier run's stitched motion
    result = run_cli("solve", str(LIFT), "-o", str(out), "-q", "--overwrite", "--set", "solver.options.max_iter=3",
                     env={"MOTIONSPEC_CACHE_DIR": str(tmp_path / "cache")})
    assert result.returncode in (0, 3), result.stderr
    assert sorted(p.name for p in (out / "phases").iterdir()) == ["lift"]
    assert not (out / "trajectory.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cache", "out"]


def test_overwrite_refuses_a_folder_that_is_not_results(tmp_path):
    from motionspec.results.files import OutputExists, prepare_output

    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("years of work\n")
    with pytest.raises(OutputExists, match="does not look like a motionspec results directory"):
        prepare_output(tmp_path / "mine", overwrite=True)
    assert (tmp_path / "mine" / "thesis.tex").exists()


HOLD_LOCK = """
import sys, time
from pathlib import Path
from motionspec.results.files import acquire_lock
acquire_lock(Path(sys.argv[1]))
print("locked", flush=True)
time.sleep(120)
"""


def test_a_second_writer_fails_naming_the_holder_and_a_dead_holder_is_taken_over(tmp_path, run_cli):
    from motionspec.results.files import OutputLocked, lock_path, prepare_output, release_output

    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", HOLD_LOCK, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(OutputLocked, match=f"PID {holder.pid}"):
            prepare_output(out, overwrite=False)
        result = run_cli("solve", str(LIFT), "-o", str(out), "-q", "--overwrite")
        assert result.returncode == 2 and f"PID {holder.pid}" in result.stderr, result.stderr
        assert "Traceback" not in result.stderr
    finally:
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait()
    assert lock_path(out).read_text().strip() == str(holder.pid)  # a stale lock of a dead process
    prepare_output(out, overwrite=False)
    assert lock_path(out).read_text().strip() == str(os.getpid())
    release_output(out)
    assert not lock_path(out).exists()


def test_a_killed_writers_staging_folder_is_removed(tmp_path):
    from motionspec.results.files import prepare_output, release_output

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".out.new-{dead.pid}-0123abcd"
    stale.mkdir()
    (stale / "summary.json").write_text("{}")
    prepare_output(tmp_path / "out", overwrite=False)
    release_output(tmp_path / "out")
    assert not stale.exists()


@pytest.fixture
def read_only_dir(tmp_path):
    """A directory nobody can create files in, not even root (immutable), else skip."""
    directory = tmp_path / "ro"
    directory.mkdir()
    immutable = subprocess.run(["chattr", "+i", str(directory)], capture_output=True).returncode == 0
    if not immutable:
        directory.chmod(0o555)
    try:
        probe = directory / "probe"
        try:
            probe.mkdir()
        except OSError:
            pass
        else:
            probe.rmdir()
            pytest.skip("cannot make a read-only directory here (root without chattr)")
        yield directory
    finally:
        if immutable:
            subprocess.run(["chattr", "-i", str(directory)], check=False)
        directory.chmod(0o755)


def test_a_read_only_output_is_reported_before_the_solve(read_only_dir, run_cli):
    start = time.perf_counter()
    result = run_cli("solve", str(LIFT), "-o", str(read_only_dir / "out"))
    assert result.returncode == 2, result.stdout + result.stderr
    assert "not writable" in result.stderr or "cannot create" in result.stderr
    assert "Traceback" not in result.stderr and "bug" not in result.stderr
    assert "iter" not in result.stdout.lower()  # nothing was solved
    assert time.perf_counter() - start < 60


def test_names_that_do_not_fit_the_filesystem_are_reported_before_the_solve(tmp_path, run_cli):
    from motionspec.results.files import OutputError, prepare_output

    with pytest.raises(OutputError, match="bytes long"):
        prepare_output(tmp_path / "out", overwrite=False, phases=["p" * 300])
    with pytest.raises(OutputError, match="control character"):
        prepare_output(tmp_path / "out", overwrite=False, phases=["lift\n"])
    result = run_cli("solve", str(LIFT), "-o", str(tmp_path / ("o" * 300)))
    assert result.returncode == 2 and "choose a shorter -o" in result.stderr, result.stderr


def test_no_nan_or_infinity_reaches_a_json_file(tmp_path, solved):
    from motionspec.results.files import dumps

    assert json.loads(dumps({"a": float("nan"), "b": [float("inf"), 1.5]})) == {"a": None, "b": [None, 1.5]}
    task, outcomes = solved
    broken = [dataclasses.replace(o, result=dataclasses.replace(o.result, objective=float("nan")))
              for o in outcomes]
    out = tmp_path / "out"
    from motionspec.results.files import prepare_output, write_results

    prepare_output(out, False)
    write_results(out, task, broken, float("inf"), str(LIFT))

    def strict(name):
        raise ValueError(name)

    summary = json.loads((out / "summary.json").read_text(), parse_constant=strict)
    assert summary["phases"][0]["objective"] is None and summary["total_wall_time_s"] is None


def test_read_csv_reads_every_table_the_tool_writes(complete, tmp_path):
    """constraints.csv (text columns, unbounded limits as empty cells) and a stitched trajectory (text phase
    column) used to be refused as "not a table of numbers" (issue 14); numbers stay floats, text stays text."""
    import numpy as np

    from motionspec.results.trajectory import read_csv

    rows = read_csv(complete / "phases" / "lift" / "constraints.csv")
    assert rows["term"].dtype.kind == "U" and rows["value"].dtype == float
    assert len(rows["term"]) == len(rows["value"]) > 100
    iterations = read_csv(complete / "phases" / "lift" / "iterations.csv")
    assert all(column.dtype == float for column in iterations.values())
    stitched = tmp_path / "stitched.csv"
    stitched.write_text("phase,time,q.knee_r\nlift,0.0,0.5\nlift,0.01,\ncarry#1,0.02,0.7\n", encoding="utf-8")
    table = read_csv(stitched)
    assert list(table["phase"]) == ["lift", "lift", "carry#1"]
    assert table["time"].tolist() == [0.0, 0.01, 0.02] and np.isnan(table["q.knee_r"][1])



def test_read_csv_reads_the_corridor_file_and_the_sweep_table(tmp_path):
    """The corridor file starts with '# ' comment lines (one with a comma and a quote) and the sweep table mixes
    text, numbers and empty cells; both used to be refused (issue 14).  Written by the tool's own writers."""
    import numpy as np

    from motionspec.analysis.corridors import CorridorModel, read_trials
    from motionspec.builtin.constraints.velocity_corridor import read_corridor_model
    from motionspec.results.io import read_csv, write_csv
    from motionspec.sweep import write_table

    tau = np.linspace(0.0, 1.0, 3)
    model = CorridorModel(tau, {"knee": np.arange(18.0).reshape(3, 6)}, {"knee": np.full(3, 0.1)}, 7)
    model.write(tmp_path / "corridors.csv")
    table = read_csv(tmp_path / "corridors.csv")
    assert list(table) == ["angle", "tau", "beta_0", "beta_W", "beta_H", "beta_A", "beta_W2", "beta_H2", "sd"]
    assert table["beta_H2"].tolist() == [5.0, 11.0, 17.0] and table.lines.tolist() == [5, 6, 7]
    assert read_corridor_model(str(tmp_path / "corridors.csv"))["knee"]["sd"].tolist() == [0.1] * 3

    write_table(tmp_path / "sweep.csv", [{"case": "c0", "status": "optimal", "objective": 1.5},
                                         {"case": "c1", "status": "failed", "error": 'ValueError: "x", y'}])
    rows = read_csv(tmp_path / "sweep.csv")
    assert rows["status"].tolist() == ["optimal", "failed"] and rows["error"].tolist() == ["", 'ValueError: "x", y']
    assert rows["objective"][0] == 1.5 and np.isnan(rows["objective"][1])

    write_csv(tmp_path / "odd.csv", ["time", "q.knee_r", "phase"], [[0.0, 0.5, "lift"], [0.1, 0.6, "hold"]],
              comments=['a comment, with a comma and a "quote'])
    (tmp_path / "odd.csv").write_text((tmp_path / "odd.csv").read_text() + "\n\n")  # blank lines at the end
    assert read_csv(tmp_path / "odd.csv")["q.knee_r"].tolist() == [0.5, 0.6]
    trial = read_trials([tmp_path / "odd.csv"])["odd"]  # a trial with a text column: the label is left out
    assert list(trial) == ["time", "q.knee_r"]


@pytest.mark.parametrize("spec, overrides", [("lift_2d.yaml", []), ("lift_2d.yaml", ["skeleton.subject.stature=160 cm"]),
                                             ("lift_2d_moo.yaml", ["objective.weighted_sum.terms.effort=0.3"]),
                                             ("squat_3d.yaml", []), ("box_delivery_2d.yaml", [])])
def test_the_resolved_spec_written_by_sections_is_the_whole_documents_yaml(tmp_path, spec, overrides):
    """``write_resolved_spec`` dumps the top-level sections one by one (each kept for the next case of a
    sweep): the text must be ruamel's dump of the whole document, and read back to the same data."""
    import io

    from ruamel.yaml import YAML

    from motionspec.results.files import write_resolved_spec
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / spec, overrides)
    data = json.loads(task.model_dump_json(by_alias=True))
    yaml = YAML()
    yaml.default_flow_style = None
    whole = io.StringIO()
    yaml.dump(data, whole)
    for attempt in range(2):  # the second from the kept sections
        path = tmp_path / f"spec{attempt}.resolved.yaml"
        write_resolved_spec(path, task)
        text = path.read_text()
        assert text.split("\n", 1)[1] == whole.getvalue()
        assert YAML(typ="safe", pure=True).load(text) == data
