"""The motion as a 3D scene (glTF 2.0, binary ``.glb``) a viewer plays: segments, load, floor and table.

The meshes are made with ``trimesh``: each body with mass is a node holding capsules from its origin to its
children's joints and to its grip and marker points (the stick figure with volume), each capsule's
radius sized from the body's mass and length as a cylinder of tissue density (``DENSITY``; the
anthropometric tables give the masses and lengths), between ``RADIUS_MIN`` and ``RADIUS_MAX``; a body with
contact points (a foot) is a wedge whose underside runs through them, as wide as that capsule.  The load is
a box of its size, the floor a thin slab under the motion, a table (the constraints' scenery) a block.
The head (``roles.head``, as the stick figure draws it: a sphere touching the head's top point on the line
from its base, its diameter ``size`` times that distance, sized so by the preset's anthropometry) is a node
of its own, ``head``, with a neck down to its base; the segment to the top point is left out of its body's
capsules (the head replaces it).

A sagittal model has every body in one plane (y = 0), so drawn as it is the two legs pass through each other
and the one arm (the 14-DOF preset lumps both) is inside the trunk.  The scene spreads it for the eye, not
for the physics: the right and left bodies (``roles.mirror_names``) are drawn at the hip-joint centres'
half distance to each side, and the lumped arm (the bodies below the hand's joints that ``names`` writes for
both sides) twice, at the shoulder centres' half distance (``<body>.r``, ``<body>.l``), with bars across the
hips and the shoulders; the widths are fractions of the model's standing height (``anthropometry``).  The
load stays where the motion puts it (centred).  A model with lateral geometry of its own gets no spread.
Axes are glTF's: y up, x forward (motionspec's x), z to the subject's right (``names.TO_OPENSIM``).

trimesh writes no animation (it reads none either), so the animation is added to the GLB trimesh
wrote: one channel for the translation and one for the rotation of every moving node (the bodies and the
load), sampled at the motion's times (linear interpolation; times from 0), appended to the file's
binary chunk with its accessors and buffer views.  The nodes' own transforms are the first sample's pose,
so a viewer without animation shows the start posture.
"""

from __future__ import annotations

import json
import struct

import numpy as np

from motionspec.results.export.names import TO_OPENSIM
from motionspec.results.export.source import ExportSource, segment_ends

DENSITY = 1050.0  # kg/m^3, of the body's segments (a cylinder of this density has the segment's mass)
RADIUS_MIN, RADIUS_MAX = 0.015, 0.12  # m
FLOOR_MARGIN = 1.0  # m of floor beyond the motion, each way
FLOOR_THICKNESS = 0.01
SOLE_THICKNESS = 0.02  # m, of a foot's wedge above its contact points
TABLE_WIDTH = 0.8  # m across (the sagittal scenery has no width)
BAR_RADIUS = 0.04  # m, of the bars across the hips and the shoulders of a spread sagittal model
NECK_OF_HEAD_RADIUS = 0.4  # the neck's radius as a fraction of the head's
COLOURS = {"body": [110, 130, 180, 255], "load": [205, 150, 80, 255], "floor": [215, 215, 215, 255],
           "scenery": [150, 110, 80, 255], "head": [225, 190, 160, 255]}


def _segment_mesh(skeleton, body, bars=()):
    """The body's capsules (or a foot's wedge) in its frame; ``bars``: (a, b) capsules across it (hips, shoulders)."""
    import trimesh

    ends = segment_ends(skeleton, body.name)
    head = skeleton.roles.head
    if head is not None and head.top in skeleton.points and skeleton.points[head.top].body == body.name:
        top = np.asarray(skeleton.points[head.top].position, dtype=float)
        ends = [e for e in ends if not np.allclose(e, top)]  # the head node stands there instead
    if not ends:
        return trimesh.creation.icosphere(subdivisions=1, radius=RADIUS_MIN)
    length = max(np.linalg.norm(e) for e in ends)
    radius = float(np.clip(np.sqrt(body.mass / (DENSITY * np.pi * length)), RADIUS_MIN, RADIUS_MAX))
    soles = [np.asarray(p.position, dtype=float) for p in skeleton.points.values()
             if p.body == body.name and p.kind == "contact"]
    if soles:
        return _foot(soles, radius)
    parts = []
    for end in ends:
        parts.append(_capsule(np.zeros(3), end, min(radius, 0.5 * np.linalg.norm(end))))
    parts += [_capsule(a, b, BAR_RADIUS) for a, b in bars]
    return trimesh.util.concatenate(parts)


def _foot(soles: list[np.ndarray], radius: float):
    """A foot body as a wedge: the hull of its origin and its contact points, ``SOLE_THICKNESS`` above them,
    ``2 radius`` wide; its underside is the sole, so a foot flat on the floor does not sink into it."""
    import trimesh

    corners = [np.zeros(3), *soles, *(p + [0.0, 0.0, SOLE_THICKNESS] for p in soles)]
    points = [c + [0.0, side * radius, 0.0] for c in corners for side in (-1.0, 1.0)]
    return trimesh.convex.convex_hull(np.array(points))


def _capsule(a: np.ndarray, b: np.ndarray, radius: float):
    """A capsule from ``a`` to ``b`` (body frame)."""
    import trimesh

    d = b - a
    length = float(np.linalg.norm(d))
    mesh = trimesh.creation.capsule(height=length, radius=radius, count=[8, 8])  # along z, centred
    mesh.apply_translation([0.0, 0.0, -radius - mesh.bounds[0][2]])  # its spheres' centres at z = 0 and length
    mesh.apply_transform(trimesh.geometry.align_vectors([0.0, 0.0, 1.0], d / length))
    mesh.apply_translation(a)
    return mesh


def _box(extents, centre):
    import trimesh

    return trimesh.creation.box(extents=np.asarray(extents, dtype=float),
                                transform=trimesh.transformations.translation_matrix(np.asarray(centre, float)))


def _matrix(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """A pose in motionspec's axes as a 4x4 transform in glTF's."""
    out = np.eye(4)
    out[:3, :3] = TO_OPENSIM @ R @ TO_OPENSIM.T
    out[:3, 3] = TO_OPENSIM @ p
    return out


def moving_nodes(source: ExportSource) -> dict[str, tuple]:
    """node name -> (mesh in its own frame (motionspec axes), R (N, 3, 3), p (N, 3)): bodies with mass (a
    spread sagittal model's lumped arm twice), the head, the load."""
    from motionspec.dynamics.loads import LevelLoad, TwoHandLoad
    from motionspec.skeleton.poses import body_poses, grip_midpoints

    skeleton = source.skeleton
    poses = body_poses(skeleton, source.q())
    spread = lateral_spread(skeleton)
    nodes = {}
    for body in skeleton.bodies.values():
        if body.mass > 0:
            R, p = poses[body.name]
            mesh = _segment_mesh(skeleton, body, spread.bars.get(body.name, ()))
            for name, dy in spread.copies.get(body.name, ((body.name, 0.0),)):
                nodes[name] = (mesh, R, p + np.array([0.0, dy, 0.0]))
    head = _head(skeleton, poses)
    if head is not None:
        nodes["head"] = head
    load = source.load
    if load is not None and load.size is not None:
        R_WB, p_WB = poses[load.body]
        if isinstance(load, TwoHandLoad):  # level, midway between the two grips
            R, p = np.broadcast_to(np.eye(3), R_WB.shape).copy(), grip_midpoints(poses, load)
            mesh = _box(load.size, load.offset)
        elif isinstance(load, LevelLoad):
            grip = p_WB + np.einsum("nij,j->ni", R_WB, np.asarray(load.grip, dtype=float))
            R, p = np.broadcast_to(np.eye(3), R_WB.shape).copy(), grip
            mesh = _box(load.size, load.offset)
        else:
            P = load.placement
            R = R_WB @ np.asarray(P.rotation, dtype=float)
            p = p_WB + np.einsum("nij,j->ni", R_WB, np.asarray(P.translation, dtype=float))
            mesh = _box(load.size, load.com)
        nodes[load.name] = (mesh, R, p)
    return nodes


def _world(skeleton, poses, name: str) -> np.ndarray:
    """(N, 3) world positions of a point, or of a body's origin, over the samples."""
    point = skeleton.points.get(name)
    if point is None:
        return poses[name][1]
    R, p = poses[point.body]
    return p + np.einsum("nij,j->ni", R, np.asarray(point.position, dtype=float))


def head_geometry(skeleton, poses) -> tuple[np.ndarray, float] | None:
    """(centres (N, 3), radius) of the head over the samples, as ``figures.stick`` draws it (``roles.head``:
    a sphere touching the top point on the line from the base, diameter ``size`` times that distance)."""
    head = skeleton.roles.head
    if head is None:
        return None
    base, top = _world(skeleton, poses, head.base), _world(skeleton, poses, head.top)
    length = np.linalg.norm(top - base, axis=1)
    if not np.all(length > 0):
        return None
    radius = float(0.5 * head.size * length[0])
    return top - radius * (top - base) / length[:, None], radius


def _head(skeleton, poses):
    """The head node: a sphere and a neck down to the head's base, turning with the body of its top point."""
    import trimesh

    geometry = head_geometry(skeleton, poses)
    if geometry is None:
        return None
    centre, radius = geometry
    head = skeleton.roles.head
    top_body = skeleton.points[head.top].body if head.top in skeleton.points else head.top
    R = poses[top_body][0]
    base = np.einsum("ji,j->i", R[0], _world(skeleton, poses, head.base)[0] - centre[0])  # in the head's frame
    chin = radius * base / np.linalg.norm(base)  # the sphere's point facing the base
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=radius)
    if np.linalg.norm(base - chin) > 1e-6 and np.linalg.norm(base) > radius:
        mesh = trimesh.util.concatenate([mesh, _capsule(chin, base, NECK_OF_HEAD_RADIUS * radius)])
    return mesh, R, centre


class Spread:
    """How a sagittal model is spread across (see the module docstring): body -> ((node, y offset), ...), and
    body -> bars (pairs of ends, body frame) drawn across it."""

    def __init__(self, copies=None, bars=None):
        self.copies: dict[str, tuple[tuple[str, float], ...]] = copies or {}
        self.bars: dict[str, tuple[tuple[np.ndarray, np.ndarray], ...]] = bars or {}


def lateral_spread(skeleton) -> Spread:
    """The display offsets of a sagittal model with sided legs (none for a model with lateral geometry or
    without right and left bodies)."""
    from motionspec.results.export.names import opensim_coordinates
    from motionspec.skeleton.anthropometry import joint_centre_half_widths

    pairs = [(left, right) for left, right in skeleton.roles.mirror_names if left in skeleton.bodies]
    if not pairs or not _sagittal(skeleton):
        return Spread()
    hip, shoulder = joint_centre_half_widths(_standing_height(skeleton))
    copies = {}
    for left, right in pairs:
        copies[left], copies[right] = ((left, hip),), ((right, -hip),)  # y is to the left
    lumped = {c.dof for c in opensim_coordinates(skeleton)
              if {f"{c.model_name}_r", f"{c.model_name}_l"} <= set(c.names)}
    arm = []
    for hand in skeleton.roles.hands:
        body = hand.body
        while body in skeleton.bodies and skeleton.parent_joint_of(body).name in lumped and body not in copies:
            arm.append(body)
            body = skeleton.parent_joint_of(body).parent
    for body in arm:
        copies[body] = ((f"{body}.r", -shoulder), (f"{body}.l", shoulder))
    bars = {}
    across = np.array([0.0, 1.0, 0.0])
    for _, right in pairs:  # a leg's root joint: a bar across its parent (the pelvis) between the hips
        joint = skeleton.parent_joint_of(right)
        if joint.parent not in copies and joint.parent in skeleton.bodies:
            at = np.asarray(joint.placement.translation, dtype=float)
            bars[joint.parent] = ((at - hip * across, at + hip * across),)
    if arm:
        root = skeleton.parent_joint_of(arm[-1])
        at = np.asarray(root.placement.translation, dtype=float)
        bars.setdefault(root.parent, ())
        bars[root.parent] += ((at - shoulder * across, at + shoulder * across),)
    return Spread(copies, bars)


def _sagittal(skeleton) -> bool:
    """Every body in the plane y = 0: joint placements without a y part, rotations about y, slides in x-z."""
    from motionspec.skeleton.model import JointKind

    for joint in skeleton.joints:
        axis = np.asarray(joint.axis, dtype=float)
        if abs(float(np.asarray(joint.placement.translation, dtype=float)[1])) > 1e-12:
            return False
        if not np.allclose(np.asarray(joint.placement.rotation, dtype=float), np.eye(3)):
            return False
        if joint.kind is JointKind.REVOLUTE and not np.allclose(np.abs(axis), [0.0, 1.0, 0.0]):
            return False
        if joint.kind is JointKind.PRISMATIC and abs(axis[1]) > 1e-12:
            return False
    return all(abs(float(p.position[1])) < 1e-12 for p in skeleton.points.values())


def _standing_height(skeleton) -> float:
    """The span of the model's points from the lowest to the highest at q = 0 (standing: about the stature)."""
    from motionspec.skeleton.poses import body_poses

    poses = body_poses(skeleton, np.zeros(skeleton.n_dof))
    heights = [float(_world(skeleton, poses, name)[0, 2]) for name in skeleton.points]
    return max(heights) - min(heights)


def scene(source: ExportSource):
    """The trimesh Scene at the first sample, and the moving nodes (for the animation)."""
    import trimesh

    nodes = moving_nodes(source)
    out = trimesh.Scene()
    for name, (mesh, R, p) in nodes.items():
        mesh = mesh.copy()
        mesh.apply_transform(_to_gltf_axes())
        kind = "load" if name == getattr(source.load, "name", None) else ("head" if name == "head" else "body")
        mesh.visual.face_colors = COLOURS[kind]
        out.add_geometry(mesh, geom_name=name, node_name=name, transform=_matrix(R[0], p[0]))
    for name, mesh, colour in _static(source, nodes):
        mesh.apply_transform(_to_gltf_axes())
        mesh.visual.face_colors = COLOURS[colour]
        out.add_geometry(mesh, geom_name=name, node_name=name)
    return out, nodes


def _to_gltf_axes() -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = TO_OPENSIM
    return out


def _static(source: ExportSource, nodes) -> list:
    """(name, mesh in motionspec's world axes, colour): the floor under the motion, the tables."""
    xs = np.concatenate([p[:, 0] for _, _, p in nodes.values()])
    x0, x1 = float(xs.min()) - FLOOR_MARGIN, float(xs.max()) + FLOOR_MARGIN
    items = [("floor", _box([x1 - x0, 2 * FLOOR_MARGIN, FLOOR_THICKNESS],
                            [(x0 + x1) / 2, 0.0, -FLOOR_THICKNESS / 2]), "floor")]
    for i, s in enumerate(source.scenery):
        items.append((f"{s.name}{i + 1 if len(source.scenery) > 1 else ''}",
                      _box([s.width, TABLE_WIDTH, s.height], [s.x + s.width / 2, 0.0, s.z + s.height / 2]), "scenery"))
    return items


def glb_bytes(source: ExportSource) -> bytes:
    """The GLB file: trimesh's scene with the animation added (see the module docstring)."""
    from scipy.spatial.transform import Rotation

    out, nodes = scene(source)
    data = out.export(file_type="glb")
    time = source.time - source.time[0]
    tracks = {}
    for name, (_, R, p) in nodes.items():
        R_gltf = TO_OPENSIM @ R @ TO_OPENSIM.T
        quat = _continuous(Rotation.from_matrix(R_gltf).as_quat())  # x, y, z, w: glTF's order
        tracks[name] = (p @ TO_OPENSIM.T, quat)
    return add_animation(data, time, tracks, name=source.name)


def _continuous(quat: np.ndarray) -> np.ndarray:
    """Quaternions with each one on the side of its predecessor (q and -q are the same rotation)."""
    out = quat.copy()
    for i in range(1, len(out)):
        if out[i] @ out[i - 1] < 0:
            out[i] = -out[i]
    return out


def _chunks(data: bytes) -> tuple[dict, bytes]:
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or version != 2:
        raise ValueError("not a glTF 2 binary file")
    json_length, json_type = struct.unpack_from("<II", data, 12)
    tree = json.loads(data[20:20 + json_length])
    offset = 20 + json_length
    binary = b""
    if offset < length:
        bin_length, _ = struct.unpack_from("<II", data, offset)
        binary = data[offset + 8:offset + 8 + bin_length]
    return tree, binary


def _pack(tree: dict, binary: bytes) -> bytes:
    content = json.dumps(tree, separators=(",", ":")).encode("utf-8")
    content += b" " * (-len(content) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(content) + 8 + len(binary)
    return (struct.pack("<4sII", b"glTF", 2, total) + struct.pack("<II", len(content), 0x4E4F534A) + content
            + struct.pack("<II", len(binary), 0x004E4942) + binary)


def add_animation(data: bytes, time: np.ndarray, tracks: dict[str, tuple[np.ndarray, np.ndarray]],
                  name: str = "motion") -> bytes:
    """``data`` (a GLB) with an animation: node name -> (translations (N, 3), quaternions xyzw (N, 4))."""
    tree, binary = _chunks(data)
    binary = bytearray(binary)
    views, accessors = tree.setdefault("bufferViews", []), tree.setdefault("accessors", [])

    def accessor(values: np.ndarray, kind: str) -> int:
        values = np.ascontiguousarray(values, dtype="<f4")
        binary.extend(b"\0" * (-len(binary) % 4))
        views.append({"buffer": 0, "byteOffset": len(binary), "byteLength": values.nbytes})
        binary.extend(values.tobytes())
        entry = {"bufferView": len(views) - 1, "componentType": 5126, "count": int(values.shape[0]), "type": kind}
        if kind == "SCALAR":  # an animation's input needs its range
            entry.update(min=[float(values.min())], max=[float(values.max())])
        accessors.append(entry)
        return len(accessors) - 1

    index = {node.get("name"): i for i, node in enumerate(tree.get("nodes", []))}
    samplers, channels = [], []
    times = accessor(np.asarray(time, dtype=float), "SCALAR")
    for node_name, (translation, rotation) in tracks.items():
        node = tree["nodes"][index[node_name]]
        node.pop("matrix", None)  # an animated node has TRS properties only (glTF 2.0, 5.25)
        node.update(translation=[float(v) for v in translation[0]], rotation=[float(v) for v in rotation[0]])
        for path, values, kind in (("translation", translation, "VEC3"), ("rotation", rotation, "VEC4")):
            samplers.append({"input": times, "output": accessor(values, kind), "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": index[node_name], "path": path}})
    tree.setdefault("animations", []).append({"name": name, "samplers": samplers, "channels": channels})
    tree["buffers"] = [{"byteLength": len(binary) + (-len(binary) % 4)}]
    return _pack(tree, bytes(binary))


def write_glb(source: ExportSource, path) -> None:
    """The scene and its animation as ``path``."""
    from motionspec.results.io import write_binary

    write_binary(path, glb_bytes(source))
