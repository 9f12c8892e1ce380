"""Ground reactions from motion against MuJoCo: a forward simulation of the exported model with its own contacts.

The model (``skeleton.to_mjcf()``) gets small spheres at the contact-set points of the feet, colliding with the
floor (friction 0.5, MuJoCo's pyramid), implicit joint damping and PD joint torques holding a posture on the
right leg (left foot lifted) while the arm and trunk swing.  After a 0.3 s settling transient the body leans
forward on its right foot, and at about 0.8 s the left foot lands.  The recorded q, q-dot, q-ddot go into
``estimate_grf``; MuJoCo's contact forces per foot are the reference.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

RADIUS = 0.005  # m, contact spheres
FRICTION = "0.5 0.005 0.0001"


def _contact_model(skeleton):
    from xml.etree import ElementTree as ET

    root = ET.fromstring(skeleton.to_mjcf())
    option = root.find("option")
    option.remove(option.find("flag"))  # contacts on
    option.set("integrator", "implicitfast")
    for joint in root.iter("joint"):  # damping and armature on the actuated joints only: the base rows stay exact
        if joint.get("name") in skeleton.actuated_dofs:
            joint.set("damping", "5" if joint.get("name").startswith("mtp") else "30")
            joint.set("armature", "0.01")
    floor = root.find("worldbody/geom[@name='floor']")
    floor.set("contype", "0")
    floor.set("conaffinity", "1")
    floor.set("friction", FRICTION)
    bodies = {b.get("name"): b for b in root.iter("body")}
    for foot in skeleton.roles.feet:
        for name in foot.force_points():
            point = skeleton.points[name]
            centre = np.asarray(point.position) + np.array([0.0, 0.0, RADIUS])
            ET.SubElement(bodies[point.body], "geom", name=f"sphere_{name}", type="sphere", size=repr(RADIUS),
                          pos=" ".join(repr(float(v)) for v in centre), contype="1", conaffinity="0",
                          friction=FRICTION, condim="3")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def _simulate(skeleton, q0, seconds=1.0, settle=0.3, every=10):
    """Samples (after ``settle``) of t, q, qd, qdd and each foot's contact force (N, world) from MuJoCo."""
    model = _contact_model(skeleton)
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    index = skeleton.dof_index
    act = [index[d] for d in skeleton.actuated_dofs]
    gains = np.array([60.0 if skeleton.dof_names[i].startswith("mtp") else 2000.0 for i in act])
    foot_of = {mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b): n
               for n, foot in enumerate(skeleton.roles.feet) for b in foot.bodies}
    out = {"t": [], "q": [], "qd": [], "qdd": [], "f": []}
    for step in range(int(round(seconds / model.opt.timestep))):
        t = data.time
        ref = q0.copy()
        ref[index["shoulder"]] += 0.6 * np.sin(2 * np.pi * 1.5 * t)
        ref[index["lumbar"]] += 0.2 * np.sin(2 * np.pi * 1.0 * t)
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[act] = gains * (ref[act] - data.qpos[act])
        mujoco.mj_forward(model, data)
        if step % every == 0 and t >= settle - 1e-9:
            forces = np.zeros((len(skeleton.roles.feet), 3))
            for i in range(data.ncon):
                contact = data.contact[i]
                local = np.zeros(6)
                mujoco.mj_contactForce(model, data, i, local)
                world = contact.frame.reshape(3, 3).T @ local[:3]  # on geom2, from geom1
                for geom, sign in ((contact.geom1, -1.0), (contact.geom2, 1.0)):
                    body = model.geom_bodyid[geom]
                    if body in foot_of:
                        forces[foot_of[body]] += sign * world
            for key, value in (("t", t), ("q", data.qpos.copy()), ("qd", data.qvel.copy()),
                               ("qdd", data.qacc.copy()), ("f", forces)):
                out[key].append(value)
        mujoco.mj_step(model, data)
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def simulated(lift_skeleton):
    from motionspec.motion.grf import estimate_grf
    from motionspec.motion.source import Motion

    sk = lift_skeleton
    index = sk.dof_index
    q0 = np.zeros(sk.n_dof)
    q0[index["hip_l"]], q0[index["knee_l"]] = np.radians(50.0), np.radians(60.0)  # left foot up
    q0[index["pelvis_tilt"]] = 0.25  # lean forward, legs kept vertical: the COM over the mid-foot
    q0[index["hip_r"]] += 0.25
    q0[index["hip_l"]] += 0.25
    q0[index["shoulder"]] = 0.3
    q0[index["pelvis_tz"]] = -min(sk.point_position(n, q0)[2] for n in sk.roles.feet[0].force_points()) - 5e-4
    rec = _simulate(sk, q0)
    motion = Motion(rec["t"], rec["q"].T, rec["qd"].T, rec["qdd"].T, tuple(sk.dof_names), "mujoco", "mujoco")
    estimate = estimate_grf(sk, motion, None)
    feet = []
    for foot in sk.roles.feet:
        index = [estimate.feet.groups.index(b) for b in foot.bodies]
        feet.append(estimate.body_wrenches[:, index].sum(axis=1))
    return rec, estimate, feet


def test_in_single_support_the_foot_force_equals_mujocos_contact_force(simulated):
    rec, e, (right, _) = simulated
    left_points = [i for i, n in enumerate(e.feet.names) if n.endswith("_l")]
    single = (np.abs(rec["f"][:, 1]).max(axis=1) == 0.0) & ~e.active[:, left_points].any(axis=1)
    assert single.sum() >= 30  # 0.3 s of single support
    assert e.feasible[single].all()
    reference = rec["f"][single, 0][:, [0, 2]]
    ours = right[single][:, [0, 2]]
    assert np.max(np.abs(ours - reference).max(axis=1) / np.abs(reference).max(axis=1)) < 1e-6


def test_in_double_support_the_split_error_is_reported(simulated, capsys):
    """Not asserted to vanish: the split is not unique (min sum |F|^2 against MuJoCo's soft contacts)."""
    rec, e, (right, left) = simulated
    double = (rec["f"][:, 0, 2] > 0.05 * e.weight) & (rec["f"][:, 1, 2] > 0.05 * e.weight)
    assert double.sum() >= 10 and e.feasible[double].all()
    total = right + left
    np.testing.assert_allclose(total[double][:, [0, 2]], rec["f"][double].sum(axis=1)[:, [0, 2]],
                               atol=1e-6 * e.weight)  # the total is still exact
    error = right[double, 2] - rec["f"][double, 0, 2]
    with capsys.disabled():
        print(f"\ndouble support ({double.sum()} frames): right-foot F_z split error RMS {np.sqrt(np.mean(error ** 2)):.1f} N,"
              f" max {np.abs(error).max():.1f} N ({100 * np.abs(error).max() / e.weight:.1f} % BW)")
