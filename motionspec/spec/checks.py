"""Checks that need more than one field: references to the skeleton, plugins against it, the graph.

They run on the raw data piece by piece, so they also run when other parts
of the spec are invalid: every problem is reported in one pass.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ValidationError

from motionspec.registry.suggest import did_you_mean
from motionspec.spec.diagnostics import Diagnostic
from motionspec.spec.yamlio import PathKey, SourceMap

if TYPE_CHECKING:
    from motionspec.skeleton.model import Skeleton


def semantic_diagnostics(raw: dict, smap: SourceMap, task_model: type[BaseModel]) -> list[Diagnostic]:
    """Every cross-reference problem in the parts of ``raw`` that are valid on their own."""
    out: list[Diagnostic] = []
    from pathlib import Path

    _CONTEXT["spec_dir"] = str(Path(smap.file).resolve().parent) if Path(smap.file).exists() else None

    def add(path: PathKey, message: str, hint: str = "") -> None:
        line, col = smap.locate(path)
        out.append(Diagnostic(smap.file_for(path), line, col, path, message, hint))

    skeleton = _skeleton_or_report(raw.get("skeleton"), add)
    if skeleton is not None:
        _check_load(raw.get("load"), skeleton, add)
        _check_terms(raw.get("phases"), task_model, skeleton, add)
        _check_contacts(raw.get("phases"), skeleton, add)
    _check_graph(raw, add)
    return out


_CONTEXT: dict = {}


def _valid(model: type[BaseModel], data: Any) -> Any:
    try:
        return model.model_validate(data, context=_CONTEXT)
    except ValidationError:
        return None


def _skeleton_or_report(raw_skeleton: Any, add) -> "Skeleton | None":
    from motionspec.errors import PluginError, SkeletonError
    from motionspec.registry import skeletons
    from motionspec.skeleton.build import build_skeleton, tree_problems
    from motionspec.spec.models import SkeletonSpec

    spec = _valid(SkeletonSpec, raw_skeleton)
    if spec is None:
        return None
    if spec.tree is not None:
        problems = tree_problems(spec.tree)
        for path, message, hint in problems:
            add(("skeleton", "tree", *path), message, hint)
        if problems:
            return None
    elif spec.preset not in skeletons:
        add(("skeleton", "preset"), f"unknown skeleton preset {spec.preset!r}",
            did_you_mean(spec.preset or "", skeletons.names(), "skeleton preset"))
        return None
    try:
        return build_skeleton(spec)
    except ValidationError as exc:
        for err in exc.errors(include_url=False):
            add(("skeleton", "options", *err["loc"]), err["msg"], f"see 'motionspec plugins show {spec.preset}'")
    except (SkeletonError, PluginError) as exc:
        add(("skeleton",), str(exc), "")
    return None


def _check_load(raw_load: Any, skeleton: "Skeleton", add) -> None:
    from motionspec.spec.models import LoadSpec

    load = _valid(LoadSpec, raw_load) if raw_load is not None else None
    if load is None:
        return
    name = load.grip.point
    if name not in skeleton.points:
        grips = [p.name for p in skeleton.points_of_kind("grip")]
        add(("load", "grip", "point"), f"skeleton {skeleton.name!r} has no point {name!r}",
            did_you_mean(name, grips, "grip point"))


def _entry_models(task_model: type[BaseModel], key: str) -> dict[str, type[BaseModel]]:
    """Plugin name -> entry model, read from the task model's cost/constraint unions."""
    import typing

    phase_model = typing.get_args(task_model.model_fields["phases"].annotation)[1]
    union = typing.get_args(phase_model.model_fields[key].annotation)[0]
    members = typing.get_args(typing.get_args(union)[0])
    out = {}
    for member in members:
        model = typing.get_args(member)[0] if typing.get_origin(member) is typing.Annotated else member
        if getattr(model, "plugin_class", None) is not None:
            out[typing.get_args(model.model_fields["name"].annotation)[0]] = model
    return out


def _check_terms(raw_phases: Any, task_model: type[BaseModel], skeleton: "Skeleton", add) -> None:
    if not isinstance(raw_phases, dict):
        return
    for key in ("costs", "constraints"):
        models = _entry_models(task_model, key)
        for phase_name, phase in raw_phases.items():
            entries = phase.get(key) if isinstance(phase, dict) else None
            if not isinstance(entries, list):
                continue
            for i, entry in enumerate(entries):
                model = models.get(entry.get("name")) if isinstance(entry, dict) else None
                term = _valid(model, entry) if model is not None else None
                if term is not None:
                    _check_one(term, skeleton, ("phases", phase_name, key, i), add)


def _check_one(term, skeleton: "Skeleton", base: PathKey, add) -> None:
    try:
        issues = list(term.plugin().check(skeleton))
    except Exception as exc:  # noqa: BLE001 - a plugin's check must not crash 'motionspec check'
        add(base, f"plugin {term.name!r} failed while checking its parameters: {type(exc).__name__}: {exc}",
            "this is a bug in the plugin; report it to its authors")
        return
    for issue in issues:
        add((*base, "params", *issue.path), issue.message, issue.hint)


def _check_contacts(raw_phases: Any, skeleton: "Skeleton", add) -> None:
    if not isinstance(raw_phases, dict):
        return
    for name, phase in raw_phases.items():
        contact = phase.get("ground_contact") if isinstance(phase, dict) else None
        if not isinstance(contact, dict):
            continue
        for body in contact:
            if body not in skeleton.bodies:
                add(("phases", name, "ground_contact", body), f"unknown body {body!r}",
                    did_you_mean(body, list(skeleton.bodies), "body"))


def _check_graph(raw: dict, add) -> None:
    from motionspec.spec.models import EdgeSpec, TimelineEntry

    phases = list(raw["phases"]) if isinstance(raw.get("phases"), dict) else None
    graph = raw.get("graph")
    if phases is None or not isinstance(graph, dict):
        return
    for i, raw_edge in enumerate(graph.get("edges") or []):
        edge = _valid(EdgeSpec, raw_edge)
        if edge is None:
            continue
        for key, end in (("from", edge.source), ("to", edge.target)):
            phase = end.rsplit(".", 1)[0]
            if phase not in phases:
                add(("graph", "edges", i, key), f"edge refers to unknown phase {phase!r}", did_you_mean(phase, phases, "phase"))
    for i, item in enumerate(graph.get("timeline") or []):
        entry = _valid(TimelineEntry, {"phase": item} if isinstance(item, str) else item)
        if entry is not None and entry.phase not in phases:
            add(("graph", "timeline", i), f"timeline names unknown phase {entry.phase!r}", did_you_mean(entry.phase, phases, "phase"))
