"""Readable listing of a compiled phase: every component, named sub-expressions shown by name.

Pyomo's own ``pprint`` expands named sub-expressions inside larger ones, which
for a dynamics model runs to hundreds of megabytes; this listing keeps the
DAG: each ``Expression`` appears once, referenced by name elsewhere.
"""

from __future__ import annotations

from typing import IO

import pyomo.core as pyo
from pyomo.core.expr.numvalue import native_numeric_types

_BINARY = {"ProductExpression": "*", "MonomialTermExpression": "*", "DivisionExpression": "/",
           "PowExpression": "**"}


def to_text(expr) -> str:
    """One expression as text; named Expressions, Vars and Params by name."""
    if type(expr) in native_numeric_types:
        return repr(float(expr))
    if expr.is_variable_type() or expr.is_named_expression_type() or not expr.is_expression_type():
        return expr.name if hasattr(expr, "name") else repr(expr)
    name = type(expr).__name__.removeprefix("NPV_")
    args = [to_text(a) for a in expr.args]
    if name in ("SumExpression", "LinearExpression"):
        return "(" + " + ".join(args) + ")"
    if name in _BINARY:
        return f"({args[0]} {_BINARY[name]} {args[1]})"
    if name == "NegationExpression":
        return f"-{args[0]}"
    if name == "UnaryFunctionExpression":
        return f"{expr.getname()}({args[0]})"
    if name == "AbsExpression":
        return f"abs({args[0]})"
    return f"{name}({', '.join(args)})"


def describe(model: pyo.ConcreteModel, out: IO[str]) -> None:
    """Write variables (bounds, initial value), expressions, constraints and the objective."""
    for var in model.component_data_objects(pyo.Var, descend_into=True):
        out.write(f"var {var.name} in [{var.lb}, {var.ub}] init {var.value}\n")
    for comp in model.component_objects(pyo.Expression, descend_into=True):
        for data in comp.values():
            out.write(f"expr {data.name} = {to_text(data.expr)}\n")
    for data in model.component_data_objects(pyo.Constraint, active=True, descend_into=True):
        out.write(f"con {data.name}: {data.lower} <= {to_text(data.body)} <= {data.upper}\n")
    for obj in model.component_data_objects(pyo.Objective, active=True):
        out.write(f"minimize {obj.name}: {to_text(obj.expr)}\n")
