"""Exact first and second derivatives of a compiled phase, exploiting its node structure.

The compiled Pyomo model is translated to CasADi SX with the node coordinates
q, q', q'' (linear Expressions of the design variables) as *leaf* symbols.
Every objective piece and constraint row then depends on the leaves of one
node (or a few) plus some design variables directly (T).  Rows and pieces are
grouped by the nodes they touch; each group is a small function F_g(z_g) of
its local inputs, with z_g = A_g x + c_g linear in the design vector x.

Groups with identical structure (every interior node of a phase) form one
*class*: their derivative functions are generated once and evaluated for all
members with ``Function.map`` — so derivative setup does not grow with the
number of nodes.  Chain-rule assembly:

    grad f = sum_g A_g^T grad F_g,   J rows of g = J_g A_g,   H = sum_g A_g^T H_g A_g.

All derivatives are exact (symbolic); the tests check them against Pyomo's
own evaluation and against finite differences.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import casadi as ca
import numpy as np


@contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Run the enclosed solve with one BLAS thread.

    The oracle's chain rule multiplies many small matrices (A^T H A per
    class).  With OpenBLAS's default threads on a loaded 2-core machine two
    threads fight over each product: 455 ms instead of 6 ms per Hessian on
    the delivery's transitions (issue 11).  Products this small gain nothing
    from threads, so the limit holds for the whole solve and is restored after.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


class Buffered:
    """A CasADi function evaluated straight into numpy buffers (no DM conversions)."""

    def __init__(self, fn: ca.Function):
        self.fn = fn
        self._buffer, self._eval = fn.buffer()
        self.out = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, o in enumerate(self.out):
            self._buffer.set_res(i, memoryview(o))

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        inputs = [np.ascontiguousarray(np.asarray(a, dtype=float).ravel(order="F")) for a in args]
        for i, a in enumerate(inputs):
            self._buffer.set_arg(i, memoryview(a))
        self._eval()
        return self.out


@dataclass
class GroupClass:
    """Groups sharing one structure: functions of z (n_z) and per-member linear maps z = A x[cols] + C."""

    n_z: int
    n_rows: int
    value: ca.Function  # one member: (z, w) -> (f = w . f_terms, g), dense outputs
    first: ca.Function | None  # one member: (z, w) -> (grad f dense, J sparse); None for a value-only oracle
    second: ca.Function | None  # one member: (z, sigma w, lam) -> H sparse
    jac_nz: tuple[np.ndarray, np.ndarray]  # (rows, z-columns) of J's nonzeros in one member
    hess_nz: tuple[np.ndarray, np.ndarray]  # (rows, columns) of H's nonzeros in one member
    A: np.ndarray  # (members, n_z, n_cols)
    C: np.ndarray  # (members, n_z)
    cols: np.ndarray  # (members, n_cols) design-vector columns of each member
    rows: np.ndarray  # (members, n_rows) global constraint rows of each member

    def __post_init__(self):
        n = self.n_members
        self._value = Buffered(self.value.map(n))
        self._first = Buffered(self.first.map(n)) if self.first is not None else None
        self._second = Buffered(self.second.map(n)) if self.second is not None else None
        self._first_at: tuple[bytes, tuple] | None = None
        self.set_weights(np.ones(self.n_terms))

    @property
    def n_members(self) -> int:
        return self.A.shape[0]

    @property
    def n_terms(self) -> int:
        """Cost terms of the phase (every class sees all of them; most contribute zero pieces)."""
        return int(self.value.size1_in(1))

    def set_weights(self, weights: np.ndarray) -> None:
        """The cost terms' factors (weight / scale), the same for every member."""
        self._weights = np.asarray(weights, dtype=float)
        self._w = np.tile(self._weights[:, None], (1, self.n_members))
        self._first_at = None

    def jac_mask(self) -> np.ndarray:
        """(members, n_rows, n_cols) structural nonzeros of the chain-ruled Jacobian."""
        S = np.zeros((self.n_rows, self.n_z))
        S[self.jac_nz] = 1.0
        return np.matmul(S[None], (self.A != 0).astype(float)) > 0

    def z(self, x: np.ndarray) -> np.ndarray:
        """(n_z, members) local inputs of every member."""
        return (np.einsum("mzc,mc->mz", self.A, x[self.cols]) + self.C).T

    def eval_value(self, z):
        f, g = self._value(z, self._w)
        return f, g.reshape(self.n_members, self.n_rows)

    def eval_first(self, z):
        """(grad, J) per member; IPOPT asks for both at the same point, so the last result is reused."""
        key = z.tobytes()
        if self._first_at is not None and self._first_at[0] == key:
            return self._first_at[1]
        grad, jnz = self._first(z, self._w)
        Jz = np.zeros((self.n_members, self.n_rows, self.n_z))
        Jz[:, self.jac_nz[0], self.jac_nz[1]] = jnz.reshape(self.n_members, -1)
        result = (grad.reshape(self.n_members, self.n_z).copy(), Jz)
        self._first_at = (key, result)
        return result

    def eval_second(self, z, sigma: float, lam: np.ndarray):
        (hnz,) = self._second(z, sigma * self._w, lam)
        Hz = np.zeros((self.n_members, self.n_z, self.n_z))
        Hz[:, self.hess_nz[0], self.hess_nz[1]] = hnz.reshape(self.n_members, -1)
        return Hz


class Oracle:
    """f, grad f, g, sparse J and sparse lower-triangular Hessian of the Lagrangian for x in R^n.

    The objective is sum_t w_t J_t over the cost terms ``term_keys``; the
    weights w (weight / scale of each term) are inputs of the generated
    functions, not constants in them, so anchors, weighted solves and weight
    sweeps of one phase share one oracle (``set_weights`` between solves).
    """

    def __init__(self, n_x: int, n_g: int, classes: list[GroupClass], term_keys: list[str] = ()):
        self.n_x, self.n_g = n_x, n_g
        self.classes = classes
        self.term_keys = list(term_keys)
        self.factors = {k: 1.0 for k in self.term_keys}  # the weights in force (every class starts at 1)
        self._jac_pattern()
        self._hess_pattern()

    def set_weights(self, factors: dict[str, float]) -> None:
        """Set every cost term's factor; a term missing from ``factors`` (or an unknown one) is an error."""
        if set(factors) != set(self.term_keys):
            raise ValueError(f"weights for {sorted(factors)} given, the oracle's cost terms are {self.term_keys}")
        weights = np.array([float(factors[k]) for k in self.term_keys])
        for cls in self.classes:
            cls.set_weights(weights)
        self.factors = {k: float(factors[k]) for k in self.term_keys}

    # ------------------------------------------------------------ patterns
    def _jac_pattern(self) -> None:
        rows, cols, self._jac_where = [], [], []
        for cls in self.classes:
            m_idx, r_idx, c_idx = np.nonzero(cls.jac_mask())
            rows.append(cls.rows[m_idx, r_idx])
            cols.append(cls.cols[m_idx, c_idx])
            self._jac_where.append((m_idx, r_idx, c_idx))
        self.jac_rows = np.concatenate(rows).astype(int) if rows else np.zeros(0, int)
        self.jac_cols = np.concatenate(cols).astype(int) if cols else np.zeros(0, int)

    def _hess_pattern(self) -> None:
        """Lower triangle of the union of each member's column block, and per class where each entry of its
        local blocks goes: (entries with global row >= column, their index among the nonzeros).

        No n x n array is formed (the assembly used to accumulate one per class: 0.2 s per Hessian of the
        1091-variable delivery); keys are sorted flat indices r * n + c.
        """
        n = self.n_x
        lower = []
        for cls in self.classes:
            r = np.broadcast_to(cls.cols[:, :, None], (*cls.cols.shape, cls.cols.shape[1])).ravel()
            c = np.broadcast_to(cls.cols[:, None, :], (*cls.cols.shape, cls.cols.shape[1])).ravel()
            keep = np.flatnonzero(r >= c)
            lower.append((keep, r[keep].astype(np.int64) * n + c[keep]))
        keys = np.unique(np.concatenate([flat for _, flat in lower])) if lower else np.zeros(0, np.int64)
        self.hess_rows, self.hess_cols = keys // n, keys % n
        self._hess_where = [(keep, np.searchsorted(keys, flat)) for keep, flat in lower]
        self._hess_dest = np.concatenate([dest for _, dest in self._hess_where]) if lower else np.zeros(0, int)

    def jacobian_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.jac_rows, self.jac_cols

    def hessian_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.hess_rows, self.hess_cols

    # ---------------------------------------------------------- evaluation
    def objective(self, x: np.ndarray) -> float:
        return float(sum(np.sum(cls.eval_value(cls.z(x))[0]) for cls in self.classes))

    def constraints(self, x: np.ndarray) -> np.ndarray:
        g = np.zeros(self.n_g)
        for cls in self.classes:
            if cls.n_rows:
                g[cls.rows] = cls.eval_value(cls.z(x))[1]
        return g

    def gradient(self, x: np.ndarray) -> np.ndarray:
        grad = np.zeros(self.n_x)
        for cls in self.classes:
            gz, _ = cls.eval_first(cls.z(x))
            np.add.at(grad, cls.cols, np.einsum("mzc,mz->mc", cls.A, gz))
        return grad

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        parts = []
        for cls, (m_idx, r_idx, c_idx) in zip(self.classes, self._jac_where):
            if not cls.n_rows:
                continue
            _, Jz = cls.eval_first(cls.z(x))
            parts.append(np.matmul(Jz, cls.A)[m_idx, r_idx, c_idx])
        return np.concatenate(parts) if parts else np.zeros(0)

    def hessian(self, x: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        values = []
        for cls, (keep, _) in zip(self.classes, self._hess_where):
            lam = lagrange[cls.rows].T if cls.n_rows else np.zeros((0, cls.n_members))
            Hz = cls.eval_second(cls.z(x), obj_factor, lam)
            local = np.matmul(np.matmul(cls.A.transpose(0, 2, 1), Hz), cls.A)
            values.append(local.ravel()[keep])
        if not values:
            return np.zeros(0)
        return np.bincount(self._hess_dest, weights=np.concatenate(values), minlength=len(self.hess_rows))
