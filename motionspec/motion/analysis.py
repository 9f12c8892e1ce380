"""The analysis step a spec requests after a solve: ground reactions estimated from the solved motion.

A spec's ``analysis: {grf: {...}}`` (``spec.models.GrfAnalysisSpec``: the
options of ``motionspec grf``, with its names and defaults) makes
``motionspec solve`` run the estimation of ``motion.grf`` on the motion it has
just written and put the files of ``motionspec grf OUT`` into ``OUT/grf/``
before the manifest is built, so they are listed in it like every other result.

:func:`run_analyses` is called by ``results.files.write_contents`` (passed in
by ``api.run``: the results layer does not import this one) on the directory
being written.  It never raises for the estimation's sake: a failure (a
skeleton without a floating base, a bad holding window, a bug) removes the
half-written ``grf/`` and is returned as ``{"status": "failed", "error": ...}``,
so the solve's results and its exit code stay what they are.  Only an
interrupt (``KeyboardInterrupt``) passes through.
"""

from __future__ import annotations

import shutil
import time as clock
from pathlib import Path

GRF_DIR = "grf"


def run_analyses(directory: Path, task, stitched: bool, phases: list[str], status: str) -> dict:
    """``summary.json`` ``analysis``: what each requested analysis did ({"grf": {"status": ...}}).

    ``stitched``: the directory holds a stitched ``trajectory.csv``; ``phases``: the phases written;
    ``status``: the solve's overall status (an interrupted solve is not analysed: ``skipped``).  A motion that
    did not converge is analysed (its files say how force plates would see it; the summary's status says
    what it is).
    """
    spec = task.analysis
    out: dict = {}
    if spec is None or spec.grf is None:
        return out
    if status == "interrupted":
        return {"grf": {"status": "skipped", "error": "the solve was interrupted"}}
    directory = Path(directory)
    try:
        trajectory = _trajectory(directory, stitched, phases)
        out["grf"] = grf_after_solve(directory / GRF_DIR, trajectory, task, spec.grf)
    except Exception as exc:  # noqa: BLE001 - the solve's results are kept whatever the estimation does
        shutil.rmtree(directory / GRF_DIR, ignore_errors=True)
        out["grf"] = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    return out


def _trajectory(directory: Path, stitched: bool, phases: list[str]) -> Path:
    """The motion to analyse: the stitched trajectory, or the one phase's."""
    from motionspec.motion.source import MotionError

    if stitched:
        return directory / "trajectory.csv"
    if len(phases) == 1:
        return directory / "phases" / phases[0] / "trajectory.csv"
    raise MotionError(f"{len(phases)} phases were written without a stitched trajectory (a --phase subset or an "
                      "interrupted solve); run 'motionspec grf' on one phase's trajectory.csv with --spec instead")


def grf_after_solve(out: Path, trajectory: Path, task, options) -> dict:
    """Estimate the ground reactions of ``trajectory`` (a motion of ``task``) with the spec's ``options``
    (``GrfAnalysisSpec``) into ``out``; the entry of ``summary.json`` ``analysis.grf``."""
    from motionspec.motion.filtering import FilterOptions
    from motionspec.motion.grf import GrfOptions, estimate_grf
    from motionspec.motion.report import write_grf
    from motionspec.motion.source import read_motion
    from motionspec.skeleton.build import build_load, build_skeleton

    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None and not options.no_load else None
    filtering = None
    if options.cutoff is not None:
        filtering = FilterOptions(cutoff_hz=options.cutoff if options.cutoff > 0 else None, order=options.order)
    moved = read_motion(trajectory, skeleton, filtering)
    held = tuple((float(a), float(b)) for a, b in options.hold) if options.hold is not None else None
    grf_options = GrfOptions(height=options.height, speed=options.speed, cap=options.cap, friction=options.friction,
                             friction_model="cone" if options.cone else "pyramid", held=held)
    started = clock.perf_counter()
    estimate = estimate_grf(skeleton, moved, load, grf_options)
    elapsed = clock.perf_counter() - started
    paths = write_grf(out, estimate, moved, skeleton, elapsed, plot=not options.no_plot)
    flagged = int((~estimate.feasible).sum())
    entry = {"status": "ok", "motion": trajectory.relative_to(out.parent).as_posix(),
             "files": [p.relative_to(out.parent).as_posix() for p in paths], "frames": int(moved.n_samples),
             "infeasible_frames": flagged, "load": load is not None,
             "frames_per_second": float(moved.n_samples / elapsed) if elapsed > 0 else None}
    lumbar = skeleton.roles.lumbar_joint
    if lumbar is not None:
        tau = estimate.tau[estimate.dof_names.index(lumbar)]
        entry["lumbar_peak_moment_nm"] = float(tau[abs(tau).argmax()])
    return entry
