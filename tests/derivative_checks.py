"""Derivative checks shared by the oracle tests: exact derivatives against central finite differences."""

from __future__ import annotations

import numpy as np
import pytest


def check_derivatives(oracle, x, rng, directions: int = 3, h: float = 1e-6):
    """Gradient, Jacobian and Lagrangian Hessian against central differences along random directions."""
    import scipy.sparse as sp

    def jac(y):
        r, c = oracle.jacobian_structure()
        return sp.coo_matrix((oracle.jacobian(y), (r, c)), shape=(oracle.n_g, oracle.n_x)).tocsr()

    lam = rng.normal(size=oracle.n_g)
    sigma = 0.7
    r, c = oracle.hessian_structure()
    assert (r >= c).all(), "IPOPT expects the lower triangle"
    lower = sp.coo_matrix((oracle.hessian(x, lam, sigma), (r, c)), shape=(oracle.n_x,) * 2).toarray()
    H = lower + lower.T - np.diag(np.diag(lower))

    def grad_lagrangian(y):
        return sigma * oracle.gradient(y) + jac(y).T @ lam

    for _ in range(directions):
        d = rng.normal(size=oracle.n_x)
        d /= np.linalg.norm(d)
        fd_f = (oracle.objective(x + h * d) - oracle.objective(x - h * d)) / (2 * h)
        assert oracle.gradient(x) @ d == pytest.approx(fd_f, rel=1e-5, abs=1e-6 * (1 + abs(fd_f)))
        fd_g = (oracle.constraints(x + h * d) - oracle.constraints(x - h * d)) / (2 * h)
        np.testing.assert_allclose(jac(x) @ d, fd_g, rtol=1e-5, atol=1e-6 * (1 + np.abs(fd_g).max(initial=0)))
        fd_h = (grad_lagrangian(x + h * d) - grad_lagrangian(x - h * d)) / (2 * h)
        np.testing.assert_allclose(H @ d, fd_h, rtol=1e-4, atol=1e-5 * (1 + np.abs(fd_h).max(initial=0)))
