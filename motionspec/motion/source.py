"""A motion to analyse, read from what a user has: a motionspec result, a trajectory CSV, an OpenSim ``.mot``.

``read_motion(path, skeleton)`` returns a :class:`Motion`: time and the
generalized coordinates q, q-dot, q-ddot of every DOF of ``skeleton``, in its
``dof_names`` order and SI units (rad, m).  What a path may be:

* a **results directory** written by ``motionspec solve`` (checked against its
  manifest): its stitched ``trajectory.csv``, or the one phase's
  ``phases/<phase>/trajectory.csv``;
* a **trajectory CSV** in the tool's own format: ``time`` and ``q.<dof>``
  (radians, metres) for every DOF, optionally ``qd.<dof>`` and ``qdd.<dof>``;
* an **OpenSim motion** ``.mot``/``.sto`` (``motion.mot``): ``time`` and one
  column per DOF, named like the DOFs, degrees when the header says
  ``inDegrees=yes`` (translations always in metres); or named and signed as
  ``motionspec export --format mot`` writes them (OpenSim's names,
  ``results.export.names``);
* a **C3D file** (``motion.c3d``, read with ezc3d): the trajectories of the
  skeleton's marker set, turned into coordinates by per-frame inverse
  kinematics (``motion.ik``); the fit (``Motion.ik``) and the file's force
  plates (``Motion.recording``) come along.

Columns that name no DOF of the skeleton, and DOFs without a column, are
errors naming them (a ``.mot`` of another model must not be read as zeros).
Derivatives: a file with ``qd.``/``qdd.`` columns for every DOF (a
prediction: exact spline derivatives) is used as it is; otherwise, or when a
filter is asked for, q is low-pass filtered and differentiated
(``motion.filtering``).  The skeleton and the load come from a spec:
:func:`spec_of` finds the one a results directory was solved with.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionspec.errors import MotionspecError
from motionspec.motion.filtering import FilterOptions, derivatives, lowpass, sample_rate

RESOLVED_SPEC = "spec.resolved.yaml"
MOT_SUFFIXES = (".mot", ".sto")
C3D_SUFFIX = ".c3d"


class MotionError(MotionspecError, ValueError):
    """A motion cannot be read for the skeleton: missing file, unknown or missing coordinates (exit 1)."""


@dataclass(frozen=True)
class Motion:
    """Sampled generalized coordinates (SI) of one skeleton; arrays of shape (n_dof, n_samples)."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    dof_names: tuple[str, ...]
    source: str
    derivatives: str  # how qd and qdd were obtained
    ik: object | None = None  # motion.ik.IkResult when the motion was fitted to markers
    recording: object | None = None  # motion.c3d.C3dData when read from a C3D file (markers, force plates)

    @property
    def n_samples(self) -> int:
        return len(self.time)


def spec_of(path: str | Path) -> Path | None:
    """The ``spec.resolved.yaml`` of the results directory ``path`` is (or holds ``path``), if there is one."""
    path = Path(path)
    for root in ((path,) if path.is_dir() else (path.parent, path.parent.parent.parent)):
        if (root / RESOLVED_SPEC).is_file():
            return root / RESOLVED_SPEC
    return None


def read_motion(path: str | Path, skeleton, filtering: FilterOptions | None = None, ik_options=None,
                vertical: str = "z") -> Motion:
    """The motion at ``path`` for ``skeleton`` (see the module docstring).

    ``filtering`` None: a file's own derivatives where it has them, else the
    paper's filter (4th order, 5 Hz) and central differences; a
    ``FilterOptions``: q filtered with it and differentiated in every case
    (``cutoff_hz=None``: differentiated unfiltered).  ``ik_options``: a
    ``motion.ik.IkOptions`` for a C3D file.  ``vertical``: the axis of a C3D
    file's lab that points up (``motion.c3d.world_from_lab``: "z", or "y" for
    x forward, y up, z to the right); the other inputs are model coordinates,
    so anything but "z" is refused for them.
    """
    path = Path(path)
    if not path.exists():
        raise MotionError(f"{path}: no such file or directory; MOTION is a results directory, a trajectory CSV, "
                          "an OpenSim .mot file or a C3D file")
    if path.is_dir():
        path = _results_trajectory(path)
    if path.suffix.lower() == C3D_SUFFIX:
        return _from_c3d(path, skeleton, filtering, ik_options, vertical)
    if vertical != "z":
        raise MotionError(f"{path}: a lab's vertical axis ({vertical!r}) applies to C3D marker and force-plate data "
                          "only; a trajectory table or .mot holds the model's coordinates (an OpenSim .mot with "
                          "OpenSim's names is turned from its y-up ground already: pelvis_ty is read as pelvis_tz)")
    if path.suffix.lower() in MOT_SUFFIXES:
        time, q, qd, qdd = _from_mot(path, skeleton)
    else:
        time, q, qd, qdd = _from_csv(path, skeleton)
    time, keep = _strictly_increasing(time)
    q = q[:, keep]
    if qd is not None and filtering is None:
        return Motion(time, q, qd[:, keep], qdd[:, keep], tuple(skeleton.dof_names), str(path),
                      "as written in the file")
    options = filtering or FilterOptions()
    rate = sample_rate(time)
    smooth = lowpass(q, rate, options)
    qd_f, qdd_f = derivatives(smooth, time)
    how = f"{options.describe()}, then second-order central differences at {rate:.6g} Hz"
    return Motion(time, smooth, qd_f, qdd_f, tuple(skeleton.dof_names), str(path), how)


def _from_c3d(path: Path, skeleton, filtering: FilterOptions | None, ik_options, vertical: str = "z") -> Motion:
    """Markers of the C3D file fitted frame by frame; flagged frames bridged (``ik.fill_flagged``), then
    filtered and differentiated like any measured coordinates."""
    from motionspec.motion.c3d import read_c3d
    from motionspec.motion.ik import check_markers, fill_flagged, solve_ik

    recording = read_c3d(path, vertical)
    names, labels = check_markers(skeleton, recording.labels, str(path), ik_options)
    fit = solve_ik(skeleton, recording.time, recording.positions(labels), names, ik_options, labels)
    if not fit.ok.any():
        raise MotionError(f"{path}: inverse kinematics failed at every frame ({fit.reasons[0]}); are the markers in "
                          "the model's frame (x forward, z up, floor at z = 0; a lab with y up: --vertical y) and of "
                          "this subject (--spec)?")
    q = fill_flagged(fit)
    options = filtering or FilterOptions()
    rate = sample_rate(recording.time)
    smooth = lowpass(q, rate, options)
    qd, qdd = derivatives(smooth, recording.time)
    how = (f"inverse kinematics of {len(names)} markers, {options.describe()}, then second-order central "
           f"differences at {rate:.6g} Hz")
    return Motion(recording.time, smooth, qd, qdd, tuple(skeleton.dof_names), str(path), how, fit, recording)


def _results_trajectory(out: Path) -> Path:
    """The trajectory of a results directory: the stitched one, or the one phase's."""
    from motionspec.results.manifest import verify_results

    verify_results(out)
    if (out / "trajectory.csv").is_file():
        return out / "trajectory.csv"
    phases = sorted(p for p in (out / "phases").iterdir() if p.is_dir()) if (out / "phases").is_dir() else []
    if len(phases) == 1:
        return phases[0] / "trajectory.csv"
    if not phases:
        raise MotionError(f"{out} holds no trajectory (no trajectory.csv, no phases/)")
    raise MotionError(f"{out} has {len(phases)} phases and no stitched trajectory.csv; pass one phase's "
                      f"trajectory ({out / 'phases' / phases[0].name / 'trajectory.csv'}) instead")


def _from_csv(path: Path, skeleton):
    from motionspec.results.trajectory import read_csv

    table = read_csv(path)
    if "time" not in table:
        raise MotionError(f"{path}: no 'time' column; a motion table has 'time' (s) and 'q.<dof>' columns")
    dofs = skeleton.dof_names
    named = {c[2:] for c in table if c.startswith("q.")}
    _check_coordinates(path, named, dofs, "q.")
    q = np.array([table[f"q.{d}"] for d in dofs], dtype=float)
    has_rates = all(f"qd.{d}" in table and f"qdd.{d}" in table for d in dofs)
    qd = np.array([table[f"qd.{d}"] for d in dofs], dtype=float) if has_rates else None
    qdd = np.array([table[f"qdd.{d}"] for d in dofs], dtype=float) if has_rates else None
    _check_finite(path, table["time"], q)
    return np.asarray(table["time"], dtype=float), q, qd, qdd


def _from_mot(path: Path, skeleton):
    from motionspec.motion.mot import MotFileError, read_mot
    from motionspec.skeleton.model import JointKind

    try:
        table = read_mot(path)
    except MotFileError as exc:
        raise MotionError(str(exc)) from None
    if "time" not in table.columns:
        raise MotionError(f"{path}: no 'time' column after 'endheader'")
    dofs = skeleton.dof_names
    named = set(table.columns) - {"time"}
    columns = _opensim_columns(named, skeleton)
    if columns is None:
        _check_coordinates(path, named, dofs, "")
        columns = {dof: (dof, 1.0) for dof in dofs}
    rows = []
    for joint in skeleton.joints:
        name, sign = columns[joint.name]
        values = sign * np.asarray(table.columns[name], dtype=float)
        rows.append(np.radians(values) if table.in_degrees and joint.kind is JointKind.REVOLUTE else values)
    q = np.array(rows)
    _check_finite(path, table.columns["time"], q)
    return np.asarray(table.columns["time"], dtype=float), q, None, None


def _opensim_columns(named: set[str], skeleton) -> dict[str, tuple[str, float]] | None:
    """DOF -> (column, sign) when the columns are the OpenSim names ``motionspec export --format mot`` writes
    (``results.export.names``: every DOF's model name, other sides' copies and a level hinge allowed); else None."""
    from motionspec.results.export.names import opensim_coordinates

    coordinates = opensim_coordinates(skeleton)
    if all(d in named for d in skeleton.dof_names) or not all(c.model_name in named for c in coordinates):
        return None
    known = {n for c in coordinates for n in c.names}
    if not all(n in known or n.endswith("_level") for n in named):
        return None
    return {c.dof: (c.model_name, c.sign) for c in coordinates}


def _check_coordinates(path: Path, named: set[str], dofs: list[str], prefix: str) -> None:
    import difflib

    unknown = sorted(named - set(dofs))
    if unknown:
        hints = []
        for name in unknown[:5]:
            close = difflib.get_close_matches(name, dofs, n=1)
            hints.append(f"{prefix}{name}" + (f" (did you mean {prefix}{close[0]}?)" if close else ""))
        raise MotionError(f"{path}: coordinates the skeleton does not have: {', '.join(hints)}"
                          f"{' and more' if len(unknown) > 5 else ''}; its DOFs are {', '.join(dofs)} (is the motion "
                          "for another model? pass the spec it was recorded for with --spec)")
    missing = [d for d in dofs if d not in named]
    if missing:
        raise MotionError(f"{path}: no column for the DOFs {', '.join(prefix + d for d in missing)}; every DOF of the "
                          "skeleton needs one (the floating base too: the ground reaction depends on it)")


def _check_finite(path: Path, time, q: np.ndarray) -> None:
    if not np.all(np.isfinite(time)) or not np.all(np.isfinite(q)):
        raise MotionError(f"{path}: empty or non-finite values in the time or coordinate columns")


def _strictly_increasing(time) -> tuple[np.ndarray, np.ndarray]:
    """The samples whose time is later than every earlier one's (a stitched table repeats a seam's instant)."""
    time = np.asarray(time, dtype=float)
    keep = np.ones(len(time), dtype=bool)
    latest = -np.inf
    for i, t in enumerate(time):
        keep[i] = t > latest
        latest = max(latest, t)
    if keep.sum() < 3:
        raise MotionError(f"a motion needs at least 3 samples at increasing times, got {int(keep.sum())}")
    return time[keep], keep
