"""Checks of the per-body ground reactions a results table reports, shared by the solve tests.

At every output sample: each contact body's normal force is non-negative, its
friction ratio within mu, its centre of pressure inside its own support; the
bodies' wrenches add up to the total ground reaction; a body whose support is
well off the floor carries nothing.  And the joint torques equal MuJoCo's
inverse dynamics with those wrenches (and the box) applied: an independent
check that the joints carry the forces the table reports.
"""

from __future__ import annotations

import numpy as np

LOADED = 0.01  # of body weight: a body carries load (its centre of pressure is defined)
COP_TOLERANCE_M = 0.005
FRICTION_TOLERANCE = 0.01


def contact_bodies(table) -> list[str]:
    return sorted({name.split(".")[1] for name in table if name.startswith("cop.") and name.endswith(".x")})


def assert_contact_physics(table, skeleton, mu: float = 0.5, mask=None, cop_tolerance: float = COP_TOLERANCE_M) -> None:
    """The contact conditions at every sample (``mask`` selects samples, e.g. one phase of a stitched table)."""
    weight = skeleton.total_mass * skeleton.gravity
    n = len(table["time"])
    mask = np.ones(n, dtype=bool) if mask is None else mask
    bodies = contact_bodies(table)
    assert bodies, "no per-body ground reaction columns"
    for axis in "xyz":
        total = sum(table[f"grf.{b}.{axis}"] for b in bodies)
        np.testing.assert_allclose(total[mask], table[f"grf.{axis}"][mask], atol=1e-6 * weight)
    for body in bodies:
        fx, fz = table[f"grf.{body}.x"][mask], table[f"grf.{body}.z"][mask]
        assert fz.min() > -1e-4 * weight, (body, fz.min())  # the per-sample QP solves to ~1e-5
        loaded = fz > LOADED * weight
        ratio = np.abs(fx[loaded]) / fz[loaded]
        assert not loaded.any() or ratio.max() <= mu + FRICTION_TOLERANCE, (body, ratio.max())
        support = skeleton.roles.support_of(body)
        xs = np.array([table[f"{p}.x"][mask] for p in support])
        cop = table[f"cop.{body}.x"][mask]
        outside = np.maximum(xs.min(axis=0) - cop, cop - xs.max(axis=0))[loaded]
        assert not loaded.any() or outside.max() < cop_tolerance, (body, outside.max())
        zs = np.array([table[f"{p}.z"][mask] for p in support])
        airborne = zs.min(axis=0) > 0.01  # the whole support 1 cm above the floor
        assert np.abs(fz[airborne]).max(initial=0.0) < 1e-6 * weight, body


def mujoco_torques(model, data, table, i: int, dofs, box=None, gravity: float = 9.81) -> np.ndarray:
    """MuJoCo's generalized forces for sample i minus J^T of the box's and every contact body's wrench."""
    import mujoco

    for j, d in enumerate(dofs):
        data.qpos[j], data.qvel[j], data.qacc[j] = table[f"q.{d}"][i], table[f"qd.{d}"][i], table[f"qdd.{d}"][i]
    mujoco.mj_inverse(model, data)
    expected = data.qfrc_inverse.copy()
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    if box is not None:  # the box is held level: its weight and inertial force act at its centre
        accel = np.array([table[f"box.a{a}"][i] for a in "xyz"])
        force = -box.mass * (accel - np.array([0.0, 0.0, -gravity]))
        mujoco.mj_jac(model, data, jacp, jacr, np.array([table[f"box.{a}"][i] for a in "xyz"]),
                      model.body(box.body).id)
        expected -= jacp.T @ force
    for body in contact_bodies(table):
        force = np.array([table[f"grf.{body}.{a}"][i] for a in "xyz"])
        moment = np.array([table[f"grm.{body}.{a}"][i] for a in "xyz"])  # about the world origin
        origin = data.xpos[model.body(body).id].copy()
        mujoco.mj_jac(model, data, jacp, jacr, origin, model.body(body).id)
        expected -= jacp.T @ force + jacr.T @ (moment - np.cross(origin, force))
    return expected
