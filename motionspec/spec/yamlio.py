"""Read YAML into plain Python data plus the line and column of every key and value.

The document is *composed* into nodes and converted here, so no Python object
is ever constructed from a tag: only mappings, sequences, strings, numbers,
booleans and nulls come out, and any explicit tag other than the standard
scalar ones is reported as an error.  Positions are 1-based.

Reading is bounded, so a hostile or broken file fails fast with exit 1 and
a message naming the limit: the file's size (2 MB, raised with
``MOTIONSPEC_MAX_SPEC_MB``), the nesting depth (``MAX_DEPTH``, 64) and the
number of values after alias expansion (20 000, raised with
``MOTIONSPEC_MAX_SPEC_NODES``; a 342-byte "billion laughs" alias bomb
expands to 10^9, the bundled delivery spec holds about 640).  An alias or merge key that refers to the node it is part
of is an error, not an endless recursion.
"""

from __future__ import annotations

import math
import os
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
    allow_paths: tuple[str, ...] = ()  # folders outside the spec's own that files it names may be in

    def spec_dir(self) -> str | None:
        """The folder of the spec file (relative paths in the spec are relative to it); None for text."""
        path = Path(self.file)
        return str(path.resolve().parent) if path.is_file() else None

    def path_context(self) -> dict[str, Any]:
        """What ``SpecPath`` validators need (``motionspec.units``): where files may be read from."""
        return {"spec_dir": self.spec_dir(), "allow_paths": self.allow_paths}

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


MAX_DEPTH = 64
DEFAULT_MAX_SPEC_MB = 2.0
DEFAULT_MAX_NODES = 20_000
MAX_SPEC_MB_ENV = "MOTIONSPEC_MAX_SPEC_MB"
MAX_NODES_ENV = "MOTIONSPEC_MAX_SPEC_NODES"


def _env_number(name: str, default: float) -> float:
    """A positive number from the environment variable ``name``, else ``default``."""
    try:
        value = float(os.environ.get(name, ""))
    except ValueError:
        return default
    return value if math.isfinite(value) and value > 0 else default


def max_spec_bytes() -> int:
    """Largest spec file read, in bytes (``MOTIONSPEC_MAX_SPEC_MB``, default 2 MB)."""
    return int(_env_number(MAX_SPEC_MB_ENV, DEFAULT_MAX_SPEC_MB) * 1e6)


def max_nodes() -> int:
    """Most values (mappings, lists, scalars, counted after alias expansion) a spec may hold."""
    return int(_env_number(MAX_NODES_ENV, DEFAULT_MAX_NODES))


class _LimitExceeded(Exception):
    """Conversion stops at once: the document is too big or too deep (aliases included)."""

    def __init__(self, node, message: str, hint: str):
        self.node, self.message, self.hint = node, message, hint


@dataclass
class _Budget:
    """Values left to convert, and the aliased nodes being converted (to detect self-reference)."""

    left: int
    limit: int
    active: set = field(default_factory=set)


def _too_big(file: str, size: int) -> YamlError:
    limit = max_spec_bytes()
    return YamlError([Diagnostic(file, None, None, (), f"the spec is {size / 1e6:.1f} MB, above the "
                                 f"{limit / 1e6:g} MB limit for spec files",
                                 "keep data (corridors, measured motions) in files the spec names; if this spec "
                                 f"really is that large, raise the limit with {MAX_SPEC_MB_ENV}=<megabytes>")])


# Documents parsed in this process: (text, file, limits) -> (data, source map).  A sweep's worker reads
# the same spec (and often the same --set values) for every case, and ruamel's pure-Python parser takes
# ~40 ms for a bundled spec (issue 15).  Callers get deep copies (overrides and the loader change them);
# only documents that parsed are kept, and at most ``PARSED_DOCUMENTS`` of them.
_PARSED: dict[tuple, tuple[Any, SourceMap]] = {}
PARSED_DOCUMENTS = 64
PARSED_MAX_CHARS = 200_000


def read_yaml_text(text: str, file: str) -> tuple[Any, SourceMap]:
    """Parse ``text``; return (data, source map) or raise ``YamlError``."""
    import copy

    key = (text, file, max_spec_bytes(), max_nodes())
    hit = _PARSED.get(key)
    if hit is None:
        hit = _parse_yaml_text(text, file)
        if len(text) <= PARSED_MAX_CHARS:
            if len(_PARSED) >= PARSED_DOCUMENTS:
                _PARSED.pop(next(iter(_PARSED)))  # the oldest
            _PARSED[key] = hit
    return copy.deepcopy(hit)


def _parse_yaml_text(text: str, file: str) -> tuple[Any, SourceMap]:
    from ruamel.yaml import YAML
    from ruamel.yaml.composer import MaxDepthExceededError
    from ruamel.yaml.error import MarkedYAMLError, YAMLError

    if len(text) > max_spec_bytes():
        raise _too_big(file, len(text.encode("utf-8", "surrogatepass")))
    yaml = YAML(typ="safe", pure=True)
    yaml.max_depth = MAX_DEPTH
    smap = SourceMap(file)
    try:
        node = yaml.compose(text)
    except MaxDepthExceededError as exc:
        mark = exc.problem_mark
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (None, None)
        raise YamlError([_depth_error(file, line, col)]) from None
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark is not None else (None, None)
        problem = (exc.problem or exc.context or "malformed YAML").strip()
        raise YamlError([Diagnostic(file, line, col, (), f"malformed YAML: {problem}",
                                    "check indentation, colons and matching brackets/quotes near this line")]) from None
    except YAMLError as exc:
        raise YamlError([Diagnostic(file, None, None, (), f"malformed YAML: {exc}", "")]) from None
    except RecursionError:  # MAX_DEPTH is far below Python's limit; kept as a last guard
        raise YamlError([_depth_error(file, None, None)]) from None
    if node is None:
        return None, smap
    problems: list[Diagnostic] = []
    limit = max_nodes()
    try:
        data = _convert(node, (), smap, problems, _Budget(limit, limit), 0)
    except _LimitExceeded as exc:
        line, col = _pos(exc.node)
        raise YamlError([Diagnostic(file, line, col, (), exc.message, exc.hint)]) from None
    if problems:
        raise YamlError(problems)
    return data, smap


def _depth_error(file: str, line: int | None, col: int | None) -> Diagnostic:
    return Diagnostic(file, line, col, (), f"the spec nests more than {MAX_DEPTH} levels deep",
                      "a spec needs a handful of levels; look for runaway brackets or indentation here")


def _pos(node) -> tuple[int, int]:
    return (node.start_mark.line + 1, node.start_mark.column + 1)


def _tag(node) -> str:
    tag = node.tag
    return getattr(tag, "value", tag) or ""


def _enter(node, budget: _Budget, depth: int) -> None:
    """Count one value against the limits, or stop the conversion."""
    budget.left -= 1
    if budget.left < 0:
        raise _LimitExceeded(node, f"the spec expands to more than {budget.limit} values (YAML aliases '*name' "
                             "count every time they are used)",
                             "an alias bomb or a runaway list? If the spec really is that large, raise the limit "
                             f"with {MAX_NODES_ENV}=<count>")
    if depth > MAX_DEPTH:
        raise _LimitExceeded(node, f"the spec nests more than {MAX_DEPTH} levels deep (aliases included)",
                             "a spec needs a handful of levels; look for an alias used inside its own anchor")


def _convert(node, path: PathKey, smap: SourceMap, problems: list[Diagnostic], budget: _Budget, depth: int) -> Any:
    from ruamel.yaml.nodes import MappingNode, ScalarNode, SequenceNode

    _enter(node, budget, depth)
    if isinstance(node, ScalarNode):
        smap.values[path] = _pos(node)
        return _scalar(node, smap.file, path, problems)
    if id(node) in budget.active:
        raise _LimitExceeded(node, "a YAML alias refers to the mapping or list it is part of (an endless value)",
                             "an anchor '&name' cannot be used ('*name', '<<: *name') inside itself")
    budget.active.add(id(node))
    try:
        smap.values[path] = _pos(node)
        if isinstance(node, MappingNode):
            return _mapping(node, path, smap, problems, budget, depth)
        if isinstance(node, SequenceNode):
            tag = _tag(node)
            if tag and tag not in _ALLOWED_TAGS:
                problems.append(_tag_error(smap.file, node, path, tag))
            return [_convert(item, (*path, i), smap, problems, budget, depth + 1) for i, item in enumerate(node.value)]
        return None
    finally:
        budget.active.discard(id(node))


def _mapping(node, path: PathKey, smap: SourceMap, problems: list[Diagnostic], budget: _Budget, depth: int) -> dict:
    from ruamel.yaml.nodes import ScalarNode

    tag = _tag(node)
    if tag and tag not in _ALLOWED_TAGS:
        problems.append(_tag_error(smap.file, node, path, tag))
    out: dict[str, Any] = {}
    from_merge: set[str] = set()  # keys that came from '<<': an explicit key replaces them (YAML merge rules)
    for key_node, value_node in node.value:
        if not isinstance(key_node, ScalarNode):
            line, col = _pos(key_node)
            problems.append(Diagnostic(smap.file, line, col, path, "a key must be a plain name or number, "
                                       "not a mapping or list", "write the key as text, e.g. 'name:'"))
            continue
        key = _scalar(key_node, smap.file, path, problems)
        if key == "<<":
            merged = _convert(value_node, path, smap, problems, budget, depth + 1)
            for part in merged if isinstance(merged, list) else [merged]:  # '<<: *a' or '<<: [*a, *b]'
                if isinstance(part, dict):
                    for k, v in part.items():
                        if k not in out:
                            out[k] = v
                            from_merge.add(k)
            continue
        if not isinstance(key, str):
            key = str(key)
        child = (*path, key)
        if key in out and key not in from_merge:
            first = smap.keys.get(child, (None, None))
            line, col = _pos(key_node)
            problems.append(Diagnostic(smap.file, line, col, child, f"duplicate key {key!r} (first at line {first[0]})",
                                       "keep one of the two entries"))
        from_merge.discard(key)
        smap.keys[child] = _pos(key_node)
        out[key] = _convert(value_node, child, smap, problems, budget, depth + 1)
    return out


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
    """Read a spec file (at most ``max_spec_bytes()``), turning file-system problems into diagnostics."""
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise YamlError([Diagnostic(name, None, None, (), "file not found",
                                    "check the path; examples to start from are in specs/ "
                                    "('motionspec solve' without a spec solves the bundled 2D lift)")])
    if p.is_dir():
        raise YamlError([Diagnostic(name, None, None, (), "this is a directory, not a spec file",
                                    "pass the path of a .yaml file inside it")])
    limit = max_spec_bytes()
    try:
        if p.is_file() and p.stat().st_size > limit:
            raise _too_big(name, p.stat().st_size)
        with p.open("rb") as f:  # a pipe or device (e.g. /dev/stdin) is read up to the limit too
            data = f.read(limit + 1)
    except OSError as exc:
        raise YamlError([Diagnostic(name, None, None, (), f"cannot read the file: {exc.strerror}", "")]) from None
    if len(data) > limit:
        raise _too_big(name, len(data))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise YamlError([Diagnostic(name, None, None, (), f"not a UTF-8 text file ({exc.reason} at byte {exc.start})",
                                    "save the spec as UTF-8 text")]) from None
    return read_yaml_text(text, name)
