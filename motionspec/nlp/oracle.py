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

A callback is one CasADi call for every class at once (``nlp.fused``: the local inputs of all classes from
one ``einsum`` per map shape, the classes' mapped functions composed in one MX function; the Hessian adds one
call per lifted class, ``GroupClass.lifted_hessian``) and one sparse product for the assembly (``_Scatter``),
whatever the number of classes.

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
    value: ca.Function  # one member: (z, w, p) -> (f = w . f_terms, g), dense outputs
    first: ca.Function | None  # one member: (z, w, p) -> (grad f dense, J sparse); None for a value-only oracle
    #   (a lifted class's: (F_z dense, J sparse, r dense, J_r sparse, mu dense), see ``lifted_first``)
    second: ca.Function | None  # one member: (z, sigma w, lam, p) -> H sparse
    jac_nz: tuple[np.ndarray, np.ndarray]  # (rows, z-columns) of J's nonzeros in one member
    hess_nz: tuple[np.ndarray, np.ndarray]  # (rows, columns) of H's nonzeros in one member
    A: np.ndarray  # (members, n_z, n_cols)
    C: np.ndarray  # (members, n_z)
    cols: np.ndarray  # (members, n_cols) design-vector columns of each member
    rows: np.ndarray  # (members, n_rows) global constraint rows of each member
    # Lifted squares (instead of ``second``): f(z) = F(z, r(z)), see ``lifted_hessian``; r, J_r = dr/dz and
    # mu = d(w . F)/du at u = r come from ``first``.
    lifted: ca.Function | None = None  # one member: (z, u, w, lam, mu, p) -> K, Hessian in (z, u) of w.F + lam.g + mu.r
    res_nz: tuple[np.ndarray, np.ndarray] | None = None  # (rows, z-columns) of J_r's nonzeros
    lifted_nz: tuple[np.ndarray, np.ndarray] | None = None  # (rows, columns) of K's nonzeros, indices in (z, u)

    @property
    def n_members(self) -> int:
        return self.A.shape[0]

    @property
    def n_terms(self) -> int:
        """Cost terms of the phase (every class sees all of them; most contribute zero pieces)."""
        return int(self.value.size1_in(1))

    @property
    def n_parameters(self) -> int:
        """Subject parameters of the phase (0 when it was compiled with the subject as constants)."""
        return int(self.value.size1_in(2))

    # ------------------------------------------------------------ lifted squares, batched in numpy
    def _lifted_maps(self) -> None:
        """Where K's nonzeros go: its (z, z) block straight into the Hessian's nonzeros, its (u, u) and (u, z)
        blocks into dense per-member arrays for the products with J_r."""
        n, n_z = self.n_members, self.n_z
        self.n_r = int(self.first.size1_out(2))
        self._lifted = Buffered(self.lifted.map(n))
        hi, hj = (np.asarray(a, dtype=np.int64) for a in self.hess_nz)
        keys = hj * n_z + hi
        order = np.argsort(keys)
        kr, kc = (np.asarray(a, dtype=np.int64) for a in self.lifted_nz)
        zz = (kr < n_z) & (kc < n_z)
        found = order[np.searchsorted(keys, kc[zz] * n_z + kr[zz], sorter=order)]
        if not np.array_equal(keys[found], kc[zz] * n_z + kr[zz]):
            raise ValueError("the lifted Hessian's (z, z) block is not inside the class's Hessian pattern")
        self._k_zz, self._h_zz = np.nonzero(zz)[0], found
        uu = (kr >= n_z) & (kc >= n_z)
        uz = (kr >= n_z) & (kc < n_z)
        self._k_uu, self._uu = np.nonzero(uu)[0], (kr[uu] - n_z, kc[uu] - n_z)
        self._k_uz, self._uz = np.nonzero(uz)[0], (kr[uz] - n_z, kc[uz])
        self._hi, self._hj = hi, hj

    def lifted_first(self, f_z: np.ndarray, jrnz: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                                    np.ndarray]:
        """A lifted class's gradient (members, n_z) from its ``first``'s F_z, J_r nonzeros and mu (flat, as the
        mapped function gives them), with the dense J_r (members, n_r, n_z) and mu (members, n_r) the Hessian
        reuses at the same point.

        The gradient is F_z + J_r^T mu (f(z) = F(z, r(z)), mu = d(w . F)/du at u = r), from the same
        function's outputs as the Hessian's r, J_r and mu: one Jacobian of the rows and the bases together,
        no reverse sweep, no second evaluation of J_r for the Hessian at the same point."""
        if not hasattr(self, "_lifted"):
            self._lifted_maps()
        m = self.n_members
        J = np.zeros((m, self.n_r, self.n_z))
        J[:, self.res_nz[0], self.res_nz[1]] = jrnz.reshape(m, -1)
        mu = mu.reshape(m, self.n_r).copy()
        grad = f_z.reshape(m, self.n_z) + np.matmul(mu[:, None, :], J)[:, 0, :]
        return grad, J, mu

    def lifted_hessian(self, z: np.ndarray, sigma: float, lam: np.ndarray, weights: np.ndarray,
                       parameters: np.ndarray, point: tuple) -> np.ndarray:
        """Local Hessian nonzeros (members, len(hess_nz[0])) of a lifted class at z (n_z, members) of
        sigma w . f + lam . g, the Hessian of L(z) = G(z, r(z)), G = sigma w . F(z, u) + lam . g(z), by the
        chain rule:

            H = K_zz + K_zu J + J^T K_uz + J^T K_uu J,   J = dr/dz,

        with K the Hessian in (z, u) of G + mu . r(z) at u = r(z), mu = dG/du there (mu . r carries the
        second derivatives of the bases).  Exact.  CasADi's Hessian of the whole objective forms the products
        J^T K_uu J as scalar instructions (the outer products of 34 torque gradients per node); here they are
        one batched matrix product per class.  ``point``: (r, J_r, mu) of ``first`` at z (``lifted_first``).
        """
        if not hasattr(self, "_lifted"):
            self._lifted_maps()
        m, n_z, n_r = self.n_members, self.n_z, self.n_r
        sw = np.tile((sigma * np.asarray(weights, dtype=float))[:, None], (1, m))
        p = np.tile(np.asarray(parameters, dtype=float)[:, None], (1, m))
        r, J, mu = point  # mu is linear in the weights: sigma w gives sigma mu
        (knz,) = self._lifted(z, r, sw, lam, sigma * mu.T, p)
        knz = knz.reshape(m, -1)
        out = np.zeros((m, len(self._hi)))
        out[:, self._h_zz] = knz[:, self._k_zz]
        Q = np.zeros((m, n_r, n_z))
        if len(self._k_uu):
            K_uu = np.zeros((m, n_r, n_r))
            K_uu[:, self._uu[0], self._uu[1]] = knz[:, self._k_uu]
            Q += 0.5 * np.matmul(K_uu, J)
        if len(self._k_uz):
            Q[:, self._uz[0], self._uz[1]] += knz[:, self._k_uz]
        P = np.matmul(J.transpose(0, 2, 1), Q)  # J^T (K_uu J / 2 + K_uz); H - K_zz = P + P^T
        out += P[:, self._hi, self._hj] + P[:, self._hj, self._hi]
        return out


def lifted_pattern(n_z: int, n_r: int, res_nz: tuple, lifted_nz: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of the structural nonzeros of K_zz + K_zu J + J^T K_uz + J^T K_uu J (see
    ``GroupClass.lifted_hessian``), both triangles, in column-major order, from the patterns of J = dr/dz and of K."""
    J = np.zeros((n_r, n_z), dtype=np.int64)
    J[res_nz[0], res_nz[1]] = 1
    K = np.zeros((n_z + n_r, n_z + n_r), dtype=np.int64)
    K[lifted_nz[0], lifted_nz[1]] = 1
    Q = K[n_z:, n_z:] @ J + K[n_z:, :n_z]
    P = J.T @ (Q > 0)
    pattern = (K[:n_z, :n_z] > 0) | (P > 0) | (P.T > 0)
    cols, rows = np.nonzero(pattern.T)
    return rows, cols


@dataclass
class _Scatter:
    """A fixed sparse linear map out = M v (M given by its triplets), applied with one gather and one bincount.

    The chain rule through z = A x + C is linear in the local derivatives with the constant A, so every
    global gradient, Jacobian or Hessian entry is a fixed weighted sum of local ones.
    """

    dest: np.ndarray
    src: np.ndarray
    coef: np.ndarray
    size: int

    def __call__(self, values: np.ndarray) -> np.ndarray:
        """M v as one sparse product (``fused.csr``, built at the first call): the sums ``np.bincount(dest,
        coef * v[src])`` gives, in the same order, in one pass instead of a gather, a product and a scatter."""
        if self._matrix is None:
            from motionspec.nlp.fused import csr

            self._matrix = csr(self.dest, self.src, self.coef, self.size, len(values))
        return self._matrix @ values

    def __post_init__(self):
        self._matrix = None


def _rows_csr(used: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(nonzero count, start, columns) of every (member, row) of a class's pattern ``used`` (members, n_z, n_cols),
    rows numbered member * n_z + row."""
    counts = used.sum(axis=2).ravel()
    return counts, np.cumsum(counts) - counts, np.nonzero(used)[2]  # row-major: grouped by (member, row)


def _row_columns(used: np.ndarray, members: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every (e, c) with used[members[e], a[e], c], in the order of e, then c (see ``_row_pairs``)."""
    counts, starts, columns = _rows_csr(used)
    rows = members * used.shape[1] + a
    n = counts[rows]
    e = np.repeat(np.arange(len(rows)), n)
    p = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return e, columns[starts[rows][e] + p]


def _row_pairs(used: np.ndarray, members: np.ndarray, a: np.ndarray, b: np.ndarray):
    """For entries e (member ``members[e]``, local rows ``a[e]`` and ``b[e]``) of a class with the pattern ``used``
    (members, n_z, n_cols) of its maps A: every (e, c, d) with used[m, a, c] and used[m, b, d], in the order of e,
    then c, then d -- the pairs of columns through which a local entry (a, b) reaches the design vector.

    From the rows' nonzero columns (CSR), not from (entries, n_cols) masks: on the 40-DOF probe the masks were
    two arrays of 548 000 x 224 booleans scanned for their nonzeros.
    """
    n_z = used.shape[1]
    counts, starts, columns = _rows_csr(used)
    left, right = members * n_z + a, members * n_z + b
    nl, nr = counts[left], counts[right]
    total = nl * nr
    e = np.repeat(np.arange(len(left)), total)
    p = np.arange(int(total.sum())) - np.repeat(np.cumsum(total) - total, total)
    width = nr[e]
    return e, columns[starts[left][e] + p // width], columns[starts[right][e] + p % width]


def _member_pairs(used: np.ndarray, hi: np.ndarray, hj: np.ndarray, lower: bool = False):
    """(m, k, r, c) for every member m, local nonzero k = (hi[k], hj[k]) and column pair (r, c) with
    used[m, hi[k], r] and used[m, hj[k], c], ordered by m, then k, r, c -- ``_row_pairs`` of every member's
    entries, computed once per distinct pattern ``used[m]`` (members sharing a pattern share the list).
    ``lower``: only the pairs with r >= c."""
    by_pattern: dict[bytes, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    per_member = []
    zeros = np.zeros(len(hi), dtype=int)
    for member in range(used.shape[0]):
        pattern = used[member:member + 1]
        local = by_pattern.get(pattern.tobytes())
        if local is None:
            k, r, c = _row_pairs(pattern, zeros, hi, hj)
            if lower:
                keep = r >= c
                k, r, c = k[keep], r[keep], c[keep]
            local = by_pattern[pattern.tobytes()] = (k, r, c)
        per_member.append(local)
    lengths = np.array([len(k) for k, _, _ in per_member], dtype=int)
    m = np.repeat(np.arange(used.shape[0]), lengths)
    if len(by_pattern) == 1:  # the common case: one pattern, tiled
        k, r, c = (np.tile(a, used.shape[0]) for a in per_member[0])
    else:
        k, r, c = (np.concatenate([local[i] for local in per_member]) for i in range(3))
    return m, k, r, c


def _used_columns_increasing(cols: np.ndarray, used: np.ndarray) -> bool:
    """Whether every member's columns that its map uses (``used``: (members, n_z, n_cols)) increase strictly
    with their local index, so that comparing two of them globally is comparing their local indices."""
    active = used.any(axis=1)
    for member in range(cols.shape[0]):
        if np.any(np.diff(cols[member][active[member]]) <= 0):
            return False
    return True


# The largest n * n for which the Hessian's keys are ranked with a dense table (int32, 4 bytes per entry) instead
# of a sort: 16 M entries (64 MB at most, briefly), i.e. up to 4096 design variables.
DENSE_KEYS_MAX = 1 << 24


def _sorted_keys(flats: list[np.ndarray], space: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """The sorted distinct values of the arrays ``flats`` (non-negative, below ``space``) and, for each array,
    every entry's position among them -- ``np.unique`` and ``np.searchsorted``, without sorting when a dense
    table of ``space`` entries is small (``DENSE_KEYS_MAX``): the probe's 2.8 M Hessian entries sorted took
    0.3 s."""
    if not flats:
        return np.zeros(0, np.int64), []
    if space <= DENSE_KEYS_MAX:
        seen = np.zeros(space, dtype=bool)
        for flat in flats:
            seen[flat] = True
        keys = np.flatnonzero(seen).astype(np.int64)
        rank = np.cumsum(seen, dtype=np.int32) - 1
        return keys, [rank[flat].astype(np.int64) for flat in flats]
    keys = np.unique(np.concatenate(flats))
    return keys, [np.searchsorted(keys, flat) for flat in flats]


class Oracle:
    """f, grad f, g, sparse J and sparse lower-triangular Hessian of the Lagrangian for x in R^n.

    The objective is sum_t w_t J_t over the cost terms ``term_keys``; the
    weights w (weight / scale of each term) are inputs of the generated
    functions, not constants in them, so anchors, weighted solves and weight
    sweeps of one phase share one oracle (``set_weights`` between solves).
    So are the subject parameters p (``parameter_names``, the layout of
    ``skeleton.parameters``; none for a phase compiled with the subject as
    constants): the subjects of a sweep share one oracle (``set_parameters``).
    """

    def __init__(self, n_x: int, n_g: int, classes: list[GroupClass], term_keys: list[str] = (),
                 parameter_names: list[str] = ()):
        self.n_x, self.n_g = n_x, n_g
        self.classes = classes
        self.term_keys = list(term_keys)
        self.parameter_names = list(parameter_names)
        self.parameters = np.zeros(len(self.parameter_names))  # the values in force
        self.factors = {k: 1.0 for k in self.term_keys}  # the weights in force (every class starts at 1)
        # what the functions take: (weights, parameters) as vectors, the same for every member of every class
        self._w = np.ones(classes[0].n_terms if classes else 0)
        self._p = np.zeros(classes[0].n_parameters if classes else 0)
        self._z_at: tuple | None = None  # (x as bytes, every class's local inputs) of the last point: ``_local``
        self._at: tuple | None = None  # (x as bytes, pieces, rows) of the last point: ``_values``
        self._first_at: tuple | None = None  # (x as bytes, gradient, Jacobian nonzeros): ``_first``
        self._fused_at: tuple | None = None  # (Fused, its three functions buffered): ``_fused``
        self._jac_pattern()
        self._hess_pattern()

    def set_parameters(self, values: np.ndarray) -> None:
        """Set the subject parameters (``parameter_names`` order); a vector of another length is an error."""
        values = np.asarray(values, dtype=float)
        if values.shape != (len(self.parameter_names),):
            raise ValueError(f"{values.shape} subject parameters given, the oracle has {len(self.parameter_names)}")
        self.parameters = values.copy()
        self._p = self.parameters
        self._at = self._first_at = None

    def set_weights(self, factors: dict[str, float]) -> None:
        """Set every cost term's factor; a term missing from ``factors`` (or an unknown one) is an error."""
        if set(factors) != set(self.term_keys):
            raise ValueError(f"weights for {sorted(factors)} given, the oracle's cost terms are {self.term_keys}")
        self._w = np.array([float(factors[k]) for k in self.term_keys])
        self.factors = {k: float(factors[k]) for k in self.term_keys}
        self._at = self._first_at = None

    # ------------------------------------------------------------ patterns
    def _jac_pattern(self) -> None:
        """Jacobian nonzeros (class by class, member by member) and the maps from the local derivatives.

        Row rho of member m is sum_i J_z[rho, i] A[m, i, :]: each local nonzero (rho, i) feeds the nonzero
        columns of A[m, i].  The gradient is sum_m A_m^T grad_z the same way.
        """
        rows, cols, jac, grad = [], [], [], []
        offset = 0
        for cls in self.classes:
            used = cls.A != 0  # (members, n_z, n_cols)
            m, i, c = np.nonzero(used)
            grad.append((cls.cols[m, c], m * cls.n_z + i, cls.A[m, i, c], cls.n_members * cls.n_z))
            if not cls.n_rows:
                jac.append(None)
                continue
            rho, i_nz = cls.jac_nz
            k_count = len(rho)
            members = np.repeat(np.arange(cls.n_members), k_count)
            k_all = np.tile(np.arange(k_count), cls.n_members)
            e, c = _row_columns(used, members, i_nz[k_all])
            entry_m, entry_k = members[e], k_all[e]
            keys = (entry_m * cls.n_rows + rho[entry_k]) * cls.A.shape[2] + c
            unique, dest = np.unique(keys, return_inverse=True)
            um, rest = np.divmod(unique, cls.n_rows * cls.A.shape[2])
            ur, uc = np.divmod(rest, cls.A.shape[2])
            rows.append(cls.rows[um, ur])
            cols.append(cls.cols[um, uc])
            jac.append((offset + dest, entry_m * k_count + entry_k, cls.A[entry_m, i_nz[entry_k], c],
                        cls.n_members * k_count))
            offset += len(unique)
        self.jac_rows = np.concatenate(rows).astype(int) if rows else np.zeros(0, int)
        self.jac_cols = np.concatenate(cols).astype(int) if cols else np.zeros(0, int)
        self._jac_classes = [index for index, part in enumerate(jac) if part is not None]
        self._jac_map = self._scatter([part for part in jac if part is not None], len(self.jac_rows))
        self._grad_map = self._scatter(grad, self.n_x)

    @staticmethod
    def _scatter(parts: list[tuple], size: int) -> _Scatter:
        """One map over the classes' concatenated local values: parts are (dest, src, coef, number of local
        values), each part's sources offset by the local values of the parts before it."""
        dest, src, coef, offset = [], [], [], 0
        for d, s, c, length in parts:
            dest.append(d)
            src.append(s + offset)
            coef.append(c)
            offset += length
        if not dest:
            return _Scatter(np.zeros(0, int), np.zeros(0, int), np.zeros(0), size)
        return _Scatter(np.concatenate(dest), np.concatenate(src), np.concatenate(coef), size)

    def _hess_pattern(self) -> None:
        """Lower triangle of the structural nonzeros of every member's A^T H A, and the map from the local
        Hessians' nonzeros to them.

        A local nonzero (i, j) of member m feeds (cols[m, r], cols[m, c]) with weight A[m, i, r] A[m, j, c] for
        every nonzero A[m, i, r], A[m, j, c]; only the lower triangle (global row >= column) is kept (the local
        Hessians are stored full, so both (i, j) and (j, i) contribute).  Forming the dense A^T H A per member
        and a pattern of every member's whole column block (as before) cost 58 ms per Hessian of the
        delivery's one NLP with 167 031 entries, 113 175 of them structural zeros that MUMPS factorized at
        every iteration.  Classes without second derivatives (rows linear in z) contribute nothing.
        No n x n array is formed for large n; keys are sorted flat indices r * n + c (``_sorted_keys``).

        The pairs (k, r, c) of local columns depend on a member only through the pattern ``A[m] != 0``, which
        the members of a class mostly share (the probe's 38 interior nodes: one pattern): they are enumerated
        once per distinct pattern and repeated, in the member-major order of enumerating every member.
        """
        n = self.n_x
        parts = []
        self._hess_classes = []
        for index, cls in enumerate(self.classes):
            hi, hj = cls.hess_nz
            if not len(hi):
                continue
            used = cls.A != 0
            k_count = len(hi)
            n_members, n_cols = cls.cols.shape
            # Within a member the used columns are increasing (``build._linear_map`` sorts them; padding columns
            # carry zeros), so global row >= column is local r >= c, decided once per pattern; else per entry.
            ordered = _used_columns_increasing(cls.cols, used)
            if ordered and (used == used[:1]).all():  # one pattern: (members, pairs) arrays, no index per entry
                k, r, c = _row_pairs(used[:1], np.zeros(k_count, dtype=int), np.asarray(hi), np.asarray(hj))
                keep = r >= c
                k, r, c = k[keep], r[keep], c[keep]
                flat_a = cls.A.reshape(n_members, -1)
                coef = flat_a[:, hi[k] * n_cols + r] * flat_a[:, hj[k] * n_cols + c]
                flat = cls.cols[:, r].astype(np.int64) * n + cls.cols[:, c]
                src = np.arange(n_members, dtype=np.int64)[:, None] * k_count + k
                parts.append((flat.ravel(), src.ravel(), coef.ravel(), n_members * k_count))
                self._hess_classes.append(index)
                continue
            m, k, r, c = _member_pairs(used, np.asarray(hi), np.asarray(hj), lower=ordered)
            at = m * n_cols
            flat_cols = cls.cols.ravel()
            gr, gc = flat_cols[at + r], flat_cols[at + c]
            if not ordered:
                keep = gr >= gc
                m, k, r, c, gr, gc = m[keep], k[keep], r[keep], c[keep], gr[keep], gc[keep]
                at = m * n_cols
            flat_a = cls.A.ravel()
            at = at * cls.n_z
            parts.append((gr.astype(np.int64) * n + gc, m * k_count + k,
                          flat_a[at + hi[k] * n_cols + r] * flat_a[at + hj[k] * n_cols + c], n_members * k_count))
            self._hess_classes.append(index)
        flats = [flat for flat, _, _, _ in parts]
        keys, dests = _sorted_keys(flats, n * n)
        self.hess_rows, self.hess_cols = keys // n, keys % n
        self._hess_map = self._scatter([(dest, s, c, length) for dest, (_, s, c, length) in zip(dests, parts)],
                                       len(keys))

    def jacobian_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.jac_rows, self.jac_cols

    def hessian_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return self.hess_rows, self.hess_cols

    # ---------------------------------------------------------- evaluation
    def _fused(self):
        """The classes as one CasADi call per callback (``nlp.fused``), built at the first evaluation."""
        if self._fused_at is None:
            from motionspec.nlp.fused import Fused

            fused = Fused(self)
            self._fused_at = (fused, Buffered(fused.value),
                              None if fused.first is None else Buffered(fused.first),
                              None if fused.second is None else Buffered(fused.second))
        return self._fused_at

    def _local(self, x: np.ndarray) -> np.ndarray:
        """Every class's local inputs at ``x`` (``Fused.inputs``), kept for the last point: IPOPT asks for the
        objective and the rows, and for the gradient, the Jacobian and the Hessian, at one point."""
        key = np.asarray(x, dtype=float).tobytes()
        if self._z_at is None or self._z_at[0] != key:
            self._z_at = (key, self._fused()[0].inputs(np.asarray(x, dtype=float)))
        return self._z_at[1]

    def _inputs(self) -> tuple[np.ndarray, np.ndarray]:
        """The weights and the subject parameters in force, as the fused functions take them."""
        return self._w, self._p

    def _values(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Every member's objective piece and rows at ``x``, class by class, kept for the last point: one
        evaluation serves ``objective`` and ``constraints`` (the value functions compute both; the torque-squared
        cost and the rows share the inverse dynamics)."""
        key = np.asarray(x, dtype=float).tobytes()
        if self._at is None or self._at[0] != key:
            pieces, rows = self._fused()[1](self._local(x), *self._inputs())
            self._at = (key, pieces.copy(), rows.copy())
        return self._at[1], self._at[2]

    def objective(self, x: np.ndarray) -> float:
        pieces, _ = self._values(x)
        return float(sum(np.sum(pieces[a:b]) for a, b in self._fused()[0].piece_ranges))

    def constraints(self, x: np.ndarray) -> np.ndarray:
        _, rows = self._values(x)
        g = np.zeros(self.n_g)
        g[self._fused()[0].rows] = rows
        return g

    def _first(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        """(gradient, Jacobian nonzeros, the lifted classes' (r, J_r, mu)) at ``x``: one call computes them all,
        IPOPT asks for the gradient and the Jacobian at one point, and the Hessian reuses the lifted classes'
        first derivatives there."""
        key = np.asarray(x, dtype=float).tobytes()
        if self._first_at is None or self._first_at[0] != key:
            fused, _, first, _ = self._fused()
            grads, jacs, lifted = first(self._local(x), *self._inputs())
            grads, points = grads.copy(), {}
            for i, (at, r, jr, mu) in fused.lifted_first.items():  # F_z + J_r^T mu, in numpy
                cls = self.classes[i]
                size = cls.n_z * cls.n_members
                grad, J, mu_i = cls.lifted_first(grads[at:at + size], lifted[jr[0]:jr[1]], lifted[mu[0]:mu[1]])
                grads[at:at + size] = grad.ravel()
                points[i] = (lifted[r[0]:r[1]].copy(), J, mu_i)
            self._first_at = (key, self._grad_map(grads), self._jac_map(jacs) if self._jac_classes else np.zeros(0),
                              points)
        return self._first_at[1], self._first_at[2], self._first_at[3]

    def gradient(self, x: np.ndarray) -> np.ndarray:
        return self._first(x)[0].copy() if self.classes else np.zeros(self.n_x)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        return self._first(x)[1].copy() if self.classes else np.zeros(0)

    def hessian(self, x: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        if not self._hess_classes:
            return np.zeros(0)
        fused, _, _, second = self._fused()
        z = self._local(x)
        lagrange = np.asarray(lagrange, dtype=float)
        points = self._first(x)[2] if fused.batched_classes else {}  # the lifted classes' r, J_r, mu at x
        batched = [self.classes[i].lifted_hessian(fused.local(z, i, self.classes[i]), obj_factor,
                                                  lagrange[self.classes[i].rows].T, self._w, self._p,
                                                  points[i]).ravel()
                   for i in fused.batched_classes]  # the lifted classes: in numpy, an input of ``second``
        (local,) = second(z, self._w, self._p, lagrange, float(obj_factor),
                          np.concatenate(batched) if batched else np.zeros(0))
        return self._hess_map(local)
