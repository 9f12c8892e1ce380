"""Constraint ``velocity_corridor``: data-based joint angular velocity bounds (paper 002, eqs. 8-9)."""

from __future__ import annotations

import math
import re
from functools import lru_cache

import numpy as np
from pydantic import Field

from motionspec.plugin import ConstraintTerm, Issue, PluginParams, Row, unknown_names
from motionspec.units import SpecPath, excerpt, read_data_file

PREDICTORS = ("W", "H", "A")
TERMS = ("0", "W", "H", "A", "W2", "H2")


ANGLE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-]{0,63}")


class CorridorFileError(ValueError):
    """A corridor file that is not in the format ``motionspec corridors fit`` writes."""


@lru_cache(maxsize=16)
def read_corridor_model(path: str) -> dict[str, dict[str, np.ndarray]]:
    """A corridor file as {angle: {'tau': ..., 'beta_0': ..., ..., 'sd': ...}} (see corridors.fit).

    The file is read through ``read_data_file`` (a regular file of bounded
    size) and checked line by line; a message quotes at most a short, escaped
    excerpt of the offending line, so a file that is not a corridor is never
    shown.
    """
    text = read_data_file(path)
    numbered = [(n, line) for n, line in enumerate(text.splitlines(), start=1)
                if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise CorridorFileError(f"{path}: no header line; expected 'angle,tau,mean,sd' or the columns "
                                "'motionspec corridors fit' writes")
    header_line, header_text = numbered[0]
    header = [h.strip() for h in header_text.split(",")]
    _check_header(path, header_line, header_text, header)
    out: dict[str, dict[str, list[float]]] = {}
    for number, line in numbered[1:]:
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != len(header):
            raise CorridorFileError(f"{path}:{number}: {len(fields)} values for {len(header)} columns: {excerpt(line)}")
        if not ANGLE_NAME.fullmatch(fields[0]):
            raise CorridorFileError(f"{path}:{number}: the angle name must be an identifier: {excerpt(line)}")
        record = out.setdefault(fields[0], {h: [] for h in header[1:]})
        for column, value in zip(header[1:], fields[1:]):
            record[column].append(_number(path, number, line, value))
    if not out:
        raise CorridorFileError(f"{path}: a header but no rows of numbers")
    model = {a: {k: np.array(v) for k, v in cols.items()} for a, cols in out.items()}
    for angle, cols in model.items():
        tau = cols["tau"]
        if np.any(np.diff(tau) <= 0) or tau[0] < 0 or tau[-1] > 1:
            raise CorridorFileError(f"{path}: the tau values of angle {angle!r} must increase within [0, 1]")
        if np.any(cols["sd"] < 0):
            raise CorridorFileError(f"{path}: angle {angle!r} has a negative sd")
    return model


def _check_header(path: str, number: int, line: str, header: list[str]) -> None:
    """The columns of a corridor file: angle, tau, then mean and sd, or the regression betas and sd."""
    direct = {"mean", "sd"}
    regression = {f"beta_{t}" for t in TERMS} | {"sd"}
    columns = set(header[2:])
    if header[:2] != ["angle", "tau"] or len(columns) != len(header) - 2 or columns not in (direct, regression):
        raise CorridorFileError(
            f"{path}:{number}: not a corridor header: {excerpt(line)}; expected 'angle,tau,mean,sd' or "
            f"'angle,tau,{','.join(f'beta_{t}' for t in TERMS)},sd' (what 'motionspec corridors fit' writes)")


def _number(path: str, number: int, line: str, value: str) -> float:
    try:
        x = float(value)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise CorridorFileError(f"{path}:{number}: every value after the angle must be a finite number: "
                                f"{excerpt(line)}")
    return x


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
        except OSError as exc:
            return [Issue(("file",), f"cannot read the corridor file {self.params.file}: {exc.strerror or exc}",
                          "check the path (relative to the spec file); write one with 'motionspec corridors fit'")]
        except ValueError as exc:
            return [Issue(("file",), f"cannot use the corridor file: {exc}",
                          "write one with 'motionspec corridors fit'")]
        if self.params.angles is not None:
            issues = unknown_names(self.params.angles, list(skeleton.derived_angles), "angles", "derived angle")
            issues += [Issue(("angles", i), f"the corridor file has no angle {name!r}",
                             f"it has {', '.join(sorted(model))}") for i, name in enumerate(self.params.angles)
                       if name in skeleton.derived_angles and name not in model]
        else:
            unknown = [name for name in model if name not in skeleton.derived_angles]
            issues = [Issue(("file",), f"the corridor file's angle {name!r} is not a derived angle of the skeleton",
                            "list the angles to bound under 'angles:' (see 'motionspec skeleton show')")
                      for name in unknown[:5]]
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
