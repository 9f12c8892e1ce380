"""The command line: exit codes, fast help, no tracebacks for user errors."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

from conftest import SPECS


def test_help_is_fast():
    """'motionspec --help' must not import numpy, pyomo, casadi, ... (well under a second)."""
    code = "import sys, time; t=time.perf_counter(); from motionspec.cli.app import app; " \
           "heavy=[m for m in ('numpy','pyomo','casadi','cyipopt','scipy','pint','matplotlib','pandas') " \
           "if m in sys.modules]; " \
           "print(heavy)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    best = min(_timed([sys.executable, "-m", "motionspec", "--help"]) for _ in range(3))
    assert best < 1.0


@pytest.mark.parametrize("entry", ["cli", "api"])
def test_a_cold_solve_imports_neither_pyomo_environ_nor_scipy_stats(entry, tmp_path):
    """A cold solve needs pyomo.core only; Pyomo's import hook would add scipy.stats, scipy.integrate and
    scipy.spatial as soon as scipy is imported (0.5 s of CPU; motionspec.compile.pyomo_setup)."""
    spec, out = str(SPECS / "lift_2d.yaml"), str(tmp_path / "out")
    run = (f"from motionspec.cli.app import app\ntry:\n    app(['solve', {spec!r}, '-q', '--no-cache', '-o', {out!r}])\n"
           "except SystemExit:\n    pass\n") if entry == "cli" else (
           f"import motionspec\nmotionspec.solve({spec!r}, out={out!r}, progress=False, cache=False)\n")
    code = run + ("import sys\nprint([m for m in ('scipy.optimize', 'pyomo.core', 'pyomo.environ', 'scipy.stats', "
                  "'scipy.integrate') if m in sys.modules])")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip().splitlines()[-1] == "['scipy.optimize', 'pyomo.core']"
    assert (tmp_path / "out" / "summary.json").exists()


SOLVER_STACK = ("numpy", "scipy", "pint", "pyomo", "casadi", "cyipopt", "networkx", "matplotlib", "pandas")


def _modules_after(argv: list[str], watched: tuple[str, ...], env: dict | None = None) -> list[str]:
    """Which of ``watched`` a fresh process has imported after running ``motionspec ARGV`` (exit code 0)."""
    import ast
    import os

    code = ("import sys\nfrom motionspec.cli.app import main\nsys.argv = ['motionspec', *sys.argv[1:]]\n"
            "try:\n    main()\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
            f"print([m for m in {watched!r} if m in sys.modules])\n")
    result = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True,
                            env={**os.environ, **(env or {})})
    return ast.literal_eval(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["solve", "--help"], ["sweep", "--help"]])
def test_help_does_not_import_the_solver_stack(argv):
    """Printing help (issue 11's budget: 'motionspec --help' under 0.2 s) loads none of numpy, scipy, pint, Pyomo,
    CasADi, IPOPT; the top-level help not even pydantic (a command's own help does: typer 0.29 coerces every
    parameter through a pydantic TypeAdapter, 0.2 s of a subcommand's help)."""
    watched = (*SOLVER_STACK, "pydantic") if argv == ["--help"] else SOLVER_STACK
    assert _modules_after(argv, watched) == []


def test_a_warm_solve_builds_no_pyomo_model(tmp_path):
    """On a derivative-cache hit no Pyomo model is built: pyomo.core is never imported (a cold solve imports it),
    nor are the libraries a single-phase solve has no use for (networkx, matplotlib, pandas, trimesh)."""
    spec, cache = str(SPECS / "lift_2d.yaml"), {"MOTIONSPEC_CACHE_DIR": str(tmp_path / "cache")}
    watched = ("pyomo.core", "networkx", "matplotlib", "pandas", "trimesh")
    solve = ["solve", spec, "-q", "--set", "phases.lift.nodes=7"]
    assert _modules_after([*solve, "-o", str(tmp_path / "cold")], watched, cache) == ["pyomo.core"]
    assert _modules_after([*solve, "-o", str(tmp_path / "warm")], watched, cache) == []
    summary = json.loads((tmp_path / "warm" / "summary.json").read_text())
    assert [p["derivative_cache"] for p in summary["phases"]] == ["hit"]


def _timed(cmd) -> float:
    start = time.perf_counter()
    subprocess.run(cmd, capture_output=True, check=True)
    return time.perf_counter() - start


def test_check_valid_spec(run_cli):
    result = run_cli("check", str(SPECS / "lift_2d.yaml"))
    assert result.returncode == 0, result.stderr
    assert "valid spec 'lift_2d'" in result.stdout


def test_check_json(run_cli, tmp_path):
    ok = run_cli("check", "--json", str(SPECS / "lift_2d.yaml"))
    assert json.loads(ok.stdout)["valid"] is True
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    result = run_cli("check", "--json", str(bad))
    assert result.returncode == 1
    problems = json.loads(result.stdout)["problems"]
    assert {p["path"] for p in problems} == {"skeleton", "phases"}


def test_check_missing_file_and_directory(run_cli, tmp_path):
    for target in (tmp_path / "absent.yaml", tmp_path):
        result = run_cli("check", str(target))
        assert result.returncode == 1
        assert "Traceback" not in result.stderr
        assert str(target) in result.stderr


def test_set_override_error_names_the_option(run_cli):
    result = run_cli("check", str(SPECS / "lift_2d.yaml"), "--set", "phases.lift.nodes=lots")
    assert result.returncode == 1
    assert "--set phases.lift.nodes=lots" in result.stderr


def test_usage_error_is_exit_2(run_cli):
    assert run_cli("check").returncode == 2
    assert run_cli("frobnicate").returncode == 2


def test_plugins_list_and_show(run_cli):
    listing = run_cli("plugins", "list")
    assert listing.returncode == 0
    for name in ("torque_squared", "zmp_in_support", "sagittal-14dof", "example.velocity_squared"):
        assert name in listing.stdout
    shown = run_cli("plugins", "show", "torque_squared")
    assert shown.returncode == 0 and "eq. 9" in shown.stdout and '"normalize"' in shown.stdout
    missing = run_cli("plugins", "show", "torque_sqared")
    assert missing.returncode == 4 and "did you mean 'torque_squared'" in missing.stderr


def test_schema_command(run_cli):
    result = run_cli("schema")
    schema = json.loads(result.stdout)
    assert "Cost_example_velocity_squared" in schema["$defs"], "the default schema includes installed plugins"
    builtin = json.loads(run_cli("schema", "--builtin").stdout)
    assert not any("example" in name for name in builtin["$defs"])


def test_skeleton_show_and_mjcf(run_cli, tmp_path):
    shown = run_cli("skeleton", "show", "sagittal-14dof", "--stature", "1.8", "--mass", "80")
    assert shown.returncode == 0 and "knee_r" in shown.stdout and "80.000 kg" in shown.stdout
    out = tmp_path / "lift.xml"
    result = run_cli("skeleton", "mjcf", str(SPECS / "lift_2d.yaml"), "-o", str(out))
    assert result.returncode == 0
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nv == 14 + 1 and model.nbody == 1 + 12 + 1  # world, 12 moving bodies, the level box on its hinge
    assert model.joint("box_level").qposadr[0] == model.joint("elbow").qposadr[0] + 1  # after its hand's DOFs
    rigid = tmp_path / "rigid.xml"
    assert run_cli("skeleton", "mjcf", str(SPECS / "lift_2d.yaml"), "-o", str(rigid),
                   "--set", "load.grip.orientation=rigid").returncode == 0
    assert mujoco.MjModel.from_xml_path(str(rigid)).nbody == 1 + 12 + 1  # welded to the forearm-hand


def test_internal_errors_are_reported_as_bugs(run_cli, tmp_path):
    """An unexpected exception says 'bug', exits 70 and hides the traceback unless MOTIONSPEC_DEBUG is set."""
    code = ("import motionspec.cli.app as a, motionspec.spec.loader as l\n"
            "def boom(*x, **k): raise ZeroDivisionError('x')\n"
            "l.load_spec = boom\n"
            "import sys; sys.argv=['motionspec','check','whatever.yaml']; a.main()\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 70
    assert "bug in motionspec" in result.stderr and "Traceback" not in result.stderr
