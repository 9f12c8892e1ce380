"""Rigid-body parts and their composition, for building segments out of anthropometric rows."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motionspec.skeleton.anthropometry import SegmentParameters


@dataclass(frozen=True)
class Part:
    """A rigid part: mass (kg), COM (m) and inertia about its COM (kg m^2), all in one body frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @classmethod
    def from_de_leva(
        cls,
        row: SegmentParameters,
        body_mass: float,
        length: float,
        com: Sequence[float],
        long_axis: int = 2,
        count: int = 1,
    ) -> "Part":
        """A de Leva segment of ``length`` whose COM sits at ``com``; ``count`` identical copies (two arms).

        Axis mapping: the long axis gets the longitudinal radius, y (medio-lateral)
        the transverse radius, the remaining axis the sagittal (antero-posterior) radius.
        """
        m = row.mass * body_mass * count
        radii = [row.r_sagittal, row.r_transverse, row.r_longitudinal]
        diag = np.zeros(3)
        diag[1] = m * (radii[1] * length) ** 2
        diag[long_axis] = m * (radii[2] * length) ** 2
        other = ({0, 2} - {long_axis}).pop()
        diag[other] = m * (radii[0] * length) ** 2
        return cls(m, np.asarray(com, dtype=float), np.diag(diag))


def compose(parts: Sequence[Part]) -> Part:
    """One rigid part equivalent to several (parallel-axis theorem)."""
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * p.com for p in parts) / mass
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - com
        inertia += p.inertia + p.mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return Part(mass, com, inertia)


def as_body(name: str, part: Part):
    from motionspec.skeleton.model import Body

    return Body(
        name,
        float(part.mass),
        tuple(float(x) for x in part.com),  # type: ignore[arg-type]
        tuple(tuple(float(x) for x in row) for row in part.inertia),  # type: ignore[arg-type]
    )
