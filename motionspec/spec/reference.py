"""The spec reference (docs/spec-reference.md), generated from the JSON Schema."""

from __future__ import annotations

from typing import Any

HEADER = """# Spec reference

Generated from the JSON Schema by `motionspec schema --markdown --builtin`; do not edit by hand
(`tests/test_generated_docs.py` fails when it is out of date). Quantities accept a number in SI
units or a string with units (`10 deg`, `175 cm`, `1.2 s`), or an expression of the subject's
landmarks and the spec's `quantities` (`0.274 stature`, `toe_x + 8 cm`; docs/subjects.md).
Unknown keys are errors everywhere.
"""


def _type(prop: dict[str, Any]) -> str:
    if "$ref" in prop:
        name = prop["$ref"].rsplit("/", 1)[1]
        return f"[{name}](#{name.lower()})"
    if "const" in prop:
        return f"`{prop['const']!r}`"
    if "enum" in prop:
        return " \\| ".join(f"`{v!r}`" for v in prop["enum"])
    for key in ("anyOf", "oneOf"):
        if key in prop:
            members = prop[key]
            kinds = {m.get("type") for m in members}
            if {"number", "string"} <= kinds and any("pattern" in m for m in members):
                return "quantity"
            return " \\| ".join(dict.fromkeys(_type(p) for p in members))
    kind = prop.get("type")
    if kind == "array":
        if "prefixItems" in prop:
            return "[" + ", ".join(_type(p) for p in prop["prefixItems"]) + "]"
        return f"list of {_type(prop.get('items', {}))}"
    if kind == "object":
        extra = prop.get("additionalProperties")
        return f"mapping to {_type(extra)}" if isinstance(extra, dict) else "mapping"
    return str(kind or "any")


def _default(prop: dict[str, Any], required: bool) -> str:
    if required:
        return "**required**"
    if "default" in prop:
        return f"`{prop['default']!r}`"
    return ""


def _section(name: str, schema: dict[str, Any]) -> list[str]:
    lines = [f"## {name}", ""]
    if schema.get("description"):
        lines += [schema["description"].strip(), ""]
    props = schema.get("properties", {})
    if not props:
        return lines
    required = set(schema.get("required", []))
    lines += ["| key | type | default | description |", "| --- | --- | --- | --- |"]
    for key, prop in props.items():
        description = " ".join(prop.get("description", "").split())
        lines.append(f"| `{key}` | {_type(prop)} | {_default(prop, key in required)} | {description} |")
    lines.append("")
    return lines


def markdown(schema: dict[str, Any]) -> str:
    defs = schema.get("$defs", {})
    lines = HEADER.splitlines() + [""]
    lines += _section("TaskSpec", {k: v for k, v in schema.items() if k != "$defs"})
    plugin_defs = sorted(n for n in defs if n.startswith(("Cost_", "Constraint_")))
    others = sorted(n for n in defs if n not in plugin_defs)
    for name in others:
        lines += _section(name, defs[name])
    for name in plugin_defs:
        lines += _section(name, defs[name])
    return "\n".join(lines).rstrip() + "\n"
