"""Plausibility checks (issue 10, item 7): each check triggered and not triggered on constructed tables,
and the report of a real solve (summary.json, console, a results directory read back)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS

from motionspec.results import checks as pc


@pytest.fixture(scope="module")
def skeleton():
    from motionspec import Skeleton

    return Skeleton.from_preset("sagittal-14dof", stature=1.7546, mass=71.77, sex="male")


def _standing(skeleton, n: int = 101, duration: float = 1.0) -> dict[str, np.ndarray]:
    """A plausible table: standing still at q = 0 on both feet, body weight on the floor under the ankles."""
    t = np.linspace(0.0, duration, n)
    table = {"time": t}
    for kind in ("q", "qd", "qdd", "tau"):
        for dof in skeleton.dof_names:
            table[f"{kind}.{dof}"] = np.zeros(n)
    for joint in skeleton.joints:  # upright, but a few degrees away from every limit (elbow, knee at 0)
        if joint.limits is not None:
            lo, hi = joint.limits
            table[f"q.{joint.name}"][:] = np.clip(0.0, lo + math.radians(5), hi - math.radians(5))
    dof = pc.lumbar_dof(skeleton)
    table[f"tau.{dof}"][:] = pc.static_moment(skeleton, [table[f"q.{d}"][0] for d in skeleton.dof_names], dof=dof)
    weight = skeleton.total_mass * skeleton.gravity
    table.update({"grf.x": np.zeros(n), "grf.y": np.zeros(n), "grf.z": np.full(n, weight),
                  "zmp.x": np.full(n, 0.02), "zmp.y": np.zeros(n),
                  "share.hindfoot_r": np.full(n, 0.5), "share.hindfoot_l": np.full(n, 0.5)})
    for side in "rl":
        for point, x in (("heel", -0.06), ("ball", 0.13), ("toe", 0.19)):
            table[f"{point}_{side}.x"] = np.full(n, x)
            table[f"{point}_{side}.y"] = np.zeros(n)
            table[f"{point}_{side}.z"] = np.zeros(n)
    for axis in "xyz":
        table[f"box.v{axis}"] = np.zeros(n)
    return table


def _by_name(found):
    return {c["name"]: c for c in found}


def test_every_check_has_the_documented_fields(skeleton):
    found = pc.phase_checks(_standing(skeleton), skeleton, "box", pc.PhaseFacts(grip=True, release=True))
    names = [c["name"] for c in found]
    assert names == ["joints_at_limit", "limits_between_nodes", "torque_within_strength", "friction_fore_aft", "friction_lateral",
                     "vertical_force_min", "cop_in_support", "foot_slip", "load_speed_grip", "load_speed_release",
                     "lumbar_moment"]
    for c in found:
        assert {"name", "value", "threshold", "unit", "status", "explanation"} <= set(c)
        assert c["status"] == "ok", c  # standing still is plausible
        assert isinstance(c["explanation"], str) and "\n" not in c["explanation"]
    json.dumps(found, allow_nan=False)


def test_joint_at_its_limit_for_more_than_ten_percent(skeleton):
    table = _standing(skeleton)
    lo, hi = skeleton.joint("hip_r").limits
    table["q.hip_r"][:9] = lo + math.radians(0.5)  # 9 % of the samples: not yet
    assert _by_name(pc.phase_checks(table, skeleton))["joints_at_limit"]["status"] == "ok"
    table["q.hip_r"][:12] = lo + math.radians(0.5)  # 12 %
    c = _by_name(pc.phase_checks(table, skeleton))["joints_at_limit"]
    assert c["status"] == "warn" and c["joints"] == {"hip_r": pytest.approx(12 / 101, abs=1e-4)}
    assert "hip_r 12 %" in c["explanation"]


def test_limit_violated_between_nodes(skeleton):
    table = _standing(skeleton)
    lo, _ = skeleton.joint("ankle_r").limits
    table["q.ankle_r"][40] = lo - math.radians(0.05)
    assert _by_name(pc.phase_checks(table, skeleton))["limits_between_nodes"]["status"] == "ok"
    table["q.ankle_r"][40] = lo - math.radians(0.3)
    c = _by_name(pc.phase_checks(table, skeleton))["limits_between_nodes"]
    assert c["status"] == "warn" and c["joint"] == "ankle_r" and c["value"] == pytest.approx(0.3)


def test_torque_beyond_static_strength_on_the_output_grid(skeleton):
    table = _standing(skeleton)
    assert _by_name(pc.phase_checks(table, skeleton))["torque_within_strength"]["status"] == "ok"
    hi = skeleton.joint("shoulder").effort_limits[1]
    lo = skeleton.joint("hip_r").effort_limits[0]
    table["tau.shoulder"][40] = 1.15 * hi  # a peak between two nodes
    table["tau.hip_r"][70] = 1.06 * lo  # the other direction
    table["tau.knee_r"][10] = 1.005 * skeleton.joint("knee_r").effort_limits[1]  # within the 1 % tolerance
    found = _by_name(pc.phase_checks(table, skeleton))["torque_within_strength"]
    assert found["status"] == "warn" and found["joint"] == "shoulder"
    assert found["value"] == pytest.approx(1.15, abs=1e-3)
    assert list(found["joints"]) == ["shoulder", "hip_r"]
    assert found["joints"]["hip_r"]["share"] == pytest.approx(1.06, abs=1e-3)
    assert found["joints"]["hip_r"]["limit_n_m"] == pytest.approx(lo, abs=0.01) and found["joints"]["shoulder"]["time_s"] == table["time"][40]
    assert "shoulder 115 %" in found["explanation"] and "hip_r 106 %" in found["explanation"]
    # a phase's strength_limits replaces the effort limit of the DOF it names
    stronger = pc.PhaseFacts(strengths={"shoulder": 1.2 * hi, "hip_r": 2.0 * abs(lo)})
    assert _by_name(pc.phase_checks(table, skeleton, facts=stronger))["torque_within_strength"]["status"] == "ok"


def test_torque_of_a_dynamic_strength_dof_is_judged_by_its_dynamic_strength(skeleton):
    from motionspec.results.ergonomics import dynamic_limits

    table = _standing(skeleton)
    table["qd.knee_r"][:] = 2.0  # flexing fast: weaker in flexion than the isometric peak
    lo, hi = dynamic_limits(table, skeleton, ["knee_r"])["knee_r"]
    table["tau.knee_r"][50] = 1.1 * hi[50]
    dynamic = pc.PhaseFacts(dynamic=("knee_r",))
    found = _by_name(pc.phase_checks(table, skeleton, facts=dynamic))["torque_within_strength"]
    assert found["status"] == "warn" and found["joints"]["knee_r"]["basis"] == "dynamic"
    assert found["value"] == pytest.approx(1.1, abs=1e-3)
    static = _by_name(pc.phase_checks(table, skeleton))["torque_within_strength"]
    assert static["value"] == pytest.approx(1.1 * hi[50] / skeleton.joint("knee_r").effort_limits[1], abs=1e-3)


def test_friction_ratio_fore_aft_and_lateral(skeleton):
    table = _standing(skeleton)
    weight = table["grf.z"][0]
    table["grf.x"][10] = 0.45 * weight
    table["grf.y"][20] = -0.4 * weight
    found = _by_name(pc.phase_checks(table, skeleton))
    assert found["friction_fore_aft"]["status"] == found["friction_lateral"]["status"] == "ok"
    table["grf.x"][10] = -0.6 * weight
    table["grf.y"][20] = 0.55 * weight
    found = _by_name(pc.phase_checks(table, skeleton))
    assert found["friction_fore_aft"]["status"] == "warn"
    assert found["friction_fore_aft"]["value"] == pytest.approx(0.6)
    assert found["friction_fore_aft"]["time_s"] == pytest.approx(0.1)
    assert found["friction_lateral"]["status"] == "warn"


def test_nearly_airborne(skeleton):
    table = _standing(skeleton)
    weight = skeleton.total_mass * skeleton.gravity
    table["grf.z"][50] = 0.06 * weight
    assert _by_name(pc.phase_checks(table, skeleton))["vertical_force_min"]["status"] == "ok"
    table["grf.z"][50] = 0.03 * weight
    c = _by_name(pc.phase_checks(table, skeleton))["vertical_force_min"]
    assert c["status"] == "warn" and c["value"] == pytest.approx(0.03) and c["time_s"] == pytest.approx(0.5)


def test_centre_of_pressure_outside_the_feet_in_contact(skeleton):
    table = _standing(skeleton)
    table["zmp.x"][30] = 0.19 + 0.004  # within the 5 mm tolerance in front of the toes
    assert _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]["status"] == "ok"
    table["zmp.x"][30] = 0.19 + 0.076  # the 7.6 cm in front of the toe
    c = _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]
    assert c["status"] == "warn" and c["value"] == pytest.approx(0.076) and c["time_s"] == pytest.approx(0.3)


def test_a_loaded_foot_sliding_on_the_floor(skeleton):
    """A sole point on the floor that moves while its foot carries load slides; lifted or unloaded, it may move."""
    table = _standing(skeleton)
    t = table["time"]
    slide = np.clip((t - 0.4) / 0.2, 0.0, 1.0) * 0.02  # the right heel moves 2 cm sideways in 0.2 s: 10 cm/s
    table["heel_r.y"] = slide.copy()
    c = _by_name(pc.phase_checks(table, skeleton))["foot_slip"]
    assert c["status"] == "warn" and c["point"] == "heel_r" and c["value"] == pytest.approx(0.1, rel=0.02)
    assert 0.4 <= c["time_s"] <= 0.6
    table["heel_r.y"] = slide / 10  # 1 cm/s: within the contact rows' tolerance between the nodes
    assert _by_name(pc.phase_checks(table, skeleton))["foot_slip"]["status"] == "ok"
    table["heel_r.y"] = slide.copy()
    table["heel_r.z"] = np.full(len(t), 0.02)  # 2 cm above the floor: the heel is lifted, not sliding
    assert _by_name(pc.phase_checks(table, skeleton))["foot_slip"]["status"] == "ok"
    table["heel_r.z"][:] = 0.0
    table["grf.z"][:] = 0.0  # nothing loaded (in flight): no check, as for the centre of pressure
    assert "foot_slip" not in _by_name(pc.phase_checks(table, skeleton))


def test_no_centre_of_pressure_where_almost_no_force_acts(skeleton):
    """At 1 % of body weight the ZMP is tens of metres away and means nothing: skipped, the airborne check warns."""
    table = _standing(skeleton)
    table["grf.z"][30] = 0.01 * table["grf.z"][30]
    table["zmp.x"][30] = 71.8  # the delivery's transition_1 before this check skipped such samples
    found = _by_name(pc.phase_checks(table, skeleton))
    assert found["cop_in_support"]["status"] == "ok"
    assert found["vertical_force_min"]["status"] == "warn"


def test_per_foot_centre_of_pressure_is_checked_against_its_own_foot(skeleton):
    """With per-body columns (grf.<body>.z, cop.<body>.x) a CoP under the *other* foot is outside."""
    table = _standing(skeleton)
    n = len(table["time"])
    for side, shift in (("r", 0.0), ("l", 0.5)):  # the left foot half a metre ahead
        for point in ("heel", "ball", "toe"):
            table[f"{point}_{side}.x"] = table[f"{point}_{side}.x"] + shift
        table[f"grf.hindfoot_{side}.z"] = np.full(n, 300.0)
        table[f"grf.hindfoot_{side}.x"] = np.zeros(n)
        table[f"cop.hindfoot_{side}.x"] = np.full(n, 0.05 + shift)
    assert _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]["status"] == "ok"
    table["cop.hindfoot_r.x"][5] = 0.55  # under the left foot: inside the union, outside its own foot
    c = _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]
    assert c["status"] == "warn" and c["contact"] == "hindfoot_r"


def test_polygon_support_in_3d():
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]])
    assert pc._outside(0.1, 0.05, square) == 0.0
    assert pc._outside(0.1, 0.15, square) == pytest.approx(0.05)


def test_load_speed_at_grip_and_release(skeleton):
    table = _standing(skeleton)
    table["box.vx"][0] = 0.05
    table["box.vz"][-1] = 0.08
    found = _by_name(pc.phase_checks(table, skeleton, "box", pc.PhaseFacts(grip=True, release=True)))
    assert found["load_speed_grip"]["status"] == found["load_speed_release"]["status"] == "ok"
    table["box.vz"][0] = 2.2  # the issue: the box on the floor moves at 2.2 m/s at t = 0
    table["box.vx"][-1] = 1.0
    found = _by_name(pc.phase_checks(table, skeleton, "box", pc.PhaseFacts(grip=True, release=True)))
    assert found["load_speed_grip"]["status"] == found["load_speed_release"]["status"] == "warn"
    assert found["load_speed_grip"]["value"] == pytest.approx(math.hypot(0.05, 2.2))
    # a phase joined to others at both ends (a carry) neither grips nor releases
    names = _by_name(pc.phase_checks(table, skeleton, "box", pc.PhaseFacts()))
    assert "load_speed_grip" not in names and "load_speed_release" not in names


def test_static_moment_of_a_stooped_posture(skeleton):
    """Holding a stoop still takes a lumbar moment; it is the moment of the upper body's weight."""
    dof = pc.lumbar_dof(skeleton)
    assert dof is not None
    q = np.zeros(skeleton.n_dof)
    assert pc.static_moment(skeleton, q, dof=dof) < 5.0  # upright: nearly nothing
    q[skeleton.dof_index["pelvis_tilt"]] = math.radians(45.0)
    bent = pc.static_moment(skeleton, q, dof=dof)
    assert bent > 30.0


def test_peak_lumbar_moment_against_the_static_moment(skeleton):
    dof = pc.lumbar_dof(skeleton)
    table = _standing(skeleton)
    table["q.pelvis_tilt"][:] = math.radians(45.0)
    static = pc.static_moment(skeleton, [table[f"q.{d}"][0] for d in skeleton.dof_names], dof=dof)
    table[f"tau.{dof}"][:] = np.linspace(0.5, 1.2, len(table["time"])) * static  # peak 1.2 x static
    c = _by_name(pc.phase_checks(table, skeleton))["lumbar_moment"]
    assert c["status"] == "ok" and c["value"] == pytest.approx(1.2) and c["static_n_m"] == pytest.approx(static)
    table[f"tau.{dof}"][:] = -0.6 * static  # sign does not matter, size does
    c = _by_name(pc.phase_checks(table, skeleton))["lumbar_moment"]
    assert c["status"] == "warn" and c["value"] == pytest.approx(0.6)


def test_seam_jumps(skeleton):
    """Seams are judged on the stitcher's records: both phases' values at the seam instant."""
    table = _standing(skeleton, n=201, duration=2.0)
    weight = skeleton.total_mass * skeleton.gravity

    def record(qdd, tau, grf):
        return [{"between": ["a", "b"], "time_s": 1.0, "max_jump": {"q": 0.0, "qd": 0.0, "qdd": qdd, "tau": tau,
                                                                     "grf": grf}}]

    found = _by_name(pc.motion_checks(table, record(20.0, 20.0, 0.04 * weight), skeleton))
    assert all(found[f"seam_{k}_jump"]["status"] == "ok" for k in ("qdd", "tau", "grf"))
    found = _by_name(pc.motion_checks(table, record(436.0, 291.0, 852.0), skeleton))  # the jumps
    for kind, value in (("qdd", 436.0), ("tau", 291.0), ("grf", 852.0)):
        assert found[f"seam_{kind}_jump"]["status"] == "warn"
        assert found[f"seam_{kind}_jump"]["value"] == pytest.approx(value)
    assert found["seam_grf_jump"]["time_s"] == 1.0
    # a steep but continuous force near a seam is not a jump: only the records count
    table["grf.z"][95:106] = np.linspace(0.0, weight, 11)
    found = _by_name(pc.motion_checks(table, record(0.0, 0.0, 0.0), skeleton))
    assert found["seam_grf_jump"]["status"] == "ok"


def test_cop_outside_its_own_body_is_flagged(skeleton):
    """A hindfoot pressing at the toes is outside its heel-ball support even though the toes are on the floor."""
    table = _standing(skeleton)
    n = len(table["time"])
    weight = skeleton.total_mass * skeleton.gravity
    for body in ("hindfoot_r", "forefoot_r", "hindfoot_l", "forefoot_l"):
        table[f"grf.{body}.x"] = np.zeros(n)
        table[f"grf.{body}.z"] = np.full(n, weight / 4)
        table[f"cop.{body}.x"] = np.full(n, 0.03 if body.startswith("hind") else 0.16)
    assert _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]["status"] == "ok"
    table["cop.hindfoot_r.x"][:] = 0.17  # on the toes: inside the foot, outside the hindfoot (heel -0.06 .. ball 0.13)
    c = _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]
    assert c["status"] == "warn" and c["contact"] == "hindfoot_r" and c["value"] == pytest.approx(0.04)
    table["grf.hindfoot_r.z"][:] = 0.005 * weight  # almost no force: its centre of pressure is not judged
    assert _by_name(pc.phase_checks(table, skeleton))["cop_in_support"]["status"] == "ok"


def test_warning_lines_name_the_phase():
    found = {"lift": [pc.check("x", 1.0, 0.5, "-", True, "too big"), pc.check("y", 0.1, 0.5, "-", False, "fine")]}
    assert pc.warnings(found, [pc.check("z", 2.0, 1.0, "-", True, "a seam")]) == ["lift: too big", "motion: a seam"]
    assert pc.check("x", math.nan, 0.5, "-", True, "?")["status"] == "ok"  # not computable is not a warning


# ------------------------------------------------------------------ a real solve
@pytest.fixture(scope="module")
def solved(tmp_path_factory, run_cli):
    out = tmp_path_factory.mktemp("plausibility") / "out"
    cache = tmp_path_factory.mktemp("cache")
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), env={"MOTIONSPEC_CACHE_DIR": str(cache)})
    assert result.returncode == 0, result.stdout + result.stderr
    return out, result.stdout


def test_summary_holds_the_checks_of_the_bundled_lift(solved):
    out, stdout = solved
    summary = json.loads((out / "summary.json").read_text())
    found = _by_name(summary["phases"][0]["checks"])
    assert {"joints_at_limit", "limits_between_nodes", "friction_fore_aft", "vertical_force_min", "cop_in_support",
            "load_speed_grip", "load_speed_release", "lumbar_moment"} <= set(found)
    assert found["limits_between_nodes"]["status"] == "ok"  # item 4: hull rows
    warned = [c for c in summary["phases"][0]["checks"] if c["status"] == "warn"]
    assert summary["checks"]["warnings"] == [f"lift: {c['explanation']}" for c in warned]
    if warned:
        assert f"plausibility: {len(warned)} warning" in stdout
        assert stdout.count("  ! lift: ") == len(warned)
    else:
        assert "plausibility: no warnings" in stdout


def test_checks_of_a_results_directory_read_back_match(solved):
    out, _ = solved
    summary = json.loads((out / "summary.json").read_text())
    again = pc.check_directory(out)
    assert again["warnings"] == summary["checks"]["warnings"]
    for ours, written in zip(again["phases"]["lift"], summary["phases"][0]["checks"]):
        assert ours["name"] == written["name"] and ours["status"] == written["status"]
        if ours["value"] is not None:
            assert ours["value"] == pytest.approx(written["value"], rel=1e-9, abs=1e-12)


def test_box_speed_at_grip_is_the_table_value(solved):
    from motionspec.results.trajectory import read_csv

    out, _ = solved
    table = read_csv(out / "phases" / "lift" / "trajectory.csv")
    summary = json.loads((out / "summary.json").read_text())
    found = _by_name(summary["phases"][0]["checks"])
    speed = math.sqrt(sum(table[f"box.v{a}"][0] ** 2 for a in "xyz"))
    assert found["load_speed_grip"]["value"] == pytest.approx(speed)
    assert found["load_speed_grip"]["status"] == ("warn" if speed > 0.1 else "ok")


def test_bundled_lift_starts_and_ends_at_rest(solved):
    """Issue 10, item 3: the box at rest at the grip and at the end, and the peak lumbar moment at least the static
    moment of the start posture (before: 2.2 m/s, 1 m/s, and 119 N m against 199 N m)."""
    out, _ = solved
    summary = json.loads((out / "summary.json").read_text())
    found = _by_name(summary["phases"][0]["checks"])
    assert found["load_speed_grip"]["value"] < 0.01 and found["load_speed_release"]["value"] < 0.01
    assert found["lumbar_moment"]["status"] == "ok"
    assert found["lumbar_moment"]["peak_n_m"] >= found["lumbar_moment"]["static_n_m"]
