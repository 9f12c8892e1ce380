"""The figures say what the motion is: true positions, head and hands, time colours, one panel per phase,
degrees with their sign convention, strength on the torques, one legend entry per foot, and a banner on a
failed solve; every preset plots.  Inspected on the matplotlib figures themselves (``build_figures``)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SPECS
from test_graph import TWO_PHASES


@pytest.fixture(scope="module", autouse=True)
def cache_dir(tmp_path_factory):
    """The derivative cache in a temporary folder (never the user's)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MOTIONSPEC_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        yield


@pytest.fixture(scope="module")
def failed_five_link(tmp_path_factory):
    """The five-link lift stopped after one iteration: a failed result in about a second."""
    import motionspec

    result = motionspec.solve(SPECS / "lift_2d_moo.yaml", set={"solver.options.max_iter": 1, "phases.lift.nodes": 11},
                              out=tmp_path_factory.mktemp("failed") / "out", progress=False)
    assert not result.converged
    return result.directory


@pytest.fixture(scope="module")
def two_phases(tmp_path_factory):
    """A timeline of two phases (lift, then hold), the cheapest multi-phase result."""
    import motionspec

    folder = tmp_path_factory.mktemp("two")
    spec = folder / "two.yaml"
    spec.write_text(TWO_PHASES, encoding="utf-8")
    result = motionspec.solve(spec, out=folder / "out", progress=False)
    assert result.converged
    return result.directory


_DRAWN: dict = {}


@pytest.fixture(scope="module", autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    for _, figures in _DRAWN.values():
        for fig in figures.values():
            plt.close(fig)
    _DRAWN.clear()


def _figures(out):
    """The motion and its figures, drawn once per results directory."""
    import matplotlib

    matplotlib.use("Agg")
    from motionspec.results.figures import build_figures, load_motion

    if out not in _DRAWN:
        motion = load_motion(out)
        _DRAWN[out] = (motion, build_figures(motion))
    return _DRAWN[out]


def _panels(fig):
    return [ax for ax in fig.axes if ax.get_label().startswith("snapshots:") and ax.get_label() != "snapshots:time"]


def _xz(sk, q, name):
    p = sk.point_position(name, q) if name in sk.points else sk.kinematics(q).bodies[name].p
    return np.array([float(p[0]), float(p[2])])


def _body_x(motion, rows) -> tuple[float, float]:
    """The x range of every body origin and drawn point of the skeleton over ``rows`` (the figure's own code
    unused): the skin markers of the motion-capture set (``motion.ik``) are not drawn, the head's vertex is."""
    sk = motion.skeleton
    drawn = {name for segment in sk.roles.segments for name in segment}
    xs = []
    for i in rows:
        kin = sk.kinematics(motion.q(i))
        xs += [float(kin.bodies[b].p[0]) for b in sk.bodies]
        for point in sk.points.values():
            if point.kind not in ("collision", "marker") or point.name in drawn or point.name == "vertex":
                body = kin.bodies[point.body]
                xs.append(float((np.asarray(body.p, float) + np.asarray(body.R, float) @ point.position)[0]))
    return min(xs), max(xs)


# ------------------------------------------------------------------------------------------- snapshots
def test_lift_snapshots_are_small_multiples_at_their_true_positions(solved_lift):
    """Was: the in-place lift spread over an 'x (m)' axis running 0-7 m."""
    motion, figures = _figures(solved_lift)
    panels = _panels(figures["snapshots"])
    assert len(panels) == 6
    low, high = _body_x(motion, range(len(motion.table["time"])))
    box = motion.table["box.x"]
    low, high = min(low, box.min() - 0.12), max(high, box.max() + 0.12)  # the box is 0.24 m deep
    for ax in panels:
        x0, x1 = ax.get_xlim()
        assert low - 0.1 <= x0 and x1 <= high + 0.1, (ax.get_label(), (x0, x1), (low, high))
        t = float(ax.get_label().split("=")[1])
        i = int(np.argmin(np.abs(motion.table["time"] - t)))
        a, b = _body_x(motion, [i])
        assert x0 <= a and b <= x1  # every instant inside its own panel
    assert len({ax.get_xlim() for ax in panels}) == 1  # one world frame for all panels
    assert "true position" in figures["snapshots"]._supxlabel.get_text()


def test_snapshots_have_a_time_colour_bar(solved_lift):
    motion, figures = _figures(solved_lift)
    (bar,) = [ax for ax in figures["snapshots"].axes if ax.get_label() == "snapshots:time"]
    assert bar.get_ylabel() == "time (s)"
    assert bar.get_ylim() == pytest.approx((0.0, motion.table["time"][-1]))


def test_the_figure_has_a_head_and_the_forearm_ends_at_the_wrist(solved_lift):
    """Was: no head, and the forearm drawn to the grip point in the middle of the box."""
    from matplotlib.patches import Circle

    motion, figures = _figures(solved_lift)
    last = _panels(figures["snapshots"])[-1]
    sk, q = motion.skeleton, motion.q(len(motion.table["time"]) - 1)
    vertex, wrist, grip = _xz(sk, q, "vertex"), _xz(sk, q, sk.roles.hands[0].wrist), _xz(sk, q, "grip")
    (head,) = [p for p in last.patches if isinstance(p, Circle)]
    centre, radius = np.array(head.center), head.radius
    assert np.linalg.norm(centre - vertex) == pytest.approx(radius, rel=1e-6)  # touching the vertex
    assert 0.05 < radius < 0.15
    ends = [(np.array([ln.get_xdata()[0], ln.get_ydata()[0]]), np.array([ln.get_xdata()[-1], ln.get_ydata()[-1]]),
             ln.get_linewidth()) for ln in last.get_lines() if len(ln.get_xdata()) >= 2]
    limbs = [e for e in ends if e[2] < 2.0]
    assert any(np.allclose(b, wrist) for _, b, _ in limbs)  # the forearm ends at the wrist
    assert not any(np.allclose(a, grip) or np.allclose(b, grip) for a, b, _ in limbs)
    hands = [e for e in ends if e[2] > 3.0]
    assert hands and np.allclose(hands[0][0], wrist)  # the hand, drawn thick from the wrist
    assert np.linalg.norm(hands[0][1] - wrist) > np.linalg.norm(grip - wrist)  # ... past the grip


def test_a_timeline_has_one_snapshot_panel_per_phase(two_phases):
    """Was: every instant of every phase piled on one axes."""
    motion, figures = _figures(two_phases)
    panels = _panels(figures["snapshots"])
    assert [ax.get_label() for ax in panels] == [f"snapshots:{p}" for p in motion.phase_order] == [
        "snapshots:lift", "snapshots:hold"]
    for ax, phase in zip(panels, motion.phase_order):
        rows = [i for i, p in enumerate(motion.phases) if p == phase]
        low, high = _body_x(motion, rows)
        x0, x1 = ax.get_xlim()
        assert low - 0.3 <= x0 and x1 <= high + 0.3, (phase, (x0, x1), (low, high))


# ------------------------------------------------------------------------------------- angles, torques
def test_angles_are_in_degrees_with_their_sign_convention(solved_lift):
    motion, figures = _figures(solved_lift)
    axes = {ax.get_ylabel().split("\n")[0]: ax for ax in figures["joint_angles"].axes}
    knee = axes["knee_r"]
    assert knee.get_ylabel() == "knee_r\n(deg, + = flexion)"
    assert np.allclose(knee.get_lines()[0].get_ydata(), np.degrees(motion.table["q.knee_r"]))
    assert axes["lumbar"].get_ylabel().endswith("+ = flexion)")


def test_torques_show_the_strength(solved_lift):
    motion, figures = _figures(solved_lift)
    for ax in figures["joint_torques"].axes:
        dof = ax.get_ylabel().split("\n")[0]
        low, high = motion.skeleton.joint(dof).effort_limits
        levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_label() == "strength (effort limit)")
        assert levels == pytest.approx([low, high])
        y0, y1 = ax.get_ylim()
        assert y0 <= low and high <= y1  # in view
        assert "% of strength" in " ".join(t.get_text() for t in ax.texts)


# ------------------------------------------------------------------------------------- ground reaction
def test_ground_reaction_has_one_legend_entry_and_one_style_per_foot(solved_lift):
    """Was: the two feet's bands, translucent in two colours, merged into a third colour the legend lacks."""
    motion, figures = _figures(solved_lift)
    top, bottom = figures["ground_reaction"].axes[:2]
    feet = [f.name for f in motion.skeleton.roles.feet]
    top_labels = [t.get_text() for t in top.get_legend().get_texts()]
    bottom_labels = [t.get_text() for t in bottom.get_legend().get_texts()]
    for foot in feet:
        assert sum(f"{foot} foot" in label for label in top_labels) == 1
        assert sum(label.startswith(f"{foot} sole") for label in bottom_labels) == 1
    soles = [c for c in bottom.collections if c.get_label().endswith(")") and "sole" in c.get_label()]
    assert len({c.get_hatch() for c in soles}) == len(feet) == 2  # crossing hatches where the feet coincide
    assert all(len(c.get_facecolor()) == 0 or c.get_facecolor()[0][3] == 0 for c in soles)  # no tint to mix
    stacked = [c for c in top.collections if "stacked" in c.get_label()]
    highest = max(v[:, 1].max() for v in (p.vertices for p in stacked[-1].get_paths()))
    assert highest == pytest.approx(np.max(motion.table["grf.z"]), rel=1e-6)  # the stack's top is the total


# ---------------------------------------------------------------------------- failed solves, every preset
def test_a_failed_solve_says_so_on_every_figure(failed_five_link, solved_lift):
    _, figures = _figures(failed_five_link)
    for name, fig in figures.items():
        texts = [fig._suptitle.get_text()] + [t.get_text() for t in fig.texts]
        assert any(t.startswith("NOT CONVERGED: lift: iteration_limit") for t in texts), name
    _, converged = _figures(solved_lift)
    for fig in converged.values():
        assert not any("NOT CONVERGED" in t.get_text() for t in [fig._suptitle, *fig.texts])


def test_the_five_link_preset_plots_png_and_svg(failed_five_link):
    """Every preset plots (the five-link model has no feet and no floating base); the SVG keeps its text."""
    from motionspec.results.plots import plot_results

    paths = plot_results(failed_five_link)
    assert sorted(p.name for p in paths) == sorted(f"{n}.{f}" for n in ("joint_angles", "joint_torques",
                                                                          "snapshots", "ground_reaction")
                                                   for f in ("png", "svg"))
    assert "NOT CONVERGED" in (failed_five_link / "plots" / "snapshots.svg").read_text(encoding="utf-8")
    _, figures = _figures(failed_five_link)
    (hip,) = [ax for ax in figures["joint_angles"].axes if ax.get_ylabel().startswith("hip\n")]
    assert hip.get_ylabel() == "hip\n(deg, + = extension)"


# ------------------------------------------------------------------------------------ sign conventions
@pytest.mark.parametrize("preset, dof, point, axis, direction", [
    ("sagittal-14dof", "knee_r", "heel_r", 0, -1),  # knee flexion: the foot goes back
    ("sagittal-14dof", "hip_r", "heel_r", 0, +1),  # hip flexion: the leg swings forward
    ("sagittal-14dof", "lumbar", "vertex", 0, +1),  # trunk flexion: the head goes forward
    ("sagittal-14dof", "ankle_r", "toe_r", 1, +1),  # dorsiflexion: the toes go up
    ("sagittal-14dof", "pelvis_tilt", "vertex", 0, +1),  # forward pitch
    ("sagittal-14dof", "shoulder", "grip", 0, +1),  # shoulder flexion: the hand goes forward
    ("sagittal-14dof", "elbow", "grip", 0, +1),
    ("sagittal-5link", "ankle", "vertex", 0, -1),  # plantarflexion: the shank and all above go back
    ("sagittal-5link", "knee", "vertex", 0, -1),  # knee flexion, feet fixed: the thigh goes back
    ("sagittal-5link", "hip", "vertex", 0, -1),  # hip extension: the trunk goes back
    ("sagittal-5link", "shoulder", "grip", 0, +1),
    ("sagittal-5link", "elbow", "grip", 0, +1),
    ("spatial-40dof", "knee_flexion_r", "heel_r", 0, -1),  # the 3D preset's sagittal DOFs: as sagittal-14dof's
    ("spatial-40dof", "hip_flexion_l", "heel_l", 0, +1),
    ("spatial-40dof", "lumbar_flexion", "vertex", 0, +1),
    ("spatial-40dof", "ankle_dorsiflexion_r", "toe_r", 1, +1),
    ("spatial-40dof", "pelvis_tilt", "vertex", 0, +1),
    ("spatial-40dof", "elbow_flexion_r", "grip_r", 0, +1),
])
def test_the_declared_sign_conventions_match_the_kinematics(preset, dof, point, axis, direction):
    """What the axis labels print (``roles.signs``) is what a positive coordinate does, from q = 0."""
    from motionspec import Skeleton

    sk = Skeleton.from_preset(preset, stature=1.75, mass=70.0)
    assert dof in sk.roles.signs
    q = np.zeros(sk.n_dof)
    before = _xz(sk, q, point)
    q[sk.dof_index[dof]] = 0.2
    assert direction * (_xz(sk, q, point) - before)[axis] > 0.005


def test_phases_without_a_timeline_get_figures_each(tmp_path):
    """Several phases and no timeline are not one motion: each phase's figures, named by the phase (was: the
    first phase's alone, under the task's name)."""
    import matplotlib.pyplot as plt

    import motionspec
    from motionspec.results.figures import build_figures

    spec = tmp_path / "two.yaml"
    spec.write_text(TWO_PHASES, encoding="utf-8")
    result = motionspec.solve(spec, phases=["lift", "hold"], set={"solver.options.max_iter": 2},
                              out=tmp_path / "out", progress=False)
    figures = build_figures(result.directory)
    try:
        assert sorted(figures) == sorted(f"{n}_{p}" for n in ("joint_angles", "joint_torques", "snapshots",
                                                              "ground_reaction") for p in ("lift", "hold"))
        hold = result.phases["hold"].trajectory
        (knee,) = [ax for ax in figures["joint_angles_hold"].axes if ax.get_ylabel().startswith("knee_r\n")]
        assert np.allclose(knee.get_lines()[0].get_ydata(), np.degrees(hold["q.knee_r"].to_numpy()))
    finally:
        for fig in figures.values():
            plt.close(fig)


def test_the_plot_command_says_when_the_figures_are_of_a_failed_solve(failed_five_link, run_cli):
    result = run_cli("plot", str(failed_five_link), "--format", "png")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "wrote 4 files" in result.stdout and "not converged (lift)" in result.stdout
    assert "NOT CONVERGED banner" in result.stdout


# ------------------------------------------------------------------------------------------- 3D models
def _spatial_motion():
    """A synthesized 3D motion (no solve): spatial-40dof from standing to its 'squat' reference posture
    with the trunk turned and bent and the right arm abducted, a box welded to the right hand."""
    from motionspec import Skeleton
    from motionspec.dynamics.loads import box_load
    from motionspec.dynamics.spatial import Placement
    from motionspec.results.figures.data import Motion
    from motionspec.skeleton.landmarks import standing_pose

    sk = Skeleton.from_preset("spatial-40dof", stature=1.75, mass=72.0, sex="male")
    start, end = standing_pose(sk), standing_pose(sk)
    for dof, value in {**sk.roles.postures["squat"], "lumbar_rotation": 0.2, "thoracic_bending": 0.15,
                       "shoulder_abduction_r": 0.6, "pelvis_ty": 0.1}.items():
        end[sk.dof_index[dof]] += value
    end[sk.dof_index["pelvis_tz"]] -= 0.3
    s = np.linspace(0.0, 1.0, 21)
    q = start[:, None] + (end - start)[:, None] * s
    table = {"time": s, "percent": 100 * s, **{f"q.{d}": q[i] for i, d in enumerate(sk.dof_names)}}
    grip = sk.points["grip_r"]
    load = box_load(5.0, (0.3, 0.2, 0.15), grip.body, Placement.from_xyz_rpy(grip.position, (0.3, 0.0, 0.0)))
    summary = {"status": "optimal", "phases": [{"name": "move", "status": "optimal"}]}
    return Motion(None, table, ["move"] * len(s), [("move", 0.0)], summary, sk, load, [])


def test_a_spatial_model_is_drawn_from_the_side_from_the_front_and_from_above():
    """spatial-40dof: rows of sagittal (x-z), frontal (y-z) and top (x-y) panels of the same instants; in
    each, the segments end at the world positions of their points projected onto the view's axes, the feet's
    contact polygons are closed through their corners, the head is a sphere touching the vertex, the box is
    the outline of its corners, and the limits hold exactly what is drawn, one metre as long in every row."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    from motionspec.results.figures.snapshots import MARGIN, snapshots
    from motionspec.results.figures.stick import VIEWS, views

    motion = _spatial_motion()
    sk = motion.skeleton
    assert views(sk) == ("sagittal", "frontal", "top")
    fig = snapshots(motion)
    try:
        panels = _panels(fig)
        labels = [ax.get_label() for ax in panels]
        assert len(labels) == 18 and [labels[k].split(":")[1] for k in (0, 6, 12)] == ["sagittal", "frontal", "top"]
        spans, extent = set(), {}
        for ax in panels:
            _, view, when = ax.get_label().split(":")
            h, v, *_ = VIEWS[view]
            i = int(np.argmin(np.abs(motion.table["time"] - float(when.split("=")[1]))))
            q = motion.q(i)

            def world(name):
                p = sk.point_position(name, q) if name in sk.points else sk.kinematics(q).bodies[name].p
                return np.array([float(p[h]), float(p[v])])

            ends = [np.column_stack([ln.get_xdata(), ln.get_ydata()]) for ln in ax.get_lines()
                    if ln.get_transform() == ax.transData]  # not the floor line
            for a, b in sk.roles.segments:
                assert any(len(e) == 2 and np.allclose(e, [world(a), world(b)], atol=1e-9) for e in ends), (a, b)
            for foot in sk.roles.feet:  # each contact polygon closed, through its corners
                for support in foot.supports:
                    corners = np.array([world(p) for p in support])
                    assert any(len(e) == len(support) + 1 and np.allclose(e[:-1], corners, atol=1e-9) for e in ends)
            (head,) = [p for p in ax.patches if isinstance(p, Circle)]  # a sphere touching the vertex, seen
            top, base = (np.asarray(sk.point_position(n, q), dtype=float) for n in ("vertex", sk.roles.head.base))
            centre = top - head.radius * (top - base) / np.linalg.norm(top - base)
            assert np.allclose(head.center, centre[[h, v]], atol=1e-9) and 0.05 < head.radius < 0.15
            (box,) = [p for p in ax.patches if isinstance(p, Polygon)]
            kin = sk.kinematics(q)
            corners = np.array([np.asarray(motion.load.point(kin, tuple(c)), dtype=float)[[h, v]]
                                for c in np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
                                * np.asarray(motion.load.size) / 2])
            outline = box.get_xy()
            assert np.allclose(outline.min(axis=0), corners.min(axis=0)) and np.allclose(
                outline.max(axis=0), corners.max(axis=0))
            # the limits: every drawn point inside, one span for all panels
            drawn = np.vstack([*ends, outline, np.array(head.center) + [[0, head.radius], [0, -head.radius]],
                               np.array(head.center) + [[head.radius, 0], [-head.radius, 0]]])
            (x0, x1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
            assert x0 <= drawn[:, 0].min() and drawn[:, 0].max() <= x1 and z0 <= drawn[:, 1].min()
            assert drawn[:, 1].max() <= z1
            spans.add(round(x1 - x0, 9))
            low, high = extent.setdefault(view, (np.full(2, np.inf), np.full(2, -np.inf)))
            extent[view] = (np.minimum(low, drawn.min(axis=0)), np.maximum(high, drawn.max(axis=0)))
        assert len(spans) == 1  # the same metres in every view
        widest = max((high - low)[0] for low, high in extent.values())
        assert spans.pop() == pytest.approx(widest + 2 * MARGIN)  # ... and no more than what is drawn
        for view, (low, high) in extent.items():  # the heights: the floor (or lower) to the top of the head,
            ax = next(a for a in panels if f":{view}:" in a.get_label())  # from above: what is drawn
            floor = min(0.0, low[1]) if view != "top" else low[1]
            assert ax.get_ylim() == pytest.approx((floor - MARGIN, high[1] + MARGIN))
        frontal = [ax for ax in panels if ":frontal:" in ax.get_label()]
        widths = [ax.get_xlim()[1] - ax.get_xlim()[0] for ax in frontal]
        shoulders = abs(sk.point_position("shoulder_r", motion.q(0))[1] - sk.point_position("shoulder_l",
                                                                                              motion.q(0))[1])
        assert min(widths) > shoulders  # the frontal view shows the body's breadth, not a line
    finally:
        plt.close(fig)


def test_a_planar_model_keeps_one_sagittal_view():
    from motionspec import Skeleton
    from motionspec.results.figures.stick import views

    for preset in ("sagittal-14dof", "sagittal-5link"):
        assert views(Skeleton.from_preset(preset, stature=1.75, mass=70.0)) == ("sagittal",)
