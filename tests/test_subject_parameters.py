"""Subject sweeps share one oracle (issue 15): the subject's numbers are NLP parameters.

* Two subjects solved with one cache directory: the second is a derivative-cache hit (``summary.json``)
  and gives the objective and the trajectory of its own ``--no-cache`` solve.
* A term that declares ``subject_parametric`` but bakes a subject number into an expression (where the
  check at the guess alone cannot see it) is caught by the check at a random point: the second subject
  is built anew and solves its own problem.
* A phase with a term that does not declare itself parametric keeps the subject in the structure key.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from conftest import SPECS, lift_with_constraint

NODES = ["phases.lift.nodes=11"]
SECOND = ["skeleton.subject.stature=1.60 m", "skeleton.subject.mass=57 kg", "skeleton.subject.sex=female"]
BAKED_TERM = "test_baked_subject"


@pytest.fixture()
def fresh(monkeypatch, tmp_path):
    """A cache directory of the test's own and no oracle of an earlier solve in memory."""
    from motionspec import pipeline

    monkeypatch.setattr(pipeline, "_RECENT", type(pipeline._RECENT)())
    monkeypatch.setenv("MOTIONSPEC_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path


def _solve(spec, overrides, out, cache=True):
    from motionspec import pipeline
    from motionspec.api.run import read_task, solve_loaded

    pipeline._RECENT.clear()  # each solve as its own process would: the cache on disk, nothing in memory
    task, source = read_task(str(spec), [*NODES, *overrides])
    solve_loaded(task, out, source=source, cache=cache, progress=False)
    summary = json.loads((out / "summary.json").read_text())
    (phase,) = summary["phases"]
    return phase


def _trajectory(out) -> np.ndarray:
    with open(out / "phases" / "lift" / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    return np.array([[float(v) for v in row] for row in rows[1:]])


def _same_solution(a_dir, b_dir, a, b):
    assert a["status"] == b["status"] == "optimal"
    assert a["objective"] == pytest.approx(b["objective"], rel=1e-6)
    np.testing.assert_allclose(_trajectory(a_dir), _trajectory(b_dir), rtol=1e-4, atol=1e-4)


def test_a_second_subject_is_a_cache_hit_and_solves_its_own_problem(fresh):
    from motionspec.nlp.subject import structure_key, subject_parametric
    from motionspec.nlp.cache import oracle_key
    from motionspec.spec.loader import load_spec

    spec = SPECS / "lift_2d.yaml"
    one, two = load_spec(spec, NODES), load_spec(spec, [*NODES, *SECOND])
    assert subject_parametric(one, "lift")
    assert structure_key(one, "lift") == structure_key(two, "lift")
    assert oracle_key(one, "lift") != oracle_key(two, "lift")  # the guess keys still tell them apart

    first = _solve(spec, [], fresh / "one")
    assert first["derivative_cache"] == "miss"
    second = _solve(spec, SECOND, fresh / "two")
    assert second["derivative_cache"] == "hit"
    assert second["wall_time_s"]["build"] == 0.0
    alone = _solve(spec, SECOND, fresh / "alone", cache=False)
    assert alone["derivative_cache"] == "off"
    _same_solution(fresh / "two", fresh / "alone", second, alone)
    assert second["objective"] != pytest.approx(first["objective"], rel=1e-3)  # another subject, another optimum


@pytest.fixture()
def baked():
    """A constraint claiming ``subject_parametric`` that multiplies a coordinate by the subject's mass read
    as a number: the row is zero at the guess (its toe joints are straight) for every subject."""
    from motionspec import registry
    from motionspec.registry.plugin import ConstraintTerm, Row

    class BakedSubject(ConstraintTerm):
        """-1000 <= m * q(mtp_r) at the start <= 1000, with the body mass m baked in as a float."""

        subject_parametric = True  # wrongly: it reads ctx.skeleton.total_mass into the expression

        def rows(self, ctx):
            mass = float(ctx.skeleton.total_mass)
            yield Row("start", mass * ctx.q(0, "mtp_r"), -1000.0, 1000.0, s=0.0)

    registry.constraints.register(BAKED_TERM, BakedSubject)
    yield BakedSubject
    registry.constraints.unregister(BAKED_TERM)


def _spec_with_baked_term(tmp_path) -> str:
    return lift_with_constraint(tmp_path, BAKED_TERM, "lift_baked.yaml")


def test_a_baked_subject_number_is_caught_at_the_random_point(fresh, baked):
    from motionspec.compile.problem import build_problem
    from motionspec.compile.rows import evaluate_costs, evaluate_rows
    from motionspec.nlp.subject import check_reused, subject_values
    from motionspec.pipeline import _RECENT
    from motionspec.spec.loader import load_spec

    spec = _spec_with_baked_term(fresh)
    first = _solve(spec, [], fresh / "one")
    assert first["derivative_cache"] == "miss"
    # the oracle of the first subject, given the second's parameters: right at the guess, wrong near it
    task = load_spec(spec, [*NODES, *SECOND])
    problem = build_problem(task, "lift", subject_parameters=True)
    from motionspec.nlp.cache import default_cache
    from motionspec.nlp.subject import structure_key

    entry = default_cache().load(structure_key(task, "lift"))
    assert entry is not None
    oracle = entry.oracle
    oracle.set_parameters(subject_values(problem))
    oracle.set_weights({t.key: t.factor for t in problem.costs})
    rows = evaluate_rows(problem, problem.x0)
    mine = [i for i, t in enumerate(rows.terms) if t == BAKED_TERM]
    assert np.allclose(rows.values[mine], 0.0)  # at the guess the baked number is invisible
    problem_found = check_reused(oracle, problem, rows, evaluate_costs(problem, problem.x0), seed=7)
    assert problem_found is not None and "random point" in problem_found and BAKED_TERM in problem_found

    _RECENT.clear()
    from motionspec.nlp.cache import CacheWarning

    with pytest.warns(CacheWarning, match=BAKED_TERM):
        second = _solve(spec, SECOND, fresh / "two")
    assert second["derivative_cache"] == "miss"  # rejected, built anew for this subject (and stored)
    alone = _solve(spec, SECOND, fresh / "alone", cache=False)
    _same_solution(fresh / "two", fresh / "alone", second, alone)


def test_a_term_that_does_not_declare_keeps_the_subject_in_the_key(baked, monkeypatch):
    from motionspec.nlp.cache import oracle_key
    from motionspec.nlp.subject import structure_key, subject_parametric
    from motionspec.spec.loader import load_spec

    monkeypatch.setattr(baked, "subject_parametric", False)
    spec = SPECS / "lift_2d.yaml"
    text = spec.read_text(encoding="utf-8").replace("    constraints:\n", f"    constraints:\n      - {{name: {BAKED_TERM}}}\n", 1)
    one = load_spec_text_in(text, [])
    two = load_spec_text_in(text, SECOND)
    assert not subject_parametric(one, "lift")
    assert structure_key(one, "lift") == oracle_key(one, "lift") != structure_key(two, "lift")
    plain = load_spec(spec, [])
    assert subject_parametric(plain, "lift") and structure_key(plain, "lift") != oracle_key(plain, "lift")


def load_spec_text_in(text: str, overrides):
    from motionspec.spec.loader import load_spec_text

    return load_spec_text(text, "lift.yaml", overrides)
