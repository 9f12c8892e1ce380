"""JSON Schema of the spec language, with the parameters of installed plugins."""

from __future__ import annotations

import json


def spec_schema(builtin_only: bool = False) -> dict:
    from motionspec.spec.terms import all_installed, build_task_model

    plugins = all_installed(builtin_only=builtin_only)
    model = build_task_model(plugins["cost"], plugins["constraint"], accept_unknown=False)
    schema = model.model_json_schema(by_alias=True)
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "motionspec task spec (version 1)"
    return schema


def schema_json(builtin_only: bool = False) -> str:
    return json.dumps(spec_schema(builtin_only), indent=2, sort_keys=False)
