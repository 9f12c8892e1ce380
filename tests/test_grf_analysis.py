"""The analysis step a spec requests after a solve: ``analysis: {grf: ...}`` makes ``solve`` write ``OUT/grf/``."""

from __future__ import annotations

import inspect

import numpy as np

from conftest import SPECS

ANALYSIS = "analysis={grf: {friction: 0.6, no_plot: true}}"


def test_the_spec_options_are_the_commands_with_its_defaults():
    from motionspec.cli.grf import grf
    from motionspec.motion.grf import GrfOptions
    from motionspec.spec.models import GrfAnalysisSpec

    spec = GrfAnalysisSpec()
    cli = inspect.signature(grf).parameters
    library = GrfOptions()
    for name in ("height", "speed", "cap", "friction"):
        assert getattr(spec, name) == cli[name].default == getattr(library, name)
    for name in ("cutoff", "order", "cone", "hold", "no_load", "no_plot"):
        assert getattr(spec, name) == cli[name].default, name
    assert GrfAnalysisSpec(cutoff="5 Hz", height="3 cm").model_dump()["height"] == 0.03


def test_solve_writes_the_estimate_into_the_results_and_its_manifest(tmp_path, run_cli):
    from motionspec.results.io import read_json
    from motionspec.results.manifest import verify_results
    from motionspec.results.trajectory import read_csv

    out = tmp_path / "lift"
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "--set", ANALYSIS, "-q")
    assert result.returncode == 0, result.stderr
    summary = verify_results(out)  # the grf files are part of the checked directory
    assert {"grf/grf.csv", "grf/grf.json"} <= set(summary["files"]) and "grf/grf.png" not in summary["files"]
    entry = summary["analysis"]["grf"]
    assert entry["status"] == "ok" and entry["motion"] == "phases/lift/trajectory.csv" and entry["load"]
    assert entry["infeasible_frames"] == 0
    assert read_json(out / "grf" / "grf.json")["options"]["friction"] == 0.6
    grf = read_csv(out / "grf" / "grf.csv")
    trajectory = read_csv(out / "phases" / "lift" / "trajectory.csv")
    np.testing.assert_allclose(grf["grf.z"], trajectory["grf.z"], rtol=1e-6)  # the solve's own total
    # the command on the written directory gives the same estimate; without -o it leaves the listed grf/ alone
    again = run_cli("grf", str(out), "--friction", "0.6", "--no-plot", "-q")
    assert again.returncode == 0, again.stderr
    assert (out / "grf-2" / "grf.csv").is_file()
    verify_results(out)
    other = read_csv(out / "grf-2" / "grf.csv")
    assert set(other) == set(grf)
    for name in grf:
        np.testing.assert_allclose(other[name], grf[name], rtol=1e-9, atol=1e-9, err_msg=name)


def test_a_failed_estimation_keeps_the_solve_and_its_exit_code(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    import motionspec.motion.grf as grf_module
    from motionspec.cli.app import app
    from motionspec.results.manifest import verify_results

    def broken(*args, **kwargs):
        raise RuntimeError("the estimation broke")

    monkeypatch.setattr(grf_module, "estimate_grf", broken)
    out = tmp_path / "lift"
    result = CliRunner().invoke(app, ["solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "--set", ANALYSIS, "-q"])
    assert result.exit_code == 0, result.output
    assert "analysis grf failed: RuntimeError: the estimation broke" in result.output
    summary = verify_results(out)
    assert summary["status"] in ("optimal", "acceptable")
    assert summary["analysis"]["grf"] == {"status": "failed", "error": "RuntimeError: the estimation broke"}
    assert not (out / "grf").exists() and not any(name.startswith("grf/") for name in summary["files"])
    assert (out / "phases" / "lift" / "trajectory.csv").is_file()


def test_a_phase_subset_without_a_timeline_is_reported_not_guessed(tmp_path):
    from types import SimpleNamespace

    from motionspec.motion.analysis import run_analyses
    from motionspec.spec.models import AnalysisSpec

    task = SimpleNamespace(analysis=AnalysisSpec(grf={}))
    entry = run_analyses(tmp_path, task, False, ["lift", "carry"], "solved")["grf"]
    assert entry["status"] == "failed" and "2 phases were written without a stitched trajectory" in entry["error"]
    assert run_analyses(tmp_path, task, True, ["lift"], "interrupted")["grf"]["status"] == "skipped"


def test_a_skeleton_without_a_floating_base_is_refused_before_solving(tmp_path):
    import pytest

    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec

    spec = tmp_path / "fixed.yaml"
    spec.write_text("""
version: 1
name: fixed
skeleton: {preset: sagittal-5link, subject: {stature: 175 cm, mass: 70 kg, sex: male}}
phases:
  move:
    duration: 1 s
    transcription: {bspline: {control_points: 4}}
    costs: [{name: torque_squared}]
analysis:
  grf: {friction: 0.6}
""", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_spec(spec)
    (problem,) = info.value.diagnostics
    assert problem.path == ("analysis", "grf") and "no floating base" in problem.message and problem.line == 11
    spec.write_text(spec.read_text(encoding="utf-8").replace("analysis:\n  grf: {friction: 0.6}\n", ""),
                    encoding="utf-8")
    assert load_spec(spec).analysis is None
