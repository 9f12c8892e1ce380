"""Layering you can see: the package-level import graph of ``motionspec`` has no cycle.

Every ``import`` counts, at module level or inside a function (a deferred
import is still a dependency); only ``if TYPE_CHECKING:`` blocks, which never
run, are left out.  A unit is a top-level module or sub-package
(``motionspec.spec``, ``motionspec.pipeline``).  Builtin plugins import only
the public plugin API, like a third party.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

PACKAGE = Path(__file__).resolve().parents[1] / "motionspec"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _unit(module: str) -> str:
    return ".".join(module.split(".")[:2])


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST, package: str):
    """Absolute names imported anywhere in ``tree``, skipping TYPE_CHECKING blocks."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            yield from (name for child in node.orelse for name in _imports(child, package))
            continue
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                yield ".".join(base + ([node.module] if node.module else []))
            elif node.module:
                yield node.module
        yield from _imports(node, package)


def import_graph() -> nx.DiGraph:
    graph = nx.DiGraph()
    for path in PACKAGE.rglob("*.py"):
        module = _module_name(path)
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        source = _unit(module)
        graph.add_node(source)
        for name in _imports(ast.parse(path.read_text(encoding="utf-8")), package):
            if not name.startswith("motionspec.") and name != "motionspec":
                continue
            target = _unit(name)
            if target not in (source, "motionspec"):
                graph.add_edge(source, target)
                graph.edges[source, target].setdefault("files", set()).add(str(path.relative_to(PACKAGE.parent)))
    return graph


def test_package_import_graph_is_acyclic():
    graph = import_graph()
    cycles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    detail = []
    for component in cycles:
        for a, b in graph.subgraph(component).edges:
            detail.append(f"{a} -> {b} ({', '.join(sorted(graph.edges[a, b]['files']))})")
    assert not cycles, "import cycles between units:\n" + "\n".join(detail)


def test_spec_layer_imports_no_numerics_backend():
    """The spec layer never imports Pyomo, CasADi or cyipopt (it must stay fast and solver-free)."""
    heavy = ("pyomo", "casadi", "cyipopt")
    offenders = []
    for path in (PACKAGE / "spec").rglob("*.py"):
        module = _module_name(path)
        for name in _imports(ast.parse(path.read_text(encoding="utf-8")), module.rpartition(".")[0]):
            if name.split(".")[0] in heavy:
                offenders.append(f"{path.name}: {name}")
    assert not offenders, offenders
