"""Preset ``spatial-40dof``: the 3D lifting model of paper 001 (Section 2): 40 DOFs in DH chains.

One virtual branch of six DOFs (three translations, three rotations) carries
the pelvis; five physical branches hang from it: the spine (six DOFs: a
three-DOF lumbar joint and a three-DOF thoracic joint), two arms of seven
DOFs (shoulder 3, elbow 1, forearm pronation 1, wrist 2: upper arm, forearm,
hand) and two legs of seven DOFs (hip 3, knee 1, ankle 2, metatarsophalangeal
1: thigh, shank, rear foot, forefoot).

The model is described in its reference pose (q = 0: upright, arms hanging
with the thumbs forward, feet flat and parallel, the hip-joint centre MIDH at
the world origin): each DOF's axis and centre there.  ``skeleton.dh`` turns
that into Denavit–Hartenberg link frames and parameters (``dh_table``), so
every joint moves about the z axis of its own link frame, and expresses each
segment's de Leva inertia (principal moments about its antero-posterior,
medio-lateral and long axes) in that frame.  Segment lengths, masses and
inertias: as ``sagittal-14dof`` (Winter's stature fractions, de Leva 1996
Table 4 renormalized to the subject's mass, the foot split into rear foot and
forefoot); widths and the torque capacities Millard's set lacks are assumed
(constants below, docs/presets.md).  Dynamic strength (``Joint.strength``) on the
20 DOFs whose motion a table has (``STRENGTH``): Anderson et al. (2007) for hip,
knee and ankle, Millard's set for the spine, shoulder, elbow, forearm and wrist.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from motionspec.registry.plugin import SkeletonPreset
from motionspec.skeleton.anthropometry import (GYMNAST_MASS_KG, GYMNAST_STATURE_M, STATURE_FRACTIONS, SegmentLengths,
                                               de_leva_table, gymnast_torque, joint_centre_half_widths)
from motionspec.skeleton.dh import AxisSpec, DHRow, dh_rows, link_frames
from motionspec.skeleton.model import (WORLD, Body, DerivedAngle, Foot, Hand, Head, Joint, JointKind, Point, Skeleton,
                                       SkeletonRoles)
from motionspec.skeleton.presets.sagittal14 import (CIRCLE_RADIUS, HEEL_BEHIND_ANKLE, MTP_FROM_HEEL, OMPHALION_LEVEL,
                                                    mtp_torque, split_foot)
from motionspec.skeleton.segments import Part, compose
from motionspec.skeleton.subject import Subject

SIDES = (("r", -1.0), ("l", 1.0))  # world y of the subject's right side is negative

# Assumed widths, as fractions of Winter's breadths (his Fig. 4.1 gives the outer breadths, not joint centres).
HEEL_WIDTH_OF_FOOT_WIDTH = 0.65  # heel breadth / foot breadth (0.055 H); the ball and the toes get the full breadth
TOE_WIDTH_OF_FOOT_WIDTH = 0.8
SOLE_ROWS = (4, 3)  # the feet's contact sets (paper 004: 14 points per foot): rows of a lateral and a medial point,
# 4 on the rear foot from the heel to the ball line, 3 on the forefoot from there to the toes
HAND_POINT_SPACING = 0.25  # the hand's contact set: level with the grip and +- this fraction of the hand length
PALM_DEPTH = 0.01  # the palm's surface in front of the hand's long axis, fraction of stature (half a hand's thickness)

# The marker set (SkeletonRoles.marker_set; motion.ik fits it to measured marker trajectories): a conventional
# full-body set with Plug-in-Gait-like names in lower case (_r / _l per side), placed in the reference pose from the
# joint centres and skin offsets (forward x, left y, up z) as fractions of stature, so it scales with the subject.
# The offsets are rough adult surface positions (assumed, not measured; a real marker sits within a few
# centimetres of them).  Every body carries two or more markers away from its joint axes (or one for a body of
# one or two DOFs that moves it in independent directions), so the Jacobian has full column rank (tested).
# Keys: (name, body, reference point of _centres, offset); "side" entries are mirrored (y of the right side < 0).
# Plug-in-Gait's asymmetric RBAK (on the right scapula, to tell the sides apart when labelling) is left out: the set
# is its own mirror image, like every point of the preset.
TRUNK_MARKERS = (
    ("strn", "abdomen", "thoracic", (0.055, 0.0, 0.0)),  # sternum at the xiphoid (top of de Leva's middle trunk)
    ("t10", "abdomen", "thoracic", (-0.045, 0.0, -0.02)),  # 10th thoracic vertebra, just below the xiphoid level
    ("c7", "thorax", "suprasternale", (-0.040, 0.0, 0.0)),  # 7th cervical vertebra, shoulder level
    ("clav", "thorax", "suprasternale", (0.025, 0.0, 0.0)),  # jugular notch
)
SIDE_MARKERS = (  # (name, body stem, reference point stem, offset for the left side; y mirrored for the right)
    ("asis", "pelvis", "midh", (0.030, 0.068, 0.045)),  # anterior superior iliac spine
    ("psis", "pelvis", "midh", (-0.075, 0.025, 0.055)),  # posterior superior iliac spine
    ("fhd", "thorax", "vertex", (0.055, 0.035, -0.060)),  # front of the head (temple)
    ("bhd", "thorax", "vertex", (-0.060, 0.035, -0.060)),  # back of the head
    ("sho", "thorax", "shoulder", (0.0, 0.012, 0.025)),  # acromion (the model has no shoulder girdle: on the trunk)
    ("upa", "upper_arm", "shoulder", (0.0, 0.030, None)),  # lateral upper arm, halfway to the elbow
    ("elb", "upper_arm", "elbow", (0.0, 0.018, 0.0)),  # lateral epicondyle of the humerus
    ("frm", "forearm", "elbow", (0.0, 0.020, None)),  # dorsal forearm, halfway to the wrist
    ("wra", "forearm", "wrist", (0.020, 0.0, 0.0)),  # radial styloid (thumbs forward in the reference pose)
    ("wrb", "forearm", "wrist", (-0.015, 0.0, 0.0)),  # ulnar styloid
    ("fin", "hand", "wrist", (0.010, 0.010, "hand")),  # dorsal 2nd metacarpal head
    ("thi", "thigh", "hip", (0.0, 0.050, None)),  # lateral thigh, halfway to the knee
    ("kne", "thigh", "knee", (0.0, 0.028, 0.0)),  # lateral epicondyle of the femur
    ("tib", "shank", "knee", (0.0, 0.035, None)),  # lateral shank, halfway to the ankle
    ("ank", "shank", "ankle", (0.0, 0.020, 0.0)),  # lateral malleolus
)

# Assumed ranges of motion (deg), rounded from AAOS (1965) averages; the thoraco-lumbar range is split
# between the lumbar and thoracic joints (about two thirds lumbar in flexion, one third in rotation).
ROM_DEG = {
    ("pelvis", "rotation"): (-180.0, 180.0), ("pelvis", "list"): (-45.0, 45.0),
    ("pelvis", "tilt"): (-90.0, 90.0),
    ("lumbar", "flexion"): (-20.0, 60.0), ("lumbar", "bending"): (-20.0, 20.0),
    ("lumbar", "rotation"): (-15.0, 15.0),
    ("thoracic", "flexion"): (-10.0, 30.0), ("thoracic", "bending"): (-15.0, 15.0),
    ("thoracic", "rotation"): (-30.0, 30.0),
    ("shoulder", "flexion"): (-60.0, 180.0), ("shoulder", "abduction"): (-30.0, 180.0),
    ("shoulder", "rotation"): (-90.0, 70.0),  # external, internal
    ("elbow", "flexion"): (0.0, 150.0), ("forearm", "pronation"): (-80.0, 80.0),  # from thumbs forward
    ("wrist", "flexion"): (-70.0, 80.0), ("wrist", "deviation"): (-30.0, 20.0),  # ulnar, radial
    ("hip", "flexion"): (-30.0, 125.0), ("hip", "abduction"): (-30.0, 45.0), ("hip", "rotation"): (-45.0, 45.0),
    ("knee", "flexion"): (-10.0, 150.0), ("ankle", "dorsiflexion"): (-50.0, 30.0),
    ("subtalar", "inversion"): (-15.0, 35.0), ("mtp", "extension"): (-40.0, 70.0),
}

# Tables are keyed by (joint, motion); the DOF is named joint_motion (with _r / _l on a limb).
# Torque capacity (negative direction, positive direction) per DOF: Millard's gymnast set where it has the
# motion (joint, negative-direction row, positive-direction row); otherwise assumed peak isometric torques
# (N m) of the gymnast (69.6 kg, 1.732 m), scaled by mass x stature the same way.
MILLARD = {
    ("lumbar", "flexion"): ("lumbar", "extension", "flexion"),
    ("thoracic", "flexion"): ("lumbar", "extension", "flexion"),  # assumption: the thoracic joint as strong as L-spine
    ("shoulder", "flexion"): ("shoulder", "extension", "flexion"),
    ("shoulder", "rotation"): ("shoulder", "external_rotation", "internal_rotation"),
    ("elbow", "flexion"): ("elbow", "extension", "flexion"),
    ("forearm", "pronation"): ("wrist", "supination", "pronation"),
    ("wrist", "flexion"): ("wrist", "extension", "flexion"),
    ("wrist", "deviation"): ("wrist", "ulnar_deviation", "radial_deviation"),
    ("hip", "flexion"): ("hip", "extension", "flexion"),
    ("knee", "flexion"): ("knee", "extension", "flexion"),
    ("ankle", "dorsiflexion"): ("ankle", "extension", "flexion"),
}
ASSUMED_TORQUE_NM = {
    ("lumbar", "bending"): (200.0, 200.0), ("lumbar", "rotation"): (100.0, 100.0),
    ("thoracic", "bending"): (200.0, 200.0), ("thoracic", "rotation"): (100.0, 100.0),
    ("shoulder", "abduction"): (110.0, 90.0),  # adduction, abduction
    ("hip", "abduction"): (120.0, 130.0),  # adduction, abduction
    ("hip", "rotation"): (60.0, 60.0),  # external, internal
    ("subtalar", "inversion"): (35.0, 40.0),  # eversion, inversion
}

# Dynamic strength (``skeleton.strength``: S = P(z) A(theta) V(omega)) per DOF with a source: the table row of
# (joint, positive direction, negative direction).  Every such DOF's positive coordinate is the positive
# direction's motion from the anatomical neutral posture at q = 0 (the axes of ``_dofs``, checked in
# tests/test_spatial40.py), so sign = +1 and offset = 0 throughout; the flexion axes are those of
# sagittal-14dof, whose surfaces hip, knee and ankle (Anderson et al. 2007) are the same per leg.  The
# others have Millard's peak torque and speed curve, no angle curve (A = 1).  No source: shoulder
# abduction (Millard's horizontal ab-/adduction is another motion), hip abduction and rotation, trunk
# bending and rotation, subtalar inversion, the toes: ``torque_limits`` bounds them (``ASSUMED_TORQUE_NM``).
STRENGTH = {
    ("lumbar", "flexion"): ("lumbar", "flexion", "extension"),
    ("thoracic", "flexion"): ("lumbar", "flexion", "extension"),  # assumption: as strong as the lumbar joint
    ("shoulder", "flexion"): ("shoulder", "flexion", "extension"),
    ("shoulder", "rotation"): ("shoulder", "internal_rotation", "external_rotation"),
    ("elbow", "flexion"): ("elbow", "flexion", "extension"),
    ("forearm", "pronation"): ("wrist", "pronation", "supination"),
    ("wrist", "flexion"): ("wrist", "flexion", "extension"),
    ("wrist", "deviation"): ("wrist", "radial_deviation", "ulnar_deviation"),
    ("hip", "flexion"): ("hip", "flexion", "extension"),
    ("knee", "flexion"): ("knee", "flexion", "extension"),
    ("ankle", "dorsiflexion"): ("ankle", "flexion", "extension"),  # Anderson's ankle flexion is dorsiflexion
}

SPINE = ("lumbar", "thoracic")
SPINE_MOTIONS = ("flexion", "bending", "rotation")
ARM_KEYS = (("shoulder", "flexion"), ("shoulder", "abduction"), ("shoulder", "rotation"), ("elbow", "flexion"),
            ("forearm", "pronation"), ("wrist", "flexion"), ("wrist", "deviation"))
LEG_KEYS = (("hip", "flexion"), ("hip", "abduction"), ("hip", "rotation"), ("knee", "flexion"),
            ("ankle", "dorsiflexion"), ("subtalar", "inversion"), ("mtp", "extension"))


def stem(key: tuple[str, str]) -> str:
    """The DOF name of a (joint, motion) key, without the side: ('hip', 'flexion') -> 'hip_flexion'.

    The forearm's DOF is plain 'pronation'."""
    return key[1] if key[0] == "forearm" else f"{key[0]}_{key[1]}"


ARM_DOFS = tuple(stem(k) for k in ARM_KEYS)
LEG_DOFS = tuple(stem(k) for k in LEG_KEYS)
ARM_BODIES = ("upper_arm", "forearm", "hand")
LEG_BODIES = ("thigh", "shank", "rearfoot", "forefoot")


class Spatial40Dof(SkeletonPreset):
    """Spatial 40-DOF human (paper 001): six-DOF virtual branch, six-DOF spine, 7-DOF arms and legs, DH chains.

    DOFs (dof_names order; positive direction in brackets, the same anatomical
    motion on both sides):

    * virtual: pelvis_tx, pelvis_ty, pelvis_tz (position of the hip-joint
      centre, m), pelvis_rotation (yaw to the left), pelvis_list (lean to the
      left), pelvis_tilt (forward pitch) — a z-x-y sequence, singular only at
      90 deg of list;
    * spine: lumbar_flexion, lumbar_bending (to the left), lumbar_rotation (to
      the left) at the omphalion level (de Leva's lower/middle trunk border),
      then thoracic_* at the xiphion level (middle/upper trunk border);
    * each arm (_r, _l): shoulder_flexion, shoulder_abduction,
      shoulder_rotation (internal), elbow_flexion, pronation (from thumbs
      forward), wrist_flexion (palmar flexion), wrist_deviation (radial);
    * each leg: hip_flexion, hip_abduction, hip_rotation (internal),
      knee_flexion, ankle_dorsiflexion, subtalar_inversion (about the foot's
      long axis through the ankle), mtp_extension (toes up).

    q = 0 is the reference pose with the hip centre at the origin; set
    pelvis_tz to the hip height (0.530 stature) to stand on z = 0.  Bodies:
    pelvis (lower trunk), abdomen (middle trunk), thorax (upper trunk and
    head), upper_arm, forearm, hand, thigh, shank, rearfoot, forefoot per side,
    and massless ``<dof>_link`` bodies between the DOFs of one joint.  Every
    body frame is its DH link frame (not an anatomical frame): name points,
    not body-frame coordinates, in specs.
    """

    Params = Subject

    def build(self) -> Skeleton:
        subject: Subject = self.params  # type: ignore[assignment]
        return build_spatial40(subject.stature, subject.mass, subject.sex, subject.strength_z)


@dataclass(frozen=True)
class _Dof:
    name: str
    key: tuple[str, str]  # (joint, motion): the key of ROM_DEG / MILLARD / ASSUMED_TORQUE_NM
    direction: tuple[float, float, float]
    point: tuple[float, float, float]
    kind: str = "revolute"  # or "prismatic", "virtual" (an unactuated rotation)


def dh_table(stature: float, mass: float, sex: str = "male") -> dict[str, DHRow]:
    """DOF -> its Khalil–Kleinfinger DH row for a subject (m, kg), as the preset builds it (docs/presets.md)."""
    g = SegmentLengths(stature, sex)
    axes = _axes(g)
    return dh_rows(axes, link_frames(axes), WORLD)


def build_spatial40(stature: float, mass: float, sex: str, strength_z: float = 0.0) -> Skeleton:
    """The preset for one subject: stature (m), mass (kg), sex ('male' or 'female'), strength percentile
    (z-score of the joints' dynamic strength)."""
    H = stature
    table = de_leva_table(sex)
    paired = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
    single = ("head", "lower_trunk", "middle_trunk", "upper_trunk")
    scale = 1.0 / (sum(table[k].mass for k in single) + 2.0 * sum(table[k].mass for k in paired))
    rows = {k: replace(v, mass=v.mass * scale) for k, v in table.items()}
    g = SegmentLengths(H, sex)
    axes = _axes(g)
    frames = link_frames(axes)
    dh = dh_rows(axes, frames, WORLD)
    frame_of_body = {a.child: frames[a.name] for a in axes}
    segments = _segments(rows, mass, g)
    bodies = []
    for a in axes:
        part = segments.get(a.child)
        if part is None:
            bodies.append(Body(a.child, 0.0))
            continue
        frame = frame_of_body[a.child]
        bodies.append(Body(a.child, float(part.mass), _vec(frame.to_local(part.com)),
                           _mat(frame.inertia_to_local(part.inertia))))
    dofs = {d.name: d for d in _dofs(g)}
    joints = []
    for a in axes:
        d = dofs[a.name]
        prismatic = d.kind == "prismatic"
        joints.append(Joint(
            a.name, JointKind.PRISMATIC if prismatic else JointKind.REVOLUTE, a.parent, a.child,
            placement=dh[a.name].placement(), axis=(0.0, 0.0, 1.0),
            limits=_limits(d.key, H), effort_limits=None if d.kind != "revolute" else _torque(d.key, mass, H),
            actuated=d.kind == "revolute", strength=_strength(d.key, mass, H, sex, strength_z)))
    points = [Point(name, body, _vec(frame_of_body[body].to_local(p)), kind, radius)
              for name, body, p, kind, radius in _points(rows, g)]
    mirror = [(f"{name}_l", f"{name}_r") for name in (*ARM_DOFS, *LEG_DOFS)]
    return Skeleton(
        "spatial-40dof", bodies, joints, points, mirror_pairs=mirror,
        derived_angles=_derived_angles(),
        roles=_roles(),
        description=f"spatial-40dof scaled to {H:.4g} m, {mass:.4g} kg, {sex}",
        sources=(
            "de Leva P (1996) J Biomech 29:1223-1230, Table 4 (segment inertia parameters)",
            "Winter DA (2009) Biomechanics and Motor Control of Human Movement, Fig. 4.1 (segment lengths, breadths)",
            "Millard M et al., RBDL GymnastWholeBody torque set (peak isometric torques)",
            "Khalil W, Kleinfinger JF (1986) IEEE ICRA, 1174-1179 (DH parameters of tree structures)",
        ),
    )


# ----------------------------------------------------------------- reference-pose geometry
def _centres(g: SegmentLengths) -> dict[str, np.ndarray]:
    """Joint centres and sole landmarks in the reference pose (world, m; hip-joint centre MIDH at the origin)."""
    H = g.stature
    hw, sw = joint_centre_half_widths(H)
    z_lumbar = g.lower_trunk
    z_thoracic = g.lower_trunk + g.middle_trunk
    c = {"midh": np.zeros(3), "lumbar": np.array([0.0, 0.0, z_lumbar]),
         "thoracic": np.array([0.0, 0.0, z_thoracic]), "suprasternale": np.array([0.0, 0.0, g.trunk]),
         "vertex": np.array([0.0, 0.0, g.trunk + g.above_shoulder])}
    x_mtp = (MTP_FROM_HEEL - HEEL_BEHIND_ANKLE) * g.foot
    for side, s in SIDES:
        c[f"shoulder_{side}"] = np.array([0.0, s * sw, g.trunk])
        c[f"elbow_{side}"] = c[f"shoulder_{side}"] - [0.0, 0.0, g.upper_arm]
        c[f"wrist_{side}"] = c[f"elbow_{side}"] - [0.0, 0.0, g.forearm]
        c[f"hip_{side}"] = np.array([0.0, s * hw, 0.0])
        c[f"knee_{side}"] = c[f"hip_{side}"] - [0.0, 0.0, g.thigh]
        c[f"ankle_{side}"] = c[f"knee_{side}"] - [0.0, 0.0, g.shank]
        c[f"mtp_{side}"] = c[f"ankle_{side}"] + [x_mtp, 0.0, -g.ankle_height]  # the ball, on the sole
    return c


def _dofs(g: SegmentLengths) -> list[_Dof]:
    """Every DOF in order: name, axis direction (positive motion) and centre in the reference pose."""
    c = _centres(g)
    o = tuple(c["midh"])
    X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
    base = (("tx", X, "prismatic"), ("ty", Y, "prismatic"), ("tz", Z, "prismatic"), ("rotation", Z, "virtual"),
            ("list", (-1.0, 0.0, 0.0), "virtual"), ("tilt", Y, "virtual"))
    out = [_Dof(f"pelvis_{motion}", ("pelvis", motion), axis, o, kind) for motion, axis, kind in base]
    for joint in SPINE:
        p = tuple(c[joint])
        out += [_Dof(f"{joint}_{motion}", (joint, motion), axis, p)
                for motion, axis in zip(SPINE_MOTIONS, (Y, (-1.0, 0.0, 0.0), Z))]
    for side, s in SIDES:
        sh, el, wr = (tuple(c[f"{j}_{side}"]) for j in ("shoulder", "elbow", "wrist"))
        arm = [(sh, (0.0, -1.0, 0.0)), (sh, (s, 0.0, 0.0)), (sh, (0.0, 0.0, -s)),  # flexion, abduction, internal
               (el, (0.0, -1.0, 0.0)), (el, (0.0, 0.0, -s)),  # elbow flexion, pronation (forearm long axis)
               (wr, (-s, 0.0, 0.0)), (wr, (0.0, -1.0, 0.0))]  # palmar flexion, radial deviation (thumb forward)
        out += [_Dof(f"{stem(key)}_{side}", key, axis, p) for key, (p, axis) in zip(ARM_KEYS, arm)]
    for side, s in SIDES:  # after both arms: the order is depth-first (MuJoCo's), pelvis -> spine -> arms, legs
        hip, knee, ankle, mtp = (tuple(c[f"{j}_{side}"]) for j in ("hip", "knee", "ankle", "mtp"))
        leg = [(hip, (0.0, -1.0, 0.0)), (hip, (s, 0.0, 0.0)), (hip, (0.0, 0.0, -s)),  # flexion, abduction, internal
               (knee, (0.0, 1.0, 0.0)),  # knee flexion
               (ankle, (0.0, -1.0, 0.0)), (ankle, (-s, 0.0, 0.0)),  # dorsiflexion, inversion
               (mtp, (0.0, -1.0, 0.0))]  # toe extension
        out += [_Dof(f"{stem(key)}_{side}", key, axis, p) for key, (p, axis) in zip(LEG_KEYS, leg)]
    return out


def _axes(g: SegmentLengths) -> list[AxisSpec]:
    """The DOFs as a tree: parent and child bodies (massless ``<dof>_link`` bodies inside a joint)."""
    dofs = _dofs(g)
    segment_after = {"pelvis_tilt": "pelvis", "lumbar_rotation": "abdomen", "thoracic_rotation": "thorax"}
    parent_of_group = {"pelvis_tx": WORLD, "lumbar_flexion": "pelvis", "thoracic_flexion": "abdomen"}
    for side, _ in SIDES:
        segment_after |= {f"shoulder_rotation_{side}": f"upper_arm_{side}", f"pronation_{side}": f"forearm_{side}",
                          f"wrist_deviation_{side}": f"hand_{side}", f"hip_rotation_{side}": f"thigh_{side}",
                          f"knee_flexion_{side}": f"shank_{side}", f"subtalar_inversion_{side}": f"rearfoot_{side}",
                          f"mtp_extension_{side}": f"forefoot_{side}"}
        parent_of_group |= {f"shoulder_flexion_{side}": "thorax", f"hip_flexion_{side}": "pelvis"}
    axes, previous = [], WORLD
    for d in dofs:
        parent = parent_of_group.get(d.name, previous)
        child = segment_after.get(d.name, f"{d.name}_link")
        axes.append(AxisSpec(d.name, parent, child, d.direction, d.point, d.kind == "prismatic"))
        previous = child
    return axes


def _segments(rows, mass: float, g: SegmentLengths) -> dict[str, Part]:
    """Every massive body's de Leva part(s) in the reference pose (world axes: x anterior, y left, z up)."""
    c = _centres(g)
    z_omph, z_xyph, z_supr = g.lower_trunk, g.lower_trunk + g.middle_trunk, g.trunk
    out = {
        "pelvis": _part(rows["lower_trunk"], mass, g.lower_trunk, c["midh"], +1.0),
        "abdomen": _part(rows["middle_trunk"], mass, g.middle_trunk, np.array([0.0, 0.0, z_omph]), +1.0),
        "thorax": compose([
            _part(rows["upper_trunk"], mass, g.upper_trunk, np.array([0.0, 0.0, z_xyph]), +1.0),
            _part(rows["head"], mass, g.head, np.array([0.0, 0.0, z_supr + g.above_shoulder - g.head]), +1.0)]),
    }
    x_mtp = (MTP_FROM_HEEL - HEEL_BEHIND_ANKLE) * g.foot
    for side, _ in SIDES:
        out[f"upper_arm_{side}"] = _part(rows["upper_arm"], mass, g.upper_arm, c[f"shoulder_{side}"], -1.0)
        # forearm and hand are turned 90 deg about their long axis from de Leva's anatomical position (thumbs
        # forward, palms facing the thighs): his medio-lateral radius belongs to the antero-posterior axis
        out[f"forearm_{side}"] = _part(rows["forearm"], mass, g.forearm, c[f"elbow_{side}"], -1.0, turned=True)
        out[f"hand_{side}"] = _part(rows["hand"], mass, g.hand, c[f"wrist_{side}"], -1.0, turned=True)
        out[f"thigh_{side}"] = _part(rows["thigh"], mass, g.thigh, c[f"hip_{side}"], -1.0)
        out[f"shank_{side}"] = _part(rows["shank"], mass, g.shank, c[f"knee_{side}"], -1.0)
        rear, fore = split_foot(rows["foot"], mass, g)  # rear: about the ankle; fore: about the ball on the sole
        ankle = c[f"ankle_{side}"]
        out[f"rearfoot_{side}"] = Part(rear.mass, ankle + rear.com, rear.inertia)
        out[f"forefoot_{side}"] = Part(fore.mass, ankle + np.array([x_mtp, 0.0, -g.ankle_height]) + fore.com,
                                       fore.inertia)
    return out


def _part(row, mass: float, length: float, proximal: np.ndarray, direction: float, turned: bool = False) -> Part:
    """A de Leva segment starting at ``proximal`` and running along ``direction`` z; COM from his first endpoint.

    de Leva's first endpoint is the proximal one (the upper one for the trunk
    parts and the head, whose COM is measured from the top): an upward segment
    (``direction`` +1) has its COM ``(1 - com) length`` above ``proximal``.
    """
    offset = (1.0 - row.com) * length if direction > 0 else -row.com * length
    part = Part.from_de_leva(row, mass, length, proximal + np.array([0.0, 0.0, offset]))
    if turned:
        part = Part(part.mass, part.com, np.diag(np.diag(part.inertia)[[1, 0, 2]]))
    return part


def _points(rows, g: SegmentLengths) -> list[tuple[str, str, np.ndarray, str, float | None]]:
    """(name, body, reference-pose world position, kind, radius) of every named point."""
    H = g.stature
    c = _centres(g)
    pts: list[tuple[str, str, np.ndarray, str, float | None]] = [
        ("lumbar", "abdomen", c["lumbar"], "marker", None),
        ("omphalion", "abdomen", c["lumbar"] + [CIRCLE_RADIUS["low_spine"] * H, 0.0, 0.0], "marker", None),
        ("thoracic", "thorax", c["thoracic"], "marker", None),
        ("suprasternale", "thorax", c["suprasternale"], "marker", None),
        ("vertex", "thorax", c["vertex"], "marker", None),
        ("c_low_spine", "abdomen", c["lumbar"] + [0.0, 0.0, 0.5 * g.middle_trunk], "collision",
         CIRCLE_RADIUS["low_spine"] * H),
        ("c_high_spine", "thorax", c["thoracic"] + [0.0, 0.0, 0.5 * g.upper_trunk], "collision",
         CIRCLE_RADIUS["high_spine"] * H),
    ]
    foot_w = STATURE_FRACTIONS["foot_width"] * H
    x_heel = -HEEL_BEHIND_ANKLE * g.foot
    x_toe = (1.0 - HEEL_BEHIND_ANKLE) * g.foot
    for side, s in SIDES:
        rear, fore = f"rearfoot_{side}", f"forefoot_{side}"
        ankle = c[f"ankle_{side}"]
        sole = ankle[2] - g.ankle_height
        grip = c[f"wrist_{side}"] - [0.0, 0.0, rows["hand"].com * g.hand]
        pts += [
            (f"shoulder_{side}", f"upper_arm_{side}", c[f"shoulder_{side}"], "marker", None),
            (f"elbow_{side}", f"forearm_{side}", c[f"elbow_{side}"], "marker", None),
            (f"wrist_{side}", f"hand_{side}", c[f"wrist_{side}"], "marker", None),
            (f"grip_{side}", f"hand_{side}", grip, "grip", None),
            *[(f"palm{i + 1}_{side}", f"hand_{side}", grip + [0.0, -s * PALM_DEPTH * H, -f * g.hand], "contact_set",
               None) for i, f in enumerate((-HAND_POINT_SPACING, 0.0, HAND_POINT_SPACING))],  # palms face medially
            (f"hip_{side}", f"thigh_{side}", c[f"hip_{side}"], "marker", None),
            (f"knee_{side}", f"shank_{side}", c[f"knee_{side}"], "marker", None),
            (f"ankle_{side}", rear, ankle, "marker", None),
            (f"heel_{side}", rear, np.array([x_heel, ankle[1], sole]), "marker", None),
            (f"ball_{side}", rear, c[f"mtp_{side}"], "marker", None),
            (f"toe_{side}", fore, np.array([x_toe, ankle[1], sole]), "marker", None),
            (f"c_hip_{side}", f"thigh_{side}", c[f"hip_{side}"], "collision", CIRCLE_RADIUS["hip"] * H),
            (f"c_thigh_{side}", f"thigh_{side}", c[f"hip_{side}"] - [0.0, 0.0, 0.5 * g.thigh], "collision",
             CIRCLE_RADIUS["thigh"] * H),
            (f"c_knee_{side}", f"shank_{side}", c[f"knee_{side}"], "collision", CIRCLE_RADIUS["knee"] * H),
            (f"c_shank_{side}", f"shank_{side}", c[f"knee_{side}"] - [0.0, 0.0, 0.5 * g.shank], "collision",
             CIRCLE_RADIUS["shank"] * H),
            (f"c_ankle_{side}", rear, ankle, "collision", CIRCLE_RADIUS["ankle"] * H),
        ]
        # contact polygons: (lateral, medial) corners at the heel, the ball line and the toes
        for name, body, x, width in (("heel", rear, x_heel, HEEL_WIDTH_OF_FOOT_WIDTH * foot_w),
                                     ("mtp", rear, c[f"mtp_{side}"][0], foot_w),
                                     ("ball", fore, c[f"mtp_{side}"][0], foot_w),
                                     ("toe", fore, x_toe, TOE_WIDTH_OF_FOOT_WIDTH * foot_w)):
            for where, lateral in (("lateral", 1.0), ("medial", -1.0)):
                y = ankle[1] + s * lateral * 0.5 * width  # lateral is away from the mid-line
                pts.append((f"{name}_{where}_{side}", body, np.array([x, y, sole]), "contact", None))
        pts += _sole_set(side, s, rear, fore, ankle, sole, x_heel, c[f"mtp_{side}"][0], x_toe, foot_w)
    return pts + _marker_set(g)


def _sole_set(side: str, s: float, rear: str, fore: str, ankle: np.ndarray, sole: float, x_heel: float, x_mtp: float,
              x_toe: float, foot_w: float) -> list[tuple[str, str, np.ndarray, str, None]]:
    """One foot's contact set (``Foot.contact_set``, kind ``contact_set``): ``SOLE_ROWS`` rows of a lateral and a
    medial point on the sole, ``sole1`` (heel, lateral) to ``sole14`` (toes, medial); the width is the contact
    polygons' (heel breadth to the full foot breadth at the ball line to the toes'), so the set spans them."""
    n_rear, n_fore = SOLE_ROWS
    rows = [(x, rear) for x in np.linspace(x_heel, x_mtp, n_rear)]
    rows += [(x, fore) for x in np.linspace(x_mtp, x_toe, n_fore + 1)[1:]]
    widths = np.interp([x for x, _ in rows], [x_heel, x_mtp, x_toe],
                       [HEEL_WIDTH_OF_FOOT_WIDTH * foot_w, foot_w, TOE_WIDTH_OF_FOOT_WIDTH * foot_w])
    out = []
    for (x, body), width in zip(rows, widths):
        for lateral in (1.0, -1.0):
            y = ankle[1] + s * lateral * 0.5 * width
            out.append((f"sole{len(out) + 1}_{side}", body, np.array([x, y, sole]), "contact_set", None))
    return out


def _marker_set(g: SegmentLengths) -> list[tuple[str, str, np.ndarray, str, None]]:
    """The marker set (``TRUNK_MARKERS``, ``SIDE_MARKERS`` and the foot markers) in the reference pose, world."""
    H = g.stature
    c = _centres(g)
    next_centre = {"shoulder": "elbow", "elbow": "wrist", "hip": "knee", "knee": "ankle"}
    out = [(name, body, c[at] + H * np.array(offset), "marker", None) for name, body, at, offset in TRUNK_MARKERS]
    for side, s in SIDES:
        for name, stem_, at, (x, y, z) in SIDE_MARKERS:
            body = stem_ if stem_ in ("pelvis", "thorax") else f"{stem_}_{side}"
            centre = c[at] if at in ("midh", "vertex") else c[f"{at}_{side}"]
            if z is None:  # halfway along the segment to the next joint
                down = 0.5 * (c[f"{next_centre[at]}_{side}"] - centre)
            elif z == "hand":  # the knuckle line: one hand length (wrist to MET3) below the wrist
                down = np.array([0.0, 0.0, -g.hand])
            else:
                down = np.array([0.0, 0.0, z * H])
            out.append((f"{name}_{side}", body, centre + down + H * np.array([x, s * y, 0.0]), "marker", None))
        ankle = c[f"ankle_{side}"]
        sole = ankle[2] - g.ankle_height
        x_heel = -HEEL_BEHIND_ANKLE * g.foot
        x_mtp = c[f"mtp_{side}"][0]
        out += [  # heel, dorsal 2nd metatarsal head, hallux: above the sole by fractions of the ankle height (as 2D)
            (f"hee_{side}", f"rearfoot_{side}", np.array([x_heel, ankle[1], sole + 0.4 * g.ankle_height]), "marker",
             None),
            (f"mt2_{side}", f"rearfoot_{side}", np.array([x_mtp, ankle[1], sole + 0.3 * g.ankle_height]), "marker",
             None),
            (f"hlx_{side}", f"forefoot_{side}", np.array([x_mtp + 0.6 * (1.0 - MTP_FROM_HEEL) * g.foot, ankle[1],
                                                          sole + 0.2 * g.ankle_height]), "marker", None),
        ]
    return out


def marker_set_names() -> tuple[str, ...]:
    """The marker set's names in order (``SkeletonRoles.marker_set``)."""
    names = [name for name, *_ in TRUNK_MARKERS]
    for side, _ in SIDES:
        names += [f"{name}_{side}" for name, *_ in SIDE_MARKERS] + [f"{n}_{side}" for n in ("hee", "mt2", "hlx")]
    return tuple(names)


def support_polygon(side: str, body: str) -> tuple[str, ...]:
    """The contact polygon of one foot body, counter-clockwise seen from above (``Foot.supports``)."""
    rear, front = ("heel", "mtp") if body == "rearfoot" else ("ball", "toe")
    ccw = ((rear, "lateral"), (front, "lateral"), (front, "medial"), (rear, "medial"))
    if side == "l":  # the left foot's lateral edge is on +y: the same corners run the other way round
        ccw = ((rear, "medial"), (front, "medial"), (front, "lateral"), (rear, "lateral"))
    return tuple(f"{name}_{where}_{side}" for name, where in ccw)


def _derived_angles() -> dict[str, DerivedAngle]:
    trunk = {f"{j}_flexion": 1.0 for j in SPINE}
    out = {
        "trunk_flexion": DerivedAngle(0.0, trunk, "flexion of the thorax relative to the pelvis (lumbar + thoracic)"),
        "trunk_bending": DerivedAngle(0.0, {f"{j}_bending": 1.0 for j in SPINE},
                                      "lateral bending of the thorax relative to the pelvis, to the left"),
        "trunk_rotation": DerivedAngle(0.0, {f"{j}_rotation": 1.0 for j in SPINE},
                                       "axial rotation of the thorax relative to the pelvis, to the left"),
        "trunk_pitch": DerivedAngle(0.0, {"pelvis_tilt": 1.0, **trunk},
                                    "forward pitch of the thorax from upright (exact for a motion in the sagittal "
                                    "plane: pelvis_tilt + trunk_flexion)"),
        "pelvis_pitch": DerivedAngle(0.0, {"pelvis_tilt": 1.0}, "forward pitch of the pelvis from upright"),
    }
    for side, _ in SIDES:
        out[f"knee_included_{side}"] = DerivedAngle(math.pi, {f"knee_flexion_{side}": -1.0},
                                                    "included knee angle (pi when straight)")
        out[f"elbow_included_{side}"] = DerivedAngle(math.pi, {f"elbow_flexion_{side}": -1.0},
                                                     "included elbow angle (pi when straight)")
    return out


# The head as drawn (as sagittal-14dof's): a sphere under the vertex whose diameter is the vertex-to-chin
# length, on the line from the suprasternale (shoulder level, the neck's root) to the vertex.
HEAD = Head("suprasternale", "vertex",
            (1.0 - STATURE_FRACTIONS["chin_height"]) / (1.0 - STATURE_FRACTIONS["shoulder_height"]))


# What a positive coordinate (and its torque) means, for the figures' axis labels (the class docstring;
# tests/test_spatial40.py checks each direction against the kinematics).
LIMB_SIGNS = {("shoulder", "flexion"): "flexion", ("shoulder", "abduction"): "abduction",
              ("shoulder", "rotation"): "internal rotation", ("elbow", "flexion"): "flexion",
              ("forearm", "pronation"): "pronation", ("wrist", "flexion"): "palmar flexion",
              ("wrist", "deviation"): "radial deviation", ("hip", "flexion"): "flexion",
              ("hip", "abduction"): "abduction", ("hip", "rotation"): "internal rotation",
              ("knee", "flexion"): "flexion", ("ankle", "dorsiflexion"): "dorsiflexion",
              ("subtalar", "inversion"): "inversion", ("mtp", "extension"): "toe extension"}
SIGNS = {"pelvis_tx": "forward", "pelvis_ty": "to the left", "pelvis_tz": "up", "pelvis_rotation": "yaw to the left",
         "pelvis_list": "lean to the left", "pelvis_tilt": "forward pitch",
         **{f"{joint}_{motion}": meaning for joint in SPINE for motion, meaning in
            (("flexion", "flexion"), ("bending", "bending to the left"), ("rotation", "rotation to the left"))},
         **{f"{stem(key)}_{side}": meaning for key, meaning in LIMB_SIGNS.items() for side, _ in SIDES}}


def _roles() -> SkeletonRoles:
    segments = [("pelvis", "lumbar"), ("lumbar", "thoracic"), ("thoracic", "suprasternale")]  # + head, hands
    feet, hands, sides = [], [], []
    for side, _ in SIDES:
        segments += [("suprasternale", f"shoulder_{side}"), (f"shoulder_{side}", f"elbow_{side}"),
                     (f"elbow_{side}", f"wrist_{side}"),
                     ("pelvis", f"hip_{side}"), (f"hip_{side}", f"knee_{side}"), (f"knee_{side}", f"ankle_{side}"),
                     (f"ankle_{side}", f"heel_{side}"), (f"ankle_{side}", f"ball_{side}"),
                     (f"ball_{side}", f"toe_{side}")]
        label = "right" if side == "r" else "left"
        bodies = (f"rearfoot_{side}", f"forefoot_{side}")
        feet.append(Foot(label, bodies, (f"heel_{side}", f"ball_{side}", f"toe_{side}"),
                         supports=(support_polygon(side, "rearfoot"), support_polygon(side, "forefoot")),
                         contact_set=tuple(f"sole{k + 1}_{side}" for k in range(2 * sum(SOLE_ROWS)))))
        hands.append(Hand(label, f"hand_{side}", tuple(f"palm{i + 1}_{side}" for i in range(3)), wrist=f"wrist_{side}"))
    for name in (*ARM_BODIES, *LEG_BODIES, "shoulder", "elbow", "wrist", "grip", "palm1", "palm2", "palm3", "hip",
                 "knee", "ankle", "heel", "ball", "toe", "c_hip", "c_thigh", "c_knee", "c_shank", "c_ankle",
                 "knee_included", "elbow_included",
                 *(f"{n}_{w}" for n in ("heel", "mtp", "ball", "toe") for w in ("lateral", "medial")),
                 *(name for name, *_ in SIDE_MARKERS), "hee", "mt2", "hlx",
                 *(f"sole{k + 1}" for k in range(2 * sum(SOLE_ROWS)))):
        sides.append((f"{name}_l", f"{name}_r"))
    negate = ("pelvis_ty", "pelvis_rotation", "pelvis_list", *(f"{j}_{m}" for j in SPINE for m in SPINE_MOTIONS[1:]))
    return SkeletonRoles(
        floating_base=("pelvis_tx", "pelvis_ty", "pelvis_tz", "pelvis_rotation", "pelvis_list", "pelvis_tilt"),
        forward="pelvis_tx", mirror_names=tuple(sides), mirror_negate=negate, segments=tuple(segments),
        feet=tuple(feet), hands=tuple(hands),
        plot_angles=("lumbar_flexion", "shoulder_flexion_r", "elbow_flexion_r", "hip_flexion_r", "knee_flexion_r",
                     "ankle_dorsiflexion_r"),
        plot_torques=("lumbar_flexion", "shoulder_flexion_r", "hip_flexion_r", "knee_flexion_r"),
        lumbar_joint="lumbar_flexion", lumbar_level=OMPHALION_LEVEL,
        landmark_aliases=(("knuckle", "grip_r"),),
        postures={name: _both_sides(values) for name, values in REFERENCE_POSTURES_DEG.items()}, head=HEAD,
        signs=SIGNS, marker_set=marker_set_names(),
    )


# Reference postures (deg, leg and arm angles for both sides): the sagittal-14dof ones with the trunk
# flexion split two thirds lumbar, one third thoracic.
REFERENCE_POSTURES_DEG = {
    "stand": {},
    "squat": {("pelvis", "tilt"): 43, ("lumbar", "flexion"): 23, ("thoracic", "flexion"): 12,
              ("shoulder", "flexion"): 78, ("elbow", "flexion"): 12, ("hip", "flexion"): 100, ("knee", "flexion"): 86,
              ("ankle", "dorsiflexion"): 26},
    "stand_holding": {("lumbar", "flexion"): 5, ("thoracic", "flexion"): 3, ("shoulder", "flexion"): 4,
                      ("elbow", "flexion"): 67, ("hip", "flexion"): 2, ("knee", "flexion"): 4,
                      ("ankle", "dorsiflexion"): 3},
    "semi_squat": {("pelvis", "tilt"): 27, ("lumbar", "flexion"): 14, ("thoracic", "flexion"): 7,
                   ("shoulder", "flexion"): 43, ("elbow", "flexion"): 42, ("hip", "flexion"): 50,
                   ("knee", "flexion"): 39, ("ankle", "dorsiflexion"): 15},
}


def _both_sides(values_deg: dict[tuple[str, str], float]) -> dict[str, float]:
    """(joint, motion) -> deg as DOF -> rad, a limb's value for both sides."""
    out = {}
    for key, deg in values_deg.items():
        name = stem(key)
        for dof in ((f"{name}_r", f"{name}_l") if key in ARM_KEYS or key in LEG_KEYS else (name,)):
            out[dof] = math.radians(deg)
    return out


def _limits(key: tuple[str, str], stature: float) -> tuple[float, float]:
    if key in (("pelvis", "tx"), ("pelvis", "ty")):
        return (-10.0, 10.0)
    if key == ("pelvis", "tz"):
        return (0.0, 2.0 * stature)
    lo, hi = ROM_DEG[key]
    return (math.radians(lo), math.radians(hi))


def _torque(key: tuple[str, str], mass: float, stature: float) -> tuple[float, float]:
    """(lower, upper) generalized-force bound (N m) in this DOF's sign convention."""
    if key == ("mtp", "extension"):
        return (-mtp_torque(mass, stature), mtp_torque(mass, stature))
    if key in MILLARD:
        joint, negative, positive = MILLARD[key]
        return (-gymnast_torque(joint, negative, mass, stature), gymnast_torque(joint, positive, mass, stature))
    scale = (mass * stature) / (GYMNAST_MASS_KG * GYMNAST_STATURE_M)
    negative, positive = ASSUMED_TORQUE_NM[key]
    return (-negative * scale, positive * scale)


def _strength(key: tuple[str, str], mass: float, stature: float, sex: str, z: float):
    """The DOF's dynamic strength (``STRENGTH``), or None without a source."""
    from motionspec.skeleton.strength import dof_strength

    if key not in STRENGTH:
        return None
    joint, positive, negative = STRENGTH[key]
    strength = dof_strength(joint, mass=mass, stature=stature, sex=sex, z=z, directions=(positive, negative))
    if key[0] != joint:  # another joint's data: say so where the source is reported
        note = f"; used for the {key[0]} {key[1]} DOF"
        strength = replace(strength, flexion=replace(strength.flexion, source=strength.flexion.source + note),
                           extension=replace(strength.extension, source=strength.extension.source + note))
    return strength


def _vec(v) -> tuple[float, float, float]:
    return tuple(float(x) for x in np.asarray(v, dtype=float))  # type: ignore[return-value]


def _mat(m) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(m, dtype=float))  # type: ignore[return-value]
