"""The task spec language, v1: pydantic models of pure data (no Pyomo, no solver).

Everything is SI inside; quantity fields accept strings with units
('10 deg', '175 cm').  Unknown keys are errors everywhere.  Cost and constraint
entries are validated against the parameter model of the plugin they name —
see ``motionspec.spec.terms``, which builds the concrete ``TaskSpec`` for the
plugins a spec uses.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Annotated, Any, ClassVar, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    field_validator,
    model_validator,
)

from motionspec.skeleton.subject import Subject
from motionspec.units import Angle, AngularAcceleration, Frequency, Length, Mass, SpecPath, Time, Velocity

NAME_PATTERN = r"^[A-Za-z_][A-Za-z0-9_\-]*$"


class Strict(BaseModel):
    """Base of every spec model: unknown keys are errors, fields are documented."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True, allow_inf_nan=False, defer_build=True)


# --------------------------------------------------------------------------- skeleton
Vec3Length = tuple[Length, Length, Length]


class InertiaSpec(Strict):
    """Inertia tensor about the body's centre of mass, body-frame components (kg m^2)."""

    ixx: float = Field(0.0, ge=0)
    iyy: float = Field(0.0, ge=0)
    izz: float = Field(0.0, ge=0)
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def matrix(self) -> tuple[tuple[float, float, float], ...]:
        return ((self.ixx, self.ixy, self.ixz), (self.ixy, self.iyy, self.iyz), (self.ixz, self.iyz, self.izz))


class BodySpec(Strict):
    """A rigid segment of an inline tree (body frame: origin at its parent joint)."""

    name: str = Field(pattern=NAME_PATTERN)
    mass: Mass = Field(ge=0, description="Segment mass (kg); 0 for a virtual body of a floating-base chain.")
    com: Vec3Length = Field((0.0, 0.0, 0.0), description="Centre of mass in the body frame (m).")
    inertia: InertiaSpec = Field(default_factory=InertiaSpec)


class OriginSpec(Strict):
    """Joint placement in the parent body frame: translation, then URDF roll-pitch-yaw."""

    xyz: Vec3Length = (0.0, 0.0, 0.0)
    rpy: tuple[Angle, Angle, Angle] = (0.0, 0.0, 0.0)


class DHSpec(Strict):
    """Modified (Craig / Khalil-Kleinfinger) Denavit-Hartenberg row: T = Rx(alpha) Tx(a) Rz(theta) Tz(d).

    The joint moves about (revolute) or along (prismatic) the resulting local z axis.
    """

    a: Length = 0.0
    alpha: Angle = 0.0
    d: Length = 0.0
    theta: Angle = 0.0


class JointSpec(Strict):
    """One DOF of an inline tree: child frame = parent frame * placement * motion about/along ``axis``."""

    name: str = Field(pattern=NAME_PATTERN, description="DOF name, used everywhere else in the spec.")
    type: Literal["revolute", "prismatic"]
    parent: str = Field(description="Parent body name, or 'world' for the root.")
    child: str
    origin: OriginSpec | None = Field(None, description="Placement by translation + rpy (exclusive with dh).")
    dh: DHSpec | None = Field(None, description="Placement by a modified DH row (exclusive with origin).")
    axis: tuple[float, float, float] = Field((0.0, 0.0, 1.0), description="Unit axis in the joint frame.")
    limits: tuple[Any, Any] | None = Field(
        None, description="[lower, upper] of q: angles for revolute ('-30 deg'), lengths for prismatic joints."
    )
    effort_limits: tuple[float, float] | None = Field(None, description="[lower, upper] generalized force (N m or N).")
    actuated: bool = Field(True, description="False for floating-base DOFs (their force is the ground's residual).")

    @field_validator("axis")
    @classmethod
    def _unit_axis(cls, axis: tuple[float, float, float]) -> tuple[float, float, float]:
        norm = math.sqrt(sum(a * a for a in axis))
        if norm == 0:
            raise ValueError("axis must be a non-zero vector")
        return tuple(a / norm for a in axis)  # type: ignore[return-value]

    @field_validator("limits")
    @classmethod
    def _limits_in_si(cls, limits: tuple[Any, Any] | None, info) -> tuple[float, float] | None:
        if limits is None:
            return None
        from motionspec.units import to_si

        unit = "radian" if info.data.get("type") == "revolute" else "meter"
        lo, hi = (to_si(v, unit) for v in limits)
        if lo > hi:
            raise ValueError(f"lower limit {limits[0]!r} is above upper limit {limits[1]!r}; swap them")
        return (lo, hi)

    @field_validator("effort_limits")
    @classmethod
    def _ordered_effort(cls, limits: tuple[float, float] | None) -> tuple[float, float] | None:
        if limits is not None and limits[0] > limits[1]:
            raise ValueError(f"lower effort limit {limits[0]} is above upper {limits[1]}; swap them")
        return limits

    @model_validator(mode="after")
    def _one_placement(self) -> "JointSpec":
        if self.origin is not None and self.dh is not None:
            raise ValueError("give either 'origin' or 'dh', not both")
        return self


class PointSpec(Strict):
    """A named point on a body: foot contact, grip, collision circle centre or marker."""

    name: str = Field(pattern=NAME_PATTERN)
    body: str
    position: Vec3Length
    kind: Literal["contact", "grip", "collision", "marker"] = "marker"
    radius: Length | None = Field(None, gt=0, description="Collision circle radius (m).")


class TreeSpec(Strict):
    """An inline kinematic tree (alternative to a preset)."""

    name: str = "custom"
    gravity: float = Field(9.80665, gt=0, description="Magnitude of gravity along -z (m/s^2).")
    bodies: list[BodySpec] = Field(min_length=1)
    joints: list[JointSpec] = Field(min_length=1)
    points: list[PointSpec] = Field(default_factory=list)
    mirror_pairs: list[tuple[str, str]] = Field(default_factory=list, description="(left, right) DOF pairs.")


class SkeletonSpec(Strict):
    """A preset (entry-point group ``motionspec.skeletons``) scaled to a subject, or an inline tree."""

    preset: str | None = Field(None, description="Registered preset name, e.g. 'sagittal-14dof'.")
    subject: Subject | None = Field(None, description="Required with a preset.")
    options: dict[str, Any] = Field(default_factory=dict, description="Extra parameters of the preset.")
    tree: TreeSpec | None = None

    @model_validator(mode="after")
    def _one_source(self) -> "SkeletonSpec":
        if (self.preset is None) == (self.tree is None):
            raise ValueError("give exactly one of 'preset' (with 'subject') or 'tree'")
        if self.preset is not None and self.subject is None:
            raise ValueError("a preset needs 'subject: {stature: ..., mass: ..., sex: ...}'")
        return self


# ------------------------------------------------------------------------------- load
class GripSpec(Strict):
    """How the hands hold the load."""

    point: str | tuple[str, str] = Field(
        "grip", description="Name of a skeleton point of kind 'grip'; or two, [right, left] (e.g. [grip_r, "
        "grip_l]), for a box held level between both hands: its centre midway between them (plus 'offset'), "
        "each hand carrying half its weight and inertial force.")
    orientation: Literal["level", "rigid"] = Field(
        "level",
        description="'level': the load translates with the grip point and keeps its orientation (a box held "
        "level; the model has no wrists); 'rigid': welded to the hand segment, rotating with it.",
    )
    offset: Vec3Length = Field((0.0, 0.0, 0.0), description="Load centre minus grip point (m): world axes when "
                               "level, body axes when rigid.")
    rpy: tuple[Angle, Angle, Angle] = Field((0.0, 0.0, 0.0), description="Rigid only: load frame orientation in the "
                                            "body frame.")

    @property
    def points(self) -> tuple[str, ...]:
        """The grip point names: one, or (right, left) for a load held between both hands."""
        return (self.point,) if isinstance(self.point, str) else tuple(self.point)

    @model_validator(mode="after")
    def _two_hands_level(self) -> "GripSpec":
        if len(self.points) == 2 and self.orientation != "level":
            raise ValueError("a load held between two grip points is held level ('orientation: level'); "
                             "'rigid' welds it to one body: give one grip point")
        if len(self.points) == 2 and self.points[0] == self.points[1]:
            raise ValueError(f"the two grip points must differ (both are {self.points[0]!r})")
        return self


def ordered_bounds(lower: float, upper: float, initial: float | None, unit: str) -> float:
    """The starting guess of a free value within [lower, upper] (default: the midpoint); a ValueError naming
    the unit when the bounds are reversed or the guess lies outside them."""
    if lower >= upper:
        raise ValueError(f"lower ({lower} {unit}) must be below upper ({upper} {unit})")
    if initial is None:
        return 0.5 * (lower + upper)
    if not lower <= initial <= upper:
        raise ValueError(f"initial ({initial} {unit}) must lie within [{lower}, {upper}] {unit}")
    return initial


LoadMassValue = Annotated[Mass, Field(gt=0, le=1000)]


class FreeMassBounds(Strict):
    """Bounds (and starting guess) of a load mass the optimizer chooses (e.g. the heaviest box one can lift)."""

    lower: LoadMassValue
    upper: LoadMassValue
    initial: LoadMassValue | None = Field(None, description="Starting guess; default: midpoint of the bounds.")

    @model_validator(mode="after")
    def _ordered(self) -> "FreeMassBounds":
        self.initial = ordered_bounds(self.lower, self.upper, self.initial, "kg")
        return self


class FreeMass(Strict):
    """A load mass that is a design variable: ``{free: {lower: 5 kg, upper: 60 kg, initial: 15 kg}}``."""

    free: FreeMassBounds


class LoadSpec(Strict):
    """The handled object (a box): a uniform cuboid rigidly held at the grip point."""

    name: str = Field("box", pattern=NAME_PATTERN)
    mass: Annotated[
        Annotated[LoadMassValue, Tag("fixed")] | Annotated[FreeMass, Tag("free")],
        Discriminator(lambda v: "free" if isinstance(v, (dict, FreeMass)) else "fixed"),
    ] = Field(description="Load mass (kg), e.g. '10.16 kg' (at most 1000 kg: more is a unit slip, e.g. grams); "
              "or free, a design variable: {free: {lower: 5 kg, upper: 60 kg, initial: 15 kg}} (single-phase "
              "tasks; the optimum is reported in summary.json as load_mass_kg).")
    depth: Length = Field(gt=0, le=10, description="Extent along the subject's antero-posterior axis (m, at most 10).")
    width: Length = Field(gt=0, le=10, description="Extent along the medio-lateral axis (m, at most 10).")
    height: Length = Field(gt=0, le=10, description="Vertical extent (m, at most 10).")
    grip: GripSpec = Field(default_factory=GripSpec)

    @property
    def mass_kg(self) -> float:
        """The mass (kg): the fixed value, or the starting guess of a free one."""
        return float(self.mass.free.initial) if isinstance(self.mass, FreeMass) else float(self.mass)

    @property
    def mass_bounds(self) -> tuple[float, float] | None:
        """(lower, upper) kg of a free mass; None when the mass is fixed."""
        return (self.mass.free.lower, self.mass.free.upper) if isinstance(self.mass, FreeMass) else None


# ------------------------------------------------------------------------------ phases
def _at_least_a_millisecond(seconds: float) -> float:
    """A phase time below 1 ms is a typo (1e-300 s divided by zero in the solver: exit 70)."""
    if seconds < 1e-3:
        raise ValueError(f"a phase time of {seconds:g} s is too short; it must be at least 1 ms")
    return seconds


PositiveTime = Annotated[Time, Field(gt=0), AfterValidator(_at_least_a_millisecond)]


class FreeBounds(Strict):
    """Bounds (and starting guess) of a free phase duration."""

    lower: PositiveTime
    upper: PositiveTime
    initial: PositiveTime | None = Field(None, description="Starting guess; default: midpoint of the bounds.")

    @model_validator(mode="after")
    def _ordered(self) -> "FreeBounds":
        self.initial = ordered_bounds(self.lower, self.upper, self.initial, "s")
        return self


class FreeDuration(Strict):
    """A duration the optimizer chooses within bounds (then q-dot and q-ddot scale with 1/T, 1/T^2)."""

    free: FreeBounds


Duration = Annotated[
    Annotated[PositiveTime, Tag("fixed")] | Annotated[FreeDuration, Tag("free")],
    Discriminator(lambda v: "free" if isinstance(v, (dict, FreeDuration)) else "fixed"),
]


class TranscriptionSpec(Strict):
    """How joint trajectories are parameterized: one key, a registered transcription (entry-point group
    ``motionspec.transcriptions``) mapping to its parameters, e.g. ``{bspline: {control_points: 4}}``."""

    model_config = ConfigDict(extra="allow", populate_by_name=True)

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema, handler):
        """One property per installed transcription (its ``Params``, documented like any model), exactly one."""
        from motionspec.errors import PluginError
        from motionspec.registry import transcriptions

        from pydantic import create_model

        json_schema = handler(core_schema)
        schema = handler.resolve_ref_schema(json_schema)
        fields = {}
        for entry in transcriptions.entries():
            try:
                plugin = transcriptions.get(entry.name)
            except PluginError:
                continue
            fields[entry.name] = (plugin.Params, Field(description=plugin.summary()))
        wrapper = create_model("TranscriptionChoices", **fields)  # nested models: their own $defs entries
        choices = handler.resolve_ref_schema(handler(wrapper.__pydantic_core_schema__))
        schema.update(properties=choices.get("properties", {}), additionalProperties=False, minProperties=1,
                      maxProperties=1)
        return json_schema

    @model_validator(mode="before")
    @classmethod
    def _one_registered(cls, data: Any) -> Any:
        if isinstance(data, TranscriptionSpec):
            return data
        if not isinstance(data, dict) or len(data) != 1:
            raise ValueError("choose one transcription, e.g. 'bspline: {control_points: 4}' or 'hermite7: {}'")
        ((name, params),) = data.items()
        wrapper = _transcription_wrapper(str(name))
        return dict(wrapper.model_validate({name: {} if params is None else params}))

    @classmethod
    def model_for_key(cls, key: str) -> type[BaseModel] | None:
        """The parameter model of transcription ``key`` (for error hints), None if it is not registered."""
        from motionspec.errors import PluginError
        from motionspec.registry import transcriptions

        try:
            return transcriptions.get(key).Params if key in transcriptions else None
        except PluginError:
            return None

    @property
    def name(self) -> str:
        """The selected transcription's registered name."""
        return next(iter(self.__pydantic_extra__ or {}))

    @property
    def params(self) -> BaseModel:
        """Its validated parameters (the plugin's ``Params``)."""
        return (self.__pydantic_extra__ or {})[self.name]


def _transcription_wrapper(name: str) -> type[BaseModel]:
    """A model with one field ``name`` of the plugin's ``Params`` type, so errors keep their full path."""
    from motionspec.errors import PluginError
    from motionspec.registry import transcriptions
    from motionspec.registry.suggest import did_you_mean

    if name not in transcriptions:
        hint = did_you_mean(name, transcriptions.names(), "transcription")
        raise ValueError(f"unknown transcription {name!r}; {hint}")
    try:
        plugin = transcriptions.get(name)
    except PluginError as exc:
        raise ValueError(str(exc)) from None
    return _wrapper_model(name, plugin)


@lru_cache(maxsize=64)
def _wrapper_model(name: str, plugin: type) -> type[BaseModel]:
    from pydantic import create_model

    return create_model(f"Transcription_{name}", __config__=ConfigDict(extra="forbid"),
                        **{name: (plugin.Params, Field(description=plugin.summary()))})


class TermSpec(Strict):
    """Common fields of a cost or constraint entry; ``name`` selects the plugin and its ``params``."""

    plugin_class: ClassVar[type | None] = None
    name: str
    label: str | None = Field(None, description="Distinguishes two entries of the same plugin in results.")
    enabled: bool = True

    @property
    def key(self) -> str:
        return self.label or self.name

    def plugin(self):
        """An instance of the plugin class with the validated parameters."""
        if self.plugin_class is None:
            raise TypeError(f"term {self.name!r} has no plugin class (spec not loaded through load_spec)")
        return self.plugin_class(self.params)  # type: ignore[attr-defined]


class CostSpec(TermSpec):
    weight: float = Field(1.0, ge=0, description="Weight in the phase objective.")


class ConstraintSpec(TermSpec):
    pass


Fraction = Annotated[float, Field(ge=0.0, le=1.0)]
ContactWindow = tuple[Fraction, Fraction]


class GroundContactSpec(Strict):
    """Which bodies touch the floor when, and the friction between them and it.

    Each body in contact carries its own ground reaction, found by the
    optimizer together with the motion: forces at the body's support points
    (``Foot.supports`` of the skeleton: heel and ball for a hindfoot, ball
    and toe for a forefoot), each a non-negative combination of the friction
    pyramid's edges, so the force pushes, stays within friction and has its
    centre of pressure inside that body's support; the bodies' wrenches add
    up to what the motion needs and the support points stay on the floor.
    See docs/lift.md, "Contact".
    """

    bodies: dict[str, Literal["always"] | ContactWindow | list[ContactWindow]] = Field(
        min_length=1,
        description="Contact body -> when it touches the floor: 'always', a normalized-time window [s0, s1] "
        "(both ends included), or a list of windows. Only the bodies of the skeleton's feet (roles.feet) qualify.",
    )
    friction: float = Field(0.5, gt=0.0, le=2.0, description="Coefficient of static friction mu: |F_t| <= mu F_n "
                            "(a pyramid in 3D). 0.5 is a conservative shoe-on-floor value.")
    margin: Length = Field(0.0, ge=0, description="At the nodes each centre of pressure stays this far inside its "
                           "support (m): a safety band for what the transcription does between the nodes (like "
                           "zmp_in_support's margin, paper 000 eq. 14). The result samples are judged without it.")
    between_nodes: bool = Field(False, description="Also require, between the nodes (their midpoints and the B-spline's knots) wherever a single "
                                "foot is on the floor, that the whole reaction pushes, within friction and inside that "
                                "foot (dynamics evaluated there): stricter between the nodes, a somewhat larger NLP.")
    friction_margin: float = Field(0.0, ge=0.0, lt=1.0, description="The NLP's contact forces (at the nodes and "
                                   "the between_nodes rows) stay within (1 - friction_margin) mu: a safety band for "
                                   "what the motion does between them, like margin for the centre of pressure. The "
                                   "result samples are judged with mu itself.")
    tolerance: Length = Field(0.004, gt=0, description="A body in contact keeps its support points within this "
                              "height of the floor (m); twice foot_contact's default band, so the two never "
                              "coincide where both hold a point.")
    no_slip: Velocity | None = Field(None, gt=0, le=1, description="Loaded contact does not slide: wherever a "
                                     "body is in contact (its nodes in contact, and the midpoints between two of "
                                     "them) each independent velocity component of its support points (the vertical "
                                     "one of each point, the horizontal one of one point per foot) stays within "
                                     "plus or minus this speed (m/s); 1 cm/s is a fifth of the plausibility "
                                     "report's slide threshold. Default: not held (the support points stay only on the "
                                     "floor and foot_contact's targets at theirs, node by node). Sagittal models only.")

    @model_validator(mode="before")
    @classmethod
    def _from_list(cls, value: Any) -> Any:
        if isinstance(value, (list, tuple)):
            return {"bodies": {str(b): "always" for b in value}}
        if isinstance(value, dict) and "bodies" not in value:
            raise ValueError(
                "ground_contact needs 'bodies:' (it no longer takes shares of the ground reaction: each body's "
                "force is found by the optimizer). Write when each body touches the floor, e.g. "
                "'ground_contact: {bodies: {hindfoot_r: always, forefoot_r: [0, 0.6]}, friction: 0.5}', or a list "
                "of the bodies in contact for the whole phase")
        return value

    def windows(self) -> dict[str, list[tuple[float, float]]]:
        """Each body's contact windows as a list of (s0, s1)."""
        out = {}
        for body, when in self.bodies.items():
            if when == "always":
                out[body] = [(0.0, 1.0)]
            elif isinstance(when, tuple):
                out[body] = [(float(when[0]), float(when[1]))]
            else:
                out[body] = [(float(a), float(b)) for a, b in when]
        return out

    @field_validator("bodies")
    @classmethod
    def _ordered_windows(cls, bodies: dict) -> dict:
        for body, when in bodies.items():
            for window in ([when] if isinstance(when, tuple) else when if isinstance(when, list) else []):
                if window[0] > window[1]:
                    raise ValueError(f"contact window of {body!r} ends before it starts: {list(window)}")
        return bodies


class WeightedSum(Strict):
    """Multi-objective weighted sum: sum_i w_i N(J_i) (paper 002, eqs. 5-6; Marler & Arora)."""

    terms: dict[str, Annotated[float, Field(ge=0)]] = Field(
        min_length=1, description="Cost term (its label or name) -> weight w_i; unlisted terms get weight 0.")
    normalize: Literal["none", "initial_guess", "anchor"] | dict[str, Annotated[float, Field(gt=0)]] = Field(
        "none",
        description="'anchor': N(J_i) = (J_i - J_i^min) / (J_i^max - J_i^min) with J_i^min its single-objective "
        "optimum and J_i^max its value at the other terms' optima (eq. 6; the anchors are solved first); "
        "'initial_guess': J_i / J_i(x0); a mapping: J_i / scale_i with fixed scales; 'none'.",
    )


class ObjectiveSpec(Strict):
    """How the phase's cost terms combine: sum of weight_i * J_i / scale_i."""

    normalize: Literal["none", "initial_guess"] = Field(
        "none",
        description="'initial_guess': scale_i = J_i at the initial guess, so every term starts at magnitude 1 "
        "and the weights alone set their balance (paper 000 chooses c_e, c_d so both terms of eq. 22 have the "
        "same magnitude); 'none': scale_i = 1.",
    )
    weighted_sum: WeightedSum | None = Field(None, description="Weights and normalization of a multi-objective "
                                             "combination; overrides the cost entries' weights.")

    def normalization(self) -> "str | dict[str, float]":
        return self.weighted_sum.normalize if self.weighted_sum is not None else self.normalize


class PhaseSpec(Strict):
    """One subtask: an optimal control problem over its own time interval."""

    description: str = ""
    duration: Duration = Field(description="Fixed ('1.2 s') or free: {free: {lower, upper, initial}}.")
    transcription: TranscriptionSpec = Field(description="How joint trajectories are parameterized.")
    nodes: int = Field(40, ge=2, le=5000, description="Evaluation nodes (constraints and quadrature).")
    ground_contact: GroundContactSpec | None = Field(
        None,
        description="Bodies in contact with the floor, when, and the friction coefficient (see GroundContactSpec); "
        "a list of bodies means all of them for the whole phase. Without it a floating-base model gets no ground "
        "reaction (its base residual is reported, not applied).",
    )
    costs: list[CostSpec] = Field(default_factory=list)
    objective: ObjectiveSpec = Field(default_factory=ObjectiveSpec)
    constraints: list[ConstraintSpec] = Field(default_factory=list)

    reference: dict[str, float | int | str] = Field(
        default_factory=dict,
        description="Published values to compare with, shown next to ours in summary.json "
        "(e.g. design_variables, constraints, cpu_time_s, source).",
    )


# ------------------------------------------------------------------------------- graph
END_PATTERN = r"^[A-Za-z_][A-Za-z0-9_\-]*\.(start|end)$"


class EdgeSpec(Strict):
    """The boundary state of one phase end imposed on another phase end (the target is solved after the source).

    'continuity': q and q-dot equal; 'mirror': equal with left and right legs swapped (the next gait step);
    'auto': mirror exactly when the source end belongs to a mirrored repeat of a gait step in the timeline.
    A self-edge (``from: step.end, to: step.start``) joins a phase to itself: a gait step that repeats on itself
    (paper 000, eqs. 19-21); its 'auto' type follows the timeline entry's ``mirror``.
    """

    source: str = Field(alias="from", pattern=END_PATTERN, description="'<phase>.start' or '<phase>.end'.")
    target: str = Field(alias="to", pattern=END_PATTERN)
    type: Literal["auto", "continuity", "mirror"] = "auto"
    shift: list[str] = Field(default_factory=list, description="DOFs whose positions may differ by a constant, e.g. "
                             "[pelvis_tx] when the two phases are solved in different horizontal frames, or the "
                             "step a repeated gait cycle advances; their velocities still match and the stitcher "
                             "aligns the positions.")
    acceleration: bool | None = Field(None, description="Also match q-ddot (within qdd_tolerance); default: yes for "
                                      "a self-edge (eq. 21), no between two phases (sequential strategy; the "
                                      "simultaneous strategy always matches it).")
    qdd_tolerance: AngularAcceleration | None = Field(
        None, ge=0, description="Allowed q-ddot mismatch (rad/s^2, m/s^2); default 1e-3 between phases, 0.05 for a "
        "self-edge (eq. 21's epsilon).")

    @property
    def phases(self) -> tuple[str, str]:
        return (self.source.rsplit(".", 1)[0], self.target.rsplit(".", 1)[0])


class TimelineEntry(Strict):
    """One slot of the stitched motion: a phase, possibly repeated (carry steps).

    A repeated phase is joined to itself by the graph: each repeat starts where the previous one ended
    (mirrored with ``mirror: true``), advancing along the skeleton's walking DOF — the same as a self-edge
    ``{from: <phase>.end, to: <phase>.start}``, which may be given instead to set its shift or tolerance.
    """

    phase: str
    repeat: int = Field(1, ge=1, le=100)
    mirror: bool = Field(False, description="The odd repeats are this phase with left and right swapped (a "
                         "walking step: the next one swings the other leg); its end joins its mirrored start.")


class SolveSpec(Strict):
    """How a phase graph is solved."""

    strategy: Literal["auto", "sequential", "simultaneous"] = Field(
        "auto",
        description="'simultaneous': all phases in one NLP, edges as constraints with q, q-dot, q-ddot and the "
        "feet's ground reactions continuous at every seam; 'sequential': phases one by one in dependency order, "
        "each edge imposing the source's solved boundary state (the paper's subtask method: faster, but the "
        "seams jump in acceleration and torque, and a phase may be unable to reach the state another chose); "
        "'auto' (default): simultaneous when edges join different phases, unless a phase uses anchor "
        "normalization; sequential otherwise (one phase, or phases joined only to themselves).",
    )

    def resolved(self, task) -> str:
        """The strategy 'auto' stands for in ``task`` (see ``strategy``)."""
        if self.strategy != "auto":
            return self.strategy
        between = any(e.phases[0] != e.phases[1] for e in task.graph.edges)
        anchors = any(task.objective_of(name).normalization() == "anchor" for name in task.phases)
        return "simultaneous" if between and not anchors else "sequential"


class SampleSpec(Strict):
    """Sampled cases: ``n`` points, random or Latin-hypercube, each key uniform in its range."""

    n: int = Field(ge=1, le=100_000, description="Number of sampled cases.")
    method: Literal["random", "lhs"] = Field(
        "lhs", description="'lhs' (default): a Latin hypercube (scipy.stats.qmc.LatinHypercube), each key's range "
        "cut into n strata with one case in each; 'random': independent uniform draws.")
    seed: int = Field(0, ge=0, description="Seed of the draws: the same seed gives the same cases.")
    ranges: dict[str, list[float | str]] = Field(
        description="Spec key (dotted path, as for --set) -> [low, high], numbers (SI) or with units "
        "('[5 kg, 25 kg]', '[60 cm, 140 cm]'); the cases carry the values in SI.")

    @field_validator("ranges")
    @classmethod
    def _bounds(cls, v: dict[str, list]) -> dict[str, list]:
        if not v:
            raise ValueError("name at least one key and its range, e.g. load.mass: [5 kg, 25 kg]")
        for key, bounds in v.items():
            if len(bounds) != 2:
                raise ValueError(f"{key}: give [low, high], got {len(bounds)} value(s)")
            low, high = (si_value(b) for b in bounds)
            if not low < high:
                raise ValueError(f"{key}: the range [{bounds[0]}, {bounds[1]}] is empty; write [low, high] with low < high")
        return v

    def si_ranges(self) -> dict[str, tuple[float, float]]:
        """key -> (low, high) in SI units."""
        return {k: (si_value(b[0]), si_value(b[1])) for k, b in self.ranges.items()}


def si_value(value: float | str) -> float:
    """A number (taken as SI) or '<number> <unit>' in SI base units (cm -> m, deg -> rad, g -> kg)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} is not a finite number")
        return float(value)
    from motionspec.units import registry

    try:
        quantity = registry().Quantity(str(value).strip()).to_base_units()
    except Exception:  # noqa: BLE001 - pint raises assorted errors on garbage
        raise ValueError(f"cannot read {value!r} as a number with a unit, e.g. '5 kg' or '60 cm'") from None
    magnitude = float(quantity.magnitude)
    if not math.isfinite(magnitude):
        raise ValueError(f"{value!r} is not a finite number")
    return magnitude


class PopulationSpec(Strict):
    """Subjects of a workforce (stature, mass and sex from a survey; docs/studies.md, "Population"): a grid of
    stature percentiles per sex, or a random sample of subjects."""

    source: Literal["ansur2"] = Field(
        "ansur2", description="The survey: 'ansur2', US Army ANSUR II (2012), stature and ln(mass) bivariate "
        "normal per sex (data/anthropometry/ansur2_2012_stature_mass.csv).")
    sexes: list[Literal["female", "male"]] = Field(["female", "male"], min_length=1,
                                                   description="The sexes of the workforce.")
    percentiles: list[float] | None = Field(
        None, description="Stature percentiles (0 < p < 100): a subject per sex and percentile, with the mass "
        "set by 'mass'.")
    mass: Literal["conditional", "same"] = Field(
        "conditional", description="With percentiles: 'conditional' (default), the median mass of people of that "
        "stature (regression of ln mass on stature); 'same': the same percentile of mass.")
    sample: int | None = Field(None, ge=1, le=100_000, description="Random subjects (instead of percentiles), "
                               "split between the sexes by 'shares'.")
    seed: int = Field(0, ge=0, description="Seed of the sample.")
    method: Literal["random", "lhs"] = Field("random", description="How the sample is drawn: 'random' or 'lhs' "
                                             "(a Latin hypercube in the stature and the mass given stature).")
    shares: dict[Literal["female", "male"], float] | None = Field(
        None, description="Share of each sex in the sample (e.g. {female: 0.3, male: 0.7}); equal by default.")

    @model_validator(mode="after")
    def _one_kind(self):
        if (self.percentiles is None) == (self.sample is None):
            raise ValueError("give either 'percentiles' (e.g. [5, 50, 95]) or 'sample' (a number of random subjects)")
        if self.percentiles is not None and not all(0 < p < 100 for p in self.percentiles):
            raise ValueError("percentiles must lie strictly between 0 and 100")
        if self.shares is not None and (any(v < 0 for v in self.shares.values()) or
                                        not sum(self.shares.get(s, 0.0) for s in self.sexes) > 0):
            raise ValueError("shares must be non-negative and give the listed sexes a positive total")
        return self

    def count(self) -> int:
        return self.sample if self.sample is not None else len(self.sexes) * len(self.percentiles or [])


class SweepSpec(Strict):
    """Cases of ``motionspec sweep`` written in the spec; options on the command line add to or replace them."""

    set_: dict[str, str | float | list[float]] = Field(
        default_factory=dict, alias="set",
        description="Spec key (dotted path, as for --set) -> 'start:step:stop' (inclusive), a list of values, or "
        "one fixed value. The cases are the cartesian product of the swept keys.")
    couple: dict[str, str] = Field(
        default_factory=dict,
        description="Key next to a swept one -> arithmetic expression of the swept names (e.g. load_jerk: "
        "1-effort, for weights that sum to one), or a full dotted key -> expression (load.mass: 0.2 * "
        "skeleton.subject.mass); the names are the last parts of the swept, sampled and population keys, or "
        "their full dotted keys.")
    samples: SampleSpec | None = Field(None, description="Random or Latin-hypercube samples; with 'set' and "
                                       "'population' the cases are the product of the three.")
    population: PopulationSpec | None = Field(None, description="Subjects from a survey: sets skeleton.subject."
                                              "{stature, mass, sex} and records the percentiles in the table.")
    workers: int = Field(0, ge=0, description="Worker processes; 0: the CPU count.")
    multistart: int = Field(1, ge=1, le=100, description="Starts per case: the first from the usual initial "
                            "guess, the others from it perturbed (the joint angles' control points by up to 10 % of each "
                            "joint's range, a free duration or load mass by 10 % of its bounds' range; seeded); the best converged start is kept and the table says which won ('start').")
    measured: list[SpecPath] = Field(
        default_factory=list, description="Measured joint-angle CSVs (relative to the spec); every case is "
        "compared with them and the one with the lowest RMSE is reported.")

    @field_validator("set_")
    @classmethod
    def _ranges(cls, v: dict[str, Any]) -> dict[str, Any]:
        from motionspec.spec.ranges import range_count

        for key, value in v.items():
            if isinstance(value, str) and ":" in value:
                try:
                    range_count(value)  # the syntax, without building the values (a typo may mean 10^7)
                except ValueError as exc:
                    raise ValueError(f"{key}: {exc}; write start:step:stop, e.g. 0:0.1:1") from None
        return v

    def set_options(self) -> list[str]:
        """The ``set`` entries as ``KEY=VALUE`` strings (what ``--set`` takes)."""
        out = []
        for key, value in self.set_.items():
            text = ",".join(repr(float(v)) for v in value) if isinstance(value, list) else str(value)
            out.append(f"{key}={text}")
        return out

    def couple_options(self) -> list[str]:
        return [f"{key}={expr}" for key, expr in self.couple.items()]


class GraphSpec(Strict):
    """How phases connect (edges) and in which order they are stitched (timeline)."""

    edges: list[EdgeSpec] = Field(default_factory=list)
    timeline: list[TimelineEntry] = Field(default_factory=list, description="Order in which phases are stitched "
                                          "into one motion (OUT/trajectory.csv); empty: phases stay separate.")

    @field_validator("timeline", mode="before")
    @classmethod
    def _short_form(cls, v: Any) -> Any:
        if isinstance(v, list):
            return [{"phase": item} if isinstance(item, str) else item for item in v]
        return v


# ------------------------------------------------------------------------------ solver
class MultistartSpec(Strict):
    """Several starts of each phase solved one at a time, the best converged one kept (docs/max_lift.md,
    "Robustness of the optimum"): how far an optimum depends on where the solver starts."""

    starts: int = Field(ge=1, le=100, description="Solves per phase: the first from the usual initial guess "
                        "(so the result is never worse than one start's), the others from it perturbed; the "
                        "converged start with the lowest objective is kept.")
    seed: int = Field(0, ge=0, description="Seed of the perturbations (start i draws from (seed, i)): a re-run "
                      "repeats them.")
    spread: float = Field(0.1, gt=0, le=1, description="How far a later start moves from the usual guess, as a "
                          "fraction of each varied variable's range ('vary'): every control point of a revolute DOF by up to "
                          "spread x the joint's range of motion (pi without limits), kept inside it; a free "
                          "duration or load mass by up to spread x its bounds' range, kept inside them. Floating-"
                          "base translations and contact forces stay (they follow the angles and the dynamics).")
    vary: list[Literal["angles", "duration", "load_mass"]] = Field(
        default_factory=lambda: ["angles", "duration", "load_mass"], min_length=1,
        description="What the later starts perturb: the revolute DOFs' control points ('angles'), a free "
        "duration, a free load mass (default: all three; one that is not free is left as it is).")

    @field_validator("vary")
    @classmethod
    def _distinct(cls, vary: list[str]) -> list[str]:
        if len(set(vary)) != len(vary):
            raise ValueError("each of angles, duration, load_mass at most once")
        return vary


class SolverSpec(Strict):
    """The NLP solver: IPOPT with exact derivatives (default) or scipy SLSQP with finite differences."""

    name: str = Field("ipopt", description="A registered solver (entry-point group 'motionspec.solvers'): "
                      "'ipopt' (exact derivatives) or 'scipy-slsqp' (finite differences), or a plugin's.")
    options: dict[str, str | int | float | bool] = Field(
        default_factory=dict, description="Passed to the solver (IPOPT option names, e.g. max_iter, tol). "
        "scipy-slsqp takes max_iter and its own names (maxiter, ftol, eps); other IPOPT names are ignored "
        "and listed in the solver message."
    )
    multistart: MultistartSpec | None = Field(
        None, description="Solve each phase solved one at a time from several starts and keep the best converged "
        "one; summary.json lists every start (status, iterations, objective) and the plausibility report warns "
        "when the converged starts' objectives differ (local optima). Absent: one start."
    )

    @field_validator("name")
    @classmethod
    def _registered(cls, name: str) -> str:
        from motionspec.registry import solvers
        from motionspec.registry.suggest import did_you_mean

        if name not in solvers:
            raise ValueError(f"unknown solver {name!r}; {did_you_mean(name, solvers.names(), 'solver')}")
        return name


# -------------------------------------------------------------------------- ergonomics
class NioshSpec(Strict):
    """Task inputs of the revised NIOSH lifting equation (Waters et al. 1993; docs/ergonomics.md).

    The geometry (horizontal and vertical hand positions at the origin and the destination, the vertical
    travel distance; the asymmetry angle, 0 in a sagittal model) comes from the predicted motion; what a
    motion cannot tell, how often and how long the task is done and how well the hands hold the load, is
    given here.
    """

    frequency: Frequency = Field("0.2/min", validate_default=True, ge=0, description="Lifts per time, averaged over 15 minutes, e.g. "
                                 "'4/min'; below 0.2/min the table's 0.2/min row applies.")
    duration: Literal["short", "moderate", "long"] = Field(
        "short", description="Work duration of the lifting job: 'short' (at most 1 h, followed by at least 1.2 "
        "times as long recovering), 'moderate' (1-2 h), 'long' (2-8 h).")
    coupling: Literal["good", "fair", "poor"] = Field(
        "fair", description="Hand-to-load coupling: 'good' (handles or cut-outs of optimal design), 'fair' "
        "(sub-optimal handles, or a box the fingers can clamp 90 deg under), 'poor' (neither).")
    significant_control: bool = Field(False, description="The load must be placed with control at the "
                                      "destination: the lifting index is then the larger of origin's and "
                                      "destination's (the manual's rule); otherwise the origin's.")
    phases: list[str] | None = Field(None, description="The phases that are lifts or lowerings; default: every "
                                     "phase that grips or releases the load (one no graph edge joins to another "
                                     "phase at that end).")


class LumbarLoadSpec(Strict):
    """The single-equivalent-muscle model of the low-back load (docs/ergonomics.md)."""

    moment_arm: Length = Field(0.05, gt=0, le=0.2, description="Moment arm of the equivalent back muscle about the "
                               "lumbar joint (m); 5 cm, the fixed value of Chaffin's static models.")


class ErgonomicsSpec(Strict):
    """Inputs of the ergonomic indices computed beside every prediction (summary.json, 'ergonomics')."""

    niosh: NioshSpec = Field(default_factory=NioshSpec, description="Revised NIOSH lifting equation.")
    lumbar: LumbarLoadSpec = Field(default_factory=LumbarLoadSpec, description="Compression and shear at "
                                   "the lumbar joint.")


# -------------------------------------------------------------------------------- analysis
class GrfAnalysisSpec(Strict):
    """Ground reactions estimated from the solved motion after the solve, as ``motionspec grf OUT`` does
    (paper 004; docs/grf.md): ``OUT/grf/`` (grf.csv, grf.json, grf.png), listed in the manifest.

    The options are the command's, with its names and defaults.  A failed estimation keeps the solve's
    results (``summary.json`` ``analysis.grf.status`` is ``failed``, with the reason) and the exit code.
    """

    cutoff: Frequency | None = Field(None, ge=0, le=1000, description="Low-pass cut-off (Hz) before "
                                     "differentiating; 0: differentiate unfiltered; default: the solve's own exact "
                                     "spline derivatives.")
    order: int = Field(4, ge=1, le=10, description="Butterworth order (applied forwards and backwards).")
    height: Length = Field(0.02, gt=0, le=1, description="A contact point carries force within this height of "
                           "the floor (m).")
    speed: Velocity = Field(0.8, gt=0, le=100, description="... and when slower than this (m/s).")
    cap: float = Field(0.4, gt=0, le=100, description="Largest normal force of one point (body weights).")
    friction: float = Field(0.5, gt=0, le=10, description="Coulomb friction coefficient.")
    cone: bool = Field(False, description="Friction as the exact cone (second-order cone) instead of the pyramid.")
    hold: list[tuple[Time, Time]] | None = Field(None, description="[start, end] windows (s, on the stitched "
                                                  "time line) while the load is held; default: the whole motion.")
    no_load: bool = Field(False, description="Ignore the spec's load.")
    no_plot: bool = Field(False, description="Do not draw grf.png.")

    @field_validator("hold")
    @classmethod
    def _ordered_windows(cls, v):
        for start, end in v or ():
            if not start <= end:
                raise ValueError(f"a holding window must end after it starts, got [{start:g}, {end:g}] s")
        return v


class AnalysisSpec(Strict):
    """Analyses run on the solved motion after 'motionspec solve' (docs/grf.md, 'After a solve')."""

    grf: GrfAnalysisSpec | None = Field(None, description="Ground reactions, hand loads and joint moments "
                                        "estimated from the motion (paper 004), written to OUT/grf/.")


# -------------------------------------------------------------------------------- task
class TaskSpec(Strict):
    """A complete task: who moves (skeleton), what they hold (load), the phases and how they chain."""

    version: Literal[1] = Field(1, description="Spec language version.")
    name: str = Field(pattern=NAME_PATTERN, max_length=100,
                      description="Identifier of the task (used in result files).")
    description: str = Field("", description="Free text: the task, its sources and assumptions.")
    skeleton: SkeletonSpec = Field(description="Who moves: a preset scaled to a subject, or an inline tree.")
    load: LoadSpec | None = Field(None, description="What the hands hold; omit for no load.")
    quantities: dict[str, str | float] = Field(
        default_factory=dict,
        description="Named quantities the rest of the spec may use by name, evaluated in order: expressions of the "
                    "subject's landmarks (stature, foot_length, knuckle_height, toe_x ...; 'motionspec skeleton "
                    "landmarks SPEC' lists them), the load's size and earlier quantities, e.g. "
                    "'step: 0.274 stature', 'speed: step / (0.5 s)'. See docs/subjects.md.")
    phases: dict[str, PhaseSpec] = Field(min_length=1, description="Subtasks by name, each its own optimal control problem.")
    graph: GraphSpec = Field(default_factory=GraphSpec, description="Boundary-condition edges between phases and the stitching order.")
    solver: SolverSpec = Field(default_factory=SolverSpec, description="Solver and its options.")
    solve: SolveSpec = Field(default_factory=SolveSpec, description="Strategy for a phase graph.")
    objective: ObjectiveSpec | None = Field(None, description="Objective for every phase that does not set its own "
                                            "(convenient for single-phase multi-objective sweeps).")
    sweep: SweepSpec | None = Field(None, description="Cases for 'motionspec sweep' (ignored by 'solve').")
    ergonomics: ErgonomicsSpec | None = Field(None, description="Task inputs of the ergonomic indices (NIOSH "
                                              "lifting equation, lumbar load); omitted: the defaults, reported "
                                              "as such in summary.json.")
    analysis: AnalysisSpec | None = Field(None, description="Analyses of the solved motion that 'solve' runs "
                                          "after writing it (ground reactions from the motion: 'grf').")

    def objective_of(self, phase: str) -> ObjectiveSpec:
        """The phase's own objective if it sets one, else the task-level one."""
        spec = self.phases[phase]
        if "objective" in spec.model_fields_set or self.objective is None:
            return spec.objective
        return self.objective

    _source: Any = PrivateAttr(None)
    _references: Any = PrivateAttr(None)

    @property
    def references(self):
        """The landmark, load and named-quantity values this spec was validated with (``spec.quantities``)."""
        return self._references

    @field_validator("phases")
    @classmethod
    def _phase_names(cls, v: dict[str, Any]) -> dict[str, Any]:
        import re

        # fullmatch: re.match with '$' accepted "lift\n" (phase names become folder names)
        bad = [repr(name) for name in v if not re.fullmatch(NAME_PATTERN.strip("^$"), name) or len(name) > 100]
        if bad:
            raise ValueError("phase names must be identifiers (letters, digits, '_', '-') of at most 100 "
                             f"characters: {', '.join(bad)}")
        return v

    @property
    def source(self):
        """The ``SourceMap`` of the file this spec was loaded from (None if built in code)."""
        return self._source
