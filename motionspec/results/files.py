"""Write a solved task to a directory, atomically and completely.

OUT/summary.json                     status, timings, sizes, objective and cost terms per phase, the
                                     plausibility ``checks`` (per phase, the motion, warnings; results.checks),
                                     the ``ergonomics`` indices (per phase and for the task; results.ergonomics),
                                     ``files``: the manifest (size, SHA-256) of every other file
OUT/spec.resolved.yaml               the spec exactly as solved (overrides applied, SI units)
OUT/trajectory.csv                   the stitched motion on one time line, with a phase column (several phases)
OUT/phases/<phase>/trajectory.csv    time, q/qd/qdd/tau per DOF, GRF, ZMP, COM, load, contact points
OUT/phases/<phase>/constraints.csv   every constraint row at the solution: value, bounds, violation
OUT/phases/<phase>/solution.json     the design vector by name (reusable as an initial guess)
OUT/phases/<phase>/iterations.csv    solver history: iteration, objective, primal infeasibility
OUT/phases/<phase>/ergonomics.csv    time, lumbar moment/compression/shear, percent of strength per joint
OUT/grf/                             with the spec's ``analysis: {grf: ...}``: ground reactions estimated from
                                     the motion (grf.csv, grf.json, grf.png; motion.analysis), summary
                                     ``analysis``

How a directory is written, so that a reader never sees half of one:

1. :func:`prepare_output`, before the solve: the names fit the filesystem, the
   parent of OUT is writable (probed, not guessed from permission bits), a lock
   ``.<OUT name>.lock`` next to OUT is taken (a second process writing the same
   OUT fails naming the holder's PID; the lock of a dead process is taken over),
   and an existing OUT is refused unless ``--overwrite``.
2. :func:`write_results`: every file goes to a temporary name inside a new
   sibling directory and is renamed into place; ``summary.json`` with the
   manifest comes last; then the new directory replaces OUT as a whole (an
   atomic exchange where the OS offers one, else rename old aside, rename new
   in, remove old), so no file of an earlier run survives ``--overwrite``.
   A failure (full disk) removes the new directory and leaves OUT as it was.

Every file goes through the writer of its format (``results.io``: ``write_csv``,
``write_json``, ``write_text``, each atomic); JSON files hold no NaN or
Infinity: non-finite numbers are written as null.
"""

from __future__ import annotations

import atexit
import errno
import json
import os
import platform
import secrets
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from motionspec.errors import MotionspecError
from motionspec.nlp.outcome import PhaseOutcome
from motionspec.pipeline import max_violation, overall_status
from motionspec.results.io import dumps, finite_json  # noqa: F401 - re-exported (their former home)
from motionspec.results.io import write_columns, write_csv, write_json, write_text
from motionspec.results.checks import add_checks
from motionspec.results.ergonomics import add_ergonomics
from motionspec.results.manifest import MANIFEST_KEY, SUMMARY, build_manifest

RESULT_NAMES = frozenset({SUMMARY, "spec.resolved.yaml", "trajectory.csv", "phases", "plots", "comparison.json",
                          "case.json", "grf", "exports"})  # what an earlier run (and plot/compare/sweep/grf/export) leaves in OUT
LONGEST_FILE = ".constraints.csv.0123456789abcdef.tmp"  # the longest temporary name inside a phase folder


class OutputExists(MotionspecError, FileExistsError):
    """The output directory already holds results."""


class OutputError(MotionspecError, OSError):
    """The output directory cannot be written (read-only, full, names too long): exit 2."""

    exit_code = 2


class OutputLocked(OutputError):
    """Another process is writing the same output directory."""


# ----------------------------------------------------------------- before the solve
def prepare_output(out: Path, overwrite: bool, phases=()) -> Path:
    """Check and lock ``out`` before solving (see the module docstring); create it if needed.

    ``phases`` are the names of the phase folders that will be written, checked against the filesystem.
    """
    out = Path(out)
    check_names(out, phases)
    _make_parent(out)
    _probe(out)
    acquire_lock(out)
    try:
        _remove_stale_siblings(out)
        if out.exists() and not out.is_dir():
            raise OutputExists(f"{out} exists and is not a directory; choose another -o")
        if out.is_dir() and any(out.iterdir()):
            if not overwrite:
                raise OutputExists(f"{out} already holds results; pass --overwrite to replace them or choose "
                                   "another -o")
            _check_replaceable(out)
        out.mkdir(exist_ok=True)
    except OSError as exc:
        release_output(out)
        if isinstance(exc, MotionspecError):
            raise
        raise OutputError(f"cannot create {out}: {exc.strerror or exc}; choose another -o") from None
    except BaseException:
        release_output(out)
        raise
    return out


def default_output(name: str, base: Path = Path("motionspec-results")) -> Path:
    """``motionspec-results/<name>``, or the first ``<name>-2``, ``-3``, ... not taken yet (created, so two
    runs started at once never pick the same one)."""
    base = Path(base)
    try:
        base.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {base}: {exc.strerror or exc}; pass -o DIR to write elsewhere") from None
    i = 1
    while True:
        candidate = base / (name if i == 1 else f"{name}-{i}")
        try:
            candidate.mkdir()
            return candidate
        except FileExistsError:
            i += 1
        except OSError as exc:
            if exc.errno == errno.ENAMETOOLONG:
                check_names(candidate, ())
            raise OutputError(f"cannot create {candidate}: {exc.strerror or exc}; pass -o DIR to write "
                              "elsewhere") from None


def _limits(path: Path) -> tuple[int, int]:
    """NAME_MAX and PATH_MAX (bytes) of the filesystem holding ``path`` (its nearest existing ancestor)."""
    probe = path.absolute().parent
    while probe != probe.parent and not os.path.isdir(probe):  # isdir, unlike Path.exists, never raises
        probe = probe.parent
    try:
        return os.pathconf(probe, "PC_NAME_MAX"), os.pathconf(probe, "PC_PATH_MAX")
    except (OSError, ValueError, AttributeError):
        return 255, 4096


def _name_problem(name: str, limit: int) -> str | None:
    if name in ("", ".", ".."):
        return "it is empty, '.' or '..'"
    if "/" in name or "\0" in name or (os.sep != "/" and os.sep in name):
        return "it contains a path separator or a NUL character"
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        return "it contains a control character (a newline, a tab)"
    size = len(os.fsencode(name))
    if size > limit:
        return f"it is {size} bytes long; this filesystem allows {limit}"
    return None


def check_names(out: Path, phases=()) -> None:
    """``OutputError`` (exit 2) if OUT, its lock or a phase folder cannot be created on the filesystem."""
    name_max, path_max = _limits(out)
    out_name = Path(out).absolute().name
    problem = _name_problem(out_name, name_max - len(".lock") - 1)
    if problem:
        raise OutputError(f"-o {out}: the directory name cannot be used ({problem}, and the lock file "
                          f"'.<name>.lock' must fit too); choose a shorter -o")
    for phase in phases:
        problem = _name_problem(phase, name_max)
        if problem:
            raise OutputError(f"phase {phase!r} cannot be a folder name on this filesystem ({problem}); "
                              "rename the phase in the spec")
    longest = max((len(os.fsencode(p)) for p in phases), default=0)
    staging = len(os.fsencode(str(_sibling(out, "new").absolute())))
    total = staging + len("/phases/") + longest + 1 + len(LONGEST_FILE)
    if total >= path_max:
        raise OutputError(f"-o {out}: the result paths would be {total} bytes long; this filesystem allows "
                          f"{path_max - 1}; choose a shorter -o or shorter phase names")


def _make_parent(out: Path) -> None:
    try:
        out.absolute().parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create {out.absolute().parent}: {exc.strerror or exc}; choose another -o") from None


def _probe(out: Path) -> None:
    """Create and remove a folder with a file next to ``out``: the parent is really writable."""
    probe = _sibling(out, "probe")
    try:
        probe.mkdir()
        try:
            write_text(probe / "probe", "motionspec\n")
        finally:
            shutil.rmtree(probe, ignore_errors=True)
    except OSError as exc:
        raise OutputError(f"cannot write results to {out}: {out.absolute().parent} is not writable "
                          f"({exc.strerror or exc}); results are written next to OUT and renamed into place, so "
                          "its parent must be writable; choose another -o") from None


def _check_replaceable(out: Path) -> None:
    """--overwrite replaces a results directory only, never a folder of other files."""
    names = {p.name for p in out.iterdir()}
    if SUMMARY in names or names <= RESULT_NAMES:
        return
    other = ", ".join(sorted(names - RESULT_NAMES)[:5])
    raise OutputExists(f"{out} does not look like a motionspec results directory (it holds {other}); --overwrite "
                       "would delete it as a whole, so it is refused; choose another -o")


def _remove_stale_siblings(out: Path) -> None:
    """Remove the half-written sibling directories a killed writer of ``out`` left (its PID is gone)."""
    out = Path(out).absolute()
    prefix = f".{out.name[:40]}."
    try:
        names = os.listdir(out.parent)
    except OSError:
        return
    for name in names:
        tag, _, rest = name[len(prefix):].partition("-") if name.startswith(prefix) else ("", "", "")
        pid = rest.partition("-")[0]
        if tag in ("new", "old", "probe") and pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(out.parent / name, ignore_errors=True)


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists, owned by someone else
    return True


def _sibling(out: Path, tag: str) -> Path:
    """A hidden unique name next to ``out`` (short, whatever the length of out's name)."""
    out = Path(out)
    return out.parent / f".{out.name[:40]}.{tag}-{os.getpid()}-{secrets.token_hex(4)}"


# --------------------------------------------------------------------------- lock
try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

_LOCKS: dict[Path, int] = {}


def lock_path(out: Path) -> Path:
    out = Path(out).absolute()
    return out.parent / f".{out.name}.lock"


def _holder(path: Path) -> str:
    try:
        return path.read_text(encoding="ascii", errors="replace").strip() or "unknown"
    except OSError:
        return "unknown"


def acquire_lock(out: Path) -> None:
    """Lock ``out`` for this process (``OutputLocked`` naming the holder's PID if another has it)."""
    key = Path(out).absolute()
    if key in _LOCKS:
        return
    path = lock_path(out)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    while True:
        try:
            fd = os.open(path, flags, 0o644)
        except OSError as exc:
            raise OutputError(f"cannot create the lock {path}: {exc.strerror or exc}; choose another -o") from None
        if not _try_lock(fd, path):
            os.close(fd)
            raise OutputLocked(f"{out} is being written by another motionspec process (PID {_holder(path)}, lock "
                               f"{path}); wait for it to finish, or choose another -o")
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the lock file between our open and our lock: try again
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    _LOCKS[key] = fd


def _try_lock(fd: int, path: Path) -> bool:
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            return False
    text = _holder(path)  # no flock: a lock naming a live PID is held
    return not (text.isdigit() and int(text) != os.getpid() and _alive(int(text)))


def release_output(out: Path) -> None:
    """Release this process's lock of ``out`` (no-op if it holds none)."""
    fd = _LOCKS.pop(Path(out).absolute(), None)
    if fd is None:
        return
    try:
        os.unlink(lock_path(out))  # removed while still held, so no one locks a file that is going away
    except OSError:
        pass
    os.close(fd)


@atexit.register
def _release_all() -> None:
    for out in list(_LOCKS):
        release_output(out)


# --------------------------------------------------------------------------- writing
def phase_summary(outcome: PhaseOutcome, reference: dict[str, Any]) -> dict[str, Any]:
    r = outcome.result
    summary: dict[str, Any] = {
        "name": outcome.name,
        "status": r.status.value,
        "solver": r.solver,
        "solver_message": r.message,
        "iterations": r.iterations,
        "wall_time_s": {
            "initial_guess": outcome.timings.get("initial_guess_s", 0.0),
            "build": outcome.timings.get("build_s", 0.0),
            "derivative_setup": outcome.timings.get("derivative_setup_s", 0.0),
            "solve": outcome.timings.get("solve_s", 0.0),
            "total": outcome.timings.get("total_s", 0.0),
        },
        "derivative_cache": outcome.cache,
        "structure_classes": outcome.n_classes,
        "n_variables": outcome.problem.n_free,
        "n_prescribed": outcome.problem.n_x - outcome.problem.n_free,
        "n_constraints": len(outcome.rows.labels),
        "control_points_per_dof": outcome.problem.n_params,
        "nodes": len(outcome.problem.s_nodes),
        "duration_s": outcome.problem.split(r.x)[1],
        "objective": r.objective,
        "costs": outcome.costs,
        "max_constraint_violation": max_violation(outcome.rows),
        "worst_violations": outcome.rows.worst(5, threshold=1e-6 if r.status.converged else 0.0),
    }
    mass = outcome.problem.load_mass(r.x)
    if mass is not None:
        summary["load_mass_kg"] = mass
        summary["load_weight_N"] = mass * outcome.problem.skeleton.gravity
        summary["load_mass_free"] = outcome.problem.free_load_mass
    if reference:
        summary["reference"] = reference
    if "anchors" in outcome.extra:
        summary["anchors"] = outcome.extra["anchors"]
    if "multistart" in outcome.extra:  # solver.multistart: every start, and which one these results are
        summary["multistart"] = outcome.extra["multistart"]
    return summary


def write_results(out: Path, task, outcomes: list[PhaseOutcome], total_time: float, spec_path: str | None,
                  stitched=None, analyses=None) -> None:
    """Write the results into a new sibling directory and swap it in for ``out`` (see the module docstring).

    ``analyses``: ``motion.analysis.run_analyses`` (passed in by the caller: this layer does not import the
    motion layer) when the spec requests analyses of the solved motion; see ``write_contents``.

    ``OutputError`` (exit 2) if the disk refuses (``out`` is then left as it was); the lock is released.
    """
    out = Path(out)
    staging = None
    try:
        acquire_lock(out)
        _make_parent(out)
        staging = _sibling(out, "new")
        staging.mkdir()
        write_contents(staging, task, outcomes, total_time, spec_path, stitched, analyses)
        _swap_in(staging, out)
        staging = None
    except OSError as exc:
        if isinstance(exc, MotionspecError):
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        raise OutputError(f"cannot write the results to {out}: {exc.strerror or exc}{where}; {out} was left as it "
                          "was; free some space or choose another -o") from None
    finally:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)
        release_output(out)


def _subject_summary(task) -> dict:
    """The subject (stature m, mass kg, sex) and the spec's named quantities resolved for it (SI)."""
    out: dict = {}
    if task.skeleton.subject is not None:
        out["subject"] = task.skeleton.subject.model_dump(mode="json")
    references = task.references
    if references is not None and references.user:
        out["quantities"] = references.resolved_user()
    return out


def write_contents(directory: Path, task, outcomes: list[PhaseOutcome], total_time: float,
                   spec_path: str | None, stitched=None, analyses=None) -> None:
    """Every result file into ``directory``; ``summary.json`` with the manifest last.

    ``analyses(directory, task, stitched, phases, status) -> dict``, if given, runs after every other file is
    written and before the manifest, so what it writes (``grf/``) is listed; its dict is ``summary["analysis"]``.
    """
    from motionspec import __version__

    summary = {
        "motionspec_version": __version__,
        "spec": spec_path,
        "task": task.name,
        "status": overall_status(outcomes).value,
        "total_wall_time_s": total_time,
        "python": platform.python_version(),
        "strategy": task.solve.resolved(task),
        "phases": [phase_summary(o, dict(task.phases[o.name].reference)) for o in outcomes],
    }
    summary.update(_subject_summary(task))
    if stitched is not None:
        summary["timeline"] = [{"slot": label, "start_s": t} for label, t in stitched.boundaries]
        summary["duration_s"] = float(stitched.columns["time"][-1])
        summary["seams"] = stitched.seams
        write_stitched(directory / "trajectory.csv", stitched)
    write_resolved_spec(directory / "spec.resolved.yaml", task)
    for outcome in outcomes:
        write_phase(directory / "phases" / outcome.name, outcome)
    add_checks(summary, task, outcomes, stitched)  # plausibility, per phase and for the motion
    add_ergonomics(summary, task, outcomes, directory)  # NIOSH, lumbar load, strength; phases/*/ergonomics.csv
    if analyses is not None:  # e.g. ground reactions from the motion (motion.analysis): grf/
        summary["analysis"] = analyses(directory, task, stitched is not None, [o.name for o in outcomes],
                                       summary["status"])
    summary[MANIFEST_KEY] = build_manifest(directory)
    write_json(directory / SUMMARY, summary)


def write_phase(directory: Path, outcome: PhaseOutcome) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    problem, x = outcome.problem, outcome.result.x
    write_columns(directory / "trajectory.csv", outcome.trajectory())
    rows = outcome.rows
    write_csv(directory / "constraints.csv", ["term", "row", "value", "lower", "upper", "violation"],
              ([t, label, v, lo, hi, f"{viol:.3e}"] for t, label, v, lo, hi, viol
               in zip(rows.terms, rows.labels, rows.values, rows.lower, rows.upper, rows.violations())))
    solution = {"names": problem.variable_names(), "x": [float(v) for v in x],
                "dof_names": problem.skeleton.dof_names, "control_points_per_dof": problem.n_params}
    write_json(directory / "solution.json", solution, indent=1)
    write_csv(directory / "iterations.csv", ["iteration", "objective", "infeasibility"],
              ([i, float(f), f"{v:.3e}"] for i, f, v in outcome.result.history))


def write_stitched(path: Path, stitched) -> None:
    """The stitched motion (``graph.stitch.Stitched``): a slot label column, then time, percent and the rest."""
    names = ["time", "percent"] + [n for n in stitched.columns if n not in ("time", "percent")]
    data = np.column_stack([stitched.columns[n] for n in names])
    write_csv(path, ["phase", *names], ([label, *row] for label, row in zip(stitched.slots, data.tolist())))


def write_resolved_spec(path: Path, task) -> None:
    data = json.loads(task.model_dump_json(by_alias=True))
    text = "".join(_yaml_chunk(chunk) for chunk in _top_level_chunks(data))
    write_text(path, "# The spec as solved: overrides applied, every quantity in SI units (rad, m, kg, s, N).\n" + text)


# The YAML of the resolved spec's top-level sections, by their JSON: the cases of a sweep differ in a few
# values, and ruamel's pure-Python emitter takes 20-45 ms per spec (issue 15), so a worker writes the
# sections that did not change from memory.  Bounded; the oldest entry goes first.
_YAML_CHUNKS: dict[str, str] = {}
YAML_CHUNKS_MAX = 256


def _top_level_chunks(data: dict) -> list[dict]:
    """The top-level items in order, cut after each one whose value is a list or mapping (scalars join the
    next such item, trailing ones the last): each chunk then dumps in block style as it does within the
    whole document, so the chunks' YAML joined is the document's (``tests/test_results_files.py``)."""
    chunks: list[dict] = []
    current: dict = {}
    for key, value in data.items():
        current[key] = value
        if isinstance(value, (dict, list)):
            chunks.append(current)
            current = {}
    if current:
        if chunks:
            chunks[-1].update(current)
        else:
            chunks.append(current)
    return chunks


def _yaml_chunk(chunk: dict) -> str:
    import io

    from ruamel.yaml import YAML

    key = json.dumps(chunk, allow_nan=True)
    text = _YAML_CHUNKS.get(key)
    if text is None:
        yaml = YAML()
        yaml.default_flow_style = None
        buffer = io.StringIO()
        yaml.dump(chunk, buffer)
        text = buffer.getvalue()
        if len(_YAML_CHUNKS) >= YAML_CHUNKS_MAX:
            _YAML_CHUNKS.pop(next(iter(_YAML_CHUNKS)))
        _YAML_CHUNKS[key] = text
    return text


def _swap_in(staging: Path, out: Path) -> None:
    """Make ``staging`` the directory ``out``; the previous ``out`` (if any) is removed as a whole."""
    try:
        os.rename(staging, out)  # out absent or an empty directory: one atomic step
        return
    except OSError as exc:
        if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
            raise
    if _exchange(staging, out):  # Linux: swap both names at once; the old results are now at staging
        shutil.rmtree(staging, ignore_errors=True)
        return
    old = _sibling(out, "old")
    os.rename(out, old)
    try:
        os.rename(staging, out)
    except OSError:
        os.rename(old, out)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Atomically exchange two paths with renameat2(RENAME_EXCHANGE); False where unsupported."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    return renameat2(at_fdcwd, os.fsencode(str(a)), at_fdcwd, os.fsencode(str(b)), rename_exchange) == 0
