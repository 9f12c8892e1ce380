"""The motion as a 3D scene (glTF 2.0, binary ``.glb``) a viewer plays: segments, load, floor and table.

The meshes are made with ``trimesh``: each body with mass is a node holding capsules from its origin to its
children's joints and to its grip and marker points (the stick figure with volume), each capsule's
radius sized from the body's mass and length as a cylinder of tissue density (``DENSITY``; the
anthropometric tables give the masses and lengths), between ``RADIUS_MIN`` and ``RADIUS_MAX``; a body with
contact points (a foot) is a wedge whose underside runs through them, as wide as that capsule.  The load is
a box of its size, the floor a thin slab under the motion, a table (the constraints' scenery) a block.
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
COLOURS = {"body": [110, 130, 180, 255], "load": [205, 150, 80, 255], "floor": [215, 215, 215, 255],
           "scenery": [150, 110, 80, 255]}


def _segment_mesh(skeleton, body):
    import trimesh

    ends = segment_ends(skeleton, body.name)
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
    """node name -> (mesh in its own frame (motionspec axes), R (N, 3, 3), p (N, 3)): bodies with mass, the load."""
    from motionspec.dynamics.loads import LevelLoad, TwoHandLoad
    from motionspec.skeleton.poses import body_poses

    skeleton = source.skeleton
    poses = body_poses(skeleton, source.q())
    nodes = {}
    for body in skeleton.bodies.values():
        if body.mass > 0:
            nodes[body.name] = (_segment_mesh(skeleton, body), *poses[body.name])
    load = source.load
    if load is not None and load.size is not None:
        R_WB, p_WB = poses[load.body]
        if isinstance(load, TwoHandLoad):  # level, midway between the two grips
            grips = [poses[b][1] + np.einsum("nij,j->ni", poses[b][0], np.asarray(g, dtype=float))
                     for b, g in zip(load.bodies, load.grips)]
            R, p = np.broadcast_to(np.eye(3), R_WB.shape).copy(), 0.5 * (grips[0] + grips[1])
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


def scene(source: ExportSource):
    """The trimesh Scene at the first sample, and the moving nodes (for the animation)."""
    import trimesh

    nodes = moving_nodes(source)
    out = trimesh.Scene()
    for name, (mesh, R, p) in nodes.items():
        mesh = mesh.copy()
        mesh.apply_transform(_to_gltf_axes())
        mesh.visual.face_colors = COLOURS["load" if name == getattr(source.load, "name", None) else "body"]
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
