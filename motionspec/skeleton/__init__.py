"""Kinematic trees, presets, anthropometric scaling and MJCF export."""

from motionspec.skeleton.model import Body, Joint, JointKind, Point, Skeleton

__all__ = ["Body", "Joint", "JointKind", "Point", "Skeleton"]
