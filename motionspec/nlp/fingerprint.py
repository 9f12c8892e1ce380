"""Structural fingerprints of Pyomo expressions: equal fingerprint => identical CasADi function.

A fingerprint hashes node types, constants, function names and leaves (by
their position within their node, not their identity), bottom-up, memoized
per object — so the rows of every interior node of a phase hash alike and
only one of them needs translating.  It also records which leaf sites
(nodes) and which design variables an expression touches, for grouping.
Walking Pyomo in Python costs a microsecond or two per node, an order of
magnitude less than building CasADi SX nodes from Python.
"""

from __future__ import annotations

from typing import Any

from pyomo.core.expr.numvalue import native_numeric_types

_EMPTY: frozenset = frozenset()


class Fingerprinter:
    def __init__(self, leaves: dict[int, tuple[Any, int]], variables: dict[int, int]):
        self._leaves = leaves  # id(leaf Expression) -> (site, position)
        self._vars = variables  # id(VarData) -> design-vector index
        self._memo: dict[int, tuple[int, frozenset, frozenset]] = {}
        self._alive: list[Any] = []  # keep visited nodes alive: the memo is keyed by id()

    def __call__(self, expr: Any) -> tuple[int, frozenset, frozenset]:
        """(hash, sites touched, design-variable indices touched)."""
        return self._visit(expr)

    def _visit(self, node: Any) -> tuple[int, frozenset, frozenset]:
        if type(node) in native_numeric_types:
            return (hash(("c", float(node))), _EMPTY, _EMPTY)
        key = id(node)
        hit = self._memo.get(key)
        if hit is not None:
            return hit
        leaf = self._leaves.get(key)
        if leaf is not None:
            result = (hash(("L", leaf[1])), frozenset((leaf[0],)), _EMPTY)
        else:
            result = self._compose(node)
        self._memo[key] = result
        self._alive.append(node)
        return result

    def _compose(self, node: Any) -> tuple[int, frozenset, frozenset]:
        if node.is_variable_type():
            if node.fixed:
                return (hash(("c", float(node.value))), _EMPTY, _EMPTY)
            index = self._vars[id(node)]
            return (hash(("X", index)), _EMPTY, frozenset((index,)))
        if node.is_named_expression_type():
            return self._visit(node.expr)
        if not node.is_expression_type() or not node.is_potentially_variable():
            from pyomo.environ import value

            return (hash(("c", float(value(node)))), _EMPTY, _EMPTY)
        parts = [self._visit(a) for a in node.args]
        name = type(node).__name__
        tag = node.getname() if name.endswith("UnaryFunctionExpression") else name
        digest = hash((tag, *(p[0] for p in parts)))
        sites = _union([p[1] for p in parts])
        variables = _union([p[2] for p in parts])
        return (digest, sites, variables)


def _union(sets: list[frozenset]) -> frozenset:
    non_empty = [s for s in sets if s]
    if not non_empty:
        return _EMPTY
    if len(non_empty) == 1:
        return non_empty[0]
    first = non_empty[0]
    if all(s == first for s in non_empty[1:]):
        return first
    return frozenset().union(*non_empty)
