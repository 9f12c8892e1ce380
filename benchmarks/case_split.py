"""Where a sweep case's time goes inside a persistent worker: exclusive timers around the pipeline's steps.

``timed_run_case`` is ``study.case.run_case`` with, on its first call in a process, timers wrapped
around the functions below (module attributes replaced in that process only: the benchmark's own
worker processes, never the library).  Each timer counts *exclusive* time (a nested timer's time is
taken out of its caller's), so the parts add up to the case's time in the worker; what no timer covers
is ``other``.  The row gets a ``split.<part>`` column per part (seconds) and ``split.total``.

Used by ``benchmarks/sweep.py --split``.
"""

from __future__ import annotations

import functools
import importlib
import time
from pathlib import Path

# (module, attribute (``Class.method`` for a method), part).  Where a function is imported by name
# into a caller's module, the caller's attribute is the one wrapped.
TARGETS = [
    ("motionspec.api.run", "read_task", "spec: read, validate"),
    ("motionspec.spec.loader", "read_yaml_file", "spec: YAML"),
    ("motionspec.units", "_convert", "spec: pint"),
    ("motionspec.units", "evaluate", "spec: pint"),
    ("motionspec.spec.checks", "semantic_diagnostics", "spec: semantic checks"),
    ("motionspec.builtin.constraints.posture", "solve_posture", "IK postures"),
    ("motionspec.pipeline", "oracle_key", "structure key (spec hash)"),
    ("motionspec.pipeline", "structure_key", "structure key (spec hash)"),
    ("motionspec.pipeline", "check_reused", "oracle check for another subject (guess, random point)"),
    ("motionspec.pipeline", "build_problem", "problem, initial guess"),
    ("motionspec.pipeline", "evaluate_rows", "numeric rows and costs"),
    ("motionspec.pipeline", "evaluate_costs", "numeric rows and costs"),
    ("motionspec.pipeline", "verify_phase", "oracle check vs numeric rows"),
    ("motionspec.compile.pyomo_model", "compile_phase", "Pyomo build"),
    ("motionspec.nlp.build", "build_oracle", "oracle: fingerprint, grouping"),
    ("motionspec.nlp.build", "_make_class", "oracle: CasADi derivatives"),
    ("motionspec.nlp.oracle", "Oracle._jac_pattern", "oracle: sparsity maps"),
    ("motionspec.nlp.oracle", "Oracle._hess_pattern", "oracle: sparsity maps"),
    ("motionspec.nlp.cache", "OracleCache.load", "derivative cache load"),
    ("motionspec.nlp.cache", "OracleCache.store", "derivative cache store"),
    ("motionspec.results.files", "prepare_output", "output folder: check, lock"),
    ("motionspec.results.files", "write_results", "results: files"),
    ("motionspec.results.files", "write_resolved_spec", "results: files"),
    ("motionspec.results.files", "write_phase", "results: files"),
    ("motionspec.compile.sampling", "trajectory_table", "results: trajectory table (contact QP)"),
    ("motionspec.results.files", "add_checks", "plausibility checks"),
    ("motionspec.results.files", "add_ergonomics", "ergonomics"),
    ("motionspec.results.files", "build_manifest", "results: manifest, read-back"),
    ("motionspec.results.manifest", "verify_results", "results: manifest, read-back"),
    ("motionspec.study.case", "result_row", "table row, case.json"),
    ("motionspec.study.case", "write_row", "table row, case.json"),
]
SOLVE = "solve (IPOPT)"


class Timers:
    """Exclusive seconds per part; a stack takes a nested part's time out of its caller's.  ``clock``: wall time
    (``time.perf_counter``, the default) or e.g. the process's CPU time (``time.process_time``)."""

    def __init__(self, clock=time.perf_counter):
        self.clock = clock
        self.parts: dict[str, float] = {}
        self._stack: list[list] = []  # [part, start, time of the children]

    def wrap(self, fn, part: str):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            frame = [part, self.clock(), 0.0]
            self._stack.append(frame)
            try:
                return fn(*args, **kwargs)
            finally:
                self._stack.pop()
                spent = self.clock() - frame[1]
                self.parts[part] = self.parts.get(part, 0.0) + spent - frame[2]
                if self._stack:
                    self._stack[-1][2] += spent

        timed.__wrapped_by_split__ = True
        return timed

    def take(self) -> dict[str, float]:
        parts, self.parts = self.parts, {}
        return parts


TIMERS = Timers()
_installed = False


def install() -> None:
    """Wrap every target once in this process (idempotent)."""
    global _installed
    if _installed:
        return
    for module_name, attribute, part in TARGETS:
        module = importlib.import_module(module_name)
        owner, name = module, attribute
        if "." in attribute:
            cls_name, name = attribute.split(".")
            owner = getattr(module, cls_name)
        fn = getattr(owner, name)
        if not getattr(fn, "__wrapped_by_split__", False):
            setattr(owner, name, TIMERS.wrap(fn, part))
    import motionspec.pipeline as pipeline

    pipeline.SOLVERS = _TimedSolvers(pipeline.SOLVERS)
    _installed = True


class _TimedSolvers:
    """``SOLVERS`` as the pipeline looks a solver up, each route timed as ``SOLVE``."""

    def __init__(self, routes):
        self.routes = routes

    def __getitem__(self, name: str):
        return TIMERS.wrap(self.routes[name], SOLVE)


def timed_run_case(job) -> dict:
    """``run_case(job)`` with its time split into ``split.*`` columns of the row (see the module docstring)."""
    from motionspec.study.case import run_case, write_row

    install()
    TIMERS.take()
    start = time.perf_counter()
    row = run_case(job)
    total = time.perf_counter() - start
    parts = TIMERS.take()
    row.update({f"split.{part}": seconds for part, seconds in parts.items()})
    row["split.other"] = total - sum(parts.values())
    row["split.total"] = total
    write_row(Path(job.directory), row)  # run_case wrote case.json before the split was known
    return row
