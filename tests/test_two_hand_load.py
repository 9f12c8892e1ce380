"""A box held level between two hands (``TwoHandLoad``): dynamics against Pinocchio, the spec, the constraints.

Pinocchio gets the two halves of the box's gravito-inertial force as external forces on the hand joints,
with the box's acceleration taken from Pinocchio's own frame accelerations of the two grip points, so the
check is independent of motionspec's kinematics.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_states, relative_error

BOX = (0.35, 0.65, 0.15)


@pytest.fixture(scope="module")
def spatial():
    from motionspec import Skeleton

    return Skeleton.from_preset("spatial-40dof", stature=1.7546, mass=71.77, sex="male")


def two_hand_box(sk, mass=12.0, offset=(0.02, 0.0, -0.01)):
    from motionspec.skeleton.build import build_load
    from motionspec.spec.models import LoadSpec

    spec = LoadSpec.model_validate({"mass": f"{mass} kg", "depth": f"{BOX[0]} m", "width": f"{BOX[1]} m",
                                    "height": f"{BOX[2]} m",
                                    "grip": {"point": ["grip_r", "grip_l"], "offset": [f"{v} m" for v in offset]}})
    return build_load(spec, sk)


def test_inverse_dynamics_with_the_box_between_the_hands_matches_pinocchio(spatial):
    pin = pytest.importorskip("pinocchio")
    from test_dynamics_pinocchio import pinocchio_model

    load = two_hand_box(spatial)
    model = pinocchio_model(spatial)
    frames = {}
    for name in ("grip_r", "grip_l"):
        point = spatial.points[name]
        jid = model.getJointId(_joint_of(spatial, point.body))
        frames[name] = (jid, model.addFrame(pin.Frame(name, jid, pin.SE3(np.eye(3), np.asarray(point.position)),
                                                      pin.FrameType.OP_FRAME)))
    data = model.createData()
    g = np.array([0.0, 0.0, -spatial.gravity])
    world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for q, qd, qdd in random_states(spatial, 10, seed=21):
        pin.forwardKinematics(model, data, q, qd, qdd)
        pin.updateFramePlacements(model, data)
        accel = [pin.getFrameClassicalAcceleration(model, data, fid, world).linear for _, fid in frames.values()]
        force = -load.mass * (0.5 * (accel[0] + accel[1]) - g)  # on the hands, shared equally
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for name, (jid, fid) in frames.items():
            R = data.oMi[jid].rotation
            f_local = R.T @ (0.5 * force)
            lever = np.asarray(spatial.points[name].position)
            fext[jid] = fext[jid] + pin.Force(f_local, np.cross(lever, f_local))
        reference = pin.rnea(model, data, q, qd, qdd, fext)
        assert relative_error(spatial.inverse_dynamics(q, qd, qdd, loads=[load]), reference) < 1e-8


def _joint_of(sk, body: str) -> str:
    return next(j.name for j in sk.joints if j.child == body)


def test_the_box_centre_is_midway_between_the_grips_and_each_hand_carries_half(spatial):
    from motionspec.dynamics.algebra import numpy_ops
    from motionspec.dynamics.kinematics import forward_kinematics

    load = two_hand_box(spatial, offset=(0.0, 0.0, 0.0))
    q, qd, qdd = next(random_states(spatial, 1, seed=3))
    kin = forward_kinematics(spatial, q, qd, qdd, numpy_ops())
    right, left = (spatial.point_position(n, q) for n in ("grip_r", "grip_l"))
    np.testing.assert_allclose(load.state(kin).p, 0.5 * (right + left), atol=1e-12)
    wrenches = load.wrenches(kin, spatial.gravity)
    assert [w.body for w in wrenches] == ["hand_r", "hand_l"]
    np.testing.assert_allclose(wrenches[0].force, wrenches[1].force, atol=1e-12)  # paper 001: within 2 N


def test_a_free_mass_scales_the_two_hand_load(spatial):
    from motionspec.dynamics.loads import reference_load_mass, with_mass

    load = with_mass(two_hand_box(spatial, mass=10.0), 25.0)
    assert load.mass == 25.0 and reference_load_mass(load) == 10.0
    assert load.inertia[0][0] == pytest.approx(25.0 * (BOX[1] ** 2 + BOX[2] ** 2) / 12.0)


@pytest.mark.parametrize("grip, message", [
    ({"point": ["grip_r", "grip_l"], "orientation": "rigid"}, "held level"),
    ({"point": ["grip_r", "grip_r"]}, "must differ"),
])
def test_a_two_hand_grip_is_level_between_two_points(grip, message):
    from pydantic import ValidationError

    from motionspec.spec.models import GripSpec

    with pytest.raises(ValidationError, match=message):
        GripSpec.model_validate(grip)


def test_an_unknown_second_grip_point_is_a_located_error(tmp_path, run_cli):
    from conftest import SPECS

    text = (SPECS / "max_lift_3d.yaml").read_text().replace("point: [grip_r, grip_l]", "point: [grip_r, grip_left]")
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    result = run_cli("check", str(spec))
    assert result.returncode == 1, result.stdout + result.stderr
    out = result.stdout + result.stderr
    assert "load.grip.point[1]" in out and "grip_left" in out and "grip_l" in out and "Traceback" not in out


def test_mjcf_replays_the_box_midway_between_the_hands(spatial):
    """The exported MJCF carries the box as a mocap body; each keyframe puts it at the grips' midpoint."""
    mujoco = pytest.importorskip("mujoco")
    load = two_hand_box(spatial, offset=(0.0, 0.0, 0.0))
    states = [q for q, _, _ in random_states(spatial, 3, seed=8)]
    q = np.stack(states, axis=1)
    m = mujoco.MjModel.from_xml_string(spatial.to_mjcf([load], motion=(np.arange(3) * 0.1, q)))
    d = mujoco.MjData(m)
    assert m.nmocap == 1 and m.nkey == 3
    for i in range(3):
        mujoco.mj_resetDataKeyframe(m, d, i)
        mujoco.mj_kinematics(m, d)
        midpoint = 0.5 * (d.site("grip_r").xpos + d.site("grip_l").xpos)
        np.testing.assert_allclose(d.body("box").xpos, midpoint, atol=1e-9)


@pytest.mark.parametrize("old, new, field, words", [
    ("targets: [{at: start, share: 0.5}, {at: end, share: 0.5}]\n      - name: grf_window",
     "targets: [{at: 0.3, share: 0.5}, {at: end, share: 0.5}]\n      - name: grf_window",
     "targets[0].at", ["0.3", "not a node time"]),
    ("bodies: [rearfoot_r, forefoot_r]", "bodies: [rearfoot_r, toes_r]", "bodies[1]", ["toes_r", "ground_contact"]),
    ("targets: [{at: start, share: 0.5}, {at: end, share: 0.5}]\n      - name: grf_window",
     "targets: [{at: start, share: 0.5, fz: 400 N}, {at: end, share: 0.5}]\n      - name: grf_window",
     "targets[0]", ["either as 'fz'"]),
    ("- name: grasp                   # eqs. 15-16: the hands the box's width apart, level (and square)",
     "- name: grasp\n        params: {points: [grip_r, palm1_l]}", "points[1]", ["palm1_l", "grip_l"]),
])
def test_grasp_and_grf_window_errors_name_the_field(old, new, field, words):
    from conftest import SPECS
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    text = (SPECS / "max_lift_3d.yaml").read_text()
    assert old in text
    with pytest.raises(SpecError) as info:
        load_spec_text(text.replace(old, new, 1), "bad.yaml")
    message = str(info.value)
    assert field in message and all(w in message for w in words), message
