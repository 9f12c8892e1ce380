"""Concrete spec models for a set of plugins: each cost/constraint entry is a tagged union over plugins.

The ``name`` key of an entry selects the plugin; its ``params`` are validated
by that plugin's ``Params`` model, so a wrong plugin parameter is reported with
its full path like any other spec error.  Only the plugins a spec names are
imported (``models_for_names``); ``models_for_all`` builds the union of every
installed plugin for the JSON Schema.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import lru_cache
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, Tag, create_model, field_validator
from pydantic_core import PydanticCustomError

from motionspec.spec.models import ConstraintSpec, CostSpec, PhaseSpec, TaskSpec

UNKNOWN = "__unknown__"


def _entry_model(base: type, kind: str, name: str, plugin: type) -> type:
    # A uniquely named subclass keeps JSON Schema definition names readable ("TorqueSquaredParams").
    params_model = create_model(f"{plugin.__name__}Params", __base__=plugin.Params, __module__=plugin.__module__,
                                __doc__=plugin.Params.__doc__ or f"Parameters of {kind} '{name}'.")
    required = any(f.is_required() for f in params_model.model_fields.values())
    params_field = Field(..., description=f"Parameters of {kind} '{name}'.") if required else Field(
        default_factory=params_model, description=f"Parameters of {kind} '{name}'."
    )
    model = create_model(
        f"{kind.capitalize()}_{re.sub(r'[^0-9A-Za-z_]', '_', name)}",
        __base__=base,
        __doc__=(plugin.__doc__ or "").strip(),
        name=(Literal[name], Field(description=plugin.summary())),
        params=(params_model, params_field),
    )
    model.plugin_class = plugin
    return model


def _unknown_model(base: type, kind: str) -> type:
    def check_name(cls, value: Any, info) -> Any:  # noqa: ARG001
        from motionspec.registry import REGISTRIES
        from motionspec.registry.suggest import did_you_mean

        failures = (info.context or {}).get("plugin_failures", {})
        if value in failures:
            raise PydanticCustomError("plugin_failed", "{detail}", {"detail": failures[value]})
        registry = REGISTRIES[kind]
        raise PydanticCustomError(
            "unknown_plugin",
            "unknown {kind} '{name}'; {hint}",
            {"kind": kind, "name": value, "hint": did_you_mean(str(value), registry.names(), kind)},
        )

    return create_model(
        f"Unknown{kind.capitalize()}",
        __base__=base,
        __validators__={"_known": field_validator("name")(classmethod(check_name))},
        name=(str, ...),
        params=(dict[str, Any], Field(default_factory=dict)),
    )


def _union(base: type, kind: str, plugins: Mapping[str, type], accept_unknown: bool) -> Any:
    members = [Annotated[_entry_model(base, kind, n, p), Tag(n)] for n, p in sorted(plugins.items())]
    if accept_unknown or not members:
        members.append(Annotated[_unknown_model(base, kind), Tag(UNKNOWN)])
    known = frozenset(plugins)

    def tag(value: Any) -> str | None:
        name = value.get("name") if isinstance(value, dict) else getattr(value, "name", None)
        if name is None:
            return None
        return name if isinstance(name, str) and name in known else UNKNOWN  # a list is not a name

    union = members[0]
    for m in members[1:]:
        union = union | m
    return Annotated[
        union,
        Discriminator(
            tag,
            custom_error_type="missing_plugin_name",
            custom_error_message=f"each {kind} entry must be a mapping with 'name: <registered {kind}>'",
        ),
    ]


def build_task_model(
    costs: Mapping[str, type], constraints: Mapping[str, type], *, accept_unknown: bool = True
) -> type[TaskSpec]:
    """A ``TaskSpec`` subclass whose cost/constraint entries are unions over the given plugins.

    ``accept_unknown`` adds a member that catches unknown names to report them
    with suggestions (validation); the JSON Schema leaves it out.
    """
    phase = create_model(
        "PhaseSpec",
        __base__=PhaseSpec,
        __doc__=PhaseSpec.__doc__,
        costs=(list[_union(CostSpec, "cost", costs, accept_unknown)], Field(default_factory=list)),
        constraints=(list[_union(ConstraintSpec, "constraint", constraints, accept_unknown)], Field(default_factory=list)),
    )
    return create_model(
        "TaskSpec",
        __base__=TaskSpec,
        __doc__=TaskSpec.__doc__,
        phases=(dict[str, phase], Field(min_length=1)),
    )


@lru_cache(maxsize=64)
def _cached(cost_items: tuple, constraint_items: tuple) -> type[TaskSpec]:
    return build_task_model(dict(cost_items), dict(constraint_items))


def models_for(costs: Mapping[str, type], constraints: Mapping[str, type]) -> type[TaskSpec]:
    return _cached(tuple(sorted(costs.items(), key=lambda kv: kv[0])), tuple(sorted(constraints.items(), key=lambda kv: kv[0])))


def named_terms(raw: Any) -> dict[str, set[str]]:
    """Plugin names a raw (unvalidated) spec refers to, per kind."""
    found: dict[str, set[str]] = {"cost": set(), "constraint": set()}
    phases = raw.get("phases") if isinstance(raw, dict) else None
    if not isinstance(phases, dict):
        return found
    for phase in phases.values():
        if not isinstance(phase, dict):
            continue
        for key, kind in (("costs", "cost"), ("constraints", "constraint")):
            entries = phase.get(key)
            if isinstance(entries, list):
                for entry in entries:
                    if isinstance(entry, dict) and isinstance(entry.get("name"), str):
                        found[kind].add(entry["name"])
    return found


def resolve_plugins(names: dict[str, set[str]]) -> tuple[dict[str, dict[str, type]], dict[str, str]]:
    """Import the named plugins; return ({kind: {name: class}}, {name: failure message})."""
    from motionspec.errors import PluginError
    from motionspec.registry import REGISTRIES

    loaded: dict[str, dict[str, type]] = {"cost": {}, "constraint": {}}
    failures: dict[str, str] = {}
    for kind, wanted in names.items():
        registry = REGISTRIES[kind]
        for name in sorted(wanted):
            if name not in registry:
                continue
            try:
                loaded[kind][name] = registry.get(name)
            except PluginError as exc:
                failures[name] = str(exc)
    return loaded, failures


def all_installed(builtin_only: bool = False) -> dict[str, dict[str, type]]:
    """Every installed plugin class (``builtin_only``: those shipped with motionspec)."""
    from motionspec.errors import PluginError
    from motionspec.registry import REGISTRIES

    out: dict[str, dict[str, type]] = {"cost": {}, "constraint": {}}
    for kind in out:
        registry = REGISTRIES[kind]
        for entry in registry.entries():
            if builtin_only and entry.distribution != "motionspec":
                continue
            try:
                out[kind][entry.name] = registry.get(entry.name)
            except PluginError:
                continue
    return out
