"""Functional regression of included-angle velocities on task predictors (paper 002, eq. 8).

For every angle and every normalized time tau on a grid, the velocities of
all trials are regressed on [1, W, H, A, W^2, H^2] by least squares; the
residual standard deviation is eps(tau).  The result is the corridor file the
``velocity_corridor`` constraint reads.

Trials: CSV files with a ``time`` column (s) and one column per angle (rad, or
deg with ``degrees=True``).  Predictors: a CSV with ``trial,W,H,A`` rows, trial
being the file name without extension.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The predictor terms of eq. 8, in the order of the corridor file's beta_<term> columns (the file format this
# module writes and the velocity_corridor constraint reads; it is defined here, by the writer).
TERMS = ("0", "W", "H", "A", "W2", "H2")
GRID = np.linspace(0.0, 1.0, 101)


@dataclass
class CorridorModel:
    tau: np.ndarray
    coefficients: dict[str, np.ndarray]  # angle -> (len(tau), 6) in TERMS order
    sd: dict[str, np.ndarray]
    n_trials: int

    def write(self, path: Path) -> None:
        """The corridor file (CSV with ``#`` comment lines), atomically through ``results.io``."""
        from motionspec.results.io import write_csv

        comments = ["motionspec corridor model: included-angle velocity (rad/s) over normalized time tau (eq. 8)",
                    "velocity = beta_0 + beta_W W + beta_H H + beta_A A + beta_W2 W^2 + beta_H2 H^2; sd = residual SD",
                    f"fitted from {self.n_trials} trials"]
        header = ["angle", "tau", *(f"beta_{t}" for t in TERMS), "sd"]
        rows = ([angle, f"{tau:.6g}", *(f"{b:.10g}" for b in beta[i]), f"{self.sd[angle][i]:.10g}"]
                for angle, beta in self.coefficients.items() for i, tau in enumerate(self.tau))
        write_csv(Path(path), header, rows, comments)


def design_row(W: float, H: float, A: float) -> np.ndarray:
    return np.array([1.0, W, H, A, W * W, H * H])


def velocity_profile(time: np.ndarray, angle: np.ndarray, grid: np.ndarray = GRID) -> np.ndarray:
    """d(angle)/dt of one trial, resampled on normalized time."""
    rate = np.gradient(angle, time)
    tau = (time - time[0]) / (time[-1] - time[0])
    return np.interp(grid, tau, rate)


def fit(trials: dict[str, dict[str, np.ndarray]], predictors: dict[str, tuple[float, float, float]],
        angles: list[str] | None = None, grid: np.ndarray = GRID) -> CorridorModel:
    """Least-squares fit at every tau of the grid (see module docstring)."""
    names = sorted(trials)
    missing = [n for n in names if n not in predictors]
    if missing:
        raise ValueError(f"no predictors for trials {', '.join(missing)}")
    angles = angles or [c for c in trials[names[0]] if c != "time"]
    X = np.array([design_row(*predictors[n]) for n in names])
    if len(names) <= X.shape[1]:
        raise ValueError(f"{len(names)} trials cannot determine {X.shape[1]} coefficients; give more trials")
    rank = np.linalg.matrix_rank(X)
    if rank < X.shape[1]:
        raise ValueError(f"the predictors of these trials do not vary enough (rank {rank} < {X.shape[1]}); "
                         "use trials with several load weights, heights and both age groups")
    coefficients, sd = {}, {}
    for angle in angles:
        Y = np.array([velocity_profile(trials[n]["time"], trials[n][angle], grid) for n in names])  # (trials, tau)
        beta, *_ = np.linalg.lstsq(X, Y, rcond=None)  # (6, tau)
        resid = Y - X @ beta
        coefficients[angle] = beta.T
        sd[angle] = np.sqrt(np.sum(resid**2, axis=0) / (len(names) - X.shape[1]))
    return CorridorModel(grid, coefficients, sd, len(names))


def read_trials(paths: list[Path], degrees: bool = False) -> dict[str, dict[str, np.ndarray]]:
    from motionspec.results.io import read_csv

    trials = {}
    for path in paths:
        table = {k: v for k, v in read_csv(path).items() if v.dtype.kind == "f"}  # text: a label (the phase)
        if "time" not in table:
            raise ValueError(f"{path}: a trial needs a 'time' column of numbers")
        if degrees:
            table = {k: (v if k == "time" else np.radians(v)) for k, v in table.items()}
        trials[Path(path).stem] = table
    return trials


def read_predictors(path: Path) -> dict[str, tuple[float, float, float]]:
    lines = [line for line in Path(path).read_text().splitlines() if line.strip() and not line.startswith("#")]
    header = [h.strip() for h in lines[0].split(",")]
    idx = {h: i for i, h in enumerate(header)}
    for col in ("trial", "W", "H", "A"):
        if col not in idx:
            raise ValueError(f"{path}: the predictors file needs columns trial,W,H,A (missing {col!r})")
    out = {}
    for line in lines[1:]:
        cells = [c.strip() for c in line.split(",")]
        out[cells[idx["trial"]]] = (float(cells[idx["W"]]), float(cells[idx["H"]]), float(cells[idx["A"]]))
    return out
