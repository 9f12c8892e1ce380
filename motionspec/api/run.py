"""``motionspec.solve``: a spec in, a ``Result`` out — the steps of ``motionspec solve``, callable from Python.

1. The spec is read and validated (``load_spec``; ``set=`` as its overrides), unless a ``TaskSpec`` is given.
2. The output directory is checked and locked before anything is solved (``results.files.prepare_output``):
   ``out``, or without one a temporary directory that lives as long as the returned ``Result``.
3. The phases are solved (``pipeline.solve_task``), SIGINT and SIGTERM turned into ``Interrupted``.
4. A timeline is stitched, every file written (``results.files.write_results``) and read back.

The command line is this with console output and exit codes on top.  A user error (an invalid spec, an
output directory that already holds results) reaches the caller with its traceback cut at this API, so
what a user sees is the message (file:line:column and the fix, for a spec), not motionspec's own frames.
"""

from __future__ import annotations

import functools
import json
import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from motionspec.api.result import Result
from motionspec.errors import InternalError, Interrupted, MotionspecError

Progress = Callable[[str, str, dict], None]  # (phase, event, data), as pipeline.solve_task calls it
DEBUG_ENV = "MOTIONSPEC_DEBUG"  # set: user errors keep their whole traceback (as on the command line)


class PhaseNotFound(MotionspecError, LookupError):
    """``phases=`` names a phase the spec does not have."""


def user_facing(fn: Callable) -> Callable:
    """Raise motionspec's user errors from the API function itself (their traceback through motionspec's
    internals dropped); an internal error, or any error with ``MOTIONSPEC_DEBUG`` set, keeps its traceback."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except MotionspecError as exc:
            if isinstance(exc, InternalError) or os.environ.get(DEBUG_ENV):
                raise
            raise exc.with_traceback(None)  # the same exception, its traceback starting here

    return wrapper


@user_facing
def solve(spec, set: Mapping[str, Any] | Sequence[str] | None = None, out: str | Path | None = None,
          progress: bool | Progress = True, *, overwrite: bool = False, phases: Sequence[str] | None = None,
          cache: bool = True, allow_paths: Sequence[str | Path] = ()) -> Result:
    """Solve a task spec and return its results, as ``motionspec solve`` does.

    ``spec``: the path of a spec (YAML) or a ``TaskSpec`` from ``motionspec.load_spec``.
    ``set``: spec values to change, ``{"phases.lift.nodes": 31, "skeleton.subject.stature": "160 cm"}``
    (like ``--set``: a string keeps its units; other values are written as YAML) or ``KEY=VALUE`` strings.
    ``out``: the results directory to write (refused if it holds results, unless ``overwrite``); None
    writes into a temporary directory removed with the returned ``Result``.
    ``progress``: print the solver's progress (True), nothing (False), or call ``progress(phase, event, data)``.
    ``phases``: solve only these phases; ``cache``: read and write the derivative cache;
    ``allow_paths``: folders outside the spec's own whose files the spec may read (``--allow-path``).

    Raises ``SpecError`` (every problem of the spec, with file:line:column), ``PhaseNotFound``,
    ``OutputExists``/``OutputError`` for ``out``; a solve that does not converge is no error: see
    ``Result.status`` and ``Result.converged``.  Ctrl-C (or SIGTERM) stops the solve at the next
    iteration, writes what was solved and raises ``Interrupted``, whose ``written`` is its ``Result``.
    """
    started = time.perf_counter()
    import motionspec.compile  # noqa: F401 - before the spec's units import scipy (see motionspec.compile.pyomo_setup)

    task, source = read_task(spec, set, allow_paths)
    return solve_loaded(task, out, source=source, overwrite=overwrite, phases=phases, cache=cache,
                        progress=progress, started=started)


def read_task(spec, values=None, allow_paths: Sequence[str | Path] = ()):
    """(TaskSpec, the spec's path as text or None): ``spec`` read and validated with ``values`` applied."""
    from motionspec.spec.models import TaskSpec

    if isinstance(spec, TaskSpec):
        if values:
            raise TypeError("set= changes a spec file before it is validated; for a TaskSpec, pass the changes to "
                            "motionspec.load_spec(path, overrides) instead")
        return spec, None
    from motionspec.spec.loader import load_spec

    return load_spec(spec, overrides(values), allow_paths=allow_paths), str(spec)


def overrides(values: Mapping[str, Any] | Sequence[str] | None) -> list[str]:
    """``set=`` as the ``KEY=VALUE`` strings of ``--set``: a string value as it is (``'10 deg'``), any other
    written as JSON, which YAML reads (numbers, booleans, lists, mappings); a sequence of strings passes."""
    if values is None:
        return []
    if isinstance(values, str):
        raise TypeError("set= is a mapping {key: value} or a list of 'KEY=VALUE' strings, not one string")
    if isinstance(values, Mapping):
        return [f"{key}={value if isinstance(value, str) else json.dumps(value, default=_plain)}"
                for key, value in values.items()]
    return [str(text) for text in values]


def _plain(value: Any) -> Any:
    """A numpy scalar or array as a Python number or list (for ``json.dumps``)."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"set= cannot write a {type(value).__name__} as a spec value")


def solve_loaded(task, out: str | Path | None = None, *, source: str | None = None, overwrite: bool = False,
                 phases: Sequence[str] | None = None, cache: bool | str = True, progress: bool | Progress = True,
                 started: float | None = None, warm_start: str | Path | None = None,
                 perturb: tuple[int, float] | None = None) -> Result:
    """Solve a validated ``TaskSpec`` and write its results (``solve`` once the spec is read; the CLI's entry).

    ``source`` is the spec's path for ``summary.json``; ``started`` the ``time.perf_counter()`` at which
    the run began, so that the summary's total wall time includes reading the spec.  ``warm_start``: a
    results directory (of a similar task, e.g. a neighbouring case of a sweep) whose phases' solutions
    are the initial guesses of the phases with the same design variables (others start cold).
    ``perturb=(seed, scale)``: start every phase without such a vector from its own initial guess perturbed as
    ``nlp.multistart.perturbed`` does, by ``scale`` of each variable's range, seeded (a sweep's later starts).
    ``cache``: True reads and writes the derivative cache, ``"read"`` only reads it (a sweep case whose
    structure no other case shares: its entry would only push others out of the bounded cache), False neither.
    """
    from motionspec.results.files import prepare_output, release_output, write_results
    from motionspec.results.manifest import verify_results

    started = time.perf_counter() if started is None else started
    phases = list(phases) if phases else None
    _check_phases(phases or [], task)
    keep, out = _output(out, task.name)
    prepare_output(out, overwrite, phases=phases or list(task.phases))  # writable, names fit, locked: before solving
    try:
        guesses = warm_start_vectors(warm_start) if warm_start is not None else {}
        if perturb is not None:
            from motionspec.pipeline import perturbed_guess

            seed, scale = perturb
            for i, name in enumerate(task.phases):
                guesses.setdefault(name, perturbed_guess(int(seed) * 1000 + i, float(scale)))
        outcomes, interrupted = _solve(task, phases, _callback(progress), cache, guesses)
        stitched = _stitched(task, outcomes) if interrupted is None and not phases else None
    except BaseException:
        release_output(out)
        raise
    write_results(out, task, outcomes, time.perf_counter() - started, source, stitched, _analyses(task))
    result = Result(out, verify_results(out), keep=keep)
    if interrupted is not None:
        interrupted.written = result
        raise interrupted
    return result


def _analyses(task):
    """The analysis step of the spec's ``analysis:`` section (``motion.analysis.run_analyses``), or None."""
    if task.analysis is None or task.analysis.grf is None:
        return None
    from motionspec.motion.analysis import run_analyses

    return run_analyses


def _check_phases(names: Sequence[str], task) -> None:
    from motionspec.registry.suggest import did_you_mean

    for name in names:
        if name not in task.phases:
            raise PhaseNotFound(f"the spec has no phase {name!r}; {did_you_mean(name, task.phases, 'phase')}")


def _output(out: str | Path | None, name: str):
    """(what keeps the directory alive, the directory): ``out``, or a new temporary one named after the task."""
    if out is not None:
        return None, Path(out)
    import tempfile

    keep = tempfile.TemporaryDirectory(prefix="motionspec-")
    return keep, Path(keep.name) / name


def _callback(progress: bool | Progress | None) -> Progress | None:
    if progress is True:
        from motionspec.api.progress import ConsoleProgress

        return ConsoleProgress()
    return progress or None


def warm_start_vectors(directory: str | Path) -> dict[str, tuple[list[str], list[float]]]:
    """Phase -> (variable names, design vector) from a results directory's ``phases/*/solution.json``."""
    from motionspec.results.io import read_json

    out = {}
    for path in sorted(Path(directory).glob("phases/*/solution.json")):
        solution = read_json(path)
        if not (isinstance(solution, dict) and isinstance(solution.get("names"), list)
                and isinstance(solution.get("x"), list)):
            continue
        if all(isinstance(v, (int, float)) for v in solution["x"]):  # null: a non-finite value, no start
            out[path.parent.name] = (solution["names"], solution["x"])
    return out


def _solve(task, phases: list[str] | None, progress: Progress | None, cache: bool | str, guesses=None):
    """(outcomes, None), or (the outcomes kept, the ``Interrupted``) after SIGINT/SIGTERM stopped a phase."""
    from motionspec.nlp.cache import default_cache
    from motionspec.nlp.interrupts import raise_on_signal
    from motionspec.pipeline import solve_task

    try:
        with raise_on_signal():  # Ctrl-C and SIGTERM stop the solve; what was solved is written
            store = default_cache(read_only=cache == "read") if cache else None
            return solve_task(task, progress=progress, cache=store, phases=phases, initial_guesses=guesses), None
    except Interrupted as exc:
        if not exc.outcomes:
            raise
        return exc.outcomes, exc


def _stitched(task, outcomes):
    """The phases on the spec's timeline as one motion (None without a timeline)."""
    if not task.graph.timeline:
        return None
    from motionspec.graph.model import PhaseGraph
    from motionspec.graph.stitch import stitch

    return stitch(PhaseGraph.from_task(task), {o.name: o for o in outcomes})
