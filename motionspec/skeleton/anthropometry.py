"""Anthropometric tables used to scale skeletons from a subject's stature, mass and sex.

* Segment inertia parameters: de Leva (1996), Table 4 (``data/anthropometry``).
  Radii of gyration are fractions of the segment length; "sagittal" is about
  the antero-posterior axis, "transverse" about the medio-lateral axis (the
  flexion axis of a sagittal-plane model), "longitudinal" about the long axis.
* Segment lengths as fractions of stature: Drillis & Contini (1966) as drawn in
  Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed. (2009),
  Fig. 4.1.  (The shared de Leva files carry no length table.)
* Peak isometric joint torques: Millard et al., whole-body "Gymnast" set,
  scaled by body mass x stature as RBDL does (``data/strength``).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

# Heights and lengths as a fraction of stature H (Winter 2009, Fig. 4.1, after Drillis & Contini 1966).
STATURE_FRACTIONS = {
    "ankle_height": 0.039,
    "knee_height": 0.285,
    "hip_height": 0.530,
    "shoulder_height": 0.818,
    "chin_height": 0.870,
    "upper_arm": 0.186,
    "forearm": 0.146,
    "hand": 0.108,
    "foot_length": 0.152,
    "foot_width": 0.055,
    "hip_width": 0.191,
    "shoulder_width": 0.259,
}

HIP_CENTRES_OF_HIP_WIDTH = 0.5  # distance between the hip-joint centres / hip width (0.191 H)
SHOULDER_CENTRES_OF_SHOULDER_WIDTH = 0.8  # distance between the gleno-humeral centres / shoulder width (0.259 H)


def joint_centre_half_widths(H: float) -> tuple[float, float]:
    """Half the distance (m) between the hip-joint centres and between the shoulder centres of a subject of
    stature ``H``: Winter's hip and shoulder widths times the joint centres' share of them."""
    return (0.5 * HIP_CENTRES_OF_HIP_WIDTH * STATURE_FRACTIONS["hip_width"] * H,
            0.5 * SHOULDER_CENTRES_OF_SHOULDER_WIDTH * STATURE_FRACTIONS["shoulder_width"] * H)


# Trunk subsegment lengths (mm) of de Leva's (1996) Table 1 reference subjects, used only as
# proportions to split the hip-to-shoulder length into lower / middle / upper trunk.
TRUNK_SPLIT_MM = {
    "male": {"lower_trunk": 145.7, "middle_trunk": 215.5, "upper_trunk": 170.7},
    "female": {"lower_trunk": 181.5, "middle_trunk": 205.3, "upper_trunk": 142.5},
}

HAND_MET3_FRACTION = 0.5  # wrist-to-MET3 length as a fraction of Winter's wrist-to-fingertip hand length (assumed)


class SegmentLengths:
    """Segment lengths (m) of a subject of stature H, from Winter's stature fractions.

    Shared by the presets, so every model of the same subject has the same bones.
    """

    def __init__(self, H: float, sex: str):
        f = STATURE_FRACTIONS
        self.stature = H
        self.ankle_height = f["ankle_height"] * H
        self.shank = (f["knee_height"] - f["ankle_height"]) * H
        self.thigh = (f["hip_height"] - f["knee_height"]) * H
        self.trunk = (f["shoulder_height"] - f["hip_height"]) * H  # hip centre to shoulder (SUPR level)
        split = TRUNK_SPLIT_MM[sex]
        total = sum(split.values())
        self.lower_trunk = self.trunk * split["lower_trunk"] / total
        self.middle_trunk = self.trunk * split["middle_trunk"] / total
        self.upper_trunk = self.trunk * split["upper_trunk"] / total
        self.head = (1.0 - f["chin_height"]) * H  # vertex to mid-gonion, gonion taken at chin height
        self.above_shoulder = (1.0 - f["shoulder_height"]) * H
        self.upper_arm = f["upper_arm"] * H
        self.forearm = f["forearm"] * H
        self.hand = HAND_MET3_FRACTION * f["hand"] * H  # wrist to MET3 (the grip)
        self.foot = f["foot_length"] * H


_SEGMENT_KEYS = {
    "head": "Head",
    "trunk": "Trunk",
    "upper_trunk": "Upper trunk",
    "middle_trunk": "Middle trunk",
    "lower_trunk": "Lower trunk",
    "upper_arm": "Upper arm",
    "forearm": "Forearm",
    "hand": "Hand",
    "thigh": "Thigh",
    "shank": "Shank",
    "foot": "Foot",
}


@dataclass(frozen=True)
class SegmentParameters:
    """One row of de Leva's Table 4 (fractions)."""

    name: str
    endpoints: str
    mass: float  # fraction of body mass
    com: float  # COM distance from the first endpoint, fraction of segment length
    r_sagittal: float  # radius of gyration about the antero-posterior axis / length
    r_transverse: float  # ... about the medio-lateral axis / length
    r_longitudinal: float  # ... about the long axis / length


@lru_cache(maxsize=2)
def de_leva_table(sex: str) -> dict[str, SegmentParameters]:
    """de Leva (1996) Table 4 rows for ``sex`` ('male' or 'female'), keyed by snake_case segment."""
    if sex not in ("male", "female"):
        raise ValueError(f"sex must be 'male' or 'female', got {sex!r}")
    text = resources.files("motionspec.data").joinpath(f"anthropometry/de_leva_1996_{sex}.tsv").read_text()
    rows = {}
    reader = csv.reader(text.replace("\r", "").splitlines(), delimiter="\t")
    next(reader)
    for row in reader:
        if not row or not row[0].strip():
            continue
        name, endpoints, *values = (cell.strip() for cell in row)
        mass, com, r_sag, r_trans, r_long = (float(v) for v in values)
        rows[name] = SegmentParameters(name, endpoints, mass, com, r_sag, r_trans, r_long)
    return {key: rows[label] for key, label in _SEGMENT_KEYS.items()}


@dataclass(frozen=True)
class TorqueCapacity:
    """Peak isometric torque (N m) in the two directions of one sagittal DOF."""

    extension: float
    flexion: float


@lru_cache(maxsize=1)
def _gymnast_rows() -> dict[tuple[str, str], float]:
    text = resources.files("motionspec.data").joinpath("strength/millard2016_gymnast_wholebody.csv").read_text()
    lines = [line for line in text.splitlines() if line and not line.startswith("#")]
    reader = csv.DictReader(lines)
    return {(r["joint"], r["direction"]): float(r["maxIsometricTorque_Nm"]) for r in reader}


GYMNAST_MASS_KG = 69.6
GYMNAST_STATURE_M = 1.732


def peak_isometric_torque(joint: str, mass: float, stature: float) -> TorqueCapacity:
    """Millard's gymnast peak torques for ``joint`` scaled by (m h) / (m_ref h_ref)."""
    return TorqueCapacity(gymnast_torque(joint, "extension", mass, stature),
                          gymnast_torque(joint, "flexion", mass, stature))


def gymnast_torque(joint: str, direction: str, mass: float, stature: float) -> float:
    """One row of Millard's gymnast set (``joint``, ``direction``: e.g. 'shoulder', 'internal_rotation'), N m,
    scaled by (m h) / (m_ref h_ref)."""
    scale = (mass * stature) / (GYMNAST_MASS_KG * GYMNAST_STATURE_M)
    return _gymnast_rows()[(joint, direction)] * scale
