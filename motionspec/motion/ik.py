"""Joint angles from marker trajectories: inverse kinematics frame by frame on the skeleton's marker set.

The marker set is the points ``SkeletonRoles.marker_set`` names, or without
one the skeleton's points of kind ``marker`` (defined by the preset from the
subject's segment lengths, so it scales with the subject; ``skeleton.presets``).  At each frame the coordinates q minimize

    sum_markers || p_i(q) - m_i ||^2

over the markers seen in that frame (a missing sample, NaN, drops its rows),
in the components the model moves in (x and z for a sagittal model: the
measured lateral coordinate is not modelled), subject to the joint limits as
bounds.  Solved by ``scipy.optimize.least_squares`` (trust-region reflective,
which handles bounds) with the exact Jacobian of the model's own forward
kinematics, derived by CasADi (the same kinematics the solves use).  Each
frame starts from the previous frame's solution; the first frame from the
best of the standing pose and the preset's reference postures, each moved
along the floating base onto the markers' centroid.

A DOF that moves none of the markers used (``unobserved``: the toe joint when
the toe marker is left out) is held at 0 by one more residual row and named
in ``IkResult.held``.  A frame is **flagged** (``IkResult.ok`` False) when the solver stops without
converging, when fewer marker coordinates than DOFs are seen, or when the RMS
marker distance exceeds ``IkOptions.tolerance``; the next frame then starts
from the last good one.  The per-marker distances |p_i(q) - m_i| (m) are
reported for every frame.
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass, field

import numpy as np

from motionspec.errors import MotionspecError

MARKER = "marker"


class IkError(MotionspecError, ValueError):
    """Inverse kinematics cannot run: no marker set, or the markers it needs are missing (exit 1)."""


@dataclass(frozen=True)
class IkOptions:
    """How the per-frame fit is solved and judged (SI)."""

    tolerance: float = 0.02  # m: a frame whose RMS marker distance is larger is flagged
    labels: tuple[tuple[str, str], ...] = ()  # (set marker, the file's label for it); label "": leave it out
    max_evaluations: int = 200  # residual evaluations per frame before the solver gives up
    xtol: float = 1e-10  # relative step at which least_squares stops (rad, m)


@dataclass
class IkResult:
    """The fit over ``n`` frames of ``m`` markers."""

    time: np.ndarray  # (n,) s
    q: np.ndarray  # (n_dof, n) rad, m
    marker_names: list[str]
    distances: np.ndarray  # (n, m) m: |p_i(q) - m_i| in the fitted components; NaN where the marker is missing
    rms: np.ndarray  # (n,) m: RMS of the frame's distances
    ok: np.ndarray  # (n,) bool
    reasons: list[str]  # (n,) why a frame is flagged ("" when ok)
    evaluations: np.ndarray  # (n,) residual evaluations
    solve_time_s: float
    measured: np.ndarray  # (n, m, 3) m: the marker positions fitted (NaN where not seen)
    labels: list[str]  # the file's label of each marker (its name unless renamed)
    held: list[str] = field(default_factory=list)  # DOFs that move no marker: held at 0

    def summary(self) -> dict:
        """For ``grf.json``: per-marker RMS and largest distance (mm), flagged frames, speed."""
        per_marker = {}
        for i, name in enumerate(self.marker_names):
            d = self.distances[:, i]
            d = d[np.isfinite(d)]
            per_marker[name] = {"rms_mm": float(np.sqrt(np.mean(d ** 2)) * 1e3) if len(d) else None,
                                "max_mm": float(d.max() * 1e3) if len(d) else None,
                                "frames_seen": int(len(d))}
        flagged = [{"time_s": float(t), "reason": r} for t, r, ok in zip(self.time, self.reasons, self.ok) if not ok]
        return {"markers": per_marker, "held_at_zero": list(self.held), "rms_mm_max": float(np.nanmax(self.rms) * 1e3),
                "rms_mm_mean": float(np.nanmean(self.rms) * 1e3), "frames": int(len(self.time)),
                "flagged_frames": int((~self.ok).sum()), "flagged": flagged[:50],
                "solve_time_s": self.solve_time_s,
                "frames_per_second": float(len(self.time) / self.solve_time_s) if self.solve_time_s > 0 else None}


def marker_names(skeleton) -> list[str]:
    """The skeleton's marker set: ``SkeletonRoles.marker_set`` if it names one, else its points of kind
    ``marker``, in declaration order."""
    return list(skeleton.roles.marker_set) or [p.name for p in skeleton.points_of_kind(MARKER)]


def fitted_axes(skeleton) -> list[int]:
    """The world axes a marker is fitted in: (x, z) for a sagittal model, all three otherwise."""
    from motionspec.dynamics.contact import spanned_components

    return [0, 2] if set(spanned_components(skeleton)) <= {0, 2, 4} else [0, 1, 2]


class MarkerModel:
    """The marker positions p(q) (``(m, 3)``) and the Jacobian of the fitted components, as CasADi functions."""

    def __init__(self, skeleton, names: list[str]):
        import casadi

        from motionspec.dynamics.algebra import ops_for
        from motionspec.dynamics.kinematics import forward_kinematics, point_position

        self.skeleton, self.names = skeleton, list(names)
        self.axes = fitted_axes(skeleton)
        n = skeleton.n_dof
        x = casadi.SX.sym("q", n)
        kin = forward_kinematics(skeleton, [x[i] for i in range(n)], [0.0] * n, [0.0] * n, ops_for(x[0]))
        rows = []
        for name in self.names:
            point = skeleton.points[name]
            p = point_position(kin, point.body, point.position)
            rows += [p[a] for a in self.axes]
        stacked = casadi.vertcat(*rows)
        self._f = casadi.Function("markers", [x], [stacked])
        self._j = casadi.Function("markers_jacobian", [x], [casadi.jacobian(stacked, x)])

    def stacked(self, q: np.ndarray) -> np.ndarray:
        """(m * len(axes),) the fitted components of every marker at ``q``, marker by marker."""
        return self._f(q).full().ravel()

    def positions(self, q: np.ndarray) -> np.ndarray:
        """(m, len(axes)) the fitted components of every marker at ``q``."""
        return self.stacked(q).reshape(len(self.names), len(self.axes))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(m * len(axes), n_dof) the derivative of ``stacked``."""
        return self._j(q).full()


def check_markers(skeleton, labels, source: str, options: IkOptions | None = None) -> tuple[list[str], list[str]]:
    """The set's markers to fit and the file's labels for them (``IkOptions.labels`` renames or leaves out);
    an ``IkError`` naming every needed marker the file lacks, a renamed marker the set does not have, or the
    coordinates the markers left would not determine."""
    options = options or IkOptions()
    names = marker_names(skeleton)
    if not names:
        raise IkError(f"skeleton {skeleton.name!r} defines no markers (points of kind 'marker'), so marker "
                      "trajectories cannot be fitted; use a preset with a marker set (sagittal-14dof, spatial-40dof)")
    mapping = dict(options.labels)
    unknown = sorted(set(mapping) - set(names))
    if unknown:
        raise IkError(f"--marker names {', '.join(unknown)}, not in the marker set of {skeleton.name} "
                      f"({', '.join(names)})")
    used = [n for n in names if mapping.get(n, n)]
    wanted = [mapping.get(n, n) for n in used]
    have = set(labels)
    missing = [n if w == n else f"{n} (as {w})" for n, w in zip(used, wanted) if w not in have]
    if missing:
        raise IkError(f"{source}: the marker set of {skeleton.name} needs markers the file does not have: "
                      f"{', '.join(missing)} (it has {', '.join(labels) or 'none'}); label them as the set does "
                      "(docs/grf.md, 'Marker set'), map them with --marker NAME=LABEL (NAME= leaves one out), or "
                      "give joint angles instead (.mot or trajectory CSV)")
    _check_determined(skeleton, used)
    return used, wanted


def unobserved(skeleton, names: list[str]) -> list[str]:
    """The DOFs that move none of the markers ``names`` (a zero Jacobian column, standing and with every joint
    bent 0.3 rad): the fit holds them at 0 (``IkResult.held``)."""
    from motionspec.skeleton.landmarks import standing_pose

    model = MarkerModel(skeleton, names)
    columns = [np.linalg.norm(model.jacobian(q), axis=0) for q in (standing_pose(skeleton),
                                                                    standing_pose(skeleton) + 0.3)]
    return [d for d, a, b in zip(skeleton.dof_names, *columns) if max(a, b) < 1e-9]


def _check_determined(skeleton, used: list[str]) -> None:
    """Refuse a marker subset whose Jacobian (standing, and with every joint bent 0.3 rad) loses rank in the
    DOFs it moves (a DOF that moves no marker is held at 0 instead)."""
    from motionspec.skeleton.landmarks import standing_pose

    model = MarkerModel(skeleton, used)
    held = set(unobserved(skeleton, used))  # once: a MarkerModel per DOF cost 10 s on spatial-40dof
    moved = [i for i, d in enumerate(skeleton.dof_names) if d not in held]
    for q in (standing_pose(skeleton), standing_pose(skeleton) + 0.3):
        J = model.jacobian(q)[:, moved]
        s = np.linalg.svd(J, compute_uv=False)
        if len(s) < len(moved) or s[-1] < 1e-6 * s[0]:
            raise IkError(f"the {len(used)} markers used do not determine the {skeleton.n_dof} coordinates of "
                          f"{skeleton.name} (their Jacobian loses rank); leave fewer markers out")


def solve_ik(skeleton, time: np.ndarray, markers: np.ndarray, names: list[str],
             options: IkOptions | None = None, labels: list[str] | None = None) -> IkResult:
    """Per-frame IK (module docstring) of ``markers`` (n, m, 3) m, world frame, NaN where not seen, of the set's
    markers ``names`` (``labels``: what the file calls them)."""
    from scipy.optimize import least_squares

    options = options or IkOptions()
    model = MarkerModel(skeleton, names)
    held = unobserved(skeleton, names)
    hold = np.array([skeleton.dof_index[d] for d in held], dtype=int)
    eye = np.eye(skeleton.n_dof)[hold]
    axes = model.axes
    measured = np.asarray(markers, dtype=float)[:, :, axes]  # (n, m, d)
    n, m, d = measured.shape
    lower = np.array([j.limits[0] if j.limits else -np.inf for j in skeleton.joints])
    upper = np.array([j.limits[1] if j.limits else np.inf for j in skeleton.joints])
    margin = 1e-9 * np.maximum(1.0, np.where(np.isfinite(upper - lower), upper - lower, 1.0))
    q_all = np.zeros((skeleton.n_dof, n))
    distances = np.full((n, m), np.nan)
    ok = np.zeros(n, dtype=bool)
    reasons = [""] * n
    evaluations = np.zeros(n, dtype=int)
    previous = None
    started = clock.perf_counter()
    for k in range(n):
        seen = np.all(np.isfinite(measured[k]), axis=1)
        rows = np.repeat(seen, d)
        target = measured[k][seen].ravel()
        if rows.sum() < skeleton.n_dof - len(hold):
            reasons[k] = f"{int(seen.sum())} of {m} markers seen: too few to fix {skeleton.n_dof} coordinates"
            q_all[:, k] = previous if previous is not None else _starts(skeleton, model, measured[k], seen)[0]
            continue
        starts = [previous] if previous is not None else _starts(skeleton, model, measured[k], seen)
        def residual(q, rows=rows, target=target):  # the seen markers' components, then the held DOFs
            return np.concatenate([model.stacked(q)[rows] - target, q[hold]])

        def jacobian(q, rows=rows):
            return np.vstack([model.jacobian(q)[rows], eye])

        best = None
        for x0 in starts:
            x0 = np.clip(x0, lower + margin, upper - margin)
            result = least_squares(residual, x0, jac=jacobian, bounds=(lower, upper), method="trf",
                                   xtol=options.xtol, ftol=1e-12, gtol=1e-12, max_nfev=options.max_evaluations,
                                   x_scale=1.0)
            if best is None or result.cost < best.cost:
                best = result
        q = best.x
        q_all[:, k] = q
        evaluations[k] = best.nfev
        diff = model.positions(q) - np.where(np.isfinite(measured[k]), measured[k], 0.0)
        distances[k, seen] = np.linalg.norm(diff[seen], axis=1)
        rms = float(np.sqrt(np.mean(distances[k, seen] ** 2)))
        if best.status <= 0:
            reasons[k] = f"the fit did not converge in {options.max_evaluations} evaluations"
        elif rms > options.tolerance:
            reasons[k] = (f"RMS marker distance {rms * 1e3:.1f} mm above the tolerance "
                          f"{options.tolerance * 1e3:.3g} mm")
        else:
            ok[k] = True
            previous = q  # a flagged frame is not started from: the next one starts from the last good one
    elapsed = clock.perf_counter() - started
    seen_any = np.isfinite(distances).any(axis=1)
    squares = np.where(np.isfinite(distances), distances ** 2, 0.0).sum(axis=1)
    rms_all = np.where(seen_any, np.sqrt(squares / np.maximum(np.isfinite(distances).sum(axis=1), 1)), np.nan)
    return IkResult(np.asarray(time, dtype=float), q_all, list(names), distances, rms_all, ok, reasons,
                    evaluations, elapsed, np.asarray(markers, dtype=float), list(labels or names), held)


def _starts(skeleton, model: MarkerModel, frame: np.ndarray, seen: np.ndarray) -> list[np.ndarray]:
    """The standing pose and the preset's reference postures, each moved along the floating base's
    translations so the model's markers have the measured centroid."""
    from motionspec.skeleton.landmarks import standing_pose
    from motionspec.skeleton.model import JointKind

    stand = standing_pose(skeleton)
    poses = [stand]
    for values in skeleton.roles.postures.values():
        q = stand.copy()
        for dof, value in values.items():
            q[skeleton.dof_index[dof]] = value
        poses.append(q)
    out = []
    for q in poses:
        if seen.any():
            shift = np.zeros(3)
            shift[model.axes] = (frame[seen] - model.positions(q)[seen]).mean(axis=0)
            for dof in skeleton.roles.floating_base:
                joint = skeleton.joint(dof)
                if joint.kind is JointKind.PRISMATIC:  # its world direction: the parent's frame need not be the
                    axis = skeleton.axis_in_world(dof, q)  # world's (a DH chain's link frames are not)
                    q[skeleton.dof_index[dof]] += float(axis @ shift)
        out.append(q)
    return out


def fill_flagged(result: IkResult) -> np.ndarray:
    """q (n_dof, n) with flagged frames linearly interpolated between the good ones (held at the ends), so the
    filter and the derivatives see no jumps; the frames stay flagged.  Unchanged when no frame is good."""
    q = result.q.copy()
    good = np.flatnonzero(result.ok)
    if len(good) == 0 or len(good) == len(result.ok):
        return q
    t = result.time
    for i in range(q.shape[0]):
        q[i] = np.interp(t, t[good], result.q[i, good])
    return q
