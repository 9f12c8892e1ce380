"""Predicted against measured joint angles: RMSE (degrees) and Pearson r per joint and overall.

Both are resampled on normalized time (0 = start, 1 = end of the motion) so
trials of different durations compare, as in papers 000 and 002.  "Overall" is
the mean of the per-joint values (the papers' overall RMS joint angle error).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

GRID = np.linspace(0.0, 1.0, 101)


@dataclass
class Comparison:
    source: str
    rmse_deg: dict[str, float]
    pearson_r: dict[str, float]
    overall_rmse_deg: float = field(init=False)
    overall_r: float = field(init=False)

    def __post_init__(self):
        self.overall_rmse_deg = float(np.mean(list(self.rmse_deg.values())))
        self.overall_r = float(np.mean(list(self.pearson_r.values())))


def resample(time: np.ndarray, values: np.ndarray, grid: np.ndarray = GRID) -> np.ndarray:
    tau = (time - time[0]) / (time[-1] - time[0])
    return np.interp(grid, tau, values)


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def pearson(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    da, db = a - a.mean(), b - b.mean()
    denominator = np.sqrt(np.sum(da**2) * np.sum(db**2))
    return float(np.sum(da * db) / denominator) if denominator > 0 else float("nan")


def predicted_angles(trajectory: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Angle columns of a trajectory table by name: 'q.<dof>' as <dof>, 'angle.<name>' as <name>."""
    out = {}
    for column, values in trajectory.items():
        kind, _, name = column.partition(".")
        if kind in ("q", "angle") and name:
            out[name] = values
    return out


def compare(predicted: dict[str, np.ndarray], measured: dict[str, np.ndarray], source: str,
            degrees: bool = True) -> Comparison:
    """Metrics over the angles both tables have (measured in degrees unless ``degrees=False``)."""
    pred = predicted_angles(predicted)
    names = [c for c in measured if c != "time" and c in pred]
    if not names:
        raise ValueError(f"{source}: no measured column matches a predicted angle (have {', '.join(sorted(pred))})")
    rm, rr = {}, {}
    for name in names:
        p = np.degrees(resample(predicted["time"], pred[name]))
        m = resample(measured["time"], measured[name] if degrees else np.degrees(measured[name]))
        rm[name], rr[name] = rmse(p, m), pearson(p, m)
    return Comparison(source, rm, rr)


def summarize(results: list[Comparison]) -> dict[str, dict[str, float]]:
    """Mean, median, min, max of the overall RMSE and r across trials (the papers' table form)."""
    stats = {}
    for key in ("overall_rmse_deg", "overall_r"):
        values = np.array([getattr(r, key) for r in results])
        stats[key] = {"mean": float(values.mean()), "median": float(np.median(values)), "min": float(values.min()),
                      "max": float(values.max()), "n": int(len(values))}
    return stats


def load_prediction(out: Path) -> dict[str, np.ndarray]:
    """The predicted motion of a results directory (the stitched one if there is one)."""
    from motionspec.results.trajectory import read_csv

    stitched = out / "trajectory.csv"
    if stitched.exists():
        lines = stitched.read_text().splitlines()
        names = lines[0].split(",")[1:]
        data = np.array([[float(v) for v in line.split(",")[1:]] for line in lines[1:]])
        return {n: data[:, i] for i, n in enumerate(names)}
    phases = sorted((out / "phases").iterdir())
    if len(phases) != 1:
        raise ValueError(f"{out} has several phases and no stitched trajectory; compare one phase's trajectory.csv")
    return read_csv(phases[0] / "trajectory.csv")
