"""``motionspec plot`` / ``Result.plot``: the figures of ``results.figures`` written into OUT/plots/ (PNG, SVG).

* joint_angles     the skeleton's ``plot_angles`` in degrees, sign convention in each axis label
* joint_torques    its ``plot_torques`` in N m with the joints' strength (effort limits)
* snapshots        stick figures (segments, head, hands, soles) with the box and the scenery, in true
                   positions: small multiples for one phase, one panel per phase for a timeline; a
                   spatial model seen from the right, from the front and from above (one row each)
* ground_reaction  each foot's vertical share, stacked; ZMP and centres of pressure against the soles

A figure of a solve that did not converge carries a "NOT CONVERGED" banner.
"""

from __future__ import annotations

from pathlib import Path


def plot_results(out: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Write the figures into OUT/plots/ and return their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from motionspec.results.figures import build_figures

    matplotlib.rcParams["svg.fonttype"] = "none"  # SVG text stays text: searchable and editable
    figures = build_figures(Path(out))
    directory = Path(out) / "plots"
    directory.mkdir(exist_ok=True)
    written = []
    for name, fig in figures.items():
        for fmt in formats:
            path = directory / f"{name}.{fmt}"
            fig.savefig(path, dpi=200)
            written.append(path)
        plt.close(fig)
    return written
