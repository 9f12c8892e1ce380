"""C3D files: marker trajectories and force plates in, and out (for round trips and for predicted motions).

Read and written with ``ezc3d`` (a maintained C3D library; the optional extra
``motionspec[c3d]``); nothing here parses the binary format.

**Reading** (:func:`read_c3d`): the markers' labels (a ``Subject:`` prefix is
dropped, as Vicon writes it), their positions converted from ``POINT:UNITS``
(mm or m) to metres, a sample with a negative residual or a NaN as not seen;
the frames' times from ``POINT:RATE``.  The lab frame is taken as the model's
world frame: x forward, y to the subject's left, z up, the floor at z = 0;
a lab with **y up** (``vertical="y"``: x forward, y up, z to the subject's
right, the floor at y = 0, as OpenSim's ground) is turned a quarter turn
about x into it (:func:`world_from_lab`), markers and force plates alike.  Force plates, when
``FORCE_PLATFORM`` is filled, through ezc3d's platform module
(``ezc3d.c3d(path, extract_forceplat_data=True)``: calibration, corners,
origin and the plate types it knows), here expressed about the world origin
and taken at each marker frame (the first analog sample of the frame: the one
at the frame's instant).  Files differ in the sign: the C3D standard stores
the force the subject exerts *on the plate* (what ``write_c3d`` writes), many
systems the reaction (the Qualisys sample of ezc3d's test files); the sign is
chosen so that the vertical force on the subject points up over the frames
the plate is loaded (``Plate.flipped`` says whether ezc3d's values were
negated).

**Writing** (:func:`write_c3d`): markers in millimetres and, per plate, six
type-2 analog channels (forces and moments on the plate about its centre, in
a plate frame aligned with the world), ``ANALOG`` rate a multiple of the
marker rate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motionspec.errors import MotionspecError

LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}
VERTICAL_AXES = ("z", "y")  # the lab axis that points up
MOMENT_UNITS = {"nmm": 1e-3, "nm": 1.0, "n.mm": 1e-3, "n.m": 1.0}


class C3dError(MotionspecError, ValueError):
    """A C3D file cannot be read: missing, unreadable, no markers, units not understood (exit 1)."""


@dataclass
class Plate:
    """One force plate's ground reaction on the subject at the marker frames (SI, world frame)."""

    corners: np.ndarray  # (4, 3) m
    force: np.ndarray  # (n, 3) N: on the subject
    moment: np.ndarray  # (n, 3) N m: about the world origin
    cop: np.ndarray  # (n, 3) m: centre of pressure (NaN where the plate is unloaded)
    flipped: bool = False  # ezc3d's forces were those on the plate, negated here

    @property
    def centre(self) -> np.ndarray:
        return self.corners.mean(axis=0)

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points (…, 2) lie over the plate (its corners' bounding box in x and y, widened by margin)."""
        lo, hi = self.corners[:, :2].min(axis=0) - margin, self.corners[:, :2].max(axis=0) + margin
        return np.all((xy >= lo) & (xy <= hi), axis=-1)


@dataclass
class C3dData:
    """What a C3D file holds for a motion: markers at the frames and the force plates."""

    path: str
    time: np.ndarray  # (n,) s, first frame at 0
    labels: list[str]
    markers: np.ndarray  # (n, m, 3) m, NaN where not seen
    plates: list[Plate] = field(default_factory=list)
    plate_error: str | None = None  # why the force plates could not be read (the markers were)

    def positions(self, names: Sequence[str]) -> np.ndarray:
        """(n, len(names), 3) the named markers."""
        index = {label: i for i, label in enumerate(self.labels)}
        return self.markers[:, [index[n] for n in names]]


def _ezc3d():
    try:
        import ezc3d
    except ImportError:
        raise C3dError("reading C3D files needs the ezc3d package: pip install 'motionspec[c3d]' "
                       "(or pip install ezc3d)") from None
    return ezc3d


def world_from_lab(vertical: str = "z") -> np.ndarray:
    """The rotation R (3, 3) with world = R lab for a lab whose ``vertical`` axis points up: the identity for z;
    for y (x forward, y up, z to the subject's right) the quarter turn about x taking lab y to world z and lab z
    to world -y.  Forward stays x: a lab whose subject faces another axis must be rotated before."""
    if vertical == "z":
        return np.eye(3)
    if vertical == "y":
        return np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
    raise C3dError(f"vertical axis {vertical!r} not understood (expected one of {', '.join(VERTICAL_AXES)})")


def _label(text: str) -> str:
    return text.strip().rpartition(":")[2].strip()


def read_c3d(path: str | Path, vertical: str = "z") -> C3dData:
    """Markers and force plates of the C3D file ``path`` (module docstring), in the model's world frame;
    ``vertical``: the lab axis that points up (``world_from_lab``)."""
    rotation = world_from_lab(vertical)
    ezc3d = _ezc3d()
    path = Path(path)
    if not path.is_file():
        raise C3dError(f"{path}: no such file")
    plate_error = None
    try:
        c3d = ezc3d.c3d(str(path), extract_forceplat_data=True)
    except Exception as exc:  # noqa: BLE001 - ezc3d raises plain RuntimeErrors for bad files
        try:  # the plates' parameters can be what is broken: the markers may still be read
            c3d = ezc3d.c3d(str(path))
        except Exception:  # noqa: BLE001
            raise C3dError(f"{path}: not a readable C3D file ({exc})") from None
        plate_error = f"the force plates could not be read ({exc})"
    point = c3d["parameters"]["POINT"]
    labels = [_label(t) for t in point["LABELS"]["value"]]
    i = 2
    while f"LABELS{i}" in point:
        labels += [_label(t) for t in point[f"LABELS{i}"]["value"]]
        i += 1
    rate = float(np.asarray(point["RATE"]["value"]).ravel()[0])
    if not rate > 0:
        raise C3dError(f"{path}: POINT:RATE is {rate:g}; the marker frame rate must be positive")
    data = np.asarray(c3d["data"]["points"], dtype=float)  # (4, m, n)
    labels = labels[:data.shape[1]]
    if data.shape[1] == 0 or data.shape[2] == 0:
        raise C3dError(f"{path}: holds no marker trajectories (POINT:USED = {data.shape[1]}, "
                       f"{data.shape[2]} frames)")
    scale = _length_unit(path, _text(point, "UNITS") or "mm")
    markers = np.transpose(data[:3], (2, 1, 0)) * scale @ rotation.T
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float)
    if residuals.size:
        markers[np.transpose(residuals[0], (1, 0)) < 0] = np.nan
    n = markers.shape[0]
    time = np.arange(n) / rate
    plates = _plates(path, c3d, n, rotation)
    return C3dData(str(path), time, labels, markers, plates, plate_error)


def _text(group, name: str) -> str | None:
    if name not in group:
        return None
    value = group[name]["value"]
    return str(value[0]).strip() if len(value) else None


def _length_unit(path: Path, unit: str) -> float:
    key = unit.strip().lower()
    if key not in LENGTH_UNITS:
        raise C3dError(f"{path}: length unit {unit!r} not understood (expected one of {', '.join(LENGTH_UNITS)})")
    return LENGTH_UNITS[key]


def _plates(path: Path, c3d, n: int, rotation: np.ndarray) -> list[Plate]:
    """The plates' ground reactions on the subject, turned into the world frame (``rotation``: world = R lab)."""
    platforms = c3d["data"]["platform"] if "platform" in c3d["data"] else []
    if not platforms:
        return []
    ratio = _analogs_per_frame(c3d, n)
    out = []
    for plate in platforms:
        length = _length_unit(path, str(plate["unit_position"]) or "mm")
        moment_unit = str(plate["unit_moment"]).strip().lower().replace(" ", "")
        if moment_unit not in MOMENT_UNITS:
            raise C3dError(f"{path}: force-plate moment unit {plate['unit_moment']!r} not understood")
        r = rotation.T  # row vectors: v_world = v_lab @ R^T
        force_on_plate = np.asarray(plate["force"], dtype=float)[:, ::ratio][:, :n].T @ r  # as ezc3d gives them
        moment_on_plate = (np.asarray(plate["moment"], dtype=float)[:, ::ratio][:, :n].T
                           * MOMENT_UNITS[moment_unit]) @ r
        corners = np.asarray(plate["corners"], dtype=float).T * length @ r
        centre = corners.mean(axis=0)
        cop = np.asarray(plate["center_of_pressure"], dtype=float)[:, ::ratio][:, :n].T * length @ r
        flipped = bool(np.sum(force_on_plate[:, 2]) < 0.0)  # pointing down: the force on the plate
        sign = -1.0 if flipped else 1.0
        force = sign * force_on_plate
        moment = sign * (moment_on_plate + np.cross(centre, force_on_plate))  # about the world origin
        cop = np.where(np.abs(force[:, 2:3]) > 1e-9, cop, np.nan)
        out.append(Plate(corners, force, moment, cop, flipped))
    return out


def _analogs_per_frame(c3d, n: int) -> int:
    analogs = np.asarray(c3d["data"]["analogs"])
    if analogs.ndim != 3 or analogs.shape[2] == 0:
        return 1
    return max(1, analogs.shape[2] // n)


# ------------------------------------------------------------------ writing
@dataclass
class PlateRecord:
    """A plate to write: its corners (4, 3) m (counter-clockwise from the +x+y corner, seen from above) and the
    ground reaction on the subject over the marker frames, force (n, 3) N and moment (n, 3) N m about the world
    origin."""

    corners: np.ndarray
    force: np.ndarray
    moment: np.ndarray


def plate_corners(centre_xy: Sequence[float], length: float, width: float) -> np.ndarray:
    """The corners of a plate on the floor centred at ``centre_xy``, ``length`` along x, ``width`` along y, in the
    order that makes ezc3d's plate frame the world frame (x = c0 - c1, y = c0 - c3)."""
    cx, cy = float(centre_xy[0]), float(centre_xy[1])
    a, b = 0.5 * length, 0.5 * width
    return np.array([[cx + a, cy + b, 0.0], [cx - a, cy + b, 0.0], [cx - a, cy - b, 0.0], [cx + a, cy - b, 0.0]])


def write_c3d(path: str | Path, rate: float, labels: Sequence[str], markers: np.ndarray,
              plates: Sequence[PlateRecord] = (), analog_ratio: int = 1, vertical: str = "z") -> Path:
    """Write markers (n, m, 3) m (NaN: not seen) and force plates to ``path`` (module docstring), all given in the
    world frame; ``vertical="y"`` writes them in a lab with y up (``world_from_lab``): markers and plate corners
    turned into it, the analog channels unchanged (they are in the plate's own frame, which turns with its
    corners)."""
    ezc3d = _ezc3d()
    path = Path(path)
    lab = world_from_lab(vertical)  # lab = R^T world: row vectors times R
    markers = np.asarray(markers, dtype=float) @ lab
    n, m, _ = markers.shape
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = np.array([float(rate)])
    c3d["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    points = np.ones((4, m, n))
    points[:3] = np.transpose(markers, (2, 1, 0)) * 1e3
    seen = np.all(np.isfinite(markers), axis=2).T  # (m, n)
    points[:3, ~seen] = 0.0
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {"residuals": np.where(seen, 0.0, -1.0)[None]}
    channels, analog_labels = [], []
    for k, plate in enumerate(plates):
        centre = np.asarray(plate.corners, dtype=float).mean(axis=0)
        f_plate = -np.asarray(plate.force, dtype=float)  # what the plate measures
        m_plate = -np.asarray(plate.moment, dtype=float) - np.cross(centre, f_plate)  # about its centre
        for j, name in enumerate(("Fx", "Fy", "Fz")):
            channels.append(f_plate[:, j])
            analog_labels.append(f"{name}{k + 1}")
        for j, name in enumerate(("Mx", "My", "Mz")):
            channels.append(m_plate[:, j] * 1e3)  # N mm, the unit of a plate whose corners are in mm
            analog_labels.append(f"{name}{k + 1}")
    if channels:
        analogs = np.repeat(np.array(channels), analog_ratio, axis=1)[None]
        c3d["parameters"]["ANALOG"]["RATE"]["value"] = np.array([float(rate * analog_ratio)])
        c3d["parameters"]["ANALOG"]["LABELS"]["value"] = analog_labels
        c3d["parameters"]["ANALOG"]["UNITS"]["value"] = ["N", "N", "N", "Nmm", "Nmm", "Nmm"] * len(plates)
        c3d["data"]["analogs"] = analogs
        used = len(plates)
        _integers(ezc3d, c3d, "USED", np.array([used]))
        _integers(ezc3d, c3d, "TYPE", np.full(used, 2))
        _integers(ezc3d, c3d, "ZERO", np.array([1, 0]))
        corners = np.stack([(np.asarray(p.corners, dtype=float) @ lab).T * 1e3 for p in plates], axis=2)  # (3,4,k) mm
        c3d.add_parameter("FORCE_PLATFORM", "CORNERS", corners)
        c3d.add_parameter("FORCE_PLATFORM", "ORIGIN", np.zeros((3, used)))
        _integers(ezc3d, c3d, "CHANNEL", np.arange(1, 6 * used + 1).reshape(used, 6).T)
        c3d.add_parameter("FORCE_PLATFORM", "CAL_MATRIX", np.zeros((6, 6, used)))
    c3d.write(str(path))
    return path


def _integers(ezc3d, c3d, name: str, values: np.ndarray) -> None:
    """A FORCE_PLATFORM parameter stored as integers (ezc3d's ``add_parameter`` stores numbers as floats, and
    its platform module requires USED, TYPE, ZERO and CHANNEL to be integers)."""
    c3d.add_parameter("FORCE_PLATFORM", name, values.astype(float))
    c3d["parameters"]["FORCE_PLATFORM"][name]["type"] = ezc3d.ezc3d.INT
