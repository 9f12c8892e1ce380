"""Exports of a solved result (docs/exports.md): the command, the API, and each file read back by another reader.

The lift (its box held level) is solved once (``conftest.solved_lift``).  The ``.mot`` is read back by
motionspec's own readers, the ``.sto`` checked against the trajectory's ground reactions, the GLB loaded
with trimesh (nodes, bounds) and its animation parsed from the file, the MJCF loaded in MuJoCo (keyframes,
the box level and where the trajectory puts it).  OpenSim's own readers and inverse dynamics are in
tests/test_export_opensim.py.
"""

from __future__ import annotations

import json
import shutil
import struct

import numpy as np
import pytest


@pytest.fixture(scope="module")
def lift(solved_lift, tmp_path_factory):
    """A copy of the solved lift (exports write into ``OUT/exports/``; the shared fixture stays as solved)."""
    out = tmp_path_factory.mktemp("exports") / "lift"
    shutil.copytree(solved_lift, out)
    return out


@pytest.fixture(scope="module")
def table(lift):
    from motionspec.results.io import read_csv

    return read_csv(lift / "phases" / "lift" / "trajectory.csv")


@pytest.fixture(scope="module")
def skeleton(lift):
    from motionspec.results.export.source import read_source

    return read_source(lift).skeleton


DEFAULT_NAMES = {"mot": "lift_2d.mot", "sto": "lift_2d_grf.sto", "osim": "lift_2d.osim", "glb": "lift_2d.glb",
                 "mjcf": "lift_2d.xml", "csv": "lift_2d.csv"}


def test_result_export_writes_each_format_into_out_exports(lift):
    import motionspec

    result = motionspec.load_result(lift)
    for fmt, name in DEFAULT_NAMES.items():
        assert result.export(fmt) == lift / "exports" / name
        assert (lift / "exports" / name).stat().st_size > 1000
    assert (lift / "exports" / "lift_2d_external_loads.xml").exists()  # beside the .sto: OpenSim's ExternalLoads
    assert motionspec.load_result(lift).summary == result.summary  # the results themselves are untouched


def test_cli_export_and_its_errors(lift, run_cli, tmp_path):
    done = run_cli("export", str(lift), "--format", "sto", "-o", str(tmp_path / "grf.sto"))
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"wrote {tmp_path / 'grf.sto'}" in done.stdout and (tmp_path / "grf.sto").exists()
    assert f"wrote {tmp_path / 'grf_external_loads.xml'}" in done.stdout
    done = run_cli("export", str(lift), "--format", "moot")
    assert done.returncode == 2 and "did you mean 'mot'" in done.stderr
    done = run_cli("export", str(tmp_path), "--format", "mot")
    assert done.returncode == 1 and "holds no results" in done.stderr
    done = run_cli("export", str(lift), "--format", "mot", "--phase", "lfit")
    assert done.returncode == 1 and "did you mean 'lift'" in done.stderr
    failed = tmp_path / "failed"  # the same files, as if the solver had stopped at its iteration limit
    shutil.copytree(lift, failed)
    summary = json.loads((failed / "summary.json").read_text())
    summary["status"] = summary["phases"][0]["status"] = "iteration_limit"
    (failed / "summary.json").write_text(json.dumps(summary))
    done = run_cli("export", str(failed), "--format", "mot")
    assert done.returncode == 0 and "did not converge (status iteration_limit)" in done.stderr


def test_result_export_writes_where_asked(lift, tmp_path):
    import motionspec

    result = motionspec.load_result(lift)
    path = result.export("csv", tmp_path / "motion.csv")
    assert path == tmp_path / "motion.csv"
    from motionspec.results.io import read_csv

    back, original = read_csv(path), read_csv(lift / "phases" / "lift" / "trajectory.csv")
    assert list(back) == list(original)
    assert all(np.array_equal(back[c], original[c]) for c in original)  # bit for bit
    with pytest.raises(motionspec.MotionspecError, match="no export format"):
        result.export("fbx", tmp_path / "x.fbx")
    with pytest.raises(motionspec.MotionspecError, match="does not exist"):
        result.export("mot", tmp_path / "missing" / "a.mot")


def test_several_phases_without_a_timeline_need_a_phase(lift, tmp_path):
    from motionspec.results.export import ExportError, export

    out = tmp_path / "two"
    shutil.copytree(lift, out)
    shutil.copytree(out / "phases" / "lift", out / "phases" / "lift_again")
    with pytest.raises(ExportError, match="--phase"):
        export(out, "mot")
    assert export(out, "mot", phase="lift_again").name == "lift_2d.lift_again.mot"


def test_mot_reads_back_with_motionspecs_readers(lift, table, skeleton, tmp_path):
    """Degrees, OpenSim names and signs; ``read_motion`` maps them back to the skeleton's q exactly."""
    from motionspec.motion.filtering import FilterOptions
    from motionspec.motion.mot import read_mot
    from motionspec.motion.source import read_motion
    from motionspec.results.export import export

    path = export(lift, "mot", tmp_path / "lift.mot")
    mot = read_mot(path)
    assert mot.in_degrees and mot.header["nRows"] == str(len(table["time"]))
    assert list(mot.columns)[:4] == ["time", "pelvis_tx", "pelvis_ty", "pelvis_tilt"]
    assert np.allclose(mot.columns["lumbar_extension"], -np.degrees(table["q.lumbar"]), atol=1e-12)
    assert np.array_equal(mot.columns["arm_flex_r"], mot.columns["arm_flex_l"])
    # the box's hinge undoes the hand's turn about +y: pelvis_tilt and lumbar turn about +y, shoulder and elbow about -y
    hand = table["q.pelvis_tilt"] + table["q.lumbar"] - table["q.shoulder"] - table["q.elbow"]
    assert np.allclose(np.radians(mot.columns["box_level"]), -hand, atol=1e-9)
    motion = read_motion(path, skeleton, FilterOptions(cutoff_hz=None))
    q = np.array([table[f"q.{d}"] for d in skeleton.dof_names])
    assert np.allclose(motion.q, q, atol=1e-12)


@pytest.mark.parametrize("preset", ["sagittal-14dof", "spatial-40dof"])
def test_external_loads_apply_each_foot_to_a_body_of_the_osim(preset, tmp_path):
    """Every preset with feet: one ExternalForce per foot, on its body nearest the ankle, which the exported
    .osim has; the identifiers name the .sto's columns; the data file is the .sto beside it."""
    from xml.etree import ElementTree as ET

    from motionspec import Skeleton
    from motionspec.results.export.osim import write_osim
    from motionspec.results.export.source import ExportError, ExportSource
    from motionspec.results.export.sto import external_loads_path, ground_reaction_columns, write_sto
    from motionspec.skeleton.mjcf import joint_chains

    sk = Skeleton.from_preset(preset, stature=1.75, mass=70.0)
    time = np.linspace(0.0, 1.0, 5)
    table = {"time": time, **{f"q.{d}": np.zeros_like(time) for d in sk.dof_names}}
    for foot in sk.roles.feet:
        for body in foot.bodies:
            for c in "xyz":
                table[f"grf.{body}.{c}"] = np.full_like(time, 300.0 if c == "z" else 0.0)
                table[f"grm.{body}.{c}"] = np.zeros_like(time)
    source = ExportSource("stand", sk, None, table)
    write_sto(source, tmp_path / "stand_grf.sto")
    loads = ET.parse(external_loads_path(tmp_path / "stand_grf.sto")).getroot().find("ExternalLoads")
    assert loads.findtext("datafile") == "stand_grf.sto"
    try:
        write_osim(source, tmp_path / "stand.osim")
        model_bodies = {b.get("name") for b in ET.parse(tmp_path / "stand.osim").getroot().iter("Body")}
    except ExportError:  # the 3D preset's floating base is not an OpenSim joint yet: the bodies it would have
        model_bodies = {chain[-1].child for chain in joint_chains(sk)}
    columns = set(ground_reaction_columns(source))
    forces = loads.find("objects").findall("ExternalForce")
    assert [f.get("name") for f in forces] == [foot.name for foot in sk.roles.feet]
    for force, foot in zip(forces, sk.roles.feet):
        body = force.findtext("applied_to_body")
        assert body in model_bodies and body in foot.bodies
        assert sk.parent_joint_of(body).parent not in foot.bodies  # the body nearest the ankle
        for kind in ("force_identifier", "point_identifier", "torque_identifier"):
            assert {force.findtext(kind) + a for a in "xyz"} <= columns, kind
        assert force.findtext("data_source_name") == "stand_grf.sto"


def test_sto_holds_each_foot_and_adds_up_to_the_ground_reaction(lift, table, tmp_path):
    """The feet's forces sum to the total; force, centre of pressure and free moment give back its moment."""
    from motionspec.motion.mot import read_mot
    from motionspec.results.export import export
    from motionspec.results.export.names import TO_OPENSIM

    sto = read_mot(export(lift, "sto", tmp_path / "grf.sto")).columns
    moment = np.zeros((len(table["time"]), 3))
    force = np.zeros_like(moment)
    for side in "rl":
        F = np.column_stack([sto[f"{side}_ground_force_v{a}"] for a in "xyz"]) @ TO_OPENSIM  # back to motionspec's
        p = np.column_stack([sto[f"{side}_ground_force_p{a}"] for a in "xyz"]) @ TO_OPENSIM
        T = np.column_stack([sto[f"{side}_ground_torque_{a}"] for a in "xyz"]) @ TO_OPENSIM
        assert np.allclose(p[:, 2], 0.0) and np.allclose(T[:, :2], 0.0)  # on the floor, about the vertical
        force += F
        moment += np.cross(p, F) + T
    assert np.allclose(force, np.column_stack([table[f"grf.{a}"] for a in "xyz"]), atol=1e-6)
    assert np.allclose(moment, np.column_stack([table[f"grm.{a}"] for a in "xyz"]), atol=1e-6)


def _glb_json(data: bytes) -> tuple[dict, bytes]:
    """The JSON and binary chunks of a GLB file (glTF 2.0, section 4.4), read here independently."""
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2
    n, kind = struct.unpack_from("<II", data, 12)
    assert kind == 0x4E4F534A
    m, _ = struct.unpack_from("<II", data, 20 + n)
    return json.loads(data[20:20 + n]), data[28 + n:28 + n + m]


def _accessor(tree: dict, binary: bytes, index: int) -> np.ndarray:
    accessor = tree["accessors"][index]
    view = tree["bufferViews"][accessor["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[accessor["type"]]
    values = np.frombuffer(binary, dtype="<f4", count=accessor["count"] * width,
                           offset=view.get("byteOffset", 0) + accessor.get("byteOffset", 0))
    return values.reshape(accessor["count"], width)


def test_glb_loads_in_trimesh_and_its_animation_follows_the_motion(lift, table, skeleton, tmp_path):
    import trimesh

    from motionspec.results.export import export

    path = export(lift, "glb", tmp_path / "lift.glb")
    scene = trimesh.load(path)
    massive = [b for b in skeleton.bodies.values() if b.mass > 0]
    arm = {"upper_arm", "forearm_hand"}  # the preset's lumped arm, drawn as two (docs/exports.md)
    assert len(scene.graph.nodes_geometry) == len(massive) + len(arm) + 3  # segments, head, box, floor
    # glTF axes: y up, z to the subject's right.  At the first sample the figure crouches over the box.
    low, high = scene.bounds
    heel = table["heel_r.z"][0]
    assert low[1] == pytest.approx(-0.01, abs=1e-6)  # the floor slab's underside
    assert high[1] > skeleton.points["vertex"].position[2] + table["q.pelvis_tz"][0] - 0.6 > heel
    assert low[0] < table["heel_r.x"][0] - 0.9 and high[0] > table["toe_r.x"][0] + 0.9  # the floor's margin
    tree, binary = _glb_json(path.read_bytes())
    names = [n.get("name") for n in tree["nodes"]]
    (animation,) = tree["animations"]
    targets = {(names[c["target"]["node"]], c["target"]["path"]): animation["samplers"][c["sampler"]]
               for c in animation["channels"]}
    assert {n for n, _ in targets} == ({b.name for b in massive} - arm) | {f"{b}.{side}" for b in arm for side in "rl"} | {
        "box", "head"}
    sampler = targets[("box", "translation")]
    time = _accessor(tree, binary, sampler["input"])[:, 0]
    assert np.allclose(time, table["time"] - table["time"][0], atol=1e-6)
    box = _accessor(tree, binary, sampler["output"])  # the box's frame sits at the grip: its centre is offset
    assert np.allclose(box[:, 0], table["grip.x"], atol=1e-5) and np.allclose(box[:, 1], table["grip.z"], atol=1e-5)
    rotation = _accessor(tree, binary, targets[("box", "rotation")]["output"])
    assert np.allclose(np.abs(rotation[:, 3]), 1.0, atol=1e-6)  # held level: no rotation at any sample
    trunk = _accessor(tree, binary, targets[("trunk", "rotation")]["output"])
    pitch = 2 * np.arctan2(trunk[:, 2], trunk[:, 3])  # about glTF's z (to the right): forward pitch negative
    assert np.allclose(-pitch, table["angle.trunk_pitch"], atol=1e-5)


def _gltf(p) -> np.ndarray:
    """A point in motionspec's axes (x forward, y left, z up) in glTF's (x forward, y up, z right)."""
    return np.array([p[0], p[2], -p[1]])


def test_glb_head_stands_where_the_stick_figure_draws_it(lift, table, skeleton, tmp_path):
    """The head: a sphere whose top is the vertex, on the line from the shoulder, its diameter the head role's
    share of that distance (as figures.stick draws it); inside the scene's bounds; its node follows the trunk."""
    import trimesh

    from motionspec.dynamics.kinematics import point_position
    from motionspec.results.export import export

    path = export(lift, "glb", tmp_path / "lift.glb")
    scene = trimesh.load(path)
    tree, binary = _glb_json(path.read_bytes())
    names = [n.get("name") for n in tree["nodes"]]
    (animation,) = tree["animations"]
    targets = {(names[c["target"]["node"]], c["target"]["path"]): animation["samplers"][c["sampler"]]
               for c in animation["channels"]}
    centre = _accessor(tree, binary, targets[("head", "translation")]["output"])
    head = skeleton.roles.head
    for k in (0, len(table["time"]) // 2, len(table["time"]) - 1):
        kin = skeleton.kinematics(np.array([table[f"q.{d}"][k] for d in skeleton.dof_names]))
        vertex = point_position(kin, "trunk", skeleton.points[head.top].position)
        shoulder = kin.bodies[head.base].p
        top, base = _gltf(np.asarray(vertex, dtype=float)), _gltf(np.asarray(shoulder, dtype=float))
        radius = 0.5 * head.size * np.linalg.norm(top - base)
        assert np.linalg.norm(top - centre[k]) == pytest.approx(radius, abs=1e-5)  # touching the vertex ...
        along = (top - centre[k]) @ (top - base) / np.linalg.norm(top - base)
        assert along == pytest.approx(radius, abs=1e-5)  # ... on the line from the shoulder
    sphere = scene.geometry["head"]
    assert 0.08 < radius < 0.14  # a head's size for a 1.75 m subject
    node = scene.graph["head"][0]  # the head at the first sample, in the scene's frame
    vertices = trimesh.transform_points(sphere.vertices, node)
    low, high = scene.bounds
    assert np.all(vertices.min(axis=0) >= low - 1e-9) and np.all(vertices.max(axis=0) <= high + 1e-9)
    kin = skeleton.kinematics(np.array([table[f"q.{d}"][0] for d in skeleton.dof_names]))
    top = _gltf(np.asarray(point_position(kin, "trunk", skeleton.points[head.top].position), dtype=float))
    assert np.min(np.linalg.norm(vertices - top, axis=1)) < 0.02 * radius + 0.005  # the sphere reaches the vertex
    base = _gltf(np.asarray(kin.bodies[head.base].p, dtype=float))
    up = (top - base) / np.linalg.norm(top - base)
    assert np.max((vertices - top) @ up) < 1e-6  # nothing of the head or its neck above the vertex
    assert np.min((vertices - top) @ up) < -np.linalg.norm(top - base) + 0.05  # the neck reaches down to the base


def test_glb_spreads_the_sagittal_model_across(lift, table, skeleton, tmp_path):
    """Legs apart by the hip-joint centres, the lumped arm as two at the shoulder centres (glTF z is to the
    right), the box centred between the hands; the motion in the sagittal plane unchanged."""
    from motionspec.api.result import load_result
    from motionspec.results.export import export
    from motionspec.results.export.source import read_source
    from motionspec.skeleton.anthropometry import STATURE_FRACTIONS

    path = export(lift, "glb", tmp_path / "lift.glb")
    tree, binary = _glb_json(path.read_bytes())
    names = [n.get("name") for n in tree["nodes"]]
    (animation,) = tree["animations"]
    moved = {names[c["target"]["node"]]: _accessor(tree, binary, animation["samplers"][c["sampler"]]["output"])
             for c in animation["channels"] if c["target"]["path"] == "translation"}
    stature = load_result(lift).summary.subject.stature
    hip = 0.25 * STATURE_FRACTIONS["hip_width"] * stature  # half of half the hip width (docs/exports.md)
    shoulder = 0.4 * STATURE_FRACTIONS["shoulder_width"] * stature
    for body in ("thigh", "shank", "hindfoot", "forefoot"):
        assert np.allclose(moved[f"{body}_r"][:, 2], hip, atol=1e-6)
        assert np.allclose(moved[f"{body}_l"][:, 2], -hip, atol=1e-6)
    for side in "rl":  # a thigh's origin is the hip joint: the pelvis's origin, where the trajectory puts it
        assert np.allclose(moved[f"thigh_{side}"][:, 0], table["q.pelvis_tx"], atol=1e-6)
        assert np.allclose(moved[f"thigh_{side}"][:, 1], table["q.pelvis_tz"], atol=1e-6)
    assert np.allclose(moved["pelvis"][:, 2], 0.0, atol=1e-9) and np.allclose(moved["trunk"][:, 2], 0.0, atol=1e-9)
    for body in ("upper_arm", "forearm_hand"):
        assert np.allclose(moved[f"{body}.r"][:, 2], shoulder, atol=1e-6)
        assert np.allclose(moved[f"{body}.l"][:, 2], -shoulder, atol=1e-6)
        assert np.allclose(moved[f"{body}.r"][:, :2], moved[f"{body}.l"][:, :2], atol=1e-9)
    assert np.allclose(moved["box"][:, 2], 0.0, atol=1e-9)  # the load where the motion puts it: centred
    assert shoulder > 0.5 * read_source(lift).load.size[1]  # the hands beside the box, not inside it


def test_glb_of_a_model_with_width_is_not_spread():
    """The 3D preset has its own lateral geometry and the 5-link preset no sides: neither is spread."""
    from motionspec import Skeleton
    from motionspec.results.export.glb import lateral_spread

    for preset in ("spatial-40dof", "sagittal-5link"):
        spread = lateral_spread(Skeleton.from_preset(preset, stature=1.7, mass=60.0))
        assert not spread.copies and not spread.bars, preset


def test_mjcf_keyframes_replay_the_motion_with_the_box_held_level(lift, table, skeleton, tmp_path):
    mujoco = pytest.importorskip("mujoco")
    from motionspec.results.export import export

    model = mujoco.MjModel.from_xml_path(str(export(lift, "mjcf", tmp_path / "lift.xml")))
    n = len(table["time"])
    assert model.nkey == n and model.nq == skeleton.n_dof + 1  # the box's hinge
    assert np.allclose(model.key_time, table["time"])
    data = mujoco.MjData(model)
    box = model.body("box").id
    for k in range(0, n, 6):
        for dof in skeleton.dof_names:
            assert model.key_qpos[k, model.joint(dof).qposadr[0]] == table[f"q.{dof}"][k]
        mujoco.mj_resetDataKeyframe(model, data, k)
        mujoco.mj_forward(model, data)
        assert np.allclose(data.xmat[box].reshape(3, 3), np.eye(3), atol=1e-9)  # level
        centre = data.xipos[box]  # the box's centre of mass, where the trajectory puts the load
        assert np.allclose(centre, [table["box.x"][k], table["box.y"][k], table["box.z"][k]], atol=1e-9)
        assert np.allclose(data.site_xpos[model.site("grip").id], [table[f"grip.{a}"][k] for a in "xyz"], atol=1e-9)


@pytest.mark.parametrize("preset", ["sagittal-14dof", "sagittal-5link"])
def test_level_box_on_its_hinge_loads_the_arm_as_motionspecs_level_load(preset):
    """MuJoCo's inverse dynamics of the MJCF, the box's hinge turning against the hand (its rate the hand's
    rate negated), equals motionspec's with a ``LevelLoad``: the box translates, never rotates."""
    mujoco = pytest.importorskip("mujoco")
    from conftest import random_states

    from motionspec import Skeleton, box_load
    from motionspec.dynamics.loads import LevelLoad
    from motionspec.skeleton.poses import level_hinge

    sk = Skeleton.from_preset(preset, stature=1.75, mass=70.0)
    grip = sk.points["grip"]
    size = (0.24, 0.34, 0.26)
    load = LevelLoad("box", grip.body, grip.position, 10.16, (0.06, 0.0, -0.03), box_load(10.16, size, grip.body).inertia,
                     size)
    model = mujoco.MjModel.from_xml_string(sk.to_mjcf([load]))
    data = mujoco.MjData(model)
    hinge = level_hinge(sk, grip.body)
    zero = np.zeros((sk.n_dof, 1))
    gradient = np.array([hinge.angles(sk, zero + np.eye(sk.n_dof)[:, [i]])[0] - hinge.angles(sk, zero)[0]
                         for i in range(sk.n_dof)])  # the angle is linear in q for a planar arm
    adr = {name: model.joint(name).qposadr[0] for name in [*sk.dof_names, "box_level"]}
    for q, qd, qdd in random_states(sk, 10, seed=5):
        for vector, values, extra in ((data.qpos, q, hinge.angles(sk, q[:, None])[0]), (data.qvel, qd, gradient @ qd),
                                      (data.qacc, qdd, gradient @ qdd)):
            for i, dof in enumerate(sk.dof_names):
                vector[adr[dof]] = values[i]
            vector[adr["box_level"]] = extra
        mujoco.mj_inverse(model, data)
        theirs = np.array([data.qfrc_inverse[adr[d]] for d in sk.dof_names])
        ours = sk.inverse_dynamics(q, qd, qdd, loads=[load])
        assert np.max(np.abs(theirs - ours)) / max(1.0, np.max(np.abs(ours))) < 1e-8
        mujoco.mj_kinematics(model, data)
        assert np.allclose(data.xmat[model.body("box").id].reshape(3, 3), np.eye(3), atol=1e-12)


@pytest.fixture(scope="module")
def unload(tmp_path_factory):
    """The delivery's last phase alone: the box set down on the table (about 6 s of CPU)."""
    import motionspec

    from conftest import SPECS

    return motionspec.solve(SPECS / "box_delivery_2d.yaml", phases=["unload"], progress=False,
                            out=tmp_path_factory.mktemp("unload") / "out")


@pytest.mark.slow
def test_glb_of_the_unload_has_the_table_under_the_box(unload, tmp_path):
    import trimesh

    from motionspec.results.export.source import read_source

    source = read_source(unload.directory)
    (table,) = source.scenery
    scene = trimesh.load(unload.export("glb", tmp_path / "unload.glb"))
    low, high = scene.geometry["table"].bounds  # glTF axes: y up
    assert low[0] == pytest.approx(table.x) and high[0] == pytest.approx(table.x + table.width)
    assert low[1] == pytest.approx(table.z) and high[1] == pytest.approx(table.z + table.height)
    trajectory = unload.trajectory
    half_height = 0.5 * source.load.size[2]
    end = trajectory.iloc[-1]
    assert table.x < end["box.x"] < table.x + table.width  # set down over the table ...
    assert end["box.z"] - half_height == pytest.approx(table.z + table.height, abs=0.02)  # ... resting on its top


@pytest.fixture(scope="module")
def lift_and_hold(tmp_path_factory):
    """The lift, then standing still with the box, on one timeline (tests/test_graph.py's two phases)."""
    import motionspec

    from test_graph import TWO_PHASES

    folder = tmp_path_factory.mktemp("two")
    (folder / "two.yaml").write_text(TWO_PHASES, encoding="utf-8")
    return motionspec.solve(folder / "two.yaml", out=folder / "out", progress=False)


def test_a_stitched_motion_exports_whole_or_by_phase(lift_and_hold, tmp_path):
    mujoco = pytest.importorskip("mujoco")
    from motionspec.motion.mot import read_mot
    from motionspec.results.io import read_csv

    stitched = read_csv(lift_and_hold.directory / "trajectory.csv")
    assert list(dict.fromkeys(stitched["phase"])) == ["lift", "hold"]
    mot = read_mot(lift_and_hold.export("mot", tmp_path / "both.mot"))
    assert np.array_equal(mot.columns["time"], stitched["time"])
    assert np.allclose(mot.columns["hip_flexion_r"], np.degrees(stitched["q.hip_r"]))
    table = read_csv(lift_and_hold.export("csv", tmp_path / "both.csv"))
    assert list(table["phase"]) == list(stitched["phase"])  # the text column kept
    model = mujoco.MjModel.from_xml_path(str(lift_and_hold.export("mjcf", tmp_path / "both.xml")))
    assert model.nkey == len(stitched["time"])
    hold = read_csv(lift_and_hold.directory / "phases" / "hold" / "trajectory.csv")
    alone = read_mot(lift_and_hold.export("mot", tmp_path / "hold.mot", phase="hold"))
    assert np.array_equal(alone.columns["time"], hold["time"])


def test_a_sample_repeated_at_a_seam_is_exported_once():
    from motionspec.results.export.source import _increasing

    table = {"time": np.array([0.0, 0.1, 0.1, 0.2, 0.15, 0.3]), "q.x": np.arange(6.0), "phase": np.array(list("aabbbb"))}
    kept = _increasing(table)
    assert list(kept["time"]) == [0.0, 0.1, 0.2, 0.3] and list(kept["q.x"]) == [0, 1, 3, 5]
    assert list(kept["phase"]) == ["a", "a", "b", "b"]


def test_osim_of_a_box_between_two_hands_is_refused_with_what_to_do_instead():
    """A spatial-40dof model exports (its DH chains and six-DOF base as CustomJoints); a box held between both
    hands would close a loop in OpenSim: a located export error naming the formats that work, not a crash."""
    from test_two_hand_load import two_hand_box

    from motionspec import Skeleton
    from motionspec.results.export import ExportError
    from motionspec.results.export.osim import osim_text
    from motionspec.results.export.source import ExportSource

    sk = Skeleton.from_preset("spatial-40dof", stature=1.75, mass=72.0, sex="male")
    table = {"time": np.zeros(1), **{f"q.{d}": np.zeros(1) for d in sk.dof_names}}
    assert "<CustomJoint name=\"ground_pelvis\">" in osim_text(ExportSource("squat", sk, None, table))
    with pytest.raises(ExportError, match="between two hands.*'mjcf' or 'glb'"):
        osim_text(ExportSource("lift", sk, two_hand_box(sk), table))
