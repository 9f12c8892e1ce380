"""Figures of a solved task (matplotlib, PNG and SVG), like paper 000's Figures 4-6.

* joint_angles     the skeleton's ``plot_angles`` over % of the task, phase boundaries marked
* joint_torques    its ``plot_torques``
* snapshots        a strip of stick figures (its ``segments`` and foot soles) with the box, and the scenery
                   the constraints declare (``ConstraintTerm.scenery``, e.g. the unload's table)
* ground_reaction  vertical and horizontal ground reaction; ZMP against the feet (support region)

Which DOFs, segments and feet: the skeleton's declared roles (``Skeleton.roles``); nothing here names a
preset's DOFs, so every preset plots.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _load(out: Path) -> tuple[dict[str, np.ndarray], list[str], list[tuple[str, float]], dict]:
    from motionspec.results.manifest import verify_results

    from motionspec.results.io import read_csv

    summary = verify_results(out)  # refuses an incomplete or changed directory
    stitched = out / "trajectory.csv"
    if stitched.exists():
        table = read_csv(stitched)
        labels = [str(slot) for slot in table.pop("phase")]  # the slot of each row
        bounds = [(b["slot"], b["start_s"]) for b in summary.get("timeline", [])]
    else:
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

    # The resolved spec names data files by absolute path (as solved); plotting reads none of them.
    task = load_spec(out / "spec.resolved.yaml", check=False, allow_paths=[Path(out).resolve().anchor])
    sk = build_skeleton(task.skeleton)
    load = build_load(task.load, sk) if task.load is not None else None
    scenery = [(name, item) for name, phase in task.phases.items() for term in phase.constraints if term.enabled
               for item in term.plugin().scenery()]
    return sk, load, scenery


def _place(sk, kin, q, name: str) -> tuple[float, float]:
    """World (x, z) of a stick-figure end: a point, or a body frame's origin."""
    if name in sk.points:
        p = sk.point_position(name, q)
        return float(p[0]), float(p[2])
    p = kin.bodies[name].p
    return float(p[0]), float(p[2])


def _snapshots(out: Path, table, labels, scene, count: int = 12):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    sk, load, scenery = scene
    fig, ax = plt.subplots(figsize=(12, 3.6), constrained_layout=True)
    picks = np.linspace(0, len(table["time"]) - 1, count).astype(int)
    forward = sk.roles.forward
    travels = forward is not None and np.ptp(table[f"q.{forward}"]) > 0.5
    spread = 0.0 if travels else 0.6  # a motion in place is spread out for reading
    for n, i in enumerate(picks):
        q = np.array([table[f"q.{d}"][i] for d in sk.dof_names])
        dx = n * spread
        kin = sk.kinematics(q)
        color = plt.cm.viridis(n / max(1, count - 1))
        for a, b in sk.roles.segments:
            (xa, za), (xb, zb) = _place(sk, kin, q, a), _place(sk, kin, q, b)
            ax.plot([xa + dx, xb + dx], [za, zb], color=color, lw=1.6)
        for foot in sk.roles.feet:
            sole = [_place(sk, kin, q, p) for p in foot.sole]
            if sole:
                ax.plot([x + dx for x, _ in sole], [z for _, z in sole], color=color, lw=1.2)
        if load is not None and f"{load.name}.x" in table:
            d, _, h = load.size
            cx, cz = table[f"{load.name}.x"][i] + dx, table[f"{load.name}.z"][i]
            ax.add_patch(Rectangle((cx - d / 2, cz - h / 2), d, h, fill=False, ec=color, lw=1.2))
    for phase, item in scenery:  # fixed objects the constraints declare (a table), in their phase's frame
        shift = _frame_offset(out, table, labels, phase, forward)
        ax.add_patch(Rectangle((item.x + shift, item.z), item.width, item.height, color="0.85", zorder=0))
    ax.axhline(0, color="0.3", lw=1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title("snapshots (colour: time)")
    return fig


def _frame_offset(out: Path, table, labels, phase: str, forward: str | None) -> float:
    """How far the stitcher moved ``phase`` along x (its geometry, like a table edge, is in its own frame)."""
    from motionspec.results.io import read_csv

    if forward is None:  # nothing walks: the stitcher moves nothing
        return 0.0
    own = read_csv(out / "phases" / phase / "trajectory.csv")[f"q.{forward}"]
    rows = [i for i, lab in enumerate(labels) if lab.split("#")[0] == phase]
    return float(table[f"q.{forward}"][rows[-1]] - own[-1]) if rows else 0.0


def _ground(table, bounds, feet):
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, constrained_layout=True)
    a1.plot(table["percent"], table["grf.z"], label="vertical")
    a1.plot(table["percent"], table["grf.x"], label="antero-posterior")
    for n, foot in enumerate(feet):  # each foot's share, where the table has per-body reactions
        parts = [table[f"grf.{b}.z"] for b in foot.bodies if f"grf.{b}.z" in table]
        if parts:
            a1.plot(table["percent"], sum(parts), color=f"C{3 + n}", lw=1.0, ls="--", label=f"vertical, {foot.name}")
    a1.set_ylabel("ground reaction (N)")
    a1.legend(fontsize=8)
    a2.plot(table["percent"], table["zmp.x"], color="k", lw=1.6, label="ZMP")
    for n, foot in enumerate(feet):
        rear, front = (f"{foot.sole[0]}.x", f"{foot.sole[-1]}.x") if foot.sole else (None, None)
        if rear in table and front in table:
            a2.fill_between(table["percent"], table[rear], table[front], color=f"C{3 + n}", alpha=0.15,
                            label=f"foot {foot.name} ({foot.sole[0]} to {foot.sole[-1]})")
        for body in foot.bodies:  # each contact body's centre of pressure (gaps where it carries nothing)
            if f"cop.{body}.x" in table:
                a2.plot(table["percent"], table[f"cop.{body}.x"], color=f"C{3 + n}", lw=0.8, label=f"CoP {body}")
    a2.set_ylabel("x (m)")
    a2.set_xlabel("task (%)")
    if a2.get_legend_handles_labels()[0]:
        a2.legend(fontsize=8)
    for ax in (a1, a2):
        ax.grid(alpha=0.3)
        _phase_lines(ax, table, bounds)
    return fig


def _shown(declared: tuple[str, ...], sk, prefix: str, table) -> list[str]:
    """The declared DOFs present in the table (every actuated DOF when the skeleton declares none)."""
    wanted = declared or tuple(sk.actuated_dofs)
    return [d for d in wanted if f"{prefix}.{d}" in table]


def plot_results(out: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write the figures into OUT/plots/ and return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table, labels, bounds, _ = _load(out)
    scene = _skeleton(out)
    sk = scene[0]
    roles = sk.roles
    figures = {
        "joint_angles": _profiles(table, bounds, "q", _shown(roles.plot_angles, sk, "q", table), "deg",
                                  180 / np.pi, "joint angles"),
        "joint_torques": _profiles(table, bounds, "tau", _shown(roles.plot_torques, sk, "tau", table), "N m", 1.0,
                                   "joint torques"),
        "snapshots": _snapshots(out, table, labels, scene),
        "ground_reaction": _ground(table, bounds, roles.feet),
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
