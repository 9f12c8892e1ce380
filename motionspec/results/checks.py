"""Plausibility checks of a predicted motion: would a biomechanist believe it?  (docs/plausibility.md)

A converged solve can still predict a motion no reviewer would accept: joints
pressed against their range limits, a ground reaction that would need glue
(friction beyond mu) or that leaves the feet, a box that is already flying when
it is gripped, a lumbar moment below what merely holding the start posture
takes, jumps where phases are stitched.  These checks make such problems
visible with every solve: ``summary.json`` holds them per phase and for the
stitched motion, the console lists the warnings.

Everything is computed from the trajectory tables the results writer produces
(``trajectory_table``: columns ``q.<dof>``, ``tau.<dof>``, ``grf.*``, ``zmp.*``,
``grf/cop.<contact body>.*``, ``<load>.v*``, ``<point>.x`` ...) and the skeleton, so the
same code runs on a fresh solution and on a results directory read back
(:func:`check_directory`).  Each check is a dict::

    {"name", "value", "threshold", "unit", "status": "ok" | "warn", "explanation", ...details}

Thresholds and their sources are in docs/plausibility.md; they are module
constants here so the documentation and the code name the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motionspec.skeleton.model import JointKind, Skeleton

AT_LIMIT_BAND_RAD = math.radians(1.0)  # "at a range limit": within 1 deg of it
AT_LIMIT_FRACTION = 0.10  # ... for more than 10 % of a phase's samples
FRICTION_MU = 0.5  # static friction of shoe on floor, a common design value (docs/plausibility.md)
FRICTION_TOLERANCE = 0.01  # |F_t|/F_z may exceed mu by this much (interpolation between the nodes)
AIRBORNE_FRACTION = 0.05  # vertical ground force below 5 % of body weight: nearly airborne
SUPPORT_TOLERANCE_M = 0.005  # centre of pressure more than 5 mm outside the sole
LOADED_FRACTION = 0.01  # a contact body carrying less than 1 % of body weight has no meaningful CoP or friction ratio
SLIP_SPEED = 0.05  # m/s: a loaded sole point on the floor moving faster than this slides (docs/plausibility.md)
TOUCH_HEIGHT_M = 0.01  # a sole point within 1 cm of the floor (z = 0) touches it
LOAD_REST_SPEED = 0.1  # m/s: a box at grip or release moves slower than this
LUMBAR_RATIO = 1.0  # peak lumbar moment / static moment of the start posture
SEAM_QDD = 25.0  # rad/s^2
SEAM_TAU = 25.0  # N m
SEAM_GRF_FRACTION = 0.05  # of body weight
BETWEEN_NODES_RAD = math.radians(0.1)  # limits hold on the output grid within 0.1 deg
TORQUE_TOLERANCE = 0.01  # a joint torque may exceed its static strength by 1 % on the output grid
LOCAL_OPTIMA_TOLERANCE = 1e-4  # converged starts (solver.multistart) whose objectives differ by more: local optima


@dataclass(frozen=True)
class PhaseFacts:
    """What a phase's checks need besides its table: which ends grip or release the load.

    ``grip``: the phase start picks the load up (no graph edge joins it to an
    earlier phase); ``release``: the phase end puts it down or holds it still
    (no edge continues it).  ``load``: the ``HeldLoad`` (None without one);
    ``friction``: the phase's friction coefficient (``ground_contact.friction``);
    ``strengths``: DOF -> static strength S_i (N m) the phase's constraints declare (``strength_limits``),
    which replaces the skeleton's effort limits for that DOF in :func:`torque_within_strength`;
    ``dynamic``: the DOFs whose dynamic strength (a function of q and q-dot) the phase imposes, judged by it.
    """

    grip: bool = False
    release: bool = False
    load: object | None = None
    friction: float = FRICTION_MU
    strengths: Mapping[str, float] | None = None
    dynamic: tuple[str, ...] = ()


def check(name: str, value: float | None, threshold: float, unit: str, warn: bool, explanation: str,
          **detail) -> dict:
    """One check's record; ``value`` None (not computable) is never a warning."""
    value = None if value is None or not math.isfinite(value) else float(value)
    return {"name": name, "value": value, "threshold": float(threshold), "unit": unit,
            "status": "warn" if (warn and value is not None) else "ok", "explanation": explanation, **detail}


# ------------------------------------------------------------------ joint ranges
def joints_at_limit(table: Mapping[str, np.ndarray], skeleton: Skeleton) -> dict:
    """Fraction of samples each revolute joint spends within 1 deg of a range limit; warn above 10 %."""
    fractions = {}
    for joint in skeleton.joints:
        q = table.get(f"q.{joint.name}")
        if joint.limits is None or joint.kind is not JointKind.REVOLUTE or q is None or not len(q):
            continue
        lo, hi = joint.limits
        near = (q <= lo + AT_LIMIT_BAND_RAD) | (q >= hi - AT_LIMIT_BAND_RAD)
        fractions[joint.name] = float(np.mean(near))
    flagged = {n: round(f, 4) for n, f in sorted(fractions.items(), key=lambda kv: -kv[1]) if f > AT_LIMIT_FRACTION}
    worst = max(fractions.values(), default=0.0)
    if flagged:
        text = ", ".join(f"{n} {100 * f:.0f} %" for n, f in flagged.items())
        explanation = (f"joints within 1 deg of a range limit for more than 10 % of the samples ({text}): the "
                       "range of motion, not the task, shapes these angles")
    else:
        explanation = "no joint stays within 1 deg of a range limit for more than 10 % of the samples"
    return check("joints_at_limit", worst, AT_LIMIT_FRACTION, "fraction of samples", bool(flagged), explanation,
                 joints=flagged)


def limits_between_nodes(table: Mapping[str, np.ndarray], skeleton: Skeleton) -> dict:
    """Largest excursion of a joint beyond its range on the output grid (between the nodes too)."""
    worst, where = 0.0, None
    for joint in skeleton.joints:
        q = table.get(f"q.{joint.name}")
        if joint.limits is None or joint.kind is not JointKind.REVOLUTE or q is None or not len(q):
            continue
        lo, hi = joint.limits
        excess = float(max(lo - q.min(), q.max() - hi, 0.0))
        if excess > worst:
            worst, where = excess, joint.name
    warn = worst > BETWEEN_NODES_RAD
    explanation = (f"{where} leaves its range by {math.degrees(worst):.2f} deg between the nodes (more than 0.1 deg)"
                   if warn else "every joint stays inside its range on the output grid (within 0.1 deg)")
    return check("limits_between_nodes", math.degrees(worst), math.degrees(BETWEEN_NODES_RAD), "deg", warn,
                 explanation, joint=where)


# ------------------------------------------------------------------ joint torques
def torque_within_strength(table: Mapping[str, np.ndarray], skeleton: Skeleton,
                           strengths: Mapping[str, float] | None = None, dynamic: Sequence[str] = ()) -> dict | None:
    """Every actuated joint whose torque leaves its strength on the output grid; warn above 1 %.

    The limits are the skeleton's effort limits (the presets' peak isometric
    torques scaled to the subject), or +-S_i where the phase's ``strength_limits``
    names the DOF: the static strength whether or not the phase imposes it.  A
    DOF in ``dynamic`` (the phase's ``dynamic_strength``) is judged by its
    dynamic strength at the table's q and q-dot instead (a lengthening muscle
    may exceed its isometric peak).
    ``torque_limits`` holds them at the nodes only (unless ``between_nodes``), so
    a torque can peak above them between two nodes; a phase without any torque
    constraint is reported too (the motion needs more than the subject has).
    ``joints``: each joint above the tolerance with its peak share of the limit,
    when, the torque and the limit in the direction it acts.
    """
    from motionspec.results.ergonomics import dynamic_limits, strength_limits

    limits: dict = dict(strength_limits(skeleton, strengths))
    limits.update(dynamic_limits(table, skeleton, list(dynamic)))
    time = table.get("time")
    shares = {}
    for dof, bounds in limits.items():
        tau = table.get(f"tau.{dof}")
        if tau is None or not len(tau):
            continue
        tau = np.asarray(tau, dtype=float)
        lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), tau.shape) for v in bounds)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(tau >= 0, np.where(hi > 0, tau / np.where(hi > 0, hi, 1.0), 0.0),
                             np.where(lo < 0, tau / np.where(lo < 0, lo, -1.0), 0.0))
        i = int(np.argmax(share))
        shares[dof] = {"share": round(float(share[i]), 4), "time_s": float(time[i]) if time is not None else None,
                       "tau_n_m": round(float(tau[i]), 2), "limit_n_m": round(float(hi[i] if tau[i] >= 0 else lo[i]), 2),
                       "basis": "dynamic" if dof in dynamic else "static"}
    if not shares:
        return None
    flagged = {d: r for d, r in sorted(shares.items(), key=lambda kv: -kv[1]["share"])
               if r["share"] > 1.0 + TORQUE_TOLERANCE}
    worst_dof = max(shares, key=lambda d: shares[d]["share"])
    worst = shares[worst_dof]["share"]
    if flagged:
        text = ", ".join(f"{d} {100 * r['share']:.0f} % ({abs(r['tau_n_m']):.0f} of {abs(r['limit_n_m']):.0f} N m, "
                         f"t = {r['time_s']:.2f} s)" for d, r in flagged.items())
        explanation = (f"joint torques beyond the joints' strength on the output grid: {text} (torque_limits and "
                       "dynamic_strength hold at the nodes only unless 'between_nodes: true'; a phase without them "
                       "is not limited)")
    else:
        explanation = "every joint torque stays within its strength on the output grid (within 1 %)"
    return check("torque_within_strength", worst, 1.0 + TORQUE_TOLERANCE, "torque / strength", bool(flagged),
                 explanation, joint=worst_dof, joints=flagged)


# ------------------------------------------------------------------ ground reaction
def _forces(table: Mapping[str, np.ndarray]) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """(label, Fx, Fy, Fz): the total ground reaction and, where the table has them, each contact body's."""
    out = []
    if "grf.z" in table:
        out.append(("total", table["grf.x"], table.get("grf.y", 0 * table["grf.x"]), table["grf.z"]))
    bodies = sorted({n.split(".")[1] for n in table if n.startswith("grf.") and n.count(".") == 2})
    for body in bodies:
        fx, fz = table.get(f"grf.{body}.x"), table.get(f"grf.{body}.z")
        if fx is not None and fz is not None:
            out.append((body, fx, table.get(f"grf.{body}.y", 0 * fx), fz))
    return out


def friction(table: Mapping[str, np.ndarray], axis: str, mu: float = FRICTION_MU,
             body_weight: float = 0.0) -> dict | None:
    """Largest |F_tangential| / F_z ('x': anterior-posterior, 'y': lateral) where the ground pushes with more
    than 1 % of ``body_weight``."""
    worst, at, label = -1.0, None, None
    for name, fx, fy, fz in _forces(table):
        tangential = np.abs(fx if axis == "x" else fy)
        pushing = fz > max(1e-9, LOADED_FRACTION * body_weight)
        if not pushing.any():
            continue
        ratio = np.where(pushing, tangential / np.where(pushing, fz, 1.0), 0.0)
        i = int(np.argmax(ratio))
        if ratio[i] > worst:
            worst, at, label = float(ratio[i]), float(table["time"][i]), name
    if label is None:
        return None
    direction = "fore-aft" if axis == "x" else "lateral"
    warn = worst > mu + FRICTION_TOLERANCE
    explanation = (f"{direction} ground force up to {worst:.2f} x the vertical force ({label}, t = {at:.2f} s): "
                   f"more than a shoe's friction (mu = {mu}) can hold, the foot would slip" if warn else
                   f"{direction} ground force within mu = {mu} of the vertical force")
    return check(f"friction_{'fore_aft' if axis == 'x' else 'lateral'}", worst, mu, "|F_t|/F_z", warn, explanation,
                 time_s=at, contact=label)


def nearly_airborne(table: Mapping[str, np.ndarray], body_weight: float) -> dict | None:
    """Smallest vertical ground force as a fraction of body weight; warn below 5 % (the feet barely touch)."""
    if "grf.z" not in table or not len(table["grf.z"]):
        return None
    fz = table["grf.z"]
    i = int(np.argmin(fz))
    value = float(fz[i] / body_weight)
    warn = value < AIRBORNE_FRACTION
    explanation = (f"the vertical ground force falls to {100 * value:.1f} % of body weight at t = "
                   f"{table['time'][i]:.2f} s: {'the ground would have to pull' if value < 0 else 'nearly airborne'} "
                   "while the feet are meant to stand" if warn else
                   "the vertical ground force stays above 5 % of body weight")
    return check("vertical_force_min", value, AIRBORNE_FRACTION, "fraction of body weight", warn, explanation,
                 time_s=float(table["time"][i]))


def _sole(table, skeleton: Skeleton, body: str) -> list[str]:
    """The support points of a contact body (``Foot.supports``; else its foot's sole), if the table has them."""
    support = skeleton.roles.support_of(body)
    if not support:
        support = next((foot.sole for foot in skeleton.roles.feet if body in foot.bodies), ())
    return [p for p in support if f"{p}.x" in table]


def _outside(x: float, y: float, points: np.ndarray) -> float:
    """Distance (m) of (x, y) outside the support region of sole points (n, 2): an interval in the sagittal
    plane, a convex polygon in 3D (then the largest facet distance)."""
    if len(points) == 0:
        return math.nan
    if np.ptp(points[:, 1]) < 1e-3 or len(points) < 3:  # collinear along x (2D models)
        return float(max(points[:, 0].min() - x, x - points[:, 0].max(), 0.0))
    from scipy.spatial import ConvexHull

    try:
        hull = ConvexHull(points)
    except Exception:  # degenerate (collinear) soles
        return float(max(points[:, 0].min() - x, x - points[:, 0].max(), 0.0))
    return float(max(0.0, np.max(hull.equations[:, :2] @ np.array([x, y]) + hull.equations[:, 2])))


def support(table: Mapping[str, np.ndarray], skeleton: Skeleton, body_weight: float | None = None) -> dict | None:
    """Centre of pressure outside the support of the body that carries it.

    Each contact body's centre of pressure (``cop.<body>.x``) is checked
    against its own support (heel-ball of a hindfoot, ball-toe of a forefoot)
    wherever it carries load.  A table without per-body columns has its
    zero-moment point (the whole reaction's centre of pressure) checked
    against all soles, except where the vertical force is below 5 % of
    ``body_weight``: a centre of pressure of almost no force is undefined.
    """
    n = len(table.get("time", ()))
    bodies = [n_.split(".")[1] for n_ in table if n_.startswith("cop.") and n_.endswith(".x")]
    all_feet = [b for foot in skeleton.roles.feet for b in foot.bodies]
    worst, at, label = 0.0, None, None
    checked = False
    for i in range(n):
        cases = []
        for b in bodies:
            if table[f"grf.{b}.z"][i] > LOADED_FRACTION * (body_weight or 0.0):
                cases.append((b, table[f"cop.{b}.x"][i], table.get(f"cop.{b}.y", np.zeros(n))[i], [b]))
        if not bodies and "zmp.x" in table and not _unloaded(table, i, body_weight):
            cases.append(("zmp", table["zmp.x"][i], table.get("zmp.y", np.zeros(n))[i], all_feet))
        for name, x, y, feet in cases:
            names = list(dict.fromkeys(p for b in feet for p in _sole(table, skeleton, b)))
            if not names:
                continue
            points = np.array([[table[f"{p}.x"][i], table.get(f"{p}.y", np.zeros(n))[i]] for p in names])
            distance = _outside(float(x), float(y), points)
            checked = True
            if distance > worst:
                worst, at, label = distance, float(table["time"][i]), name
    if not checked:
        return None
    warn = worst > SUPPORT_TOLERANCE_M
    explanation = (f"the centre of pressure ({label}) lies {100 * worst:.1f} cm outside the soles of the feet in "
                   f"contact at t = {at:.2f} s: the ground cannot push there" if warn else
                   "the centre of pressure stays on the soles of the feet in contact")
    return check("cop_in_support", worst, SUPPORT_TOLERANCE_M, "m outside", warn, explanation, time_s=at,
                 contact=label)


def foot_slip(table: Mapping[str, np.ndarray], skeleton: Skeleton, body_weight: float) -> dict | None:
    """Fastest horizontal speed of a sole point that touches the floor while its body carries load.

    The contact rows hold a foot's points at the nodes within their tolerance; unless ``ground_contact``
    sets ``no_slip`` nothing holds their velocity there or between the nodes, and a foot that carries the body while it slides needs friction it may
    not have.  Per contact body with its own reaction (``grf.<body>.z`` above 1 % of ``body_weight``), else
    every foot while the whole reaction is (above 5 %); speeds from the output grid's positions.
    """
    time = np.asarray(table.get("time", ()), dtype=float)
    if len(time) < 3:
        return None
    bodies = sorted({n.split(".")[1] for n in table if n.startswith("grf.") and n.count(".") == 2})
    if bodies:
        loads = [(b, table[f"grf.{b}.z"] > LOADED_FRACTION * body_weight) for b in bodies if f"grf.{b}.z" in table]
    elif "grf.z" in table:
        loaded = table["grf.z"] > AIRBORNE_FRACTION * body_weight
        loads = [(b, loaded) for foot in skeleton.roles.feet for b in foot.bodies]
    else:
        return None
    worst, at, where = 0.0, None, None
    for body, loaded in loads:
        for point in _sole(table, skeleton, body):
            vx = np.gradient(np.asarray(table[f"{point}.x"], dtype=float), time)
            vy = np.gradient(np.asarray(table[f"{point}.y"], dtype=float), time) if f"{point}.y" in table else 0 * vx
            touching = loaded & (np.asarray(table[f"{point}.z"], dtype=float) < TOUCH_HEIGHT_M)
            speed = np.where(touching, np.hypot(vx, vy), 0.0)
            i = int(np.argmax(speed))
            if touching.any() and (where is None or speed[i] > worst):
                worst, at, where = float(speed[i]), float(time[i]), point
    if where is None:
        return None
    warn = worst > SLIP_SPEED
    explanation = (f"{where} slides at {100 * worst:.1f} cm/s on the floor at t = {at:.2f} s while its foot carries "
                   "load: the contact rows hold the feet's points at the nodes only (set 'ground_contact: {no_slip: "
                   "1 cm/s}', tighten 'foot_contact', or add 'rest' where the phase starts or ends)" if warn else
                   f"the loaded soles stay put on the floor (at most {100 * worst:.1f} cm/s)")
    return check("foot_slip", worst, SLIP_SPEED, "m/s", warn, explanation, time_s=at, point=where)


def _unloaded(table: Mapping[str, np.ndarray], i: int, body_weight: float | None) -> bool:
    """Whether sample i carries less than ``AIRBORNE_FRACTION`` of body weight vertically."""
    return body_weight is not None and "grf.z" in table and table["grf.z"][i] < AIRBORNE_FRACTION * body_weight


# ------------------------------------------------------------------ the load
def load_speed(table: Mapping[str, np.ndarray], load_name: str, where: str) -> dict | None:
    """Speed of the load's centre at the first ('grip') or last ('release') sample; warn above 0.1 m/s."""
    columns = [f"{load_name}.v{a}" for a in "xyz"]
    if not all(c in table for c in columns) or not len(table[columns[0]]):
        return None
    i = 0 if where == "grip" else -1
    speed = float(math.sqrt(sum(float(table[c][i]) ** 2 for c in columns)))
    warn = speed > LOAD_REST_SPEED
    moment = ("at the grip, where it still rests on its support" if where == "grip" else
              "at the end, where it is set down or held still")
    explanation = (f"the {load_name} moves at {speed:.2f} m/s {moment}: the predicted motion "
                   f"{'starts' if where == 'grip' else 'ends'} in mid-movement (add 'rest' at that end)" if warn else
                   f"the {load_name} is at rest {moment} (< 0.1 m/s)")
    return check(f"load_speed_{where}", speed, LOAD_REST_SPEED, "m/s", warn, explanation)


# ------------------------------------------------------------------ lumbar moment
def lumbar_dof(skeleton: Skeleton) -> str | None:
    """The DOF the model declares as its lumbar joint (L5/S1), if any (``SkeletonRoles.lumbar_joint``)."""
    return skeleton.roles.lumbar_joint


def static_moment(skeleton: Skeleton, q: Sequence[float], load=None, dof: str | None = None) -> float:
    """|tau_dof| of the posture q held still (zero velocities and accelerations), with the load in the hands.

    ``dof`` must lie above the floating base (the lumbar joint): how the
    ground reaction divides between the feet does not reach it.
    """
    from motionspec.dynamics.algebra import ops_for
    from motionspec.dynamics.inverse import inverse_dynamics

    zeros = [0.0] * skeleton.n_dof
    result = inverse_dynamics(skeleton, [float(v) for v in q], zeros, zeros, [load] if load is not None else [],
                              ops_for(0.0))
    return abs(float(result.tau[skeleton.dof_index[dof or lumbar_dof(skeleton)]]))


def lumbar_moment(table: Mapping[str, np.ndarray], skeleton: Skeleton, facts: PhaseFacts) -> dict | None:
    """Peak lumbar moment against the static moment of the start posture; warn when the peak is smaller."""
    dof = lumbar_dof(skeleton)
    if dof is None or f"tau.{dof}" not in table or not len(table[f"tau.{dof}"]):
        return None
    q0 = [float(table[f"q.{d}"][0]) for d in skeleton.dof_names]
    static = static_moment(skeleton, q0, facts.load, dof)
    peak = float(np.max(np.abs(table[f"tau.{dof}"])))
    ratio = peak / static if static > 1e-9 else math.inf
    warn = ratio < LUMBAR_RATIO
    explanation = (f"peak {dof} moment {peak:.0f} N m is below the {static:.0f} N m needed just to hold the start "
                   "posture still: the motion borrows momentum it never built up (not at rest at the start?)"
                   if warn else f"peak {dof} moment {peak:.0f} N m >= {static:.0f} N m static at the start posture")
    return check("lumbar_moment", ratio if math.isfinite(ratio) else None, LUMBAR_RATIO, "peak / static", warn,
                 explanation, dof=dof, peak_n_m=peak, static_n_m=static)


# ------------------------------------------------------------------ seams
def seams(records: Sequence[dict], skeleton: Skeleton) -> list[dict]:
    """Jumps of q-ddot, tau (revolute DOFs) and the vertical ground reaction across each seam.

    ``records`` are the stitcher's seams (``summary['seams']``): each compares
    the two phases' values at the seam instant itself, so a steep but
    continuous force (a foot unloading in 50 ms) is not mistaken for a jump.
    """
    weight = skeleton.total_mass * skeleton.gravity
    limits = {"qdd": (SEAM_QDD, "rad/s^2"), "tau": (SEAM_TAU, "N m"), "grf": (SEAM_GRF_FRACTION * weight, "N")}
    worst = {k: (0.0, None) for k in limits}
    for record in records:
        for kind in limits:
            value = record.get("max_jump", {}).get(kind)
            if value is not None and value > worst[kind][0]:
                worst[kind] = (float(value), float(record["time_s"]))
    out = []
    names = {"qdd": "joint acceleration", "tau": "joint moment", "grf": "vertical ground force"}
    for kind, (limit, unit) in limits.items():
        value, at = worst[kind]
        warn = value > limit
        explanation = (f"the {names[kind]} jumps by {value:.0f} {unit} at the seam at t = {at:.2f} s: "
                       "the phases are joined, not continued" if warn else
                       f"no {names[kind]} jump above {limit:.0f} {unit} at any seam")
        out.append(check(f"seam_{kind}_jump", value, limit, unit, warn, explanation, time_s=at))
    return out


# ------------------------------------------------------------------ multistart
def _converged(status: str | None) -> bool:
    """Whether a recorded status (``Status``'s value) is one the solver converged with."""
    from motionspec.nlp.status import Status

    try:
        return Status(status).converged
    except ValueError:
        return False


def local_optima(multistart: Mapping | None, anchor: str | None = None) -> dict | None:
    """The converged starts of a multistart (``summary.json`` -> ``phases[i].multistart``) against each other:
    the spread of their objectives relative to the larger magnitude; warn above ``LOCAL_OPTIMA_TOLERANCE``.
    With a free load mass (a maximum-weight task) the explanation gives the weights' range too.  ``anchor``: the
    starts are those of the anchor (single-objective solve) minimizing that term.  None without a multistart of
    at least two starts."""
    if not multistart or len(multistart.get("runs", [])) < 2:
        return None
    runs = multistart["runs"]
    done = [r for r in runs if _converged(r.get("status")) and r.get("objective") is not None]
    n = f"{len(done)} converged of {len(runs)} starts"
    kept = multistart.get("kept")
    whose = {} if anchor is None else {"anchor": anchor}
    of = "" if anchor is None else f" (the anchor minimizing {anchor})"
    if len(done) < 2:
        return check("local_optima", None, LOCAL_OPTIMA_TOLERANCE, "relative", False,
                     f"fewer than two starts converged{of} ({n}): nothing to compare", kept=kept, converged=len(done),
                     **whose)
    values = [float(r["objective"]) for r in done]
    low, high = min(values), max(values)
    spread = (high - low) / max(abs(low), abs(high), 1e-300)
    warn = spread > LOCAL_OPTIMA_TOLERANCE
    weights = [float(r["load_weight_N"]) for r in done if r.get("load_weight_N") is not None]
    if warn:
        explanation = f"local optima{of}: objectives from {low:.6g} to {high:.6g} over {n}"
        if len(weights) == len(done) and weights:
            explanation += f"; load weight from {min(weights):.4g} to {max(weights):.4g} N"
        explanation += (f"; kept start {kept} (the lowest objective){'' if kept == 0 else ', not the usual guess'}:"
                        " the optimum depends on where the solver starts (more starts, or a wider spread, may find"
                        " a better one)")
    else:
        explanation = (f"every converged start{of} reached the same objective {low:.6g} (within "
                       f"{LOCAL_OPTIMA_TOLERANCE:g}; {n})")
    return check("local_optima", spread, LOCAL_OPTIMA_TOLERANCE, "relative", warn, explanation, kept=kept,
                 converged=len(done), objectives=[low, high], **whose,
                 **({"load_weight_n": [min(weights), max(weights)]} if weights else {}))


# ------------------------------------------------------------------ collections
def phase_checks(table: Mapping[str, np.ndarray], skeleton: Skeleton, load_name: str | None = None,
                 facts: PhaseFacts = PhaseFacts()) -> list[dict]:
    """Every check that applies to one phase's trajectory table."""
    weight = skeleton.total_mass * skeleton.gravity
    found = [joints_at_limit(table, skeleton), limits_between_nodes(table, skeleton),
             torque_within_strength(table, skeleton, facts.strengths, facts.dynamic),
             friction(table, "x", facts.friction, weight), friction(table, "y", facts.friction, weight),
             nearly_airborne(table, weight), support(table, skeleton, weight), foot_slip(table, skeleton, weight)]
    if load_name is not None:
        if facts.grip:
            found.append(load_speed(table, load_name, "grip"))
        if facts.release:
            found.append(load_speed(table, load_name, "release"))
    found.append(lumbar_moment(table, skeleton, facts))
    return [c for c in found if c is not None]


def motion_checks(columns: Mapping[str, np.ndarray], seam_records: Sequence[dict], skeleton: Skeleton,
                  load_name: str | None = None) -> list[dict]:
    """Checks of the stitched motion: seams, the load at the motion's two ends, limits on the whole grid."""
    found = [*seams(seam_records, skeleton), limits_between_nodes(columns, skeleton)]
    if load_name is not None:
        found += [load_speed(columns, load_name, "grip"), load_speed(columns, load_name, "release")]
    return [c for c in found if c is not None]


def warnings(phases: Mapping[str, Sequence[dict]], motion: Sequence[dict] = ()) -> list[str]:
    """One line per warning: '<phase>: <explanation>'."""
    lines = [f"{phase}: {c['explanation']}" for phase, found in phases.items() for c in found if c["status"] == "warn"]
    lines += [f"motion: {c['explanation']}" for c in motion if c["status"] == "warn"]
    return lines


def phase_facts(task, phase: str, load=None, skeleton: Skeleton | None = None) -> PhaseFacts:
    """Grip and release ends of a phase from the spec's graph: an end no edge joins to another phase; with
    ``skeleton``, the static strengths its constraints declare."""
    joined = {end for edge in task.graph.edges for end in (edge.source, edge.target)}
    has_load = task.load is not None
    spec = task.phases[phase]
    mu = spec.ground_contact.friction if spec.ground_contact is not None else FRICTION_MU
    return PhaseFacts(grip=has_load and f"{phase}.start" not in joined,
                      release=has_load and f"{phase}.end" not in joined, load=load, friction=mu,
                      **_declared(task, phase, skeleton))


def _declared(task, phase: str, skeleton: Skeleton | None) -> dict:
    """PhaseFacts' ``strengths`` (DOF -> N m) and ``dynamic`` (DOFs) the phase's constraints declare."""
    if skeleton is None:
        return {}
    from motionspec.results.ergonomics import phase_dynamic_strength, phase_strengths

    return {"strengths": phase_strengths(task, phase, skeleton) or None,
            "dynamic": tuple(phase_dynamic_strength(task, phase, skeleton) or ())}


# ------------------------------------------------------------------ a results directory
def check_directory(directory: Path) -> dict:
    """The checks of a results directory read back: {'phases': {name: [...]}, 'motion': [...], 'warnings': [...]}.

    The skeleton and the load are rebuilt from ``spec.resolved.yaml``; tables from the CSV files.
    """
    import json

    from motionspec.results.io import read_csv
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    directory = Path(directory)
    task = load_spec(directory / "spec.resolved.yaml")
    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None else None
    load_name = task.load.name if task.load is not None else None
    summary = json.loads((directory / "summary.json").read_text(encoding="utf-8"))
    phases = {}
    for entry in summary["phases"]:
        table = read_csv(directory / "phases" / entry["name"] / "trajectory.csv")
        held = load
        if load is not None and entry.get("load_mass_free"):  # the optimum, not the spec's starting guess
            from motionspec.dynamics.loads import with_mass

            held = with_mass(load, float(entry["load_mass_kg"]))
        phases[entry["name"]] = phase_checks(table, skeleton, load_name,
                                              phase_facts(task, entry["name"], held, skeleton))
        phases[entry["name"]] += _optima(entry)
    motion: list[dict] = []
    if (directory / "trajectory.csv").exists() and "timeline" in summary:
        columns = read_csv(directory / "trajectory.csv")  # its text column 'phase' names the slots
        motion = motion_checks(columns, summary.get("seams", []), skeleton, load_name)
    return {"phases": phases, "motion": motion, "warnings": warnings(phases, motion)}


def _optima(entry: Mapping) -> list[dict]:
    """A phase summary's ``local_optima`` checks: its own starts' and each anchor's (empty without a multistart)."""
    anchors = (entry.get("anchors") or {}).get("multistart", {})
    found = [local_optima(entry.get("multistart"))] + [local_optima(m, term) for term, m in anchors.items()]
    return [c for c in found if c is not None]


# ------------------------------------------------------------------ a fresh solve
def add_checks(summary: dict, task, outcomes: Sequence, stitched=None) -> dict:
    """Put every phase's checks into ``summary['phases'][i]['checks']`` and the motion's and the warning list into
    ``summary['checks']``; returns ``summary['checks']``."""
    load_name = task.load.name if task.load is not None else None
    phases = {}
    for outcome in outcomes:
        problem = outcome.problem
        table = outcome.trajectory()
        phases[outcome.name] = phase_checks(table, problem.skeleton, load_name,
                                            phase_facts(task, outcome.name, problem.load_for(outcome.result.x),
                                                        problem.skeleton))
    motion: list[dict] = []
    if stitched is not None and outcomes:
        motion = motion_checks(stitched.columns, stitched.seams, outcomes[0].problem.skeleton, load_name)
    for entry in summary.get("phases", []):
        if entry.get("name") in phases:
            phases[entry["name"]] += _optima(entry)
            entry["checks"] = phases[entry["name"]]
    summary["checks"] = {"warnings": warnings(phases, motion)}
    if stitched is not None:
        summary["checks"]["motion"] = motion
    return summary["checks"]
