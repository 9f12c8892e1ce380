"""The complete 2D box delivery (paper 000): solved, stitched, and checked physically.

Every check runs on the bundled subject (paper 000's mean participant); with ``pytest -m study``
also on statures 155, 175 and 190 cm of both sexes (issue 10, item 6: 1-3 minutes each, so
not part of the default run; docs/subjects.md has the measured results).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SPECS
from contact_physics import assert_contact_physics, mujoco_torques

SPEC = SPECS / "box_delivery_2d.yaml"
FOOT_POINTS = ["heel", "ball", "toe"]


def _read_stitched(path):
    from motionspec.results.trajectory import read_csv

    table = read_csv(path)
    return table, table.pop("phase")


def _subjects():
    from test_subject_scaling import SUBJECTS, subject_id, subject_overrides

    yield pytest.param((), id="paper-subject")
    for case in SUBJECTS:
        yield pytest.param(tuple(subject_overrides(*case)), id=subject_id(case), marks=[pytest.mark.study])


# docs/subjects.md, "The gait's times and the toes": measured 2026-12-20.  Strict: the case that passes again makes
# its test fail, so that the docs get updated.
KNOWN_FAILURES = {
    ("test_loaded_feet_do_not_slide_and_torques_stay_within_strength_between_the_nodes", "female-190cm"):
        "the carry's mtp_l reaches 101.6 % of its strength 10 ms before the right heel strikes, between the last "
        "torque rows (at 95 %) and the landing node",
}


@pytest.fixture(autouse=True)
def _known_failure(request):
    """Mark the measured failures of ``KNOWN_FAILURES`` as strict expected failures (one test of one subject)."""
    callspec = getattr(request.node, "callspec", None)
    reason = KNOWN_FAILURES.get((request.node.originalname, callspec.id if callspec else None))
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))


@pytest.fixture(scope="module", params=list(_subjects()))
def delivery(request, tmp_path_factory, run_cli):
    overrides = request.param
    out = tmp_path_factory.mktemp("delivery") / "out"
    cache = tmp_path_factory.mktemp("cache")
    args = [a for o in overrides for a in ("--set", o)]
    result = run_cli("solve", str(SPEC), "-o", str(out), "-q", *args, env={"MOTIONSPEC_CACHE_DIR": str(cache)},
                     timeout=1200)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    table, phases = _read_stitched(out / "trajectory.csv")
    return out, summary, table, phases


def _task(summary):
    """The spec as solved (the subject of the summary)."""
    from motionspec.spec.loader import load_spec

    subject = summary["subject"]
    return load_spec(SPEC, [f"skeleton.subject.{key}={value}" for key, value in subject.items()])


def test_all_five_phases_are_optimal(delivery):
    _, summary, _, _ = delivery
    assert summary["status"] == "optimal"
    assert {p["name"]: p["status"] for p in summary["phases"]} == {
        "lift": "optimal", "carry": "optimal", "unload": "optimal", "transition_1": "optimal",
        "transition_2": "optimal"}
    order = [p["name"] for p in summary["phases"]]  # solve order: every edge's source before its target
    assert order.index("lift") < order.index("transition_1") and order.index("carry") < order.index("transition_1")
    assert order.index("carry") < order.index("transition_2") and order.index("unload") < order.index("transition_2")
    assert [s["slot"] for s in summary["timeline"]] == ["lift", "transition_1", "carry#1", "carry#2", "carry#3",
                                                          "transition_2", "unload"]
    for phase in summary["phases"]:
        assert phase["reference"]["source"] == "paper 000, Table 2"
        assert phase["max_constraint_violation"] < 1e-5  # IPOPT stops at 1e-6 scaled


def test_seams_are_continuous_in_q_and_qd(delivery):
    _, summary, table, phases = delivery
    assert len(summary["seams"]) == 6
    for seam in summary["seams"]:
        assert seam["max_jump"]["q"] < 1e-6, seam
        assert seam["max_jump"]["qd"] < 1e-6, seam
    dt = np.diff(table["time"])
    assert (dt > 0).all()
    # five steps: the left foot one step (0.48 m for the paper's subject), then two per foot each step after ->
    # both feet 4 steps ahead
    step = summary["quantities"]["step"]["value"]
    for side in "rl":
        assert table[f"heel_{side}.x"][-1] - table[f"heel_{side}.x"][0] == pytest.approx(4 * step, abs=0.01)


def test_feet_never_below_the_floor(delivery):
    _, _, table, _ = delivery
    for side in "rl":
        for point in FOOT_POINTS:
            assert table[f"{point}_{side}.z"].min() > -0.003  # the 2 mm contact band plus spline sag


def test_stance_feet_stay_still(delivery):
    """Wherever a hindfoot carries a real share of the weight, its heel does not slide."""
    _, _, table, phases = delivery
    weight = table["grf.z"].mean()
    for side in "rl":
        loaded = table[f"grf.hindfoot_{side}.z"] > 0.2 * weight
        for slot in np.unique(phases):
            mask = (phases == slot) & loaded
            if mask.sum() > 3:
                assert np.ptp(table[f"heel_{side}.x"][mask]) < 0.006, (slot, side)


def test_loaded_feet_do_not_slide_and_torques_stay_within_strength_between_the_nodes(delivery):
    """The plausibility report's slide and strength checks on the 100 Hz output grid: ``ground_contact``'s
    ``no_slip`` and ``torque_limits`` with ``between_nodes`` in the gait phases (before: ball_r slid at 12 cm/s
    in the carry, ankle_l reached 133 % of its strength; docs/delivery.md)."""
    _, summary, _, _ = delivery
    for phase in summary["phases"]:
        checks = {c["name"]: c for c in phase["checks"]}
        for name in ("foot_slip", "torque_within_strength"):
            assert checks[name]["status"] == "ok", (phase["name"], checks[name]["explanation"])


def test_contact_rows_hold_at_every_node(delivery):
    out, summary, _, _ = delivery
    for phase in summary["phases"]:
        lines = (out / "phases" / phase["name"] / "constraints.csv").read_text().splitlines()[1:]
        contact = [line for line in lines if line.startswith("ground_contact")]
        assert contact and max(float(line.rsplit(",", 1)[1]) for line in contact) < 1e-6


def test_every_foot_obeys_contact_physics_at_every_sample(delivery):
    from motionspec.skeleton.build import build_skeleton

    _, summary, table, _ = delivery
    # At every 100 Hz sample, within the 5 mm of tests/contact_physics.py: the carry holds the whole reaction
    # inside the single foot between the nodes too ('ground_contact.between_nodes'; without it the centre of
    # pressure ran 0.8 cm past the toes before heel strike).
    assert_contact_physics(table, build_skeleton(_task(summary).skeleton), mu=0.5)


def test_seams_continue_the_motion_and_the_ground_reaction(delivery):
    """Issue 10, item 5: the default (simultaneous) strategy joins q, q-dot, q-ddot and each foot's force."""
    _, summary, table, _ = delivery
    assert summary["strategy"] == "simultaneous"
    motion = {c["name"]: c for c in summary["checks"]["motion"]}
    weight = table["grf.z"].mean()
    assert motion["seam_grf_jump"]["value"] < 0.05 * weight
    assert motion["seam_qdd_jump"]["status"] == "ok"


def test_the_delivery_starts_and_ends_at_rest(delivery):
    _, _, table, _ = delivery
    for end in (0, -1):
        assert max(abs(table[f"box.v{a}"][end]) for a in "xz") < 1e-6


def test_carry_is_upright_with_a_flexed_stance_knee(delivery):
    """Issue 10, item 8: trunk within 10 deg of upright; the stance knee flexes in loading response."""
    _, _, table, phases = delivery
    carry = np.char.startswith(phases.astype(str), "carry")
    trunk = np.degrees(table["q.pelvis_tilt"] + table["q.lumbar"])[carry]
    assert np.abs(trunk).max() <= 10.0 + 0.1
    first = phases == "carry#1"  # the left leg is the stance leg: loading response in the first 35 % of the step
    n = int(first.sum())
    knee = np.degrees(table["q.knee_l"][first][: max(2, int(0.35 * n))])
    assert knee.max() >= 10.0 - 0.1 and knee.min() > -10.0 + 1.0  # flexed, and never at hyperextension


def test_box_does_not_enter_the_table(delivery):
    _, _, table, phases = delivery
    unload = phases == "unload"
    front = table["box.x"][unload] + 0.12
    bottom = table["box.z"][unload] - 0.13
    inside = (front > 0.36 + 1e-3) & (bottom < 0.5 - 1e-3)
    assert not inside.any()
    assert bottom[-1] == pytest.approx(0.5, abs=0.006)  # resting on the top at the end


def test_stitched_torques_match_mujoco(delivery):
    """tau.* of the stitched motion = MuJoCo inverse dynamics minus J^T of the box and every foot's wrench."""
    mujoco = pytest.importorskip("mujoco")
    from motionspec.skeleton.build import build_load, build_skeleton

    _, summary, table, _ = delivery
    task = _task(summary)
    sk = build_skeleton(task.skeleton)
    box = build_load(task.load, sk)
    model = mujoco.MjModel.from_xml_string(sk.to_mjcf())
    data = mujoco.MjData(model)
    dofs = sk.dof_names
    for i in range(0, len(table["time"]), 17):
        expected = mujoco_torques(model, data, table, i, dofs, box, sk.gravity)
        ours = np.array([table[f"tau.{d}"][i] for d in dofs])
        np.testing.assert_allclose(ours, expected, atol=1e-6 * max(1.0, np.abs(expected).max()))
