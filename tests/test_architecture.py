"""The architecture as documented: the layer order, one writer per output format, no unused dependency.

``tests/test_layering.py`` proves the package import graph has no cycle; this
file holds the code to the order ``docs/architecture.md`` ("Layers") states,
so the page stays true when a module moves.  It also checks that every CSV and
JSON file is written by ``motionspec.results.io`` (atomic, strict JSON) and that
``pyproject.toml`` declares no runtime dependency the package never imports.
"""

from __future__ import annotations

import ast
import json
import math
import os
import re
import tomllib

import numpy as np
import pytest

from test_layering import PACKAGE, _imports, _module_name, import_graph

ROOT = PACKAGE.parent
DOC = ROOT / "docs" / "architecture.md"


def documented_layers() -> dict[str, int]:
    """Unit -> its line in the numbered list of the "Layers" section (1 = lowest)."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    ranks = {}
    for line in section.splitlines():
        match = re.match(r"(\d+)\. (.*)", line)
        if match:
            names = re.findall(r"`([a-z_]+)`", match.group(2).split(" — ")[0])
            for name in names:
                ranks[f"motionspec.{name}"] = int(match.group(1))
    return ranks


def test_every_unit_is_in_the_documented_layer_order():
    ranks = documented_layers()
    missing = sorted(set(import_graph().nodes) - set(ranks) - {"motionspec"})
    assert not missing, f"docs/architecture.md, 'Layers', does not place: {missing}"


def test_every_import_goes_to_a_lower_layer():
    """A unit imports only units on lines above its own (function-level imports included)."""
    ranks = documented_layers()
    graph = import_graph()
    wrong = [f"{a} (layer {ranks[a]}) -> {b} (layer {ranks[b]}): {', '.join(sorted(graph.edges[a, b]['files']))}"
             for a, b in graph.edges if ranks.get(b, 0) >= ranks.get(a, 0)]
    assert not wrong, "imports against docs/architecture.md's layer order:\n" + "\n".join(wrong)


# ------------------------------------------------------------------ one writer per format
WRITER = PACKAGE / "results" / "io.py"
FILE_WRITERS = {"write_text", "write_bytes", "savetxt", "writer", "DictWriter", "dump"}  # dump: json.dump to a file


def _calls(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            yield node.lineno, node.func.attr, ast.unparse(node.func.value)


def test_every_csv_and_json_file_is_written_by_results_io():
    """No module but ``results/io.py`` writes a file with Path.write_text, np.savetxt, csv writers or json.dump."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == WRITER:
            continue
        for line, attr, owner in _calls(ast.parse(path.read_text(encoding="utf-8"))):
            if attr in FILE_WRITERS and not (attr == "writer" and owner != "csv") and not (
                    attr == "dump" and owner != "json"):
                found.append(f"{path.relative_to(ROOT)}:{line}: {owner}.{attr}()")
    assert not found, "write files through motionspec.results.io instead:\n" + "\n".join(found)


def test_json_is_strict_and_written_atomically(tmp_path):
    from motionspec.results.io import write_json

    target = tmp_path / "out.json"
    target.write_text("old\n")
    write_json(target, {"a": float("nan"), "b": [np.float64(1.5), float("inf")], "c": np.arange(2)})
    assert json.loads(target.read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON")) == {
        "a": None, "b": [1.5, None], "c": [0, 1]}
    with pytest.raises(TypeError):
        write_json(target, {"x": object()})
    assert json.loads(target.read_text())["b"] == [1.5, None], "a failed write must leave the previous file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"], "no temporary file may be left behind"


def test_csv_cells_round_trip_and_are_quoted_only_when_needed(tmp_path):
    import csv

    from motionspec.results.io import write_columns, write_csv

    values = [0.1, -0.0, 1e-300, math.pi, float("nan")]
    write_columns(tmp_path / "t.csv", {"time": np.array(values), "q.knee": np.ones(5)})
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == "time,q.knee" and lines[1] == "0.10000000000000001,1" and lines[2] == "-0,1"
    assert [float(line.split(",")[0]) for line in lines[1:5]] == values[:4]  # bit for bit
    assert lines[5] == "nan,1"
    write_csv(tmp_path / "c.csv", ["term", "row"], [["a", 'q(k, "spine")'], ["b", None]], comments=["made by a test"])
    text = (tmp_path / "c.csv").read_text()
    assert text.splitlines()[:2] == ["# made by a test", "term,row"]
    assert list(csv.reader(text.splitlines()[1:])) == [["term", "row"], ["a", 'q(k, "spine")'], ["b", ""]]


def test_a_failed_csv_write_leaves_the_old_file(tmp_path, monkeypatch):
    from motionspec.results import io

    target = tmp_path / "sweep.csv"
    target.write_text("case\nold\n")

    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(OSError):
        io.write_csv(target, ["case"], [["new"]])
    assert target.read_text() == "case\nold\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.csv"]


# ---------------------------------------------------------------------------- dependencies
IMPORT_NAMES = {"cyipopt-wheels": "cyipopt", "ruamel.yaml": "ruamel"}  # distribution -> top-level import


def _distribution(requirement: str) -> str:
    return re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0].strip()


def test_every_runtime_dependency_is_imported():
    """A dependency nothing imports only slows installs (``trimesh`` was one); add it with the code that uses it."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    imported = set()
    for path in PACKAGE.rglob("*.py"):
        module = _module_name(path)
        package = module if path.name == "__init__.py" else module.rpartition(".")[0]
        imported |= {name.split(".")[0] for name in _imports(ast.parse(path.read_text(encoding="utf-8")), package)}
    unused = [req for req in project["dependencies"]
              if IMPORT_NAMES.get(_distribution(req), _distribution(req)).split(".")[0].replace("-", "_")
              not in imported]
    assert not unused, f"declared in pyproject.toml but never imported by motionspec: {unused}"
