"""A user's input never ends in exit 70 'internal error' (issue 8, section 2).

Every combination the schema accepts works or is rejected by ``check`` with
file:line and a fix; typos in names get "did you mean"; ``compare`` reads
motionspec's own output; an exception inside a plugin is a plugin error
(exit 4) naming the plugin, the term and the phase; messages only point to
commands that exist.  Commands run in-process (typer's CliRunner), so
plugins registered at runtime are visible to them.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import ROOT, SPECS


def run(*args: str):
    from motionspec.cli.app import app

    result = CliRunner().invoke(app, [str(a) for a in args])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    assert not crashed, f"uncaught {type(result.exception).__name__}: {result.exception}"
    return result.exit_code, " ".join(re.sub(r"[│╭╮╰╯─]", " ", result.output).split())  # unwrap rich panels


# ------------------------------------------------------------ schema combinations
def test_simultaneous_strategy_with_anchor_normalization_is_rejected_by_check():
    code, out = run("check", SPECS / "lift_2d_moo.yaml", "--set", "solve.strategy=simultaneous")
    assert code == 1, out
    assert "simultaneous strategy does not support anchor normalization" in out
    assert "lift_2d_moo.yaml:28" in out  # where 'normalize: anchor' is
    assert "fix:" in out and "strategy: sequential" in out


def test_simultaneous_strategy_with_anchor_normalization_is_not_solved():
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec

    with pytest.raises(SpecError) as info:
        load_spec(SPECS / "lift_2d_moo.yaml", ["solve.strategy=simultaneous"])
    assert [d.dotted_path for d in info.value.diagnostics] == ["solve.strategy"]
    code, out = run("solve", SPECS / "lift_2d_moo.yaml", "--set", "solve.strategy=simultaneous", "-q")
    assert code == 1, out


def test_simultaneous_strategy_with_fixed_scales_still_validates():
    from motionspec.spec.loader import load_spec

    task = load_spec(SPECS / "lift_2d_moo.yaml", ["solve.strategy=simultaneous",
                                                  "objective.weighted_sum.normalize={effort: 2.0, load_jerk: 3.0}"])
    assert task.solve.strategy == "simultaneous"


NO_LOAD = """
version: 1
name: no_load
skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg, sex: male}}
phases:
  lift:
    duration: 1 s
    nodes: 5
    transcription: {bspline: {control_points: 4}}
    costs: [COST]
    constraints: [CONSTRAINT]
"""


@pytest.mark.parametrize("cost, constraint, line", [
    ("{name: torque_squared}", "{name: box_table_clearance, params: {edge_x: 0.36 m, top_z: 0.5 m}}", 11),
    ("{name: load_jerk}", "{name: joint_limits}", 10),
    ("{name: torque_squared}", "{name: load_position, params: {at: end, x: 0.4 m, z: 0.9 m}}", 11),
])
def test_a_term_that_needs_a_load_in_a_spec_without_one_is_a_spec_error(cost, constraint, line, tmp_path):
    spec = tmp_path / "no_load.yaml"
    spec.write_text(NO_LOAD.replace("COST", cost).replace("CONSTRAINT", constraint))
    code, out = run("check", spec)
    assert code == 1, out
    assert f"no_load.yaml:{line}:" in out
    assert "needs a held load, but the spec has no 'load:' section" in out
    assert "fix: add a top-level 'load:' section" in out


def test_builtins_that_read_the_load_declare_it():
    from motionspec.registry import constraints, costs

    needing = {e.name for registry in (costs, constraints) for e in registry.entries()
               if e.distribution == "motionspec" and getattr(registry.get(e.name), "needs_load", False)}
    assert needing >= {"box_body_clearance", "box_table_clearance", "box_segment_clearance", "load_clearance",
                       "load_position", "load_jerk"}
    assert "torque_squared" not in needing and "com_in_support" not in needing  # the load is optional there


# ---------------------------------------------------------------- phase names
@pytest.mark.parametrize("command", ["solve", "compile"])
def test_a_misspelled_phase_is_a_usage_error_with_a_suggestion(command):
    code, out = run(command, SPECS / "lift_2d.yaml", "--phase", "lfit")
    assert code == 2, out
    assert "no phase 'lfit'" in out and "did you mean 'lift'?" in out


def test_a_misspelled_plugin_kind_is_a_usage_error_with_a_suggestion():
    code, out = run("plugins", "list", "--kind", "costs")
    assert code == 2, out
    assert "did you mean 'cost'?" in out


# --------------------------------------------------------------------- compare
DOFS = ("pelvis_tx", "pelvis_tz", "pelvis_tilt", "lumbar", "knee_r")


def _results(tmp_path: Path, stitched: bool = False) -> tuple[Path, dict[str, np.ndarray]]:
    """A minimal results directory: summary.json, the spec, one phase's trajectory.csv (radians, metres)."""
    out = tmp_path / "out"
    (out / "phases" / "lift").mkdir(parents=True)
    shutil.copy(SPECS / "lift_2d.yaml", out / "spec.resolved.yaml")
    time = np.linspace(0.0, 1.2, 61)
    table = {"time": time, **{f"q.{d}": 0.3 * np.sin(time + i) for i, d in enumerate(DOFS)},
             **{f"qd.{d}": 0.3 * np.cos(time + i) for i, d in enumerate(DOFS)}, "grf.z": 700 + time}
    from motionspec.results.trajectory import write_csv

    write_csv(out / "phases" / "lift" / "trajectory.csv", table)
    if stitched:  # the stitched form: a text 'phase' column first
        lines = [",".join(["phase", *table])] + [
            "lift," + ",".join(f"{v:.17g}" for v in row) for row in zip(*table.values())]
        (out / "trajectory.csv").write_text("\n".join(lines) + "\n")
    from motionspec.results.manifest import build_manifest

    (out / "summary.json").write_text(json.dumps({"files": build_manifest(out)}))  # as 'solve' writes it, last
    return out, table


@pytest.mark.parametrize("stitched", [False, True], ids=["phase", "stitched"])
def test_compare_accepts_motionspec_trajectories_in_radians(tmp_path, stitched):
    out, _ = _results(tmp_path, stitched)
    own = out / "trajectory.csv" if stitched else out / "phases" / "lift" / "trajectory.csv"
    code, text = run("compare", out, own)
    assert code == 0, text
    assert "read as motionspec trajectory" in text and "radians" in text
    report = json.loads((out / "comparison.json").read_text())["trials"][0]
    assert set(report["rmse_deg"]) == {"pelvis_tilt", "lumbar", "knee_r"}  # translations are not angles
    assert all(v == pytest.approx(0.0, abs=1e-9) for v in report["rmse_deg"].values())
    assert "radians" in report["assumed"]


def test_compare_says_which_unit_it_assumes_for_measured_angles(tmp_path):
    out, table = _results(tmp_path)
    measured = tmp_path / "trial.csv"
    knee = np.degrees(table["q.knee_r"]) + 2.0
    measured.write_text("time,knee_r\n" + "\n".join(f"{t:.10g},{k:.10g}" for t, k in zip(table["time"], knee)))
    code, text = run("compare", out, measured)
    assert code == 0, text
    assert "angles in degrees" in text
    assert json.loads((out / "comparison.json").read_text())["trials"][0]["rmse_deg"]["knee_r"] == pytest.approx(2.0)
    code, text = run("compare", out, measured, "--radians")
    assert code == 0 and "angles in radians (--radians)" in text


@pytest.mark.parametrize("content, message", [
    (None, "file not found"),
    ("time,knee_r\n0,1\n1,x\n", "trial.csv:3: column 'knee_r' holds 'x', not a number"),
    ("t,knee_r\n0,1\n1,2\n", "no 'time' column"),
    ("time,elbow_x\n0,1\n1,2\n", "no measured column matches a predicted angle"),
])
def test_compare_rejects_unusable_measurements_with_exit_1(tmp_path, content, message):
    out, _ = _results(tmp_path)
    measured = tmp_path / "trial.csv"
    if content is not None:
        measured.write_text(content)
    code, text = run("compare", out, measured)
    assert code == 1, text
    assert message in text


def test_compare_on_a_directory_without_results_is_exit_1(tmp_path):
    code, text = run("compare", tmp_path, SPECS / "lift_2d.yaml")
    assert code == 1 and "holds no results" in text


# -------------------------------------------------------- plugins that raise
SPEC = """
version: 1
name: raising
skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg, sex: male}}
phases:
  lift:
    duration: 1 s
    nodes: 4
    transcription: {bspline: {control_points: 4}}
    costs: [COSTS]
    constraints: [CONSTRAINTS]
"""


@pytest.fixture()
def raising_plugins():
    """Plugins registered at runtime whose methods raise where their parameters say."""
    from motionspec.registry import constraints, costs
    from motionspec.registry.plugin import ConstraintTerm, CostTerm, PluginParams, Row

    class RaiseParams(PluginParams):
        raise_in: str = "nothing"

    def boom(plugin, method):
        if plugin.params.raise_in == method:
            raise ZeroDivisionError(f"boom in {method}")

    class RaisingCost(CostTerm):
        """A cost that raises on request (tests)."""

        Params = RaiseParams

        def check(self, skeleton):
            boom(self, "check")
            return ()

        def integrand(self, ctx, k):
            boom(self, "integrand")
            return ctx.qd(k, "knee_r") ** 2

    class RaisingValueCost(RaisingCost):
        """A value-mode cost that raises on request (tests)."""

        mode = "value"

        def value(self, ctx):
            boom(self, "value")
            return ctx.duration

    class RaisingConstraint(ConstraintTerm):
        """A constraint that raises on request (tests)."""

        Params = RaiseParams

        def check(self, skeleton):
            boom(self, "check")
            return ()

        def guess(self, skeleton):
            boom(self, "guess")
            return [(0.0, {"knee_r": 0.1})]

        def rows(self, ctx):
            boom(self, "rows")
            yield Row("knee@0", ctx.q(0, "knee_r"), -1.0, 1.0, s=0.0)

    added = {costs: ["test.raising_cost", "test.raising_value"], constraints: ["test.raising_constraint"]}
    costs.register("test.raising_cost", RaisingCost)
    costs.register("test.raising_value", RaisingValueCost)
    constraints.register("test.raising_constraint", RaisingConstraint)
    yield
    for registry, names in added.items():
        for name in names:
            registry.unregister(name)


def _spec(tmp_path: Path, cost: str, constraint: str) -> Path:
    spec = tmp_path / "raising.yaml"
    spec.write_text(SPEC.replace("COSTS", cost).replace("CONSTRAINTS", constraint))
    return spec


CALM_COST = "{name: test.raising_cost, label: calm}"
CALM_CONSTRAINT = "{name: test.raising_constraint, label: calm_rows}"


@pytest.mark.parametrize("kind, method", [("cost", "integrand"), ("value", "value"), ("constraint", "rows"),
                                          ("constraint", "guess")])
def test_an_exception_inside_a_plugin_is_a_plugin_error_naming_plugin_term_and_phase(
        raising_plugins, tmp_path, kind, method):
    name = {"cost": "test.raising_cost", "value": "test.raising_value", "constraint": "test.raising_constraint"}[kind]
    entry = f"{{name: {name}, label: faulty, params: {{raise_in: {method}}}}}"
    spec = _spec(tmp_path, entry if kind != "constraint" else CALM_COST,
                 entry if kind == "constraint" else CALM_CONSTRAINT)
    code, out = run("compile", spec)
    assert code == 4, out
    assert f"plugin '{name}' (term 'faulty', phase 'lift') raised ZeroDivisionError in {method}(): boom" in out
    assert "internal error" not in out


def test_an_exception_in_a_plugins_check_is_a_plugin_error(raising_plugins, tmp_path):
    spec = _spec(tmp_path, CALM_COST, "{name: test.raising_constraint, label: faulty, params: {raise_in: check}}")
    code, out = run("check", spec)
    assert code == 4, out
    assert "raising.yaml:11:" in out
    assert "plugin 'test.raising_constraint' (term 'faulty', phase 'lift') raised ZeroDivisionError in check()" in out


def test_plugin_errors_at_run_time_keep_the_cause_for_debugging(raising_plugins, tmp_path):
    from motionspec.compile.problem import build_problem
    from motionspec.compile.rows import evaluate_costs
    from motionspec.errors import PluginError
    from motionspec.spec.loader import load_spec

    spec = _spec(tmp_path, "{name: test.raising_cost, params: {raise_in: integrand}}", CALM_CONSTRAINT)
    problem = build_problem(load_spec(spec), "lift")
    with pytest.raises(PluginError, match=r"term 'test.raising_cost', phase 'lift'") as info:
        evaluate_costs(problem, problem.x0)
    assert isinstance(info.value.__cause__, ZeroDivisionError)


# -------------------------------------------------------------- messages and docs
def _commands() -> set[str]:
    """Every command path of the CLI: 'solve', 'plugins list', ..."""
    import typer

    from motionspec.cli.app import app

    root = typer.main.get_command(app)
    found = set()
    for name, command in root.commands.items():
        found.add(name)
        for sub in getattr(command, "commands", {}):
            found.add(f"{name} {sub}")
    return found


def test_messages_and_docs_only_name_commands_that_exist():
    commands = _commands()
    groups = {c.split()[0] for c in commands if " " in c}
    texts = sorted((ROOT / "motionspec").rglob("*.py")) + sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]
    wrong = []
    for path in texts:
        for match in re.finditer(r"['`]motionspec ([a-z][a-z-]*)(?: ([a-z][a-z-]*))?", path.read_text()):
            first, second = match.groups()
            named = f"{first} {second}" if first in groups and second else first
            if named not in commands:
                wrong.append(f"{path.relative_to(ROOT)}: {match.group(0)}")
    assert not wrong, "messages name commands that do not exist:\n" + "\n".join(wrong)


def test_empty_and_missing_specs_point_to_real_examples(tmp_path):
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    for path in (empty, tmp_path / "missing.yaml"):
        code, out = run("check", path)
        assert code == 1
        assert "specs/" in out
        assert "motionspec init" not in out and "motionspec specs" not in out
    assert (ROOT / "specs" / "lift_2d.yaml").exists()


def test_docs_list_the_exit_codes_that_happen():
    text = (ROOT / "docs" / "cli.md").read_text()
    table = dict(re.findall(r"^\| (\d+) \| (.+) \|$", text, flags=re.M))
    assert set(table) == {"0", "1", "2", "3", "4", "70", "130", "143"}
    assert "--phase" in table["2"] and "exception" in table["4"]


# ------------------------------------------------------------ ground contact (issue 10, item 2)
@pytest.mark.parametrize("override, expected", [
    ("phases.lift.ground_contact={hindfoot_r: 0.5, hindfoot_l: 0.5}", "no longer takes shares"),
    ("phases.lift.ground_contact=[hindfoot_r, shank_r]", "'shank_r' is not a contact body"),
    ("phases.lift.ground_contact=[heel_r]", "unknown body 'heel_r'"),
    ("phases.lift.ground_contact={bodies: {hindfoot_r: [0.6, 0.2]}}", "ends before it starts"),
    ("phases.lift.ground_contact={bodies: {hindfoot_r: always}, friction: -1}", "friction"),
])
def test_a_wrong_ground_contact_is_a_located_spec_error(override, expected):
    """The old shares, bodies that are not feet, reversed windows, a negative friction: exit 1 before solving."""
    code, out = run("check", SPECS / "lift_2d.yaml", "--set", override)
    assert code == 1 and expected in out and "phases.lift.ground_contact" in out, out  # located at the --set


def test_ground_contact_on_a_fixed_base_is_a_spec_error():
    code, out = run("check", SPECS / "lift_2d_moo.yaml", "--set", "phases.lift.ground_contact=[foot]")
    assert code == 1 and "has no floating base" in out, out
