"""Scalar algebra that works for floats, numpy arrays, Pyomo and CasADi expressions.

The kinematics and dynamics are written once against these helpers.  Exact
Python zeros and ones are *structural*: ``mul(0.0, x)`` returns ``0.0`` and
``mul(1.0, x)`` returns ``x`` without building an expression node.  For planar
models (every joint axis normal to the sagittal plane) this keeps the spatial
4x4 formulation exactly as small as a hand-written planar one, because every
out-of-plane entry stays a structural zero.

Numpy arrays are valid "scalars": they broadcast elementwise, so the same code
evaluates many nodes at once.  Structural checks only look at Python numbers,
never at array or expression values.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

Scalar = Any
Vec3 = tuple[Scalar, Scalar, Scalar]
Mat3 = tuple[Vec3, Vec3, Vec3]

ZERO3: Vec3 = (0.0, 0.0, 0.0)
IDENTITY3: Mat3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


_NUMBERS = frozenset({float, int, np.float64, np.float32, np.int64, np.int32})


def is_number(x: Scalar) -> bool:
    """True for plain Python/numpy scalar numbers (not arrays, not expressions, not bools)."""
    return type(x) in _NUMBERS


def is_zero(x: Scalar) -> bool:
    return type(x) in _NUMBERS and x == 0


def is_one(x: Scalar) -> bool:
    return type(x) in _NUMBERS and x == 1


# The helpers below are the hot path of every model build: one type lookup per operand.
def add(a: Scalar, b: Scalar) -> Scalar:
    na, nb = type(a) in _NUMBERS, type(b) in _NUMBERS
    if na:
        if nb:
            return float(a + b)
        return b if a == 0 else a + b
    if nb and b == 0:
        return a
    return a + b


def sub(a: Scalar, b: Scalar) -> Scalar:
    na, nb = type(a) in _NUMBERS, type(b) in _NUMBERS
    if nb:
        if na:
            return float(a - b)
        return a if b == 0 else a - b
    if na and a == 0:
        return -b
    return a - b


def neg(a: Scalar) -> Scalar:
    if type(a) in _NUMBERS:
        return float(-a) if a != 0 else 0.0
    return -a


def mul(a: Scalar, b: Scalar) -> Scalar:
    na, nb = type(a) in _NUMBERS, type(b) in _NUMBERS
    if na:
        if a == 0:
            return 0.0
        if nb:
            return float(a * b)
        if a == 1:
            return b
        if a == -1:
            return -b
        return a * b
    if nb:
        if b == 0:
            return 0.0
        if b == 1:
            return a
        if b == -1:
            return -a
    return a * b


def total(terms: Sequence[Scalar]) -> Scalar:
    """Sum of terms, skipping structural zeros."""
    out: Scalar = 0.0
    for t in terms:
        out = add(out, t)
    return out


def dot(u: Sequence[Scalar], v: Sequence[Scalar]) -> Scalar:
    return total([mul(a, b) for a, b in zip(u, v)])


def vadd(u: Vec3, v: Vec3) -> Vec3:
    return (add(u[0], v[0]), add(u[1], v[1]), add(u[2], v[2]))


def vsub(u: Vec3, v: Vec3) -> Vec3:
    return (sub(u[0], v[0]), sub(u[1], v[1]), sub(u[2], v[2]))


def vscale(s: Scalar, v: Vec3) -> Vec3:
    return (mul(s, v[0]), mul(s, v[1]), mul(s, v[2]))


def vneg(v: Vec3) -> Vec3:
    return (neg(v[0]), neg(v[1]), neg(v[2]))


def vsum(vectors: Sequence[Vec3]) -> Vec3:
    out: Vec3 = ZERO3
    for v in vectors:
        out = vadd(out, v)
    return out


def cross(u: Vec3, v: Vec3) -> Vec3:
    return (
        sub(mul(u[1], v[2]), mul(u[2], v[1])),
        sub(mul(u[2], v[0]), mul(u[0], v[2])),
        sub(mul(u[0], v[1]), mul(u[1], v[0])),
    )


def matvec(m: Mat3, v: Vec3) -> Vec3:
    return (dot(m[0], v), dot(m[1], v), dot(m[2], v))


def transpose(m: Mat3) -> Mat3:
    return (
        (m[0][0], m[1][0], m[2][0]),
        (m[0][1], m[1][1], m[2][1]),
        (m[0][2], m[1][2], m[2][2]),
    )


def tmatvec(m: Mat3, v: Vec3) -> Vec3:
    """``m.T @ v`` without building the transpose."""
    return (
        total([mul(m[0][0], v[0]), mul(m[1][0], v[1]), mul(m[2][0], v[2])]),
        total([mul(m[0][1], v[0]), mul(m[1][1], v[1]), mul(m[2][1], v[2])]),
        total([mul(m[0][2], v[0]), mul(m[1][2], v[1]), mul(m[2][2], v[2])]),
    )


def matmul(a: Mat3, b: Mat3) -> Mat3:
    bt = transpose(b)
    return tuple(tuple(dot(a[i], bt[j]) for j in range(3)) for i in range(3))  # type: ignore[return-value]


def axis_rotation(axis: Vec3, c: Scalar, s: Scalar) -> Mat3:
    """Rotation by angle theta about a constant unit ``axis`` given c=cos, s=sin.

    Uses R_ij = k_ij + (delta_ij - k_ij) c - eps_ijk a_k s with k_ij = a_i a_j, so a
    coordinate axis yields the textbook matrix with exact zeros and ones.
    """
    a = [float(x) for x in axis]
    rows = []
    for i in range(3):
        row = []
        for j in range(3):
            k = a[i] * a[j]
            delta = 1.0 if i == j else 0.0
            entry = add(k, mul(delta - k, c))
            if i != j:
                eps_a = _levi_civita_contract(i, j, a)
                entry = sub(entry, mul(eps_a, s))
            row.append(entry)
        rows.append(tuple(row))
    return tuple(rows)  # type: ignore[return-value]


def _levi_civita_contract(i: int, j: int, a: Sequence[float]) -> float:
    """sum_k eps_ijk a_k for i != j."""
    k = 3 - i - j
    sign = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    return sign * a[k]


class Ops:
    """Elementary functions of one backend (numpy, Pyomo, CasADi).

    ``keep`` is a hook the Pyomo compiler overrides to turn selected
    intermediate quantities into named ``Expression`` components; for numbers
    and arrays it is the identity.
    """

    def __init__(self, sin, cos, sqrt=None, name: str = "custom", exp=None, log=None):
        self.sin = sin
        self.cos = cos
        self.sqrt = sqrt or (lambda x: x**0.5)
        self.exp = exp or math.exp
        self.log = log or math.log
        self.name = name

    def keep(self, label: str, value: Scalar) -> Scalar:  # noqa: ARG002 - hook
        return value

    def keep_vec(self, label: str, v: Vec3) -> Vec3:
        return tuple(self.keep(f"{label}[{i}]", x) if not is_number(x) else x for i, x in enumerate(v))  # type: ignore[return-value]


def numpy_ops() -> Ops:
    import numpy as np

    return Ops(np.sin, np.cos, np.sqrt, name="numpy", exp=np.exp, log=np.log)


def ops_for(sample: Scalar) -> Ops:
    """Pick the backend for a sample value (a joint coordinate)."""
    module = type(sample).__module__
    if module.startswith("casadi"):
        import casadi

        return Ops(casadi.sin, casadi.cos, casadi.sqrt, name="casadi", exp=casadi.exp, log=casadi.log)
    if module.startswith("pyomo"):
        import pyomo.core as pyo

        return Ops(pyo.sin, pyo.cos, pyo.sqrt, name="pyomo", exp=pyo.exp, log=pyo.log)
    if is_number(sample):
        return Ops(math.sin, math.cos, math.sqrt, name="math", exp=math.exp, log=math.log)
    return numpy_ops()
