"""Figures of a solved task (matplotlib, PNG and SVG), like paper 000's Figures 4-6.

* joint_angles     spine, shoulder, elbow, right hip, right knee over % of the task, phase boundaries marked
* joint_torques    spine, shoulder, right hip
* snapshots        a strip of stick figures with the box (and the table when the spec has one)
* ground_reaction  vertical and horizontal ground reaction; ZMP against the feet (support region)
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

ANGLES = ["spine", "shoulder", "elbow", "hip_r", "knee_r"]
TORQUES = ["spine", "shoulder", "hip_r"]


def _load(out: Path) -> tuple[dict[str, np.ndarray], list[str], list[tuple[str, float]], dict]:
    summary = json.loads((out / "summary.json").read_text())
    stitched = out / "trajectory.csv"
    if stitched.exists():
        lines = stitched.read_text().splitlines()
        names = lines[0].split(",")[1:]
        labels = [line.split(",", 1)[0] for line in lines[1:]]
        data = np.array([[float(v) for v in line.split(",")[1:]] for line in lines[1:]])
        table = {n: data[:, i] for i, n in enumerate(names)}
        bounds = [(b["slot"], b["start_s"]) for b in summary.get("timeline", [])]
    else:
        from motionspec.results.trajectory import read_csv

        phase = summary["phases"][0]["name"]
        table = read_csv(out / "phases" / phase / "trajectory.csv")
        table["percent"] = 100 * table["time"] / table["time"][-1]
        labels = [phase] * len(table["time"])
        bounds = [(phase, 0.0)]
    return table, labels, bounds, summary


def _phase_lines(ax, table, bounds) -> None:
    total = table["time"][-1]
    for label, start in bounds:
        x = 100 * start / total if total else 0
        ax.axvline(x, color="0.7", lw=0.8, ls="--")
        ax.text(x + 0.5, 1.0, label, transform=ax.get_xaxis_transform(), fontsize=7, va="top", rotation=90,
                color="0.4")


def _profiles(table, bounds, prefix: str, dofs: list[str], unit: str, scale: float, title: str):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(dofs), 1, figsize=(8, 1.9 * len(dofs)), sharex=True, constrained_layout=True)
    for ax, dof in zip(np.atleast_1d(axes), dofs):
        ax.plot(table["percent"], table[f"{prefix}.{dof}"] * scale, color="C0", lw=1.5)
        ax.set_ylabel(f"{dof} ({unit})")
        ax.grid(alpha=0.3)
        _phase_lines(ax, table, bounds)
    np.atleast_1d(axes)[-1].set_xlabel("task (%)")
    fig.suptitle(title)
    return fig


def _skeleton(out: Path):
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(out / "spec.resolved.yaml", check=False)
    sk = build_skeleton(task.skeleton)
    load = build_load(task.load, sk) if task.load is not None else None
    table_geometry = (None, None)
    for name, phase in task.phases.items():
        for term in phase.constraints:
            if term.name == "box_table_clearance":
                table_geometry = (name, (term.params.edge_x, term.params.top_z))
    return sk, load, table_geometry


def _snapshots(out: Path, table, labels, count: int = 12):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from motionspec.skeleton.model import WORLD

    sk, load, (table_phase, table_geometry) = _skeleton(out)
    fig, ax = plt.subplots(figsize=(12, 3.6), constrained_layout=True)
    picks = np.linspace(0, len(table["time"]) - 1, count).astype(int)
    spread = 0.0 if np.ptp(table["q.pelvis_tx"]) > 0.5 else 0.6  # a motion in place is spread out for reading
    for n, i in enumerate(picks):
        q = np.array([table[f"q.{d}"][i] for d in sk.dof_names])
        dx = n * spread
        kin = sk.kinematics(q)
        color = plt.cm.viridis(n / max(1, count - 1))
        for joint in sk.joints:
            if joint.parent == WORLD or sk.bodies[joint.parent].mass == 0:
                continue
            a, b = kin.bodies[joint.parent].p, kin.bodies[joint.child].p
            ax.plot([float(a[0]) + dx, float(b[0]) + dx], [float(a[2]), float(b[2])], color=color, lw=1.6)
        for point in sk.points.values():  # segments that end in a point rather than a joint (hand, head)
            if point.kind in ("grip", "marker"):
                a, b = kin.bodies[point.body].p, sk.point_position(point.name, q)
                ax.plot([float(a[0]) + dx, b[0] + dx], [float(a[2]), b[2]], color=color, lw=1.6)
        for side in "rl":
            pts = [sk.point_position(f"{p}_{side}", q) for p in ("heel", "ball", "toe") if f"{p}_{side}" in sk.points]
            if pts:
                ax.plot([p[0] + dx for p in pts], [p[2] for p in pts], color=color, lw=1.2)
        if load is not None and f"{load.name}.x" in table:
            d, _, h = load.size
            cx, cz = table[f"{load.name}.x"][i] + dx, table[f"{load.name}.z"][i]
            ax.add_patch(Rectangle((cx - d / 2, cz - h / 2), d, h, fill=False, ec=color, lw=1.2))
    if table_geometry is not None:
        edge, top = table_geometry
        shift = _frame_offset(out, table, labels, table_phase)
        ax.add_patch(Rectangle((edge + shift, 0), 0.6, top, color="0.85", zorder=0))
    ax.axhline(0, color="0.3", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("snapshots (colour: time)")
    return fig


def _frame_offset(out: Path, table, labels, phase: str) -> float:
    """How far the stitcher moved ``phase`` along x (its geometry, like a table edge, is in its own frame)."""
    from motionspec.results.trajectory import read_csv

    own = read_csv(out / "phases" / phase / "trajectory.csv")["q.pelvis_tx"]
    rows = [i for i, lab in enumerate(labels) if lab.split("#")[0] == phase]
    return float(table["q.pelvis_tx"][rows[-1]] - own[-1]) if rows else 0.0


def _ground(table, bounds):
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, constrained_layout=True)
    a1.plot(table["percent"], table["grf.z"], label="vertical")
    a1.plot(table["percent"], table["grf.x"], label="antero-posterior")
    a1.set_ylabel("ground reaction (N)")
    a1.legend(fontsize=8)
    a2.plot(table["percent"], table["zmp.x"], color="k", lw=1.6, label="ZMP")
    for side, color in (("r", "C3"), ("l", "C2")):
        if f"heel_{side}.x" in table:
            a2.fill_between(table["percent"], table[f"heel_{side}.x"], table[f"toe_{side}.x"], color=color, alpha=0.15,
                            label=f"foot {side} (heel to toe)")
    a2.set_ylabel("x (m)")
    a2.set_xlabel("task (%)")
    a2.legend(fontsize=8)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        _phase_lines(ax, table, bounds)
    return fig


def plot_results(out: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write the figures into OUT/plots/ and return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table, labels, bounds, _ = _load(out)
    figures = {
        "joint_angles": _profiles(table, bounds, "q", [d for d in ANGLES if f"q.{d}" in table], "deg",
                                  180 / np.pi, "joint angles"),
        "joint_torques": _profiles(table, bounds, "tau", [d for d in TORQUES if f"tau.{d}" in table], "N m", 1.0,
                                   "joint torques"),
        "snapshots": _snapshots(out, table, labels),
        "ground_reaction": _ground(table, bounds),
    }
    directory = out / "plots"
    directory.mkdir(exist_ok=True)
    written = []
    for name, fig in figures.items():
        for fmt in formats:
            path = directory / f"{name}.{fmt}"
            fig.savefig(path, dpi=130)
            written.append(path)
        plt.close(fig)
    return written
