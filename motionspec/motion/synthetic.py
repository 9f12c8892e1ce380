"""A motion as a motion-capture lab would record it: marker trajectories and force plates, written to C3D.

For round trips (``tests/test_c3d.py``) and for showing how force plates
would see a predicted motion: the skeleton's marker set moved by the motion
(``motion.ik.MarkerModel``), and one force plate under each foot carrying that
foot's ground reaction (an estimate's ``body_wrenches``).  A sagittal model
has no lateral coordinate; the markers of the right side are written at
y = -``STANCE_HALF_WIDTH``, those of the left at +``STANCE_HALF_WIDTH``, the
others at y = 0, and each foot's plate is centred under the foot's markers
(``PLATE_LENGTH`` x ``PLATE_WIDTH``), so the plates can be told apart.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

STANCE_HALF_WIDTH = 0.1  # m: lateral position of a sagittal model's sided markers
PLATE_LENGTH = 0.6  # m, along x
PLATE_WIDTH = 0.2  # m, along y


# A made-up upper-body motion of spatial-40dof (DOF: amplitude, rad) with the feet flat on the floor:
# ``swaying_motion``, for tests and benchmarks of the 3D estimate.
SWAY_3D = {"lumbar_flexion": 0.35, "lumbar_bending": 0.1, "lumbar_rotation": 0.12, "thoracic_flexion": 0.15,
           "thoracic_rotation": 0.2, "shoulder_flexion_r": 0.8, "shoulder_abduction_l": 0.6, "elbow_flexion_r": 0.9,
           "elbow_flexion_l": 0.5, "pronation_r": 0.4, "wrist_flexion_l": 0.3}


def swaying_motion(skeleton, amplitudes: dict[str, float], duration: float = 2.0, rate: float = 100.0,
                   cycles: float = 1.0):
    """A ``motion.source.Motion`` with exact derivatives: from the standing pose (feet flat on the floor), each DOF
    of ``amplitudes`` moves as a (1 - cos) / 2 over ``cycles`` periods in ``duration`` (s), starting at rest; the
    others stay standing.  Sampled at ``rate`` (Hz)."""
    from motionspec.motion.source import Motion
    from motionspec.skeleton.landmarks import standing_pose

    t = np.arange(int(round(duration * rate)) + 1) / rate
    w = 2.0 * np.pi * cycles / duration
    q = np.repeat(standing_pose(skeleton)[:, None], len(t), axis=1)
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    for dof, a in amplitudes.items():
        i = skeleton.dof_index[dof]
        q[i] += 0.5 * a * (1.0 - np.cos(w * t))
        qd[i] = 0.5 * a * w * np.sin(w * t)
        qdd[i] = 0.5 * a * w * w * np.cos(w * t)
    return Motion(t, q, qd, qdd, tuple(skeleton.dof_names), "synthetic", "exact")


def marker_trajectories(skeleton, q: np.ndarray) -> tuple[list[str], np.ndarray]:
    """The marker set's names and positions (n, m, 3) m at the coordinates ``q`` (n_dof, n)."""
    from motionspec.motion.ik import MarkerModel, marker_names

    names = marker_names(skeleton)
    model = MarkerModel(skeleton, names)
    q = np.asarray(q, dtype=float)
    out = np.zeros((q.shape[1], len(names), 3))
    for k in range(q.shape[1]):
        out[k][:, model.axes] = model.positions(q[:, k])
    if model.axes == [0, 2]:
        out[:, :, 1] = [_side(skeleton, n) * STANCE_HALF_WIDTH for n in names]
    return names, out


def _side(skeleton, name: str) -> float:
    for left, right in skeleton.roles.mirror_names:
        if name == left:
            return 1.0
        if name == right:
            return -1.0
    return 0.0


def write_recording(path: str | Path, skeleton, motion, estimate=None, analog_ratio: int = 10,
                    vertical: str = "z") -> Path:
    """Write ``motion`` (a ``motion.source.Motion`` on a uniform time grid) to the C3D file ``path``: markers,
    and with ``estimate`` (a ``motion.grf.GrfEstimate`` of the motion) one plate per foot carrying its wrench;
    ``vertical="y"``: as a lab with y up records it (``motion.c3d.world_from_lab``)."""
    from motionspec.motion.c3d import PlateRecord, plate_corners, write_c3d
    from motionspec.motion.filtering import sample_rate

    names, markers = marker_trajectories(skeleton, motion.q)
    plates = []
    if estimate is not None:
        for foot in skeleton.roles.feet:
            index = [i for i, n in enumerate(names) if skeleton.points[n].body in foot.bodies]
            groups = [i for i, b in enumerate(estimate.feet.groups) if b in foot.bodies]
            if not index or not groups:
                continue
            centre = np.nanmean(markers[:, index, :2], axis=(0, 1))
            wrench = estimate.body_wrenches[:, groups].sum(axis=1)
            plates.append(PlateRecord(plate_corners(centre, PLATE_LENGTH, PLATE_WIDTH), wrench[:, :3], wrench[:, 3:]))
    return write_c3d(path, sample_rate(motion.time), names, markers, plates, analog_ratio, vertical)
