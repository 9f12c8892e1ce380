"""Shared fixtures: skeletons, random states inside the joint ranges, the bundled specs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SPECS = ROOT / "specs"


@pytest.fixture(scope="session")
def lift_skeleton():
    from motionspec import Skeleton

    return Skeleton.from_preset("sagittal-14dof", stature=1.7546, mass=71.77, sex="male")


@pytest.fixture(scope="session", params=[
    ("sagittal-14dof", "male", 1.7546, 71.77), ("sagittal-14dof", "female", 1.62, 58.0),
    ("sagittal-14dof", "male", 1.95, 102.0), ("sagittal-5link", "male", 1.715, 57.3),
    ("sagittal-5link", "female", 1.616, 51.4)], ids=lambda p: f"{p[0]}-{p[1]}-{p[2]}")
def any_sagittal(request):
    """Every preset, several subjects."""
    from motionspec import Skeleton

    preset, sex, stature, mass = request.param
    return Skeleton.from_preset(preset, stature=stature, mass=mass, sex=sex)


def random_states(skeleton, n: int, seed: int = 0, speed: float = 3.0, accel: float = 20.0):
    """States with q inside each joint's limits (so MuJoCo adds no limit forces), random qd, qdd."""
    rng = np.random.default_rng(seed)
    lo = np.array([j.limits[0] if j.limits else -1.0 for j in skeleton.joints])
    hi = np.array([j.limits[1] if j.limits else 1.0 for j in skeleton.joints])
    for _ in range(n):
        q = lo + (hi - lo) * rng.uniform(0.05, 0.95, size=skeleton.n_dof)
        yield q, rng.normal(scale=speed, size=skeleton.n_dof), rng.normal(scale=accel, size=skeleton.n_dof)


def relative_error(ours, reference) -> float:
    ours, reference = np.asarray(ours), np.asarray(reference)
    return float(np.max(np.abs(ours - reference)) / max(1.0, np.max(np.abs(reference))))


@pytest.fixture(scope="session")
def run_cli():
    """Run the installed ``motionspec`` command line in a subprocess."""
    import subprocess
    import sys

    def run(*args: str, env: dict | None = None, cwd: str | None = None, timeout: float = 600):
        import os

        full_env = {**os.environ, "COLUMNS": "200", **(env or {})}
        return subprocess.run([sys.executable, "-m", "motionspec", *args], capture_output=True, text=True,
                              env=full_env, cwd=cwd, timeout=timeout)

    return run


def one_phase_spec(name: str, costs: str) -> str:
    """A minimal valid spec text: one 1 s lift phase of the 14-DOF preset with the given ``costs`` (flow YAML)."""
    return (f"version: 1\nname: {name}\n"
            "skeleton: {preset: sagittal-14dof, subject: {stature: 1.75 m, mass: 70 kg}}\n"
            "phases:\n  lift:\n    duration: 1 s\n    transcription: {bspline: {control_points: 4}}\n"
            f"    costs: {costs}\n")


def lift_with_constraint(directory, name: str, file_name: str) -> str:
    """The path of a copy of specs/lift_2d.yaml, written to ``directory``, whose lift phase also has the
    constraint ``name`` (a term a test registers)."""
    text = (SPECS / "lift_2d.yaml").read_text(encoding="utf-8")
    marker = "    constraints:\n"
    assert marker in text
    path = directory / file_name
    path.write_text(text.replace(marker, marker + f"      - {{name: {name}}}\n", 1), encoding="utf-8")
    return str(path)


@pytest.fixture(scope="session")
def solved_lift(tmp_path_factory):
    """The bundled 2D lift solved once and written as a results directory (about 2 s of solve)."""
    from motionspec.pipeline import solve_task
    from motionspec.results.files import prepare_output, write_results
    from motionspec.spec.loader import load_spec

    spec = SPECS / "lift_2d.yaml"
    task = load_spec(spec)
    outcomes = solve_task(task)
    out = tmp_path_factory.mktemp("solved_lift") / "lift"
    prepare_output(out, False, phases=list(task.phases))
    write_results(out, task, outcomes, 1.0, str(spec))
    return out
