"""Task parameters as design variables: a free load mass and a free duration (paper 001's x = [c, W, T]).

* the time scaling, on a problem whose optimal T is known in closed form;
* the bundled maximum-weight lift (``specs/max_lift_2d.yaml``, about 5 s) solves optimal with W and T
  inside their bounds, bounded by the joints' strengths, and reports them in ``summary.json``;
* a free mass needs a single-phase task (a located spec error).
The derivatives through W and T are checked against finite differences in tests/test_oracle.py
(its ``free-mass`` case).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SPECS
from five_link_move import END, START, move_spec

MAX_LIFT = SPECS / "max_lift_2d.yaml"


def _speed_plus_time_cost():
    from motionspec.plugin import CostTerm, PluginParams

    class SpeedPlusTime(CostTerm):
        """sum_i q-dot_i^2 + c (rad^2/s^2)."""

        class Params(PluginParams):
            c: float

        def integrand(self, ctx, k):
            total = self.params.c
            for dof in ctx.skeleton.dof_names:
                total = total + ctx.qd(k, dof) ** 2
            return total

    return SpeedPlusTime


def test_free_duration_reaches_the_known_optimum(tmp_path):
    """J(T) = A / T + c T has its minimum at T* = sqrt(A / c): q-dot scales by 1/T and the integral by T."""
    import motionspec
    from motionspec.registry import costs

    c = 0.5
    spec = tmp_path / "known_t.yaml"
    spec.write_text(move_spec("known_t", duration="{lower: 0.2 s, upper: 5 s, initial: 0.7 s}", control_points=6,
                              nodes=21, costs=[f"name: test.speed_plus_time\nparams: {{c: {c}}}"], tol="1.0e-10"),
                    encoding="utf-8")
    costs.register("test.speed_plus_time", _speed_plus_time_cost())
    try:
        result = motionspec.solve(spec, out=tmp_path / "out", progress=False, cache=False)
    finally:
        costs.unregister("test.speed_plus_time")
    assert result.status.value == "optimal"
    squared = sum((END[d] - START[d]) ** 2 for d in START)
    expected_T = math.sqrt(squared / c)
    phase = result.phases["move"]
    # 1e-3, not 1e-8: the trapezoid rule on 21 nodes lets the spline go slightly slower at the nodes than
    # between them (measured 1.0e-4 on T); a time-scaling error (a missing or doubled 1/T or T) is O(1).
    assert phase.summary.duration_s == pytest.approx(expected_T, rel=1e-3)
    assert phase.objective == pytest.approx(2.0 * math.sqrt(squared * c), rel=1e-3)


@pytest.fixture(scope="module")
def max_lift(tmp_path_factory):
    import motionspec

    return motionspec.solve(MAX_LIFT, out=tmp_path_factory.mktemp("max") / "lift", progress=False, cache=False)


def test_max_lift_solves_with_interior_weight_and_time(max_lift):
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    assert max_lift.status.value == "optimal"
    phase = max_lift.phases["lift"].summary
    assert phase.load_mass_free
    assert 5.0 + 0.5 < phase.load_mass_kg < 60.0 - 0.5  # decided by the body, not by the bounds
    assert 0.6 + 0.01 < phase.duration_s < 3.0 - 0.01
    gravity = build_skeleton(load_spec(MAX_LIFT).skeleton).gravity
    assert phase.load_weight_N == pytest.approx(phase.load_mass_kg * gravity, rel=1e-12)
    on_disk = json.loads((max_lift.directory / "summary.json").read_text(encoding="utf-8"))
    assert on_disk["phases"][0]["load_mass_kg"] == pytest.approx(phase.load_mass_kg, rel=1e-12)


def test_max_lift_is_bounded_by_the_dynamic_strength(max_lift, tmp_path):
    """W is where a joint reaches its dynamic strength (an active row at the optimum); no joint exceeds it by
    more than 2 % of its peak anywhere on the sampled motion (the rows hold at the nodes); and a stronger
    subject (z = 1.05, paper 001's) lifts a heavier box faster."""
    import motionspec
    from motionspec.dynamics.algebra import numpy_ops
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    skeleton = build_skeleton(load_spec(MAX_LIFT).skeleton)
    phase = max_lift.phases["lift"]
    table = phase.trajectory
    ops = numpy_ops()
    worst = 0.0
    for joint in (j for j in skeleton.joints if j.strength is not None):
        q, qd, tau = (table[f"{kind}.{joint.name}"].to_numpy() for kind in ("q", "qd", "tau"))
        lower, upper = joint.strength.bounds(q, qd, ops)
        peak = joint.strength.strongest
        worst = max(worst, np.max((tau - upper) / peak), np.max((lower - tau) / peak))
    assert -1e-3 < worst < 0.02
    rows = phase.constraints
    strength_rows = rows[rows["term"] == "dynamic_strength"]
    assert (strength_rows["value"].abs() < 1e-4).any()  # active (to IPOPT's tolerance 1e-6 x scaling): it decides W
    stronger = motionspec.solve(MAX_LIFT, set={"skeleton.subject.strength_z": 1.05},
                                out=tmp_path / "stronger", progress=False, cache=False)
    assert stronger.status.value == "optimal"
    assert stronger.phases["lift"].summary.load_mass_kg > phase.summary.load_mass_kg + 1.0
    assert stronger.phases["lift"].summary.duration_s < phase.summary.duration_s


def test_max_lift_trajectory_carries_the_optimal_load(max_lift):
    """The result's ground reaction carries the optimal box, not the spec's starting mass: at rest at both ends
    the impulse of grf.z - (m_body + m_box) g over the lift is zero (the momentum does not change)."""
    from motionspec.skeleton.build import build_skeleton
    from motionspec.spec.loader import load_spec

    skeleton = build_skeleton(load_spec(MAX_LIFT).skeleton)
    phase = max_lift.phases["lift"]
    table = phase.trajectory
    time = table.index.to_numpy() if "time" not in table else table["time"].to_numpy()
    mean_force = np.trapezoid(table["grf.z"].to_numpy(), time) / (time[-1] - time[0])
    assert mean_force == pytest.approx((skeleton.total_mass + phase.summary.load_mass_kg) * skeleton.gravity,
                                       rel=2e-3)
    assert abs(phase.summary.load_mass_kg - 10.16) > 2.0  # so the starting mass would fail the check
    # and at rest in acceleration too at both ends ('rest: {accelerations: true}'): no jolt off the floor
    static = (skeleton.total_mass + phase.summary.load_mass_kg) * skeleton.gravity
    force = table["grf.z"].to_numpy()
    assert force[0] == pytest.approx(static, rel=1e-4) and force[-1] == pytest.approx(static, rel=1e-4)
    assert force.max() > 1.1 * static  # the lift itself still accelerates the body and the box


def test_max_lift_ergonomics_use_the_optimal_load_and_the_dynamic_strength(max_lift):
    """The NIOSH lift weighs the optimal box; percent of strength is taken against the dynamic strength the
    constraint bounds (a joint reaches it: W is decided there); read back from the files, the same numbers."""
    from motionspec.results.ergonomics import ergonomics_directory

    phase = max_lift.phases["lift"].summary
    e = max_lift.ergonomics
    assert e.lifts[0].load_kg == pytest.approx(phase.load_mass_kg, rel=1e-12)
    assert e.lifting_index == pytest.approx(phase.load_mass_kg / e.lifts[0].rwl_kg)
    strength = e.phases["lift"].strength
    dynamic = {dof for dof, j in strength.joints.items() if j.basis == "dynamic"}
    assert dynamic and strength.joints[strength.peak_joint].basis == "dynamic"
    assert 95.0 < strength.peak_percent < 110.0  # active at a node; between the nodes a little above
    again = ergonomics_directory(max_lift.directory)
    assert again["task"]["niosh"]["lifting_index"] == pytest.approx(e.lifting_index, rel=1e-9)
    assert again["phases"]["lift"]["strength"]["peak_percent"] == pytest.approx(strength.peak_percent, rel=1e-9)


def test_free_mass_needs_one_phase(tmp_path):
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec
    from test_graph import TWO_PHASES

    spec = tmp_path / "two.yaml"
    text = TWO_PHASES.replace("mass: 10.16 kg", "mass: {free: {lower: 5 kg, upper: 40 kg}}")
    assert text != TWO_PHASES
    spec.write_text(text, encoding="utf-8")
    with pytest.raises(SpecError) as error:
        load_spec(spec)
    message = str(error.value)
    assert "free load mass needs a single-phase task" in message and "load.mass" in message


def test_torque_figure_draws_the_dynamic_strength(max_lift):
    """The torque panels of a joint with a dynamic strength draw it along the motion, and the peak share is
    against it: the hip, whose extensors decide W, shows about 100 %."""
    from motionspec.results.figures import build_figures
    from motionspec.results.figures.profiles import DYNAMIC_LABEL

    figure = build_figures(max_lift.directory)["joint_torques"]
    hip = next(ax for ax in figure.axes if ax.get_ylabel().startswith("hip_r"))
    curves = [line for line in hip.get_lines() if line.get_label() == DYNAMIC_LABEL]
    assert len(curves) == 2
    lower, upper = (line.get_ydata() for line in curves)
    assert np.all(lower < 0) and np.all(upper > 0) and np.ptp(lower) > 10.0  # varies with angle and speed
    share = next(t.get_text() for t in hip.texts if t.get_text().startswith("peak"))
    percent = int(share.split()[1])
    assert 99 <= percent <= 103, share  # the rows hold at the nodes; between them up to 2 % more (measured)
