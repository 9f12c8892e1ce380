"""Read YAML into plain Python data plus the line and column of every key and value.

The document is *composed* into nodes and converted here, so no Python object
is ever constructed from a tag: only mappings, sequences, strings, numbers,
booleans and nulls come out, and any explicit tag other than the standard
scalar ones is reported as an error.  Positions are 1-based.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from motionspec.spec.diagnostics import Diagnostic

PathKey = tuple[str | int, ...]

_STANDARD = "tag:yaml.org,2002:"
_ALLOWED_TAGS = {f"{_STANDARD}{t}" for t in ("map", "seq", "str", "int", "float", "bool", "null", "timestamp", "merge")}


@dataclass
class SourceMap:
    """Where each path of a document sits in its file."""

    file: str
    values: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    keys: dict[PathKey, tuple[int, int]] = field(default_factory=dict)
    origins: dict[PathKey, str] = field(default_factory=dict)  # values set by --set overrides

    def file_for(self, path: PathKey) -> str:
        """The file a value came from: the spec, or the ``--set`` option that replaced it."""
        for cut in range(len(path), -1, -1):
            if path[:cut] in self.origins:
                return self.origins[path[:cut]]
        return self.file

    def locate(self, path: PathKey, *, key: bool = False) -> tuple[int | None, int | None]:
        """Line and column of ``path`` (its key if ``key``), else of its closest existing ancestor."""
        for cut in range(len(path), -1, -1):
            if path[:cut] in self.origins:
                return (None, None)
        table = self.keys if key else self.values
        if path in table:
            return table[path]
        for cut in range(len(path) - 1, -1, -1):
            prefix = path[:cut]
            if prefix in self.keys:
                return self.keys[prefix]
            if prefix in self.values:
                return self.values[prefix]
        return (None, None)


class YamlError(Exception):
    def __init__(self, diagnostics: list[Diagnostic]):
        self.diagnostics = diagnostics
        super().__init__("; ".join(d.message for d in diagnostics))


def read_yaml_text(text: str, file: str) -> tuple[Any, SourceMap]:
    """Parse ``text``; return (data, source map) or raise ``YamlError``."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import MarkedYAMLError, YAMLError

    yaml = YAML(typ="safe", pure=True)
    smap = SourceMap(file)
    try:
        node = yaml.compose(text)
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (None, None)
        problem = (exc.problem or exc.context or "malformed YAML").strip()
        raise YamlError([Diagnostic(file, line, col, (), f"malformed YAML: {problem}",
                                    "check indentation, colons and matching brackets/quotes near this line")]) from None
    except YAMLError as exc:
        raise YamlError([Diagnostic(file, None, None, (), f"malformed YAML: {exc}", "")]) from None
    if node is None:
        return None, smap
    problems: list[Diagnostic] = []
    data = _convert(node, (), smap, problems)
    if problems:
        raise YamlError(problems)
    return data, smap


def _pos(node) -> tuple[int, int]:
    return (node.start_mark.line + 1, node.start_mark.column + 1)


def _tag(node) -> str:
    tag = node.tag
    return getattr(tag, "value", tag) or ""


def _convert(node, path: PathKey, smap: SourceMap, problems: list[Diagnostic]) -> Any:
    from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

    smap.values[path] = _pos(node)
    tag = _tag(node)
    if isinstance(node, MappingNode):
        if tag and tag not in _ALLOWED_TAGS:
            problems.append(_tag_error(smap.file, node, path, tag))
        out: dict[str, Any] = {}
        for key_node, value_node in node.value:
            key = _scalar(key_node, smap.file, path, problems)
            if key == "<<":
                merged = _convert(value_node, path, smap, problems)
                if isinstance(merged, dict):
                    for k, v in merged.items():
                        out.setdefault(k, v)
                continue
            if not isinstance(key, str):
                key = str(key)
            child = (*path, key)
            if key in out:
                first = smap.keys[child]
                line, col = _pos(key_node)
                problems.append(Diagnostic(smap.file, line, col, child, f"duplicate key {key!r} (first at line {first[0]})",
                                           "keep one of the two entries"))
            smap.keys[child] = _pos(key_node)
            out[key] = _convert(value_node, child, smap, problems)
        return out
    if isinstance(node, SequenceNode):
        if tag and tag not in _ALLOWED_TAGS:
            problems.append(_tag_error(smap.file, node, path, tag))
        return [_convert(item, (*path, i), smap, problems) for i, item in enumerate(node.value)]
    if isinstance(node, ScalarNode):
        return _scalar(node, smap.file, path, problems)
    return None


def _scalar(node, file: str, path: PathKey, problems: list[Diagnostic]) -> Any:
    tag = _tag(node)
    text = node.value
    kind = tag[len(_STANDARD):] if tag in _ALLOWED_TAGS else None
    if kind is None:
        problems.append(_tag_error(file, node, path, tag))
        return text
    try:
        if kind == "null":
            return None
        if kind == "bool":
            return text.lower() == "true"
        if kind == "int":
            cleaned = text.replace("_", "")
            return int(cleaned, 0) if cleaned.lower().startswith(("0x", "0o", "0b")) else int(cleaned)
        if kind == "float":
            lowered = text.lower().replace("_", "")
            if lowered in (".inf", "+.inf"):
                return math.inf
            if lowered == "-.inf":
                return -math.inf
            if lowered == ".nan":
                return math.nan
            return float(lowered)
    except ValueError:
        return text
    return text  # str, timestamp (kept as text), anything else standard


def _tag_error(file: str, node, path: PathKey, tag: str) -> Diagnostic:
    line, col = _pos(node)
    shown = "!!" + tag[len(_STANDARD):] if tag.startswith(_STANDARD) else tag
    return Diagnostic(file, line, col, path, f"YAML tag {shown!r} is not allowed in a spec",
                      "specs hold plain data only; remove the tag (e.g. '!!python/...') and write the value itself")


def read_yaml_file(path: str | Path) -> tuple[Any, SourceMap]:
    """Read a spec file, turning file-system problems into diagnostics."""
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise YamlError([Diagnostic(name, None, None, (), "file not found",
                                    "check the path; specs bundled with motionspec are listed by 'motionspec specs'")])
    if p.is_dir():
        raise YamlError([Diagnostic(name, None, None, (), "this is a directory, not a spec file",
                                    "pass the path of a .yaml file inside it")])
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise YamlError([Diagnostic(name, None, None, (), f"not a UTF-8 text file ({exc.reason} at byte {exc.start})",
                                    "save the spec as UTF-8 text")]) from None
    except OSError as exc:
        raise YamlError([Diagnostic(name, None, None, (), f"cannot read the file: {exc.strerror}", "")]) from None
    return read_yaml_text(text, name)
