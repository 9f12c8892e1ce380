"""Every structure class of an oracle evaluated in one CasADi call per callback (the Hessian: plus one per lifted class).

The oracle's classes are many and mostly small: the delivery's one NLP has 104, most with one or two
members.  Evaluated one by one from Python, each class cost a linear map in numpy (z = A x + C, an
``einsum``), argument conversions, a CasADi call and copies: on the delivery ~30 ms of Python per iteration
around ~40 ms of CasADi evaluation (issue 11).  Here

* every class's local inputs come from one ``einsum`` per group of classes with one map shape, z_all = A x + C
  (``inputs``; not one sparse product: its sums differ in the last bits, which move IPOPT's path), laid out
  class after class, each class's (n_z, members) block column-major -- the layout its mapped function reads;
* one MX function per kind of callback (``value``, ``first``, ``second``) slices z_all, tiles the weights and
  the subject parameters, gathers each class's multipliers and calls every class's mapped function, returning
  the classes' local values concatenated in the order the oracle's sparse maps (``Oracle._grad_map`` & co.)
  read them.

The lifted squares' Hessians enter ``second`` as an input, computed by batched products in numpy
(``GroupClass.lifted_hessian``): composed as sparse MX products instead, they gave the same Hessian to
round-off, ~2 ms less per delivery Hessian, but a slower Hessian on the 40-DOF probe (no BLAS in CasADi's
products of its 34 x 184 residual Jacobians) and another IPOPT path on the delivery (199 iterations instead
of 158, the same optimum): the last bits matter to the iterations.  Derivatives stay exact: these are the classes' own
functions, composed.  Large constants are kept out of the MX graphs (converting the delivery's 1.7-million-entry Hessian map
into a CasADi matrix took about a second), so the linear maps stay numpy and scipy products.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def _input_groups(classes, offsets) -> tuple[list, np.ndarray]:
    """The classes grouped by the shape (n_z, n_cols) of their maps, each group's members stacked: [(A, cols,
    C)], and where each of the groups' concatenated values goes in z_all (a class's members are C-ordered
    (members, n_z) rows in both, the layout of its (n_z, members) inputs, column-major)."""
    by_shape: dict[tuple[int, int], list[int]] = {}
    for index, cls in enumerate(classes):
        by_shape.setdefault(cls.A.shape[1:], []).append(index)
    groups, positions = [], []
    for members in by_shape.values():
        groups.append((np.ascontiguousarray(np.concatenate([classes[i].A for i in members])),
                       np.concatenate([classes[i].cols for i in members]),
                       np.concatenate([classes[i].C for i in members])))
        positions += [offsets[i] + np.arange(classes[i].n_z * classes[i].n_members) for i in members]
    return groups, (np.concatenate(positions) if positions else np.zeros(0, np.int64))


def _nonzeros(expression: ca.MX) -> ca.MX:
    """The nonzeros of a (possibly sparse) matrix as a column, in CasADi's column-major order."""
    return ca.vec(expression.nz[:]) if expression.nnz() else ca.MX(0, 1)


def _column(parts: list) -> ca.MX:
    return ca.vertcat(*parts) if parts else ca.MX(0, 1)


def csr(dest: np.ndarray, src: np.ndarray, coef: np.ndarray, n_out: int, n_in: int):
    """The sparse (n_out, n_in) matrix with entries coef[e] at (dest[e], src[e]) as scipy CSR, each row's
    entries kept in their given order and repeated pairs kept apart (not summed): its product with a vector
    adds, for every row, coef[e] * v[src[e]] in the order of e -- what ``np.bincount(dest, coef * v[src])``
    adds, so the result is the same to the last bit."""
    from scipy.sparse import csr_matrix

    dest = np.asarray(dest, dtype=np.int64)
    order = np.argsort(dest, kind="stable")
    indptr = np.zeros(n_out + 1, dtype=np.int64)
    np.cumsum(np.bincount(dest, minlength=n_out), out=indptr[1:])
    index = np.int32 if max(n_in, len(dest)) < 2**31 - 1 else np.int64
    matrix = csr_matrix((np.asarray(coef, dtype=float)[order], np.asarray(src)[order].astype(index),
                         indptr.astype(index)), shape=(n_out, n_in))
    return matrix


class Fused:
    """The oracle's classes as three CasADi functions of (z_all, weights, parameters[, multipliers, sigma]).

    ``value``: (z, w, p) -> (every member's objective piece, every member's rows), class by class;
    ``first``: (z, w, p) -> (every class's local gradients, the local Jacobian nonzeros of the classes with
    rows, the lifted classes' r, J_r nonzeros and mu), the concatenations ``Oracle._grad_map`` and
    ``Oracle._jac_map`` read once a lifted class's F_z is made its gradient (``lifted_first`` says where,
    ``GroupClass.lifted_first`` how);
    ``second``: (z, w, p, lam, sigma, batched) -> every Hessian class's local Hessian nonzeros, the
    concatenation ``Oracle._hess_map`` reads; the lifted classes' (``batched_classes``) are taken from the
    input ``batched``, their ``GroupClass.lifted_hessian`` values concatenated.
    ``first`` / ``second`` are None when a class lacks the functions (a value-only oracle).
    """

    def __init__(self, oracle):
        classes = oracle.classes
        n_terms = classes[0].n_terms if classes else 0
        n_p = classes[0].n_parameters if classes else 0
        self.offsets, offset = [], 0
        for cls in classes:  # z_all: every class's (n_z, members) inputs, column-major, one after the other
            self.offsets.append(offset)
            offset += cls.n_z * cls.n_members
        self._groups, positions = _input_groups(classes, self.offsets)
        self._order = np.argsort(positions, kind="stable")  # the groups' values, concatenated, into z_all
        z_all = ca.MX.sym("z", offset)
        w = ca.MX.sym("w", n_terms)
        p = ca.MX.sym("p", n_p)
        lam = ca.MX.sym("lam", oracle.n_g)
        sigma = ca.MX.sym("sigma")
        z = [ca.reshape(z_all[o:o + cls.n_z * cls.n_members], cls.n_z, cls.n_members)
             for o, cls in zip(self.offsets, classes)]
        pt = [ca.repmat(p, 1, cls.n_members) for cls in classes]

        pieces, rows = [], []
        for cls, zc, pc in zip(classes, z, pt):
            f, g = cls.value.map(cls.n_members)(zc, ca.repmat(w, 1, cls.n_members), pc)
            pieces.append(ca.vec(f))
            rows.append(ca.vec(g))
        self.value = ca.Function("fused_value", [z_all, w, p], [_column(pieces), _column(rows)])
        ends = np.cumsum([cls.n_members for cls in classes]).astype(int)
        self.piece_ranges = list(zip([0, *ends[:-1].tolist()], ends.tolist()))  # each class's pieces
        rows = [cls.rows.ravel() for cls in classes if cls.n_rows]
        self.rows = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, np.int64)  # where they go in g

        self.first = self.second = None
        self.lifted_first: dict[int, tuple] = {}  # lifted class -> (its gradient's start, (r), (J_r), (mu) ranges)
        if classes and all(cls.first is not None for cls in classes):
            grads, jacs, extras = [], [], []
            jac_classes = set(oracle._jac_classes)
            at, extra_at = 0, 0
            for index, (cls, zc, pc) in enumerate(zip(classes, z, pt)):
                outputs = cls.first.map(cls.n_members)(zc, ca.repmat(w, 1, cls.n_members), pc)
                grad, jac = outputs[0], outputs[1]  # a lifted class's first output is F_z, see lifted_first
                grads.append(ca.vec(grad))
                if index in jac_classes:
                    jacs.append(_nonzeros(jac))
                if cls.lifted is not None:
                    ranges = []
                    for part in (ca.vec(outputs[2]), _nonzeros(outputs[3]), ca.vec(outputs[4])):  # r, J_r, mu
                        extras.append(part)
                        ranges.append((extra_at, extra_at + part.size1()))
                        extra_at += part.size1()
                    self.lifted_first[index] = (at, *ranges)
                at += cls.n_z * cls.n_members
            self.first = ca.Function("fused_first", [z_all, w, p], [_column(grads), _column(jacs), _column(extras)])
        hess_classes = oracle._hess_classes
        self.batched_classes = [i for i in hess_classes if classes[i].lifted is not None]
        sizes = {i: classes[i].n_members * len(classes[i].hess_nz[0]) for i in hess_classes}
        batched = ca.MX.sym("batched", sum(sizes[i] for i in self.batched_classes))
        if hess_classes and all(classes[i].second is not None for i in hess_classes if i not in self.batched_classes):
            parts, at = [], 0
            for i in hess_classes:
                cls = classes[i]
                if i in self.batched_classes:
                    parts.append(batched[at:at + sizes[i]])
                    at += sizes[i]
                    continue
                lam_c = (ca.reshape(lam[cls.rows.ravel().tolist()], cls.n_rows, cls.n_members) if cls.n_rows
                         else ca.MX(0, cls.n_members))
                h = cls.second.map(cls.n_members)(z[i], ca.repmat(sigma * w, 1, cls.n_members), lam_c, pt[i])
                parts.append(_nonzeros(h))
            self.second = ca.Function("fused_second", [z_all, w, p, lam, sigma, batched], [_column(parts)])

    def inputs(self, x: np.ndarray) -> np.ndarray:
        """z_all at ``x``: every class's local inputs, class after class -- the same numbers as each class's
        ``einsum("mzc,mc->mz", A, x[cols]) + C`` (one ``einsum`` per group of classes with one shape: numpy's
        kernels sum with SIMD lanes and FMA, so a sparse product would differ in the last bits, and IPOPT's
        path with it: 161 or 199 iterations instead of 158 on the delivery, to the same optimum)."""
        if not self._groups:
            return np.zeros(0)
        values = np.concatenate([(np.einsum("mzc,mc->mz", A, x[cols]) + C).ravel() for A, cols, C in self._groups])
        return values[self._order]

    def local(self, z_all: np.ndarray, index: int, cls) -> np.ndarray:
        """Class ``index``'s (n_z, members) inputs: a view into z_all."""
        start = self.offsets[index]
        return z_all[start:start + cls.n_z * cls.n_members].reshape(cls.n_members, cls.n_z).T
