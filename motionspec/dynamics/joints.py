"""The words the dynamics and the kinematic tree share: the root body's name and the kinds of joint.

They live here, below ``motionspec.skeleton`` (which re-exports them from
``skeleton.model``), so the recursive kinematics and inverse dynamics can
walk a tree without importing the package that builds one.
"""

from __future__ import annotations

from enum import Enum

WORLD = "world"  # the fixed root every tree hangs from


class JointKind(str, Enum):
    """What a one-DOF joint does along its axis: rotate (q in rad) or translate (q in m)."""

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"
