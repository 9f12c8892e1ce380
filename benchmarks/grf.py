"""Benchmark: frames per second of the ground-reaction estimate from motion (docs/grf.md), 2D and 3D models.

The bundled lift is solved once (about 2 s), its 121-frame motion repeated to 1210 frames (ten lifts in a row:
the estimate is per frame, so the count, not the content, sets the time), and ``estimate_grf`` timed
(best of 3), with the box held (14 foot + 5 hand points per frame) and without it; the share of the QPs
(Clarabel) is reported.  Then the inverse kinematics of a C3D recording of the same motion (``solve_ik``:
the 22 markers of the model's marker set, each frame warm-started from the previous one; best of 3), and
reading a C3D file of it (ezc3d).

3D: ``spatial-40dof`` (1.75 m, 75 kg) swaying its upper body with the feet flat (``motion.synthetic.swaying_motion``,
five sways in 10 s at 100 Hz: 1001 frames; 14 points under each foot, 3 on each palm), with a 5 kg box in
the right hand, without it and with the cone; then the inverse kinematics of its 40 markers from a C3D file.

Run:  python benchmarks/grf.py [2d|3d]   (default: both)
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "specs" / "lift_2d.yaml"
REPEAT = 10


def main(which: str = "both") -> None:
    from threadpoolctl import threadpool_limits

    if which == "3d":
        with threadpool_limits(1):
            spatial_benchmark()
        return
    from motionspec.motion.grf import GrfOptions
    from motionspec.motion.source import read_motion
    from motionspec.pipeline import solve_task
    from motionspec.results.files import prepare_output, write_results
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(SPEC)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "lift"
        prepare_output(out, False, phases=list(task.phases))
        write_results(out, task, solve_task(task), 1.0, str(SPEC))
        skeleton = build_skeleton(task.skeleton)
        load = build_load(task.load, skeleton)
        one = read_motion(out, skeleton)
    dt = float(one.time[1] - one.time[0])
    n = one.n_samples * REPEAT
    motion = replace(one, time=np.arange(n) * dt, q=np.tile(one.q, REPEAT), qd=np.tile(one.qd, REPEAT),
                     qdd=np.tile(one.qdd, REPEAT))
    print(f"{skeleton.name}: {n} frames, {len(skeleton.roles.feet)} feet")
    with threadpool_limits(1):
        timed_estimates(skeleton, motion, (("box held, pyramid", load, GrfOptions()),
                                           ("no load, pyramid", None, GrfOptions()),
                                           ("box held, cone", load, GrfOptions(friction_model="cone"))))
        ik_benchmark(skeleton, motion)
        if which != "2d":
            spatial_benchmark()


def timed_estimates(skeleton, motion, cases) -> None:
    """Best of 3 of ``estimate_grf`` for each (label, load, options); the share of the QPs."""
    from motionspec.motion.grf import estimate_grf

    n = motion.n_samples
    for label, held, options in cases:
        estimate_grf(skeleton, replace(motion, time=motion.time[:50], q=motion.q[:, :50], qd=motion.qd[:, :50],
                                       qdd=motion.qdd[:, :50]), held, options)  # imports, first calls
        best, qp = np.inf, np.inf
        for _ in range(3):
            start = time.perf_counter()
            e = estimate_grf(skeleton, motion, held, options)
            elapsed = time.perf_counter() - start
            if elapsed < best:
                best, qp = elapsed, e.solve_time_s
        print(f"  {label:20s} {n / best:7.0f} frames/s ({1e3 * best / n:.2f} ms/frame; QPs {100 * qp / best:.0f} %;"
              f" {int(e.feasible.sum())}/{n} frames carried)")


def spatial_benchmark() -> None:
    """The 3D estimate and inverse kinematics (module docstring)."""
    from motionspec import Skeleton
    from motionspec.motion.grf import GrfOptions
    from motionspec.motion.synthetic import SWAY_3D, swaying_motion
    from motionspec.skeleton.build import build_load
    from motionspec.spec.models import LoadSpec

    skeleton = Skeleton.from_preset("spatial-40dof", stature=1.75, mass=75.0)
    motion = swaying_motion(skeleton, SWAY_3D, duration=10.0, rate=100.0, cycles=5.0)
    box = build_load(LoadSpec(name="box", mass=5.0, depth=0.2, width=0.3, height=0.2, grip={"point": "grip_r"}),
                     skeleton)
    print(f"{skeleton.name}: {motion.n_samples} frames, {len(skeleton.roles.feet)} feet")
    timed_estimates(skeleton, motion, (("box held, pyramid", box, GrfOptions()), ("no load, pyramid", None, GrfOptions()),
                                       ("box held, cone", box, GrfOptions(friction_model="cone"))))
    ik_benchmark(skeleton, motion)


def ik_benchmark(skeleton, motion) -> None:
    """Frames per second of the per-frame inverse kinematics, and of reading the C3D file."""
    from motionspec.motion.c3d import read_c3d
    from motionspec.motion.ik import marker_names, solve_ik
    from motionspec.motion.synthetic import write_recording

    with tempfile.TemporaryDirectory() as tmp:
        path = write_recording(Path(tmp) / "lift.c3d", skeleton, motion)
        start = time.perf_counter()
        recording = read_c3d(path)
        read = time.perf_counter() - start
    names = marker_names(skeleton)
    markers = recording.positions(names)
    best, fit = np.inf, None
    for _ in range(3):
        fit = solve_ik(skeleton, recording.time, markers, names)
        best = min(best, fit.solve_time_s)
    n = len(recording.time)
    error = np.degrees(np.abs(fit.q - motion.q)).max()  # metres for the translations: within 1e-4 here
    print(f"  {'inverse kinematics':20s} {n / best:7.0f} frames/s ({1e3 * best / n:.2f} ms/frame; "
          f"{fit.evaluations.mean():.1f} evaluations/frame; {int(fit.ok.sum())}/{n} frames fitted, largest "
          f"error {error:.1e} deg); reading the C3D: {n / read:.0f} frames/s")


if __name__ == "__main__":
    import sys

    main(sys.argv[1] if len(sys.argv) > 1 else "both")
