"""Mutation fuzzing of the bundled specs through ``motionspec check``: a broken spec is exit 1, never exit 70.

Each mutant is a bundled spec with one or two values replaced (by a list, a
mapping, an empty or arbitrary string, None, a negative or huge number), a
key deleted or a key renamed.  It is written as JSON (a subset of YAML, so
positions are still reported) and checked in-process through the CLI.  The
seed is fixed, so a failure names a mutant that can be replayed.
"""

from __future__ import annotations

import copy
import json
import random
from pathlib import Path

import pytest
from typer.testing import CliRunner

from conftest import SPECS

VALUES = ([], [1, "x"], {}, {"x": 1}, "", None, "text", "-1 m", "10 deg", -1, -1.5e9, 1e308, 0, True, 2**63)
SEED = 20240611


def _paths(node, prefix: tuple = ()):
    """Every key/index path of a document, in document order."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*prefix, key)
            yield from _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield (*prefix, i)
            yield from _paths(value, (*prefix, i))


def _parent(doc, path: tuple):
    for part in path[:-1]:
        doc = doc[part]
    return doc


def mutate(doc, rng: random.Random, values=VALUES) -> tuple[dict, str]:
    """A copy of ``doc`` with one random mutation (a value from ``values``, a deleted or a renamed key),
    and what was done (to replay a failure)."""
    doc = copy.deepcopy(doc)
    path = rng.choice(list(_paths(doc)))
    parent, key = _parent(doc, path), path[-1]
    operation = rng.choice(("replace", "replace", "replace", "delete", "rename"))
    if operation == "delete":
        del parent[key]
        return doc, f"delete {path}"
    if operation == "rename" and isinstance(parent, dict):
        parent[f"{key}_x" if rng.random() < 0.5 else str(key)[:-1]] = parent.pop(key)
        return doc, f"rename {path}"
    value = copy.deepcopy(rng.choice(values))
    parent[key] = value
    return doc, f"{path} = {value!r}"


def mutants(spec: Path, count: int, seed: int, values=VALUES):
    """``count`` mutants of ``spec`` (a quarter with two mutations), reproducible from ``seed``."""
    from motionspec.spec.yamlio import read_yaml_file

    raw, _ = read_yaml_file(spec)
    rng = random.Random(seed)
    for _ in range(count):
        doc, what = mutate(raw, rng, values)
        if rng.random() < 0.25:
            doc, more = mutate(doc, rng, values)
            what += f"; {more}"
        yield doc, what


def check_exit(doc, tmp_path: Path, runner: CliRunner) -> tuple[int, str]:
    from motionspec.cli.app import app

    path = tmp_path / "mutant.yaml"
    path.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    result = runner.invoke(app, ["check", str(path)])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    return (70 if crashed else result.exit_code), result.output


@pytest.mark.parametrize("spec, count", [("lift_2d.yaml", 200), ("box_delivery_2d.yaml", 100)])
def test_mutants_of_bundled_specs_never_crash_check(spec, count, tmp_path):
    runner = CliRunner()
    bad = []
    for doc, what in mutants(SPECS / spec, count, SEED):
        code, output = check_exit(doc, tmp_path, runner)
        if code not in (0, 1) or "Traceback" in output or "internal error" in output:
            bad.append(f"exit {code} for {what}: {output.strip().splitlines()[-1:]}")
    assert not bad, f"{len(bad)} of {count} mutants of {spec}:\n" + "\n".join(bad)


def _set(path: tuple, value):
    def apply(doc):
        _parent(doc, path)[path[-1]] = value
    return apply


# The mutations that ended in exit 70 before (issue 8, section 2), kept as fixed cases.
KNOWN = {
    "constraint_name_list": _set(("phases", "lift", "constraints", 2, "name"), [1, "a"]),
    "constraint_name_mapping": _set(("phases", "lift", "constraints", 2, "name"), {"x": 1}),
    "constraint_name_empty_list": _set(("phases", "lift", "constraints", 2, "name"), []),
    "constraint_name_empty": _set(("phases", "lift", "constraints", 2, "name"), ""),
    "cost_name_list": _set(("phases", "lift", "costs", 0, "name"), ["torque_squared"]),
    "cost_name_mapping": _set(("phases", "lift", "costs", 0, "name"), {}),
    "graph_edges_true": lambda doc: doc.__setitem__("graph", {"edges": True}),
    "graph_timeline_number": lambda doc: doc.__setitem__("graph", {"timeline": 1e300}),
    "load_depth_huge": _set(("load", "depth"), 1e308),
    "nodes_huge": _set(("phases", "lift", "nodes"), 2**63),
}


@pytest.mark.parametrize("case", sorted(KNOWN))
def test_known_crashing_mutants_are_spec_errors(case, tmp_path):
    from motionspec.spec.yamlio import read_yaml_file

    doc, _ = read_yaml_file(SPECS / "lift_2d.yaml")
    KNOWN[case](doc)
    code, output = check_exit(doc, tmp_path, CliRunner())
    assert code == 1, output
    assert "mutant.yaml:" in output and "internal error" not in output
