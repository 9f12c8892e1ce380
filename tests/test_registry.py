"""The plugin registry: built-in contents, the example third-party package, broken plugins."""

from __future__ import annotations

import textwrap

import pytest

from motionspec.errors import PluginError
from motionspec.registry import REGISTRIES, constraints, costs, skeletons

BUILTIN = {
    "cost": {"torque_squared", "discomfort", "effort", "load_jerk"},
    "constraint": {"joint_limits", "torque_limits", "foot_contact", "ground_clearance", "zmp_in_support",
                   "box_body_clearance", "posture", "rest", "load_position",
                   "knee_flexion", "tracking", "periodic", "boundary_from", "box_table_clearance",
                   "angle_limits", "strength_limits", "com_in_support", "box_segment_clearance", "load_clearance",
                   "velocity_corridor"},
    "skeleton": {"sagittal-14dof", "sagittal-5link"},
}


def test_builtin_registry_snapshot():
    for kind, names in BUILTIN.items():
        shipped = {e.name for e in REGISTRIES[kind].entries() if e.distribution == "motionspec"}
        assert shipped == names, f"{kind}: update BUILTIN (and docs) when adding or removing built-ins"


@pytest.mark.parametrize("kind", list(BUILTIN))
def test_every_builtin_loads_with_params_and_docstring(kind):
    registry = REGISTRIES[kind]
    for name in BUILTIN[kind]:
        cls = registry.get(name)
        assert cls.__doc__.strip()
        assert cls.Params.model_json_schema()["type"] == "object"
        assert cls.Params.model_config.get("extra") == "forbid"


def test_unknown_name_suggests_close_matches():
    with pytest.raises(PluginError, match="did you mean 'torque_squared'"):
        costs.get("torque_sqared")
    with pytest.raises(LookupError, match="known constraints:"):
        constraints.get("zzz")


def test_example_third_party_plugin_is_installed():
    """plugins/motionspec-example must be installed (the README's test command does it)."""
    entry = [e for e in costs.entries() if e.name == "example.velocity_squared"]
    assert entry, "pip install -e plugins/motionspec-example"
    assert entry[0].distribution == "motionspec-example"
    cls = costs.get("example.velocity_squared")
    assert cls.__module__ == "motionspec_example.velocity"


def test_example_plugin_validates_in_a_spec():
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    text = textwrap.dedent("""
        version: 1
        name: with_example
        skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}
        phases:
          lift:
            duration: 1 s
            transcription: {bspline: {control_points: 4}}
            costs:
              - name: example.velocity_squared
                params: {joints: [spine, elbw], scale: 2}
    """)
    with pytest.raises(SpecError) as info:
        load_spec_text(text)
    (d,) = info.value.diagnostics
    assert d.dotted_path == "phases.lift.costs[0].params.joints[1]"
    assert "did you mean 'elbow'" in d.hint
    task = load_spec_text(text.replace("elbw", "elbow"))
    assert task.phases["lift"].costs[0].params.scale == 2


@pytest.fixture()
def broken_plugin_env(tmp_path):
    """A fake installed distribution whose plugin module raises on import."""
    dist = tmp_path / "broken_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[motionspec.costs]\nbroken_cost = broken_module:Cost\n")
    (tmp_path / "broken_module.py").write_text("raise ImportError('numpy 0.1 required')\n")
    return {"PYTHONPATH": str(tmp_path)}


def test_broken_plugin_does_not_break_the_cli(run_cli, broken_plugin_env):
    listing = run_cli("plugins", "list", env=broken_plugin_env)
    assert listing.returncode == 0
    assert "broken_cost" in listing.stdout
    assert "broken-plugin" in listing.stderr and "numpy 0.1 required" in listing.stderr
    assert "torque_squared" in listing.stdout


def test_broken_plugin_named_in_a_spec_is_a_spec_error(run_cli, broken_plugin_env, tmp_path):
    spec = tmp_path / "uses_broken.yaml"
    spec.write_text(textwrap.dedent("""
        version: 1
        name: uses_broken
        skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}
        phases:
          lift:
            duration: 1 s
            transcription: {bspline: {control_points: 4}}
            costs: [{name: broken_cost}]
    """))
    result = run_cli("check", str(spec), env=broken_plugin_env)
    assert result.returncode == 1
    assert "failed to import" in result.stderr and "broken_cost" in result.stderr
    assert "Traceback" not in result.stderr


def test_runtime_registration_is_validated():
    from motionspec.registry.plugin import CostTerm

    class NoDoc(CostTerm):
        pass

    NoDoc.__doc__ = None
    with pytest.raises(PluginError, match="docstring"):
        costs.register("nodoc", NoDoc)
    with pytest.raises(PluginError, match="subclass"):
        costs.register("notaplugin", dict)  # type: ignore[arg-type]


def test_skeleton_presets_are_plugins():
    assert "sagittal-14dof" in skeletons
