"""One self-contained HTML page for a results directory (``motionspec report``, ``Result.report``).

The page holds everything it shows, so it can be mailed or archived and opened without network or the
results directory: the task (subject, load, phases from ``spec.resolved.yaml`` and ``summary.json``), the
status and solver figures of each phase, the plausibility checks, the figures of ``motionspec plot`` as
base64 PNG images, the ergonomic indices (docs/ergonomics.md), the design parameters of a free load mass
or duration, the comparison with measured joint angles when files of them are given (RMSE and Pearson r
per angle from ``analysis.compare``, and the curves overlaid), and the motion as an animated 3D scene: the GLB of ``Result.export("glb")`` in base64, shown
by Google's ``<model-viewer>`` (Apache-2.0, three.js inside), whose script is package data
(``motionspec/data/viewer/``, provenance in ``motionspec/data/README.md``) inlined into the page.

The HTML is a jinja2 template (``templates/report.html.j2``, autoescaped); this module only gathers
the values.
"""

from __future__ import annotations

import base64
import io
import tempfile
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

VIEWER = ("data", "viewer", "model-viewer-umd.min.js")
TEMPLATE = "report.html.j2"
FIGURE_DPI = 100
STATUS_CLASSES = {"optimal": "ok", "acceptable": "warn"}  # anything else: "fail"


@dataclass
class Figure:
    name: str
    png_base64: str


@dataclass
class Scene:
    """The 3D view: the GLB in base64, or why there is none."""

    glb_base64: str | None = None
    problem: str | None = None
    bytes: int = 0


@dataclass
class Measured:
    """The comparison with measured joint angles: one ``analysis.compare.Comparison`` per file, the angles
    compared in any of them, the overlay figure, and the statistics over the trials when there are several."""

    trials: list
    angles: list[str]
    figure: Figure
    over_trials: dict[str, dict[str, float]] | None = None


@dataclass
class Task:
    """The spec in brief: what was asked of whom."""

    preset: str | None = None
    load: dict[str, Any] = field(default_factory=dict)
    phases: list[dict[str, Any]] = field(default_factory=list)


def viewer_script() -> str:
    """The bundled ``<model-viewer>`` script (UMD build: a classic script, no module loading, no network)."""
    text = resources.files("motionspec").joinpath(*VIEWER).read_text(encoding="utf-8")
    if "</script" in text.lower():  # would end the inline <script> element early
        raise ValueError(f"{'/'.join(VIEWER)} contains '</script' and cannot be inlined")
    return text


def _embedded(name: str, fig) -> Figure:
    """A matplotlib figure as a base64 PNG (and closed)."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=FIGURE_DPI, bbox_inches="tight")
    plt.close(fig)
    return Figure(name, base64.b64encode(buffer.getvalue()).decode("ascii"))


def _figures(directory: Path) -> list[Figure]:
    import matplotlib

    matplotlib.use("Agg")
    from motionspec.results.figures import build_figures

    return [_embedded(name, fig) for name, fig in build_figures(directory).items()]


def measured_paths(measured) -> list:
    """One measured file or several as a list (empty for None)."""
    if measured is None:
        return []
    return [measured] if isinstance(measured, (str, Path)) else list(measured)


def compare_measured(result, measured, radians: bool = False) -> list:
    """``analysis.compare.Comparison`` of the result's motion against each measured file (one path or several)."""
    from motionspec.analysis.compare import compare, load_prediction, read_table

    paths = measured_paths(measured)
    predicted = load_prediction(result.directory)  # the stitched motion, or the only phase's
    return [compare(predicted, read_table(path), str(path), degrees=not radians) for path in paths]


def _measured(result, measured, radians: bool) -> Measured | None:
    """The report's comparison section, or None when no measured file is given."""
    measured = measured_paths(measured)
    if not measured:
        return None
    import matplotlib

    matplotlib.use("Agg")
    from motionspec.analysis.compare import summarize
    from motionspec.results.figures import load_motion
    from motionspec.results.figures.measured import measured_overlay

    trials = compare_measured(result, measured, radians)
    angles = list(dict.fromkeys(name for trial in trials for name in trial.rmse_deg))
    figure = _embedded("measured_angles", measured_overlay(load_motion(result.directory), trials))
    return Measured(trials, angles, figure, summarize(trials) if len(trials) > 1 else None)


def _scene(result) -> Scene:
    """The animated GLB of the whole motion; a multi-phase result without a timeline gets its first phase's."""
    from motionspec.results.export import ExportError

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "motion.glb"
        phase = None
        if len(result.phases) > 1 and not (result.directory / "trajectory.csv").exists():
            phase = next(iter(result.phases))
        try:
            result.export("glb", path, phase=phase)
        except ExportError as exc:
            return Scene(problem=str(exc))
        data = path.read_bytes()
    return Scene(glb_base64=base64.b64encode(data).decode("ascii"), bytes=len(data))


def _task(directory: Path) -> Task:
    """Preset, load and phases from ``spec.resolved.yaml`` (the spec with defaults filled in), when present."""
    path = directory / "spec.resolved.yaml"
    if not path.exists():
        return Task()
    from ruamel.yaml import YAML

    spec = YAML(typ="safe").load(path.read_text(encoding="utf-8")) or {}
    skeleton = spec.get("skeleton") or {}
    load = spec.get("load") or {}
    phases = []
    for name, phase in (spec.get("phases") or {}).items():
        duration = (phase or {}).get("duration")
        free = isinstance(duration, dict) and "free" in duration
        phases.append({"name": name, "duration": duration, "free_duration": free,
                       "costs": [_cost(c) for c in (phase or {}).get("costs") or []]})
    return Task(preset=skeleton.get("preset"), load={k: v for k, v in load.items() if k != "mass"}, phases=phases)


def _cost(term) -> str:
    """A cost term of the resolved spec as 'name' or 'name x weight' (its label when it has one)."""
    if not isinstance(term, dict):
        return str(term)
    name = term.get("label") or term.get("name", "?")
    weight = term.get("weight", 1.0)
    return name if weight == 1.0 else f"{name} × {weight:g}"


def _status_class(value: str) -> str:
    return STATUS_CLASSES.get(value, "fail")


def context(result, measured=None, radians: bool = False) -> dict[str, Any]:
    """Every value the template shows, gathered from the results directory (and the measured files, if any)."""
    summary = result.summary
    task = _task(result.directory)
    free_duration = {p["name"] for p in task.phases if p["free_duration"]}
    design = [p for p in summary.phases if p.load_mass_free or p.name in free_duration]
    masses = [(p.name, p.load_mass_kg, p.load_mass_free) for p in summary.phases if p.load_mass_kg is not None]
    loads = masses if len({(m, free) for _, m, free in masses}) > 1 else [(None, m, free) for _, m, free in masses[:1]]
    return {"summary": summary, "result": result, "task": task, "checks": result.checks, "loads": loads,
            "design": design, "free_duration": free_duration, "status_class": _status_class,
            "figures": _figures(result.directory), "measured": _measured(result, measured, radians),
            "scene": _scene(result), "viewer_js": viewer_script()}


def render(result, measured=None, radians: bool = False) -> str:
    """The report page of ``result`` as one HTML string; ``measured``: a file of measured joint angles or
    several (``analysis.compare``: degrees unless ``radians``), compared in a section of their own."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("motionspec.api", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["g"] = lambda value, digits=4: "–" if value is None else f"{value:.{digits}g}"
    env.filters["filename"] = lambda path: Path(path).name
    return env.get_template(TEMPLATE).render(**context(result, measured, radians))


def write_report(result, path: str | Path | None = None, measured=None, radians: bool = False) -> Path:
    """Write the report of ``result`` to ``path`` (default ``directory/report.html``) and return the path."""
    path = Path(path) if path is not None else result.directory / "report.html"
    if not path.parent.is_dir():
        from motionspec.errors import MotionspecError

        raise MotionspecError(f"cannot write {path}: the folder {path.parent} does not exist")
    from motionspec.results.io import write_text

    write_text(path, render(result, measured, radians))  # atomic: a page half written is never left under the name
    return path
