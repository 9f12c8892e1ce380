"""The figures of a solved task, one module per figure (matplotlib; written as PNG and SVG by ``results.plots``).

* ``profiles``   joint angles (deg) and joint torques (N m, with the joints' strength), the sign
                 convention of each DOF in its axis label (``SkeletonRoles.signs``)
* ``snapshots``  stick figures in their true positions: small multiples for one phase, one panel per
                 phase for a timeline; a colour bar for time; the scenery the constraints declare
* ``ground``     ground reaction (each foot's share stacked), ZMP and centres of pressure against the soles
* ``measured``   predicted against measured joint angles over normalized time (the report's comparison)
* ``stick``      one stick figure (segments, head, hands, soles, the load) as the model declares it
* ``data``       the results directory read once (``Motion``); ``common`` the shared pieces, among them
                 the "NOT CONVERGED" banner every figure of a failed solve carries

Nothing here names a preset's DOFs, points or bodies: what is drawn is the skeleton's declared roles
(``Skeleton.roles``), so every preset plots.
"""

from __future__ import annotations

from pathlib import Path

from motionspec.results.figures.data import Motion, load_motion

NAMES = ("joint_angles", "joint_torques", "snapshots", "ground_reaction")


def build_figures(out: Path | Motion) -> dict[str, object]:
    """The figures (matplotlib ``Figure`` objects, by name) of a results directory, not yet written.

    A directory of several phases without a timeline (no stitched ``trajectory.csv``: the phases are not
    one motion) gets each phase's figures, named ``<figure>_<phase>``.
    """
    if isinstance(out, Motion):
        return _drawn(out)
    from motionspec.results.manifest import verify_results

    out = Path(out)
    phases = [p["name"] for p in verify_results(out)["phases"]]
    if (out / "trajectory.csv").exists() or len(phases) == 1:
        return _drawn(load_motion(out))
    return {f"{name}_{phase}": fig for phase in phases for name, fig in _drawn(load_motion(out, phase)).items()}


def _drawn(motion: Motion) -> dict[str, object]:
    from motionspec.results.figures.ground import ground_reaction
    from motionspec.results.figures.profiles import joint_angles, joint_torques
    from motionspec.results.figures.snapshots import snapshots

    return {"joint_angles": joint_angles(motion), "joint_torques": joint_torques(motion),
            "snapshots": snapshots(motion), "ground_reaction": ground_reaction(motion)}


__all__ = ["NAMES", "Motion", "build_figures", "load_motion"]
