"""Export a skeleton (and rigid loads) to MuJoCo's MJCF, numbers at full precision.

MuJoCo rejects moving bodies without mass, so a chain of joints through
massless bodies (a floating base) becomes one MJCF body carrying several
joints, each joint's anchor and axis expressed in that body's frame.  The
generalized coordinates keep the skeleton's order and meaning: qpos = q.
A load welded to a body is a body without a joint; a load held level
(``LevelLoad``) a body on a hinge ``<load>_level`` at the grip whose angle
keeps it level (``skeleton.poses``); MuJoCo puts its qpos after the DOFs of
the hand's chain (document order), so qpos = q holds without one.
With a motion, each sample becomes a keyframe (``<key time qpos>``), which
MuJoCo's viewer replays.  Contacts are disabled and geoms carry no mass: the
model is for kinematics, inverse dynamics and viewing.
"""

from __future__ import annotations

from collections.abc import Sequence
from xml.etree import ElementTree as ET

import numpy as np

from motionspec.dynamics.spatial import Placement, quaternion_wxyz, rpy_matrix  # noqa: F401
from motionspec.errors import SkeletonError
from motionspec.skeleton.model import WORLD, Joint, JointKind, Skeleton

_VISUAL = {"contype": "0", "conaffinity": "0", "group": "1"}


def _num(x: float) -> str:
    return repr(float(x))


def _vec(values) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float).ravel())


def _motion(joint: Joint, value: float) -> Placement:
    axis = np.asarray(joint.axis, dtype=float)
    if joint.kind is JointKind.PRISMATIC:
        return Placement.from_arrays(np.eye(3), axis * value)
    from scipy.spatial.transform import Rotation

    return Placement.from_arrays(Rotation.from_rotvec(axis * value).as_matrix(), np.zeros(3))


def joint_chains(skeleton: Skeleton) -> list[list[Joint]]:
    """Group joints into MJCF bodies: runs through massless single-child bodies collapse."""
    children: dict[str, list[Joint]] = {}
    for j in skeleton.joints:
        children.setdefault(j.parent, []).append(j)
    points_on = {p.body for p in skeleton.points.values()}
    chains: list[list[Joint]] = []
    for j in skeleton.joints:
        parent = skeleton.bodies.get(j.parent)
        if parent is not None and _collapsible(skeleton, j.parent, children, points_on):
            continue  # this joint continues the chain that starts above its parent
        chain = [j]
        while _collapsible(skeleton, chain[-1].child, children, points_on):
            chain.append(children[chain[-1].child][0])
        chains.append(chain)
    return chains


def _collapsible(skeleton: Skeleton, body: str, children, points_on) -> bool:
    b = skeleton.bodies[body]
    return b.mass == 0 and len(children.get(body, [])) == 1 and body not in points_on


def skeleton_to_mjcf(skeleton: Skeleton, loads: Sequence = (), *, model_name: str | None = None,
                     motion: tuple[np.ndarray, np.ndarray] | None = None) -> str:
    """MJCF string for ``skeleton`` with ``loads`` (see module docstring); ``motion`` = (time (N,), q (n_dof, N))
    adds one keyframe per sample."""
    from motionspec.dynamics.loads import LevelLoad, RigidLoad, TwoHandLoad

    root = ET.Element("mujoco", model=model_name or skeleton.name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true")
    option = ET.SubElement(root, "option", gravity=_vec([0.0, 0.0, -skeleton.gravity]), timestep="0.001")
    ET.SubElement(option, "flag", contact="disable")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "geom", name="floor", type="plane", size="3 3 0.05", rgba="0.85 0.85 0.85 1", **_VISUAL)
    elements = {WORLD: world}
    chains = joint_chains(skeleton)
    _check_depth_first(skeleton, chains)
    for chain in chains:
        body_name = chain[-1].child
        parent_el = elements.get(chain[0].parent)
        if parent_el is None:
            raise SkeletonError(f"cannot export {body_name!r}: its parent {chain[0].parent!r} is a massless branch point")
        elements[body_name] = _add_body(parent_el, skeleton, chain)
    hinges, carried = [], []
    for load in loads:
        if isinstance(load, RigidLoad):
            _add_load(elements[load.body], load)
        elif isinstance(load, LevelLoad):
            hinges.append(_add_level_load(elements[load.body], skeleton, load))
        elif isinstance(load, TwoHandLoad):
            carried.append(_add_two_hand_load(root, world, load))
        else:  # a point force is not a body; apply it with xfrc_applied instead
            root.insert(0, ET.Comment(f" load {load.name!r} ({type(load).__name__}) is not part of this model "))
    _add_visuals(skeleton, elements)
    if motion is not None:
        _add_keyframes(root, skeleton, hinges, *motion, carried=carried)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def _check_depth_first(skeleton: Skeleton, chains: list[list[Joint]]) -> None:
    """MuJoCo numbers the DOFs depth-first through the body tree; qpos = q needs the skeleton in that order."""
    children: dict[str, list[list[Joint]]] = {}
    for chain in chains:
        children.setdefault(chain[0].parent, []).append(chain)
    order: list[str] = []

    def visit(body: str) -> None:
        for chain in children.get(body, []):
            order.extend(j.name for j in chain)
            visit(chain[-1].child)

    visit(WORLD)
    if order != skeleton.dof_names:
        first = next(i for i, (a, b) in enumerate(zip(order, skeleton.dof_names)) if a != b)
        raise SkeletonError(f"cannot export {skeleton.name!r} to MJCF with qpos = q: MuJoCo orders the DOFs "
                            f"depth-first ({order[first]!r} before {skeleton.dof_names[first]!r}); declare each "
                            "branch's joints before the next branch's")


def _add_body(parent_el: ET.Element, skeleton: Skeleton, chain: list[Joint]) -> ET.Element:
    steps = [j.placement.compose(_motion(j, j.offset)) for j in chain]
    total = Placement()
    for s in steps:
        total = total.compose(s)
    body_name = chain[-1].child
    el = ET.SubElement(parent_el, "body", name=body_name, pos=_vec(total.translation),
                       quat=_vec(quaternion_wxyz(np.asarray(total.rotation))))
    for i, joint in enumerate(chain):
        after = Placement()
        for s in steps[i + 1:]:
            after = after.compose(s)
        in_body = after.inverse()
        axis = np.asarray(in_body.rotation) @ np.asarray(joint.axis, dtype=float)
        attrs = {
            "name": joint.name,
            "type": "hinge" if joint.kind is JointKind.REVOLUTE else "slide",
            "pos": _vec(in_body.translation),
            "axis": _vec(axis),
            "limited": "false",
        }
        if joint.limits is not None:
            attrs["range"] = _vec(joint.limits)
            attrs["limited"] = "true"
        ET.SubElement(el, "joint", **attrs)
    body = skeleton.bodies[body_name]
    inertial_attrs = _inertial(body.mass, body.com, body.inertia)
    if inertial_attrs:
        ET.SubElement(el, "inertial", **inertial_attrs)
    return el


def _inertial(mass, com, inertia) -> dict[str, str]:
    if float(mass) == 0:
        return {}
    I = np.asarray(inertia, dtype=float)
    return {
        "pos": _vec(com),
        "mass": _num(mass),
        "fullinertia": _vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]),
    }


def _add_load(parent_el: ET.Element, load) -> None:
    try:
        mass = float(load.mass)
    except TypeError:
        raise SkeletonError(f"load {load.name!r} has a symbolic mass; export needs a number") from None
    el = ET.SubElement(parent_el, "body", name=load.name, pos=_vec(load.placement.translation),
                       quat=_vec(quaternion_wxyz(np.asarray(load.placement.rotation))))
    inertia = [[float(x) for x in row] for row in load.inertia]
    ET.SubElement(el, "inertial", **_inertial(mass, load.com, inertia))
    if load.size is not None:
        ET.SubElement(el, "geom", name=f"{load.name}_geom", type="box", size=_vec(np.asarray(load.size) / 2),
                      pos=_vec(load.com), rgba="0.8 0.6 0.3 1", **_VISUAL)


def _add_level_load(parent_el: ET.Element, skeleton: Skeleton, load):
    """A level-held load: a body at the grip on a hinge about the hand's (fixed) rotation axis; (name, hinge)."""
    from motionspec.skeleton.poses import level_hinge

    hinge = level_hinge(skeleton, load.body)
    try:
        mass = float(load.mass)
    except TypeError:
        raise SkeletonError(f"load {load.name!r} has a symbolic mass; export needs a number") from None
    el = ET.SubElement(parent_el, "body", name=load.name, pos=_vec(load.grip))
    ET.SubElement(el, "joint", name=f"{load.name}_level", type="hinge", pos="0 0 0", axis=_vec(hinge.axis),
                  limited="false")
    inertia = [[float(x) for x in row] for row in load.inertia]
    ET.SubElement(el, "inertial", **_inertial(mass, load.offset, inertia))
    if load.size is not None:
        ET.SubElement(el, "geom", name=f"{load.name}_geom", type="box", size=_vec(np.asarray(load.size) / 2),
                      pos=_vec(load.offset), rgba="0.8 0.6 0.3 1", **_VISUAL)
    return load.name, hinge


def _add_two_hand_load(root: ET.Element, world: ET.Element, load):
    """A load held between two hands: a mocap body (it moves where the keyframes put it, massless in the model);
    its weight and inertial force act on the hands, which MuJoCo applies as ``xfrc_applied``; the load."""
    root.insert(0, ET.Comment(f" load {load.name!r} is held between {load.bodies[0]!r} and {load.bodies[1]!r}: "
                              "a mocap body for viewing; its weight is not part of this model (apply half at each "
                              "grip with xfrc_applied) "))
    el = ET.SubElement(world, "body", name=load.name, mocap="true", pos="0 0 0")
    if load.size is not None:
        ET.SubElement(el, "geom", name=f"{load.name}_geom", type="box", size=_vec(np.asarray(load.size) / 2),
                      pos=_vec(load.offset), rgba="0.8 0.6 0.3 1", **_VISUAL)
    return load


def _add_keyframes(root: ET.Element, skeleton: Skeleton, hinges, time, q, carried=()) -> None:
    """One ``<key>`` per sample: the DOFs' and the level-held loads' hinge angles in MuJoCo's qpos order (the
    joints' order in the document: a hinge follows its hand's DOFs), and the mocap loads' positions (midway
    between their grips)."""
    q = np.asarray(q, dtype=float)
    values = {dof: q[i] for i, dof in enumerate(skeleton.dof_names)}
    values.update({f"{name}_level": hinge.angles(skeleton, q) for name, hinge in hinges})
    qpos = np.array([values[el.get("name")] for el in root.iter("joint")])
    mpos = _mocap_positions(skeleton, carried, q)
    keyframe = ET.SubElement(root, "keyframe")
    for i, t in enumerate(np.asarray(time, dtype=float)):
        extra = {"mpos": _vec(mpos[i].ravel())} if mpos is not None else {}
        ET.SubElement(keyframe, "key", name=f"t{i}", time=_num(t), qpos=_vec(qpos[:, i]), **extra)


def _mocap_positions(skeleton: Skeleton, carried, q: np.ndarray) -> np.ndarray | None:
    """(N, n_mocap, 3) grip midpoints of the loads held between two hands (the mocap bodies' frames)."""
    if not carried:
        return None
    from motionspec.skeleton.poses import body_poses, grip_midpoints

    poses = body_poses(skeleton, q)
    return np.stack([grip_midpoints(poses, load) for load in carried], axis=1)


def _add_visuals(skeleton: Skeleton, elements: dict[str, ET.Element]) -> None:
    """Capsules from each body origin to its children's joints, and a site per named point."""
    for joint in skeleton.joints:
        parent_el = elements.get(joint.parent)
        if parent_el is None or joint.parent == WORLD:
            continue
        tip = np.asarray(joint.placement.translation, dtype=float)
        if np.linalg.norm(tip) > 1e-9:
            ET.SubElement(parent_el, "geom", type="capsule", size="0.02", fromto=_vec([0, 0, 0, *tip]),
                          rgba="0.4 0.5 0.7 1", **_VISUAL)
    for point in skeleton.points.values():
        el = elements.get(point.body)
        if el is None:
            continue
        size = point.radius if point.radius else 0.015
        ET.SubElement(el, "site", name=point.name, pos=_vec(point.position), size=_num(size),
                      rgba="0.9 0.2 0.2 0.4" if point.kind == "collision" else "0.1 0.7 0.2 1")
