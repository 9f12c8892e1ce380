"""Specs that scale with the subject: landmarks, relative quantities, postures by inverse kinematics.

The bundled lift and delivery write their targets relative to the subject
(fractions of stature, landmarks such as the toe tip, the load's size) and
compute their boundary postures from the task geometry, so one spec serves
statures 150-195 cm of both sexes.  The independent checks here use the
skeleton's numeric kinematics (numpy), not the CasADi expressions the
inverse kinematics solves with.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS
from motionspec import Skeleton
from motionspec.errors import SpecError
from motionspec.skeleton.build import build_load, build_skeleton
from motionspec.skeleton.landmarks import landmarks, standing_pose
from motionspec.spec.loader import load_spec, load_spec_text

BMI = 71.77 / 1.7546**2  # the paper's mean subject (23.3 kg/m^2), for the other statures
SUBJECTS = [(sex, stature) for sex in ("female", "male") for stature in (1.55, 1.75, 1.90)]


def subject_overrides(sex: str, stature: float) -> list[str]:
    mass = round(BMI * stature**2, 1)
    return [f"skeleton.subject.stature={stature}m", f"skeleton.subject.mass={mass}kg", f"skeleton.subject.sex={sex}"]


def subject_id(case) -> str:
    return f"{case[0]}-{round(case[1] * 100)}cm"


# ---------------------------------------------------------------- landmarks
@pytest.mark.parametrize("sex, stature", SUBJECTS, ids=[subject_id(c) for c in SUBJECTS])
def test_landmarks_are_measured_on_the_standing_model(sex, stature):
    sk = Skeleton.from_preset("sagittal-14dof", stature=stature, mass=BMI * stature**2, sex=sex)
    marks = landmarks(sk, {"stature": stature})
    q = standing_pose(sk)
    assert marks["vertex_height"] == pytest.approx(stature, abs=1e-9)  # the top of the head
    assert marks["stature"] == stature
    for point in ("heel_r", "ball_r", "toe_r", "grip"):
        p = sk.point_position(point, q)
        assert marks[f"{point}_x"] == pytest.approx(p[0], abs=1e-12)
        assert marks[f"{point}_height"] == pytest.approx(p[2], abs=1e-12)
    assert min(marks[f"{p}_height"] for p in ("heel_r", "ball_r", "toe_r")) == pytest.approx(0.0, abs=1e-12)
    assert marks["toe_x"] == marks["toe_r_x"] == marks["toe_l_x"]  # the unsided name where both sides agree
    assert marks["knuckle_height"] == marks["grip_height"]  # the preset's alias
    assert marks["foot_length"] == pytest.approx(marks["toe_x"] - marks["heel_x"])
    assert marks["foot_length"] == pytest.approx(0.152 * stature)  # the preset's foot (Drillis & Contini)
    assert marks["ankle_height"] < marks["knee_height"] < marks["hip_height"] < marks["elbow_height"] < stature
    assert marks["body_weight"] == pytest.approx(sk.total_mass * sk.gravity)


# ---------------------------------------------------------------- relative quantities
def test_bundled_targets_move_with_the_subject():
    """A --set of the stature moves the box and foot targets the spec writes relative to the subject."""
    tall = load_spec(SPECS / "lift_2d.yaml", subject_overrides("male", 1.90))
    short = load_spec(SPECS / "lift_2d.yaml", subject_overrides("female", 1.55))
    for task, stature in ((tall, 1.90), (short, 1.55)):
        sk = build_skeleton(task.skeleton)
        q = standing_pose(sk)
        toe_x = sk.point_position("toe_r", q)[0]
        terms = {t.key: t.params for t in task.phases["lift"].constraints}
        assert terms["box_on_floor"].x == pytest.approx(toe_x + 0.5 * 0.24 + 0.075)
        assert terms["box_on_floor"].z == pytest.approx(0.13)
        assert terms["box_at_waist"].z == pytest.approx(0.5414 * stature)
        heel = terms["foot_contact"].targets[0]
        assert heel.point == "heel_r" and heel.x == pytest.approx(sk.point_position("heel_r", q)[0])
        resolved = task.references.resolved_user()
        assert resolved["box_waist_z"] == {"value": pytest.approx(0.5414 * stature), "unit": "m"}


def test_the_delivery_walks_at_the_paper_subjects_froude_number():
    """The delivery's gait times scale with the square root of stature (equal v^2 / (g h)); the lift's do not."""
    paper = load_spec(SPECS / "box_delivery_2d.yaml")
    for sex, stature in (("male", 1.90), ("female", 1.55)):
        task = load_spec(SPECS / "box_delivery_2d.yaml", subject_overrides(sex, stature))
        scale = (stature / 1.7546) ** 0.5
        for phase, seconds in (("carry", 0.5), ("transition_1", 0.8), ("transition_2", 0.6)):
            assert paper.phases[phase].duration == pytest.approx(seconds, rel=1e-12)
            assert task.phases[phase].duration == pytest.approx(seconds * scale, rel=1e-12)
        assert task.phases["lift"].duration == task.phases["unload"].duration == 1.2
        speeds = [t.references.resolved_user()["walking_speed"]["value"] for t in (paper, task)]
        assert speeds[1] ** 2 / stature == pytest.approx(speeds[0] ** 2 / 1.7546, rel=1e-9)


def test_quantities_may_use_earlier_ones_and_units(tmp_path):
    text = _spec_with("quantities:\n  step: 0.2736 stature\n  speed: step / (0.5 s)\n  lean: 10 deg\n",
                      "tracking", "{values: {pelvis_tx: speed}, tolerance: 0.25 speed, quantity: qd}")
    task = load_spec_text(text)
    params = task.phases["lift"].constraints[0].params
    assert params.values["pelvis_tx"] == f"{0.2736 * 1.75 / 0.5!r} meter / second"
    assert task.references.resolved_user()["lean"]["value"] == pytest.approx(math.radians(10))


@pytest.mark.parametrize("quantities, value, field, message, hint", [
    ("  box_x: tooe_x + 8 cm\n", "box_x", ("quantities", "box_x"), "unknown name 'tooe_x'", "did you mean 'toe_x'"),
    ("  h: 2 m\n", "2 m", ("quantities", "h"), "'h' is a unit name", "not a unit"),
    ("  stature: 2 m\n", "2 m", ("quantities", "stature"), "already a landmark", "pick another name"),
    ("", "0.5 load_mass", ("phases", "lift", "constraints", 0, "params", "x"), "is not a length (it evaluates to 5 kg)",
     "units of a length"),
    ("", "step / 0.5 s", ("phases", "lift", "constraints", 0, "params", "x"), "unknown name 'step'", ""),
], ids=["typo", "unit-name", "landmark-name", "dimension", "undefined"])
def test_a_wrong_quantity_is_located_with_a_fix(quantities, value, field, message, hint):
    text = _spec_with(f"quantities:\n{quantities}" if quantities else "", "load_position",
                      f"{{at: start, x: {value}, z: 0.13 m}}")
    with pytest.raises(SpecError) as info:
        load_spec_text(text, "task.yaml")
    found = [d for d in info.value.diagnostics if d.path == field]
    assert found, [d.path for d in info.value.diagnostics]
    said = found[0].message + " " + found[0].hint  # a field's error carries its fix in the message
    assert message in said and hint in said
    assert found[0].line is not None and found[0].file == "task.yaml"
    assert info.value.exit_code == 1


def test_a_use_of_a_broken_quantity_points_to_it():
    text = _spec_with("quantities:\n  box_x: tooe_x + 8 cm\n", "load_position", "{at: start, x: box_x, z: 0.13 m}")
    with pytest.raises(SpecError) as info:
        load_spec_text(text)
    use = next(d for d in info.value.diagnostics if d.path[-1] == "x")
    assert "has an error of its own" in use.message and "quantities.box_x" in use.message


def test_an_invalid_subject_reports_itself_not_every_landmark_use():
    text = _spec_with("", "load_position", "{at: start, x: toe_x + 8 cm, z: 0.5 load_height}").replace(
        "mass: 70 kg", "mass: -70 kg")
    with pytest.raises(SpecError) as info:
        load_spec_text(text)
    assert [d.dotted_path for d in info.value.diagnostics] == ["skeleton.subject.mass"]


def test_summary_records_the_subject_and_the_resolved_quantities(tmp_path, run_cli):
    out = tmp_path / "out"
    spec = tmp_path / "task.yaml"
    spec.write_text(_spec_with("quantities:\n  reach: 0.3 stature\n", "posture",
                               "{at: start, ik: {x: reach, z: 0.5 stature, reference: stand_holding}}"))
    result = run_cli("solve", str(spec), "-o", str(out), "--no-cache", "--set", "phases.lift.nodes=6")
    assert result.returncode in (0, 3), result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["subject"] == {"stature": 1.75, "mass": 70.0, "sex": "male", "strength_z": 0.0}
    assert summary["quantities"] == {"reach": {"value": pytest.approx(0.525), "unit": "m"}}


def _spec_with(quantities: str, term: str, params: str) -> str:
    return (f"version: 1\nname: t\n"
            "skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}\n"
            "load: {name: box, mass: 10 kg, depth: 0.24 m, width: 0.34 m, height: 0.26 m, grip: {point: grip}}\n"
            f"{quantities}"
            "phases:\n  lift:\n    duration: 1 s\n    transcription: {bspline: {control_points: 4}}\n"
            "    costs: [{name: torque_squared}]\n"
            f"    constraints:\n      - name: {term}\n        params: {params}\n")


# ---------------------------------------------------------------- postures by inverse kinematics
def _ik_postures():
    cases = []
    for spec in ("lift_2d.yaml", "box_delivery_2d.yaml"):
        for sex, stature in SUBJECTS:
            cases.append(pytest.param(spec, sex, stature, id=f"{spec[:-5]}-{subject_id((sex, stature))}"))
    return cases


@pytest.mark.parametrize("spec, sex, stature", _ik_postures())
def test_every_bundled_ik_posture_holds_the_box_with_feet_flat_and_balanced(spec, sex, stature):
    """Checked with numpy kinematics: the load centre on target, soles on the floor where the subject stands,
    the box clear of every body circle, static COM 2 cm inside the foot, legs equal, joints in range."""
    task = load_spec(SPECS / spec, subject_overrides(sex, stature))
    sk = build_skeleton(task.skeleton)
    load = build_load(task.load, sk)
    standing = standing_pose(sk)
    checked = 0
    for phase in task.phases.values():
        for term in phase.constraints:
            if term.name != "posture" or term.params.ik is None:
                continue
            ik = term.params.ik
            ((_, q_map),) = term.plugin().guess(sk, load)
            q = np.array([q_map[d] for d in sk.dof_names])
            grip = sk.point_position("grip", q)
            np.testing.assert_allclose([grip[0], grip[2]], [ik.x, ik.z], atol=1e-6)  # level box: centre at the grip
            heel = sk.point_position("heel_r", q)
            np.testing.assert_allclose(heel, sk.point_position("heel_r", standing), atol=1e-6)
            for point in ("ball_r", "toe_r", "heel_l", "ball_l", "toe_l"):
                assert abs(sk.point_position(point, q)[2]) < 1e-6, point
            for c in sk.points_of_kind("collision"):
                centre = sk.point_position(c.name, q)
                assert math.hypot(ik.x - centre[0], ik.z - centre[2]) >= 0.12 + c.radius - 1e-6, c.name
            com = _static_com_x(sk, q, load.mass, ik.x)
            assert sk.point_position("heel_r", q)[0] + 0.02 - 1e-6 <= com <= sk.point_position("toe_r", q)[0] - 0.02 + 1e-6
            for left, right in sk.mirror_pairs:
                assert q[sk.dof_index[left]] == pytest.approx(q[sk.dof_index[right]], abs=1e-7)
            for j, value in zip(sk.joints, q):
                assert j.limits[0] - 1e-7 <= value <= j.limits[1] + 1e-7, j.name
            checked += 1
    assert checked == (2 if spec == "lift_2d.yaml" else 4)


def _static_com_x(sk, q, load_mass: float, load_x: float) -> float:
    kin = sk.kinematics(q)
    moment = sum(b.mass * (np.asarray(kin.bodies[b.name].p, dtype=float).ravel()
                           + np.asarray(kin.bodies[b.name].R, dtype=float) @ np.asarray(b.com))[0]
                 for b in sk.bodies.values() if b.mass > 0)
    return float((moment + load_mass * load_x) / (sk.total_mass + load_mass))


def test_ik_reproduces_the_postures_the_specs_used_to_type():
    """For the paper's subject the IK start posture is the squat-stoop the lift spec typed in whole degrees
    (found then by SLSQP with finite differences in 33 s; here by IPOPT with exact derivatives)."""
    task = load_spec(SPECS / "lift_2d.yaml")
    sk = build_skeleton(task.skeleton)
    load = build_load(task.load, sk)
    start = next(t for t in task.phases["lift"].constraints if t.name == "posture" and t.params.at == "start")
    ((_, q),) = start.plugin().guess(sk, load)
    typed = {"pelvis_tilt": 47, "lumbar": 42, "shoulder": 88, "elbow": 15, "hip_r": 104, "knee_r": 87,
             "ankle_r": 30, "mtp_r": 0}
    for dof, deg in typed.items():
        assert math.degrees(q[dof]) == pytest.approx(deg, abs=0.6), dof


def test_each_ik_posture_is_solved_once_per_process(monkeypatch):
    """Checking the spec and building its phase need the same two postures, on skeletons built apart: two IK
    solves, not four; another subject is solved anew, and the shared solution cannot be changed."""
    from collections import OrderedDict

    from motionspec.compile.problem import build_problem
    from motionspec.skeleton import ik

    solved = []
    solve = ik._solve
    monkeypatch.setattr(ik, "_SOLVED", OrderedDict())
    monkeypatch.setattr(ik, "_solve", lambda *args: solved.append(args[1]) or solve(*args))
    task = load_spec(SPECS / "lift_2d.yaml")
    assert len(solved) == 2
    problem = build_problem(task, "lift")
    assert len(solved) == 2
    start = next(t.plugin for t in problem.constraints if t.name == "posture")
    q = start._ik_posture(problem.skeleton, problem.load).q
    with pytest.raises(ValueError):
        q[0] = 0.0
    load_spec(SPECS / "lift_2d.yaml", subject_overrides("female", 1.55))
    assert len(solved) == 4 and solved[2] != solved[0]


def test_an_unreachable_box_is_a_located_spec_error():
    text = _spec_with("", "posture", "{at: start, ik: {x: 1.5 m, z: 0.13 m, reference: squat}}")
    with pytest.raises(SpecError) as info:
        load_spec_text(text, "task.yaml")
    (problem,) = info.value.diagnostics
    assert problem.path == ("phases", "lift", "constraints", 0, "params", "ik")
    assert "no posture" in problem.message and "move the target nearer" in problem.hint


def test_landmarks_command_lists_references_and_ik_postures(run_cli):
    result = run_cli("skeleton", "landmarks", str(SPECS / "lift_2d.yaml"), "--set", "skeleton.subject.stature=160cm")
    assert result.returncode == 0, result.stderr
    assert "knuckle_height" in result.stdout and "box_floor_x" in result.stdout
    assert "lift.posture at start (ik, reference squat)" in result.stdout


# ---------------------------------------------------------------- the lift for every subject
@pytest.fixture(scope="module", params=SUBJECTS, ids=[subject_id(c) for c in SUBJECTS])
def lift_for_subject(request, tmp_path_factory, run_cli):
    sex, stature = request.param
    out = tmp_path_factory.mktemp("lift") / "out"
    args = [a for o in subject_overrides(sex, stature) for a in ("--set", o)]
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "--no-cache", *args)
    return request.param, out, result


@pytest.mark.slow
def test_the_bundled_lift_solves_for_every_subject(lift_for_subject):
    """Optimal, no plausibility warning, contact physics, the box picked up from rest on its floor mark."""
    from contact_physics import assert_contact_physics
    from motionspec.results.trajectory import read_csv

    (sex, stature), out, result = lift_for_subject
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "optimal"
    assert summary["checks"]["warnings"] == []
    assert summary["subject"]["stature"] == stature and summary["subject"]["sex"] == sex
    table = read_csv(out / "phases" / "lift" / "trajectory.csv")
    task = load_spec(SPECS / "lift_2d.yaml", subject_overrides(sex, stature))
    sk = build_skeleton(task.skeleton)
    assert_contact_physics(table, sk, mu=0.5)
    floor_x = summary["quantities"]["box_floor_x"]["value"]
    assert abs(table["box.x"][0] - floor_x) <= 0.01 + 1e-6 and abs(table["box.z"][0] - 0.13) <= 0.01 + 1e-6
    assert abs(table["box.z"][-1] - 0.5414 * stature) <= 0.02 + 1e-6
    speeds = np.abs([table[f"qd.{d}"][[0, -1]] for d in sk.dof_names])
    assert speeds.max() < 1e-6  # at rest at both ends
