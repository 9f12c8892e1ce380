"""``--set KEY=VALUE``: change any spec value from the command line before validation.

KEY is a dotted path (``phases.lift.nodes``, ``phases.lift.costs[0].weight``,
``solver.options.max_iter``); VALUE is parsed as YAML (``80``, ``'10 deg'``,
``[1, 2]``, ``{lower: 1 s, upper: 2 s}``).  A bad key is reported like a spec error.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Sequence
from typing import Any

from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.yamlio import PathKey, SourceMap, YamlError, read_yaml_text

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def parse_key(key: str) -> PathKey:
    parts: list[str | int] = []
    pos = 0
    for m in _PART.finditer(key):
        if m.start() != pos and key[pos:m.start()] != ".":
            raise ValueError(f"cannot read key {key!r}")
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if pos != len(key) or not parts:
        raise ValueError(f"cannot read key {key!r}; write it as dotted names with [index] for lists")
    return tuple(parts)


def apply_overrides(raw: dict, overrides: Sequence[str], smap: SourceMap) -> tuple[dict, list[Diagnostic]]:
    """A copy of ``raw`` with the overrides applied, and diagnostics for the ones that cannot be."""
    if not overrides:
        return raw, []
    data = copy.deepcopy(raw)
    problems: list[Diagnostic] = []
    for text in overrides:
        origin = f"--set {text}"
        if "=" not in text:
            problems.append(Diagnostic(origin, None, None, (), "expected KEY=VALUE", "for example --set phases.lift.nodes=80"))
            continue
        key, value_text = text.split("=", 1)
        try:
            path = parse_key(key.strip())
            value, _ = read_yaml_text(value_text, origin)
        except ValueError as exc:
            problems.append(Diagnostic(origin, None, None, (), str(exc), "for example --set phases.lift.costs[0].weight=2"))
            continue
        except YamlError as exc:
            problems += exc.diagnostics
            continue
        error = _assign(data, path, value)
        if error:
            problems.append(Diagnostic(origin, None, None, path, error[0], error[1]))
        else:
            smap.origins[path] = origin
    return data, problems


def _assign(data: Any, path: PathKey, value: Any) -> tuple[str, str] | None:
    from motionspec.registry.suggest import did_you_mean

    node = data
    for depth, part in enumerate(path[:-1]):
        if isinstance(part, int):
            if not isinstance(node, list) or not 0 <= part < len(node):
                return (f"no list item [{part}] at {_dotted(path[:depth])}", "check the index (counting from 0)")
            node = node[part]
        else:
            if not isinstance(node, dict):
                return (f"{_dotted(path[:depth]) or 'the spec'} is not a mapping", "")
            if part not in node:
                node[part] = {}
            node = node[part]
    last = path[-1]
    if isinstance(last, int):
        if not isinstance(node, list) or not 0 <= last < len(node):
            return (f"no list item [{last}] at {_dotted(path[:-1])}", "check the index (counting from 0)")
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        return (f"{_dotted(path[:-1])} is not a mapping", did_you_mean(str(last), [], "key"))
    return None


def _dotted(path: PathKey) -> str:
    from motionspec.spec.diagnostics import format_path

    return format_path(path)
