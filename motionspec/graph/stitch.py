"""Stitch solved phases into one motion along the timeline.

Each slot (a phase instance) is its sampled trajectory, mirrored for the odd
repeats of a mirrored gait step and moved so that it starts where the previous
slot ended: in time, and along the skeleton's walking direction (its declared
``forward`` DOF; every world position column, the ground moment about the
origin and each contact body's centre of pressure accordingly).  Mirroring swaps the columns of the skeleton's left/right
DOF, point and body names and reflects the lateral world axis.  Seams report
the jumps left in q, q-dot, q-ddot and tau.  Nothing here knows a preset's names:
they come from ``Skeleton.roles``.  ``results.files`` writes the stitched table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionspec.graph.model import PhaseGraph, Slot

COORDINATES = ("q", "qd", "qdd", "tau")  # per-DOF column kinds
AXES = {"x": 0, "y": 1, "z": 2}
LATERAL = 1  # world y: the subject's left (the mirror reflects it)


@dataclass
class Stitched:
    columns: dict[str, np.ndarray]
    slots: list[str]  # per row: the slot label
    boundaries: list[tuple[str, float]]  # (slot label, start time)
    seams: list[dict]


def _position_axis(name: str) -> int | None:
    """World axis of a position column ('<point>.x', 'com.y', 'zmp.x', '<load>.z', 'cop.<body>.x'), else None."""
    stem, dot, axis = name.rpartition(".")
    if not dot or axis not in AXES or stem in ("grf", "grm", "angle", *COORDINATES):
        return None
    if "." in stem and not stem.startswith("cop."):
        return None
    return AXES[axis]


def _wrench_prefixes(cols: dict) -> list[tuple[str, str]]:
    """(force prefix, moment prefix) of every ground wrench in the table: the total and each contact body's."""
    return [(f, "grm" + f[3:]) for f in (n[:-2] for n in cols if n.startswith("grf") and n.endswith(".x"))
            if f"grm{f[3:]}.x" in cols]


def _lateral(name: str) -> bool:
    """A column that flips sign in the sagittal mirror: lateral forces, moments about x and z (pseudo-vector)."""
    stem, _, axis = name.rpartition(".")
    return (stem.startswith("grf") and axis == "y") or (stem.startswith("grm") and axis in ("x", "z"))


def _swap_name(name: str, skeleton) -> str:
    """The column holding the left/right counterpart of ``name`` (each dotted part mirrored)."""
    return ".".join(skeleton.mirror_name(part) for part in name.split("."))


def _mirror(cols: dict[str, np.ndarray], skeleton) -> dict[str, np.ndarray]:
    """The slot seen in the mirror: left and right swapped, signed DOFs and lateral components negated."""
    signs = dict(zip(skeleton.dof_names, skeleton.mirror_signs()))
    out = {}
    for name, values in cols.items():
        value = cols.get(_swap_name(name, skeleton), values)
        kind, _, rest = name.partition(".")
        if kind in COORDINATES and rest in signs:
            value = signs[rest] * value
        elif _position_axis(name) == LATERAL or _lateral(name) or name.endswith((".vy", ".ay")):
            value = 0.0 - value  # a reflection: lateral vectors flip, the moment (a pseudo-vector) in x and z
            # (0.0 - v rather than -v: a structural zero stays 0, not -0, in the written CSV)
        out[name] = value
    return out


def _shift(cols: dict[str, np.ndarray], skeleton, distance: float) -> None:
    """Move a slot ``distance`` along the forward DOF: its q, every world position, the ground moment."""
    axis = skeleton.forward_axis()
    cols[f"q.{skeleton.roles.forward}"] = cols[f"q.{skeleton.roles.forward}"] + distance
    d = distance * axis
    for name in list(cols):
        index = _position_axis(name)
        if index is not None and d[index] != 0.0:
            cols[name] = cols[name] + d[index]
    for f, m in _wrench_prefixes(cols):  # moment about the origin of a wrench moved by d: M + d x F
        fx, fy, fz = cols[f"{f}.x"], cols[f"{f}.y"], cols[f"{f}.z"]
        cols[f"{m}.x"] = cols[f"{m}.x"] + d[1] * fz - d[2] * fy
        cols[f"{m}.y"] = cols[f"{m}.y"] + d[2] * fx - d[0] * fz
        cols[f"{m}.z"] = cols[f"{m}.z"] + d[0] * fy - d[1] * fx


def slot_label(slot: Slot, repeated: bool) -> str:
    return f"{slot.phase}#{slot.repeat + 1}" if repeated else slot.phase


def stitch(graph: PhaseGraph, outcomes: dict) -> Stitched:
    counts = {s.phase: 0 for s in graph.timeline}
    for s in graph.timeline:
        counts[s.phase] += 1
    pieces, labels, bounds, seams = [], [], [], []
    t0, previous = 0.0, None
    for slot in graph.timeline:
        outcome = outcomes[slot.phase]
        cols = outcome.trajectory()
        skeleton = outcome.problem.skeleton
        if slot.mirrored:
            cols = _mirror(cols, skeleton)
        forward = skeleton.roles.forward
        if previous is not None and forward is not None:
            _shift(cols, skeleton, previous[f"q.{forward}"][-1] - cols[f"q.{forward}"][0])
        cols["time"] = cols["time"] + t0
        label = slot_label(slot, counts[slot.phase] > 1)
        if previous is not None:
            revolute = {j.name for j in skeleton.joints if j.kind.name == "REVOLUTE"}
            seams.append(_seam(bounds[-1][0], label, previous, cols, skeleton.dof_names, revolute))
            cols = {k: v[1:] for k, v in cols.items()}  # the seam sample belongs to the previous slot
        bounds.append((label, float(t0)))
        pieces.append(cols)
        labels += [label] * len(cols["time"])
        t0 = float(cols["time"][-1])
        previous = cols if previous is None or len(cols["time"]) else previous
    names = list(dict.fromkeys(n for p in pieces for n in p))
    columns = {n: np.concatenate([p[n] if n in p else _missing(n, len(p["time"])) for p in pieces]) for n in names}
    total = columns["time"][-1]
    columns["percent"] = 100.0 * columns["time"] / total if total > 0 else columns["time"] * 0
    return Stitched(columns, labels, bounds, seams)


def _missing(name: str, n: int) -> np.ndarray:
    """A column one phase does not have: a contact body's force is 0 there (it is off the floor), anything else
    unknown."""
    return np.zeros(n) if name.startswith(("grf.", "grm.")) else np.full(n, np.nan)


def _seam(before: str, after: str, a: dict, b: dict, dofs: list[str], revolute: set[str]) -> dict:
    """Largest differences between the two phases' values at the seam instant: q, q-dot of every DOF, q-ddot and
    tau of the revolute ones (one unit per number), the vertical ground reaction (total and each contact body's)."""
    def jump(kind, names):
        return float(max((abs(b[f"{kind}.{d}"][0] - a[f"{kind}.{d}"][-1]) for d in names), default=0.0))

    forces = [n for n in a if n.startswith("grf") and n.endswith(".z") and n in b]
    out = {k: jump(k, dofs) for k in ("q", "qd")}
    out["qdd"] = jump("qdd", [d for d in dofs if d in revolute])  # rad/s^2: the check's unit
    out["tau"] = jump("tau", [d for d in dofs if d in revolute])
    if forces:
        out["grf"] = float(max(abs(b[n][0] - a[n][-1]) for n in forces))
    return {"between": [before, after], "time_s": float(a["time"][-1]), "max_jump": out}
