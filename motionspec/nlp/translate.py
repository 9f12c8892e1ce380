"""Memoizing translation of Pyomo expressions into CasADi SX.

Every visited Pyomo node is kept alive in ``self._alive`` for the
translator's lifetime: the memo is keyed by ``id()``, and an expression built
on the fly (a constraint body) could otherwise be freed and its id reused by
a different node — the probe's silent wrong-translation bug.  Named
``Expression`` components translate once however often they are referenced,
which is what keeps the graph linear in the model size.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
from pyomo.core.expr.numvalue import native_numeric_types

_UNARY = {
    "sin": ca.sin, "cos": ca.cos, "tan": ca.tan, "asin": ca.asin, "acos": ca.acos, "atan": ca.atan,
    "exp": ca.exp, "log": ca.log, "log10": ca.log10, "sqrt": ca.sqrt, "sinh": ca.sinh, "cosh": ca.cosh,
    "tanh": ca.tanh, "asinh": ca.asinh, "acosh": ca.acosh, "atanh": ca.atanh, "ceil": ca.ceil, "floor": ca.floor,
}


# The same functions as CasADi operation codes for ``SX.unary``: CasADi's overloaded Python functions and
# operators (``ca.sin(x)``, ``x * y``) resolve their SWIG overloads at every call, ~20 us each on this machine,
# against ~2.5 us for ``SX.unary`` / ``SX.binary`` with the same result (the same instructions, checked by
# ``tests/test_oracle.py``): the translation of the 40-DOF probe's representatives was mostly that resolution.
_UNARY_OP = {
    "sin": ca.OP_SIN, "cos": ca.OP_COS, "tan": ca.OP_TAN, "asin": ca.OP_ASIN, "acos": ca.OP_ACOS,
    "atan": ca.OP_ATAN, "exp": ca.OP_EXP, "log": ca.OP_LOG, "sqrt": ca.OP_SQRT, "sinh": ca.OP_SINH,
    "cosh": ca.OP_COSH, "tanh": ca.OP_TANH, "asinh": ca.OP_ASINH, "acosh": ca.OP_ACOSH, "atanh": ca.OP_ATANH,
    "ceil": ca.OP_CEIL, "floor": ca.OP_FLOOR,
}
_BINARY, _UNARY_SX = ca.SX.binary, ca.SX.unary


def _binary(op: int, a, b, numbers):
    """``a op b`` as the operator gives it: Python arithmetic for two numbers, else CasADi's ``SX.binary``."""
    if type(a) is float and type(b) is float:
        return numbers(a, b)
    return _BINARY(op, a, b)


class TranslationError(TypeError):
    pass


class PyomoToCasadi:
    """Translate Pyomo expressions; Vars and designated leaf Expressions map to given SX symbols."""

    def __init__(self, symbols: dict[int, Any]):
        self._symbols = dict(symbols)  # id(VarData or leaf ExpressionData) -> SX
        self._memo: dict[int, Any] = {}
        self._alive: list[Any] = []

    def __call__(self, expr: Any):
        return self._visit(expr)

    def _visit(self, node: Any):
        if type(node) in native_numeric_types:
            return float(node)
        key = id(node)
        sym = self._symbols.get(key)
        if sym is not None:
            return sym
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        result = self._translate(node)
        self._memo[key] = result
        self._alive.append(node)
        return result

    def _translate(self, node: Any):
        if node.is_variable_type():
            if node.fixed:
                return float(node.value)
            raise TranslationError(f"variable {node.name} has no symbol (not a design variable of this model)")
        if node.is_named_expression_type():
            return self._visit(node.expr)
        if not node.is_expression_type():
            return float(node.value) if hasattr(node, "value") else float(node)  # Param, constants
        if not node.is_potentially_variable():
            from pyomo.core import value

            return float(value(node))
        name = type(node).__name__
        args = [self._visit(a) for a in node.args]
        if name in ("SumExpression", "LinearExpression", "NPV_SumExpression"):
            total = args[0]
            for a in args[1:]:
                total = _binary(ca.OP_ADD, total, a, float.__add__)
            return total
        if name in ("ProductExpression", "MonomialTermExpression", "NPV_ProductExpression"):
            return _binary(ca.OP_MUL, args[0], args[1], float.__mul__)
        if name in ("DivisionExpression", "NPV_DivisionExpression"):
            return _binary(ca.OP_DIV, args[0], args[1], float.__truediv__)
        if name in ("PowExpression", "NPV_PowExpression"):
            return _binary(ca.OP_POW, args[0], args[1], float.__pow__)
        if name in ("NegationExpression", "NPV_NegationExpression"):
            return -args[0]
        if name in ("UnaryFunctionExpression", "NPV_UnaryFunctionExpression"):
            fn = _UNARY.get(node.getname())
            if fn is None:
                raise TranslationError(f"unsupported function {node.getname()!r}")
            op = _UNARY_OP.get(node.getname())
            if op is None or type(args[0]) is float:  # log10 has no operation code; numbers stay numbers
                return fn(args[0])
            return _UNARY_SX(op, args[0])
        if name in ("AbsExpression", "NPV_AbsExpression"):
            return ca.fabs(args[0]) if type(args[0]) is float else _UNARY_SX(ca.OP_FABS, args[0])
        raise TranslationError(f"cannot translate Pyomo node {name}")


class SquareLifting(PyomoToCasadi):
    """Translate objective pieces with every square lifted out: ``x * x`` (one Pyomo node twice) or ``x ** 2``
    becomes ``u_k * u_k`` with a fresh symbol ``u_k``, and the base ``r_k = x`` is translated apart by ``plain``.

    The objective is then f(z) = F(z, r(z)) with F cheap in u: ``nlp.build`` differentiates F and r apart and
    joins them by the chain rule (``nlp.oracle.GroupClass``, "lifted squares").  The translation of a square's
    base goes through ``plain`` so that it shares its nodes with the rows (a torque in both the cost and the
    torque limits is one SX graph).  Nodes outside any square are translated here.
    """

    def __init__(self, plain: PyomoToCasadi):
        super().__init__(plain._symbols)
        self._plain = plain
        self.residuals: list[Any] = []  # SX r_k(z), one per distinct base
        self.lifted: list[Any] = []  # SX symbols u_k
        self._by_base: dict[int, Any] = {}  # id(base) -> u_k (``plain`` keeps the bases alive)

    def _translate(self, node: Any):
        base = _square_base(node)
        if base is None:
            return super()._translate(node)
        u = self._by_base.get(id(base))
        if u is None:
            u = self._by_base[id(base)] = ca.SX.sym(f"u_{len(self.lifted)}")
            self.residuals.append(self._plain(base))
            self.lifted.append(u)
        return u * u


def _square_base(node: Any):
    """``x`` if the Pyomo node is ``x * x`` (the same node twice) or ``x ** 2`` and depends on variables, else None."""
    if type(node) in native_numeric_types or not node.is_expression_type() or node.is_named_expression_type():
        return None
    if not node.is_potentially_variable():
        return None
    name = type(node).__name__
    if name == "ProductExpression" and node.args[0] is node.args[1]:
        return node.args[0]
    if name == "PowExpression" and type(node.args[1]) in native_numeric_types and node.args[1] == 2:
        return node.args[0]
    return None
