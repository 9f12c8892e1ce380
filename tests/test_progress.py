"""The console progress of a solve (``api.progress``): phase k of n, the time left, quiet mode's final status.

The estimate is checked on a made-up event stream with a made-up clock, where the numbers follow from the
definition (``PhaseClock``); then once on a real two-phase solve (tests/test_graph.py's lift and hold).
"""

from __future__ import annotations

import io
from types import SimpleNamespace

import pytest

from motionspec.api.progress import ConsoleProgress, PhaseClock, duration
from motionspec.nlp.status import Status


class Clock:
    """A clock the test moves by hand (seconds)."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def console():
    from rich.console import Console

    return Console(file=io.StringIO(), width=240, highlight=False, soft_wrap=True)


def printed(progress) -> str:
    return progress.out.file.getvalue()


def outcome(name: str, status: Status, iterations: int = 12):
    """What ``_on_done`` reads of a ``PhaseOutcome``."""
    result = SimpleNamespace(status=status, iterations=iterations, objective=1.5, message="Maximum number of "
                             "iterations exceeded", x=[])
    problem = SimpleNamespace(free_duration=False, free_load_mass=False)
    rows = SimpleNamespace(worst=lambda n: [{"term": "rest", "row": "hip_r@start", "value": -0.5, "lower": 0.0,
                                            "upper": 0.0, "violation": 0.5}])
    return SimpleNamespace(name=name, result=result, status=status, problem=problem, rows=rows, cache="off",
                           timings={"build_s": 0.1, "derivative_setup_s": 0.2, "solve_s": 0.3}, extra={})


PLAN = {"phases": ["lift", "carry", "place"], "sizes": {"lift": 10, "carry": 20, "place": 10},
        "strategy": "sequential", "max_iter": 1000}


def test_phase_clock_scales_the_finished_phases_pace_by_size():
    clock = Clock()
    phases = PhaseClock(PLAN["phases"], PLAN["sizes"], clock)
    phases.start("lift")
    assert phases.remaining_s() is None  # nothing finished: no pace yet
    clock.now = 5.0
    phases.end("lift", 5.0)  # 0.5 s per unit of size
    phases.start("carry")
    assert phases.remaining_s() == pytest.approx(0.5 * 20 + 0.5 * 10)
    clock.now = 10.0  # 5 s into the carry: 5 s of its 10 left
    assert phases.remaining_s() == pytest.approx(5.0 + 5.0)
    clock.now = 40.0  # the carry overruns its estimate: nothing of it is counted, never a negative time
    assert phases.remaining_s() == pytest.approx(5.0)
    phases.end("carry", 35.0)  # 40 s for 30 units now
    phases.start("place")
    assert phases.remaining_s() == pytest.approx(40.0 / 30.0 * 10)


def test_durations_read_as_people_read_them():
    assert [duration(s) for s in (3.14, 42.4, 185, 3725)] == ["3.1 s", "42 s", "3 min 05 s", "1 h 02 min"]


def _stream(progress, clock, carry=Status.OPTIMAL):
    """A sequential three-phase solve: lift 5 s, carry (10 iterations) ending with ``carry``'s status, place."""
    progress("box", "plan", PLAN)
    for index, (name, took, status) in enumerate((("lift", 5.0, Status.OPTIMAL), ("carry", 20.0, carry),
                                                  ("place", 4.0, Status.OPTIMAL)), start=1):
        progress(name, "phase_start", {"index": index, "total": 3})
        progress(name, "solve", {"solver": "ipopt", "n_x": 100, "n_g": 80})
        for it in range(11):
            progress(name, "iteration", {"iteration": it, "objective": 1.0, "infeasibility": 0.1})
        clock.now += took
        progress(name, "done", {"outcome": outcome(name, status)})
        progress(name, "phase_end", {"index": index, "total": 3, "elapsed_s": took})
    outcomes = [outcome("lift", Status.OPTIMAL), outcome("carry", carry, 1000), outcome("place", Status.OPTIMAL)]
    progress("box", "finished", {"outcomes": outcomes, "elapsed_s": clock.now})


def test_progress_says_phase_k_of_n_and_the_time_left():
    clock = Clock()
    progress = ConsoleProgress(out=console(), clock=clock)
    _stream(progress, clock)
    text = printed(progress)
    assert "box: 3 phases solved one after another: lift, carry, place" in text
    assert "phase 1 of 3: lift (the time left is estimated once a phase is solved)" in text
    # lift: 5 s for 10 units; carry 20 and place 10 units at that pace
    assert "phase 2 of 3: carry (about 15 s left, from 5.0 s for the 1 phase solved, scaled by size)" in text
    # lift and carry: 25 s for 30 units; place 10 units
    assert "phase 3 of 3: place (about 8.3 s left, from 25 s for the 2 phases solved, scaled by size)" in text
    assert "box: optimal (3 phases in 29 s)" in text


def test_quiet_progress_prints_the_failures_and_the_final_status_only():
    clock = Clock()
    progress = ConsoleProgress(quiet=True, out=console(), clock=clock)
    _stream(progress, clock, carry=Status.ITERATION_LIMIT)
    lines = printed(progress).splitlines()
    assert lines[0].startswith("carry: iteration_limit after 12 iterations")
    assert "    solver: Maximum number of iterations exceeded" in lines
    assert any(line.startswith("    violated: rest hip_r@start") for line in lines)
    assert lines[-1] == "box: NOT CONVERGED (1 of 3 phases in 29 s: carry: iteration_limit after 1000 iterations)"
    assert not [line for line in lines if line.startswith(("phase ", "lift", "place", "      iter"))], lines


def test_quiet_progress_of_a_converged_task_is_one_line():
    clock = Clock()
    progress = ConsoleProgress(quiet=True, out=console(), clock=clock)
    _stream(progress, clock)
    assert printed(progress).splitlines() == ["box: optimal (3 phases in 29 s)"]


def test_one_nlp_bounds_the_time_left_by_the_pace_of_its_iterations():
    clock = Clock()
    progress = ConsoleProgress(out=console(), clock=clock)
    progress("box", "plan", {**PLAN, "strategy": "simultaneous"})
    progress("box", "solve", {"solver": "ipopt", "n_x": 300, "n_g": 200})
    clock.now = 2.0
    progress("box", "iteration", {"iteration": 10, "objective": 1.0, "infeasibility": 0.1})
    text = printed(progress)
    assert "box: 3 phases (lift, carry, place) in one NLP (simultaneous strategy)" in text
    assert "at most 1000 iterations (max_iter)" in text
    assert "2.0 s (at most 3 min 18 s left at this pace)" in text  # 0.2 s per iteration, 990 to go
    assert "phase 1 of 3" not in text


def test_a_real_two_phase_solve_reports_phase_k_of_n_and_the_final_status(tmp_path):
    import motionspec
    from test_graph import TWO_PHASES

    spec = tmp_path / "two.yaml"
    spec.write_text(TWO_PHASES)
    progress = ConsoleProgress(out=console())
    result = motionspec.solve(spec, set={"solve.strategy": "sequential"}, out=tmp_path / "out", progress=progress)
    text = printed(progress)
    assert result.converged
    assert "phase 1 of 2: lift (the time left is estimated once a phase is solved)" in text
    assert "phase 2 of 2: hold (about " in text and "for the 1 phase solved" in text
    assert f"{result.summary.task}: optimal (2 phases in " in text

    quiet = ConsoleProgress(quiet=True, out=console())
    failed = motionspec.solve(spec, set={"solve.strategy": "sequential", "solver.options.max_iter": 3},
                              out=tmp_path / "failed", progress=quiet)
    lines = printed(quiet).splitlines()
    assert not failed.converged
    assert lines[-1].startswith(f"{failed.summary.task}: NOT CONVERGED (2 of 2 phases in ")
    assert "lift: iteration_limit after 3 iterations" in lines[-1]
    assert not [line for line in lines if line.startswith("phase ")]


def test_the_console_names_the_lumbar_limit_its_verdict_is_about():
    """Above 6400 N the line gives that limit and the time above it (and the action limit's), not 3400 N."""
    from motionspec.api.progress import ergonomics_lines

    lumbar = {"joint": "lumbar", "level": "L5/S1", "action_limit_n": 3400.0, "maximum_permissible_limit_n": 6400.0,
              "peak_compression_n": 9808.0, "peak_shear_n": -715.0, "time_above_action_limit_s": 0.97,
              "time_above_maximum_permissible_limit_s": 0.19, "verdict": "above the maximum permissible limit"}
    (line,) = [x for x in ergonomics_lines({"lumbar": lumbar}) if "lumbar load" in x]
    assert "above the maximum permissible limit (6400 N) for 0.19 s (above the action limit, 3400 N, for 0.97 s)" in line
    action = {**lumbar, "peak_compression_n": 4600.0, "verdict": "above the action limit",
              "time_above_maximum_permissible_limit_s": 0.0}
    (line,) = [x for x in ergonomics_lines({"lumbar": action}) if "lumbar load" in x]
    assert "above the action limit (3400 N) for 0.97 s; shear 715 N" in line


def test_the_one_nlp_reports_the_tasks_objective_and_worst_rows():
    """A task solved as one NLP: the console shows its total objective and the worst rows of every phase and
    seam (its first phase's alone hid a 0.18 m/s no_slip row of another phase behind 1e-8 residues)."""
    import numpy as np

    from motionspec.compile.rows import RowTable
    from motionspec.graph.simultaneous import _worst_rows

    def table(term, values):
        n = len(values)
        return RowTable([term] * n, [f"{term}@{k}" for k in range(n)], np.zeros(n), np.zeros(n), np.array(values))

    rows = {"lift": table("rest", [1e-8, 0.0]), "carry": table("no_slip", [0.0, 0.18, -0.02])}
    worst = _worst_rows(rows, table("edge_0", [0.05]), count=3)
    assert [(w["term"], w["row"]) for w in worst] == [("carry: no_slip", "no_slip@1"), ("edge_0", "edge_0@0"),
                                                      ("carry: no_slip", "no_slip@2")]
    progress = ConsoleProgress(out=console())
    progress("delivery", "done", {"outcome": outcome("lift", Status.ITERATION_LIMIT), "objective": 21.65,
                                  "worst": worst})
    text = printed(progress)
    assert "objective 21.65;" in text and "carry: no_slip no_slip@1: 0.18" in text and "hip_r@start" not in text
