"""A solve reports what the written solution is, never what a wrong oracle or the solver's word says.

* A third-party term relating every node to the middle one (the rows that
  the old fingerprint merged with a flipped sign) solves to a solution whose
  own rows hold.
* A corrupted oracle is caught by the per-solve check: an internal error
  naming the term, with no "optimal" anywhere.
* A converged status whose written rows violate their bounds is exit 3.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SPECS, lift_with_constraint

MIDDLE_TERM = "test_from_middle"


@pytest.fixture()
def from_middle():
    from motionspec import registry
    from motionspec.registry.plugin import ConstraintTerm, PluginParams, Row

    class FromMiddle(ConstraintTerm):
        """lower <= q(k, lumbar) - q(mid, lumbar) <= upper at every node k (asymmetric: a sign flip matters)."""

        class Params(PluginParams):
            lower: float = -0.08
            upper: float = 0.3

        def rows(self, ctx):
            mid = ctx.n_nodes // 2
            for k in range(ctx.n_nodes):
                if k != mid:
                    yield Row(f"lumbar@{k}", ctx.q(k, "lumbar") - ctx.q(mid, "lumbar"),
                              self.params.lower, self.params.upper, s=None)

    registry.constraints.register(MIDDLE_TERM, FromMiddle)
    yield FromMiddle
    registry.constraints.unregister(MIDDLE_TERM)


def _spec_with_middle_term(tmp_path) -> str:
    return lift_with_constraint(tmp_path, MIDDLE_TERM, "lift_from_middle.yaml")


def test_rows_about_the_middle_node_hold_at_the_solution(tmp_path, from_middle):
    from motionspec.pipeline import solve_task
    from motionspec.spec.loader import load_spec

    task = load_spec(_spec_with_middle_term(tmp_path), ["phases.lift.nodes=11"])
    (outcome,) = solve_task(task)
    assert outcome.status.value == "optimal", outcome.result.message
    rows = outcome.rows
    mine = [i for i, t in enumerate(rows.terms) if t == MIDDLE_TERM]
    assert len(mine) == 10
    assert rows.violations()[mine].max() < 1e-6


def test_a_corrupted_oracle_stops_the_solve_naming_the_term(tmp_path, from_middle, monkeypatch):
    from motionspec.nlp import build
    from motionspec.nlp.verify import OracleMismatch
    from motionspec.pipeline import solve_task
    from motionspec.spec.loader import load_spec

    original = build.build_oracle

    def corrupted(compiled, *args, **kwargs):
        oracle = original(compiled, *args, **kwargs)
        middle_rows = {i for i, r in enumerate(compiled.rows) if r.term == MIDDLE_TERM}
        for cls in oracle.classes:
            if cls.n_rows and middle_rows & set(cls.rows.ravel().tolist()):
                cls.C[-1, : cls.n_z // 2] += 0.1  # a translation error: the first node of one member shifted
        return oracle

    from motionspec import pipeline

    monkeypatch.setattr(build, "build_oracle", corrupted)
    monkeypatch.setattr(pipeline, "_RECENT", type(pipeline._RECENT)())  # no oracle of an earlier test
    task = load_spec(_spec_with_middle_term(tmp_path), ["phases.lift.nodes=11"])
    with pytest.raises(OracleMismatch, match=MIDDLE_TERM) as info:
        solve_task(task)
    assert MIDDLE_TERM in info.value.terms
    assert "initial guess" in str(info.value)


# IPOPT stops at its "acceptable" level after one iteration, with rows still violated by centimetres.
LOOSE = ["solver.options.acceptable_iter=1", "solver.options.acceptable_tol=1e10",
         "solver.options.acceptable_constr_viol_tol=1.0", "solver.options.acceptable_dual_inf_tol=1e10",
         "solver.options.acceptable_compl_inf_tol=1e10", "solver.options.acceptable_obj_change_tol=1e20"]


def test_exit_code_follows_the_written_rows_not_the_solver(run_cli, tmp_path):
    args = [a for o in LOOSE for a in ("--set", o)]
    out = tmp_path / "out"
    done = run_cli("solve", str(SPECS / "lift_2d.yaml"), "-o", str(out), *args)
    assert done.returncode == 3, done.stdout + done.stderr
    assert "Traceback" not in done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "constraints_violated"
    (phase,) = [p for p in summary["phases"] if p["name"] == "lift"]
    assert phase["status"] == "constraints_violated"
    assert "reported 'acceptable'" in phase["solver_message"]
    assert phase["max_constraint_violation"] > 1e-4
    assert np.isfinite(phase["max_constraint_violation"])


def test_a_phase_solved_alone_keeps_the_graphs_conditions_inside_it(monkeypatch):
    """`solve --phase carry`: the repeated step's periodicity comes from the graph, so it must come along."""
    from motionspec import pipeline
    from motionspec.spec.loader import load_spec

    seen = {}

    def capture(task, name, **kwargs):
        seen[name] = [t.key for t in kwargs.get("extra_constraints", ())]
        return name

    monkeypatch.setattr(pipeline, "solve_phase", capture)
    task = load_spec(SPECS / "box_delivery_2d.yaml")
    pipeline.solve_task(task, phases=["carry", "lift"])
    assert seen["carry"], "the carry step lost its periodicity"
    assert seen["lift"] == []


def test_simultaneous_route_checks_its_oracle(monkeypatch):
    """The one-NLP route compares its oracle (phase rows and edge rows) with the numeric rows too."""
    from motionspec.graph.model import PhaseGraph
    from motionspec.graph.simultaneous import solve_simultaneous
    from motionspec.nlp import build
    from motionspec.nlp.verify import OracleMismatch
    from motionspec.spec.loader import load_spec

    original = build.build_oracle

    def corrupted(compiled, *args, **kwargs):
        oracle = original(compiled, *args, **kwargs)
        edge_rows = {i for i, r in enumerate(compiled.rows) if r.term.startswith("edge_")}
        cls = next(c for c in oracle.classes if c.n_rows and edge_rows & set(c.rows.ravel().tolist()))
        cls.C[0, 0] += 0.1
        return oracle

    monkeypatch.setattr(build, "build_oracle", corrupted)
    task = load_spec(SPECS / "box_delivery_2d.yaml",
                     [f"phases.{p}.nodes=5" for p in ("lift", "transition_1", "carry", "transition_2", "unload")])
    with pytest.raises(OracleMismatch, match="edge_"):
        solve_simultaneous(task, PhaseGraph.from_task(task))


def test_threads_do_not_share_recent_oracles():
    """An oracle carries the weights, the subject parameters and the last point's values: a thread reuses
    only the oracles it remembered itself (two Dask threads would otherwise solve with each other's weights)."""
    import threading

    from motionspec import pipeline

    recent = type(pipeline._RECENT)()
    recent["lift"] = "main thread's oracle"
    seen = {}

    def other():
        seen["before"] = "lift" in recent
        recent["lift"] = "other thread's oracle"
        seen["after"] = recent["lift"]

    thread = threading.Thread(target=other)
    thread.start()
    thread.join()
    assert seen == {"before": False, "after": "other thread's oracle"}
    assert recent["lift"] == "main thread's oracle" and len(recent) == 1
    recent.move_to_end("lift")
    recent.clear()
    assert "lift" not in recent and recent.get("lift") is None
