"""The skeleton (scaled to the subject) and its load as an OpenSim model (``.osim``, OpenSim 4 XML).

Every body of the skeleton becomes an OpenSim ``Body`` with its mass, centre of mass and inertia about the
centre of mass, except the massless bodies inside a chain of DOFs; every DOF between two such bodies a
``PinJoint`` (revolute) or a ``SliderJoint`` (prismatic), named like the DOF, whose coordinate carries the
DOF's OpenSim name and sign (``names``).  A pin turns about its frames' z axis and a slider moves along x, so
each joint's two frames are the DOF's placement turned to put that axis on the DOF's (signed) axis.  A chain
of DOFs through massless bodies (a six-DOF floating base, a three-DOF hip of a DH chain) is one
``CustomJoint`` with the chain's coordinates in its order (``_custom``).  The world
placements are turned into OpenSim's ground axes (y up); the bodies keep motionspec's own frames.  Gravity is
along OpenSim's -y.

The load is a body too: welded to its body at the grip (``grip.orientation: rigid``), or, held level, on a
pin at the grip whose coordinate ``<load>_level`` keeps it level (``skeleton.poses``; the ``.mot`` export
writes its values).  Its geometry is a brick of the load's size; the segments are drawn as thin cylinders from
each body's origin to its children's joints and its grip, marker and contact points.  The model has no muscles and no contact:
it is for kinematics, inverse dynamics and viewing, like the MJCF export.
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import numpy as np

from motionspec.results.export.names import TO_OPENSIM, opensim_coordinates
from motionspec.results.export.source import ExportError, ExportSource, segment_ends
from motionspec.skeleton.mjcf import joint_chains

OPENSIM_VERSION = "40000"
SEGMENT_RADIUS = 0.02  # m, of the cylinders drawn along the segments


def _num(x: float) -> str:
    return repr(float(x))


def _vec(values) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float).ravel())


def _euler(R: np.ndarray) -> np.ndarray:
    """OpenSim's frame orientation: body-fixed X-Y-Z Euler angles (rad) of ``R``."""
    import warnings

    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():  # at gimbal lock the third angle is set to zero: still the same rotation
        warnings.simplefilter("ignore", UserWarning)
        return Rotation.from_matrix(R).as_euler("XYZ")


def _align(e: np.ndarray, a: np.ndarray) -> np.ndarray:
    """A rotation taking the unit vector ``e`` onto the unit vector ``a``."""
    from scipy.spatial.transform import Rotation

    c = float(e @ a)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:
        perp = np.cross(e, [1.0, 0.0, 0.0] if abs(e[0]) < 0.9 else [0.0, 1.0, 0.0])
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    axis = np.cross(e, a)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.arccos(c)).as_matrix()


def _rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _path(body: str) -> str:
    from motionspec.skeleton.model import WORLD

    return "/ground" if body == WORLD else f"/bodyset/{body}"


def _frame(parent: ET.Element, name: str, body: str, translation, rotation) -> None:
    el = ET.SubElement(parent, "PhysicalOffsetFrame", name=name)
    ET.SubElement(el, "socket_parent").text = _path(body)
    ET.SubElement(el, "translation").text = _vec(translation)
    ET.SubElement(el, "orientation").text = _vec(_euler(rotation))


def _coordinate(parent: ET.Element, name: str, limits, default: float = 0.0) -> None:
    el = ET.SubElement(parent, "Coordinate", name=name)
    ET.SubElement(el, "default_value").text = _num(default)
    ET.SubElement(el, "default_speed_value").text = "0"
    ET.SubElement(el, "range").text = _vec(limits)
    ET.SubElement(el, "clamped").text = "false"
    ET.SubElement(el, "locked").text = "false"


def _body(bodyset: ET.Element, name: str, mass: float, com, inertia) -> ET.Element:
    el = ET.SubElement(bodyset, "Body", name=name)
    I = np.asarray(inertia, dtype=float)
    ET.SubElement(el, "mass").text = _num(mass)
    ET.SubElement(el, "mass_center").text = _vec(com)
    ET.SubElement(el, "inertia").text = _vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
    return el


def _joint(jointset: ET.Element, kind: str, name: str, parent: str, child: str, P_R, P_t, A, B_t,
           B_R, coordinates: list, on_ground: bool) -> None:
    el = ET.SubElement(jointset, kind, name=name)
    ET.SubElement(el, "socket_parent_frame").text = f"{name}_in_{parent}"
    ET.SubElement(el, "socket_child_frame").text = f"{name}_in_{child}"
    if coordinates:
        parent_el = ET.SubElement(el, "coordinates")
        for coordinate in coordinates:
            _coordinate(parent_el, *coordinate)
    frames = ET.SubElement(el, "frames")
    R, t = np.asarray(P_R, dtype=float) @ A, np.asarray(P_t, dtype=float)
    if on_ground:
        R, t = TO_OPENSIM @ R, TO_OPENSIM @ t
    _frame(frames, f"{name}_in_{parent}", parent, t, R)
    _frame(frames, f"{name}_in_{child}", child, B_t, B_R)


def osim_text(source: ExportSource) -> str:
    """The OpenSim model of ``source``'s skeleton and load (see the module docstring)."""
    skeleton, load = source.skeleton, source.load
    root = ET.Element("OpenSimDocument", Version=OPENSIM_VERSION)
    model = ET.SubElement(root, "Model", name=skeleton.name)
    ET.SubElement(model, "credits").text = (f"Exported by motionspec from {source.name}: "
                                            f"{skeleton.description or skeleton.name}")
    ET.SubElement(model, "publications").text = "; ".join(skeleton.sources)
    ET.SubElement(model, "length_units").text = "meters"
    ET.SubElement(model, "force_units").text = "N"
    ET.SubElement(model, "gravity").text = _vec([0.0, -skeleton.gravity, 0.0])
    ET.SubElement(model, "Ground", name="ground")
    bodyset = ET.SubElement(ET.SubElement(model, "BodySet", name="bodyset"), "objects")
    jointset = ET.SubElement(ET.SubElement(model, "JointSet", name="jointset"), "objects")
    chains = joint_chains(skeleton)
    for chain in chains:  # the massless bodies inside a chain are not bodies of the OpenSim model
        body = skeleton.bodies[chain[-1].child]
        _cylinders(_body(bodyset, body.name, body.mass, body.com, body.inertia), segment_ends(skeleton, body.name))
    coordinates = {c.dof: c for c in opensim_coordinates(skeleton)}
    for chain in chains:
        if len(chain) == 1:
            _single(jointset, chain[0], coordinates[chain[0].name])
        else:
            _custom(jointset, chain, coordinates)
    if load is not None:
        _add_load(bodyset, jointset, source)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _limits(joint, sign: float) -> tuple[float, float]:
    return tuple(sorted(sign * np.asarray(joint.limits))) if joint.limits is not None else (-1e3, 1e3)


def _single(jointset: ET.Element, joint, coordinate) -> None:
    """One DOF as a PinJoint (about the frames' z) or a SliderJoint (along x), its axis and offset signed."""
    from motionspec.skeleton.model import WORLD, JointKind

    s = coordinate.sign
    axis = s * np.asarray(joint.axis, dtype=float)
    offset = s * joint.offset
    if joint.kind is JointKind.REVOLUTE:
        A = _align(np.array([0.0, 0.0, 1.0]), axis)
        kind, B_R, B_t = "PinJoint", A @ _rot_z(-offset), np.zeros(3)
    else:
        A = _align(np.array([1.0, 0.0, 0.0]), axis)
        kind, B_R, B_t = "SliderJoint", A, A @ np.array([-offset, 0.0, 0.0])
    _joint(jointset, kind, joint.name, joint.parent, joint.child, joint.placement.rotation,
           joint.placement.translation, A, B_t, B_R, [(coordinate.model_name, _limits(joint, s))],
           joint.parent == WORLD)


def _custom(jointset: ET.Element, chain, coordinates) -> None:
    """A chain through massless bodies (a floating base, a DH joint of two or three DOFs) as one CustomJoint:
    OpenSim rejects massless bodies at the end of its tree.

    The chain's motion is a product of exponentials, X(q) = exp(ξ_1 q_1) ... exp(ξ_n q_n) X(0), each twist ξ_k
    the DOF's axis at q = 0 in the parent body's frame.  A CustomJoint is X = X_PF [R_1(q_1) R_2(q_2) R_3(q_3),
    Σ t_i(q_i) e_i] X_MC, its rotations about axes of F applied one after the other (body-fixed) and its
    translations along axes of F: the same product when the translations come first and every rotation axis
    passes through one point o.  So F is the parent frame moved to o (turned into OpenSim's ground axes on the
    ground), the axes are the DOFs' axes at q = 0 (signed as the coordinates), and M sits at o in the child.
    Anything else (a translation after a rotation, rotation axes that miss each other, more than three of a
    kind) is refused."""
    from motionspec.skeleton.model import WORLD, JointKind

    first, last = chain[0], chain[-1]
    axes, X = [], np.eye(4)  # X: the frame before each DOF's motion, then the child's, at q = 0, in the parent
    for j in chain:
        X = X @ j.placement.matrix()
        axes.append((j, X[:3, :3] @ _unit(j.axis), X[:3, 3].copy()))
        X = X @ _motion(j, j.offset)
    slides = [(j, a) for j, a, _ in axes if j.kind is JointKind.PRISMATIC]
    turns = [(j, a, p) for j, a, p in axes if j.kind is JointKind.REVOLUTE]
    kinds = [j.kind for j in chain]
    o = turns[0][2] if turns else np.zeros(3)
    concurrent = all(np.linalg.norm(np.cross(o - p, a)) < 1e-9 for _, a, p in turns)
    if (kinds != sorted(kinds, key=lambda k: k is JointKind.REVOLUTE) or len(slides) > 3 or len(turns) > 3
            or not concurrent):
        raise ExportError(f"the joints {', '.join(j.name for j in chain)} (through massless bodies to "
                          f"{last.child!r}) are not translations followed by rotations about axes through one "
                          "point; the .osim export cannot write them as one OpenSim CustomJoint")
    name = f"{first.parent}_{last.child}" if first.parent != WORLD else f"ground_{last.child}"
    el = ET.SubElement(jointset, "CustomJoint", name=name)
    ET.SubElement(el, "socket_parent_frame").text = f"{name}_in_{first.parent}"
    ET.SubElement(el, "socket_child_frame").text = f"{name}_in_{last.child}"
    coords = ET.SubElement(el, "coordinates")
    for j in chain:
        _coordinate(coords, coordinates[j.name].model_name, _limits(j, coordinates[j.name].sign))
    transform = ET.SubElement(el, "SpatialTransform")
    for prefix, used in (("rotation", [(j, a) for j, a, _ in turns]), ("translation", slides)):
        signed = [coordinates[j.name].sign * a for j, a in used]
        for i, axis in enumerate(_complete(signed)):
            ta = ET.SubElement(transform, "TransformAxis", name=f"{prefix}{i + 1}")
            if i < len(used):
                ET.SubElement(ta, "coordinates").text = coordinates[used[i][0].name].model_name
                ET.SubElement(ta, "axis").text = _vec(axis)
                ET.SubElement(ET.SubElement(ta, "LinearFunction", name="function"), "coefficients").text = "1 0"
            else:
                ET.SubElement(ta, "coordinates")
                ET.SubElement(ta, "axis").text = _vec(axis)
                ET.SubElement(ET.SubElement(ta, "Constant", name="function"), "value").text = "0"
    frames = ET.SubElement(el, "frames")
    R, t = np.eye(3), o
    if first.parent == WORLD:
        R, t = TO_OPENSIM @ R, TO_OPENSIM @ t
    _frame(frames, f"{name}_in_{first.parent}", first.parent, t, R)
    R0, t0 = X[:3, :3], X[:3, 3]  # the child's frame at q = 0, in the parent's
    _frame(frames, f"{name}_in_{last.child}", last.child, R0.T @ (o - t0), R0.T)


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _motion(joint, value: float) -> np.ndarray:
    """The 4x4 motion of ``joint`` at coordinate ``value`` (a turn about its axis or a slide along it)."""
    from scipy.spatial.transform import Rotation

    from motionspec.skeleton.model import JointKind

    out = np.eye(4)
    if joint.kind is JointKind.REVOLUTE:
        out[:3, :3] = Rotation.from_rotvec(value * _unit(joint.axis)).as_matrix()
    else:
        out[:3, 3] = value * _unit(joint.axis)
    return out


def _complete(axes: list[np.ndarray]) -> list[np.ndarray]:
    """``axes`` followed by unit vectors that make three independent axes (OpenSim needs all three)."""
    out = [np.asarray(a, dtype=float) for a in axes]
    for e in np.eye(3):
        if len(out) == 3:
            break
        candidate = e - sum((e @ a) * a / (a @ a) for a in out) if out else e
        if np.linalg.norm(candidate) > 1e-6 and np.linalg.matrix_rank(np.array([*out, e])) == len(out) + 1:
            out.append(e)
    return out


def _add_load(bodyset: ET.Element, jointset: ET.Element, source: ExportSource) -> None:
    from motionspec.dynamics.loads import LevelLoad, RigidLoad
    from motionspec.skeleton.poses import level_hinge

    load = source.load
    if not isinstance(load, (LevelLoad, RigidLoad)):
        what = type(load).__name__
        if hasattr(load, "bodies"):
            what = f"held between two hands ({', '.join(load.bodies)}): in OpenSim that closes a loop through both arms"
        raise ExportError(f"the load {load.name!r} is {what}, which the .osim export does not write (it writes a "
                          "load welded to one hand or held level by one planar arm); export 'mjcf' or 'glb' to see "
                          "the motion with its box, or 'mot' and 'sto' for the joint angles and ground reactions")
    mass = float(load.mass)
    inertia = [[float(x) for x in row] for row in load.inertia]
    if isinstance(load, LevelLoad):
        el = _body(bodyset, load.name, mass, load.offset, inertia)
        _brick(el, load.size, load.offset)
        A = _align(np.array([0.0, 0.0, 1.0]), level_hinge(source.skeleton, load.body).axis)
        _joint(jointset, "PinJoint", f"{load.name}_level", load.body, load.name, np.eye(3), load.grip, A,
               np.zeros(3), A, [(f"{load.name}_level", (-2 * np.pi, 2 * np.pi))], False)
        return
    el = _body(bodyset, load.name, mass, load.com, inertia)
    _brick(el, load.size, load.com)
    _joint(jointset, "WeldJoint", f"{load.name}_grip", load.body, load.name, load.placement.rotation,
           load.placement.translation, np.eye(3), np.zeros(3), np.eye(3), [], False)


def _cylinders(body: ET.Element, ends: list[np.ndarray]) -> None:
    """A thin cylinder from the body's origin to each segment end, for OpenSim's viewer (it has no mass)."""
    name = body.get("name")
    components = body.find("components")
    if components is None:
        components = ET.SubElement(body, "components")
    for i, end in enumerate(ends):
        length = float(np.linalg.norm(end))
        rotation = _align(np.array([0.0, 1.0, 0.0]), end / length)  # an OpenSim Cylinder lies along its frame's y
        _frame(components, f"{name}_segment{i + 1}", name, end / 2, rotation)
        frame = components[-1]
        frame.find("socket_parent").text = ".."
        geometry = ET.SubElement(ET.SubElement(frame, "attached_geometry"), "Cylinder", name=f"{name}_segment{i + 1}")
        ET.SubElement(geometry, "socket_frame").text = ".."
        ET.SubElement(geometry, "radius").text = _num(SEGMENT_RADIUS)
        ET.SubElement(geometry, "half_height").text = _num(length / 2)


def _brick(body: ET.Element, size, centre) -> None:
    """A brick of ``size`` (full extents) centred at ``centre`` of ``body``, through an offset frame."""
    if size is None:
        return
    name = body.get("name")
    components = body.find("components")
    if components is None:
        components = ET.SubElement(body, "components")
    _frame(components, f"{name}_centre", name, centre, np.eye(3))
    frame = components[-1]
    frame.find("socket_parent").text = ".."
    geometry = ET.SubElement(ET.SubElement(frame, "attached_geometry"), "Brick", name=f"{name}_geometry")
    ET.SubElement(geometry, "socket_frame").text = ".."
    ET.SubElement(geometry, "half_lengths").text = _vec(np.asarray(size, dtype=float) / 2)


def write_osim(source: ExportSource, path) -> None:
    """The model of ``source`` as ``path`` (see the module docstring)."""
    from motionspec.results.io import write_text

    write_text(path, osim_text(source))
