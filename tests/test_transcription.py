"""Clamped cubic B-splines: interpolation at the ends, partition of unity, exact derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from motionspec.transcription.base import node_grid, trapezoid_weights
from motionspec.transcription.bspline import ClampedBSpline


@pytest.mark.parametrize("n", [4, 5, 6, 9])
def test_partition_of_unity_and_clamped_ends(n):
    b = ClampedBSpline(n)
    s = np.linspace(0, 1, 57)
    B = b.basis(s)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-14)
    assert (B >= -1e-15).all()
    np.testing.assert_allclose(B[0], np.eye(n)[0])
    np.testing.assert_allclose(B[-1], np.eye(n)[-1])


@pytest.mark.parametrize("n", [4, 6])
@pytest.mark.parametrize("order", [1, 2])
def test_derivatives_match_finite_differences(n, order):
    b = ClampedBSpline(n)
    s = np.linspace(0.05, 0.95, 13)
    h = 1e-5
    lower = b.basis(s - h, order - 1)
    upper = b.basis(s + h, order - 1)
    np.testing.assert_allclose(b.basis(s, order), (upper - lower) / (2 * h), atol=1e-6 * max(1, n**order))


def test_cubic_polynomials_are_reproduced_exactly():
    b = ClampedBSpline(6)
    s = np.linspace(0, 1, 30)
    values = 1 - 2 * s + 3 * s**2 - 0.5 * s**3
    P = b.parameters_through(s, values)
    np.testing.assert_allclose(b.basis(s) @ P, values, atol=1e-12)
    np.testing.assert_allclose(b.basis(s, 2) @ P, 6 - 3 * s, atol=1e-10)


def test_quadrature_integrates_linear_functions_exactly():
    s = node_grid(11)
    w = trapezoid_weights(11)
    assert w.sum() == pytest.approx(1.0)
    assert w @ (3 * s + 1) == pytest.approx(2.5)


def test_too_few_control_points():
    with pytest.raises(ValueError, match="at least 4"):
        ClampedBSpline(3)
