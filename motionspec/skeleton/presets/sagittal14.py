"""Preset ``sagittal-14dof``: the 2D box-delivery model of paper 000 (Section 2, Fig. 1).

Three global DOFs (two prismatic, one revolute) carry the pelvis; eleven joints
form three branches: trunk-arm (lumbar, shoulder, elbow; both arms combined into
one) and two legs (hip, knee, ankle, metatarsophalangeal: thigh, shank,
hind-foot, fore-foot).  The global rotation and both hips sit at the hip-joint
centre (mid-hip, MIDH); the lumbar joint sits above it, at the top of de Leva's
lower trunk (omphalion level, OMPH), so the pelvis is a segment of its own.
Paper 000 puts the spine joint at the hip centre too, which leaves the pelvis
rotation in the null space of every point of the body (deviation, see
docs/lift.md, "The trunk"); the DOF count and order are the paper's.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from motionspec.dynamics.spatial import Placement
from motionspec.registry.plugin import SkeletonPreset
from motionspec.skeleton.anthropometry import STATURE_FRACTIONS, SegmentLengths, de_leva_table, peak_isometric_torque
from motionspec.skeleton.model import (WORLD, DerivedAngle, Body, Foot, Hand, Head, Joint, JointKind, Point, Skeleton,
                                       SkeletonRoles)
from motionspec.skeleton.segments import Part, as_body, compose
from motionspec.skeleton.subject import Subject

FLEX_FORWARD = (0.0, -1.0, 0.0)  # positive = distal segment rotates anteriorly (hip/shoulder/elbow flexion, dorsiflexion)
FLEX_BACKWARD = (0.0, 1.0, 0.0)  # positive = distal segment rotates posteriorly (knee flexion) or trunk pitches forward

# Assumed geometry, as fractions of foot length (not in the cited tables).
HEEL_BEHIND_ANKLE = 0.23  # horizontal heel-to-ankle distance
MTP_FROM_HEEL = 0.73  # heel to the metatarsophalangeal joint

# Contact-point sets for forces estimated from a motion (paper 004: 14 points under each foot, 11 on each
# hand, in 3D).  In the sagittal plane a sole is a line: its 14 points are spread evenly from the heel to
# the toe, each on the body it lies under (the hind-foot up to the ball, the fore-foot beyond); the hands
# (both lumped) get points along the hand's axis, centred on the grip, as fractions of the hand length.
# With 0.4 body weight per point, 7 points per sole could not carry a single-support centre of pressure
# 3 cm in front of the heel (measured on a MuJoCo simulation, tests/test_grf_mujoco.py); 14 can.
SOLE_POINTS = 14
HAND_SET = (-0.5, -0.25, 0.0, 0.25, 0.5)  # along the hand, grip at 0

# The marker set (points of kind "marker"; motion.ik fits them to measured marker trajectories): the sagittal
# projection of a conventional full-body set (Plug-in-Gait-like names, lower case; leg markers per side),
# placed by segment lengths (_marker_set, _leg_markers) so it scales with the subject.  Markers off a
# segment's axis have skin offsets (forward, up) as fractions of stature: rough adult surface depths
# (assumed, not measured; a real marker sits within a few centimetres of them).  Every DOF is observable:
# two pelvis markers fix the floating base, and every other body carries a marker away from its joint
# (with "vertex", the top of the head, at stature standing).
MARKER_SKIN = {
    "asis": (0.030, 0.045),  # anterior superior iliac spine, from the hip centre
    "psis": (-0.075, 0.055),  # posterior superior iliac spine
    "c7": (-0.040, 0.0),  # 7th cervical vertebra, shoulder level
    "strn": (0.055, 0.0),  # sternum at the xiphoid (top of de Leva's middle trunk)
}

# Assumed ranges of motion (deg), rounded from AAOS (1965) average adult values, in this model's signs.
OMPHALION_LEVEL = ("omphalion (about L3/L4), the top of de Leva's lower trunk, not L5/S1: L5/S1 lies lower, "
                   "under more of the body, and typically carries a somewhat larger moment")

ROM_DEG = {
    "pelvis_tilt": (-90.0, 90.0),
    "lumbar": (-30.0, 90.0),  # AAOS thoraco-lumbar flexion/extension, as before: the joint carries all of it
    "shoulder": (-60.0, 180.0),
    "elbow": (0.0, 150.0),
    "hip": (-30.0, 125.0),
    "knee": (-10.0, 150.0),
    "ankle": (-50.0, 30.0),
    "mtp": (-40.0, 70.0),
}
MTP_TORQUE_NM = 50.0  # assumed +- capacity of paper 000's mean subject; no source table covers the toe joint
# kg, m: paper 000's mean subject, the bundled specs' subject the 50 N m was set for; 175.46 cm converted as a spec's
# '175.46 cm' is (1.7546000000000002 m), so that subject's toes keep exactly 50 N m and its results do not move
MTP_REFERENCE = (71.77, 175.46 * 0.01)


def mtp_torque(mass: float, stature: float) -> float:
    """The toe joint's assumed capacity (N m): ``MTP_TORQUE_NM`` scaled by mass x stature from paper 000's mean
    subject, as every other joint's peak torque is scaled (Millard's gymnast by m h, Anderson's C1 by m g h).

    The toe joint's moment is the forefoot's ground force times its lever in front of the joint, which grows as
    body weight x foot length (m h) too; a fixed 50 N m left a 190 cm, 84 kg subject 21 % less toe capacity per
    unit of that moment than the paper's subject and a 155 cm one 45 % more (docs/subjects.md)."""
    ref_mass, ref_stature = MTP_REFERENCE
    return MTP_TORQUE_NM * ((mass * stature) / (ref_mass * ref_stature))

# Collision circle radii as a fraction of stature: rough sagittal half-depths of the body (assumption).
CIRCLE_RADIUS = {
    "hip": 0.060,
    "thigh": 0.045,
    "knee": 0.030,
    "shank": 0.028,
    "ankle": 0.022,
    "low_spine": 0.062,
    "high_spine": 0.066,
}


class Sagittal14Dof(SkeletonPreset):
    """Planar 14-DOF human (paper 000): 3 global DOFs + trunk-arm branch + two 4-segment legs.

    Segment masses, centres of mass and radii of gyration: de Leva (1996) Table 4
    (male or female columns), mass fractions renormalized to sum to one so the
    model weighs exactly the subject's mass.  Segment lengths: Drillis & Contini's
    stature fractions (Winter 2009, Fig. 4.1).  Joint torque limits: Millard's
    whole-body peak isometric torques scaled by mass x stature (arms doubled
    because both arms are lumped); the toe joints' assumed capacity scaled the
    same way (``mtp_torque``).  Joint ranges: rounded AAOS (1965) averages.

    Trunk: the pelvis is de Leva's lower trunk (OMPH-MIDH: its own length, mass,
    COM and inertia); the lumbar joint sits at its top, ``lower_trunk`` above
    the hip centre along the pelvis axis; the trunk body above it is middle +
    upper trunk + head with its frame at the lumbar joint.  L5/S1 is not a
    landmark of de Leva's tables, so the joint is at the omphalion level (about
    L3/L4): its moment is the net moment between de Leva's lower and middle
    trunk, the conventional lumbar moment of a two-segment trunk.

    DOFs (dof_names order): pelvis_tx, pelvis_tz (hip-centre position, m),
    pelvis_tilt (forward pitch, rad), lumbar (trunk flexion relative to the
    pelvis; the trunk's world pitch is pelvis_tilt + lumbar), shoulder
    (flexion), elbow (flexion), hip_r, knee_r, ankle_r, mtp_r, hip_l, knee_l,
    ankle_l, mtp_l (hip flexion, knee flexion, ankle dorsiflexion, toe
    extension all positive).  q = 0 is upright standing with arms hanging, feet flat, hip
    centre at the origin; set pelvis_tz to the hip height to stand on z = 0.
    """

    Params = Subject

    def build(self) -> Skeleton:
        subject: Subject = self.params  # type: ignore[assignment]
        return _build(subject.stature, subject.mass, subject.sex, subject.strength_z)


def _build(stature: float, mass: float, sex: str, strength_z: float = 0.0) -> Skeleton:
    H = stature
    table = de_leva_table(sex)
    fraction_scale = 1.0 / sum(_segment_counts_mass(table))  # the table sums to 1 +- 1e-4
    g = SegmentLengths(H, sex)
    rows = {k: replace(v, mass=v.mass * fraction_scale) for k, v in table.items()}

    bodies, joints, points = [], [], []
    bodies += [Body("pelvis_x", 0.0), Body("pelvis_xz", 0.0)]
    joints += [
        Joint("pelvis_tx", JointKind.PRISMATIC, WORLD, "pelvis_x", axis=(1.0, 0.0, 0.0), actuated=False,
              limits=(-10.0, 10.0)),
        Joint("pelvis_tz", JointKind.PRISMATIC, "pelvis_x", "pelvis_xz", axis=(0.0, 0.0, 1.0), actuated=False,
              limits=(0.0, 2.0 * H)),
        Joint("pelvis_tilt", JointKind.REVOLUTE, "pelvis_xz", "pelvis", axis=FLEX_BACKWARD, actuated=False,
              limits=_deg(ROM_DEG["pelvis_tilt"])),
    ]
    z_lumbar = lumbar_height(g)
    bodies.append(as_body("pelvis", _pelvis(rows, mass, g)))
    bodies.append(as_body("trunk", _trunk(rows, mass, g)))
    joints.append(_joint("lumbar", "pelvis", "trunk", (0.0, 0.0, z_lumbar), FLEX_BACKWARD, "lumbar",
                         _torque("lumbar", mass, H), _strength("lumbar", mass, H, sex, strength_z)))
    bodies.append(as_body("upper_arm", Part.from_de_leva(rows["upper_arm"], mass, g.upper_arm,
                                                         (0.0, 0.0, -rows["upper_arm"].com * g.upper_arm), count=2)))
    joints.append(_joint("shoulder", "trunk", "upper_arm", (0.0, 0.0, g.trunk - z_lumbar), FLEX_FORWARD,
                         "shoulder", _torque("shoulder", mass, H, count=2), _strength("shoulder", mass, H, sex, strength_z, 2)))
    bodies.append(as_body("forearm_hand", _forearm_hand(rows, mass, g)))
    joints.append(_joint("elbow", "upper_arm", "forearm_hand", (0.0, 0.0, -g.upper_arm), FLEX_FORWARD, "elbow",
                         _torque("elbow", mass, H, count=2), _strength("elbow", mass, H, sex, strength_z, 2)))
    points.append(Point("grip", "forearm_hand", (0.0, 0.0, -(g.forearm + rows["hand"].com * g.hand)), "grip"))
    points += hand_set("forearm_hand", -(g.forearm + rows["hand"].com * g.hand), g.hand)
    points += _marker_set(g, z_lumbar)
    points += [
        Point("vertex", "trunk", (0.0, 0.0, g.trunk + g.above_shoulder - z_lumbar), "marker"),
        Point("c_hip", "pelvis", (0.0, 0.0, 0.0), "collision", CIRCLE_RADIUS["hip"] * H),
        Point("c_low_spine", "trunk", (0.0, 0.0, 0.5 * g.middle_trunk), "collision",
              CIRCLE_RADIUS["low_spine"] * H),
        Point("c_high_spine", "trunk", (0.0, 0.0, g.middle_trunk + 0.5 * g.upper_trunk), "collision",
              CIRCLE_RADIUS["high_spine"] * H),
    ]
    for side in ("r", "l"):
        b, j, p = _leg(side, rows, mass, g, sex, strength_z)
        bodies += b
        joints += j
        points += p
    mirror = [(f"{dof}_l", f"{dof}_r") for dof in ("hip", "knee", "ankle", "mtp")]
    return Skeleton(
        "sagittal-14dof",
        bodies,
        joints,
        points,
        mirror_pairs=mirror,
        derived_angles={
            "trunk_pitch": DerivedAngle(0.0, {"pelvis_tilt": 1.0, "lumbar": 1.0},
                                        "forward pitch of the trunk from upright (pelvis_tilt + lumbar)"),
            "pelvis_pitch": DerivedAngle(0.0, {"pelvis_tilt": 1.0}, "forward pitch of the pelvis from upright"),
        },
        roles=_roles(),
        description=f"sagittal-14dof scaled to {H:.4g} m, {mass:.4g} kg, {sex}",
        sources=(
            "de Leva P (1996) J Biomech 29:1223-1230, Table 4 (segment inertia parameters)",
            "Winter DA (2009) Biomechanics and Motor Control of Human Movement, Fig. 4.1 (segment lengths)",
            "Millard M et al., RBDL GymnastWholeBody torque set (peak isometric torques)",
        ),
    )


LEG_BODIES = ("thigh", "shank", "hindfoot", "forefoot")
SOLE_SET = tuple(f"sole{i + 1}" for i in range(SOLE_POINTS))  # rear to front
LEG_MARKERS = ("thi", "kne", "tib", "ank", "hee", "mt2", "hlx")
LEG_POINTS = ("heel", "ball", "toe", "c_thigh", "c_knee", "c_shank", "c_ankle", *SOLE_SET, *LEG_MARKERS)


def _marker_set(g: SegmentLengths, z_lumbar: float) -> list[Point]:
    """The trunk and arm markers (``MARKER_SKIN`` and the arm's joint and hand markers), scaled with the subject."""
    H = g.stature
    skin = {name: (f * H, u * H) for name, (f, u) in MARKER_SKIN.items()}
    z_shoulder = g.trunk - z_lumbar
    return [
        Point("asis", "pelvis", (skin["asis"][0], 0.0, skin["asis"][1]), "marker"),
        Point("psis", "pelvis", (skin["psis"][0], 0.0, skin["psis"][1]), "marker"),
        Point("c7", "trunk", (skin["c7"][0], 0.0, z_shoulder), "marker"),
        Point("strn", "trunk", (skin["strn"][0], 0.0, g.middle_trunk), "marker"),
        Point("elb", "upper_arm", (0.0, 0.0, -g.upper_arm), "marker"),  # lateral epicondyle
        Point("wri", "forearm_hand", (0.0, 0.0, -g.forearm), "marker"),  # wrist, between the styloids
        Point("fin", "forearm_hand", (0.0, 0.0, -(g.forearm + 0.5 * g.hand)), "marker"),  # 2nd metacarpal head
    ]


def _leg_markers(side: str, g: SegmentLengths, hind: str, fore: str, x_heel: float, x_mtp: float) -> list[Point]:
    """One leg's markers: mid-thigh, lateral knee, mid-shank, lateral malleolus, heel, 2nd metatarsal head
    (dorsal), hallux; the foot markers above the sole by fractions of the ankle height (assumed)."""
    return [
        Point(f"thi_{side}", f"thigh_{side}", (0.0, 0.0, -0.5 * g.thigh), "marker"),
        Point(f"kne_{side}", f"thigh_{side}", (0.0, 0.0, -g.thigh), "marker"),
        Point(f"tib_{side}", f"shank_{side}", (0.0, 0.0, -0.5 * g.shank), "marker"),
        Point(f"ank_{side}", f"shank_{side}", (0.0, 0.0, -g.shank), "marker"),
        Point(f"hee_{side}", hind, (x_heel, 0.0, -0.6 * g.ankle_height), "marker"),
        Point(f"mt2_{side}", hind, (x_mtp, 0.0, -0.7 * g.ankle_height), "marker"),
        Point(f"hlx_{side}", fore, (0.6 * (1.0 - MTP_FROM_HEEL) * g.foot, 0.0, 0.2 * g.ankle_height), "marker"),
    ]


def hand_set(body: str, z_grip: float, hand_length: float) -> list[Point]:
    """The hand's contact-point set (``HAND_SET``) on ``body``, along its z axis around the grip at ``z_grip``."""
    return [Point(f"palm{i + 1}", body, (0.0, 0.0, z_grip - f * hand_length), "contact_set")
            for i, f in enumerate(HAND_SET)]


HAND_POINTS = tuple(f"palm{i + 1}" for i in range(len(HAND_SET)))

# The head as drawn: a circle under the vertex whose diameter is the vertex-to-chin length (Winter's
# stature fractions), on the line from the shoulder joint (the neck's root in these models) to the vertex.
HEAD = Head("upper_arm", "vertex", (1.0 - STATURE_FRACTIONS["chin_height"]) / (1.0 - STATURE_FRACTIONS["shoulder_height"]))

# What a positive coordinate (and its torque) means: the axes FLEX_FORWARD / FLEX_BACKWARD above.
SIGNS = {"pelvis_tx": "forward", "pelvis_tz": "up", "pelvis_tilt": "forward pitch", "lumbar": "flexion",
         "shoulder": "flexion", "elbow": "flexion",
         **{f"{joint}_{side}": meaning for side in ("r", "l") for joint, meaning in
            (("hip", "flexion"), ("knee", "flexion"), ("ankle", "dorsiflexion"), ("mtp", "toe extension"))}}


def _roles() -> SkeletonRoles:
    """Floating base (pelvis x, z, tilt; walking along pelvis_tx), left/right names, stick figure, feet."""
    sides = [(f"{name}_l", f"{name}_r") for name in LEG_BODIES + LEG_POINTS]
    segments = [("pelvis", "trunk"), ("trunk", "upper_arm"), ("upper_arm", "forearm_hand"),
                ("forearm_hand", "wri")]  # the hands and the head: ``hands``, ``head``
    feet = []
    for side, label in (("r", "right"), ("l", "left")):
        segments += [(f"thigh_{side}", f"shank_{side}"), (f"shank_{side}", f"hindfoot_{side}"),
                     (f"hindfoot_{side}", f"forefoot_{side}")]
        feet.append(Foot(label, (f"hindfoot_{side}", f"forefoot_{side}"),
                         (f"heel_{side}", f"ball_{side}", f"toe_{side}"),
                         supports=((f"heel_{side}", f"ball_{side}"), (f"ball_{side}", f"toe_{side}")),
                         contact_set=tuple(f"{name}_{side}" for name in SOLE_SET)))
    return SkeletonRoles(
        floating_base=("pelvis_tx", "pelvis_tz", "pelvis_tilt"), forward="pelvis_tx", mirror_names=tuple(sides),
        segments=tuple(segments), feet=tuple(feet), hands=(Hand("hands", "forearm_hand", HAND_POINTS, wrist="wri"),),
        plot_angles=("lumbar", "shoulder", "elbow", "hip_r", "knee_r"),  # paper 000, Fig. 5 ("spine")
        plot_torques=("lumbar", "shoulder", "hip_r"),  # paper 000, Fig. 6 ("spine")
        lumbar_joint="lumbar", lumbar_level=OMPHALION_LEVEL,
        landmark_aliases=(("knuckle", "grip"),),
        postures={name: _both_legs(values) for name, values in REFERENCE_POSTURES_DEG.items()},
        signs=SIGNS, head=HEAD,
    )


# Reference postures (deg; leg angles for both legs) an inverse-kinematics posture starts from and stays
# near (skeleton.ik): the style of a posture, not the posture.  squat: the squat-stoop of paper 000's
# floor lifts (knees ~85 deg, trunk ~80 deg forward); stand_holding: upright with the forearms forward,
# holding a box at the waist; semi_squat: half squat reaching forward and down (a box onto a low table).
REFERENCE_POSTURES_DEG = {
    "stand": {},
    "squat": {"pelvis_tilt": 43, "lumbar": 35, "shoulder": 78, "elbow": 12, "hip": 100, "knee": 86, "ankle": 26},
    "stand_holding": {"lumbar": 8, "shoulder": 4, "elbow": 67, "hip": 2, "knee": 4, "ankle": 3},
    "semi_squat": {"pelvis_tilt": 27, "lumbar": 21, "shoulder": 43, "elbow": 42, "hip": 50, "knee": 39,
                   "ankle": 15},
}


def _both_legs(values_deg: dict[str, float]) -> dict[str, float]:
    """DOF -> rad, a leg angle ('knee') given once for both legs."""
    out = {}
    for name, deg in values_deg.items():
        for dof in ((f"{name}_r", f"{name}_l") if name in ("hip", "knee", "ankle", "mtp") else (name,)):
            out[dof] = math.radians(deg)
    return out


def _segment_counts_mass(table) -> list[float]:
    paired = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
    single = ("head", "lower_trunk", "middle_trunk", "upper_trunk")
    return [table[k].mass for k in single] + [2 * table[k].mass for k in paired]


def lumbar_height(g: SegmentLengths) -> float:
    """Lumbar joint above the hip centre (m): the top of de Leva's lower trunk (OMPH-MIDH), the omphalion.

    de Leva (1996) splits the trunk at the omphalion (OMPH) and the xiphion
    (XYPH); his tables have no L5/S1 landmark, so the joint between the pelvis
    (lower trunk) and the trunk above is placed where his segments meet.
    """
    return g.lower_trunk


def _pelvis(rows, mass: float, g: SegmentLengths) -> Part:
    """de Leva's lower trunk (OMPH-MIDH) in the pelvis frame (origin at the hip centre, z up to OMPH)."""
    row = rows["lower_trunk"]
    return Part.from_de_leva(row, mass, g.lower_trunk, (0.0, 0.0, (1.0 - row.com) * g.lower_trunk))


def _trunk(rows, mass: float, g: SegmentLengths) -> Part:
    """Middle trunk + upper trunk + head, in the trunk frame (origin at the lumbar joint = OMPH, z up)."""
    z_omph = 0.0  # the frame sits at the lumbar joint, the top of the lower trunk
    z_xyph = z_omph + g.middle_trunk
    z_supr = z_xyph + g.upper_trunk
    z_vertex = z_supr + g.above_shoulder
    mid = Part.from_de_leva(rows["middle_trunk"], mass, g.middle_trunk,
                            (0.0, 0.0, z_xyph - rows["middle_trunk"].com * g.middle_trunk))
    upper = Part.from_de_leva(rows["upper_trunk"], mass, g.upper_trunk,
                              (0.0, 0.0, z_supr - rows["upper_trunk"].com * g.upper_trunk))
    head = Part.from_de_leva(rows["head"], mass, g.head, (0.0, 0.0, z_vertex - rows["head"].com * g.head))
    return compose([mid, upper, head])


def _forearm_hand(rows, mass: float, g: SegmentLengths) -> Part:
    forearm = Part.from_de_leva(rows["forearm"], mass, g.forearm, (0.0, 0.0, -rows["forearm"].com * g.forearm), count=2)
    hand = Part.from_de_leva(rows["hand"], mass, g.hand,
                             (0.0, 0.0, -(g.forearm + rows["hand"].com * g.hand)), count=2)
    return compose([forearm, hand])


def _leg(side: str, rows, mass: float, g: SegmentLengths, sex: str, z: float):
    H = g.stature
    thigh, shank = f"thigh_{side}", f"shank_{side}"
    hind, fore = f"hindfoot_{side}", f"forefoot_{side}"
    bodies = [
        as_body(thigh, Part.from_de_leva(rows["thigh"], mass, g.thigh, (0.0, 0.0, -rows["thigh"].com * g.thigh))),
        as_body(shank, Part.from_de_leva(rows["shank"], mass, g.shank, (0.0, 0.0, -rows["shank"].com * g.shank))),
    ]
    hind_part, fore_part = split_foot(rows["foot"], mass, g)
    bodies += [as_body(hind, hind_part), as_body(fore, fore_part)]
    x_heel = -HEEL_BEHIND_ANKLE * g.foot
    x_mtp = (MTP_FROM_HEEL - HEEL_BEHIND_ANKLE) * g.foot
    joints = [
        _joint(f"hip_{side}", "pelvis", thigh, (0.0, 0.0, 0.0), FLEX_FORWARD, "hip", _torque("hip", mass, H),
               _strength("hip", mass, H, sex, z)),
        _joint(f"knee_{side}", thigh, shank, (0.0, 0.0, -g.thigh), FLEX_BACKWARD, "knee",
               _torque("knee", mass, H), _strength("knee", mass, H, sex, z)),
        _joint(f"ankle_{side}", shank, hind, (0.0, 0.0, -g.shank), FLEX_FORWARD, "ankle",
               _torque("ankle", mass, H), _strength("ankle", mass, H, sex, z)),
        _joint(f"mtp_{side}", hind, fore, (x_mtp, 0.0, -g.ankle_height), FLEX_FORWARD, "mtp",
               (-mtp_torque(mass, H), mtp_torque(mass, H))),
    ]
    points = [
        Point(f"heel_{side}", hind, (x_heel, 0.0, -g.ankle_height), "contact"),
        Point(f"ball_{side}", hind, (x_mtp, 0.0, -g.ankle_height), "contact"),
        Point(f"toe_{side}", fore, ((1.0 - MTP_FROM_HEEL) * g.foot, 0.0, 0.0), "contact"),
        *_sole_set(side, hind, fore, g.foot, x_heel, -g.ankle_height),
        Point(f"c_thigh_{side}", thigh, (0.0, 0.0, -0.5 * g.thigh), "collision", CIRCLE_RADIUS["thigh"] * H),
        Point(f"c_knee_{side}", shank, (0.0, 0.0, 0.0), "collision", CIRCLE_RADIUS["knee"] * H),
        Point(f"c_shank_{side}", shank, (0.0, 0.0, -0.5 * g.shank), "collision", CIRCLE_RADIUS["shank"] * H),
        Point(f"c_ankle_{side}", hind, (0.0, 0.0, 0.0), "collision", CIRCLE_RADIUS["ankle"] * H),
        *_leg_markers(side, g, hind, fore, x_heel, x_mtp),
    ]
    return bodies, joints, points


def _sole_set(side: str, hind: str, fore: str, foot: float, x_heel: float, z_sole: float) -> list[Point]:
    """The foot's contact-point set, rear to front: ``SOLE_POINTS`` evenly from heel to toe, in the hind-foot
    frame up to the ball (``MTP_FROM_HEEL``), beyond it in the fore-foot frame (origin at the ball, on the sole)."""
    points = []
    for name, f in zip(SOLE_SET, np.linspace(0.0, 1.0, SOLE_POINTS)):
        if f < MTP_FROM_HEEL:
            points.append(Point(f"{name}_{side}", hind, (x_heel + f * foot, 0.0, z_sole), "contact_set"))
        else:
            points.append(Point(f"{name}_{side}", fore, ((f - MTP_FROM_HEEL) * foot, 0.0, 0.0), "contact_set"))
    return points


def split_foot(row, mass: float, g: SegmentLengths) -> tuple[Part, Part]:
    """Hind-foot and fore-foot whose union has de Leva's foot mass, COM and inertia.

    Each part's COM is at its mid-length, half an ankle height above the sole
    (assumption); the mass split follows from matching the foot COM; the
    fore-foot is a slender rod, the hind-foot takes the remaining inertia.
    """
    L = g.foot
    z = -0.5 * g.ankle_height
    x_heel = -HEEL_BEHIND_ANKLE * L
    foot = Part.from_de_leva(row, mass, L, (x_heel + row.com * L, 0.0, z), long_axis=0)
    hind_mid, fore_mid = 0.5 * MTP_FROM_HEEL, 0.5 * (1.0 + MTP_FROM_HEEL)
    hind_fraction = (fore_mid - row.com) / (fore_mid - hind_mid)
    m_hind, m_fore = foot.mass * hind_fraction, foot.mass * (1.0 - hind_fraction)
    c_hind = np.array([x_heel + hind_mid * L, 0.0, z])
    c_fore = np.array([x_heel + fore_mid * L, 0.0, z])
    L_fore = (1.0 - MTP_FROM_HEEL) * L
    rod = m_fore * L_fore**2 / 12.0
    I_fore = np.diag([0.01 * rod, rod, rod])
    I_hind = foot.inertia - I_fore
    for m, c in ((m_hind, c_hind), (m_fore, c_fore)):
        d = c - foot.com
        I_hind -= m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    x_mtp = (MTP_FROM_HEEL - HEEL_BEHIND_ANKLE) * L
    fore_local = c_fore - np.array([x_mtp, 0.0, -g.ankle_height])
    return Part(m_hind, c_hind, I_hind), Part(m_fore, fore_local, I_fore)


def _joint(name, parent, child, position, axis, rom_key, torque, strength=None) -> Joint:
    return Joint(
        name,
        JointKind.REVOLUTE,
        parent,
        child,
        placement=Placement(translation=tuple(float(x) for x in position)),  # type: ignore[arg-type]
        axis=axis,
        limits=_deg(ROM_DEG[rom_key]),
        effort_limits=torque,
        strength=strength,
    )


def _torque(joint: str, mass: float, stature: float, count: int = 1) -> tuple[float, float]:
    """(lower, upper) torque in this model's sign convention (positive = flexion / dorsiflexion)."""
    cap = peak_isometric_torque(joint, mass, stature)
    return (-count * cap.extension, count * cap.flexion)


def _strength(joint: str, mass: float, stature: float, sex: str, z: float, count: int = 1):
    """Dynamic strength (``skeleton.strength``): this model's angles are flexion/dorsiflexion-positive from
    the anatomical neutral posture and its torques flexion-positive, Anderson et al.'s convention."""
    from motionspec.skeleton.strength import dof_strength

    return dof_strength(joint, mass=mass, stature=stature, sex=sex, z=z, count=count)


def _deg(pair: tuple[float, float]) -> tuple[float, float]:
    return (math.radians(pair[0]), math.radians(pair[1]))
