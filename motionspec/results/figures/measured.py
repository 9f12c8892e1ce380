"""Predicted against measured joint angles over normalized time, one panel per compared angle.

What ``motionspec report OUT --measured FILE`` shows beside its RMSE / r table: the curves the metrics were
computed from (``analysis.compare``: both motions resampled on normalized time, 0 = start, 100 % = end, in
degrees), so a reader sees whether an error is an offset, a lag or a different shape.  The trials come in
as ``analysis.compare.Comparison`` objects (duck-typed: ``source``, ``curves``, ``rmse_deg``,
``pearson_r``), so this module needs nothing of the analysis layer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from motionspec.results.figures.common import FIGURE_WIDTH, sign_label, style, title

PREDICTED_COLOUR = "C0"
MEASURED_COLOURS = ("C1", "C2", "C3", "C4", "C5", "C6", "C8", "C9")  # one per trial, cycled


def measured_overlay(motion, trials: list) -> object:
    """A figure: per angle compared in any trial, the prediction (thick) and each trial (thin), RMSE and r."""
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(name for trial in trials for name in trial.curves))
    fig, axes = plt.subplots(len(names), 1, figsize=(FIGURE_WIDTH, 0.6 + 1.55 * len(names)), sharex=True,
                             constrained_layout=True, squeeze=False)
    axes = list(axes[:, 0])
    for ax, name in zip(axes, names):
        style(ax)
        drawn_prediction = False
        notes = []
        for n, trial in enumerate(trials):
            if name not in trial.curves:
                continue
            predicted, measured = trial.curves[name]
            percent = np.linspace(0.0, 100.0, len(predicted))
            if not drawn_prediction:  # the same prediction for every trial
                ax.plot(percent, predicted, color=PREDICTED_COLOUR, lw=2.0, label="predicted")
                drawn_prediction = True
            label = Path(trial.source).name
            ax.plot(percent, measured, color=MEASURED_COLOURS[n % len(MEASURED_COLOURS)], lw=1.1, ls="--",
                    label=f"measured: {label}")
            notes.append(f"{label}: RMSE {trial.rmse_deg[name]:.2f} deg, r {trial.pearson_r[name]:.2f}"
                         if len(trials) > 1 else
                         f"RMSE {trial.rmse_deg[name]:.2f} deg, r {trial.pearson_r[name]:.2f}")
        ax.text(0.01, 0.96, "\n".join(notes), transform=ax.transAxes, ha="left", va="top", fontsize=7,
                color="0.25", bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
        ax.set_xlim(0, 100)
        ax.set_ylabel(_label(motion.skeleton, name), fontsize=8)
    axes[0].legend(fontsize=7, loc="upper right", framealpha=0.85)
    axes[-1].set_xlabel("motion (% of its duration: both resampled on normalized time)")
    title(fig, "predicted and measured joint angles", motion)
    return fig


def _label(skeleton, name: str) -> str:
    """A DOF's sign convention (``common.sign_label``); a derived angle (``trunk_pitch``) by its name."""
    if name in skeleton.dof_names:
        return sign_label(skeleton, name, "deg")
    return f"{name}\n(deg)"
