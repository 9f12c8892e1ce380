"""Preset ``sagittal-5link``: the five-segment lifting model of paper 002 (Section 3.1, Fig. 3).

Feet fixed on the floor (no floating base); revolute ankle, knee, hip, shoulder
and elbow; segments shank, thigh, trunk with head and neck, upper arm,
forearm with hand.  Both legs and both arms are lumped (symmetric lifting).
"""

from __future__ import annotations

import math
from dataclasses import replace

from motionspec.dynamics.spatial import Placement
from motionspec.registry.plugin import SkeletonPreset
from motionspec.skeleton.anthropometry import SegmentLengths, de_leva_table, peak_isometric_torque
from motionspec.skeleton.model import WORLD, DerivedAngle, Hand, Joint, JointKind, Point, Skeleton, SkeletonRoles
from motionspec.skeleton.presets.sagittal14 import CIRCLE_RADIUS, HAND_POINTS, HEAD, hand_set
from motionspec.skeleton.segments import Part, as_body, compose
from motionspec.skeleton.subject import Subject

CCW = (0.0, -1.0, 0.0)  # positive = counterclockwise seen from the subject's right (x forward, z up)
DEG = math.pi / 180.0

# Ranges of the joint coordinates (deg) equivalent to paper 002's Table 2 included-angle limits.
RANGE_DEG = {"ankle": (-35.0, 38.0), "knee": (0.0, 113.0), "hip": (-113.0, 0.0), "shoulder": (-61.0, 188.0),
             "elbow": (0.0, 142.0)}


class Sagittal5Link(SkeletonPreset):
    """Planar five-link lifting model (paper 002): shank, thigh, trunk+head, upper arm, forearm+hand.

    Feet fixed; inertia from de Leva (1996) Table 4 (legs and arms doubled,
    head and neck in the trunk), lengths from stature (Winter 2009, Fig. 4.1).
    Coordinates are relative joint angles, positive counterclockwise seen from
    the right with the subject facing +x: ankle (shank forward tilt negative),
    knee (flexion positive), hip (trunk forward lean negative), shoulder
    (flexion positive), elbow (flexion positive); q = 0 is upright with arms
    hanging.  Derived angles: the paper's segment angles against the
    horizontal theta1..theta5 (forearm, upper arm, trunk, thigh, shank) and
    the included angles alpha_elbow .. alpha_ankle of its Table 2.  Dynamic
    strength (``Joint.strength``): the surfaces of sagittal-14dof (both sides
    lumped), with the ankle's and the hip's sign turned (``FLEXION_SIGN``).
    """

    Params = Subject

    def build(self) -> Skeleton:
        p: Subject = self.params  # type: ignore[assignment]
        return _build(p.stature, p.mass, p.sex, p.strength_z)


def _build(H: float, mass: float, sex: str, strength_z: float = 0.0) -> Skeleton:
    t = de_leva_table(sex)
    L = SegmentLengths(H, sex)
    # de Leva rows whose first endpoint is distal along our chain measure the COM from the other end
    shank = Part.from_de_leva(t["shank"], mass, L.shank, (0, 0, (1 - t["shank"].com) * L.shank), count=2)
    thigh = Part.from_de_leva(t["thigh"], mass, L.thigh, (0, 0, (1 - t["thigh"].com) * L.thigh), count=2)
    trunk = compose([
        Part.from_de_leva(t["trunk"], mass, L.trunk, (0, 0, (1 - t["trunk"].com) * L.trunk)),
        Part.from_de_leva(t["head"], mass, L.head, (0, 0, L.trunk + L.above_shoulder - t["head"].com * L.head)),
    ])
    upper = Part.from_de_leva(t["upper_arm"], mass, L.upper_arm, (0, 0, -t["upper_arm"].com * L.upper_arm),
                              count=2)
    forearm = compose([
        Part.from_de_leva(t["forearm"], mass, L.forearm, (0, 0, -t["forearm"].com * L.forearm), count=2),
        Part.from_de_leva(t["hand"], mass, L.hand, (0, 0, -(L.forearm + t["hand"].com * L.hand)), count=2),
    ])
    bodies = [as_body("shank", shank), as_body("thigh", thigh), as_body("trunk", trunk),
              as_body("upper_arm", upper), as_body("forearm_hand", forearm)]
    chain = [("ankle", WORLD, "shank", (0, 0, L.ankle_height)), ("knee", "shank", "thigh", (0, 0, L.shank)),
             ("hip", "thigh", "trunk", (0, 0, L.thigh)), ("shoulder", "trunk", "upper_arm", (0, 0, L.trunk)),
             ("elbow", "upper_arm", "forearm_hand", (0, 0, -L.upper_arm))]
    joints = []
    for name, parent, child, at in chain:  # both sides lumped: twice one side's strength
        cap = peak_isometric_torque(name, mass, H)
        limits = tuple(v * DEG for v in RANGE_DEG[name])
        joints.append(Joint(name, JointKind.REVOLUTE, parent, child, Placement(translation=tuple(float(x) for x in at)),
                            axis=CCW, limits=limits, effort_limits=_effort(name, cap, 2),
                            strength=_strength(name, mass, H, sex, strength_z)))
    points = [
        Point("grip", "forearm_hand", (0.0, 0.0, -(L.forearm + t["hand"].com * L.hand)), "grip"),
        *hand_set("forearm_hand", -(L.forearm + t["hand"].com * L.hand), L.hand),
        Point("wrist", "forearm_hand", (0.0, 0.0, -L.forearm), "marker"),
        Point("hip_centre", "trunk", (0.0, 0.0, 0.0), "marker"),
        Point("shoulder_centre", "trunk", (0.0, 0.0, L.trunk), "marker"),
        Point("knee_centre", "thigh", (0.0, 0.0, 0.0), "marker"),
        Point("ankle_centre", "shank", (0.0, 0.0, 0.0), "marker"),
        Point("vertex", "trunk", (0.0, 0.0, L.trunk + L.above_shoulder), "marker"),
        Point("c_hip", "trunk", (0.0, 0.0, 0.0), "collision", CIRCLE_RADIUS["hip"] * H),
    ]
    return Skeleton("sagittal-5link", bodies, joints, points, description=f"sagittal-5link scaled to {H:.4g} m, "
                    f"{mass:.4g} kg, {sex} (feet, {2 * t['foot'].mass * mass:.3g} kg, fixed and not modelled)",
                    sources=("de Leva P (1996) J Biomech 29:1223-1230, Table 4",
                             "Winter DA (2009) Biomechanics and Motor Control of Human Movement, Fig. 4.1",
                             "Millard M et al., RBDL GymnastWholeBody torque set"),
                    derived_angles=_paper_angles(), roles=ROLES)


# Fixed base (no floating DOFs, nothing walks), feet not modelled; the stick figure from the ankle up.
ROLES = SkeletonRoles(
    segments=(("shank", "thigh"), ("thigh", "trunk"), ("trunk", "upper_arm"), ("upper_arm", "forearm_hand"),
              ("forearm_hand", "wrist")),
    hands=(Hand("hands", "forearm_hand", HAND_POINTS, wrist="wrist"),),
    head=HEAD,
    # counterclockwise seen from the right (CCW): the distal segment turns back at the ankle and the hip
    signs={"ankle": "plantarflexion", "knee": "flexion", "hip": "extension", "shoulder": "flexion",
           "elbow": "flexion"},
    plot_angles=("ankle", "knee", "hip", "shoulder", "elbow"),
    plot_torques=("ankle", "knee", "hip", "shoulder", "elbow"),
)


def _effort(name: str, cap, count: int) -> tuple[float, float]:
    """(lower, upper) in this model's counterclockwise convention."""
    if name in ("knee", "shoulder", "elbow"):  # counterclockwise = flexion
        return (-count * cap.extension, count * cap.flexion)
    # ankle, hip: counterclockwise = plantarflexion (shank back) / hip extension (trunk back)
    return (-count * cap.flexion, count * cap.extension)


# The anatomical flexion (dorsiflexion) angle is FLEXION_SIGN * q, 0 upright with the feet flat: the shank
# tilting forward over the fixed foot (ankle q < 0) is dorsiflexion, the trunk leaning forward over the
# thigh (hip q < 0) is hip flexion (the included angles of ``_paper_angles``).
FLEXION_SIGN = {"ankle": -1.0, "knee": 1.0, "hip": -1.0, "shoulder": 1.0, "elbow": 1.0}


def _strength(name: str, mass: float, stature: float, sex: str, z: float):
    """Dynamic strength (``skeleton.strength``) of both sides lumped, mapped onto the counterclockwise
    coordinates by ``FLEXION_SIGN``: Anderson et al. 2007 for ankle, knee, hip; Millard for shoulder, elbow."""
    from motionspec.skeleton.strength import dof_strength

    return dof_strength(name, mass=mass, stature=stature, sex=sex, z=z, count=2, sign=FLEXION_SIGN[name])


def _paper_angles() -> dict[str, DerivedAngle]:
    """Segment angles against the horizontal (theta5 shank .. theta1 forearm) and Table 2's included angles."""
    chain = ["ankle", "knee", "hip", "shoulder", "elbow"]

    def theta(upto: int, offset_deg: float) -> DerivedAngle:
        return DerivedAngle(offset_deg * DEG, {d: 1.0 for d in chain[:upto]})

    angles = {
        "theta5": replace(theta(1, 90.0), description="shank, ankle to knee, against the horizontal"),
        "theta4": replace(theta(2, 90.0), description="thigh, knee to hip"),
        "theta3": replace(theta(3, 90.0), description="trunk, hip to shoulder"),
        "theta2": replace(theta(4, -90.0), description="upper arm, shoulder to elbow"),
        "theta1": replace(theta(5, -90.0), description="forearm, elbow to wrist"),
    }
    # Table 2: elbow 180 - th1 + th2, shoulder 180 - th3 + th2, hip 180 - th4 + th3, knee 180 - th4 + th5, ankle th5
    angles["alpha_elbow"] = DerivedAngle(math.pi, {"elbow": -1.0}, "included elbow angle (180 deg straight)")
    angles["alpha_shoulder"] = DerivedAngle(0.0, {"shoulder": 1.0}, "included shoulder angle (0 = arm hanging)")
    angles["alpha_hip"] = DerivedAngle(math.pi, {"hip": 1.0}, "included hip angle (180 deg upright)")
    angles["alpha_knee"] = DerivedAngle(math.pi, {"knee": -1.0}, "included knee angle (180 deg straight)")
    angles["alpha_ankle"] = DerivedAngle(math.pi / 2, {"ankle": 1.0}, "included ankle angle = theta5")
    return angles
