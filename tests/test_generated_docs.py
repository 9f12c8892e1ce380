"""Files generated from the code are committed and must stay up to date."""

from __future__ import annotations

import json

from conftest import ROOT

FIX = "regenerate with: motionspec schema --builtin -o docs/spec.schema.json && " \
      "motionspec schema --builtin --markdown -o docs/spec-reference.md"


def test_committed_json_schema_is_up_to_date():
    from motionspec.spec.schema import spec_schema

    committed = json.loads((ROOT / "docs" / "spec.schema.json").read_text())
    assert committed == spec_schema(builtin_only=True), FIX


def test_committed_spec_reference_is_up_to_date():
    from motionspec.spec.reference import markdown
    from motionspec.spec.schema import spec_schema

    committed = (ROOT / "docs" / "spec-reference.md").read_text()
    assert committed == markdown(spec_schema(builtin_only=True)), FIX


def test_schema_accepts_the_bundled_specs_shape():
    """Every top-level key of each bundled spec is a property of the schema (editors would accept it)."""
    from ruamel.yaml import YAML

    from motionspec.spec.schema import spec_schema

    schema = spec_schema(builtin_only=True)
    for spec in (ROOT / "specs").glob("*.yaml"):
        data = YAML(typ="safe").load(spec.read_text())
        assert set(data) <= set(schema["properties"]), spec
