"""Clamped cubic B-splines with uniform interior knots: the control points are the design variables."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from motionspec.registry.plugin import PluginParams
from motionspec.registry.routes import TranscriptionPlugin
from motionspec.transcription.base import Transcription


class ClampedBSpline(Transcription):
    """q(s) = sum_j N_j(s) P_j on s in [0, 1], knots clamped at both ends.

    Clamping makes q(0) = P_0 and q(1) = P_{n-1}; with four control points the
    curve is a cubic Bezier.  The convex-hull property bounds the curve by its
    control points (used for conservative joint limits).
    """

    convex_hull = True  # nonnegative basis functions that sum to 1 (partition of unity)

    def __init__(self, n_params: int, degree: int = 3):
        if n_params < degree + 1:
            raise ValueError(f"a degree-{degree} B-spline needs at least {degree + 1} control points")
        self.n_params = n_params
        self.degree = degree
        interior = np.linspace(0.0, 1.0, n_params - degree + 1)
        self.knots = np.r_[[0.0] * degree, interior, [1.0] * degree]
        self._splines: dict = {}  # derivative order -> the basis as one vector-valued scipy BSpline, built once

    def basis(self, s: np.ndarray, derivative: int = 0) -> np.ndarray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        values = self._spline(derivative)(s)
        out = np.nan_to_num(np.asarray(values, dtype=float))
        out[np.abs(out) < 1e-14] = 0.0
        return out

    def _spline(self, derivative: int):
        """The basis functions' ``derivative``-th derivatives as one spline with identity coefficients: built on
        first use (a build is 2-3 times the cost of evaluating it at a point, and the contexts evaluate the
        basis at one time at a time: 7000 times in a cold delivery)."""
        spline = self._splines.get(derivative)
        if spline is None:
            from scipy.interpolate import BSpline

            spline = BSpline(self.knots, np.eye(self.n_params), self.degree, extrapolate=False)
            self._splines[derivative] = spline = spline.derivative(derivative) if derivative else spline
        return spline

    def parameters_through(self, s: np.ndarray, values: np.ndarray) -> np.ndarray:
        B = self.basis(s)
        params, *_ = np.linalg.lstsq(B, np.asarray(values, dtype=float), rcond=None)
        return params

    def greville(self) -> np.ndarray:
        """Greville abscissae: where each control point 'sits' in s (averages of knots)."""
        d = self.degree
        return np.array([self.knots[j + 1:j + d + 1].mean() for j in range(self.n_params)])

    @property
    def describe(self) -> str:
        return f"clamped B-spline, degree {self.degree}, {self.n_params} control points"


class BSplineParams(PluginParams):
    """Parameters of transcription 'bspline'."""

    control_points: int = Field(ge=4, le=200, description="Control points per DOF (>= 4 for a cubic).")
    degree: Literal[3] = 3


class BSplineTranscription(TranscriptionPlugin):
    """Clamped cubic B-spline per DOF; its control points are the design variables."""

    Params = BSplineParams

    def build(self) -> ClampedBSpline:
        return ClampedBSpline(self.params.control_points, self.params.degree)
