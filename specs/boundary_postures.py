"""Boundary postures of the bundled sagittal-14dof specs, by inverse kinematics of the task geometry.

Each posture is the one nearest (least squares in the joint angles, rad) to a
prior posture, subject to

* both feet flat on the floor (heel, ball and toe at z = 0) with the heel at
  its target x (ankles at x = 0),
* the grip (both hands, lumped) at the box centre,
* the box circle (radius = half the box depth) clear of every collision circle
  of the body (eq. 15),
* the static centre of mass of body + box at least 2 cm inside heel..toe (the
  posture can be held still),
* the joint ranges of the skeleton.

The priors are the postures the specs used with the earlier skeleton, whose
spine joint sat at the hip centre (pelvis_tilt + spine there = the trunk's
world pitch); with the lumbar joint at the top of de Leva's lower trunk the
same angles put the hands 3-8 cm away from the box (8 cm on the floor), so
the postures were re-derived.  Run ``python specs/boundary_postures.py`` to print
the values written in ``lift_2d.yaml`` and ``box_delivery_2d.yaml`` (rounded
to whole degrees there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from motionspec import Skeleton

SUBJECT = {"stature": 1.7546, "mass": 71.77, "sex": "male"}  # paper 000, Section 3.1
BOX = {"mass": 10.16, "depth": 0.24}  # kg, m (the specs' load)
HEEL_X = -0.0613  # m, heel target with the ankles at x = 0 (the specs' foot_contact targets)
COM_MARGIN = 0.02  # m inside heel..toe
LEG = ("hip", "knee", "ankle", "mtp")


@dataclass(frozen=True)
class Task:
    """One boundary posture: the box centre (m) and the prior posture (deg, right leg; the left mirrors it)."""

    label: str
    box_x: float
    box_z: float
    prior_deg: dict[str, float]


TASKS = (
    Task("lift start (box on the floor)", 0.40, 0.13,
         {"pelvis_tilt": 43, "lumbar": 35, "shoulder": 78, "elbow": 12, "hip": 100, "knee": 86, "ankle": 26,
          "mtp": 0}),
    Task("lift end = unload start = carrying upper body (box at waist height)", 0.35, 0.95,
         {"pelvis_tilt": 0, "lumbar": 8, "shoulder": 4, "elbow": 67, "hip": 2, "knee": 4, "ankle": 3, "mtp": 0}),
    Task("unload end (box on the table)", 0.50, 0.63,
         {"pelvis_tilt": 27, "lumbar": 21, "shoulder": 43, "elbow": 42, "hip": 50, "knee": 39, "ankle": 15,
          "mtp": 0}),
)


def _prior(sk: Skeleton, task: Task) -> np.ndarray:
    q = np.zeros(sk.n_dof)
    for name, deg in task.prior_deg.items():
        for dof in ((f"{name}_r", f"{name}_l") if name in LEG else (name,)):
            q[sk.dof_index[dof]] = math.radians(deg)
    heel = sk.point_position("heel_r", q)  # translate the prior onto the heel target
    q[sk.dof_index["pelvis_tx"]] += HEEL_X - heel[0]
    q[sk.dof_index["pelvis_tz"]] -= heel[2]
    return q


def _com_x(sk: Skeleton, q: np.ndarray, box_x: float) -> float:
    """x of the static centre of mass of body + box (m)."""
    kin = sk.kinematics(q)
    moment = sum(b.mass * (np.asarray(kin.bodies[b.name].p, dtype=float)[0]
                           + (np.asarray(kin.bodies[b.name].R, dtype=float) @ np.asarray(b.com))[0])
                 for b in sk.bodies.values() if b.mass > 0.0)
    return float((moment + BOX["mass"] * box_x) / (sk.total_mass + BOX["mass"]))


def _equalities(sk: Skeleton, task: Task):
    pairs = [(sk.dof_index[f"{d}_l"], sk.dof_index[f"{d}_r"]) for d in LEG]

    def residual(q):
        p = {name: sk.point_position(name, q) for name in ("heel_r", "ball_r", "toe_r", "grip")}
        res = [p["heel_r"][0] - HEEL_X, p["heel_r"][2], p["ball_r"][2], p["toe_r"][2],
               p["grip"][0] - task.box_x, p["grip"][2] - task.box_z]
        return np.array(res + [q[left] - q[right] for left, right in pairs])
    return residual


def _inequalities(sk: Skeleton, task: Task):
    circles = [(p.name, p.radius) for p in sk.points_of_kind("collision")]
    r_box = 0.5 * BOX["depth"]

    def margin(q):
        out = []
        for name, radius in circles:
            c = sk.point_position(name, q)
            out.append((task.box_x - c[0]) ** 2 + (task.box_z - c[2]) ** 2 - (r_box + radius) ** 2)
        com = _com_x(sk, q, task.box_x)
        out += [com - (HEEL_X + COM_MARGIN), sk.point_position("toe_r", q)[0] - COM_MARGIN - com]
        return np.array(out)
    return margin


def solve(sk: Skeleton, task: Task) -> np.ndarray:
    """The posture q (SI) of ``task``; raises RuntimeError if no start point reaches a feasible one."""
    prior = _prior(sk, task)
    angles = [i for i, j in enumerate(sk.joints) if j.kind.name == "REVOLUTE"]
    eq, ineq = _equalities(sk, task), _inequalities(sk, task)
    bounds = [j.limits if j.limits else (None, None) for j in sk.joints]
    best = None
    for seed in range(6):  # the prior, then jittered starts
        jitter = 0.0 if seed == 0 else np.random.default_rng(seed).normal(scale=0.1, size=sk.n_dof)
        r = minimize(lambda q: float(np.sum((q[angles] - prior[angles]) ** 2)), prior + jitter, method="SLSQP",
                     bounds=bounds, constraints=[{"type": "eq", "fun": eq}, {"type": "ineq", "fun": ineq}],
                     options={"maxiter": 500, "ftol": 1e-10})
        feasible = np.abs(eq(r.x)).max() < 1e-7 and ineq(r.x).min() > -1e-7
        if feasible and (best is None or r.fun < best.fun):
            best = r
    if best is None:
        raise RuntimeError(f"{task.label}: no feasible posture found")
    return best.x


def main() -> None:
    sk = Skeleton.from_preset("sagittal-14dof", **SUBJECT)
    for task in TASKS:
        q = solve(sk, task)
        deg = {n: math.degrees(v) for n, v in zip(sk.dof_names, q) if n not in ("pelvis_tx", "pelvis_tz")}
        print(f"# {task.label}: box at x = {task.box_x} m, z = {task.box_z} m; "
              f"trunk pitch in the world {deg['pelvis_tilt'] + deg['lumbar']:.1f} deg, "
              f"static COM x {_com_x(sk, q, task.box_x):.3f} m")
        print("values: {" + ", ".join(f"{n}: {round(v)} deg" for n, v in deg.items()) + "}")


if __name__ == "__main__":
    main()
