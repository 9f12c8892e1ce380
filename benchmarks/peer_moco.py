"""Benchmark: the effort-only five-link lift solved by OpenSim Moco and by motionspec, on the same model.

    python benchmarks/peer_moco.py [--runs 3] [--control-points 24] [--nodes 61] [--mesh-intervals 30] [--json]

The problem is ``specs/lift_2d_moo.yaml`` (preset ``sagittal-5link``, its subject and its 4.935 kg box held
level at the grip, feet fixed, T = 1.5 s) with only

* the objective: paper 002's effort term alone (eq. 3), J = integral over the phase of sum_i (M_i / S_i)^2 dt
  with the spec's strengths S_i;
* the start and end postures (tolerance 0) and the included-angle limits of Table 2 (``angle_limits``);
* rest at both ends (every joint velocity zero), as paper 002's ``hermite7`` has it (q'(0) = q'(1) = 0).

The other constraints of the spec (strength limits, centre of mass over the feet, box clearances) are left out:
they are not the comparison.

**Moco** (``opensim`` 4.6, the optional extra ``peer``): the model is motionspec's ``.osim`` export of the
skeleton scaled to the subject, with the box as a point mass welded at the grip (a box held level with its
centre at the grip loads the arm exactly like a point mass there: no angular velocity, no moment about the
grip; ``moco_model_text``), and one ``CoordinateActuator`` per joint whose optimal force is S_i, so its
control is M_i / S_i and ``MocoControlGoal`` (weight 1, exponent 2) is the integral of eq. 3 exactly.  The
coordinates' bounds are Table 2's limits (the preset's ranges are the same), their initial and final values
the postures, the speeds zero at both ends.  ``MocoCasADiSolver``, Hermite-Simpson, ``--mesh-intervals``
uniform intervals, every other setting but the tolerances (below) Moco's default (IPOPT, limited-memory Hessian,
finite-difference derivatives of the multibody functions, its bounds-based initial guess).

**motionspec**: ``motionspec solve`` of the same problem as a spec (built here from lift_2d_moo.yaml), the
joint angles clamped cubic B-splines with ``--control-points`` per joint, ``--nodes`` evaluation nodes (the
effort integrated by the trapezoidal rule over them, the limits held at them: ``between_nodes: nodes``, as Moco
bounds its grid points).  With ``--nodes`` = 2 ``--mesh-intervals`` + 1 the nodes are Moco's grid: its mesh
points and interval midpoints.

**Both objectives evaluated the same way**, on Moco's grid (its mesh points and midpoints): our effort
functional (trapezoidal rule, torques by motionspec's inverse dynamics) of our solution (its B-spline from its
control points, ``solution.json``) and of Moco's (its coordinates and speeds at its grid points, its
accelerations from OpenSim's forward dynamics with its controls; the benchmark checks that our inverse dynamics
of that state gives back Moco's moments S_i u_i); Simpson's rule on the same points, Moco's own quadrature, for
both; and the effort of each *motion* between the grid points (``FINE_POINTS`` uniform times: our B-spline as
it is, Moco's as the piecewise quintic through its q, q-dot and q-ddot at its grid points).  The joint-angle
RMSE is over the five joints and Moco's grid.

Moco's tolerances are 1e-4 (convergence and constraint, as in Moco's examples): at motionspec's 1e-6, and so
at IPOPT's default 1e-8 (Moco's default), its limited-memory iterations crawl (measured: 620 iterations, 263 s
of CPU, the objective 0.1973 still falling when stopped).

**CPU**: every solve is a fresh child process (``python -m motionspec solve SPEC`` with an empty derivative
cache, ``MOTIONSPEC_CACHE_DIR``: cold; and this file's ``--moco-worker`` mode, which imports only opensim and
numpy: OpenSim's wheel and casadi's both ship ``libcasadi.so.3.7``, so they cannot share a process), user +
system time from ``os.wait4`` including the interpreter's start, run one after the other in every round; the
medians over ``--runs`` rounds.  Writing the ``.osim`` file and the Moco request (this process, before the
rounds) is not counted; motionspec's child writes its whole results directory.  The children run with
compiled bytecode, as an installed package does (``PYTHONPYCACHEPREFIX`` in the benchmark's temporary
directory, filled by one motionspec solve before the rounds, as in ``process_times.py``).  The benchmark fails
(exit 1) when a solver does not converge.

At the issue's 30 intervals Moco's optimum is not resolved: its motion zigzags between its grid points (its
effort there several times ours), so its objective is below the resolved one; ``--mesh-intervals 120`` gives a
smooth Moco motion (docs/performance.md, "Against OpenSim Moco").

Without ``opensim`` the benchmark says so and exits 0 (``pip install motionspec[peer]``).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import statistics
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SOURCE_SPEC = ROOT / "specs" / "lift_2d_moo.yaml"
DEG = math.pi / 180.0
FINE_POINTS = 1201  # the grid on which the motions' effort between Moco's grid points is evaluated
MOCO_TOLERANCE = 1e-4  # Moco's convergence and constraint tolerances, as in Moco's examples (see the docstring)


# ----------------------------------------------------------------------------------------------- the problem

def effort_spec(control_points: int, nodes: int) -> dict:
    """The effort-only lift as a spec (plain data; written as JSON, which YAML reads) from lift_2d_moo.yaml:
    its skeleton, load, duration, postures and angle limits; the effort term alone; rest at both ends."""
    from ruamel.yaml import YAML

    source = YAML(typ="safe").load(SOURCE_SPEC.read_text())
    phase = source["phases"]["lift"]
    effort = next(c for c in phase["costs"] if c["name"] == "effort")
    kept = [c for c in phase["constraints"] if c["name"] in ("posture", "angle_limits")]
    for c in kept:
        if c["name"] == "angle_limits":
            c["params"]["between_nodes"] = "nodes"
    return {
        "version": 1,
        "name": "lift_2d_effort_peer",
        "description": "lift_2d_moo.yaml's lift minimizing effort (eq. 3) alone: postures, angle limits, rest at "
                       "the ends (benchmarks/peer_moco.py)",
        "skeleton": source["skeleton"],
        "load": source["load"],
        "phases": {"lift": {
            "duration": phase["duration"],
            "transcription": {"bspline": {"control_points": control_points}},
            "nodes": nodes,
            "costs": [{"name": "effort", "params": effort["params"]}],
            "constraints": [*kept, {"name": "rest", "params": {"at": ["start", "end"]}}],
        }},
        "solver": {"name": "ipopt"},
    }


def problem_data(spec_path: Path) -> dict:
    """What both solvers need, from the spec as motionspec reads it: the skeleton and load, the duration, and
    per joint its OpenSim coordinate (name, sign), strength, bounds and start and end values (rad, OpenSim's
    signs)."""
    from ruamel.yaml import YAML

    from motionspec.builtin.constraints.angle_limits import AngleLimits
    from motionspec.results.export.names import opensim_coordinates
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec
    from motionspec.units import to_si

    task = load_spec(spec_path)
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton)
    phase = task.phases["lift"]
    raw = YAML(typ="safe").load(spec_path.read_text())["phases"]["lift"]  # the values as written, with units
    postures = {c["params"]["at"]: c["params"]["values"] for c in raw["constraints"] if c["name"] == "posture"}
    limits = next(c for c in raw["constraints"] if c["name"] == "angle_limits")["params"]
    angle_bounds = AngleLimits.Params(**limits)
    bounds = {d: [-math.inf, math.inf] for d in skeleton.dof_names}
    for name, (lo, hi) in ((n, (to_si(a, "radian"), to_si(b, "radian"))) for n, (a, b) in angle_bounds.limits.items()):
        angle = skeleton.derived_angles[name]
        (dof, gain), = angle.coefficients.items()  # Table 2's included angles: one joint each, alpha = c + g q
        ends = sorted(((lo - angle.offset) / gain, (hi - angle.offset) / gain))
        bounds[dof] = [max(bounds[dof][0], ends[0]), min(bounds[dof][1], ends[1])]
    strengths = next(c for c in raw["costs"] if c["name"] == "effort")["params"]["strengths"]
    joints = []
    for c in opensim_coordinates(skeleton):
        lo, hi = sorted(c.sign * b for b in bounds[c.dof])
        joints.append({"dof": c.dof, "coordinate": c.model_name, "joint": c.dof, "sign": c.sign,
                       "strength": float(strengths[c.dof]), "bounds": [lo, hi],
                       "start": c.sign * to_si(postures["start"][c.dof], "radian"),
                       "end": c.sign * to_si(postures["end"][c.dof], "radian")})
    return {"skeleton": skeleton, "load": load, "duration": float(phase.duration), "joints": joints}


def moco_model_text(skeleton, load) -> str:
    """The ``.osim`` export of ``skeleton`` with ``load`` (held level at its grip, its centre there) as a point
    mass welded at the grip: the same joint moments as motionspec's level-held box for every motion."""
    from motionspec.dynamics.loads import LevelLoad, RigidLoad
    from motionspec.dynamics.spatial import Placement
    from motionspec.results.export.osim import osim_text
    from motionspec.results.export.source import ExportSource

    if not isinstance(load, LevelLoad) or any(abs(v) > 0.0 for v in load.offset):
        raise ValueError("the Moco model writes a box held level with its centre at the grip as a point mass")
    point = RigidLoad(load.name, load.body, float(load.mass), Placement(translation=tuple(load.grip)),
                      (0.0, 0.0, 0.0), ((0.0,) * 3,) * 3, load.size)
    table = {"time": np.zeros(1), **{f"q.{d}": np.zeros(1) for d in skeleton.dof_names}}
    return osim_text(ExportSource("peer_moco", skeleton, point, table))


# ------------------------------------------------------------------------------------ Moco, in its own process

def moco_worker(request_path: str, answer_path: str) -> None:
    """Solve the request with Moco (this process imports opensim and numpy only) and write its solution."""
    import opensim as osim

    request = json.loads(Path(request_path).read_text())
    os.chdir(Path(request_path).parent)  # Moco writes its log and a stop file into the working directory
    model = osim.Model(request["model"])
    for j in request["joints"]:
        actuator = osim.CoordinateActuator(j["coordinate"])
        actuator.setName(f"tau_{j['dof']}")
        actuator.setOptimalForce(j["strength"])  # control = M_i / S_i
        model.addForce(actuator)
    model.finalizeConnections()
    study = osim.MocoStudy()
    problem = study.updProblem()
    problem.setModelAsCopy(model)
    T = request["duration"]
    problem.setTimeBounds(0.0, T)
    for j in request["joints"]:
        path = f"/jointset/{j['joint']}/{j['coordinate']}"
        problem.setStateInfo(f"{path}/value", j["bounds"], j["start"], j["end"])
        problem.setStateInfo(f"{path}/speed", [-50.0, 50.0], 0.0, 0.0)
    problem.addGoal(osim.MocoControlGoal("effort", 1.0))
    solver = study.initCasADiSolver()
    solver.set_num_mesh_intervals(request["mesh_intervals"])
    solver.set_transcription_scheme("hermite-simpson")
    solver.set_optim_convergence_tolerance(request["tolerance"])
    solver.set_optim_constraint_tolerance(request["tolerance"])
    if request.get("max_iterations"):
        solver.set_optim_max_iterations(request["max_iterations"])
    solver.set_verbosity(int(os.environ.get("PEER_MOCO_VERBOSITY", "0")))
    solution = study.solve()
    if not solution.success():
        solution.unseal()  # reported as not converged (the benchmark fails), still readable
    out = {"success": bool(solution.success()), "status": solution.getStatus(),
           "iterations": int(solution.getNumIterations()), "objective": float(solution.getObjective()),
           "time": _column(solution.getTimeMat())}
    for j in request["joints"]:
        path = f"/jointset/{j['joint']}/{j['coordinate']}"
        out[f"q.{j['dof']}"] = _column(solution.getStateMat(f"{path}/value"))
        out[f"u.{j['dof']}"] = _column(solution.getStateMat(f"{path}/speed"))
        out[f"c.{j['dof']}"] = _column(solution.getControlMat(f"/forceset/tau_{j['dof']}"))
    out.update(_accelerations(osim, model, request, out))
    Path(answer_path).write_text(json.dumps(out))


def _column(values) -> list[float]:
    return np.asarray(values, dtype=float).ravel().tolist()


def _accelerations(osim, model, request, out) -> dict:
    """OpenSim's forward dynamics at every grid point of the solution: the speeds' derivatives with the
    actuators' moments S_i u_i (the accelerations Moco's collocation satisfies there)."""
    state = model.initSystem()
    coordinates = model.getCoordinateSet()
    actuators = {j["dof"]: osim.CoordinateActuator.safeDownCast(model.getForceSet().get(f"tau_{j['dof']}"))
                 for j in request["joints"]}
    result = {f"a.{j['dof']}": [] for j in request["joints"]}
    for k, t in enumerate(out["time"]):
        state.setTime(t)
        for j in request["joints"]:
            coordinate = coordinates.get(j["coordinate"])
            coordinate.setValue(state, out[f"q.{j['dof']}"][k], False)
            coordinate.setSpeedValue(state, out[f"u.{j['dof']}"][k])
        model.realizeVelocity(state)
        for j in request["joints"]:
            actuators[j["dof"]].overrideActuation(state, True)
            actuators[j["dof"]].setOverrideActuation(state, j["strength"] * out[f"c.{j['dof']}"][k])
        model.realizeAcceleration(state)
        for j in request["joints"]:
            result[f"a.{j['dof']}"].append(coordinates.get(j["coordinate"]).getAccelerationValue(state))
    return result


# ------------------------------------------------------------------------------- the solutions, evaluated alike

def simpson_weights(n_points: int) -> np.ndarray:
    """Moco's Hermite-Simpson quadrature over s in [0, 1] on mesh points and midpoints (an odd count)."""
    intervals = (n_points - 1) // 2
    w = np.zeros(n_points)
    for i in range(intervals):
        w[2 * i:2 * i + 3] += np.array([1.0, 4.0, 1.0]) / (6.0 * intervals)
    return w


def effort_rates(skeleton, load, joints, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    """(sum_i (M_i / S_i)^2 at each sample, M in OpenSim's signs (joints, samples)) by motionspec's inverse
    dynamics; q, qd, qdd in ``skeleton.dof_names`` order and motionspec's signs, shape (n_dof, samples)."""
    tau = np.asarray(skeleton.inverse_dynamics(q, qd, qdd, loads=[load]))
    order = [skeleton.dof_index[j["dof"]] for j in joints]
    strengths = np.array([j["strength"] for j in joints])[:, None]
    return np.sum((tau[order] / strengths) ** 2, axis=0), tau[order] * np.array([j["sign"] for j in joints])[:, None]


def bspline_motion(ours_dir: Path, names: list[str], times: np.ndarray, T: float) -> list[np.ndarray]:
    """q, qd, qdd of our solution (its B-spline control points, ``solution.json``) at ``times``, each
    (n_dof, samples) in ``names`` order."""
    from motionspec.transcription.bspline import ClampedBSpline

    solution = json.loads((ours_dir / "phases" / "lift" / "solution.json").read_text())
    values = dict(zip(solution["names"], solution["x"]))
    n = solution["control_points_per_dof"]
    P = np.array([[values[f"P[{d},{j}]"] for j in range(n)] for d in names])  # (n_dof, control points)
    spline, s = ClampedBSpline(n), np.asarray(times) / T
    return [(spline.basis(s, k) @ P.T).T / T**k for k in range(3)]


def hermite_motion(times: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, fine: np.ndarray):
    """q, qd, qdd at ``fine`` of the piecewise quintic through q, qd, qdd at ``times`` (each (n_dof, samples)):
    the smoothest motion Moco's grid values define (its states, and its accelerations from the dynamics)."""
    from scipy.interpolate import BPoly

    out = [np.empty((len(q), len(fine))) for _ in range(3)]
    for i in range(len(q)):
        poly = BPoly.from_derivatives(times, np.stack([q[i], qd[i], qdd[i]], axis=1))
        for k in range(3):
            out[k][i] = poly(fine, k)
    return out


def compare(data: dict, ours_dir: Path, moco: dict, fine_points: int = FINE_POINTS) -> dict:
    """Both solutions on Moco's grid: our functional (trapezoid) and Moco's quadrature (Simpson) of each, the
    joint-angle RMSE, and how far our inverse dynamics of Moco's states is from its actuators' moments."""
    skeleton, load, joints, T = data["skeleton"], data["load"], data["joints"], data["duration"]
    t_moco = np.asarray(moco["time"])
    names = skeleton.dof_names
    by_dof = {j["dof"]: j for j in joints}

    def moco_column(kind):
        return np.array([by_dof[d]["sign"] * np.asarray(moco[f"{kind}.{d}"]) for d in names])

    ours = bspline_motion(ours_dir, names, t_moco, T)
    theirs = [moco_column(kind) for kind in ("q", "u", "a")]
    rate_ours, _ = effort_rates(skeleton, load, joints, *ours)
    rate_moco, tau_moco = effort_rates(skeleton, load, joints, *theirs)
    actuators = np.array([j["strength"] * np.asarray(moco[f"c.{j['dof']}"]) for j in joints])
    trapezoid = np.full(len(t_moco), 1.0 / (len(t_moco) - 1))
    trapezoid[[0, -1]] *= 0.5
    simpson = simpson_weights(len(t_moco))
    fine = np.linspace(0.0, T, fine_points)
    fine_weights = np.full(fine_points, 1.0 / (fine_points - 1))
    fine_weights[[0, -1]] *= 0.5
    fine_ours = effort_rates(skeleton, load, joints, *bspline_motion(ours_dir, names, fine, T))[0]
    fine_moco = effort_rates(skeleton, load, joints, *hermite_motion(t_moco, *theirs, fine))[0]
    summary = json.loads((ours_dir / "summary.json").read_text())
    return {
        "ours": {"reported": summary["phases"][0]["objective"], "trapezoid": T * trapezoid @ rate_ours,
                 "simpson": T * simpson @ rate_ours, "fine": T * fine_weights @ fine_ours,
                 "max_qdd": float(np.max(np.abs(ours[2]))), "iterations": summary["phases"][0]["iterations"],
                 "status": summary["phases"][0]["status"]},
        "moco": {"reported": moco["objective"], "trapezoid": T * trapezoid @ rate_moco,
                 "simpson": T * simpson @ rate_moco, "fine": T * fine_weights @ fine_moco,
                 "max_qdd": float(np.max(np.abs(theirs[2]))), "iterations": moco["iterations"],
                 "status": moco["status"]},
        "rmse_deg": float(np.sqrt(np.mean((ours[0] - theirs[0]) ** 2)) / DEG),
        "rmse_deg_per_joint": {d: float(np.sqrt(np.mean((ours[0][i] - theirs[0][i]) ** 2)) / DEG)
                               for i, d in enumerate(names)},
        "moment_mismatch_nm": float(np.max(np.abs(tau_moco - actuators))),
    }


# ---------------------------------------------------------------------------------------------- the rounds

def measure(runs: int, control_points: int, nodes: int, intervals: int, work: Path) -> dict:
    """Every round: motionspec's cold solve, then Moco's, each in a fresh process; the last round compared."""
    sys.path.insert(0, str(Path(__file__).parent))
    from process_times import checkout_env, run_child

    spec_path = work / "lift_2d_effort_peer.yaml"
    spec_path.write_text(json.dumps(effort_spec(control_points, nodes), indent=1))
    data = problem_data(spec_path)
    (work / "model.osim").write_text(moco_model_text(data["skeleton"], data["load"]))
    request = work / "moco.request.json"
    request.write_text(json.dumps({"model": str(work / "model.osim"), "duration": data["duration"],
                                   "joints": data["joints"], "mesh_intervals": intervals,
                                   "tolerance": MOCO_TOLERANCE}))
    env = checkout_env(ROOT, work / "pycache")
    run_child([sys.executable, "-m", "motionspec", "solve", str(spec_path), "-o", str(work / "compile"), "--quiet"],
              {**env, "MOTIONSPEC_CACHE_DIR": str(work / "cache-compile")})  # compiles the bytecode; not counted
    cpu = {"motionspec": [], "moco": []}
    wall = {"motionspec": [], "moco": []}
    result = None
    for i in range(runs):
        out = work / f"ours-{i}"
        c, w = run_child([sys.executable, "-m", "motionspec", "solve", str(spec_path), "-o", str(out), "--quiet"],
                         {**env, "MOTIONSPEC_CACHE_DIR": str(work / f"cache-{i}")})
        cpu["motionspec"].append(c)
        wall["motionspec"].append(w)
        answer = work / f"moco-{i}.answer.json"
        c, w = run_child([sys.executable, str(Path(__file__).resolve()), "--moco-worker", str(request), str(answer)],
                         env)
        cpu["moco"].append(c)
        wall["moco"].append(w)
        result = compare(data, out, json.loads(answer.read_text()))
        print(f"round {i + 1}/{runs}: CPU motionspec {cpu['motionspec'][-1]:.2f} s, Moco {cpu['moco'][-1]:.2f} s; "
              f"effort ours {result['ours']['trapezoid']:.5f}, Moco {result['moco']['trapezoid']:.5f}",
              file=sys.stderr, flush=True)
    return {**result, "cpu": cpu, "wall": wall,
            "cpu_median": {k: statistics.median(v) for k, v in cpu.items()},
            "wall_median": {k: statistics.median(v) for k, v in wall.items()},
            "ratio_median": statistics.median(m / o for m, o in zip(cpu["moco"], cpu["motionspec"]))}


def print_table(r: dict, args) -> None:
    ours, moco = r["ours"], r["moco"]
    print(f"effort-only lift (lift_2d_moo.yaml): motionspec bspline {args.control_points} control points, "
          f"{args.nodes} nodes; Moco hermite-simpson, {args.mesh_intervals} intervals; median of {args.runs} rounds")
    print("| | motionspec | Moco | Moco / motionspec |")
    print("| --- | --- | --- | --- |")
    print(f"| effort, our functional (trapezoid on the shared grid) | {ours['trapezoid']:.5f} | "
          f"{moco['trapezoid']:.5f} | {moco['trapezoid'] / ours['trapezoid']:.4f} |")
    print(f"| effort, Moco's quadrature (Simpson on the shared grid) | {ours['simpson']:.5f} | "
          f"{moco['simpson']:.5f} | {moco['simpson'] / ours['simpson']:.4f} |")
    print(f"| effort of the motion between the grid points (trapezoid, {FINE_POINTS} points; Moco's: quintic "
          f"through its q, q-dot, q-ddot) | {ours['fine']:.5f} | {moco['fine']:.5f} | "
          f"{moco['fine'] / ours['fine']:.4f} |")
    print(f"| largest joint acceleration on the grid, rad/s^2 | {ours['max_qdd']:.1f} | {moco['max_qdd']:.1f} | |")
    print(f"| objective as each solver reports it | {ours['reported']:.5f} | {moco['reported']:.5f} | |")
    print(f"| iterations (status) | {ours['iterations']} ({ours['status']}) | {moco['iterations']} ({moco['status']}) "
          "| |")
    print(f"| CPU s (user + sys, whole process, cold) | {r['cpu_median']['motionspec']:.2f} | "
          f"{r['cpu_median']['moco']:.2f} | {r['ratio_median']:.1f} (paired) |")
    print(f"| wall s | {r['wall_median']['motionspec']:.2f} | {r['wall_median']['moco']:.2f} | |")
    joints = ", ".join(f"{d} {v:.2f}" for d, v in r["rmse_deg_per_joint"].items())
    print(f"joint-angle RMSE {r['rmse_deg']:.2f} deg ({joints}); our inverse dynamics of Moco's states against its "
          f"actuators' moments: {r['moment_mismatch_nm']:.1e} N m")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="rounds; both solvers run once per round")
    parser.add_argument("--control-points", type=int, default=24, help="B-spline control points per joint")
    parser.add_argument("--nodes", type=int, default=61, help="motionspec's nodes (2 x mesh intervals + 1)")
    parser.add_argument("--mesh-intervals", type=int, default=30, help="Moco's mesh intervals")
    parser.add_argument("--json", action="store_true", help="also print every measurement as JSON")
    parser.add_argument("--moco-worker", nargs=2, metavar=("REQUEST", "ANSWER"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.moco_worker:
        moco_worker(*args.moco_worker)
        return 0
    if importlib.util.find_spec("opensim") is None:
        print("skipped: OpenSim Moco is not installed (pip install motionspec[peer])")
        return 0
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="motionspec-moco-") as tmp:
        result = measure(args.runs, args.control_points, args.nodes, args.mesh_intervals, Path(tmp))
    print(f"load average (1 min) before {load_before:.2f}, after {os.getloadavg()[0]:.2f}")
    print_table(result, args)
    if args.json:
        print(json.dumps(result, default=float))
    converged = result["ours"]["status"] == "optimal" and result["moco"]["status"] == "Solve_Succeeded"
    return 0 if converged else 1


if __name__ == "__main__":
    raise SystemExit(main())
