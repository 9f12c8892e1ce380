"""Turn pydantic validation errors into located, actionable diagnostics.

Locations are cleaned against the raw data (union tags such as a plugin name
or 'fixed'/'free' are dropped), messages are rephrased where pydantic's are
vague, and unknown keys get the allowed keys and a close match.
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from motionspec.registry.suggest import did_you_mean
from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.yamlio import PathKey, SourceMap


def diagnostics_from_validation(
    exc: ValidationError, raw: Any, smap: SourceMap, model: type[BaseModel], prefix: PathKey = ()
) -> list[Diagnostic]:
    grouped: dict[PathKey, list[tuple[str, str, str]]] = {}
    for err in exc.errors(include_url=False):
        loc = clean_loc(tuple(err["loc"]), raw, keep_missing=err["type"] == "missing")
        message, hint = _message(err, loc, raw, model)
        grouped.setdefault(loc, []).append((message, hint, err["type"], _form(err)))
    out = []
    for loc, items in grouped.items():
        path = (*prefix, *loc)
        message, hint = _merge(items, _value_at(raw, loc))
        key_error = any(kind == "extra_forbidden" for _, _, kind, _ in items)
        line, col = smap.locate(path, key=key_error)
        out.append(Diagnostic(smap.file_for(path), line, col, path, message, hint))
    return out


def _merge(items: list[tuple[str, str, str, str]], value: Any) -> tuple[str, str]:
    """One message for several errors at one place (the members of a union that all failed)."""
    if len(items) == 1:
        return items[0][0], items[0][1]
    forms = list(dict.fromkeys(form for *_, form in items))
    hints = [h for _, h, _, _ in items if h]
    return f"{_shown(value)} is not allowed here: expected {' or '.join(forms)}", hints[0] if hints else ""


def _form(err: dict) -> str:
    """What an error's union member would have accepted, in a few words."""
    kind = err["type"]
    if kind == "literal_error":
        return "one of " + err.get("ctx", {}).get("expected", "the listed values")
    if kind.startswith("float"):
        return "a number"
    if kind.startswith("int"):
        return "an integer"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return "a number " + err["msg"].removeprefix("Input should be ")
    msg = err["msg"].removeprefix("Value error, ")
    return msg[0].lower() + msg[1:] if msg else kind


def clean_loc(loc: PathKey, raw: Any, keep_missing: bool = True) -> PathKey:
    """Drop loc parts that are not keys/indices of the raw data (union tags); keep a final missing key."""
    kept: list[str | int] = []
    node = raw
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(node, dict) and isinstance(part, str) and part in node:
            kept.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            kept.append(part)
            node = node[part]
        elif last and keep_missing and isinstance(node, dict):
            kept.append(part)  # a missing field
        # otherwise: a union tag or a wrapper name; skip it
    return tuple(kept)


def _value_at(raw: Any, loc: PathKey) -> Any:
    node = raw
    for part in loc:
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            return None
    return node


def _message(err: dict, loc: PathKey, raw: Any, model: type[BaseModel]) -> tuple[str, str]:
    kind = err["type"]
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    elif msg.startswith("Assertion failed, "):
        msg = msg[len("Assertion failed, "):]
    value = err.get("input")
    if kind == "extra_forbidden":
        key = loc[-1] if loc else "?"
        allowed = allowed_keys(model, loc[:-1], raw)
        hint = did_you_mean(str(key), allowed, "key") if allowed else "remove it"
        return f"unknown key {key!r}", hint
    if kind == "missing":
        key = loc[-1] if loc else "?"
        return f"required key {key!r} is missing", f"add '{key}: ...' here (see docs/spec-reference.md)"
    if kind in ("unknown_plugin", "plugin_failed"):
        parts = msg.split("; ", 1)
        return parts[0], parts[1] if len(parts) > 1 else ""
    if kind == "literal_error":
        expected = err.get("ctx", {}).get("expected", "")
        options = [o.strip().strip("'") for o in expected.replace(" or ", ", ").split(",") if o.strip()]
        hint = did_you_mean(str(value), options, "choice") if isinstance(value, str) else f"use one of {expected}"
        return f"{value!r} is not allowed here: expected {expected}", hint
    shown = _shown(value)
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return f"{msg[0].lower()}{msg[1:]}, got {shown}", "check the sign and the unit of this value"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        text = msg[0].lower() + msg[1:]
        text = f"{text} ({shown})" if "got" in text else f"{text}, got {shown}"
        return text, "write a plain number here (units are accepted where documented)"
    if kind == "missing_plugin_name":
        return msg, "write it as '- name: <plugin>' followed by 'params:'; 'motionspec plugins list' shows the names"
    if kind in ("dict_type", "model_type", "model_attributes_type"):
        return f"expected a mapping (key: value lines), got {shown}", "indent the keys under this field"
    if kind in ("list_type", "tuple_type"):
        return f"expected a list, got {shown}", "write a YAML list such as [a, b] or '- item' lines"
    if kind == "too_short" or kind == "too_long":
        return msg[0].lower() + msg[1:], ""
    if kind == "string_pattern_mismatch":
        return f"{shown} is not a valid name here", "use letters, digits, '_' or '-', starting with a letter; phase ends are '<phase>.start' or '<phase>.end'"
    text = msg[0].lower() + msg[1:] if msg else kind
    return text, ""


def _shown(value: Any) -> str:
    if isinstance(value, (dict, list)):
        return "a mapping" if isinstance(value, dict) else "a list"
    return repr(value)


# ------------------------------------------------------------------ model walking
def allowed_keys(model: type[BaseModel], loc: PathKey, raw: Any) -> list[str]:
    """Field names (aliases) accepted at ``loc``, following the model types along the raw data."""
    target: Any = model
    node = raw
    for part in loc:
        target = _pick_model(target, node)
        if target is None:
            return []
        if isinstance(part, str):
            if _is_model(target):
                field = _field_by_key(target, part)
                keyed = getattr(target, "model_for_key", None)  # a mapping of registered names (transcription)
                if field is None and keyed is None:
                    return []
                target = field.annotation if field is not None else keyed(part)
            elif _origin(target) is dict:
                target = typing.get_args(target)[1]
            else:
                return []
        else:
            args = typing.get_args(target)
            target = args[0] if args else None
        node = node[part] if isinstance(node, (dict, list)) and _has(node, part) else None
    target = _pick_model(target, node)
    if target is None or not _is_model(target):
        return []
    return [f.alias or name for name, f in target.model_fields.items()]


def _has(node, part) -> bool:
    return part in node if isinstance(node, dict) else isinstance(part, int) and 0 <= part < len(node)


def _origin(tp: Any) -> Any:
    return typing.get_origin(tp)


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _field_by_key(model: type[BaseModel], key: str):
    for name, field in model.model_fields.items():
        if key in (name, field.alias):
            return field
    return None


def _pick_model(tp: Any, node: Any) -> Any:
    """Unwrap Annotated/Optional/Union down to the member that fits ``node``."""
    while _origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if _origin(tp) in (typing.Union, types.UnionType):
        members = [_pick_model(m, node) for m in typing.get_args(tp)]
        models = [m for m in members if _is_model(m)]
        name = node.get("name") if isinstance(node, dict) else None
        for m in models:
            name_field = m.model_fields.get("name")
            if name_field is not None and typing.get_args(name_field.annotation) == (name,):
                return m
        if isinstance(node, dict):
            for m in models:
                if all(_field_by_key(m, k) is not None for k in node):
                    return m
            return models[0] if models else None
        others = [m for m in members if m is not type(None)]
        return others[0] if others else None
    return tp
