"""Stitch solved phases into one motion along the timeline.

Each slot (a phase instance) is its sampled trajectory, mirrored for the odd
repeats of a mirrored gait step (left and right columns swapped) and moved
so that it starts where the previous slot ended: time, and the horizontal
position (``pelvis_tx`` and every world x column, the ground moment about the
origin accordingly).  Seams report the jumps left in q, q-dot, q-ddot and tau.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from motionspec.graph.model import PhaseGraph, Slot
from motionspec.results.trajectory import trajectory_table

FORWARD = "pelvis_tx"


@dataclass
class Stitched:
    columns: dict[str, np.ndarray]
    slots: list[str]  # per row: the slot label
    boundaries: list[tuple[str, float]]  # (slot label, start time)
    seams: list[dict]


def _swap_name(name: str, pairs: dict[str, str]) -> str:
    """Column name with left and right swapped (DOF pairs, and _l/_r point and body names)."""
    kind, _, rest = name.partition(".")
    if kind in ("q", "qd", "qdd", "tau") and rest in pairs:
        return f"{kind}.{pairs[rest]}"
    m = re.match(r"^(.*)_([lr])(\..*)?$", name)
    if m:
        return f"{m.group(1)}_{'r' if m.group(2) == 'l' else 'l'}{m.group(3) or ''}"
    return name


def _mirror(cols: dict[str, np.ndarray], skeleton) -> dict[str, np.ndarray]:
    pairs = {}
    for left, right in skeleton.mirror_pairs:
        pairs[left], pairs[right] = right, left
    out = {}
    for name, values in cols.items():
        source = _swap_name(name, pairs)
        out[name] = cols.get(source, values)
    return out


def _shift_x(cols: dict[str, np.ndarray], dx: float) -> None:
    for name in list(cols):
        if name == f"q.{FORWARD}" or (name.endswith(".x") and not name.startswith(("grf.", "grm."))):
            cols[name] = cols[name] + dx
    if "grm.y" in cols:  # moment about the origin of a wrench moved by dx along x
        cols["grm.y"] = cols["grm.y"] - dx * cols["grf.z"]
        cols["grm.z"] = cols["grm.z"] + dx * cols["grf.y"]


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
        cols = trajectory_table(outcome.problem, outcome.result.x)
        if slot.mirrored:
            cols = _mirror(cols, outcome.problem.skeleton)
        if previous is not None:
            _shift_x(cols, previous[f"q.{FORWARD}"][-1] - cols[f"q.{FORWARD}"][0])
        cols["time"] = cols["time"] + t0
        label = slot_label(slot, counts[slot.phase] > 1)
        if previous is not None:
            seams.append(_seam(bounds[-1][0], label, previous, cols, outcome.problem.skeleton.dof_names))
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
    """A column one phase does not have: a contact share is 0 there, anything else unknown."""
    return np.zeros(n) if name.startswith("share.") else np.full(n, np.nan)


def _seam(before: str, after: str, a: dict, b: dict, dofs: list[str]) -> dict:
    def jump(kind):
        return float(max(abs(b[f"{kind}.{d}"][0] - a[f"{kind}.{d}"][-1]) for d in dofs))

    return {"between": [before, after], "time_s": float(a["time"][-1]),
            "max_jump": {k: jump(k) for k in ("q", "qd", "qdd", "tau")}}


def write_stitched(path, stitched: Stitched) -> None:
    names = ["time", "percent"] + [n for n in stitched.columns if n not in ("time", "percent")]
    lines = [",".join(["phase"] + names)]
    data = np.column_stack([stitched.columns[n] for n in names])
    for label, row in zip(stitched.slots, data):
        lines.append(label + "," + ",".join(f"{v:.17g}" for v in row))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
