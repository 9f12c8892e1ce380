"""The cyclic garbage collector is paused while a phase is built (``compile.gc_pause``) and resumes after."""

from __future__ import annotations

import gc
import threading

import pytest

from conftest import SPECS


@pytest.fixture
def collector_on():
    was = gc.isenabled()
    gc.enable()
    yield
    if not was:
        gc.disable()


def test_paused_gc_nests_and_resumes(collector_on):
    from motionspec.compile.gc_pause import paused_gc

    with paused_gc():
        assert not gc.isenabled()
        with paused_gc():
            assert not gc.isenabled()
        assert not gc.isenabled()  # the outer block still holds it
    assert gc.isenabled()


def test_paused_gc_resumes_after_an_error_and_keeps_a_disabled_collector_off(collector_on):
    from motionspec.compile.gc_pause import paused_gc

    with pytest.raises(ZeroDivisionError), paused_gc():
        1 / 0
    assert gc.isenabled()
    gc.disable()
    with paused_gc():
        pass
    assert not gc.isenabled()  # the caller's choice stays


def test_concurrent_pauses_resume_when_the_last_one_ends(collector_on):
    from motionspec.compile.gc_pause import paused_gc

    inside, release = threading.Event(), threading.Event()

    def other():
        with paused_gc():
            inside.set()
            release.wait(10)

    thread = threading.Thread(target=other)
    thread.start()
    inside.wait(10)
    with paused_gc():
        pass
    assert not gc.isenabled()  # the other thread's block is still open
    release.set()
    thread.join(10)
    assert gc.isenabled()


def test_building_a_phase_runs_no_collection(collector_on, monkeypatch):
    """compile_phase and build_oracle run with the collector off (each on its own, and the pipeline's build of
    both triggers no collection); it is on again after."""
    from motionspec import pipeline
    from motionspec.compile import pyomo_model
    from motionspec.compile.problem import build_problem
    from motionspec.compile.rows import evaluate_rows
    from motionspec.nlp import build
    from motionspec.spec.loader import load_spec

    problem = build_problem(load_spec(SPECS / "lift_2d.yaml", ["phases.lift.nodes=5"]), "lift")
    seen = []

    def spy(owner, name):
        original = getattr(owner, name)

        def wrapped(*args, **kwargs):
            seen.append((name, gc.isenabled()))
            return original(*args, **kwargs)

        monkeypatch.setattr(owner, name, wrapped)

    spy(pyomo_model, "_design_variables")  # called inside compile_phase
    spy(build, "_leaves")  # called inside build_oracle
    build.build_oracle(pyomo_model.compile_phase(problem))
    assert seen == [("_design_variables", False), ("_leaves", False)] and gc.isenabled()

    bounds = evaluate_rows(problem, problem.x0)
    collections = []

    def count(phase, info):
        if phase == "start":
            collections.append(info["generation"])

    built = build.build_oracle
    during = []

    def build_and_count(*args, **kwargs):  # the last step inside the pipeline's pause
        result = built(*args, **kwargs)
        during.append(list(collections))
        return result

    monkeypatch.setattr(build, "build_oracle", build_and_count)
    from motionspec.compile import gc_pause

    monkeypatch.setattr(gc_pause, "_pending", False)  # the full collection on entry after the build above: tested below
    gc.callbacks.append(count)
    try:
        oracle, _ = pipeline._oracle(problem, bounds, "ipopt", lambda *_: None)
        gc.collect()  # the callback itself works
    finally:
        gc.callbacks.remove(count)
    assert during == [[]] and collections[-1] == 2
    assert oracle.n_x == problem.n_x and gc.isenabled()


def test_objects_of_a_pause_go_to_the_oldest_generation(collector_on):
    """After the block its objects are neither in the young generation nor counted towards its next collection,
    and they are still collected (a cycle made inside is freed by a full collection)."""
    import weakref

    from motionspec.compile.gc_pause import paused_gc

    class Node:
        pass

    gc.collect()
    with paused_gc():
        kept = [[i] for i in range(20_000)]
        cycle = Node()
        cycle.self = cycle
        alive = weakref.ref(cycle)
        del cycle
    assert gc.get_count()[0] < 100 and gc.get_freeze_count() == 0
    assert any(o is kept[7] for o in gc.get_objects(generation=2))
    assert not any(o is kept[7] for o in gc.get_objects(generation=0))
    assert alive() is not None
    gc.collect()
    assert alive() is None


def test_the_next_pause_collects_what_the_last_one_left(collector_on):
    """Builds one after another (a sweep's worker) do not pile up their models' cyclic garbage: entering a block
    after an earlier one ended runs a full collection first (the objects skipped the generation by which the
    collector schedules its own)."""
    import weakref

    from motionspec.compile.gc_pause import paused_gc

    class Model:
        pass

    refs = []
    for _ in range(3):
        with paused_gc():
            alive = [r for r in refs if r() is not None]
            assert len(alive) <= 1 and all(r is refs[-1] for r in alive) if refs else True
            model = Model()
            model.self = model  # garbage in a cycle once the name goes
            model.payload = [[i] for i in range(5_000)]
            refs.append(weakref.ref(model))
            del model
    with paused_gc():
        assert all(r() is None for r in refs)
