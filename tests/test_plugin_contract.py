"""The public plugin contract: one public module, a typed context, check() seeing the phase, runnable docs."""

from __future__ import annotations

import ast
import re
import textwrap
import typing
from pathlib import Path

import pytest

import motionspec.plugin as api
from motionspec.registry import constraints

ROOT = Path(__file__).resolve().parents[1]
BUILTIN = ROOT / "motionspec" / "builtin"
EXAMPLE = ROOT / "plugins" / "motionspec-example" / "src"

# What a plugin may import from motionspec: the public plugin module and the unit types.
PUBLIC = {"motionspec.plugin", "motionspec.units"}


def _motionspec_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every motionspec import in a file, including imports inside functions."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            found.append((node.lineno, "." * node.level + (node.module or "")))  # relative: never public
    return [(line, m) for line, m in found if m == "motionspec" or m.startswith(("motionspec.", "."))]


@pytest.mark.parametrize("path", sorted(BUILTIN.rglob("*.py")) + sorted(EXAMPLE.rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_plugins_import_only_the_public_api(path):
    if path == BUILTIN / "common.py":
        pytest.skip("compatibility re-export of motionspec.plugin")
    private = [f"{path.name}:{line}: {module}" for line, module in _motionspec_imports(path) if module not in PUBLIC]
    assert not private, f"plugins may import only {sorted(PUBLIC)}; found {private}"


def test_the_import_check_sees_function_level_imports(tmp_path):
    sample = tmp_path / "sample.py"
    sample.write_text("from motionspec.plugin import Row\n\ndef f():\n    from motionspec.dynamics.kinematics import x\n")
    assert _motionspec_imports(sample) == [(1, "motionspec.plugin"), (4, "motionspec.dynamics.kinematics")]


def test_public_module_exports_resolve():
    for name in api.__all__:
        assert getattr(api, name) is not None, name
    assert api.CostTerm is __import__("motionspec").CostTerm


def _mentions_any(hint) -> bool:
    if hint is typing.Any:
        return True
    return any(_mentions_any(arg) for arg in typing.get_args(hint))


def _public_callables():
    for cls in (api.Context, api.HeldLoad, api.CostTerm, api.ConstraintTerm, api.SkeletonPreset, api.Plugin):
        for name, member in vars(cls).items():
            if callable(member) and not name.startswith("_"):
                yield f"{cls.__name__}.{name}", member
            elif isinstance(member, property):
                yield f"{cls.__name__}.{name}", member.fget
    for name in ("fraction", "nodes_in", "check_window", "check_dofs", "check_points", "dof_quantity",
                 "unknown_names"):
        yield name, getattr(api, name)
    yield "Row", api.Row
    yield "PhaseInfo", api.PhaseInfo


def test_no_any_in_the_public_signatures():
    import sys

    checked = 0
    for where, member in _public_callables():
        namespace = vars(sys.modules[member.__module__]) | vars(api)  # names imported only for type checking
        hints = typing.get_type_hints(member, globalns=namespace)
        assert not any(_mentions_any(h) for h in hints.values()), f"{where} uses Any: {hints}"
        checked += 1
    assert checked > 30
    hints = typing.get_type_hints(api.Context.q, globalns=vars(api))
    assert hints["return"] == api.Scalar and hints["k"] is int


def test_every_context_implements_the_protocol():
    import inspect

    from motionspec.compile.context import NumericPhaseContext
    from motionspec.compile.pyomo_model import PyomoPhaseContext

    members = [n for n in dir(api.Context) if not n.startswith("_")]
    assert {"q", "tau", "point", "body_point", "ground_wrench", "zmp", "com", "load_state", "s"} <= set(members)
    methods = [n for n in members if inspect.isfunction(getattr(api.Context, n))]
    assert len(methods) == 22  # with tau_at and between_times (torques between the nodes), effort_limits; the attributes (skeleton, s, load, ...) are checked on an instance below
    for cls in (NumericPhaseContext, PyomoPhaseContext):
        for name in methods:
            ours, theirs = getattr(api.Context, name), getattr(cls, name, None)
            assert theirs is not None, f"{cls.__name__} lacks {name}"
            assert list(inspect.signature(theirs).parameters) == list(inspect.signature(ours).parameters), name


@pytest.fixture(scope="module")
def lift_context():
    from motionspec.compile.problem import build_problem
    from motionspec.spec.loader import load_spec

    task = load_spec(ROOT / "specs" / "lift_2d.yaml")
    problem = build_problem(task, next(iter(task.phases)), scales={})
    return problem, problem.numeric_context(problem.x0)


def test_numeric_context_is_a_context_and_body_point_matches_named_points(lift_context):
    _, ctx = lift_context
    assert isinstance(ctx, api.Context)
    missing = [n for n in dir(api.Context) if not n.startswith("_") and not hasattr(ctx, n)]
    assert not missing
    grip = ctx.skeleton.points["grip"]
    for k in (0, ctx.n_nodes // 2, ctx.n_nodes - 1):
        named, anywhere = ctx.point(k, "grip"), ctx.body_point(k, grip.body, grip.position)
        for a, b in zip((named.p, named.v, named.a), (anywhere.p, anywhere.v, anywhere.a)):
            assert a == pytest.approx(b, abs=1e-12)


# ------------------------------------------------------------------ check() sees the phase
class _Recorder(api.ConstraintTerm):
    """Records what check() received (test only)."""

    seen: typing.ClassVar[list] = []

    def check(self, skeleton, phase):
        type(self).seen.append((skeleton, phase))
        return []

    def rows(self, ctx):
        return iter(())


class _Legacy(api.ConstraintTerm):
    """A plugin written against the one-argument check (test only)."""

    def check(self, skeleton):
        assert isinstance(skeleton, api.Skeleton)
        return [api.Issue((), f"legacy check saw {skeleton.n_dof} DOFs")]


class _Variadic(api.ConstraintTerm):
    """A plugin whose check takes *args (test only)."""

    def check(self, *args):
        return [api.Issue((), f"got {len(args)} arguments")]


def test_check_term_calls_either_signature(lift_skeleton):
    from motionspec.registry.plugin import check_term

    phase = api.PhaseInfo("lift", lift_skeleton)
    assert check_term(_Legacy(), phase)[0].message == f"legacy check saw {lift_skeleton.n_dof} DOFs"
    assert check_term(_Variadic(), phase)[0].message == "got 2 arguments"
    _Recorder.seen.clear()
    check_term(_Recorder(), phase)
    assert _Recorder.seen == [(lift_skeleton, phase)]


PHASED = textwrap.dedent("""
    version: 1
    name: phased
    skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}
    load: {mass: 10 kg, depth: 0.3 m, width: 0.3 m, height: 0.2 m}
    phases:
      lift:
        duration: 1 s
        nodes: 11
        transcription: {bspline: {control_points: 5}}
        ground_contact: [hindfoot_r, forefoot_r, hindfoot_l, forefoot_l]
        constraints: [{name: test.recorder}]
      carry:
        duration: 1 s
        transcription: {hermite7: {}}
        constraints: [{name: test.legacy}]
    graph:
      edges: [{from: lift.end, to: carry.start}]
""")


@pytest.fixture()
def registered():
    constraints.register("test.recorder", _Recorder)
    constraints.register("test.legacy", _Legacy)
    yield
    constraints.unregister("test.recorder")
    constraints.unregister("test.legacy")


def test_check_receives_the_whole_phase(registered):
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    _Recorder.seen.clear()
    with pytest.raises(SpecError) as info:  # the legacy plugin always reports one issue
        load_spec_text(PHASED)
    (d,) = info.value.diagnostics
    assert d.dotted_path.startswith("phases.carry.constraints[0]") and "legacy check saw 14 DOFs" in d.message
    ((skeleton, phase),) = _Recorder.seen
    assert phase.name == "lift" and phase.skeleton is skeleton
    assert phase.load is not None and isinstance(phase.load, api.HeldLoad)
    assert phase.load.mass == 10.0 and phase.load.size == pytest.approx((0.3, 0.3, 0.2))
    assert set(phase.contact) == {"hindfoot_r", "forefoot_r", "hindfoot_l", "forefoot_l"}
    assert phase.transcription == "bspline" and phase.n_nodes == 11
    assert phase.s == pytest.approx(tuple(i / 10 for i in range(11)))
    assert phase.edges_in == () and phase.edges_out == ("carry.start",)


LOADLESS = textwrap.dedent("""
    version: 1
    name: loadless
    skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}
    phases:
      set_down:
        duration: 1 s
        nodes: 11
        transcription: {bspline: {control_points: 5}}
        constraints:
          - name: box_table_clearance
            params: {edge_x: 0.5 m, top_z: 0.8 m}
""")


def test_box_table_clearance_without_a_load_is_reported_by_check(run_cli, tmp_path):
    spec = tmp_path / "loadless.yaml"
    spec.write_text(LOADLESS)
    result = run_cli("check", str(spec))
    assert result.returncode == 1, result.stderr
    assert re.search(r"loadless\.yaml:\d+:\d+: phases\.set_down\.constraints\[0\]", result.stderr), result.stderr
    assert "load:" in result.stderr and "fix:" in result.stderr and "Traceback" not in result.stderr


def test_load_position_off_the_node_grid_is_reported_by_check():
    """Used to pass 'check' and fail while compiling (ValueError, exit 70)."""
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    text = LOADLESS.replace("name: loadless", "name: off_grid").replace(
        "skeleton:", "load: {mass: 10 kg, depth: 0.3 m, width: 0.3 m, height: 0.2 m}\nskeleton:").replace(
        "- name: box_table_clearance\n        params: {edge_x: 0.5 m, top_z: 0.8 m}",
        "- name: load_position\n        params: {at: 0.25, x: 0.5 m, z: 0.8 m}")
    with pytest.raises(SpecError) as info:
        load_spec_text(text)
    (d,) = info.value.diagnostics
    assert d.dotted_path == "phases.set_down.constraints[0].params.at"
    assert "not a node time" in d.message and "0.2 or 0.3" in d.hint
    load_spec_text(text.replace("at: 0.25", "at: 0.3"))


# ------------------------------------------------------------------ the documented examples run
def _python_blocks(markdown: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", markdown, flags=re.S)


def test_docs_examples_are_the_shipped_example_and_compile_in_a_phase():
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.compile.rows import evaluate_rows
    from motionspec.registry import costs
    from motionspec.spec.loader import load_spec_text

    cost_block, constraint_block = _python_blocks((ROOT / "docs" / "plugins.md").read_text(encoding="utf-8"))
    shipped = (EXAMPLE / "motionspec_example" / "velocity.py").read_text(encoding="utf-8")
    strip = lambda code: [line.split("  #")[0].rstrip() for line in code.splitlines() if line.strip()]  # noqa: E731
    assert strip(cost_block) == strip(shipped.split('"""', 2)[2]), "docs/plugins.md must show the shipped example"
    namespace: dict = {}
    exec(compile(cost_block + "\n" + constraint_block, "docs/plugins.md", "exec", dont_inherit=True), namespace)
    costs.register("docs.velocity_squared", namespace["VelocitySquared"])
    constraints.register("docs.points_above", namespace["PointsAbove"])
    try:
        task = load_spec_text(textwrap.dedent("""
            version: 1
            name: docs_examples
            skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}
            phases:
              lift:
                duration: 1 s
                nodes: 6
                transcription: {bspline: {control_points: 5}}
                costs: [{name: docs.velocity_squared, params: {joints: [lumbar, elbow], scale: 90 deg/s}}]
                constraints:
                  - name: docs.points_above
                    params: {points: [grip, vertex], height: 5 cm, max_speed: 2 m/s, during: [0.2, 0.8]}
        """))
        problem = build_problem(task, "lift", scales={})
        compiled = compile_phase(problem)
        table = evaluate_rows(problem, problem.x0)
    finally:
        costs.unregister("docs.velocity_squared")
        constraints.unregister("docs.points_above")
    mine = [label for term, label in zip(table.terms, table.labels) if "points_above" in term]
    assert len(mine) == 2 * 2 * 4 and "grip.z@1" in mine and "vertex.speed@4" in mine  # 2 points, 2 rows, 4 nodes
    assert compiled.model.nconstraints() >= len(mine)
    assert task.phases["lift"].costs[0].params.scale == pytest.approx(3.141592653589793 / 2)


def test_docs_constraint_check_uses_the_phase():
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    namespace: dict = {}
    block = _python_blocks((ROOT / "docs" / "plugins.md").read_text(encoding="utf-8"))[1]
    exec(compile(block, "docs/plugins.md", "exec", dont_inherit=True), namespace)
    constraints.register("docs.points_above", namespace["PointsAbove"])
    try:
        with pytest.raises(SpecError) as info:
            load_spec_text(LOADLESS.replace(
                "- name: box_table_clearance\n        params: {edge_x: 0.5 m, top_z: 0.8 m}",
                "- name: docs.points_above\n        params: {points: [grp], during: [0.51, 0.59]}"))
    finally:
        constraints.unregister("docs.points_above")
    paths = sorted(d.dotted_path for d in info.value.diagnostics)
    assert paths == ["phases.set_down.constraints[0].params.during", "phases.set_down.constraints[0].params.points[0]"]
