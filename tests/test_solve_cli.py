"""'motionspec solve' behaviour: exit codes, partial results, overrides, cache, plugins, the compile command."""

from __future__ import annotations

import json
import textwrap

import pytest

from conftest import SPECS

FAST = ["--set", "phases.lift.nodes=9"]


@pytest.mark.parametrize("overrides, status", [
    (["solver.options.max_iter=2"], "iteration_limit"),
    # heel pinned 40 cm in front of the ball of the same foot: no posture can satisfy both
    (["phases.lift.constraints[2].params.targets[0].x=0.55"], "infeasible"),
])
def test_not_converged_exits_3_and_still_writes_results(run_cli, tmp_path, overrides, status):
    out = tmp_path / "out"
    sets = [a for o in overrides for a in ("--set", o)]
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "--no-cache", *FAST, *sets)
    assert result.returncode == 3, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    phase = summary["phases"][0]
    assert summary["status"] == phase["status"] == status
    if status == "iteration_limit":
        assert phase["iterations"] == 2
        return
    assert phase["worst_violations"], "the violated constraints are named"
    assert {"term", "row", "violation"} <= set(phase["worst_violations"][0])
    assert (out / "phases" / "lift" / "trajectory.csv").exists()
    assert "violated:" in result.stdout


def test_slsqp_route_reaches_the_same_objective(run_cli, tmp_path):
    objectives = {}
    for solver in ("ipopt", "scipy-slsqp"):
        out = tmp_path / solver
        result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "--no-cache", "-q", *FAST,
                         "--set", f"solver.name={solver}")
        assert result.returncode == 0, result.stdout + result.stderr
        phase = json.loads((out / "summary.json").read_text())["phases"][0]
        assert phase["solver"] == solver and phase["max_constraint_violation"] < 1e-6
        objectives[solver] = phase["objective"]
    assert objectives["ipopt"] == pytest.approx(objectives["scipy-slsqp"], rel=1e-3)


def test_warm_cache_skips_the_build_and_gives_the_same_answer(run_cli, tmp_path):
    env = {"MOTIONSPEC_CACHE_DIR": str(tmp_path / "cache")}
    runs = []
    for name in ("cold", "warm"):
        out = tmp_path / name
        assert run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), "-q", *FAST, env=env).returncode == 0
        runs.append(json.loads((out / "summary.json").read_text())["phases"][0])
    cold, warm = runs
    assert cold["derivative_cache"] == "miss" and warm["derivative_cache"] == "hit"
    assert warm["wall_time_s"]["build"] == 0.0
    assert warm["objective"] == pytest.approx(cold["objective"], rel=1e-12)
    assert warm["iterations"] == cold["iterations"]


def test_default_output_is_never_reused(run_cli, tmp_path):
    for expected in ("lift_2d", "lift_2d-2"):
        result = run_cli("solve", *FAST, "-q", "--no-cache", cwd=str(tmp_path))
        assert result.returncode == 0, result.stderr
        assert (tmp_path / "motionspec-results" / expected / "summary.json").exists()


def test_third_party_cost_in_a_solved_spec(run_cli, tmp_path):
    """plugins/motionspec-example's cost term, named in a spec, is compiled and solved."""
    spec = tmp_path / "with_plugin.yaml"
    text = (SPECS / "lift_2d.yaml").read_text().replace(
        "      - name: torque_squared          # eq. 9, sum over the 11 body joints (i = 4..n)\n        weight: 1.0\n",
        "      - name: torque_squared\n        weight: 1.0\n"
        "      - name: example.velocity_squared\n        weight: 0.001\n"
        "        params: {joints: [lumbar, shoulder, elbow], scale: 2.0}\n")
    assert "example.velocity_squared" in text
    spec.write_text(text)
    out = tmp_path / "out"
    result = run_cli("solve", str(spec), "-o", str(out), "-q", "--no-cache", *FAST)
    assert result.returncode == 0, result.stdout + result.stderr
    costs = json.loads((out / "summary.json").read_text())["phases"][0]["costs"]
    assert costs["example.velocity_squared"]["value"] > 0
    assert costs["example.velocity_squared"]["weight"] == 0.001


def test_compile_pprint_and_nl_export(run_cli, tmp_path):
    nl = tmp_path / "lift.nl"
    result = run_cli("compile", str(SPECS / "lift_2d.yaml"), "--phase", "lift", "--pprint", "--nl", str(nl), *FAST)
    assert result.returncode == 0, result.stderr
    assert "qdd" in result.stdout and "con_torque_limits" in result.stdout
    assert nl.exists() and nl.stat().st_size > 1000
    assert nl.read_text().startswith("g")  # the NL header


def test_graph_edges_are_reported_not_ignored(run_cli, tmp_path):
    spec = tmp_path / "graph.yaml"
    spec.write_text((SPECS / "lift_2d.yaml").read_text() + textwrap.dedent("""
        graph:
          edges:
            - {from: lift.end, to: lift.end, type: continuity}   # an end joined to itself
    """))
    result = run_cli("solve", str(spec), "-o", str(tmp_path / "o"), "-q")
    assert result.returncode == 1 and "graph" in result.stderr and "Traceback" not in result.stderr


def test_bad_solver_option_is_a_clear_error(run_cli, tmp_path):
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(tmp_path / "o"), "-q", "--no-cache", *FAST,
                     "--set", "solver.options.not_an_option=3")
    assert result.returncode == 1
    assert "solver.options.not_an_option" in result.stderr and "Traceback" not in result.stderr


def test_an_integer_for_a_real_option_is_taken_quietly(run_cli, tmp_path):
    """YAML's 10 for a real IPOPT option: set as 10.0, without IPOPT's type complaint on the console."""
    result = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(tmp_path / "o"), "--no-cache", *FAST,
                     "--set", "solver.options.nlp_scaling_max_gradient=10")
    assert result.returncode in (0, 3), result.stderr
    assert "Tried to set Option" not in result.stdout + result.stderr


def test_ipopt_words_on_a_rejected_option_reach_the_error():
    """An option of the wrong kind altogether: the error names it and carries IPOPT's reason."""
    import cyipopt

    from motionspec.nlp.solvers import SolverOptionError, _set_option

    class Tiny:
        def objective(self, x):
            return float(x @ x)

        def gradient(self, x):
            return 2 * x

    problem = cyipopt.Problem(n=2, m=0, problem_obj=Tiny(), lb=[-1, -1], ub=[1, 1])
    with pytest.raises(SolverOptionError, match=r"solver.options.max_iter = 'many'.*IPOPT: .*max_iter"):
        _set_option(problem, "max_iter", "many")


def test_what_others_print_while_an_option_is_set_is_not_lost(capfd):
    """The capture of IPOPT's descriptor 1 is process-wide: another thread's output in the window is passed on."""
    import os

    from motionspec.nlp.solvers import _set_option

    class Problem:
        def add_option(self, key, value):
            os.write(1, b"a worker thread's line\n")  # as if printed by another thread meanwhile

    _set_option(Problem(), "tol", 1e-6)
    assert "a worker thread's line" in capfd.readouterr().out
