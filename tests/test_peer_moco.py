"""The problem ``benchmarks/peer_moco.py`` hands to OpenSim Moco is motionspec's: the bounds, postures and
strengths of the spec it solves, and a model whose inverse dynamics (OpenSim's) equals ours with the
level-held box (the box as a point mass at the grip).  OpenSim runs in a subprocess (``opensim_worker.py``);
without it that test is skipped.  The Moco solve itself takes minutes and is not run here."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import random_states

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module")
def peer(tmp_path_factory):
    """The benchmark module and its problem data, from the spec it writes."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import peer_moco
    finally:
        sys.path.remove(str(BENCHMARKS))
    spec = tmp_path_factory.mktemp("peer") / "spec.yaml"
    spec.write_text(json.dumps(peer_moco.effort_spec(12, 61)))
    return peer_moco, peer_moco.problem_data(spec)


def test_moco_bounds_and_postures_are_the_specs(peer):
    """Table 2's included-angle limits become the coordinates' bounds (the preset's ranges), in OpenSim's signs;
    the start and end values are lift_2d_moo.yaml's postures."""
    from motionspec.skeleton.presets.sagittal5 import RANGE_DEG

    _, data = peer
    joints = {j["dof"]: j for j in data["joints"]}
    assert set(joints) == set(RANGE_DEG)
    for dof, (lo, hi) in RANGE_DEG.items():
        j = joints[dof]
        assert np.allclose(j["bounds"], sorted((j["sign"] * lo * math.pi / 180, j["sign"] * hi * math.pi / 180)))
        assert j["bounds"][0] <= j["start"] <= j["bounds"][1] and j["bounds"][0] <= j["end"] <= j["bounds"][1]
    assert math.isclose(joints["hip"]["start"], 111 * math.pi / 180)  # hip -111 deg, OpenSim's flexion positive
    assert math.isclose(joints["shoulder"]["end"], 91.1 * math.pi / 180)
    assert joints["knee"]["strength"] == 465.7 and data["duration"] == 1.5


@pytest.mark.skipif(importlib.util.find_spec("opensim") is None, reason="the optional 'opensim' package is not "
                    "installed (pip install motionspec[peer])")
def test_moco_model_inverse_dynamics_matches_ours_with_the_level_box(peer, tmp_path):
    """OpenSim's generalized forces of the benchmark's model (the box a point mass welded at the grip) equal
    motionspec's with its level-held box, on random states: the two solvers move the same system."""
    from test_export_opensim import opensim

    module, data = peer
    skeleton, load = data["skeleton"], data["load"]
    assert type(load).__name__ == "LevelLoad" and load.mass > 4
    (tmp_path / "model.osim").write_text(module.moco_model_text(skeleton, load))
    states = list(random_states(skeleton, 6, seed=5))
    signs = {j["dof"]: (j["coordinate"], j["sign"]) for j in data["joints"]}
    request = [{"time": 0.0, "values": {signs[d][0]: [signs[d][1] * v[i] for v in (q, qd, qdd)]
                                        for i, d in enumerate(skeleton.dof_names)}} for q, qd, qdd in states]
    answer = opensim("inverse_dynamics", tmp_path, model=str(tmp_path / "model.osim"), states=request)
    worst = 0.0
    for (q, qd, qdd), theirs in zip(states, answer["tau"]):
        ours = skeleton.inverse_dynamics(q, qd, qdd, loads=[load])
        for i, d in enumerate(skeleton.dof_names):
            name, sign = signs[d]
            worst = max(worst, abs(theirs[name] - sign * ours[i]) / max(1.0, abs(ours[i])))
    assert worst < 1e-8, f"largest relative difference {worst:.2e}"
