"""The kinematic tree and the sagittal-14dof preset: structure, scaling, limits, validation."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from motionspec import Skeleton
from motionspec.errors import SkeletonError
from motionspec.skeleton.model import WORLD, Body, Joint, JointKind

PAPER_ORDER = ["pelvis_tx", "pelvis_tz", "pelvis_tilt", "lumbar", "shoulder", "elbow",  # paper 000: "spine"
               "hip_r", "knee_r", "ankle_r", "mtp_r", "hip_l", "knee_l", "ankle_l", "mtp_l"]


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize("stature, mass", [(1.55, 48.0), (1.7546, 71.77), (1.98, 110.0)])
def test_total_mass_equals_subject_mass(sex, stature, mass):
    sk = Skeleton.from_preset("sagittal-14dof", stature=stature, mass=mass, sex=sex)
    assert sk.total_mass == pytest.approx(mass, rel=1e-12)


def test_dofs_follow_the_paper(lift_skeleton):
    assert lift_skeleton.dof_names == PAPER_ORDER
    assert lift_skeleton.floating_dofs == PAPER_ORDER[:3]
    assert len(lift_skeleton.actuated_dofs) == 11
    for j in lift_skeleton.joints:  # planar: every axis normal to the sagittal plane or in it for slides
        assert abs(j.axis[1]) in (0.0, 1.0)


@pytest.mark.parametrize("sex, stature", [("male", 1.7546), ("female", 1.62)])
def test_standing_posture_has_the_subjects_stature(sex, stature):
    sk = Skeleton.from_preset("sagittal-14dof", stature=stature, mass=60.0, sex=sex)
    q = np.zeros(sk.n_dof)
    q[1] = 0.530 * stature  # hip-centre height (Winter 2009, Fig. 4.1)
    assert sk.point_position("vertex", q)[2] == pytest.approx(stature, rel=1e-12)
    for side in "rl":
        for name in (f"heel_{side}", f"ball_{side}", f"toe_{side}"):
            assert sk.point_position(name, q)[2] == pytest.approx(0.0, abs=1e-12)


def test_flexion_is_positive(lift_skeleton):
    """Positive hip flexion moves the knee forward; positive knee flexion moves the ankle back."""
    sk = lift_skeleton
    q = np.zeros(sk.n_dof)
    knee0 = sk.point_position("c_knee_r", q)[0]
    q[sk.dof_index["hip_r"]] = math.radians(30)
    assert sk.point_position("c_knee_r", q)[0] > knee0 + 0.1
    q = np.zeros(sk.n_dof)
    q[sk.dof_index["knee_r"]] = math.radians(30)
    assert sk.point_position("c_ankle_r", q)[0] < -0.1
    q = np.zeros(sk.n_dof)
    q[sk.dof_index["lumbar"]] = math.radians(30)
    assert sk.point_position("c_high_spine", q)[0] > 0.1


@pytest.mark.parametrize("sex", ["male", "female"])
def test_lumbar_joint_tops_de_levas_lower_trunk(sex):
    """The lumbar joint sits at OMPH, one lower-trunk length above the hip centre; the pelvis is that segment."""
    from motionspec.skeleton.anthropometry import SegmentLengths, de_leva_table

    H, m = 1.7546, 71.77
    sk = Skeleton.from_preset("sagittal-14dof", stature=H, mass=m, sex=sex)
    g, row = SegmentLengths(H, sex), de_leva_table(sex)["lower_trunk"]
    lumbar = sk.joint("lumbar")
    assert (lumbar.parent, lumbar.child) == ("pelvis", "trunk")
    assert lumbar.placement.translation == pytest.approx((0.0, 0.0, g.lower_trunk), abs=1e-15)
    assert 0.07 * H < g.lower_trunk < 0.11 * H  # a segment, not a point: 12-19 cm for this subject
    pelvis = sk.bodies["pelvis"]
    assert pelvis.mass == pytest.approx(row.mass * m, rel=1e-3)  # renormalized table: within 1e-4 of de Leva
    assert pelvis.com[2] == pytest.approx((1.0 - row.com) * g.lower_trunk, rel=1e-12)  # COM from OMPH
    assert pelvis.inertia[1][1] == pytest.approx(pelvis.mass * (row.r_transverse * g.lower_trunk) ** 2, rel=1e-12)
    # standing, the trunk landmarks are where they were: the trunk frame moved to the joint, the points with it
    q = np.zeros(sk.n_dof)
    assert sk.point_position("c_low_spine", q)[2] == pytest.approx(g.lower_trunk + 0.5 * g.middle_trunk, rel=1e-12)
    assert sk.point_position("vertex", q)[2] == pytest.approx(g.trunk + g.above_shoulder, rel=1e-12)
    assert sk.kinematics(q).bodies["upper_arm"].p[2] == pytest.approx(g.trunk, rel=1e-12)


def test_pelvis_tilt_carries_the_trunk(lift_skeleton):
    """Tilting the pelvis forward with the trunk kept upright (lumbar = -tilt) moves the shoulder forward."""
    sk = lift_skeleton
    q = np.zeros(sk.n_dof)
    q[sk.dof_index["pelvis_tilt"]], q[sk.dof_index["lumbar"]] = math.radians(20), math.radians(-20)
    shoulder = sk.kinematics(q).bodies["upper_arm"].p
    lever = sk.joint("lumbar").placement.translation[2]
    assert float(shoulder[0]) == pytest.approx(lever * math.sin(math.radians(20)), rel=1e-12)


def test_torque_limits_bracket_zero_and_arms_are_doubled(lift_skeleton):
    from motionspec.skeleton.anthropometry import peak_isometric_torque

    for name in lift_skeleton.actuated_dofs:
        lo, hi = lift_skeleton.joint(name).effort_limits
        assert lo < 0 < hi
    cap = peak_isometric_torque("elbow", 71.77, 1.7546)
    assert lift_skeleton.joint("elbow").effort_limits == pytest.approx((-2 * cap.extension, 2 * cap.flexion))


@pytest.mark.parametrize("preset, toe, ankle", [("sagittal-14dof", "mtp_r", "ankle_r"),
                                                ("spatial-40dof", "mtp_extension_r", "ankle_dorsiflexion_r")])
def test_toe_capacity_scales_with_mass_times_stature_as_the_other_joints(preset, toe, ankle):
    """The toe joint's assumed 50 N m is paper 000's mean subject's; another subject's scales by m h as Millard's
    peak torques do (a fixed 50 N m bound a 190 cm subject's toes in the delivery; docs/subjects.md)."""
    paper = Skeleton.from_preset(preset, stature=1.7546, mass=71.77)
    tall = Skeleton.from_preset(preset, stature=1.90, mass=84.2, sex="female")
    assert paper.joint(toe).effort_limits == pytest.approx((-50.0, 50.0), rel=1e-12)
    ratio = (84.2 * 1.90) / (71.77 * 1.7546)
    for lo_hi in zip(tall.joint(toe).effort_limits, paper.joint(toe).effort_limits):
        assert lo_hi[0] == pytest.approx(ratio * lo_hi[1], rel=1e-12)
    assert tall.joint(ankle).effort_limits[0] / paper.joint(ankle).effort_limits[0] == pytest.approx(ratio, rel=1e-12)


def test_mirror_swaps_legs_only(lift_skeleton):
    perm = lift_skeleton.mirror_permutation()
    names = lift_skeleton.dof_names
    assert [names[i] for i in perm][:6] == names[:6]
    assert names[perm[names.index("knee_r")]] == "knee_l"


def test_de_leva_tables_sum_to_one():
    from motionspec.skeleton.anthropometry import de_leva_table

    for sex in ("male", "female"):
        t = de_leva_table(sex)
        total = sum(t[k].mass for k in ("head", "lower_trunk", "middle_trunk", "upper_trunk")) + 2 * sum(
            t[k].mass for k in ("upper_arm", "forearm", "hand", "thigh", "shank", "foot"))
        assert total == pytest.approx(1.0, abs=2e-4)


def _body(name, mass=1.0):
    return Body(name, mass, (0, 0, 0), ((0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)))


def test_invalid_trees_are_rejected():
    a, b = _body("a"), _body("b")
    with pytest.raises(SkeletonError, match="two parent joints"):
        Skeleton("t", [a, b], [Joint("j1", JointKind.REVOLUTE, WORLD, "a"), Joint("j2", JointKind.REVOLUTE, WORLD, "a"),
                               Joint("j3", JointKind.REVOLUTE, "a", "b")])
    with pytest.raises(SkeletonError, match="not connected"):
        Skeleton("t", [a, b], [Joint("j1", JointKind.REVOLUTE, "b", "a"), Joint("j2", JointKind.REVOLUTE, "a", "b")])
    with pytest.raises(SkeletonError, match="unknown body"):
        Skeleton("t", [a], [Joint("j1", JointKind.REVOLUTE, WORLD, "zz")])
    with pytest.raises(SkeletonError, match="unit vector"):
        Skeleton("t", [a], [Joint("j1", JointKind.REVOLUTE, WORLD, "a", axis=(1.0, 1.0, 0.0))])
    with pytest.raises(SkeletonError, match="lower limit above upper"):
        Skeleton("t", [a], [Joint("j1", JointKind.REVOLUTE, WORLD, "a", limits=(1.0, -1.0))])
    with pytest.raises(SkeletonError, match="negative mass"):
        Skeleton("t", [_body("a", -1.0)], [Joint("j1", JointKind.REVOLUTE, WORLD, "a")])


def test_declared_order_is_kept_when_topological():
    a, b, c = _body("a"), _body("b"), _body("c")
    joints = [Joint("ja", JointKind.REVOLUTE, WORLD, "a"), Joint("jc", JointKind.REVOLUTE, "a", "c"),
              Joint("jb", JointKind.PRISMATIC, "a", "b")]
    assert Skeleton("t", [a, b, c], joints).dof_names == ["ja", "jc", "jb"]
    reordered = [joints[1], joints[0], joints[2]]
    assert Skeleton("t", [a, b, c], reordered).dof_names == ["ja", "jc", "jb"]


def test_mjcf_writes_full_precision(lift_skeleton):
    root = ET.fromstring(lift_skeleton.to_mjcf())
    thigh = root.find(".//body[@name='thigh_r']/inertial")
    assert float(thigh.get("mass")) == lift_skeleton.bodies["thigh_r"].mass
    assert root.find(".//body[@name='pelvis']").findall("joint")[0].get("name") == "pelvis_tx"


def test_modified_dh_matches_explicit_transform():
    from motionspec.skeleton.spatial import Placement

    a, alpha, d, theta = 0.3, 0.7, -0.2, 1.1
    p = Placement.from_modified_dh(a, alpha, d, theta).matrix()
    rx = np.array([[1, 0, 0, 0], [0, math.cos(alpha), -math.sin(alpha), 0], [0, math.sin(alpha), math.cos(alpha), 0],
                   [0, 0, 0, 1]])
    tx = np.eye(4)
    tx[0, 3] = a
    rz = np.array([[math.cos(theta), -math.sin(theta), 0, 0], [math.sin(theta), math.cos(theta), 0, 0], [0, 0, 1, 0],
                   [0, 0, 0, 1]])
    tz = np.eye(4)
    tz[2, 3] = d
    np.testing.assert_allclose(p, rx @ tx @ rz @ tz, atol=1e-15)
