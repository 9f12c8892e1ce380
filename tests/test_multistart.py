"""``solver.multistart``: one phase solved from several starts with one oracle, the best converged start kept.

A five-link move with a free duration and a cost with two wells in T (a test-only plugin) has two local
optima whose basins are known: from T = 1.1 s the solver reaches the higher one (T near 1 s); perturbed
starts reach the lower one (T near 2 s; with seed 1 the second start does).  The tests check that

* ``starts: 1`` is today's solve exactly (the same iterate, bit for bit, and the same iterations);
* several starts are all recorded (summary.json, the console line) and the lowest converged one is kept;
* the plausibility report warns when the converged starts disagree, with the objectives' range, and not when
  they agree (one well);
* the starting points: the first is the guess itself, the others stay inside the joints' ranges and the
  bounds, and a start's point does not depend on how many starts there are;
* a bad value is a located spec error; multistart with the simultaneous strategy is refused.
Each solve takes well under a second (7 nodes, 5 control points per DOF).
"""

from __future__ import annotations

import numpy as np
import pytest

from five_link_move import move_spec


def _plugins():
    from motionspec.plugin import CostTerm, PluginParams

    class Speed(CostTerm):
        """sum_i q-dot_i^2 (rad^2/s^2): for a fixed T its optimal motion is unique, and it falls as A / T."""

        def integrand(self, ctx, k):
            total = 0.0
            for dof in ctx.skeleton.dof_names:
                total = total + ctx.qd(k, dof) ** 2
            return total

    class TwoWells(CostTerm):
        """depth (T - 1)^2 (T - 2)^2 (T in s): wells at 1 and 2 s; with the speed's A / T the one at 2 s is lower."""

        mode = "value"

        class Params(PluginParams):
            depth: float

        def value(self, ctx):
            T = ctx.duration
            return self.params.depth * (T - 1.0) ** 2 * (T - 2.0) ** 2

    return {"test.speed": Speed, "test.two_wells": TwoWells}


@pytest.fixture(scope="module")
def registered():
    from motionspec.registry import costs

    plugins = _plugins()
    for name, cls in plugins.items():
        costs.register(name, cls)
    yield
    for name in plugins:
        costs.unregister(name)


def _task(multistart: str = "", depth: float = 20.0):
    from motionspec.spec.loader import load_spec_text

    return load_spec_text(_text(depth, f"  multistart: {multistart}" if multistart else ""), "two_wells.yaml")


def _text(depth: float, solver_extra: str = "") -> str:
    return move_spec("two_wells", duration="{lower: 0.5 s, upper: 2.5 s, initial: 1.1 s}", control_points=5, nodes=7,
                     costs=["name: test.speed", f"name: test.two_wells\nparams: {{depth: {depth}}}"], tol="1.0e-9",
                     solver_extra=solver_extra)


def test_one_start_is_the_usual_solve_exactly(registered):
    from motionspec.pipeline import solve_phase

    usual = solve_phase(_task(), "move")
    one = solve_phase(_task("{starts: 1}"), "move")
    assert usual.status.value == one.status.value == "optimal"
    assert np.array_equal(usual.result.x, one.result.x)
    assert usual.result.iterations == one.result.iterations
    assert usual.result.objective == one.result.objective
    assert "multistart" not in usual.extra
    runs = one.extra["multistart"]["runs"]
    assert one.extra["multistart"]["kept"] == 0 and len(runs) == 1
    assert runs[0]["objective"] == usual.result.objective and runs[0]["iterations"] == usual.result.iterations


def test_several_starts_are_recorded_and_the_best_is_kept_with_a_warning(registered, tmp_path):
    import motionspec
    from motionspec.api.progress import starts_line
    from motionspec.pipeline import solve_phase
    from motionspec.results.checks import check_directory

    usual = solve_phase(_task(), "move")
    assert usual.problem.split(usual.result.x)[1] == pytest.approx(1.0, abs=0.1)  # the higher well
    result = motionspec.solve(_task("{starts: 4, seed: 1, spread: 0.5}"), out=tmp_path / "out", progress=False,
                              cache=False)
    phase = result.summary.phases[0]
    multistart = phase.multistart
    assert multistart is not None and multistart.starts == 4 and multistart.spread == 0.5
    runs = multistart.runs
    assert [r.start for r in runs] == [0, 1, 2, 3]
    assert runs[0].objective == usual.result.objective and runs[0].iterations == usual.result.iterations
    assert all(r.iterations > 0 and r.duration_s is not None for r in runs)
    converged = [r for r in runs if r.status.converged]
    lowest = min(r.objective for r in converged)
    kept = runs[multistart.kept]
    assert multistart.kept != 0 and kept.objective == lowest  # a perturbed start found the lower well ...
    assert phase.objective == pytest.approx(kept.objective, rel=1e-12)  # ... and the results are that start
    assert all(r.objective > lowest + 1e-9 * abs(lowest) for r in runs[:multistart.kept])  # the first such start
    assert phase.duration_s == pytest.approx(2.0, abs=0.1)
    assert phase.objective < usual.result.objective - 0.1
    assert phase.wall_time_s.solve == pytest.approx(sum(r.solve_s for r in runs))
    check = next(c for c in phase.checks if c.name == "local_optima")
    assert check.status == "warn" and check.value > 0.1
    warning = next(w for w in result.summary.checks.warnings if "local optima" in w)
    assert f"over {len(converged)} converged of 4 starts" in warning
    assert f"{min(r.objective for r in converged):.6g} to {max(r.objective for r in converged):.6g}" in warning
    again = check_directory(tmp_path / "out")  # the check from a results directory read back: the same
    assert [c for c in again["phases"]["move"] if c["name"] == "local_optima"][0]["value"] == check.value
    line = starts_line(phase.model_dump(mode="json")["multistart"])
    assert line.startswith(f"4 starts, kept start {multistart.kept}: 0: optimal")


def test_starts_that_agree_give_no_warning(registered):
    from motionspec.pipeline import solve_phase
    from motionspec.results.checks import local_optima

    outcome = solve_phase(_task("{starts: 3, spread: 0.5}", depth=0.0), "move")  # one well: the speed's optimum
    record = outcome.extra["multistart"]
    assert [r["status"] for r in record["runs"]] == ["optimal"] * 3
    found = local_optima(record)
    assert found["status"] == "ok" and found["value"] < 1e-6, found


def test_start_points_stay_in_the_ranges_and_do_not_depend_on_the_count(registered):
    from motionspec.compile.problem import build_problem
    from motionspec.nlp.multistart import start_points

    problem = build_problem(_task(), "move")
    points = start_points(problem, 5, seed=3, spread=1.0)
    assert np.array_equal(points[0], problem.x0)
    assert len({p.tobytes() for p in points}) == 5
    for x in points:
        assert np.all(x >= problem.x_lower) and np.all(x <= problem.x_upper)
        P, _ = problem.split(x)
        for d, name in enumerate(problem.skeleton.dof_names):
            lo, hi = next(j.limits for j in problem.skeleton.joints if j.name == name)
            assert np.all(P[d] >= min(lo, *problem.split(problem.x0)[0][d]) - 1e-12)
            assert np.all(P[d] <= max(hi, *problem.split(problem.x0)[0][d]) + 1e-12)
    assert np.array_equal(start_points(problem, 3, seed=3, spread=1.0)[2], points[2])
    assert not np.array_equal(start_points(problem, 3, seed=4, spread=1.0)[2], points[2])


def test_bad_values_are_located_spec_errors(registered):
    from motionspec.errors import SpecError

    for bad, field in (("{starts: 0}", "starts"), ("{starts: 2, spread: 0}", "spread"), ("{starts: 2, sead: 1}", "sead")):
        with pytest.raises(SpecError) as info:
            _task(bad)
        diagnostic = info.value.diagnostics[0]
        assert diagnostic.path[:3] == ("solver", "multistart", field), diagnostic
        assert diagnostic.line is not None and diagnostic.file == "two_wells.yaml"


def test_multistart_is_refused_with_the_simultaneous_strategy(registered):
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    text = _text(0.0, "  multistart: {starts: 2}")
    with pytest.raises(SpecError) as info:
        load_spec_text(text + "solve: {strategy: simultaneous}\n", "two_wells.yaml")
    assert any(d.path == ("solver", "multistart") and "simultaneous" in d.message for d in info.value.diagnostics)


def test_the_warning_of_a_maximum_weight_task_and_of_an_anchor_names_what_differs():
    """The check on a summary's records alone (as ``check_directory`` reads them back): the load weights' range
    for a free mass; an anchor's starts (``anchors.multistart``) named by the anchor's term."""
    from motionspec.results.checks import _optima

    def run(start, objective, weight, status="optimal"):
        return {"start": start, "status": status, "iterations": 40, "objective": objective, "load_weight_N": weight}

    record = {"starts": 3, "kept": 1, "runs": [run(0, -0.78191, 169.74), run(1, -0.806958, 197.2),
                                                run(2, -0.5, 49.0, "iteration_limit")]}
    same = {"starts": 2, "kept": 0, "runs": [run(0, 1.0, None), run(1, 1.0 + 1e-7, None)]}
    checks = _optima({"multistart": record, "anchors": {"multistart": {"effort": record, "log_weight": same}}})
    assert [c["status"] for c in checks] == ["warn", "warn", "ok"]
    assert checks[0]["explanation"].startswith("local optima: objectives from -0.806958 to -0.78191 over 2 "
                                               "converged of 3 starts; load weight from 169.7 to 197.2 N; kept start 1")
    assert checks[1]["anchor"] == "effort" and "local optima (the anchor minimizing effort)" in checks[1]["explanation"]
    assert checks[2]["value"] < 1e-6
    assert _optima({"multistart": {"starts": 1, "kept": 0, "runs": [run(0, 1.0, None)]}}) == []


def test_an_interrupt_during_a_later_start_keeps_the_starts_so_far(registered):
    """SIGINT in start 1: the solve stops there with its iterate (as one start would), the later starts are skipped."""
    import os
    import signal

    from motionspec.errors import Interrupted
    from motionspec.pipeline import solve_phase

    current = []

    def progress(phase, event, data):
        if event == "start":
            current.append(data["index"])
        if event == "iteration" and current == [0, 1] and data["iteration"] == 2:
            os.kill(os.getpid(), signal.SIGINT)

    with pytest.raises(Interrupted) as info:
        solve_phase(_task("{starts: 3, seed: 1, spread: 0.5}"), "move", progress=progress)
    outcome = info.value.outcomes[-1]
    runs = outcome.extra["multistart"]["runs"]
    assert [r["status"] for r in runs] == ["optimal", "interrupted"] and outcome.status.value == "interrupted"
    assert outcome.extra["multistart"]["kept"] == 1 and current == [0, 1]


def test_auto_resolving_to_simultaneous_is_refused_as_the_solve_resolves_it():
    """'auto' is decided as ``SolveSpec.resolved`` decides it: a task-level objective with anchor normalization
    that every phase replaces with its own does not make the task sequential (the check said it did, and the
    multistart was then silently ignored by the one-NLP route)."""
    from ruamel.yaml import YAML

    from conftest import SPECS
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec_text

    yaml = YAML()
    doc = yaml.load((SPECS / "box_delivery_2d.yaml").read_text())
    for phase in doc["phases"].values():
        phase.setdefault("objective", {"normalize": "none"})
    doc["objective"] = {"weighted_sum": {"terms": {"effort": 1.0}, "normalize": "anchor"}}
    doc["solver"]["multistart"] = {"starts": 2}
    import io

    buffer = io.StringIO()
    yaml.dump(doc, buffer)
    with pytest.raises(SpecError) as info:
        load_spec_text(buffer.getvalue(), str(SPECS / "box_delivery_2d.yaml"))
    assert [d.path for d in info.value.diagnostics] == [("solver", "multistart")]


def test_a_task_built_in_code_is_refused_too():
    """``load_spec`` refuses multistart with the one-NLP route; a ``TaskSpec`` built without it must not get one
    start silently either."""
    from conftest import SPECS
    from motionspec.pipeline import solve_task
    from motionspec.spec.loader import load_spec
    from motionspec.spec.models import MultistartSpec

    task = load_spec(SPECS / "box_delivery_2d.yaml")
    task.solver.multistart = MultistartSpec(starts=2)
    with pytest.raises(ValueError, match="simultaneous"):
        solve_task(task)
