"""Loading specs: the bundled examples, units, overrides, file problems, the public API."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import motionspec
from motionspec.errors import SpecError
from motionspec.spec.loader import load_spec, load_spec_text

from conftest import SPECS

MINIMAL = """
version: 1
name: minimal
skeleton:
  preset: sagittal-14dof
  subject: {stature: 175 cm, mass: 70 kg, sex: female}
phases:
  lift:
    duration: 1200 ms
    transcription: {bspline: {control_points: 4}}
    constraints:
      - name: posture
        params: {at: end, values: {knee_r: 10 deg, pelvis_tz: 90 cm}, tolerance: 0.1 rad}
"""


@pytest.mark.parametrize("spec", sorted(SPECS.glob("*.yaml")), ids=lambda p: p.stem)
def test_bundled_specs_are_valid(spec: Path):
    task = motionspec.load_spec(spec)
    assert task.phases
    assert task.source.file == str(spec)


def test_units_become_si():
    task = load_spec_text(MINIMAL)
    assert task.skeleton.subject.stature == pytest.approx(1.75)
    assert task.phases["lift"].duration == pytest.approx(1.2)
    posture = task.phases["lift"].constraints[0]
    assert posture.params.tolerance == pytest.approx(0.1)
    from motionspec.skeleton.build import build_skeleton

    targets = posture.plugin().targets(build_skeleton(task.skeleton))
    assert targets["knee_r"][0] == pytest.approx(math.radians(10))
    assert targets["pelvis_tz"][0] == pytest.approx(0.9)


def test_plugin_params_are_the_plugins_model():
    task = load_spec(SPECS / "lift_2d.yaml")
    cost = task.phases["lift"].costs[0]
    from motionspec.builtin.costs.torque_squared import TorqueSquared

    assert isinstance(cost.params, TorqueSquared.Params)
    assert isinstance(cost.plugin(), TorqueSquared)


def test_free_duration_gets_a_midpoint_guess():
    text = MINIMAL.replace("duration: 1200 ms", "duration: {free: {lower: 1 s, upper: 2 s}}")
    assert load_spec_text(text).phases["lift"].duration.free.initial == pytest.approx(1.5)


def test_overrides_apply_and_validate():
    task = load_spec(SPECS / "lift_2d.yaml", ["phases.lift.nodes=80", "solver.name=scipy-slsqp",
                                              "phases.lift.costs[0].weight=2.5"])
    assert task.phases["lift"].nodes == 80
    assert task.solver.name == "scipy-slsqp"
    assert task.phases["lift"].costs[0].weight == 2.5
    with pytest.raises(SpecError) as info:
        load_spec(SPECS / "lift_2d.yaml", ["phases.lift.nodes=-3", "solver.nme=x", "nonsense"])
    messages = {(d.file, d.dotted_path): d.message for d in info.value.diagnostics}
    assert ("--set phases.lift.nodes=-3", "phases.lift.nodes") in messages
    assert ("--set solver.nme=x", "solver.nme") in messages
    assert any(f == "--set nonsense" for f, _ in messages)


@pytest.mark.parametrize("case, message", [("missing", "file not found"), ("directory", "directory")])
def test_file_problems(tmp_path, case, message):
    path = tmp_path / "nope.yaml" if case == "missing" else tmp_path
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert message in info.value.diagnostics[0].message


def test_binary_file(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(SpecError) as info:
        load_spec(path)
    assert "UTF-8" in info.value.diagnostics[0].message


def test_spec_error_is_a_value_error_and_lists_everything(tmp_path):
    path = tmp_path / "two.yaml"
    path.write_text(MINIMAL.replace("70 kg", "-70 kg").replace("control_points: 4", "control_points: 1"))
    with pytest.raises(ValueError) as info:
        load_spec(path)
    assert len(info.value.diagnostics) == 2
    assert "2 problems found" in str(info.value)


def test_yaml_anchors_and_merge_keys_work():
    text = MINIMAL.replace("phases:\n  lift:", "phases:\n  lift: &base").rstrip() + "\n  again:\n    <<: *base\n    nodes: 10\n"
    task = load_spec_text(text)
    assert task.phases["again"].nodes == 10
    assert task.phases["again"].duration == pytest.approx(1.2)
