"""Structural fingerprints of Pyomo expressions: equal fingerprint => identical CasADi function.

A fingerprint hashes node types, constants, function names and leaves,
bottom-up and memoized per object, so that the rows of every interior node
of a phase hash alike and only one of them needs translating.  It also
records which leaf sites (nodes) and which design variables an expression
touches, for grouping.  A subject parameter (a fixed variable of
``CompiledPhase.parameters``) hashes as its index, not its value, so the
fingerprints of every subject are the same.  Walking Pyomo in Python costs a microsecond or two
per node, an order of magnitude less than building CasADi SX nodes from Python.

Orientation.  The oracle feeds a group's local inputs in the order of its
*sorted* sites, so two expressions may share a class only if their leaves
sit at the same rank in their own sorted site tuples.  A leaf is therefore
hashed by its position within its site *and* by the rank of that site among
the sites of the expression being fingerprinted.  Ranks depend on the whole
expression, which a bottom-up memo cannot know, so the walk has two passes:

* the *local* pass (memoized per node) hashes a leaf by its position only and
  collects the sites each sub-expression touches;
* the *ranked* pass, run only for expressions that touch two or more sites,
  re-hashes the tree with each single-site sub-tree folded in as
  ``(rank of its site, its local hash)``: within one site, positions are
  already canonical, so this is exact, and only multi-site nodes are revisited.

``q(k) - q(mid)`` for k before and after ``mid`` then hash differently
(the leaf of ``mid`` has rank 1 in one and rank 0 in the other), which is the
orientation bug the property tests in ``tests/test_oracle_properties.py`` pin down.

Exact, not probable.  A fingerprint is an *interned* id, not a hash: every
distinct ``(tag, children's ids...)`` tuple gets the next integer of one table
per walk, and a dictionary compares keys by equality, so two fingerprints are
equal only if the structures are.  Python's ``hash`` would not do: ``hash(-1.0)
== hash(-2.0)``, so rows ``-1 * q(k)`` and ``-2 * q(k)`` shared a class and the
second was evaluated with the first's constant (``tests/test_oracle_properties.py``).
Ids are per walk and per process; nothing stores them.
"""

from __future__ import annotations

import math
from typing import Any

from pyomo.core.expr.numvalue import native_numeric_types

_EMPTY: frozenset = frozenset()

Fingerprint = tuple[int, frozenset, frozenset]  # (interned id, sites touched, design-variable indices touched)


class Fingerprinter:
    def __init__(self, leaves: dict[int, tuple[Any, int]], variables: dict[int, int], site_order=None,
                 parameters: dict[int, int] | None = None):
        self._leaves = leaves  # id(leaf Expression) -> (site, position)
        self._vars = variables  # id(VarData) -> design-vector index
        self._params = parameters or {}  # id(fixed VarData) -> subject-parameter index: hashed by index, not value
        self._site_order = site_order or (lambda site: site)  # the sort key groups use for their sites
        self._memo: dict[int, Fingerprint] = {}
        self._alive: list[Any] = []  # keep visited nodes alive: the memo is keyed by id()
        self._ids: dict[tuple, int] = {}  # structure -> interned id (see module docstring)
        self._constants: dict[float, int] = {}  # nonzero constant -> its id, a shortcut of _constant

    def _intern(self, key: tuple) -> int:
        """The id of ``key``'s structure: equal ids if and only if equal keys."""
        ids = self._ids
        found = ids.get(key)
        if found is None:
            found = ids[key] = len(ids)
        return found

    def _constant(self, number) -> int:
        """The id of a constant, exact to the bit (``0.0 == -0.0`` as keys, so the sign of zero is kept)."""
        if number:  # not zero (NaN is true, and never equal to itself: a NaN gets a new id)
            found = self._constants.get(number)
            if found is None:
                found = self._constants[number] = self._intern(("c", float(number)))
            return found
        number = float(number)
        return self._intern(("c", number, math.copysign(1.0, number)))

    def __call__(self, expr: Any) -> Fingerprint:
        """(orientation-safe hash, sites touched, design-variable indices touched)."""
        digest, sites, variables = self._visit(expr)
        if len(sites) < 2:
            return digest, sites, variables
        rank = {site: r for r, site in enumerate(sorted(sites, key=self._site_order))}
        return self._ranked(expr, rank, {}), sites, variables

    # ------------------------------------------------------------ local pass
    def _visit(self, node: Any) -> Fingerprint:
        """The local fingerprint of ``node``, memoized.  The hot path of the oracle's setup (350 000 nodes on the
        40-DOF probe): one function per node, the common cases (memo hit, leaf, two-argument node) first."""
        if type(node) in native_numeric_types:
            return (self._constant(node), _EMPTY, _EMPTY)
        key = id(node)
        memo = self._memo
        hit = memo.get(key)
        if hit is not None:
            return hit
        leaf = self._leaves.get(key)
        if leaf is not None:
            result = (self._intern(("L", leaf[1])), frozenset((leaf[0],)), _EMPTY)
        else:
            kind = _KINDS.get(type(node)) or _classify(node)
            if kind is _NAMED:
                result = self._visit(node.expr)
            elif kind is _VARIABLE:
                result = self._variable(node)
            elif kind is _OTHER or not node.is_potentially_variable():
                from pyomo.core import value

                result = (self._constant(value(node)), _EMPTY, _EMPTY)
            else:
                tag = node.getname() if kind is _UNARY else kind
                visit, ids = self._visit, self._ids
                args = node.args
                if len(args) == 2:  # most nodes: products, divisions, powers, two-term sums
                    a, b = visit(args[0]), visit(args[1])
                    sa, sb, va, vb = a[1], b[1], a[2], b[2]
                    structure = (tag, a[0], b[0])  # self._intern, inlined: the hot path
                    found = ids.get(structure)
                    if found is None:
                        found = ids[structure] = len(ids)
                    result = (found,
                              sa if not sb or sa is sb else (sb if not sa else _union2(sa, sb)),
                              va if not vb else (vb if not va else _union2(va, vb)))
                elif len(args) == 1:  # negations, unary functions
                    a = visit(args[0])
                    result = (self._intern((tag, a[0])), a[1], a[2])
                else:
                    parts = [visit(arg) for arg in args]
                    result = (self._intern((tag, *[p[0] for p in parts])), _union([p[1] for p in parts]),
                              _union([p[2] for p in parts]))
        memo[key] = result
        self._alive.append(node)
        return result

    def _variable(self, node: Any) -> Fingerprint:
        param = self._params.get(id(node))
        if param is not None:  # every subject hashes alike: the value is an input of the oracle
            return (self._intern(("P", param)), _EMPTY, _EMPTY)
        if node.fixed:
            return (self._constant(node.value), _EMPTY, _EMPTY)
        index = self._vars[id(node)]
        return (self._intern(("X", index)), _EMPTY, frozenset((index,)))

    # ----------------------------------------------------------- ranked pass
    def _ranked(self, node: Any, rank: dict, memo: dict[int, int]) -> int:
        """Id of ``node`` with every site replaced by its rank (see module docstring)."""
        if type(node) in native_numeric_types:
            return self._visit(node)[0]
        local, sites, _ = self._visit(node)
        if len(sites) == 0:
            return local
        if len(sites) == 1:
            (site,) = sites
            return self._intern(("R", rank[site], local))
        key = id(node)
        hit = memo.get(key)
        if hit is not None:
            return hit
        if node.is_named_expression_type():
            digest = self._ranked(node.expr, rank, memo)
        else:
            digest = self._intern((_tag(node), *(self._ranked(a, rank, memo) for a in node.args)))
        memo[key] = digest
        return digest


def _tag(node: Any) -> str:
    """Node type, with the function name for unary functions (sin and cos differ)."""
    name = type(node).__name__
    return node.getname() if name.endswith("UnaryFunctionExpression") else name


# What a node is, by its class (Pyomo answers these per class): a variable, a named Expression, not an
# expression at all (a Param, a constant), a unary function (tagged per node by its function's name), or
# another expression node, tagged by its class name (the value stored).  Looked up once per class.
_VARIABLE, _NAMED, _OTHER, _UNARY = object(), object(), object(), object()
_KINDS: dict[type, Any] = {}


def _classify(node: Any) -> Any:
    cls = type(node)
    if node.is_variable_type():
        kind = _VARIABLE
    elif node.is_named_expression_type():
        kind = _NAMED
    elif not node.is_expression_type():
        kind = _OTHER
    elif cls.__name__.endswith("UnaryFunctionExpression"):
        kind = _UNARY
    else:
        kind = cls.__name__
    _KINDS[cls] = kind
    return kind


def _union2(a: frozenset, b: frozenset) -> frozenset:
    """``_union([a, b])`` without the lists."""
    if not b:
        return a if a else _EMPTY
    if not a or a == b:
        return b
    return a | b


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
