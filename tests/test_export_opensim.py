"""The OpenSim exports read by OpenSim itself (the optional ``opensim`` package: ``pip install motionspec[opensim]``).

``.mot``/``.sto`` are read back with OpenSim's ``TimeSeriesTable`` and ``Storage``; the ``.osim`` model is
loaded and its inverse dynamics (OpenSim's ``InverseDynamicsSolver``, Simbody underneath) compared with
motionspec's: on random states of every preset with each kind of held load, and on the solved lift with
its ground reactions applied from the exported ``.sto`` — a third engine beside MuJoCo and Pinocchio.

OpenSim cannot share a process with casadi (both wheels ship a ``libcasadi.so.3.7``; see
``opensim_worker.py``), so it runs in a subprocess, and this file never imports it: without the package
the tests are skipped.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import random_states

if importlib.util.find_spec("opensim") is None:
    pytest.skip("the optional 'opensim' package is not installed (pip install motionspec[opensim])",
                allow_module_level=True)

WORKER = Path(__file__).with_name("opensim_worker.py")


def opensim(task: str, folder: Path, **request):
    """The answer of ``opensim_worker.py`` to ``task`` (run in a fresh process)."""
    folder = Path(folder)
    ask, answer = folder / f"{task}.request.json", folder / f"{task}.answer.json"
    ask.write_text(json.dumps({"task": task, **request}, default=lambda v: np.asarray(v).tolist()))
    done = subprocess.run([sys.executable, str(WORKER), str(ask), str(answer)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return json.loads(answer.read_text())

PRESETS = [("sagittal-14dof", 1.7546, 71.77, "male"), ("sagittal-5link", 1.616, 51.4, "female"),
           ("spatial-40dof", 1.75, 72.0, "male")]
# every preset with each kind of held load; a level-held load is exported for a planar arm only
CASES = [(preset, kind) for preset in PRESETS for kind in (None, "rigid", "level")
         if not (kind == "level" and preset[0] == "spatial-40dof")]


def _source(skeleton, load, q, name="motion"):
    from motionspec.results.export.source import ExportSource

    table = {"time": np.arange(q.shape[1]) * 0.01, **{f"q.{d}": q[i] for i, d in enumerate(skeleton.dof_names)}}
    return ExportSource(name, skeleton, load, table)


def _load(skeleton, kind: str):
    """A 10 kg box at the grip: welded (rigid, turned 20 deg) or held level with its centre 5 cm in front."""
    from motionspec.dynamics.loads import LevelLoad, box_load
    from motionspec.dynamics.spatial import Placement

    grip = skeleton.points["grip"] if "grip" in skeleton.points else skeleton.points["grip_r"]
    size = (0.24, 0.34, 0.26)
    if kind == "rigid":
        return box_load(10.0, size, grip.body, Placement.from_xyz_rpy(grip.position, (0.0, 0.35, 0.0)))
    box = box_load(10.0, size, grip.body)
    return LevelLoad("box", grip.body, grip.position, 10.0, (0.05, 0.0, -0.02), box.inertia, size)


def _table_states(source, table, samples, gradient=None) -> list[dict]:
    """OpenSim states (time, coordinate values) of the result table's rows ``samples``."""
    names = source.skeleton.dof_names
    states = []
    for k in samples:
        q, qd, qdd = (np.array([table[f"{kind}.{d}"][k] for d in names]) for kind in ("q", "qd", "qdd"))
        states.append({"time": float(table["time"][k]), "values": _values(source, q, qd, qdd, gradient)})
    return states


def _worst_and_peak(sk, table, samples, taus) -> tuple[dict, dict]:
    """Per DOF (the toes left out: their contact is not in the .sto), the largest difference between OpenSim's
    generalized forces ``taus`` at ``samples`` and ours, and our largest magnitude (N m or N)."""
    from motionspec.results.export.names import opensim_coordinates

    worst, peak = {}, {}
    for k, theirs in zip(samples, taus):
        for c in opensim_coordinates(sk):
            if c.dof.startswith("mtp"):
                continue
            ours = c.sign * table[f"tau.{c.dof}"][k]
            worst[c.dof] = max(worst.get(c.dof, 0.0), abs(theirs[c.model_name] - ours))
            peak[c.dof] = max(peak.get(c.dof, 0.0), abs(ours))
    return worst, peak


def _values(source, q, qd, qdd, gradient=None) -> dict[str, tuple[float, float, float]]:
    """OpenSim coordinate -> (q, qd, qdd) for one state, the level hinge's from its (linear) angle, whose
    ``gradient`` (``_level_gradient``) may be given."""
    from motionspec.results.export.mot import level_column
    from motionspec.results.export.names import opensim_coordinates

    sk = source.skeleton
    out = {}
    for c in opensim_coordinates(sk):
        i = sk.dof_index[c.dof]
        out[c.model_name] = (c.sign * q[i], c.sign * qd[i], c.sign * qdd[i])
    level = level_column(_source(sk, source.load, q[:, None]))
    if level is not None:
        gradient = _level_gradient(source) if gradient is None else gradient
        out[level[0]] = (level[1][0], gradient @ qd, gradient @ qdd)
    return out


def _level_gradient(source) -> np.ndarray:
    """d(hinge angle)/dq: the angle is linear in q for a planar arm (a sum of joint angles)."""
    from motionspec.skeleton.poses import level_hinge

    sk = source.skeleton
    hinge = level_hinge(sk, source.load.body)
    q0 = np.zeros((sk.n_dof, 1))
    step = np.eye(sk.n_dof)
    return np.array([hinge.angles(sk, q0 + step[:, [i]])[0] - hinge.angles(sk, q0)[0] for i in range(sk.n_dof)])


@pytest.mark.parametrize("preset, load_kind", CASES, ids=[f"{p[0]}-{k}" for p, k in CASES])
def test_osim_inverse_dynamics_matches_ours(preset, load_kind, tmp_path):
    """Random states inside the joint ranges: OpenSim's generalized forces equal ours (signs as mapped); for
    spatial-40dof through its CustomJoints (the six-DOF floating base, the hips, shoulders, ...)."""
    from motionspec import Skeleton
    from motionspec.results.export.names import opensim_coordinates
    from motionspec.results.export.osim import write_osim

    name, stature, mass, sex = preset
    sk = Skeleton.from_preset(name, stature=stature, mass=mass, sex=sex)
    load = _load(sk, load_kind) if load_kind else None
    states = list(random_states(sk, 8, seed=3))
    source = _source(sk, load, np.array([q for q, _, _ in states]).T)
    write_osim(source, tmp_path / "model.osim")
    gradient = _level_gradient(source) if load_kind == "level" else None
    answer = opensim("inverse_dynamics", tmp_path, model=str(tmp_path / "model.osim"),
                     states=[{"time": 0.0, "values": _values(source, q, qd, qdd, gradient)} for q, qd, qdd in states])
    assert set(answer["coordinates"]) == {c.model_name for c in opensim_coordinates(sk)} | (
        {"box_level"} if load_kind == "level" else set())
    worst = 0.0
    for (q, qd, qdd), theirs in zip(states, answer["tau"]):
        ours = sk.inverse_dynamics(q, qd, qdd, loads=[load] if load else [])
        for c in opensim_coordinates(sk):
            reference = c.sign * ours[sk.dof_index[c.dof]]
            worst = max(worst, abs(theirs[c.model_name] - reference) / max(1.0, abs(reference)))
    assert worst < 1e-8, f"largest relative difference {worst:.2e}"


@pytest.fixture(scope="module")
def lift_files(solved_lift, tmp_path_factory):
    from motionspec.results.export import export

    folder = tmp_path_factory.mktemp("opensim")
    return {f: export(solved_lift, f, folder / f"lift.{f}") for f in ("mot", "sto", "osim")}


def test_mot_reads_back_with_opensim(solved_lift, lift_files, tmp_path):
    from motionspec.results.io import read_csv

    table = opensim("read_mot", tmp_path, path=str(lift_files["mot"]))
    labels = table["labels"]
    assert labels[:3] == ["pelvis_tx", "pelvis_ty", "pelvis_tilt"]
    assert {"lumbar_extension", "hip_flexion_r", "knee_angle_l", "arm_flex_r", "arm_flex_l", "box_level"} <= set(labels)
    ours = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    columns = {name: np.array(values) for name, values in table["columns"].items()}
    assert np.allclose(table["time"], ours["time"])
    assert np.allclose(columns["knee_angle_r"], np.degrees(ours["q.knee_r"]), rtol=1e-12, atol=1e-12)  # Rajagopal
    assert np.allclose(columns["pelvis_tilt"], -np.degrees(ours["q.pelvis_tilt"]), atol=1e-12)  # posterior positive
    assert np.allclose(columns["pelvis_ty"], ours["q.pelvis_tz"])  # metres, y up
    assert table["inDegrees"] == "yes"


def test_sto_reads_back_with_opensim_storage(solved_lift, lift_files, tmp_path):
    from motionspec.results.io import read_csv

    storage = opensim("read_sto", tmp_path, path=str(lift_files["sto"]))
    labels = storage["labels"]
    per_foot = [f"{side}_ground_{kind}{axis}" for side in "rl" for kind in ("force_v", "force_p", "torque_")
                for axis in "xyz"]
    assert labels == ["time", *per_foot]
    ours = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    assert storage["size"] == len(ours["time"])

    def column(name):
        return np.array(storage["columns"][name])

    vertical = column("r_ground_force_vy") + column("l_ground_force_vy")  # OpenSim's y is up
    assert np.allclose(vertical, ours["grf.z"], rtol=1e-9, atol=1e-6)
    forward = column("r_ground_force_vx") + column("l_ground_force_vx")
    assert np.allclose(forward, ours["grf.x"], rtol=1e-9, atol=1e-6)
    heel, toe = ours["heel_r.x"], ours["toe_r.x"]
    cop = column("r_ground_force_px")
    assert np.all((cop >= heel - 1e-6) & (cop <= toe + 1e-6)), "each foot's centre of pressure lies under it"
    assert np.allclose(column("r_ground_force_py"), 0.0)  # on the floor


def test_osim_inverse_dynamics_of_the_solved_lift_matches_ours(solved_lift, lift_files, tmp_path):
    """The lift's motion and its ground reactions (from the .sto, one force per foot on its hind-foot): OpenSim's
    joint moments equal ours and the floating base needs no residual.  The toe joint is left out: the .sto
    gives a foot one force, so the fore-foot's own share, which loads the toe joint, is on the hind-foot."""
    from motionspec.results.export.source import read_source
    from motionspec.results.io import read_csv

    source = read_source(solved_lift)
    sk = source.skeleton
    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    samples = range(0, len(table["time"]), 4)
    gradient = _level_gradient(source)
    answer = opensim("inverse_dynamics", tmp_path, model=str(lift_files["osim"]),
                     states=_table_states(source, table, samples, gradient),
                     external={"sto": str(lift_files["sto"]), "bodies": {"r_": "hindfoot_r", "l_": "hindfoot_l"}})
    worst, peak = _worst_and_peak(sk, table, samples, answer["tau"])
    assert peak["lumbar"] > 50 and peak["hip_r"] > 50  # a real lift, not a standing pose
    assert max(worst.values()) < 1e-3, {d: f"{v:.2e} N m" for d, v in worst.items()}


def test_inverse_dynamics_tool_on_the_exported_files(solved_lift, lift_files, tmp_path):
    """OpenSim's own tool, from the files alone (it differentiates the .mot's angles by splines): the joint
    moments follow ours within 1 % of their peaks away from the ends (measured: 0.17 N m of 185 N m at the
    lumbar joint), within 5 % everywhere (the splines' end derivatives are poorer)."""
    from motionspec.results.export.names import opensim_coordinates
    from motionspec.results.io import read_csv

    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    result = opensim("id_tool", tmp_path, model=str(lift_files["osim"]), mot=str(lift_files["mot"]),
                     sto=str(lift_files["sto"]), bodies={"r_": "hindfoot_r", "l_": "hindfoot_l"},
                     start=float(table["time"][0]), end=float(table["time"][-1]), results=str(tmp_path))
    assert np.allclose(result["time"], table["time"])
    inner = slice(10, len(table["time"]) - 10)  # the spline's end derivatives are poor
    signs = {c.model_name: (c.dof, c.sign) for c in opensim_coordinates(read_source_skeleton(solved_lift))}
    for name in ("lumbar_extension", "arm_flex", "elbow_flex", "hip_flexion_r", "knee_angle_r", "ankle_angle_l"):
        dof, sign = signs[name]
        theirs = np.array(result["columns"][f"{name}_moment"])
        ours = sign * table[f"tau.{dof}"]
        peak = np.max(np.abs(ours))
        assert np.max(np.abs(theirs[inner] - ours[inner])) < 0.01 * peak, name
        assert np.max(np.abs(theirs - ours)) < 0.05 * peak, name


def test_external_loads_file_applies_the_sto_in_opensim(solved_lift, lift_files, tmp_path):
    """The ExternalLoads file written beside the .sto, read by OpenSim: one force per foot on the body the .osim
    has, in ground, naming the .sto's columns and the .sto itself (relative: found from another folder); the
    InverseDynamicsTool run with it gives the moments of the same run with loads built in OpenSim (to 1e-9 N m)
    and so motionspec's, as in test_inverse_dynamics_tool_on_the_exported_files."""
    from motionspec.results.export.sto import external_loads_path

    xml = external_loads_path(lift_files["sto"])
    assert xml == lift_files["sto"].with_name("lift_external_loads.xml") and xml.exists()
    loads = opensim("read_external_loads", tmp_path, path=str(xml))
    assert loads["datafile"] == lift_files["sto"].name
    sto_labels = set(opensim("read_sto", tmp_path, path=str(lift_files["sto"]))["labels"])
    assert set(loads["forces"]) == {"right", "left"}
    for name, side in (("right", "r"), ("left", "l")):
        force = loads["forces"][name]
        assert force["body"] == f"hindfoot_{side}" and force["force_in"] == force["point_in"] == "ground"
        assert force["source"] == lift_files["sto"].name
        for kind in ("force", "point", "torque"):
            assert {force[kind] + axis for axis in "xyz"} <= sto_labels, (name, kind)

    from motionspec.results.export.names import opensim_coordinates
    from motionspec.results.io import read_csv

    table = read_csv(solved_lift / "phases" / "lift" / "trajectory.csv")
    common = dict(model=str(lift_files["osim"]), mot=str(lift_files["mot"]), start=float(table["time"][0]),
                  end=float(table["time"][-1]))
    (tmp_path / "ours").mkdir()
    (tmp_path / "built").mkdir()
    ours = opensim("id_tool", tmp_path / "ours", external_loads=str(xml), results=str(tmp_path / "ours"), **common)
    built = opensim("id_tool", tmp_path / "built", sto=str(lift_files["sto"]), bodies={"r_": "hindfoot_r",
                    "l_": "hindfoot_l"}, results=str(tmp_path / "built"), **common)
    assert set(ours["columns"]) == set(built["columns"])
    for name, values in ours["columns"].items():
        assert np.allclose(values, built["columns"][name], atol=1e-9), name
    inner = slice(10, len(table["time"]) - 10)
    signs = {c.model_name: (c.dof, c.sign) for c in opensim_coordinates(read_source_skeleton(solved_lift))}
    for name in ("lumbar_extension", "hip_flexion_r", "knee_angle_r", "ankle_angle_l"):
        dof, sign = signs[name]
        theirs, reference = np.array(ours["columns"][f"{name}_moment"]), sign * table[f"tau.{dof}"]
        peak = np.max(np.abs(reference))
        assert peak > 20 and np.max(np.abs(theirs[inner] - reference[inner])) < 0.01 * peak, name
    residual = np.max(np.abs(ours["columns"]["pelvis_ty_force"]))
    assert residual < 0.01 * np.max(np.abs(table["grf.z"])), f"vertical residual {residual:.1f} N"


def read_source_skeleton(directory):
    from motionspec.results.export.source import read_source

    return read_source(directory).skeleton


# ------------------------------------------------------------------------------------- the 3D model solved
@pytest.fixture(scope="module")
def solved_squat_3d(tmp_path_factory):
    """specs/squat_3d.yaml (spatial-40dof) solved once, and its .mot, .sto and .osim exports (about a minute)."""
    from conftest import SPECS
    from motionspec.pipeline import solve_task
    from motionspec.results.export import export
    from motionspec.results.files import prepare_output, write_results
    from motionspec.spec.loader import load_spec

    spec = SPECS / "squat_3d.yaml"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MOTIONSPEC_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        task = load_spec(spec)
        outcomes = solve_task(task)
    out = tmp_path_factory.mktemp("squat_3d") / "squat"
    prepare_output(out, False, phases=list(task.phases))
    write_results(out, task, outcomes, 1.0, str(spec))
    folder = tmp_path_factory.mktemp("opensim_3d")
    return out, {f: export(out, f, folder / f"squat.{f}") for f in ("mot", "sto", "osim")}


FEET_3D = {"r_": "rearfoot_r", "l_": "rearfoot_l"}  # each foot's force (.sto) on its rear foot


@pytest.mark.slow
def test_osim_inverse_dynamics_of_the_solved_3d_squat_matches_ours(solved_squat_3d, tmp_path):
    """The squat's exact states and its ground reactions (the .sto, one force per foot on its rear foot): OpenSim's
    generalized forces equal ours through the six-DOF floating base, which needs no residual.  The toe joints
    are left out: the forefoot's share of a foot's force, which loads them, is on the rear foot here."""
    from motionspec.results.export.source import read_source
    from motionspec.results.io import read_csv

    out, files = solved_squat_3d
    source = read_source(out)
    sk = source.skeleton
    table = read_csv(out / "phases" / "squat" / "trajectory.csv")
    samples = range(0, len(table["time"]), 5)
    answer = opensim("inverse_dynamics", tmp_path, model=str(files["osim"]), states=_table_states(source, table, samples),
                     external={"sto": str(files["sto"]), "bodies": FEET_3D})
    assert set(answer["coordinates"]) == set(sk.dof_names)
    worst, peak = _worst_and_peak(sk, table, samples, answer["tau"])
    assert peak["knee_flexion_r"] > 20 and peak["hip_flexion_l"] > 5  # a real squat
    assert max(worst[d] for d in sk.floating_dofs) < 1e-3  # no residual on the base
    assert max(worst.values()) < 1e-3, {d: f"{v:.2e}" for d, v in worst.items() if v >= 1e-3}


@pytest.mark.slow
def test_inverse_dynamics_tool_on_the_exported_3d_files(solved_squat_3d, tmp_path):
    """OpenSim's own tool from the .mot and .sto alone (it differentiates the angles by splines): the joint
    moments follow ours within 1 % of their peaks away from the ends and 5 % everywhere, as in 2D (a joint
    that carries less than a tenth of the largest moment, like the hip's abduction in a symmetric squat,
    against the largest: measured 0.05 N m inside, 0.26 N m at an end, of 37 N m at the knee), and the
    floating base's residual stays under 0.1 % of the weight away from the ends and 0.2 % at them (measured:
    0.17 N inside, 0.87 N at an end, of 706 N)."""
    from motionspec.results.io import read_csv

    out, files = solved_squat_3d
    table = read_csv(out / "phases" / "squat" / "trajectory.csv")
    result = opensim("id_tool", tmp_path, model=str(files["osim"]), mot=str(files["mot"]), sto=str(files["sto"]),
                     bodies=FEET_3D, start=float(table["time"][0]), end=float(table["time"][-1]),
                     results=str(tmp_path))
    assert np.allclose(result["time"], table["time"])
    inner = slice(10, len(table["time"]) - 10)
    largest = max(np.max(np.abs(table[f"tau.{d}"])) for d in ("lumbar_flexion", "hip_flexion_r", "knee_flexion_r"))
    for dof in ("lumbar_flexion", "hip_flexion_r", "knee_flexion_r", "hip_abduction_l", "ankle_dorsiflexion_l",
                "shoulder_flexion_r", "pelvis_tz", "pelvis_ty", "pelvis_tilt"):
        kind = "force" if dof.startswith("pelvis_t") and dof != "pelvis_tilt" else "moment"
        theirs = np.array(result["columns"][f"{dof}_{kind}"])
        ours = table[f"tau.{dof}"]
        if dof.startswith("pelvis"):  # ours has no residual on the base; OpenSim's (from its splines) against the
            weight = sk_weight(out)  # weight: N, and N m for a lever of 1 m
            assert np.max(np.abs(ours)) < 1e-6 * weight
            assert np.max(np.abs(theirs[inner])) < 1e-3 * weight, dof
            assert np.max(np.abs(theirs)) < 2e-3 * weight, dof  # the splines' ends
            continue
        peak = np.max(np.abs(ours))
        scale = peak if peak > 0.1 * largest else largest  # a small moment: the error of the whole body's splines
        assert np.max(np.abs(theirs[inner] - ours[inner])) < 0.01 * scale, dof
        assert np.max(np.abs(theirs - ours)) < 0.05 * scale, dof


def sk_weight(directory) -> float:
    """The subject's weight (N) of a results directory."""
    from motionspec.results.export.source import read_source

    sk = read_source(directory).skeleton
    return sk.total_mass * sk.gravity
