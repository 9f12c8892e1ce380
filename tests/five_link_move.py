"""A five-link move between two fixed postures with a free duration: the test tasks whose costs a test registers
itself (a known optimum in T, two wells in T), built from one text so that they differ only where they mean to.
"""

from __future__ import annotations

START = {"ankle": 0.1, "knee": 0.2, "hip": -1.2, "shoulder": 0.9, "elbow": 0.3}
END = {"ankle": 0.3, "knee": 0.0, "hip": -0.4, "shoulder": 1.4, "elbow": 0.6}

_TEXT = """
version: 1
name: {name}
skeleton:
  preset: sagittal-5link
  subject: {{stature: 175 cm, mass: 70 kg, sex: male}}
phases:
  move:
    duration: {{free: {duration}}}
    transcription: {{bspline: {{control_points: {control_points}}}}}
    nodes: {nodes}
    costs:
{costs}
    constraints:
      - name: posture
        params: {{at: start, tolerance: 0 deg, values: {start}}}
      - name: posture
        label: posture_end
        params: {{at: end, tolerance: 0 deg, values: {end}}}
solver:
  options: {{tol: {tol}}}
"""


def yaml_map(values: dict) -> str:
    """A flow mapping ``{k: v, ...}`` of ``values``."""
    return "{" + ", ".join(f"{k}: {v}" for k, v in values.items()) + "}"


def move_spec(name: str, *, duration: str, control_points: int, nodes: int, costs: list[str], tol: str,
              solver_extra: str = "") -> str:
    """The spec text: ``duration`` the free duration's flow mapping, ``costs`` one YAML list item each (its
    further lines indented under its first), ``solver_extra`` a further line of the ``solver:`` section."""
    items = "\n".join("      - " + c.replace("\n", "\n        ") for c in costs)
    text = _TEXT.format(name=name, duration=duration, control_points=control_points, nodes=nodes, costs=items,
                        start=yaml_map(START), end=yaml_map(END), tol=tol)
    return text + (solver_extra + "\n" if solver_extra else "")
