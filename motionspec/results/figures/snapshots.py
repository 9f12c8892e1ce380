"""Stick-figure snapshots in their true positions, coloured by time, with a colour bar.

* One phase: small multiples, one panel per instant, every panel with the
  same world limits (the motion's own extent), so a lift in place stays in
  place and a step shows how far it went.
* Several phases (a timeline): one panel per phase, in the order the timeline
  first reaches it, the instants of every slot of that phase (the three
  carrying steps) drawn over each other where they happened.  Panels share
  the z scale and are as wide as their x extent, so the metres agree.

A planar model is seen from its right (the sagittal view, x-z); a spatial one
(``stick.views``) gets rows of the same instants seen from the front (the
frontal view, y-z, the subject's left on the right, with the sagittal row's z
limits) and from above (the top view, x-y), every row with the same
horizontal span.  The fixed objects the constraints declare (a table) are
drawn where they are in the world, the floor at z = 0.  Each panel is named
``snapshots:<what>`` (``Axes.get_label``; ``snapshots:<view>:<what>`` with
several views) and the colour bar ``snapshots:time``.
"""

from __future__ import annotations

import numpy as np

from motionspec.results.figures.common import FIGURE_WIDTH, time_colormap, title
from motionspec.results.figures.stick import VIEWS, draw, pose, views

SMALL_MULTIPLES = 6  # instants of a one-phase motion: 0, 20, ... 100 %
PER_SLOT = 4  # instants of each slot of a timeline (its end is the next slot's start)
MARGIN = 0.06  # m around what is drawn
MAX_HEIGHT = 4.0  # inches: a timeline that covers little ground gets a narrower figure, not a taller one
VIEW_NAMES = {"sagittal": "sagittal (from the right)", "frontal": "frontal (from the front, y to the subject's left)",
              "top": "top (from above)"}


def snapshots(motion):
    """The snapshot figure of ``motion`` (small multiples for one phase, one panel per phase otherwise)."""
    if len(motion.phase_order) == 1:
        return _small_multiples(motion)
    return _per_phase(motion)


def _caption(shown: tuple[str, ...], where: str) -> str:
    """What the horizontal axes are (one view), or which row is which view (two, on a line of their own)."""
    if len(shown) == 1:
        return f"x (m), world frame: {where}"
    return "rows: " + ", ".join(VIEW_NAMES[v] for v in shown) + f"\nworld frame: {where}"


def _label(shown: tuple[str, ...], view: str, what: str) -> str:
    return f"snapshots:{what}" if len(shown) == 1 else f"snapshots:{view}:{what}"


def _small_multiples(motion):
    import matplotlib.pyplot as plt

    shown = views(motion.skeleton)
    n_rows = len(motion.table["time"])
    rows = np.unique(np.linspace(0, n_rows - 1, SMALL_MULTIPLES).round().astype(int))
    poses = [pose(motion, i) for i in rows]
    limits = _same_scale({view: _limits(poses, motion.scenery, view) for view in shown})
    width = FIGURE_WIDTH / len(rows)
    least = 1.5 if len(shown) == 1 else 0.6  # inches
    heights = [max(least, width * (z1 - z0) / (h1 - h0)) for (h0, h1), (z0, z1) in limits.values()]
    fig, axes = plt.subplots(len(shown), len(rows), figsize=(FIGURE_WIDTH + 0.7, sum(heights) + 0.9),
                             sharey="row", constrained_layout=True, squeeze=False,
                             gridspec_kw={"height_ratios": heights})
    cmap, norm = _time_scale(motion)
    for r, view in enumerate(shown):
        (h0, h1), (z0, z1) = limits[view]
        for ax, i, p in zip(axes[r], rows, poses):
            t = motion.table["time"][i]
            _scene(ax, motion.scenery, view)
            draw(ax, p, cmap(norm(t)), view=view)
            if r == 0:
                ax.set_title(f"t = {t:.2f} s", fontsize=8)
            _frame(ax, (h0, h1), (z0, z1), _label(shown, view, f"t={t:.3f}"))
        _label_row(axes[r], view, shown)
    fig.supxlabel(_caption(shown, "every panel at its true position"), fontsize=9)
    _colour_bar(fig, axes.ravel(), cmap, norm)
    title(fig, f"snapshots of {motion.phase_order[0]}", motion)
    return fig


def _label_row(row, view: str, shown) -> None:
    """The axis labels of one view's row of panels: each panel's horizontal axis when several views are
    stacked (the sagittal caption below the figure says it for one), the vertical axis on the first panel."""
    if len(shown) > 1:
        for ax in row:
            ax.set_xlabel(VIEWS[view][2], fontsize=7, labelpad=1)
    row[0].set_ylabel(VIEWS[view][3] if len(shown) == 1 else f"{view}\n{VIEWS[view][3]}",
                      fontsize=8 if len(shown) > 1 else None)


def _per_phase(motion):
    import matplotlib.pyplot as plt

    shown = views(motion.skeleton)
    table, slots = motion.table, motion.slots
    panels = []
    for phase in motion.phase_order:
        picks: list[int] = []
        own = [s for s in dict.fromkeys(slots) if s.split("#")[0] == phase]
        for n, slot in enumerate(own):
            rows = [i for i, s in enumerate(slots) if s == slot]
            ends = np.linspace(rows[0], rows[-1], PER_SLOT + 1).round().astype(int)
            picks += list(ends if n == len(own) - 1 else ends[:-1])
        scenery = [s for s in motion.scenery if s.phase == phase]
        poses = [pose(motion, i) for i in picks]
        panels.append((phase, len(own), picks, poses,
                       _same_scale({view: _limits(poses, scenery, view) for view in shown})))
    vertical = {v: (min(lim[v][1][0] for *_, lim in panels), max(lim[v][1][1] for *_, lim in panels)) for v in shown}
    z0, z1 = vertical["sagittal"]
    widths = [lim["sagittal"][0][1] - lim["sagittal"][0][0] for *_, lim in panels]
    inches = min(MAX_HEIGHT, FIGURE_WIDTH * (z1 - z0) / sum(widths))  # the sagittal row's height, metres to scale
    width = inches * sum(widths) / (z1 - z0)
    heights = [inches * (v1 - v0) / (z1 - z0) for v0, v1 in vertical.values()]
    fig, axes = plt.subplots(len(shown), len(panels), figsize=(width + 0.9, sum(heights) + 1.1), sharey="row",
                             gridspec_kw={"width_ratios": widths, "height_ratios": heights}, constrained_layout=True,
                             squeeze=False)
    cmap, norm = _time_scale(motion)
    for r, view in enumerate(shown):
        for ax, (phase, repeats, picks, poses, limits) in zip(axes[r], panels):
            _scene(ax, motion.scenery, view)
            for i, p in zip(picks, poses):
                draw(ax, p, cmap(norm(table["time"][i])), lw=1.2, view=view)
            if r == 0:
                ax.set_title(phase + (f" ({repeats} steps)" if repeats > 1 else ""), fontsize=8)
            _frame(ax, limits[view][0], vertical[view], _label(shown, view, phase))
        _label_row(axes[r], view, shown)
    fig.supxlabel(_caption(shown, "every phase at its true position"), fontsize=9)
    _colour_bar(fig, axes.ravel(), cmap, norm)
    title(fig, "snapshots, one panel per phase", motion)
    return fig


def _same_scale(limits: dict) -> dict:
    """The views' limits with one horizontal span (the widest, each view centred on what it shows) and one
    vertical range for the views that stand on the floor (z up; the top view keeps its own): a metre is as
    long in every view of an instant."""
    span = max(h1 - h0 for (h0, h1), _ in limits.values())
    upright = [v for view, (_, v) in limits.items() if VIEWS[view][1] == 2]
    z = (min(v[0] for v in upright), max(v[1] for v in upright)) if upright else None
    return {view: ((0.5 * (h0 + h1 - span), 0.5 * (h0 + h1 + span)), z if VIEWS[view][1] == 2 else v)
            for view, ((h0, h1), v) in limits.items()}


def _limits(poses, scenery, view: str = "sagittal") -> tuple[tuple[float, float], tuple[float, float]]:
    """Horizontal and vertical limits of ``view`` around every pose and object drawn (floor included),
    MARGIN wide; the scenery (a table, known in x-z only) counts in the sagittal view."""
    hs, vs = [], [0.0] if VIEWS[view][1] == 2 else []  # the floor, in a view with z up
    for p in poses:
        h, v = p.extent(view)
        hs += h
        vs += v
    if view == "sagittal":
        hs += [v for s in scenery for v in (s.x, s.x + s.width)]
        vs += [s.z + s.height for s in scenery]
    return (min(hs) - MARGIN, max(hs) + MARGIN), (min(vs) - MARGIN, max(vs) + MARGIN)


def _time_scale(motion):
    from matplotlib.colors import Normalize

    return time_colormap(), Normalize(0.0, float(motion.table["time"][-1]) or 1.0)


def _scene(ax, scenery, view: str = "sagittal") -> None:
    """The floor (in a view with z up) and the fixed objects (light grey, behind everything); the objects,
    placed in x-z only, in the sagittal view."""
    from matplotlib.patches import Rectangle

    if VIEWS[view][1] != 2:
        return
    ax.axhspan(-1.0, 0.0, color="0.9", lw=0, zorder=0)
    ax.axhline(0.0, color="0.35", lw=0.9, zorder=1)
    for item in (scenery if view == "sagittal" else ()):
        ax.add_patch(Rectangle((item.x, item.z), item.width, item.height, fc="0.82", ec="0.55", lw=0.6, zorder=1))


def _frame(ax, xlim, zlim, label: str) -> None:
    ax.set_xlim(*xlim)
    ax.set_ylim(*zlim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_label(label)
    ax.tick_params(labelsize=7)
    ax.spines[["top", "right"]].set_visible(False)


def _colour_bar(fig, axes, cmap, norm) -> None:
    from matplotlib.cm import ScalarMappable

    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), shrink=0.85, pad=0.01, aspect=25)
    bar.set_label("time (s)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    bar.ax.set_label("snapshots:time")
