"""Trajectory parameterizations: q(s) = B(s) P per DOF, with s = t / T in [0, 1]."""

from motionspec.transcription.base import Transcription, transcription_for

__all__ = ["Transcription", "transcription_for"]
