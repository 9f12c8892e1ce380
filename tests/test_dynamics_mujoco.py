"""Inverse dynamics and point kinematics against MuJoCo on the exported MJCF of the project's models."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_states, relative_error

mujoco = pytest.importorskip("mujoco")


def _mujoco(skeleton, loads=()):
    model = mujoco.MjModel.from_xml_string(skeleton.to_mjcf(loads))
    return model, mujoco.MjData(model)


def _mj_inverse(model, data, q, qd, qdd):
    data.qpos[:], data.qvel[:], data.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(model, data)
    return data.qfrc_inverse.copy()


def test_mjcf_keeps_dof_order(lift_skeleton):
    model, _ = _mujoco(lift_skeleton)
    assert model.nv == lift_skeleton.n_dof
    assert [model.joint(i).name for i in range(model.njnt)] == lift_skeleton.dof_names


@pytest.mark.parametrize("with_box", [False, True])
def test_inverse_dynamics_matches_mujoco(any_sagittal, with_box):
    from motionspec import box_load

    loads = [box_load(10.16, (0.24, 0.34, 0.26), "forearm_hand")] if with_box else []
    model, data = _mujoco(any_sagittal, loads)
    for q, qd, qdd in random_states(any_sagittal, 25, seed=1):
        ours = any_sagittal.inverse_dynamics(q, qd, qdd, loads=loads)
        assert relative_error(ours, _mj_inverse(model, data, q, qd, qdd)) < 1e-8


def test_box_changes_the_torques(lift_skeleton):
    """Guard against a load that is silently ignored: the box must load the arm joints."""
    from motionspec import box_load

    box = box_load(10.16, (0.24, 0.34, 0.26), "forearm_hand")
    q, qd, qdd = next(random_states(lift_skeleton, 1, seed=2))
    free = lift_skeleton.inverse_dynamics(q, qd, qdd)
    held = lift_skeleton.inverse_dynamics(q, qd, qdd, loads=[box])
    i = lift_skeleton.dof_index["elbow"]
    assert abs(held[i] - free[i]) > 1.0


def test_point_positions_match_mujoco_sites(any_sagittal):
    model, data = _mujoco(any_sagittal)
    for q, _, _ in random_states(any_sagittal, 10, seed=3):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for name in any_sagittal.points:
            np.testing.assert_allclose(any_sagittal.point_position(name, q), data.site(name).xpos, atol=1e-12)


def test_vectorized_nodes_equal_pointwise(lift_skeleton):
    """Arrays of shape (n_dof, nodes) evaluate every node at once, identically."""
    states = list(random_states(lift_skeleton, 6, seed=4))
    Q, QD, QDD = (np.stack(s, axis=1) for s in zip(*states))
    batch = lift_skeleton.inverse_dynamics(Q, QD, QDD)
    for k, (q, qd, qdd) in enumerate(states):
        np.testing.assert_allclose(batch[:, k], lift_skeleton.inverse_dynamics(q, qd, qdd), rtol=1e-13, atol=1e-10)


def _spatial_tree_spec(seed: int) -> dict:
    """A random 3D tree: a six-DOF floating base (three slides, three hinges), two branches,
    arbitrary unit axes, rpy placements and modified-DH rows, full inertia tensors."""
    rng = np.random.default_rng(seed)

    def inertia():
        a = rng.normal(size=(3, 3))
        R, _ = np.linalg.qr(a)
        principal = rng.uniform(0.11, 0.2, size=3)  # any two sum above the third (physical inertia)
        I = R @ np.diag(principal) @ R.T
        return {"ixx": I[0, 0], "iyy": I[1, 1], "izz": I[2, 2], "ixy": I[0, 1], "ixz": I[0, 2], "iyz": I[1, 2]}

    bodies = [{"name": "v1", "mass": 0}, {"name": "v2", "mass": 0}, {"name": "v3", "mass": 0},
              {"name": "v4", "mass": 0}, {"name": "v5", "mass": 0}]
    joints = []
    chain = ["world", "v1", "v2", "v3", "v4", "v5", "torso"]
    axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    for i, axis in enumerate(axes):
        joints.append({"name": f"base_{i}", "type": "prismatic" if i < 3 else "revolute", "parent": chain[i],
                       "child": chain[i + 1], "axis": axis, "actuated": False})
    links = ["torso", "a1", "a2", "b1", "b2"]
    for name in links:
        bodies.append({"name": name, "mass": float(rng.uniform(1, 10)), "com": rng.normal(scale=0.1, size=3).tolist(),
                       "inertia": inertia()})
    for name, parent, use_dh in (("a1", "torso", False), ("a2", "a1", True), ("b1", "torso", True), ("b2", "b1", False)):
        joint = {"name": f"j_{name}", "type": "revolute", "parent": parent, "child": name,
                 "axis": (rng.normal(size=3)).tolist()}
        if use_dh:
            joint["dh"] = {"a": float(rng.uniform(0.1, 0.4)), "alpha": float(rng.uniform(-2, 2)),
                           "d": float(rng.uniform(-0.2, 0.2)), "theta": float(rng.uniform(-2, 2))}
        else:
            joint["origin"] = {"xyz": rng.normal(scale=0.3, size=3).tolist(), "rpy": rng.uniform(-2, 2, size=3).tolist()}
        joints.append(joint)
    points = [{"name": "tip_a", "body": "a2", "position": [0.1, 0.2, -0.3]},
              {"name": "tip_b", "body": "b2", "position": [-0.2, 0.0, 0.4]}]
    return {"name": "random3d", "gravity": 9.81, "bodies": bodies, "joints": joints, "points": points}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_spatial_tree_matches_mujoco(seed):
    """The same code handles full 3D trees (the path to the 40-DOF model), checked against MuJoCo."""
    from motionspec.skeleton.build import skeleton_from_tree
    from motionspec.spec.models import TreeSpec

    skeleton = skeleton_from_tree(TreeSpec.model_validate(_spatial_tree_spec(seed)))
    model, data = _mujoco(skeleton)
    rng = np.random.default_rng(seed)
    for _ in range(10):
        q, qd, qdd = (rng.normal(size=skeleton.n_dof) for _ in range(3))
        assert relative_error(skeleton.inverse_dynamics(q, qd, qdd), _mj_inverse(model, data, q, qd, qdd)) < 1e-8
        mujoco.mj_kinematics(model, data)
        for name in skeleton.points:
            np.testing.assert_allclose(skeleton.point_position(name, q), data.site(name).xpos, atol=1e-12)
