"""Seventh-order Hermite interpolation through joint angles at given times (paper 002, eq. 14)."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from motionspec.registry.plugin import PluginParams
from motionspec.registry.routes import TranscriptionPlugin
from motionspec.transcription.base import Transcription


class Hermite7(Transcription):
    """q(s) is the degree-7 polynomial through q at s = 0, the interior ``points`` and 1, with q'(0) = q'(1) = 0.

    Parameters per DOF: the values at [0, *points, 1].  With ``fixed_ends`` the
    first and last are the prescribed start and end postures (not design
    variables), leaving the interior values: 4 per DOF, 20 for paper 002's
    five-link model.
    """

    def __init__(self, points=(0.2, 0.4, 0.6, 0.8), fixed_ends: bool = True):
        self.points = np.array([0.0, *points, 1.0])
        if len(self.points) != 6 or np.any(np.diff(self.points) <= 0):
            raise ValueError("hermite7 needs four increasing interior points strictly inside (0, 1)")
        self.n_params = 6
        self.fixed_ends = fixed_ends
        powers = np.arange(8)
        rows = [self.points[:, None] ** powers]
        rows.append(np.array([[p * 0.0**(p - 1) if p else 0.0 for p in powers]]))  # q'(0)
        rows.append(np.array([[float(p) for p in powers]]))  # q'(1) = sum p c_p
        V = np.vstack(rows)
        self._coefficients = np.linalg.solve(V, np.vstack([np.eye(6), np.zeros((2, 6))]))  # (8, 6)

    def basis(self, s: np.ndarray, derivative: int = 0) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        powers = np.arange(8)
        factor = np.ones(8)
        exps = powers - derivative
        for d in range(derivative):
            factor *= np.maximum(powers - d, 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            monomials = np.where(exps >= 0, s[:, None] ** np.maximum(exps, 0), 0.0) * factor
        out = monomials @ self._coefficients
        out[np.abs(out) < 1e-10 * max(1.0, np.abs(out).max(initial=0.0))] = 0.0  # round-off of the solve
        return out

    def parameters_through(self, s: np.ndarray, values: np.ndarray) -> np.ndarray:
        return np.interp(self.points, np.asarray(s, dtype=float), np.asarray(values, dtype=float))

    def fixed_parameters(self) -> list[int]:
        """Indices (per DOF) of parameters that are prescribed rather than optimized."""
        return [0, 5] if self.fixed_ends else []

    @property
    def describe(self) -> str:
        return f"7th-order Hermite through {list(self.points)} with zero end velocities"


class Hermite7Params(PluginParams):
    """Parameters of transcription 'hermite7'."""

    points: tuple[float, float, float, float] = Field((0.2, 0.4, 0.6, 0.8), description="Interior times (fractions).")
    fixed_ends: bool = Field(True, description="Start and end values are the 'posture' targets at start and end, "
                             "not design variables (paper 002: 20 design variables for five joints).")

    @field_validator("points")
    @classmethod
    def _increasing(cls, v):
        if not (0.0 < v[0] < v[1] < v[2] < v[3] < 1.0):
            raise ValueError("points must increase strictly inside (0, 1)")
        return v


class Hermite7Transcription(TranscriptionPlugin):
    """Seventh-order Hermite polynomial through the joint values at 0, the points and 1, zero end velocities."""

    Params = Hermite7Params

    def build(self) -> Hermite7:
        return Hermite7(tuple(self.params.points), self.params.fixed_ends)
