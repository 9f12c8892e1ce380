"""Ground reactions as an OpenSim ``.sto`` in the layout of OpenSim's ExternalLoads: one force per foot.

Columns per foot, with the foot's side as prefix (``r_``, ``l_``; another foot's own name): the force
``<p>ground_force_vx/vy/vz`` (N), its point of application, the centre of pressure on the floor,
``<p>ground_force_px/py/pz`` (m), and the free moment about the vertical there, ``<p>ground_torque_x/y/z``
(N m); all in OpenSim's ground axes (y up, z to the right: ``names.TO_OPENSIM``).  A foot's force is the
sum over its contact bodies (the 14-DOF preset's hind-foot and fore-foot), its centre of pressure where
that sum's moment about the origin has no horizontal part on the floor.  Where a foot carries less than
0.1 % of the body weight its force is written as zero and its centre of pressure as the last one it had
(OpenSim applies the force at that point; a zero force there is no load).

Beside the ``.sto`` goes the OpenSim ExternalLoads file that applies it (``external_loads_path``:
``<name>_external_loads.xml``, ``<name>`` the ``.sto``'s stem without ``_grf``): one ``ExternalForce`` per
foot, named like the foot, ``applied_to_body`` the foot's body nearest the ankle (the 14-DOF preset's
hind-foot, a body of the exported ``.osim``), force and point expressed in ground, ``force_identifier``
``r_ground_force_v``, ``point_identifier`` ``r_ground_force_p``, ``torque_identifier`` ``r_ground_torque_``,
and ``data_source_name`` and ``datafile`` the ``.sto``'s file name (relative: OpenSim reads it from the XML's
folder, so the two files move together).  As from force plates, the whole foot is loaded through that body:
the joint moments from the ankle up are motionspec's, a toe joint's are not (docs/exports.md).
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from motionspec.results.export.names import TO_OPENSIM
from motionspec.results.export.source import ExportError, ExportSource

SIDES = {"right": "r", "left": "l"}
UNLOADED = 1e-3  # of the body weight: a foot carrying less has no centre of pressure


def foot_bodies(source: ExportSource) -> dict[str, tuple[str, list[str | None]]]:
    """prefix -> (the foot's name, its contact bodies with a ground reaction in the table); ``{"": ("ground",
    [None])}`` for a skeleton that declares no feet but has a total ground reaction."""
    table, skeleton = source.table, source.skeleton
    feet = [(SIDES.get(f.name, f.name) + "_", f.name, [b for b in f.bodies if f"grf.{b}.x" in table])
            for f in skeleton.roles.feet]
    feet = {prefix: (name, bodies) for prefix, name, bodies in feet if bodies}
    if not feet:
        if "grf.x" not in table:
            raise ExportError(f"the motion of {source.name!r} has no ground reaction (its skeleton "
                              f"{skeleton.name!r} stands on fixed feet or no phase has ground contact); "
                              "there is nothing to write as a .sto")
        feet = {"": ("ground", [None])}
    return feet


def foot_wrenches(source: ExportSource) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """prefix -> (force (N, 3), centre of pressure (N, 3), free moment about z (N,)), motionspec's axes."""
    table, skeleton = source.table, source.skeleton
    feet = [(prefix, bodies) for prefix, (_, bodies) in foot_bodies(source).items()]
    weight = skeleton.total_mass * skeleton.gravity
    out = {}
    for prefix, bodies in feet:
        suffix = [f".{b}" if b else "" for b in bodies]
        F = sum(np.column_stack([table[f"grf{s}.{c}"] for c in "xyz"]) for s in suffix)
        M = sum(np.column_stack([table[f"grm{s}.{c}"] for c in "xyz"]) for s in suffix)
        loaded = F[:, 2] > UNLOADED * weight
        fz = np.where(loaded, F[:, 2], 1.0)
        cop = np.column_stack([-M[:, 1] / fz, M[:, 0] / fz, np.zeros(len(fz))])
        cop = _hold_last(cop, loaded)
        F = np.where(loaded[:, None], F, 0.0)
        free = np.where(loaded, M[:, 2] - (cop[:, 0] * F[:, 1] - cop[:, 1] * F[:, 0]), 0.0)
        out[prefix] = (F, cop, free)
    return out


def _hold_last(cop: np.ndarray, loaded: np.ndarray) -> np.ndarray:
    """Unloaded samples take the last loaded centre of pressure (the first loaded one before any)."""
    if not loaded.any():
        return np.zeros_like(cop)
    index = np.where(loaded, np.arange(len(loaded)), -1)
    index = np.maximum.accumulate(index)
    index[index < 0] = np.argmax(loaded)
    return cop[index]


def ground_reaction_columns(source: ExportSource) -> dict[str, np.ndarray]:
    """The ``.sto`` columns (without time), OpenSim's axes."""
    columns = {}
    for prefix, (F, cop, free) in foot_wrenches(source).items():
        F, cop = F @ TO_OPENSIM.T, cop @ TO_OPENSIM.T
        T = np.column_stack([np.zeros_like(free), np.zeros_like(free), free]) @ TO_OPENSIM.T
        for i, axis in enumerate("xyz"):
            columns[f"{prefix}ground_force_v{axis}"] = F[:, i]
        for i, axis in enumerate("xyz"):
            columns[f"{prefix}ground_force_p{axis}"] = cop[:, i]
        for i, axis in enumerate("xyz"):
            columns[f"{prefix}ground_torque_{axis}"] = T[:, i]
    return columns


def external_loads_path(sto: str | Path) -> Path:
    """Where the ExternalLoads file of the ``.sto`` at ``sto`` goes: ``lift_grf.sto`` -> ``lift_external_loads.xml``."""
    sto = Path(sto)
    return sto.with_name(sto.stem.removesuffix("_grf") + "_external_loads.xml")


def applied_body(skeleton, bodies: list[str]) -> str:
    """The body of a foot that takes its whole force: the one nearest the ankle (whose parent is not one of
    the foot's bodies), which must be a body of the exported ``.osim`` (a chain's last body)."""
    from motionspec.skeleton.mjcf import joint_chains

    rear = [b for b in bodies if skeleton.parent_joint_of(b).parent not in bodies] or bodies
    model_bodies = {chain[-1].child for chain in joint_chains(skeleton)}
    if rear[0] not in model_bodies:
        raise ExportError(f"the contact body {rear[0]!r} is not a body of the exported .osim model (a massless "
                          "body inside a joint chain); its ground reaction cannot be applied there")
    return rear[0]


def external_loads_text(source: ExportSource, sto_name: str) -> str | None:
    """The OpenSim ExternalLoads XML applying the ``.sto`` named ``sto_name`` (see the module docstring), or
    None when the skeleton declares no feet (no body to apply the total ground reaction to)."""
    from motionspec.results.export.osim import OPENSIM_VERSION

    feet = foot_bodies(source)
    if "" in feet:
        return None
    root = ET.Element("OpenSimDocument", Version=OPENSIM_VERSION)
    loads = ET.SubElement(root, "ExternalLoads", name=f"{source.name}_external_loads")
    objects = ET.SubElement(loads, "objects")
    for prefix, (name, bodies) in feet.items():
        force = ET.SubElement(objects, "ExternalForce", name=name)
        for tag, text in (("applied_to_body", applied_body(source.skeleton, bodies)),
                          ("force_expressed_in_body", "ground"), ("point_expressed_in_body", "ground"),
                          ("force_identifier", f"{prefix}ground_force_v"),
                          ("point_identifier", f"{prefix}ground_force_p"),
                          ("torque_identifier", f"{prefix}ground_torque_"), ("data_source_name", sto_name)):
            ET.SubElement(force, tag).text = text
    ET.SubElement(loads, "groups")
    ET.SubElement(loads, "datafile").text = sto_name
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8" ?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_sto(source: ExportSource, path) -> None:
    """The motion's ground reactions as ``path`` and, beside it, the ExternalLoads file that applies them
    (``external_loads_path``; see the module docstring)."""
    from motionspec.results.export.mot import mot_text
    from motionspec.results.io import write_text

    xml = external_loads_text(source, Path(path).name)
    write_text(path, mot_text(source.time, ground_reaction_columns(source), in_degrees=False,
                              name=f"{source.name} ground reactions"))
    if xml is not None:
        write_text(external_loads_path(path), xml)
