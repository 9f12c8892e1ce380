"""``load_spec``: YAML file -> validated ``TaskSpec``, or ``SpecError`` listing every problem."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from motionspec.errors import SpecError
from motionspec.spec.diagnostics import Diagnostic, dedupe
from motionspec.spec.models import TaskSpec
from motionspec.spec.yamlio import SourceMap, YamlError, read_yaml_file, read_yaml_text


def load_spec(path: str | Path, overrides: Sequence[str] = (), *, check: bool = True) -> TaskSpec:
    """Read, validate and cross-check a spec file.

    ``overrides`` are ``KEY=VALUE`` strings (``phases.lift.nodes=80``) applied
    before validation.  With ``check`` the skeleton is built and every plugin
    checks its parameters against it (unknown DOF names, ...).
    """
    try:
        raw, smap = read_yaml_file(path)
    except YamlError as exc:
        raise SpecError(exc.diagnostics, str(path)) from None
    return validate_data(raw, smap, overrides, check=check)


def load_spec_text(text: str, name: str = "<string>", overrides: Sequence[str] = (), *, check: bool = True) -> TaskSpec:
    """Like ``load_spec`` for YAML held in a string."""
    try:
        raw, smap = read_yaml_text(text, name)
    except YamlError as exc:
        raise SpecError(exc.diagnostics, name) from None
    return validate_data(raw, smap, overrides, check=check)


def validate_data(raw: Any, smap: SourceMap, overrides: Sequence[str] = (), *, check: bool = True) -> TaskSpec:
    from motionspec.spec.errors_pydantic import diagnostics_from_validation
    from motionspec.spec.overrides import apply_overrides
    from motionspec.spec.terms import models_for, named_terms, resolve_plugins

    if raw is None:
        raise SpecError([Diagnostic(smap.file, None, None, (), "the spec is empty",
                                    "start from a bundled spec, e.g. 'motionspec init' or specs/lift_2d.yaml")], smap.file)
    if not isinstance(raw, dict):
        line, col = smap.locate(())
        raise SpecError([Diagnostic(smap.file, line, col, (), f"a spec is a mapping of sections, got a {type(raw).__name__}",
                                    "the top level holds 'name:', 'skeleton:', 'phases:' ...")], smap.file)
    raw, override_problems = apply_overrides(raw, overrides, smap)
    plugins, failures = resolve_plugins(named_terms(raw))
    model = models_for(plugins["cost"], plugins["constraint"])
    diagnostics = list(override_problems)
    task = None
    try:
        task = model.model_validate(raw, context={"plugin_failures": failures, "spec_dir": _spec_dir(smap)})
    except ValidationError as exc:
        diagnostics += diagnostics_from_validation(exc, raw, smap, model)
    if check:
        from motionspec.spec.checks import semantic_diagnostics

        diagnostics += semantic_diagnostics(raw, smap, model)
    if task is not None:
        task._source = smap
        if check and not diagnostics:
            diagnostics += _graph_diagnostics(task)
    if diagnostics or task is None:
        raise SpecError(dedupe(diagnostics), smap.file)
    return task


def _spec_dir(smap: SourceMap) -> str | None:
    path = Path(smap.file)
    return str(path.resolve().parent) if path.exists() else None


def _graph_diagnostics(task) -> list[Diagnostic]:
    from motionspec.graph.model import PhaseGraph

    try:
        PhaseGraph.from_task(task)
    except SpecError as exc:
        return exc.diagnostics
    return []
