"""Constant rigid transforms; defined in :mod:`motionspec.dynamics.spatial` (dynamics sits below skeleton)."""

from motionspec.dynamics.spatial import Placement, quaternion_wxyz, rpy_matrix

__all__ = ["Placement", "quaternion_wxyz", "rpy_matrix"]
