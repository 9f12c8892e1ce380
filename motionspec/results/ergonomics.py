"""Ergonomic indices of a predicted motion: NIOSH lifting equation, lumbar compression and shear, percent of
strength (docs/ergonomics.md).

What an ergonomist asks of a task, computed beside every prediction from the
same trajectory tables the results writer produces (``q.<dof>``, ``qd.``,
``qdd.``, ``tau.``, ``grf/grm.<contact body>.*``, ``<point>.*``) and the
skeleton, so a fresh solution and a results directory read back
(:func:`ergonomics_directory`) give the same numbers:

* **NIOSH** (``results.niosh``) for each phase that is a lift or a lowering:
  H is the horizontal distance of the hands (the load's grip point; both hands
  are lumped in the sagittal presets, so it is their midpoint) from the
  midpoint of the ankles, V the hands' height above the floor (z = 0), at the
  phase's first sample (origin) and last (destination); D = |V_dest - V_orig|;
  the asymmetry angle is 0 (sagittal models).  Frequency, duration and
  coupling are the spec's ``ergonomics.niosh``.
* **Lumbar load** (single equivalent muscle): the lumbar joint's reaction
  (``dynamics.contact.joint_reaction``: the force the pelvis exerts on the
  trunk, with the load and the ground reactions applied) and moment M give

      C = |M| / d + F . e_axial          S = -F . e_anterior

  with d the equivalent back muscle's moment arm (``ergonomics.lumbar.moment_arm``,
  5 cm), its line of action along the trunk, and the disc plane perpendicular
  to the trunk's axis (e_axial, e_anterior: the z and x axes of the lumbar
  joint's child body).  Peaks and the time above NIOSH's 3400 N action limit
  and 6400 N maximum permissible limit.  The presets' lumbar joint is at the
  omphalion (about L3/L4), not at L5/S1: the record says so (``level``).
* **Percent of strength**: tau / tau_limit per actuated joint over time, the
  limit of the direction the moment acts in (the skeleton's effort limits:
  peak isometric torques scaled to the subject; a phase's ``strength_limits``
  constraint replaces them for the DOFs it names, a ``dynamic_strength``
  constraint by its bounds at the motion's angles and speeds).

The time series go to ``phases/<phase>/ergonomics.csv``; peaks, times and the
NIOSH records to ``summary.json`` (``phases[i].ergonomics``, and the task's
``ergonomics``: every lift, the largest lifting index, the lumbar load and
strength over the timeline).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionspec.results.niosh import LiftGeometry, TaskInputs, evaluate
from motionspec.skeleton.model import Skeleton, stack

ACTION_LIMIT_N = 3400.0  # NIOSH (1981) Work Practices Guide: action limit of L5/S1 compression
MAXIMUM_PERMISSIBLE_N = 6400.0  # ... and its maximum permissible limit
DEFAULT_MOMENT_ARM_M = 0.05  # erector spinae, the fixed value of Chaffin's static models (docs/ergonomics.md)
ERGONOMICS_CSV = "ergonomics.csv"


@dataclass(frozen=True)
class Inputs:
    """The spec's ``ergonomics`` section resolved: NIOSH task inputs, which phases are lifts, the moment arm,
    and which of them the spec gave (the rest are defaults)."""

    niosh: TaskInputs = TaskInputs()
    lift_phases: tuple[str, ...] | None = None
    moment_arm: float = DEFAULT_MOMENT_ARM_M
    given: tuple[str, ...] = ()

    def record(self) -> dict:
        n = self.niosh
        return {"niosh": {"frequency_per_min": 60.0 * n.frequency, "duration": n.duration, "coupling": n.coupling,
                          "significant_control": n.significant_control},
                "lumbar": {"moment_arm_m": self.moment_arm},
                "given_in_spec": list(self.given),
                "defaults": [k for k in ("niosh.frequency", "niosh.duration", "niosh.coupling", "lumbar.moment_arm")
                             if k not in self.given]}


def inputs_of(task) -> Inputs:
    """The task's ``ergonomics`` section (``spec.models.ErgonomicsSpec``), defaults where it is silent."""
    spec = getattr(task, "ergonomics", None)
    if spec is None:
        return Inputs()
    n = spec.niosh
    given = [f"niosh.{k}" for k in sorted(n.model_fields_set)] + [f"lumbar.{k}" for k in
                                                                  sorted(spec.lumbar.model_fields_set)]
    return Inputs(TaskInputs(n.frequency, n.duration, n.coupling, n.significant_control),
                  tuple(n.phases) if n.phases is not None else None, spec.lumbar.moment_arm, tuple(given))


# ------------------------------------------------------------------ dynamics of a table
def table_dynamics(table: Mapping[str, np.ndarray], skeleton: Skeleton, load=None):
    """Inverse dynamics at every sample of ``table`` with the load and each contact body's ground wrench
    (``grf/grm.<body>.*`` columns): the ``DynamicsResult`` whose ``tau`` reproduces the table's."""
    from motionspec.dynamics.algebra import numpy_ops
    from motionspec.dynamics.contact import ContactWrench, apply_contact_wrenches
    from motionspec.dynamics.inverse import inverse_dynamics

    coords = [[np.asarray(table[f"{kind}.{dof}"], dtype=float) for dof in skeleton.dof_names]
              for kind in ("q", "qd", "qdd")]
    result = inverse_dynamics(skeleton, *coords, [load] if load is not None else [], numpy_ops())
    wrenches = []
    for body in skeleton.bodies:
        names = [f"{kind}.{body}.{axis}" for kind in ("grf", "grm") for axis in "xyz"]
        if all(name in table for name in names):
            values = [np.asarray(table[name], dtype=float) for name in names]
            wrenches.append(ContactWrench(body, tuple(values[:3]), tuple(values[3:])))
    return apply_contact_wrenches(skeleton, result, wrenches) if wrenches else result


# ------------------------------------------------------------------ lumbar load
def lumbar_series(table: Mapping[str, np.ndarray], skeleton: Skeleton, dynamics,
                  moment_arm: float = DEFAULT_MOMENT_ARM_M) -> dict[str, np.ndarray] | None:
    """Moment, joint reaction (axial, anterior), equivalent muscle force, compression and shear at the
    lumbar joint (``SkeletonRoles.lumbar_joint``) per sample; None for a model without one."""
    from motionspec.dynamics.contact import joint_reaction

    dof = skeleton.roles.lumbar_joint
    if dof is None:
        return None
    n = len(table["time"])
    joint = skeleton.joint(dof)
    R = np.array([[np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in row]
                  for row in dynamics.kinematics.bodies[joint.child].R])  # (3, 3, n)
    axial, anterior = R[:, 2, :], R[:, 0, :]
    force = stack(joint_reaction(skeleton, dynamics, dof).force, (n,))  # pelvis on trunk (N, world)
    moment = np.broadcast_to(np.asarray(dynamics.tau[skeleton.dof_index[dof]], dtype=float), (n,))
    reaction_axial = np.sum(force * axial, axis=0)  # > 0: the trunk pushed up along its axis, compressing
    muscle = np.abs(moment) / moment_arm
    return {"moment": moment.copy(), "muscle_force": muscle, "reaction_axial": reaction_axial,
            "compression": muscle + reaction_axial, "shear": -np.sum(force * anterior, axis=0)}


def time_above(time: np.ndarray, values: np.ndarray, limit: float) -> float:
    """Time (s) the piecewise-linear ``values`` spend above ``limit`` (crossings interpolated)."""
    t, y = np.asarray(time, dtype=float), np.asarray(values, dtype=float) - limit
    total = 0.0
    for i in range(len(t) - 1):
        a, b, dt = y[i], y[i + 1], t[i + 1] - t[i]
        if a > 0 and b > 0:
            total += dt
        elif a > 0 or b > 0:
            total += dt * max(a, b) / abs(b - a)
    return float(total)


def lumbar_summary(time: np.ndarray, series: Mapping[str, np.ndarray], dof: str, moment_arm: float,
                   level: str) -> dict:
    """Peaks and times of one phase's lumbar load, and the verdict against NIOSH's two limits."""
    c, s, m = series["compression"], series["shear"], series["moment"]
    i, j, k = int(np.argmax(c)), int(np.argmax(np.abs(s))), int(np.argmax(np.abs(m)))
    peak = float(c[i])
    verdict = ("above the maximum permissible limit" if peak > MAXIMUM_PERMISSIBLE_N else
               "above the action limit" if peak > ACTION_LIMIT_N else "below the action limit")
    return {"joint": dof, "level": level, "moment_arm_m": moment_arm,
            "peak_compression_n": peak, "time_of_peak_compression_s": float(time[i]),
            "peak_shear_n": float(s[j]), "time_of_peak_shear_s": float(time[j]),
            "peak_moment_n_m": float(m[k]), "time_of_peak_moment_s": float(time[k]),
            "action_limit_n": ACTION_LIMIT_N, "maximum_permissible_limit_n": MAXIMUM_PERMISSIBLE_N,
            "time_above_action_limit_s": time_above(time, c, ACTION_LIMIT_N),
            "time_above_maximum_permissible_limit_s": time_above(time, c, MAXIMUM_PERMISSIBLE_N),
            "verdict": verdict}


def lumbar_level(skeleton: Skeleton) -> str:
    """Where the model's lumbar joint sits, said honestly (``SkeletonRoles.lumbar_level``, declared by the
    model: for the presets, the omphalion, not L5/S1)."""
    if skeleton.roles.lumbar_level:
        return skeleton.roles.lumbar_level
    return f"the lumbar joint {skeleton.roles.lumbar_joint!r} of the {skeleton.name} model (level not declared)"


# ------------------------------------------------------------------ strength
def strength_limits(skeleton: Skeleton, strengths: Mapping[str, float] | None = None) -> dict[str, tuple[float, float]]:
    """(lower, upper) moment limit per actuated DOF: the effort limits, or +-S_i where ``strengths`` names it."""
    limits = {}
    for joint in skeleton.joints:
        if not joint.actuated:
            continue
        if strengths and joint.name in strengths:
            limits[joint.name] = (-float(strengths[joint.name]), float(strengths[joint.name]))
        elif joint.effort_limits is not None:
            limits[joint.name] = (float(joint.effort_limits[0]), float(joint.effort_limits[1]))
    return limits


def strength_percent(tau: np.ndarray, limits) -> np.ndarray:
    """100 tau / limit of the direction tau acts in (upper for tau >= 0, |lower| below); NaN where that limit
    is 0 (the joint cannot act that way).  ``limits`` = (lower, upper): numbers, or arrays like ``tau`` (a
    dynamic strength, a function of q and q-dot)."""
    tau = np.asarray(tau, dtype=float)
    lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), tau.shape) for v in limits)
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(hi > 0, 100.0 * tau / np.where(hi > 0, hi, 1.0), np.nan)
        lower = np.where(lo < 0, 100.0 * tau / np.where(lo < 0, lo, 1.0), np.nan)
    return np.where(tau >= 0.0, upper, lower)


def dynamic_limits(table: Mapping[str, np.ndarray], skeleton: Skeleton,
                   dofs: Sequence[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(lower, upper) per sample of each DOF's dynamic strength at the table's q and q-dot (``skeleton.strength``
    at the subject's strength percentile: the bounds a dynamic-strength constraint imposes)."""
    from motionspec.dynamics.algebra import numpy_ops

    out = {}
    for dof in dofs:
        strength = skeleton.joint(dof).strength
        if strength is None or f"q.{dof}" not in table:
            continue
        q, qd = (np.asarray(table[f"{k}.{dof}"], dtype=float) for k in ("q", "qd"))
        lo, hi = strength.bounds(q, qd, numpy_ops())
        out[dof] = tuple(np.broadcast_to(np.asarray(v, dtype=float), q.shape) for v in (lo, hi))
    return out


def strength_summary(time: np.ndarray, series: Mapping[str, np.ndarray], limits: Mapping[str, tuple[float, float]],
                     tau: Mapping[str, np.ndarray]) -> dict:
    """Per joint: peak percent of strength, when, in which direction and against which limit."""
    joints = {}
    for dof, percent in series.items():
        if not np.any(np.isfinite(percent)):
            continue
        i = int(np.nanargmax(percent))
        positive = bool(tau[dof][i] >= 0)
        limit = np.broadcast_to(np.asarray(limits[dof][1 if positive else 0], dtype=float), percent.shape)[i]
        joints[dof] = {"peak_percent": float(percent[i]), "time_s": float(time[i]),
                       "direction": "positive" if positive else "negative", "limit_n_m": float(limit),
                       "basis": "dynamic" if np.ndim(limits[dof][0]) else "static"}
    worst = max(joints, key=lambda d: joints[d]["peak_percent"], default=None)
    return {"joints": joints, "peak_joint": worst,
            "peak_percent": joints[worst]["peak_percent"] if worst is not None else None}


# ------------------------------------------------------------------ NIOSH geometry
def ankle_midpoint(skeleton: Skeleton, kinematics, n: int) -> np.ndarray | None:
    """World position (3, n) of the ankles' midpoint: the origins of each foot's first body (its ankle joint); a
    fixed-base model without feet stands on the joint that holds it to the world (the five-link model's ankle)."""
    bodies = [foot.bodies[0] for foot in skeleton.roles.feet if foot.bodies]
    if not bodies and not skeleton.floating_dofs:
        bodies = [j.child for j in skeleton.joints if j.parent == "world"][:1]
    if not bodies:
        return None
    return np.mean([stack(kinematics.bodies[b].p, (n,)) for b in bodies], axis=0)


def lift_geometry(table: Mapping[str, np.ndarray], skeleton: Skeleton, kinematics, grip: str) -> LiftGeometry | None:
    """H and V of the hands (the ``grip`` point's columns) at the first and last sample (module docstring)."""
    n = len(table["time"])
    ankles = ankle_midpoint(skeleton, kinematics, n)
    if f"{grip}.x" not in table or ankles is None:
        return None
    hand = np.array([np.asarray(table[f"{grip}.{a}"], dtype=float) if f"{grip}.{a}" in table else np.zeros(n)
                     for a in "xyz"])
    h = np.hypot(hand[0] - ankles[0], hand[1] - ankles[1])
    return LiftGeometry(float(h[0]), float(hand[2, 0]), float(h[-1]), float(hand[2, -1]))


# ------------------------------------------------------------------ one phase
@dataclass(frozen=True)
class PhaseIndices:
    """One phase's ergonomics: the ``summary.json`` record and the time series of ``ergonomics.csv``."""

    record: dict
    series: dict[str, np.ndarray]


def phase_ergonomics(table: Mapping[str, np.ndarray], skeleton: Skeleton, load=None, *, inputs: Inputs = Inputs(),
                     lift: bool = False, grip: str | None = None, load_mass: float | None = None,
                     strengths: Mapping[str, float] | None = None,
                     dynamic: Sequence[str] | None = None) -> PhaseIndices:
    """The indices of one phase's table (``lift``: the phase is a lift or lowering of the load held at ``grip``;
    ``strengths``: a ``strength_limits`` constraint's S_i; ``dynamic``: the DOFs of a ``dynamic_strength``
    constraint, whose bounds then replace the static limits of those DOFs)."""
    time = np.asarray(table["time"], dtype=float)
    dynamics = table_dynamics(table, skeleton, load)
    record: dict = {}
    series: dict[str, np.ndarray] = {"time": time}
    if lift and grip is not None and load_mass is not None:
        geometry = lift_geometry(table, skeleton, dynamics.kinematics, grip)
        if geometry is not None:
            record["niosh"] = evaluate(geometry, load_mass, inputs.niosh)
    lumbar = lumbar_series(table, skeleton, dynamics, inputs.moment_arm)
    if lumbar is not None:
        dof = skeleton.roles.lumbar_joint
        record["lumbar"] = lumbar_summary(time, lumbar, dof, inputs.moment_arm, lumbar_level(skeleton))
        series.update({f"lumbar.{name}": values for name, values in lumbar.items()})
    static = strength_limits(skeleton, strengths)
    limits: dict = dict(static)
    if dynamic is not None:
        limits.update(dynamic_limits(table, skeleton, dynamic))
    tau = {dof: np.asarray(table[f"tau.{dof}"], dtype=float) for dof in limits if f"tau.{dof}" in table}
    percent = {dof: strength_percent(tau[dof], limits[dof]) for dof in tau}
    record["strength"] = strength_summary(time, percent, limits, tau)
    record["strength"]["limits_n_m"] = {dof: list(static[dof]) for dof in tau if dof in static}
    if dynamic is not None:
        record["strength"]["dynamic"] = {"joints": sorted(set(dynamic) & set(tau))}
    series.update({f"strength.{dof}": values for dof, values in percent.items()})
    return PhaseIndices(record, series)


def declared_strengths(task, phase: str, skeleton: Skeleton) -> dict:
    """DOF -> the strength the phase's enabled constraints impose on it, as they declare it through the
    optional plugin method ``strength_bounds(skeleton)``: a (lower, upper) pair in N m (a static strength),
    or an object with ``bounds(q, qd, ops)`` (a dynamic one, ``skeleton.strength.JointStrength``)."""
    out: dict = {}
    for term in task.phases[phase].constraints:
        declare = getattr(term.plugin(), "strength_bounds", None) if term.enabled else None
        if declare is not None:
            out.update(declare(skeleton))
    return out


def phase_strengths(task, phase: str, skeleton: Skeleton) -> dict[str, float]:
    """The static strengths S_i the phase's constraints declare (DOF -> N m, the upper bound)."""
    return {dof: float(b[1]) for dof, b in declared_strengths(task, phase, skeleton).items() if isinstance(b, tuple)}


def phase_dynamic_strength(task, phase: str, skeleton: Skeleton) -> list[str] | None:
    """The DOFs whose dynamic strength the phase's constraints impose; None without one."""
    dofs = [dof for dof, b in declared_strengths(task, phase, skeleton).items() if not isinstance(b, tuple)]
    return dofs or None


def lift_phases(task, inputs: Inputs) -> set[str]:
    """The phases the NIOSH equation applies to: the spec's list, else each phase that grips or releases the
    load (``results.checks.phase_facts``)."""
    from motionspec.results.checks import phase_facts

    if task.load is None:
        return set()
    if inputs.lift_phases is not None:
        return set(inputs.lift_phases)
    found = set()
    for name in task.phases:
        facts = phase_facts(task, name)
        if facts.grip or facts.release:
            found.add(name)
    return found


# ------------------------------------------------------------------ the task
def task_ergonomics(phases: Mapping[str, dict], task, inputs: Inputs) -> dict:
    """The task's block: inputs, every lift and the largest lifting index, the lumbar load and the strength
    over the timeline (each phase counted as often as the timeline repeats it; peaks over all phases)."""
    repeats = {name: 1 for name in phases}
    if task.graph.timeline:
        repeats = {name: 0 for name in phases}
        for entry in task.graph.timeline:
            if entry.phase in repeats:
                repeats[entry.phase] += entry.repeat
    lifts = [{"phase": name, **rec["niosh"]} for name, rec in phases.items() if "niosh" in rec]
    indices = [lift["lifting_index"] for lift in lifts]
    out: dict = {"inputs": inputs.record(),
                 "niosh": {"lifts": lifts,
                           "lifting_index": (None if not lifts or None in indices else max(indices)),
                           "phase": (max(lifts, key=lambda r: math.inf if r["lifting_index"] is None
                                         else r["lifting_index"])["phase"] if lifts else None)}}
    lumbar = {name: rec["lumbar"] for name, rec in phases.items() if "lumbar" in rec}
    if lumbar:
        worst = max(lumbar, key=lambda n: lumbar[n]["peak_compression_n"])
        shear = max(lumbar, key=lambda n: abs(lumbar[n]["peak_shear_n"]))
        out["lumbar"] = {
            **{k: lumbar[worst][k] for k in ("joint", "level", "moment_arm_m", "action_limit_n",
                                             "maximum_permissible_limit_n", "verdict")},
            "peak_compression_n": lumbar[worst]["peak_compression_n"], "phase_of_peak_compression": worst,
            "peak_shear_n": lumbar[shear]["peak_shear_n"], "phase_of_peak_shear": shear,
            "time_above_action_limit_s": sum(repeats[n] * r["time_above_action_limit_s"] for n, r in lumbar.items()),
            "time_above_maximum_permissible_limit_s": sum(
                repeats[n] * r["time_above_maximum_permissible_limit_s"] for n, r in lumbar.items())}
    joints: dict[str, dict] = {}
    for name, rec in phases.items():
        for dof, j in rec.get("strength", {}).get("joints", {}).items():
            if dof not in joints or j["peak_percent"] > joints[dof]["peak_percent"]:
                joints[dof] = {**j, "phase": name}
    worst_joint = max(joints, key=lambda d: joints[d]["peak_percent"], default=None)
    out["strength"] = {"joints": joints, "peak_joint": worst_joint,
                       "peak_percent": joints[worst_joint]["peak_percent"] if worst_joint else None}
    return out


def hands_column(task) -> str | None:
    """The columns (``<name>.x`` ...) where the hands are: the grip point, or the load's centre for a load held
    between two hands (NIOSH measures H and V at the midpoint between the hands)."""
    if task.load is None:
        return None
    points = task.load.grip.points
    return points[0] if len(points) == 1 else task.load.name


def add_ergonomics(summary: dict, task, outcomes: Sequence, directory: Path | None = None) -> dict:
    """Each phase's indices into ``summary['phases'][i]['ergonomics']`` (and its series into
    ``directory/phases/<phase>/ergonomics.csv`` when ``directory`` is given), the task's into
    ``summary['ergonomics']``; returns the latter."""
    from motionspec.results.io import write_columns

    inputs = inputs_of(task)
    lifts = lift_phases(task, inputs)
    grip = hands_column(task)
    records = {}
    for outcome in outcomes:
        problem, x = outcome.problem, outcome.result.x
        found = phase_ergonomics(outcome.trajectory(), problem.skeleton, problem.load_for(x), inputs=inputs,
                                 lift=outcome.name in lifts, grip=grip, load_mass=problem.load_mass(x),
                                 strengths=phase_strengths(task, outcome.name, problem.skeleton),
                                 dynamic=phase_dynamic_strength(task, outcome.name, problem.skeleton))
        records[outcome.name] = found.record
        if directory is not None:
            write_columns(Path(directory) / "phases" / outcome.name / ERGONOMICS_CSV, found.series)
    for entry in summary.get("phases", []):
        if entry.get("name") in records:
            entry["ergonomics"] = records[entry["name"]]
    summary["ergonomics"] = task_ergonomics(records, task, inputs)
    return summary["ergonomics"]


def ergonomics_directory(directory: Path) -> dict:
    """The indices of a results directory read back (skeleton and load from ``spec.resolved.yaml``, tables
    from the CSV files): ``{'phases': {name: record}, 'task': block, 'series': {name: columns}}``."""
    from motionspec.results.io import read_csv, read_json
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    directory = Path(directory)
    task = load_spec(directory / "spec.resolved.yaml")
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None else None
    inputs = inputs_of(task)
    lifts = lift_phases(task, inputs)
    summary = read_json(directory / "summary.json")
    records, series = {}, {}
    for entry in summary["phases"]:
        name = entry["name"]
        table = read_csv(directory / "phases" / name / "trajectory.csv")
        held, mass = load, (task.load.mass_kg if task.load is not None else None)
        if load is not None and entry.get("load_mass_free"):  # the optimum, not the spec's starting guess
            from motionspec.dynamics.loads import with_mass

            mass = float(entry["load_mass_kg"])
            held = with_mass(load, mass)
        found = phase_ergonomics(table, skeleton, held, inputs=inputs, lift=name in lifts,
                                 grip=hands_column(task), load_mass=mass,
                                 strengths=phase_strengths(task, name, skeleton),
                                 dynamic=phase_dynamic_strength(task, name, skeleton))
        records[name], series[name] = found.record, found.series
    return {"phases": records, "task": task_ergonomics(records, task, inputs), "series": series}
