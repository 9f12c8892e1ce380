"""What a transcription provides: constant linear maps from parameters to q and its s-derivatives.

Each DOF's trajectory is q(s) = B(s) @ p with p its parameters (e.g. B-spline
control points) and s = t / T the normalized time.  Derivatives in time
follow from the s-derivatives: q-dot = q' / T, q-ddot = q'' / T^2.  Because
the maps are constant, q, q', q'' at the nodes are linear in the design
variables — the derivative oracle exploits that.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Transcription(ABC):
    """A parameterization of one DOF's trajectory over s in [0, 1]."""

    n_params: int
    convex_hull: bool = False
    """True when q(s) is a convex combination of the DOF's parameters at every s (nonnegative basis
    functions summing to 1, as for B-splines): the curve then lies between its smallest and largest
    parameter, so bounding the parameters bounds the curve everywhere (``ctx.control_points``)."""

    @abstractmethod
    def basis(self, s: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Matrix (len(s), n_params): row i maps parameters to d^derivative q / ds^derivative at s[i]."""

    @abstractmethod
    def parameters_through(self, s: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Parameters whose curve best passes through (s, values) (an initial guess)."""

    def fixed_parameters(self) -> list[int]:
        """Indices (per DOF) of parameters prescribed by the spec rather than optimized."""
        return []

    @property
    def describe(self) -> str:
        return type(self).__name__


def node_grid(n_nodes: int) -> np.ndarray:
    """Uniform evaluation nodes in normalized time, both ends included."""
    return np.linspace(0.0, 1.0, n_nodes)


def trapezoid_weights(n_nodes: int) -> np.ndarray:
    """Quadrature weights on the uniform node grid over s in [0, 1] (multiply by T for time)."""
    w = np.full(n_nodes, 1.0 / (n_nodes - 1))
    w[0] = w[-1] = 0.5 / (n_nodes - 1)
    return w


def transcription_for(spec) -> Transcription:
    """The transcription a ``TranscriptionSpec`` selects: its registered plugin (``motionspec.transcriptions``)."""
    from motionspec.registry import transcriptions

    plugin = transcriptions.get(spec.name)
    return plugin(spec.params).build()  # type: ignore[attr-defined]
