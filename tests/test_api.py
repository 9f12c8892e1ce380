"""The Python API: ``motionspec.solve`` writes what the command line writes and returns it as a ``Result``;
``load_result`` reads any results directory back; every reader accepts every file the tool writes.

Solved once per module: the bundled lift through the API and through the CLI (about 3 s each), and the
two-phase lift-and-hold of tests/test_graph.py (a timeline, so a stitched trajectory; about 6 s).
"""

from __future__ import annotations

import csv
import json
import math
import signal
import subprocess
import sys
import traceback
from pathlib import Path

import numpy as np
import pytest

from conftest import SPECS
from test_graph import TWO_PHASES

LIFT = SPECS / "lift_2d.yaml"


@pytest.fixture(scope="module", autouse=True)
def cache_dir(tmp_path_factory):
    """The derivative cache in a temporary folder (never the user's), for the API and the CLI alike."""
    with pytest.MonkeyPatch.context() as mp:
        directory = tmp_path_factory.mktemp("cache")
        mp.setenv("MOTIONSPEC_CACHE_DIR", str(directory))
        yield directory


@pytest.fixture(scope="module")
def lift(tmp_path_factory):
    import motionspec

    return motionspec.solve(LIFT, out=tmp_path_factory.mktemp("api") / "lift", progress=False)


@pytest.fixture(scope="module")
def lift_cli(tmp_path_factory, run_cli, cache_dir):
    out = tmp_path_factory.mktemp("cli") / "lift"
    done = run_cli("solve", str(LIFT), "-o", str(out), "-q", env={"MOTIONSPEC_CACHE_DIR": str(cache_dir)})
    assert done.returncode == 0, done.stdout + done.stderr
    return out


@pytest.fixture(scope="module")
def two_phases(tmp_path_factory):
    import motionspec

    folder = tmp_path_factory.mktemp("two")
    spec = folder / "two.yaml"
    spec.write_text(TWO_PHASES, encoding="utf-8")
    return motionspec.solve(spec, out=folder / "out", progress=False)


def _csv_column(path: Path, name: str) -> list[float]:
    """One column of a CSV file read with the csv module alone (an independent reader)."""
    with open(path, newline="", encoding="utf-8") as fh:
        return [float(row[name]) for row in csv.DictReader(fh)]


# ------------------------------------------------------------------------------ solve, as the CLI does
def test_solve_returns_what_the_command_line_writes(lift, lift_cli):
    from motionspec.results.manifest import verify_results

    cli = verify_results(lift_cli)
    assert lift.status == "optimal" == cli["status"] and lift.converged
    assert set(lift.summary.model_dump()["files"]) == set(cli["files"])  # the same files
    ours, theirs = lift.summary.phases[0], cli["phases"][0]
    assert ours.objective == pytest.approx(theirs["objective"], rel=1e-9)
    assert ours.iterations == theirs["iterations"] and ours.n_constraints == theirs["n_constraints"]
    assert lift.summary.spec == str(LIFT) == cli["spec"]
    theirs_table = lift_cli / "phases" / "lift" / "trajectory.csv"
    for column in ("q.knee_r", "tau.lumbar", "grf.z"):
        assert np.allclose(lift.trajectory[column].to_numpy(), _csv_column(theirs_table, column), rtol=1e-7,
                           atol=1e-9), column


def test_the_trajectory_is_a_frame_indexed_by_time_in_si_units(lift):
    table = lift.trajectory
    path = lift.directory / "phases" / "lift" / "trajectory.csv"
    assert table.index.name == "time" and "time" not in table.columns
    assert table.index.is_monotonic_increasing
    assert table.index[-1] == pytest.approx(lift.summary.phases[0].duration_s)
    assert table["q.knee_r"].tolist() == _csv_column(path, "q.knee_r")  # full precision, bit for bit
    assert 0.5 < table["q.knee_r"].iloc[0] < 2.5  # a squat's knee flexion, in radians
    assert table is lift.phases["lift"].trajectory  # one phase: the phase's own table


def test_degrees_convert_angles_only(lift):
    rad, deg = lift.trajectory, lift.trajectory_deg()
    assert list(deg.columns) == list(rad.columns) and rad["q.knee_r"].iloc[0] < 3  # the original is untouched
    for column in ("q.knee_r", "qd.hip_l", "qdd.lumbar", "q.pelvis_tilt", "angle.trunk_pitch"):
        assert np.allclose(deg[column], np.degrees(rad[column])), column
    for column in ("q.pelvis_tx", "q.pelvis_tz", "qd.pelvis_tx", "tau.knee_r", "grf.z", "box.x"):
        assert deg[column].equals(rad[column]), column  # translations, forces, positions stay SI


def test_phase_tables(lift):
    phase = lift.phases["lift"]
    assert phase.status == "optimal" and phase.objective == lift.summary.objectives["lift"]
    rows = phase.constraints
    assert list(rows.columns) == ["term", "row", "value", "lower", "upper", "violation"]
    assert len(rows) == phase.summary.n_constraints and rows["value"].dtype == float
    assert rows["violation"].max() == pytest.approx(phase.summary.max_constraint_violation, rel=1e-3, abs=1e-9)
    assert list(lift.constraints["phase"].unique()) == ["lift"] and len(lift.constraints) == len(rows)
    history = phase.iterations
    assert history.index[-1] == phase.summary.iterations
    assert history["objective"].iloc[-1] == pytest.approx(phase.objective, rel=1e-9)
    solution = phase.solution
    assert len(solution) == phase.summary.n_variables + phase.summary.model_dump()["n_prescribed"]


def test_summary_is_typed(lift):
    s = lift.summary
    assert s.task == "lift_2d" and s.strategy == "sequential"
    assert s.subject.stature == pytest.approx(1.7546) and s.subject.mass == pytest.approx(71.77)
    phase = s.phase("lift")
    assert phase.wall_time_s.solve > 0 and phase.wall_time_s.total >= phase.wall_time_s.solve
    assert phase.costs["torque_squared"]["value"] == pytest.approx(phase.objective)
    assert {c.name for c in phase.checks} >= {"joints_at_limit", "lumbar_moment"}
    assert s.model_dump()["quantities"]["box_floor_z"]["unit"] == "m"  # fields the model does not name are kept
    with pytest.raises(KeyError, match="phases: lift"):
        s.phase("lfit")


def test_checks_are_the_plausibility_report(lift):
    checks = lift.checks
    assert checks.ok == (not lift.summary.checks.warnings)
    frame = checks.to_frame()
    assert set(frame["scope"]) == {"lift"} and len(frame) == len(lift.summary.phases[0].checks)
    assert set(frame["status"]) <= {"ok", "warn"}


def test_load_result_round_trip(lift, lift_cli):
    import motionspec

    again = motionspec.load_result(lift.directory)
    assert again.summary == lift.summary
    assert again.trajectory.equals(lift.trajectory) and again.constraints.equals(lift.constraints)
    cli = motionspec.load_result(lift_cli)  # a directory the command line wrote
    assert cli.status == "optimal" and list(cli.phases) == ["lift"]


def test_load_result_refuses_a_changed_directory(lift, tmp_path):
    import shutil

    import motionspec
    from motionspec.results.manifest import IncompleteResults

    out = shutil.copytree(lift.directory, tmp_path / "out")
    table = out / "phases" / "lift" / "trajectory.csv"
    table.write_text("\n".join(table.read_text().splitlines()[:10]) + "\n")
    with pytest.raises(IncompleteResults, match="truncated"):
        motionspec.load_result(out)
    with pytest.raises(IncompleteResults, match="no summary.json"):
        motionspec.load_result(tmp_path)


def test_repr_html_shows_status_objective_and_phases(lift):
    html = lift._repr_html_()
    assert "optimal" in html and f"{lift.summary.phases[0].objective:.6g}" in html
    assert "<td>lift</td>" in html and "plausibility" in html
    assert "optimal" in repr(lift) and str(lift.directory) in repr(lift)


# ----------------------------------------------------------------------------------------------- set=
def test_set_values_become_the_overrides_of_the_command_line():
    from motionspec.api.run import overrides

    assert overrides({"phases.lift.nodes": 9, "skeleton.subject.stature": "160 cm", "solver.options.tol": 1e-9,
                      "phases.lift.costs[0].enabled": False, "x": [1, 2], "y": {"lower": "1 s"},
                      "z": np.float64(0.5)}) == [
        "phases.lift.nodes=9", "skeleton.subject.stature=160 cm", "solver.options.tol=1e-09",
        "phases.lift.costs[0].enabled=false", "x=[1, 2]", 'y={"lower": "1 s"}', "z=0.5"]
    assert overrides(["phases.lift.nodes=9"]) == ["phases.lift.nodes=9"]
    with pytest.raises(TypeError, match="not one string"):
        overrides("phases.lift.nodes=9")


def test_set_changes_the_solved_spec_and_a_failed_solve_is_a_result(tmp_path):
    """Values of several types reach the solve; an iteration limit is a status, not an exception."""
    import motionspec

    result = motionspec.solve(str(LIFT), set={"phases.lift.nodes": 9, "skeleton.subject.stature": "160 cm",
                                              "solver.options.max_iter": 3}, out=tmp_path / "out", progress=False)
    assert result.status == "iteration_limit" and not result.converged
    assert result.summary.phases[0].nodes == 9 and result.summary.phases[0].iterations == 3
    assert result.summary.subject.stature == pytest.approx(1.60)
    html = result._repr_html_()
    assert "iteration_limit" in html and "#cf222e" in html  # a failure shows in red


# ---------------------------------------------------------------------------------------------- errors
def test_a_bad_spec_is_a_spec_error_with_its_location_raised_from_the_api(tmp_path):
    import motionspec

    bad = tmp_path / "bad.yaml"
    bad.write_text(LIFT.read_text().replace("nodes: 21", "nodes: many"), encoding="utf-8")
    with pytest.raises(motionspec.SpecError) as info:
        motionspec.solve(bad, progress=False)
    line = next(n for n, text in enumerate(bad.read_text().splitlines(), 1) if "nodes: many" in text)
    assert f"bad.yaml:{line}:" in str(info.value) and "phases.lift.nodes" in str(info.value)
    frames = [Path(f.filename) for f in traceback.extract_tb(info.value.__traceback__)]
    inside = [f for f in frames if "motionspec" in f.parts and f.name != "test_api.py"]
    assert [f.name for f in inside] == ["run.py"], frames  # raised from the API, not from the spec loader
    assert not (tmp_path / "motionspec-results").exists()


def test_other_user_errors(tmp_path, lift):
    import motionspec
    from motionspec.api import PhaseNotFound
    from motionspec.results.files import OutputExists

    with pytest.raises(motionspec.SpecError, match="--set phases.lift.nodez"):
        motionspec.solve(LIFT, set={"phases.lift.nodez": 9}, progress=False)
    with pytest.raises(PhaseNotFound, match="did you mean 'lift'"):
        motionspec.solve(LIFT, phases=["lfit"], out=tmp_path / "x", progress=False)
    before = (lift.directory / "summary.json").read_bytes()
    with pytest.raises(OutputExists, match="already holds results"):
        motionspec.solve(LIFT, out=lift.directory, progress=False)
    assert (lift.directory / "summary.json").read_bytes() == before
    with pytest.raises(TypeError, match="load_spec"):
        motionspec.solve(motionspec.load_spec(LIFT), set={"phases.lift.nodes": 9})


def test_an_interrupt_writes_the_solved_phases_and_carries_their_result(tmp_path):
    """SIGINT between the two phases: the first is written, ``Interrupted.written`` is its Result."""
    import os

    import motionspec
    from motionspec.errors import Interrupted

    spec = tmp_path / "two.yaml"
    spec.write_text(TWO_PHASES, encoding="utf-8")

    def progress(phase, event, data):
        if phase == "hold" and event == "solve":
            os.kill(os.getpid(), signal.SIGINT)

    # A shell's background job starts with SIGINT ignored, which motionspec leaves ignored: give this
    # process Python's own handler for the test, as in a terminal.
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(Interrupted) as info:
            motionspec.solve(spec, set={"solve.strategy": "sequential"}, out=tmp_path / "out", progress=progress)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored
    finally:
        signal.signal(signal.SIGINT, before)
    written = info.value.written
    assert info.value.exit_code == 130 and list(written.phases) == ["lift"]
    assert written.phases["lift"].status == "optimal" and (tmp_path / "out" / "summary.json").exists()


def test_out_none_keeps_the_files_as_long_as_the_result(monkeypatch):
    import gc

    import motionspec

    result = motionspec.solve(LIFT, set={"solver.options.max_iter": 2}, progress=False)
    directory = result.directory
    assert (directory / "summary.json").is_file() and directory.name == "lift_2d"
    assert len(result.trajectory) > 0
    del result
    gc.collect()
    assert not directory.exists()


def test_importing_motionspec_and_the_api_loads_no_pandas_or_solver():
    code = ("import sys, motionspec; motionspec.solve, motionspec.load_result, motionspec.Result; "
            "print([m for m in ('pandas', 'pyomo', 'casadi', 'cyipopt', 'matplotlib') if m in sys.modules])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


# --------------------------------------------------------------------------------- several phases
def test_a_timeline_gives_the_stitched_motion(two_phases):
    r = two_phases
    assert r.status == "optimal" and list(r.phases) == ["lift", "hold"]
    motion = r.trajectory
    assert motion.index.is_monotonic_increasing and set(motion["phase"]) == {"lift", "hold"}
    assert motion.index[-1] == pytest.approx(r.summary.duration_s)
    assert r.summary.duration_s == pytest.approx(sum(p.duration_s for p in r.summary.phases))
    assert motion["percent"].iloc[-1] == pytest.approx(100.0)
    deg = r.trajectory_deg()
    assert deg["phase"].equals(motion["phase"])
    assert np.allclose(deg["q.knee_r"], np.degrees(motion["q.knee_r"]))
    assert list(r.constraints["phase"].unique()) == ["lift", "hold"]
    assert len(r.phases["hold"].trajectory) < len(motion)


def test_several_phases_without_a_timeline_have_no_single_trajectory(two_phases, tmp_path):
    import motionspec
    from motionspec.api import NoTrajectory

    spec = tmp_path / "two.yaml"
    spec.write_text(TWO_PHASES, encoding="utf-8")
    result = motionspec.solve(spec, phases=["lift", "hold"], set={"solver.options.max_iter": 2},
                              out=tmp_path / "out", progress=False)
    assert not (result.directory / "trajectory.csv").exists()
    with pytest.raises(NoTrajectory, match=r"result.phases\[name\].trajectory"):
        result.trajectory
    assert len(result.phases["hold"].trajectory) > 0


def test_plot_writes_the_figures(two_phases):
    paths = two_phases.plot(formats=("png",))
    assert sorted(p.name for p in paths) == ["ground_reaction.png", "joint_angles.png", "joint_torques.png",
                                             "snapshots.png"]
    assert all(p.parent == two_phases.directory / "plots" and p.stat().st_size > 10_000 for p in paths)


# ------------------------------------------------------------------- every reader, every file written
@pytest.mark.parametrize("which", ["lift", "two_phases"])
def test_every_reader_accepts_every_file_of_a_results_directory(which, request):
    """Each file of the manifest through each reader that takes its format: CSV through ``read_csv``, the
    measured-data reader of ``compare`` and the API's DataFrames; JSON strictly; the resolved spec as a spec."""
    import pandas as pd

    from motionspec.analysis.compare import read_table
    from motionspec.api.tables import frame
    from motionspec.results.io import read_csv, read_json
    from motionspec.spec.loader import load_spec

    result = request.getfixturevalue(which)
    files = result.summary.model_dump()["files"]
    kinds = {Path(name).suffix for name in files}
    assert kinds == {".csv", ".json", ".yaml"}
    for name in files:
        path = result.directory / name
        if path.suffix == ".csv":
            table = read_csv(path)
            lengths = {len(v) for v in table.values()}
            assert len(lengths) == 1 and lengths.pop() == len(table.lines) > 1, name
            assert all(v.dtype.kind in "fU" for v in table.values()), name
            assert set(read_table(path)) == set(table), name
            assert isinstance(frame(path), pd.DataFrame) and list(frame(path).columns) == list(table), name
        elif path.suffix == ".json":
            assert read_json(path), name
        else:
            assert load_spec(path, check=False).name == result.summary.task, name
    assert read_json(result.directory / "summary.json")["status"] == result.status.value


def test_compare_reads_a_constraint_table_and_says_what_it_lacks(lift, run_cli):
    """Formerly "column 'term' holds 'joint_limits', not a number": now the table is read and refused for
    what it is."""
    done = run_cli("compare", str(lift.directory), str(lift.directory / "phases" / "lift" / "constraints.csv"))
    assert done.returncode == 1 and "no 'time' column" in done.stderr, done.stderr


def test_the_stitched_trajectory_compares_with_itself(two_phases):
    from motionspec.analysis.compare import compare, load_prediction, read_table

    predicted = load_prediction(two_phases.directory)
    result = compare(predicted, read_table(two_phases.directory / "trajectory.csv"), "self")
    assert result.overall_rmse_deg == pytest.approx(0.0, abs=1e-9)
    assert not math.isnan(result.overall_r)
    assert "pelvis_tx" not in result.rmse_deg  # a translation is no angle


def test_json_reader_is_strict(tmp_path):
    from motionspec.results.io import read_json, write_json

    write_json(tmp_path / "a.json", {"x": float("nan"), "y": [1.5]})
    assert read_json(tmp_path / "a.json") == {"x": None, "y": [1.5]}
    (tmp_path / "b.json").write_text(json.dumps({"x": float("nan")}))
    with pytest.raises(ValueError, match="NaN is not JSON"):
        read_json(tmp_path / "b.json")
