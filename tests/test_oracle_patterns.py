"""The oracle's Hessian map against a plain enumeration of every member's entries (``Oracle._hess_pattern``).

The map is built once per distinct pattern of a class's linear maps and decides where every local Hessian
nonzero goes: a wrong entry would give a wrong Hessian silently.  The reference below loops over every member,
local nonzero and pair of columns as the definition in ``_hess_pattern``'s docstring says.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from motionspec.nlp import oracle as oracle_module
from motionspec.nlp.oracle import Oracle


def _random_class(rng, n_x: int, members: int, n_z: int, width: int, *, shared: bool, increasing: bool):
    """A class's maps: each member reads ``width`` design columns, each local input 1-3 of them."""
    pattern = rng.random((n_z, width)) < 0.3
    pattern[np.arange(n_z), rng.integers(0, width, n_z)] = True
    A = np.zeros((members, n_z, width))
    cols = np.zeros((members, width), dtype=int)
    for m in range(members):
        own = pattern if shared else pattern & (rng.random(pattern.shape) < 0.8)
        A[m][own] = rng.normal(size=int(own.sum()))
        chosen = np.sort(rng.choice(n_x, width, replace=False))
        cols[m] = chosen if increasing else rng.permutation(chosen)
    # the class's local Hessian pattern: both triangles of a random symmetric pattern, column-major
    dense = rng.random((n_z, n_z)) < 0.2
    dense[0, 0] = True
    dense = dense | dense.T
    hj, hi = np.nonzero(dense.T)
    return types.SimpleNamespace(n_members=members, n_z=n_z, A=A, cols=cols, hess_nz=(hi, hj))


def _reference(classes, n_x):
    """(keys, dest, src, coef) by enumerating every entry as ``_hess_pattern`` defines them."""
    flat, src, coef = [], [], []
    for cls in classes:
        hi, hj = cls.hess_nz
        for m in range(cls.n_members):
            for k in range(len(hi)):
                for r in np.nonzero(cls.A[m, hi[k]])[0]:
                    for c in np.nonzero(cls.A[m, hj[k]])[0]:
                        gr, gc = cls.cols[m, r], cls.cols[m, c]
                        if gr >= gc:
                            flat.append(gr * n_x + gc)
                            src.append((cls.offset, m * len(hi) + k))
                            coef.append(cls.A[m, hi[k], r] * cls.A[m, hj[k], c])
    keys = np.unique(flat)
    return keys, np.searchsorted(keys, flat), np.array([o + s for o, s in src]), np.array(coef)


@pytest.mark.parametrize("dense_keys", [True, False])
def test_hessian_map_equals_the_plain_enumeration(dense_keys, monkeypatch):
    rng = np.random.default_rng(7)
    n_x = 60
    classes = [
        _random_class(rng, n_x, 5, 6, 9, shared=True, increasing=True),  # one pattern, tiled
        _random_class(rng, n_x, 4, 5, 8, shared=False, increasing=True),  # a pattern per member
        _random_class(rng, n_x, 3, 4, 7, shared=True, increasing=False),  # columns not sorted: per-entry triangle
        _random_class(rng, n_x, 1, 3, 4, shared=True, increasing=True),
    ]
    offset = 0
    for cls in classes:
        cls.offset = offset
        offset += cls.n_members * len(cls.hess_nz[0])
    if not dense_keys:
        monkeypatch.setattr(oracle_module, "DENSE_KEYS_MAX", 0)
    fake = types.SimpleNamespace(n_x=n_x, classes=classes, _scatter=Oracle._scatter)
    Oracle._hess_pattern(fake)
    keys, dest, src, coef = _reference(classes, n_x)
    np.testing.assert_array_equal(fake.hess_rows * n_x + fake.hess_cols, keys)
    np.testing.assert_array_equal(fake._hess_map.dest, dest)
    np.testing.assert_array_equal(fake._hess_map.src, src)
    np.testing.assert_array_equal(fake._hess_map.coef, coef)  # the same products, in the same order
    assert fake._hess_map.size == len(keys)
    assert fake._hess_classes == [0, 1, 2, 3]


def test_sorted_keys_routes_agree(monkeypatch):
    rng = np.random.default_rng(3)
    flats = [rng.integers(0, 400, 50), rng.integers(0, 400, 80), np.zeros(0, dtype=np.int64)]
    dense = oracle_module._sorted_keys(flats, 400)
    monkeypatch.setattr(oracle_module, "DENSE_KEYS_MAX", 0)
    sorted_ = oracle_module._sorted_keys(flats, 400)
    np.testing.assert_array_equal(dense[0], np.unique(np.concatenate(flats)))
    np.testing.assert_array_equal(dense[0], sorted_[0])
    for a, b, flat in zip(dense[1], sorted_[1], flats):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(dense[0][a], flat)
