"""Constant rigid transforms (numbers only) used to place joints, points and bodies.

Placements are stored as a rotation matrix and a translation, both tuples of
floats.  Entries within 1e-15 of 0 or +-1 are snapped to the exact value, so
the symbolic kinematics can treat them as structural (see ``dynamics.algebra``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motionspec.dynamics.algebra import IDENTITY3, Mat3, Vec3

_SNAP = 1e-15


def _snap(x: float) -> float:
    for exact in (0.0, 1.0, -1.0):
        if abs(x - exact) < _SNAP:
            return exact
    return float(x)


@dataclass(frozen=True)
class Placement:
    """A constant rigid transform: ``p_parent = rotation @ p_child + translation``."""

    rotation: Mat3 = IDENTITY3
    translation: Vec3 = (0.0, 0.0, 0.0)

    @classmethod
    def from_arrays(cls, rotation: np.ndarray, translation: np.ndarray) -> "Placement":
        r = tuple(tuple(_snap(v) for v in row) for row in np.asarray(rotation, dtype=float))
        t = tuple(_snap(v) for v in np.asarray(translation, dtype=float))
        return cls(r, t)  # type: ignore[arg-type]

    @classmethod
    def from_xyz_rpy(cls, xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> "Placement":
        """URDF convention: fixed-axis roll (x), pitch (y), yaw (z): R = Rz(yaw) Ry(pitch) Rx(roll)."""
        return cls.from_arrays(rpy_matrix(*rpy), np.asarray(xyz, dtype=float))

    @classmethod
    def from_modified_dh(cls, a: float, alpha: float, d: float, theta: float) -> "Placement":
        """Modified (Craig / Khalil-Kleinfinger) DH: T = Rx(alpha) Tx(a) Rz(theta) Tz(d).

        The joint then moves about (revolute) or along (prismatic) the local z axis,
        so ``theta`` and ``d`` here are the constant offsets of the joint variable.
        """
        rx = _rot_x(alpha)
        rz = _rot_z(theta)
        rotation = rx @ rz
        translation = np.array([a, 0.0, 0.0]) + rx @ np.array([0.0, 0.0, d])
        return cls.from_arrays(rotation, translation)

    def matrix(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, :3] = np.asarray(self.rotation, dtype=float)
        out[:3, 3] = np.asarray(self.translation, dtype=float)
        return out

    def compose(self, other: "Placement") -> "Placement":
        m = self.matrix() @ other.matrix()
        return Placement.from_arrays(m[:3, :3], m[:3, 3])

    def inverse(self) -> "Placement":
        r = np.asarray(self.rotation, dtype=float)
        return Placement.from_arrays(r.T, -r.T @ np.asarray(self.translation, dtype=float))

    def apply(self, point: Vec3) -> np.ndarray:
        return np.asarray(self.rotation, dtype=float) @ np.asarray(point, dtype=float) + np.asarray(
            self.translation, dtype=float
        )


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return _rot_z(yaw) @ _rot_y(pitch) @ _rot_x(roll)


def quaternion_wxyz(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, as MJCF expects."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(rotation, dtype=float)).as_quat()
    return np.array([w, x, y, z])
