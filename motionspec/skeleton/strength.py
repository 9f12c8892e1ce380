"""Dynamic joint strength: the largest torque a joint produces as a smooth function of angle and speed.

Paper 001 bounds every joint torque by its dynamic strength, τ^L(q, q̇, z) ≤ τ ≤ τ^U(q, q̇, z), z the
strength percentile as a z-score (eq. 11).  Each direction of a joint (flexion, extension) has a surface

    S(θ, ω, z) = P(z) · A(θ) · V(ω),

* P(z) = P̄ (1 + z · cv), the peak isometric torque at the subject's z-score z
  (``skeleton.subject.strength_z``), with cv its coefficient of variation across subjects;
* A(θ) ∈ (0, 1], the torque–angle factor, θ in Anderson et al.'s convention (flexion and
  dorsiflexion positive, 0 at the anatomical neutral posture);
* V(ω) ∈ (0, 1], the torque–velocity factor of the concentric speed ω (rad/s, > 0 when the muscles
  that produce this direction shorten): a Hill hyperbola (1 − ω/ω_max) / (1 + ω/(k ω_max)) through
  V(ω_max / 2) = the published value.  Eccentric strength is taken as isometric (V = 1): lower than
  measured (1.1–1.4 × isometric), so the constraint errs on the safe side.

Sources (docs/max_lift.md, "Dynamic strength"): hip, knee and ankle from Anderson, Madigan & Nussbaum
(2007), Table 3 (P̄ = C1 m g h, its SD, A(θ) = cos(C2 (θ − C3))); ω_max and V(ω_max / 2) of every joint,
and P̄ of the joints and motions Anderson did not measure (lumbar, shoulder, elbow; in 3D also shoulder
rotation, pronation and the wrist), from Millard et al.'s whole-body set, scaled by m h as the presets'
effort limits are; those joints' A(θ) is 1 (their angle curves are not mapped onto the presets'
conventions yet) and their cv is the mean of Anderson's.  Which preset DOF takes which surface, and with
which sign: the presets (docs/presets.md, docs/max_lift.md).  Anderson's own torque–velocity curve (C4–C6) is not used: it is not C¹ at ω = 0 and
its ankle-extension branch never reaches zero (RBDL's Millard2016TorqueMuscle notes both).

Every factor is C∞ (smooth floors instead of max(·, 0)), so IPOPT's exact second derivatives exist
everywhere: A(θ) ≥ ``floor``, V(ω) ≥ ``floor`` and the eccentric side joins the concentric one
smoothly within ``EPS_OMEGA``.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from motionspec.dynamics.algebra import Ops, Scalar

GRAVITY = 9.81  # Anderson et al. normalized by m * 9.81 * h (RBDL's reading of their Table 3)
EPS_OMEGA = 0.05  # rad/s: width of the smooth join between eccentric (V = 1) and concentric speeds
EPS_SHAPE = 0.02  # width of the smooth floors of A and V
ANDERSON_JOINTS = ("hip", "knee", "ankle")


@dataclass(frozen=True)
class StrengthSurface:
    """One direction of one joint: S(θ, ω, z) = P(z) A(θ) V(ω) (module docstring), SI units."""

    joint: str
    direction: str  # "flexion" | "extension" (ankle: dorsi- | plantarflexion)
    peak: float  # N m at z = 0, for the model's joint (both sides when the preset lumps them)
    cv: float  # coefficient of variation of the peak across subjects
    omega_max: float  # rad/s: concentric speed at which the torque vanishes
    tv_half: float  # V(omega_max / 2)
    shape: float | None = None  # C2 (1/rad) of A(θ) = cos(C2 (θ − C3)); None: A = 1
    peak_angle: float = 0.0  # C3 (rad)
    source: str = ""
    floor: float = 0.05  # A and V never fall below this fraction (keeps the surface positive and smooth)
    z: float = 0.0  # the subject's strength percentile (z-score)

    @property
    def strongest(self) -> float:
        """P(z) = P̄ (1 + z cv) (N m): the subject's peak isometric torque."""
        return self.peak * (1.0 + self.z * self.cv)

    def angle_factor(self, theta: Scalar, ops: Ops) -> Scalar:
        """A(θ): Anderson's cos(C2 (θ − C3)) with a smooth floor, or 1 without an angle curve."""
        if self.shape is None:
            return 1.0
        return smooth_floor(ops.cos(self.shape * (theta - self.peak_angle)), self.floor, ops)

    def velocity_factor(self, omega: Scalar, ops: Ops) -> Scalar:
        """V(ω) for the concentric speed ω: 1 when eccentric, the Hill hyperbola when concentric."""
        k = self.tv_half / (1.0 - 2.0 * self.tv_half)
        speed = 0.5 * (omega + ops.sqrt(omega * omega + EPS_OMEGA**2))  # smooth max(ω, 0)
        hill = (1.0 - speed / self.omega_max) / (1.0 + speed / (k * self.omega_max))
        return smooth_floor(hill, self.floor, ops)

    def value(self, theta: Scalar, omega: Scalar, ops: Ops) -> Scalar:
        """S(θ, ω, z) in N m (numbers or expressions of the backend ``ops``)."""
        return self.strongest * self.angle_factor(theta, ops) * self.velocity_factor(omega, ops)


@dataclass(frozen=True)
class JointStrength:
    """A DOF's two surfaces and how its coordinate maps onto Anderson's convention.

    The preset declares the DOF's sign: θ = ``sign`` (q − ``offset``) is flexion-positive; a positive
    generalized force τ (in the DOF's own sign) is flexion when ``sign`` is +1.  So
    −S_extension(θ, −θ̇) ≤ sign · τ ≤ S_flexion(θ, θ̇).  For a DOF that is not a flexion (a rotation,
    pronation, a deviation: ``dof_strength``'s ``directions``) ``flexion`` is the surface of the direction
    θ > 0 names and ``extension`` that of the opposite one.
    """

    flexion: StrengthSurface
    extension: StrengthSurface
    sign: float = 1.0
    offset: float = 0.0

    @property
    def strongest(self) -> float:
        """The larger of the two directions' peak torques (N m): the scale of the constraint rows."""
        return max(self.flexion.strongest, self.extension.strongest)

    def bounds(self, q: Scalar, qd: Scalar, ops: Ops) -> tuple[Scalar, Scalar]:
        """(lower, upper) of τ at (q, q̇): τ^L and τ^U of eq. 11, in the DOF's own sign."""
        theta = self.sign * (q - self.offset)
        omega = self.sign * qd  # flexion speed
        flex = self.flexion.value(theta, omega, ops)
        ext = self.extension.value(theta, -omega, ops)
        return (-ext, flex) if self.sign > 0 else (-flex, ext)


def smooth_floor(x: Scalar, floor: float, ops: Ops) -> Scalar:
    """A C∞ max(x, floor): floor + softplus-like ½((x − floor) + √((x − floor)² + ε²))."""
    d = x - floor
    return floor + 0.5 * (d + ops.sqrt(d * d + EPS_SHAPE**2))


@lru_cache(maxsize=None)
def _table(name: str) -> dict[tuple[str, str, str, str], dict[str, float]]:
    text = resources.files("motionspec.data").joinpath(f"strength/{name}").read_text(encoding="utf-8")
    rows = csv.DictReader(line for line in text.splitlines() if line and not line.startswith("#"))
    out = {}
    for row in rows:
        key = (row.pop("joint"), row.pop("direction"), row.pop("sex"), row.pop("age_group"))
        out[key] = {k: float(v) for k, v in row.items()}
    return out


@lru_cache(maxsize=None)
def _millard() -> dict[tuple[str, str], dict[str, float]]:
    text = resources.files("motionspec.data").joinpath("strength/millard2016_gymnast_wholebody.csv").read_text()
    rows = csv.DictReader(line for line in text.splitlines() if line and not line.startswith("#"))
    return {(r.pop("joint"), r.pop("direction")): {k: float(v) for k, v in r.items()} for r in rows}


def anderson_coefficients(joint: str, direction: str, sex: str, age_group: str = "18-25"
                          ) -> tuple[dict[str, float], dict[str, float]]:
    """(means, standard deviations) of Anderson et al.'s Table 3 coefficients C1..C6, B1, k1, B2, k2."""
    key = (joint, direction, sex, age_group)
    return _table("anderson2007_table3_mean.csv")[key], _table("anderson2007_table3_std.csv")[key]


def mean_cv(age_group: str = "18-25") -> float:
    """Mean coefficient of variation of Anderson's peak torques (C1) over joints, directions and sexes."""
    means, sds = _table("anderson2007_table3_mean.csv"), _table("anderson2007_table3_std.csv")
    ratios = [sds[k]["C1"] / means[k]["C1"] for k in means if k[3] == age_group]
    return sum(ratios) / len(ratios)


def joint_surface(joint: str, direction: str, *, mass: float, stature: float, sex: str, z: float = 0.0,
                  count: int = 1, age_group: str = "18-25") -> StrengthSurface:
    """The surface of one joint direction for a subject at strength percentile ``z`` (``count``: lumped
    limbs, e.g. 2 for both arms)."""
    from motionspec.skeleton.anthropometry import GYMNAST_MASS_KG, GYMNAST_STATURE_M

    millard = _millard()[(joint, direction)]
    speed = dict(omega_max=millard["maxAngularVelocity_rad_s"], tv_half=millard["tvAtHalfMaxConcentricVelocity"])
    if joint in ANDERSON_JOINTS:
        mean, sd = anderson_coefficients(joint, direction, sex, age_group)
        return StrengthSurface(joint, direction, count * mean["C1"] * mass * GRAVITY * stature, sd["C1"] / mean["C1"],
                               shape=mean["C2"], peak_angle=mean["C3"], source=f"Anderson et al. 2007, {sex} "
                               f"{age_group}; speed: Millard et al.", z=z, **speed)
    scale = (mass * stature) / (GYMNAST_MASS_KG * GYMNAST_STATURE_M)
    return StrengthSurface(joint, direction, count * millard["maxIsometricTorque_Nm"] * scale, mean_cv(age_group),
                           source="Millard et al. (gymnast set, scaled by m h); cv: Anderson et al.'s mean", z=z,
                           **speed)


def dof_strength(joint: str, *, mass: float, stature: float, sex: str, z: float = 0.0, count: int = 1,
                 sign: float = 1.0, offset: float = 0.0,
                 directions: tuple[str, str] = ("flexion", "extension")) -> JointStrength:
    """Both directions of ``joint`` for a DOF whose flexion-positive angle is sign (q − offset).

    ``directions`` names the (positive, negative) rows of the tables: ("flexion", "extension") by default;
    a DOF that is not a flexion takes Millard's pair of its motion, e.g. ("internal_rotation",
    "external_rotation") of the shoulder, whose positive surface then stands in ``JointStrength.flexion``."""
    positive, negative = (joint_surface(joint, d, mass=mass, stature=stature, sex=sex, z=z, count=count)
                          for d in directions)
    return JointStrength(positive, negative, sign, offset)


def surface_summary(surface: StrengthSurface) -> str:
    """One line for docs and reports: peak, angle of the peak and speed at which it vanishes."""
    angle = f", peak at {math.degrees(surface.peak_angle):.0f} deg" if surface.shape is not None else ""
    return (f"{surface.joint} {surface.direction}: {surface.strongest:.0f} N m (cv {surface.cv:.2f}){angle}, "
            f"0 at {surface.omega_max:.1f} rad/s; {surface.source}")
