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


PathList = Sequence[str | Path]


def load_spec(path: str | Path, overrides: Sequence[str] = (), *, check: bool = True,
              allow_paths: PathList = ()) -> TaskSpec:
    """Read, validate and cross-check a spec file.

    ``overrides`` are ``KEY=VALUE`` strings (``phases.lift.nodes=80``) applied
    before validation.  With ``check`` the skeleton is built and every plugin
    checks its parameters against it (unknown DOF names, ...).

    Files the spec names (``SpecPath`` fields: corridors, measured motions)
    are relative to the spec's folder and must lie inside it, or inside one
    of ``allow_paths`` (the CLI's ``--allow-path``); see docs/cli.md, "Limits
    and file access".
    """
    try:
        raw, smap = read_yaml_file(path)
    except YamlError as exc:
        raise SpecError(exc.diagnostics, str(path)) from None
    return validate_data(raw, smap, overrides, check=check, allow_paths=allow_paths)


def load_spec_text(text: str, name: str = "<string>", overrides: Sequence[str] = (), *, check: bool = True,
                   allow_paths: PathList = ()) -> TaskSpec:
    """Like ``load_spec`` for YAML held in a string (files it names are confined to the current directory)."""
    try:
        raw, smap = read_yaml_text(text, name)
    except YamlError as exc:
        raise SpecError(exc.diagnostics, name) from None
    return validate_data(raw, smap, overrides, check=check, allow_paths=allow_paths)


def validate_data(raw: Any, smap: SourceMap, overrides: Sequence[str] = (), *, check: bool = True,
                  allow_paths: PathList = ()) -> TaskSpec:
    from motionspec.spec.errors_pydantic import diagnostics_from_validation
    from motionspec.spec.overrides import apply_overrides
    from motionspec.spec.quantities import CONTEXT_KEY, spec_references, without_unavailable
    from motionspec.spec.terms import models_for, named_terms, resolve_plugins

    if raw is None:
        raise SpecError([Diagnostic(smap.file, None, None, (), "the spec is empty",
                                    "start from an example, e.g. specs/lift_2d.yaml "
                                    "('motionspec solve' without a spec solves it)")], smap.file)
    if not isinstance(raw, dict):
        line, col = smap.locate(())
        raise SpecError([Diagnostic(smap.file, line, col, (), f"a spec is a mapping of sections, got a {type(raw).__name__}",
                                    "the top level holds 'name:', 'skeleton:', 'phases:' ...")], smap.file)
    smap.allow_paths = tuple(str(Path(p).resolve()) for p in allow_paths)
    raw, override_problems = apply_overrides(raw, overrides, smap)
    plugins, failures = resolve_plugins(named_terms(raw))
    model = models_for(plugins["cost"], plugins["constraint"])
    references, quantity_problems = spec_references(raw, smap)
    diagnostics = list(override_problems) + quantity_problems
    context = {"plugin_failures": failures, **smap.path_context(), CONTEXT_KEY: references}
    task = None
    try:
        task = model.model_validate(raw, context=context)
    except ValidationError as exc:
        diagnostics += diagnostics_from_validation(exc, raw, smap, model)
    if check:
        from motionspec.spec.checks import semantic_diagnostics

        diagnostics += semantic_diagnostics(raw, smap, model, context)
    if not references.available:
        diagnostics = without_unavailable(diagnostics) or diagnostics
    if task is not None:
        task._source = smap
        task._references = references
        if check and not diagnostics:
            diagnostics += _graph_diagnostics(task)
    if diagnostics or task is None:
        from motionspec.errors import PluginError
        from motionspec.spec.checks import PluginFailure

        error = SpecError(dedupe(diagnostics), smap.file)
        if failures or any(isinstance(d, PluginFailure) for d in diagnostics):
            error.exit_code = PluginError.exit_code  # a plugin the spec names is broken, not the spec
        raise error
    return task


def _graph_diagnostics(task) -> list[Diagnostic]:
    from motionspec.spec.phase_graph import graph_diagnostics

    return graph_diagnostics(task)
