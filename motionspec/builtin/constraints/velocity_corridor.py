"""Constraint ``velocity_corridor``: data-based joint angular velocity bounds (paper 002, eqs. 8-9)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from pydantic import Field

from motionspec.registry.plugin import ConstraintTerm, Issue, PluginParams, Row, unknown_names
from motionspec.units import SpecPath

PREDICTORS = ("W", "H", "A")
TERMS = ("0", "W", "H", "A", "W2", "H2")


@lru_cache(maxsize=16)
def read_corridor_model(path: str) -> dict[str, dict[str, np.ndarray]]:
    """A corridor file as {angle: {'tau': ..., 'beta_0': ..., ..., 'sd': ...}} (see corridors.fit)."""
    lines = [line for line in open(path, encoding="utf-8").read().splitlines() if line and not line.startswith("#")]
    header = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    out: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        record = out.setdefault(row[0], {h: [] for h in header[1:]})
        for h, v in zip(header[1:], row[1:]):
            record[h].append(float(v))
    return {a: {k: np.array(v) for k, v in cols.items()} for a, cols in out.items()}


def corridor_mean_sd(model: dict[str, np.ndarray], predictors: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Mean and SD of the velocity over the model's tau grid for given predictor values (eq. 8)."""
    if "mean" in model:
        return model["mean"], model["sd"]
    x = {"0": 1.0, "W": predictors["W"], "H": predictors["H"], "A": predictors["A"],
         "W2": predictors["W"] ** 2, "H2": predictors["H"] ** 2}
    mean = sum(model[f"beta_{t}"] * x[t] for t in TERMS)
    return mean, model["sd"]


class VelocityCorridor(ConstraintTerm):
    """mean(t) - z sd(t) <= alpha-dot(t) <= mean(t) + z sd(t) for included-angle velocities (eq. 9).

    The mean and SD come from a corridor file over normalized time: either
    fitted regression coefficients (``motionspec corridors fit``: eq. 8, with
    ``predictors`` W = load weight in % of the lifter's maximum lifting
    capacity, H = destination height in % of stature, A = 0 younger / 1 older),
    or direct 'mean' and 'sd' columns.  z = 1.96 gives the 95 % interval.
    """

    class Params(PluginParams):
        file: SpecPath = Field(description="Corridor CSV (relative to the spec file).")
        predictors: dict[str, float] = Field(default_factory=dict, description="W, H, A for a regression file.")
        z: float = Field(1.96, gt=0, description="Half-width in standard deviations.")
        angles: list[str] | None = Field(None, description="Derived angles to bound; default: every angle in the file.")

    def model(self) -> dict[str, dict[str, np.ndarray]]:
        return read_corridor_model(str(self.params.file))

    def check(self, skeleton):
        try:
            model = self.model()
        except (OSError, ValueError, IndexError) as exc:
            return [Issue(("file",), f"cannot read the corridor file {self.params.file}: {exc}",
                          "write one with 'motionspec corridors fit'")]
        names = self.params.angles if self.params.angles is not None else list(model)
        issues = unknown_names(list(names), list(skeleton.derived_angles), "angles", "derived angle")
        if any("beta_0" in m for m in model.values()):
            missing = [p for p in PREDICTORS if p not in self.params.predictors]
            if missing:
                issues.append(Issue(("predictors",), f"the regression file needs predictors {', '.join(missing)}",
                                    "give W (% MLC), H (% stature) and A (0 younger, 1 older)"))
        return issues

    def rows(self, ctx):
        model = self.model()
        names = self.params.angles if self.params.angles is not None else list(model)
        for name in names:
            mean, sd = corridor_mean_sd(model[name], self.params.predictors)
            tau = model[name]["tau"]
            for k in range(ctx.n_nodes):
                m = float(np.interp(ctx.s[k], tau, mean))
                d = self.params.z * float(np.interp(ctx.s[k], tau, sd))
                yield Row(f"{name}@{k}", ctx.angle(k, name, order=1), m - d, m + d, s=ctx.s[k])
