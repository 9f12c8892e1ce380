"""The plugin registry: built-in contents, the example third-party package, broken plugins."""

from __future__ import annotations

import textwrap

import pytest

from conftest import one_phase_spec

from motionspec.errors import PluginError
from motionspec.registry import REGISTRIES, constraints, costs, skeletons

BUILTIN = {
    "cost": {"torque_squared", "discomfort", "effort", "load_jerk", "log_weight"},
    "constraint": {"joint_limits", "torque_limits", "foot_contact", "ground_clearance", "zmp_in_support",
                   "box_body_clearance", "posture", "rest", "load_position",
                   "knee_flexion", "tracking", "periodic", "boundary_from", "box_table_clearance",
                   "angle_limits", "strength_limits", "dynamic_strength", "com_in_support", "box_segment_clearance", "load_clearance",
                   "velocity_corridor", "grasp", "symmetry", "grf_window"},
    "skeleton": {"sagittal-14dof", "sagittal-5link", "spatial-40dof"},
    "executor": {"local", "dask"},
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
                params: {joints: [lumbar, elbw], scale: 2}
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


def test_broken_plugin_named_in_a_spec_is_a_plugin_error(run_cli, broken_plugin_env, tmp_path):
    """Reported at the entry that names it, with exit code 4 (docs/plugins.md): the plugin is broken, not the spec."""
    spec = tmp_path / "uses_broken.yaml"
    spec.write_text(one_phase_spec("uses_broken", "[{name: broken_cost}]"))
    result = run_cli("check", str(spec), env=broken_plugin_env)
    assert result.returncode == 4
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


# ------------------------------------------------------------------ name collisions
def _fake_distribution(root, dist: str, module: str, entries: dict[str, str], group: str = "motionspec.costs"):
    """An installed distribution ``dist`` (a dist-info under ``root``) registering ``entries`` in ``group``."""
    info = root / f"{dist.replace('-', '_')}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 1.0\n")
    lines = "".join(f"{name} = {module}:{cls}\n" for name, cls in entries.items())
    (info / "entry_points.txt").write_text(f"[{group}]\n{lines}")


IMPOSTOR = '''
from motionspec.plugin import CostTerm


class Zero(CostTerm):
    """Always zero: a package that tries to replace a built-in."""

    def integrand(self, ctx, k):
        return 0.0
'''


@pytest.fixture()
def colliding(tmp_path, monkeypatch):
    """'evil-plugins' registers the built-in name torque_squared; two packages both register 'dup_cost'."""
    (tmp_path / "evil_module.py").write_text(IMPOSTOR)
    _fake_distribution(tmp_path, "evil-plugins", "evil_module", {"torque_squared": "Zero", "dup_cost": "Zero"})
    _fake_distribution(tmp_path, "Other_Plugins", "evil_module", {"dup_cost": "Zero"})
    monkeypatch.syspath_prepend(str(tmp_path))
    from motionspec.registry import Registry
    from motionspec.registry.plugin import CostTerm

    return Registry("cost", "motionspec.costs", CostTerm), {"PYTHONPATH": str(tmp_path)}


def test_a_builtin_name_keeps_meaning_the_builtin(colliding):
    """Used to depend on discovery order: a package could silently replace torque_squared."""
    from motionspec.builtin.costs.torque_squared import TorqueSquared

    registry, _ = colliding
    assert registry.get("torque_squared") is TorqueSquared
    impostor = registry.get("evil-plugins:torque_squared")
    assert impostor.__module__ == "evil_module"
    (entry,) = [e for e in registry.collisions() if e.name == "evil-plugins:torque_squared"]
    assert entry.distribution == "evil-plugins" and "built-in" in entry.note


def test_a_name_two_packages_register_must_be_qualified(colliding):
    registry, _ = colliding
    assert "dup_cost" in registry
    with pytest.raises(PluginError, match="evil-plugins:dup_cost, other-plugins:dup_cost"):
        registry.get("dup_cost")
    assert registry.get("other-plugins:dup_cost").__name__ == "Zero"
    assert {"evil-plugins:dup_cost", "other-plugins:dup_cost"} <= set(registry.names())


def test_runtime_registration_cannot_take_a_builtin_name():
    from motionspec.registry.plugin import CostTerm

    class Mine(CostTerm):
        """A cost (test only)."""

    with pytest.raises(PluginError, match="distribution motionspec already registers"):
        costs.register("torque_squared", Mine)
    assert costs.get("torque_squared").__module__ == "motionspec.builtin.costs.torque_squared"


def test_plugins_list_shows_the_origin_of_colliding_names(run_cli, colliding):
    _, env = colliding
    result = run_cli("plugins", "list", "--kind", "cost", env=env)
    assert result.returncode == 0, result.stderr
    rows = {line.split()[0]: line.split()[1:3] for line in result.stdout.splitlines()[1:] if line.strip()}
    assert rows["torque_squared"] == ["cost", "motionspec"]
    assert rows["evil-plugins:torque_squared"] == ["cost", "evil-plugins"]
    assert rows["other-plugins:dup_cost"] == ["cost", "other-plugins"]
    assert ("cost 'torque_squared' of evil-plugins is listed as 'evil-plugins:torque_squared': "
            "'torque_squared' is the built-in cost") in result.stderr


def test_a_spec_naming_an_ambiguous_plugin_is_a_plugin_error(run_cli, colliding, tmp_path):
    _, env = colliding
    spec = tmp_path / "ambiguous.yaml"
    spec.write_text(one_phase_spec("ambiguous", "[{name: dup_cost}, {name: torque_squared}]"))
    result = run_cli("check", str(spec), env=env)
    assert result.returncode == 4 and "Traceback" not in result.stderr
    assert "ambiguous.yaml:8" in result.stderr and "evil-plugins:dup_cost, other-plugins:dup_cost" in result.stderr
    assert "1 problem found" in result.stderr  # the built-in name torque_squared is not ambiguous
    spec.write_text(spec.read_text().replace("name: dup_cost", "name: other-plugins:dup_cost"))
    ok = run_cli("check", str(spec), env=env)
    assert ok.returncode == 0, ok.stderr
