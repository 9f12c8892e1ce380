"""Dynamic joint strength (``skeleton.strength``): the surfaces against the published coefficients, their
smoothness (exact second derivatives everywhere), the presets' sign mapping, and the constraint on a solve."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from motionspec.dynamics.algebra import Ops, numpy_ops
from motionspec.skeleton.strength import (
    EPS_OMEGA,
    anderson_coefficients,
    dof_strength,
    joint_surface,
)

SUBJECT = dict(mass=71.77, stature=1.7546, sex="male")
CASADI = Ops(ca.sin, ca.cos, ca.sqrt, name="casadi", exp=ca.exp, log=ca.log)


@pytest.mark.parametrize("joint", ["hip", "knee", "ankle"])
@pytest.mark.parametrize("direction", ["flexion", "extension"])
@pytest.mark.parametrize("sex", ["male", "female"])
def test_anderson_peak_and_angle_of_the_peak(joint, direction, sex):
    """P(z) = (C1 + z SD(C1)) m g h, and the torque-angle factor peaks at C3 with the value 1."""
    mean, sd = anderson_coefficients(joint, direction, sex)
    for z in (-1.0, 0.0, 1.05):
        surface = joint_surface(joint, direction, mass=70.0, stature=1.70, sex=sex, z=z)
        assert surface.strongest == pytest.approx((mean["C1"] + z * sd["C1"]) * 70.0 * 9.81 * 1.70, rel=1e-12)
    ops = numpy_ops()
    assert surface.angle_factor(mean["C3"], ops) == pytest.approx(1.0, abs=2e-4)
    for delta in (0.2, -0.3):  # Anderson's cosine away from the peak (above the floor)
        expected = math.cos(mean["C2"] * delta)
        assert surface.angle_factor(mean["C3"] + delta, ops) == pytest.approx(expected, abs=2e-4)


@pytest.mark.parametrize("joint", ["hip", "knee", "ankle", "lumbar", "shoulder", "elbow"])
def test_velocity_factor_through_the_published_points(joint):
    """V = 1 eccentric, the published V(omega_max / 2), and (near) zero at omega_max."""
    ops = numpy_ops()
    for direction in ("flexion", "extension"):
        s = joint_surface(joint, direction, **SUBJECT)
        assert s.velocity_factor(-2.0, ops) == pytest.approx(1.0, abs=1e-3)
        assert s.velocity_factor(0.5 * s.omega_max, ops) == pytest.approx(s.tv_half, abs=2e-3)
        assert s.velocity_factor(s.omega_max, ops) < s.floor + 0.02
        speeds = np.linspace(-3.0, 1.5 * s.omega_max, 400)
        values = np.array([s.velocity_factor(w, ops) for w in speeds])
        assert np.all(np.diff(values) <= 1e-12)  # never stronger when faster
        assert np.all(values > 0.0)


def _second_derivatives(surface):
    theta, omega = ca.SX.sym("theta"), ca.SX.sym("omega")
    value = surface.value(theta, omega, CASADI)
    hessian, gradient = ca.hessian(value, ca.vertcat(theta, omega))
    return ca.Function("h", [theta, omega], [value, gradient, hessian])


@pytest.mark.parametrize("joint,direction", [("hip", "extension"), ("knee", "extension"), ("ankle", "extension"),
                                             ("elbow", "flexion")])
def test_surface_is_twice_differentiable_everywhere(joint, direction):
    """C2 (in fact C-infinity): the exact Hessian is finite and continuous across the places where a
    max() would have a kink (omega = 0, the floor of the angle curve, omega_max), and agrees with
    central differences of the exact gradient."""
    surface = joint_surface(joint, direction, **SUBJECT)
    f = _second_derivatives(surface)
    kinks_theta = [surface.peak_angle + math.pi / (2 * surface.shape)] if surface.shape else [0.3]
    for theta in [surface.peak_angle, *kinks_theta]:
        for omega in (0.0, surface.omega_max, 0.5 * surface.omega_max):
            h_left = np.array(f(theta - 1e-7, omega - 1e-7)[2])
            h_right = np.array(f(theta + 1e-7, omega + 1e-7)[2])
            assert np.all(np.isfinite(h_left)) and np.allclose(h_left, h_right, rtol=1e-4, atol=1e-6 * surface.peak)
            step = 1e-5
            for i, d in enumerate(np.eye(2)):
                g_plus = np.array(f(theta + step * d[0], omega + step * d[1])[1]).ravel()
                g_minus = np.array(f(theta - step * d[0], omega - step * d[1])[1]).ravel()
                np.testing.assert_allclose((g_plus - g_minus) / (2 * step), np.array(f(theta, omega)[2])[:, i],
                                           rtol=1e-4, atol=1e-6 * surface.peak)


def test_smoothing_costs_little_strength_at_rest():
    """The smooth join of the eccentric and concentric sides lowers the isometric strength by about
    EPS_OMEGA / 2 of speed: under 2 % for every joint of the model."""
    ops = numpy_ops()
    for joint in ("hip", "knee", "ankle", "lumbar", "shoulder", "elbow"):
        for direction in ("flexion", "extension"):
            s = joint_surface(joint, direction, **SUBJECT)
            assert 0.98 < s.velocity_factor(0.0, ops) < 1.0, (joint, direction, EPS_OMEGA)


def test_preset_bounds_follow_the_model_signs():
    """sagittal-14dof: flexion-positive angles and torques; extension strength bounds tau from below, and
    the extensors are concentric (weaker) when the joint extends (q-dot < 0)."""
    from motionspec.skeleton.model import Skeleton

    sk = Skeleton.from_preset("sagittal-14dof", stature=SUBJECT["stature"], mass=SUBJECT["mass"], sex="male")
    hip = sk.joint("hip_r").strength
    ext = hip.extension
    ops = numpy_ops()
    lower, upper = hip.bounds(ext.peak_angle, 0.0, ops)
    assert lower == pytest.approx(-ext.peak * ext.velocity_factor(0.0, ops), rel=1e-3)
    assert upper > 0
    lower_extending, _ = hip.bounds(ext.peak_angle, -3.0, ops)
    lower_flexing, _ = hip.bounds(ext.peak_angle, 3.0, ops)
    assert -lower_extending < -lower < -lower_flexing + 1e-9  # weaker while shortening, isometric when lengthening
    assert sk.joint("mtp_r").strength is None
    assert dof_strength("elbow", **SUBJECT, count=2).flexion.peak == pytest.approx(
        2 * dof_strength("elbow", **SUBJECT).flexion.peak)


@pytest.mark.parametrize("preset", ["sagittal-14dof", "sagittal-5link", "spatial-40dof"])
def test_subject_strength_percentile_reaches_the_preset(preset):
    """skeleton.subject.strength_z scales every joint's surface: P(z) = P(0) (1 + z cv)."""
    from motionspec.skeleton.model import Skeleton

    weak, strong = (Skeleton.from_preset(preset, stature=1.7, mass=70.0, sex="female", strength_z=z)
                    for z in (0.0, 1.05))
    assert any(j.strength is not None for j in weak.joints)
    for a, b in zip(weak.joints, strong.joints):
        if a.strength is None:
            continue
        for direction in ("flexion", "extension"):
            s0, s1 = getattr(a.strength, direction), getattr(b.strength, direction)
            assert s1.strongest == pytest.approx(s0.strongest * (1 + 1.05 * s0.cv), rel=1e-12)


# ---------------------------------------------------------------------------------- the other presets
SPATIAL_STRENGTH = {  # 3D DOF stem -> (table joint, positive direction, negative direction)
    "lumbar_flexion": ("lumbar", "flexion", "extension"), "thoracic_flexion": ("lumbar", "flexion", "extension"),
    "shoulder_flexion": ("shoulder", "flexion", "extension"),
    "shoulder_rotation": ("shoulder", "internal_rotation", "external_rotation"),
    "elbow_flexion": ("elbow", "flexion", "extension"), "pronation": ("wrist", "pronation", "supination"),
    "wrist_flexion": ("wrist", "flexion", "extension"),
    "wrist_deviation": ("wrist", "radial_deviation", "ulnar_deviation"),
    "hip_flexion": ("hip", "flexion", "extension"), "knee_flexion": ("knee", "flexion", "extension"),
    "ankle_dorsiflexion": ("ankle", "flexion", "extension"),
}
SPINE_ONLY = ("lumbar_flexion", "thoracic_flexion")


def _presets(*names, **subject):
    from motionspec.skeleton.model import Skeleton

    subject = {"stature": SUBJECT["stature"], "mass": SUBJECT["mass"], "sex": "male", **subject}
    return [Skeleton.from_preset(name, **subject) for name in names]


def test_spatial40_declares_a_strength_for_every_dof_with_a_source():
    """Exactly the DOFs with a table row have a surface, with that row's peak (one limb each) and the
    subject's percentile; abduction, hip rotation, trunk bending and rotation, subtalar and toes have none."""
    (sk,) = _presets("spatial-40dof", strength_z=1.05)
    expected = {f"{stem}_{side}" if stem not in SPINE_ONLY else stem
                for stem in SPATIAL_STRENGTH for side in "rl"}
    assert {j.name for j in sk.joints if j.strength is not None} == expected
    for name in expected:
        stem = name if name in SPINE_ONLY else name[:-2]
        joint, positive, negative = SPATIAL_STRENGTH[stem]
        strength = sk.joint(name).strength
        assert (strength.sign, strength.offset) == (1.0, 0.0)
        for surface, direction in ((strength.flexion, positive), (strength.extension, negative)):
            reference = joint_surface(joint, direction, **SUBJECT, z=1.05)
            assert (surface.joint, surface.direction) == (joint, direction)
            assert surface.strongest == pytest.approx(reference.strongest, rel=1e-12)
    for j in sk.joints:
        if j.actuated and j.strength is None:
            assert j.effort_limits is not None, j.name  # left to torque_limits


@pytest.mark.parametrize("dof2, dof3", [("hip_r", "hip_flexion_r"), ("knee_l", "knee_flexion_l"),
                                        ("ankle_r", "ankle_dorsiflexion_r"), ("lumbar", "lumbar_flexion")])
def test_spatial40_surfaces_equal_the_sagittal_presets_at_the_same_angle_and_speed(dof2, dof3):
    """The 3D flexion DOFs turn about the same world axis at q = 0 as sagittal-14dof's (so a flexion is on
    the same side of both surfaces) and bound tau alike at every angle and speed."""
    flat, spatial = _presets("sagittal-14dof", "spatial-40dof")
    a, b = flat.joint(dof2).strength, spatial.joint(dof3).strength
    np.testing.assert_allclose(a.sign * flat.axis_in_world(dof2), b.sign * spatial.axis_in_world(dof3), atol=1e-12)
    ops = numpy_ops()
    for q in np.linspace(-0.5, 1.5, 9):
        for qd in (-4.0, -0.5, 0.0, 0.7, 5.0):
            assert b.bounds(q, qd, ops) == pytest.approx(a.bounds(q, qd, ops), rel=1e-12)


def test_sagittal5_surfaces_are_the_14dof_ones_with_its_signs():
    """sagittal-5link: the anatomical flexion angle of each joint (from the preset's own included angles)
    is sign * q, and its bounds are twice the 14-DOF preset's (both sides lumped) at that angle and speed,
    flexion and extension swapped where sign = -1; the dominant direction agrees with its static limits."""
    five, flat = _presets("sagittal-5link", "sagittal-14dof")
    ops = numpy_ops()
    included = {"hip": ("alpha_hip", math.pi, -1.0), "knee": ("alpha_knee", math.pi, -1.0),
                "ankle": ("alpha_ankle", math.pi / 2, -1.0)}  # flexion = offset - included angle
    for dof, (angle, offset, _) in included.items():
        strength = five.joint(dof).strength
        q = 0.3
        flexion = offset - five.derived_angles[angle].value(lambda d: q if d == dof else 0.0)
        assert flexion == pytest.approx(strength.sign * q)
    for dof, twin in (("ankle", "ankle_r"), ("knee", "knee_r"), ("hip", "hip_r"), ("shoulder", "shoulder"),
                      ("elbow", "elbow")):
        mine, theirs = five.joint(dof).strength, flat.joint(twin).strength
        count = 1 if dof in ("shoulder", "elbow") else 2  # the 14-DOF preset lumps its arms already
        for q in np.linspace(-0.8, 1.2, 6):
            for qd in (-3.0, 0.0, 2.0):
                lo, hi = theirs.bounds(mine.sign * q, mine.sign * qd, ops)
                expected = (count * lo, count * hi) if mine.sign > 0 else (-count * hi, -count * lo)
                assert mine.bounds(q, qd, ops) == pytest.approx(expected, rel=1e-12)
        strongest = max((mine.flexion, mine.extension), key=lambda s: s.strongest)
        lo, hi = five.joint(dof).effort_limits
        lower, upper = mine.bounds(mine.sign * (strongest.peak_angle if strongest.shape else 0.0), 0.0, ops)
        assert (abs(upper) > abs(lower)) == (hi > -lo), dof
