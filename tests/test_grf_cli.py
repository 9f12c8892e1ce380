"""``motionspec grf``: files with the trajectory's column names; clear exit-1 errors for bad input."""

from __future__ import annotations

import numpy as np

from conftest import SPECS


def test_grf_of_a_results_directory_writes_the_trajectory_columns(solved_lift, tmp_path, run_cli):
    from motionspec.results.trajectory import read_csv

    out = tmp_path / "grf"
    result = run_cli("grf", str(solved_lift), "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert {p.name for p in out.iterdir()} == {"grf.csv", "grf.json", "grf.png"}
    table = read_csv(out / "grf.csv")
    trajectory = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    wrench_columns = {c for c in trajectory if c.split(".")[0] in ("grf", "grm", "cop")}
    assert wrench_columns and wrench_columns <= set(table)  # the same names per contact body
    assert {"tau.lumbar", "residual_after.pelvis_tz", "residual_before.pelvis_tz", "implied.grf.z",
            "lrf.forearm_hand.z", "feasible"} <= set(table)
    assert np.all(table["feasible"] == 1.0)
    np.testing.assert_allclose(table["grf.z"], trajectory["grf.z"], rtol=1e-6)  # the total is the solve's
    # centres of pressure under the soles (between heel and toe of that side)
    for side in ("r", "l"):
        for body in (f"hindfoot_{side}", f"forefoot_{side}"):
            cop = table[f"cop.{body}.x"]
            ok = ~np.isnan(cop)
            assert np.all(cop[ok] >= trajectory[f"heel_{side}.x"][ok] - 1e-9)
            assert np.all(cop[ok] <= trajectory[f"toe_{side}.x"][ok] + 1e-9)


def _write_table(path, table, skeleton, shift_z=0.0):
    from motionspec.results.io import write_columns

    cols = {"time": table["time"]}
    for d in skeleton.dof_names:
        cols[f"q.{d}"] = table[f"q.{d}"] + (shift_z if d == "pelvis_tz" else 0.0)
    write_columns(path, cols)


def test_a_trajectory_csv_in_flight_is_flagged_not_zeroed(solved_lift, tmp_path, run_cli):
    from motionspec import Skeleton
    from motionspec.results.trajectory import read_csv

    sk = Skeleton.from_preset("sagittal-14dof", stature=1.7546, mass=71.77)
    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    _write_table(tmp_path / "jump.csv", table, sk, shift_z=0.1)
    out = tmp_path / "jump-grf"
    result = run_cli("grf", str(tmp_path / "jump.csv"), "--spec", str(SPECS / "lift_2d.yaml"), "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert "contact cannot carry the motion at 121 of 121 frames" in result.stderr
    grf = read_csv(out / "grf.csv")
    assert np.all(grf["feasible"] == 0.0)
    assert np.all(np.abs(grf["residual_after.pelvis_tz"]) > 500.0)  # the body's weight, reported


def test_bad_motion_input_exits_1_naming_the_problem(solved_lift, tmp_path, run_cli):
    missing = run_cli("grf", str(tmp_path / "absent.mot"), "--spec", str(SPECS / "lift_2d.yaml"))
    assert missing.returncode == 1 and "no such file" in missing.stderr
    mot = tmp_path / "other.mot"
    mot.write_text("other\nversion=1\ninDegrees=yes\nendheader\ntime\thip_flexion_r\n0\t1\n0.01\t2\n0.02\t3\n")
    unknown = run_cli("grf", str(mot), "--spec", str(SPECS / "lift_2d.yaml"))
    assert unknown.returncode == 1 and "hip_flexion_r" in unknown.stderr and "Traceback" not in unknown.stderr
    no_spec = run_cli("grf", str(mot))
    assert no_spec.returncode == 1 and "--spec" in no_spec.stderr
    bad_hold = run_cli("grf", str(solved_lift), "--hold", "soon")
    assert bad_hold.returncode == 2 and "START:END" in bad_hold.stderr
