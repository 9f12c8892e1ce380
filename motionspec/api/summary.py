"""``summary.json`` as typed objects: what a solve reports, per phase and for the task.

The models name the fields a user reads most (status, objective, iterations, timings, problem size,
subject, plausibility, ergonomic indices); every other field of the file is kept too (``extra="allow"``: reachable as an
attribute and in ``model_dump()``), so a newer file reads with an older motionspec.  Numbers the file
holds as null (a NaN objective of a failed solve) are None.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from motionspec.nlp.status import Status


class _Model(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True, defer_build=True)


class Check(_Model):
    """One plausibility check (docs/plausibility.md): a value against a threshold, ``ok`` or ``warn``."""

    name: str
    status: str = Field(description="'ok' or 'warn'")
    value: float | None = None
    threshold: float | None = None
    unit: str = ""
    explanation: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "ok"


class WallTimes(_Model):
    """Seconds of one phase's steps: model build, derivative setup, solver, and the whole phase."""

    build: float | None = None
    derivative_setup: float | None = None
    initial_guess: float | None = None
    solve: float | None = None
    total: float | None = None


class NioshEnd(_Model):
    """The lifting equation at one end of a lift: where the hands are (m), the multipliers, RWL (kg) and LI."""

    h_m: float
    v_m: float
    asymmetry_deg: float = 0.0
    multipliers: dict[str, float] = Field(default_factory=dict, description="HM, VM, DM, AM, FM, CM")
    rwl_kg: float
    lifting_index: float | None = Field(None, description="None where RWL is 0 (outside the equation's range)")


class NioshLift(_Model):
    """One lift or lowering under the revised NIOSH lifting equation (docs/ergonomics.md)."""

    phase: str | None = None
    load_kg: float
    travel_m: float
    origin: NioshEnd
    destination: NioshEnd
    governing: str = Field(description="'origin', or with significant control the end with the larger LI")
    rwl_kg: float
    lifting_index: float | None = None


class LumbarLoad(_Model):
    """Compression and shear at the lumbar joint (single equivalent muscle), peaks and times above NIOSH limits."""

    joint: str
    level: str = Field(description="where the joint sits (the presets: the omphalion, not L5/S1)")
    moment_arm_m: float
    peak_compression_n: float
    peak_shear_n: float
    time_above_action_limit_s: float
    time_above_maximum_permissible_limit_s: float
    action_limit_n: float = 3400.0
    maximum_permissible_limit_n: float = 6400.0
    verdict: str = ""


class JointStrength(_Model):
    """A joint's peak moment as a percent of its strength in that direction."""

    peak_percent: float
    time_s: float
    direction: str
    limit_n_m: float = Field(description="the limit at the peak (a dynamic strength varies with q, q-dot)")
    basis: str = Field("static", description="'static' (effort or strength_limits) or 'dynamic' (dynamic_strength)")
    phase: str | None = None


class Strength(_Model):
    """Percent of strength per joint: each joint's peak, and the joint nearest its strength."""

    joints: dict[str, JointStrength] = Field(default_factory=dict)
    peak_joint: str | None = None
    peak_percent: float | None = None


class PhaseErgonomics(_Model):
    """One phase's ergonomic indices (NIOSH only for a lift or lowering; lumbar only with a lumbar joint)."""

    niosh: NioshLift | None = None
    lumbar: LumbarLoad | None = None
    strength: Strength = Field(default_factory=Strength)


class NioshTask(_Model):
    """Every lift of the task and the largest lifting index."""

    lifts: list[NioshLift] = Field(default_factory=list)
    lifting_index: float | None = None
    phase: str | None = None


class TaskErgonomics(_Model):
    """The task's ergonomic indices: inputs (and which were defaults), NIOSH, lumbar load, strength."""

    inputs: dict[str, Any] = Field(default_factory=dict)
    niosh: NioshTask = Field(default_factory=NioshTask)
    lumbar: LumbarLoad | None = None
    strength: Strength = Field(default_factory=Strength)


class StartRun(_Model):
    """One start of a multistart (``solver.multistart``): how its solve ended and where."""

    start: int = Field(description="0: the usual initial guess; i > 0: perturbed, seeded by (seed, i)")
    status: Status
    iterations: int
    objective: float | None
    solve_s: float | None = None
    duration_s: float | None = Field(None, description="the optimal duration when it is free")
    load_mass_kg: float | None = Field(None, description="the optimal load mass when it is free")
    load_weight_N: float | None = None


class Multistart(_Model):
    """A phase solved from several starts (``solver.multistart``): the settings, which start was kept, every run."""

    starts: int
    seed: int = 0
    spread: float = 0.1
    vary: list[str] = Field(default_factory=list, description="what the later starts perturbed")
    kept: int = Field(description="the start these results are (the converged one with the lowest objective)")
    runs: list[StartRun] = Field(default_factory=list)


class PhaseSummary(_Model):
    """One solved phase: the solver's verdict, its objective and cost terms, sizes and times."""

    name: str
    status: Status
    solver: str
    solver_message: str = ""
    iterations: int
    objective: float | None
    costs: dict[str, dict[str, Any]] = Field(default_factory=dict, description="term -> value, weight, scale, ...")
    duration_s: float | None = None
    load_mass_kg: float | None = Field(None, description="the load's mass (the optimum when it is free)")
    load_weight_N: float | None = None
    load_mass_free: bool = False
    nodes: int | None = None
    n_variables: int | None = None
    n_constraints: int | None = None
    max_constraint_violation: float | None = None
    worst_violations: list[dict[str, Any]] = Field(default_factory=list)
    wall_time_s: WallTimes = Field(default_factory=WallTimes)
    derivative_cache: str = "off"
    checks: list[Check] = Field(default_factory=list)
    ergonomics: PhaseErgonomics | None = None
    multistart: Multistart | None = Field(None, description="every start's status, iterations and objective")

    @property
    def converged(self) -> bool:
        return self.status.converged


class Subject(_Model):
    """The person the skeleton was scaled to (SI: m, kg)."""

    stature: float
    mass: float
    sex: str
    strength_z: float = 0.0


class Checks(_Model):
    """The task-wide part of the plausibility report: every warning as a line, and the stitched motion's checks."""

    warnings: list[str] = Field(default_factory=list)
    motion: list[Check] = Field(default_factory=list)


class Summary(_Model):
    """The whole ``summary.json``: the task's status (the worst phase's), its phases in solve order, and more."""

    task: str
    status: Status
    phases: list[PhaseSummary]
    spec: str | None = None
    strategy: str | None = None
    motionspec_version: str | None = None
    total_wall_time_s: float | None = None
    duration_s: float | None = Field(None, description="the stitched motion's duration (several phases)")
    subject: Subject | None = None
    checks: Checks = Field(default_factory=Checks)
    ergonomics: TaskErgonomics | None = None

    @property
    def objectives(self) -> dict[str, float | None]:
        """Each phase's objective, by phase name."""
        return {p.name: p.objective for p in self.phases}

    def phase(self, name: str) -> PhaseSummary:
        """The summary of the phase ``name`` (``KeyError`` naming the phases there are)."""
        for p in self.phases:
            if p.name == name:
                return p
        raise KeyError(f"no phase {name!r} in these results; phases: {', '.join(p.name for p in self.phases)}")
