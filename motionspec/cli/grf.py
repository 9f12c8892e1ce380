"""``motionspec grf MOTION``: ground reactions, hand loads and joint moments estimated from a motion (docs/grf.md).

Kept in its own module; ``cli.app`` only registers it.  Thin: the work is in
``motion.source`` (reading), ``motion.grf`` (the estimate) and
``motion.report`` (the files).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from motionspec.cli.output import console, handle_errors
from motionspec.errors import MotionspecError


def _windows(values: list[str]) -> tuple[tuple[float, float], ...] | str:
    if [v.strip().lower() for v in values] == ["auto"]:
        return "auto"
    out = []
    for text in values:
        start, sep, end = text.partition(":")
        try:
            if not sep:
                raise ValueError
            out.append((float(start), float(end)))
        except ValueError:
            raise typer.BadParameter(f"{text!r} is not START:END in seconds (e.g. 0.4:1.6) or 'auto'",
                                     param_hint="--hold") from None
    return tuple(out)


def _marker_map(values: list[str]) -> tuple[tuple[str, str], ...]:
    out = []
    for text in values:
        name, sep, label = text.partition("=")
        if not sep or not name.strip():
            raise typer.BadParameter(f"{text!r} is not NAME=LABEL (e.g. asis=RASI; hlx_r= leaves hlx_r out)",
                                     param_hint="--marker")
        out.append((name.strip(), label.strip()))
    return tuple(out)


@handle_errors
def grf(
    motion: Annotated[Path, typer.Argument(help="A results directory of 'motionspec solve', a trajectory CSV "
                                           "('time', 'q.<dof>' in rad/m), an OpenSim .mot/.sto file, or a "
                                           "C3D file of the skeleton's markers (fitted by inverse kinematics).",
                                           show_default=False)],
    spec: Annotated[Optional[Path], typer.Option("--spec", help="The spec naming the skeleton (subject) and load "
                                                 "the motion belongs to; default: the results directory's own "
                                                 "spec.resolved.yaml.")] = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Where to write grf.csv, grf.json, "
                                                   "grf.png (default: MOTION/grf for a results directory, else "
                                                   "motionspec-results/<name>-grf).")] = None,
    cutoff: Annotated[Optional[float], typer.Option("--cutoff", help="Low-pass cut-off (Hz) before "
                                                    "differentiating; 0: differentiate unfiltered. Default: a "
                                                    "file's own qd/qdd if it has them, else 5 Hz.")] = None,
    order: Annotated[int, typer.Option("--order", help="Butterworth order (applied forwards and backwards).")] = 4,
    height: Annotated[float, typer.Option(help="A contact point carries force within this height of the floor "
                                          "(m).")] = 0.02,
    speed: Annotated[float, typer.Option(help="... and when slower than this (m/s).")] = 0.8,
    cap: Annotated[float, typer.Option(help="Largest normal force of one point (body weights).")] = 0.4,
    friction: Annotated[float, typer.Option(help="Coulomb friction coefficient.")] = 0.5,
    cone: Annotated[bool, typer.Option("--cone", help="Friction as the exact cone (second-order cone) instead "
                                       "of the pyramid.")] = False,
    hold: Annotated[Optional[list[str]], typer.Option("--hold", help="START:END (s) while the load is held "
                                                      "(repeatable), or 'auto': the transfer phases detected from "
                                                      "the hand-load distance (a C3D file with markers of the load, "
                                                      "labelled like it, e.g. box1); default: the whole "
                                                      "motion.")] = None,
    no_load: Annotated[bool, typer.Option("--no-load", help="Ignore the spec's load.")] = False,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="Do not draw grf.png.")] = False,
    ik_tolerance: Annotated[float, typer.Option("--ik-tolerance", help="C3D: flag a frame whose RMS marker "
                                                "distance after inverse kinematics exceeds this (mm).")] = 20.0,
    marker: Annotated[Optional[list[str]], typer.Option("--marker", help="C3D: NAME=LABEL fits the set's marker "
                                                        "NAME to the file's LABEL (repeatable); NAME= leaves it "
                                                        "out.")] = None,
    vertical: Annotated[str, typer.Option("--vertical", help="C3D: the lab axis pointing up, z (the model's frame: "
                                          "x forward, y left, z up) or y (x forward, y up, z to the subject's "
                                          "right; markers and plates turned a quarter turn about x into the "
                                          "model's frame).")] = "z",
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only print the outcome.")] = False,
) -> None:
    """Ground reactions per foot (forces, moments, centres of pressure), hand loads, residuals and joint moments
    estimated from a motion (paper 004); frames contact cannot carry are flagged, never zeroed."""
    import time

    from motionspec.motion.filtering import FilterOptions
    from motionspec.motion.forceplates import compare
    from motionspec.motion.grf import GrfOptions, estimate_grf
    from motionspec.motion.ik import IkOptions
    from motionspec.motion.report import write_grf
    from motionspec.motion.source import read_motion, spec_of
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    windows = _windows(hold) if hold else None
    if not motion.exists():
        raise MotionspecError(f"{motion}: no such file or directory; MOTION is a results directory, a trajectory "
                              "CSV, an OpenSim .mot file or a C3D file")
    found = spec_of(motion)
    spec_path = spec or found
    if spec_path is None:
        raise MotionspecError(f"{motion} is not part of a results directory, so the skeleton it moves is unknown; "
                              "pass --spec SPEC (the spec whose skeleton, subject and load it belongs to)")
    task = load_spec(spec_path)
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None and not no_load else None
    filtering = None
    if cutoff is not None:
        filtering = FilterOptions(cutoff_hz=cutoff if cutoff > 0 else None, order=order)
    if not ik_tolerance > 0:
        raise typer.BadParameter(f"must be positive, got {ik_tolerance:g}", param_hint="--ik-tolerance")
    if vertical not in ("z", "y"):
        raise typer.BadParameter(f"must be z or y, got {vertical!r}", param_hint="--vertical")
    moved = read_motion(motion, skeleton, filtering,
                        IkOptions(tolerance=ik_tolerance * 1e-3, labels=_marker_map(marker or [])), vertical)
    extra = {}
    if windows == "auto":
        windows, extra = _detected_windows(skeleton, moved, task.load if load is not None else None)
    started = time.perf_counter()
    options = GrfOptions(height=height, speed=speed, cap=cap, friction=friction,
                         friction_model="cone" if cone else "pyramid", held=windows)
    estimate = estimate_grf(skeleton, moved, load, options)
    elapsed = time.perf_counter() - started
    if output is None:
        output = _default_output(motion, found)
    comparison = compare(skeleton, moved, estimate)
    paths = write_grf(output, estimate, moved, skeleton, elapsed, plot=not no_plot, comparison=comparison,
                      extra=extra)
    out = console()
    flagged = int((~estimate.feasible).sum())
    if not quiet:
        out.print(f"{moved.n_samples} frames of {moved.source} ({moved.derivatives}); skeleton {skeleton.name}"
                  f"{', load ' + task.load.name if load is not None else ''}", markup=False)
        if moved.ik is not None:
            fit = moved.ik.summary()
            out.print(f"inverse kinematics: RMS marker distance {fit['rms_mm_mean']:.2f} mm on average, "
                      f"{fit['rms_mm_max']:.2f} mm at most; {fit['frames_per_second']:.0f} frames/s", markup=False)
        out.print(f"{len(estimate.feet.names)} foot points, {len(estimate.hands.names)} hand points; "
                  f"{moved.n_samples / elapsed:.0f} frames/s", markup=False)
        if comparison is not None and "lumbar" in comparison[0] and comparison[0]["lumbar"]["rmse"] is not None:
            lumbar = comparison[0]["lumbar"]
            out.print(f"force plates: lumbar moment from predicted vs measured forces RMSE {lumbar['rmse']:.1f} N m"
                      + (f", rRMSE {lumbar['rrmse_percent']:.1f} %" if lumbar["rrmse_percent"] is not None else "")
                      + " (per component: grf.json 'force_plates')", markup=False)
    if moved.ik is not None and moved.ik.held:
        console(True).print(f"warning: {', '.join(moved.ik.held)} move(s) none of the markers used: held at 0",
                            style="yellow", markup=False)
    if moved.ik is not None and not moved.ik.ok.all():
        bad = int((~moved.ik.ok).sum())
        first = next(r for r in moved.ik.reasons if r)
        console(True).print(f"warning: inverse kinematics failed at {bad} of {moved.n_samples} frames (first: "
                            f"{first}); they are flagged 'ok' = 0 in ik.csv and bridged by interpolation",
                            style="yellow", markup=False)
    recording = moved.recording
    if recording is not None and recording.plate_error:
        console(True).print(f"warning: {recording.plate_error}; no force-plate comparison", style="yellow",
                            markup=False)
    if flagged:
        console(True).print(f"warning: contact cannot carry the motion at {flagged} of {moved.n_samples} frames "
                            "(flight, too few points in contact, or the centre of pressure or friction beyond the "
                            "active points); they hold the least-residual forces and are flagged 'feasible' = 0 in "
                            "grf.csv, with their residuals", style="yellow", markup=False)
    out.print(f"wrote {', '.join(str(p) for p in paths)}", markup=False)


def _detected_windows(skeleton, moved, load_spec) -> tuple[tuple[tuple[float, float], ...], dict]:
    """The transfer windows detected from the hand-load distance (``motion.phases``), and their summary."""
    from motionspec.motion.phases import TRANSFER, phases_of_recording

    if load_spec is None:
        raise MotionspecError("--hold auto needs a load (the spec has none, or --no-load was given)")
    phases = phases_of_recording(skeleton, moved, load_spec.name)
    if phases is None:
        raise MotionspecError(f"--hold auto needs the load's markers in a C3D file: labels starting with "
                              f"{load_spec.name!r} (e.g. {load_spec.name}1); {moved.source} has none; give the "
                              "windows as --hold START:END instead")
    return phases.windows(TRANSFER), {"load_phases": phases.summary()}


def _default_output(motion: Path, spec_found: Path | None) -> Path:
    """``MOTION/grf`` for a results directory; ``MOTION/grf-2``, ``-3`` ... when its ``grf/`` was written by the
    solve's analysis step (listed in the manifest: rewriting it would make the directory fail its check)."""
    from motionspec.results.files import default_output
    from motionspec.results.manifest import MANIFEST_KEY, load_summary

    if spec_found is None:
        return default_output(f"{motion.stem}-grf")
    root = spec_found.parent
    try:
        listed = load_summary(root).get(MANIFEST_KEY) or {}
    except MotionspecError:
        listed = {}
    if not any(str(name).startswith("grf/") for name in listed):
        return root / "grf"
    n = 2
    while (root / f"grf-{n}").exists():
        n += 1
    return root / f"grf-{n}"
