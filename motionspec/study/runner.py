"""Run (or resume) a study: anchors, cases and the front check on an executor; the journal and the table.

Every solve is a case folder ``OUT/cases/<key>/`` named by the hash of its resolved spec
(``study.keys``); its ``case.json``, written last, says it is finished.  A run first reads what is
there: a finished case is never solved again, a failed one only with ``retry_failed``, anything else
(never started, or cut off by a killed run) is solved.  So a study killed at any point (the parent or a
worker, even by SIGKILL) resumes with the same command and ends with every case solved exactly once.
``OUT/journal.jsonl`` records each start and end (with the process), for progress and post-mortems.

The rounds, each on the executor:

1. the anchors of anchor-normalized weighted sums, as cases of their own (the case's spec with one
   term's weight 1, the others 0, no normalization), shared by every case whose spec differs only in
   weights (they hash alike);
2. the cases, with the anchors' scales as fixed normalization; with ``warm_start`` each case starts
   from the solution of the nearest finished case in the swept parameters (scaled by their ranges);
3. the front check (``study.front``) for weighted sums: a case another point beats on its own
   objective is re-solved from that point's solution (``OUT/resolve/<key>/``, with IPOPT the
   options ``RESOLVE_IPOPT``); the better result replaces the case's folder (``resolved_from``, ``resolves``,
   ``first_objective`` in its row), in rounds until no re-solve improves (each case at most
   ``MAX_RESOLVES`` times over all runs).  The row then says ``front: ok``, ``resolved``, or
   ``dominated`` if another solution still beats it.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path

from motionspec.errors import SpecError
from motionspec.registry.executors import ExecutorPlugin, LostJob
from motionspec.study.case import CASE_FILE, MULTISTART_SCALE, Job, run_case, write_row
from motionspec.study.front import better_point, weights_of
from motionspec.study.keys import case_key
from motionspec.study.progress import StudyProgress

JOURNAL = "journal.jsonl"
# The front check's re-solves (IPOPT).  Measured on the bundled weight sweep: a normalized weighted sum
# is small (0.006 at w = (0, 1)) and at the default tol 1e-6 IPOPT stops before the optimum (load jerk
# 99.60 instead of 99.32 m^2/s^5); and from a warm start the default barrier (mu_init 1e-3, bound_push
# 1e-2) first pushes the point back into the interior and then finds the same local optimum again
# (w = (0.2, 0.8) from the w = (0.3, 0.7) solution: F 0.12081 -> 0.12081; with the options below 0.10973).
RESOLVE_TOL = 1e-9
RESOLVE_IPOPT = {"tol": RESOLVE_TOL, "mu_init": 1e-7, "bound_push": 1e-8, "bound_frac": 1e-8}
MAX_RESOLVES = 3  # front-check re-solves of one case, over all runs of a study
Report = Callable[[dict, StudyProgress], None]


@dataclass(frozen=True)
class CaseSpec:
    """A case as the sweep builds it: its label, the swept values and its ``--set`` overrides."""

    label: str
    values: dict
    overrides: list[str]


@dataclass
class Study:
    spec_path: str
    out: Path
    executor: ExecutorPlugin
    extra: list[str]
    measured: list[str]
    allow_paths: list[str]
    retry_failed: bool = False
    warm_start: bool = False
    front: bool = True
    report: Report | None = None
    fn: Callable[[Job], dict] | None = None  # what the executor runs (tests replace it); run_case by default
    multistart: int = 1  # starts per case (not per anchor or re-solve); the best converged one is kept

    def __post_init__(self):
        self.rows: dict[str, dict] = {}   # key -> row of every finished (or failed) solve
        self.anchors_of: dict[str, dict[str, str]] = {}  # case key -> {phase: its objective's key prefix}
        self.solver = ""  # the solver of the first valid case (the front check's options depend on it)
        self.progress = StudyProgress(0)

    # ---------------------------------------------------------------- the rounds
    def run(self, cases: list[CaseSpec]) -> list[dict]:
        """Every round (see the module docstring); the rows in case order.  The executor is closed at the end."""
        try:
            return self._run(cases)
        finally:
            self.executor.close()

    def _run(self, cases: list[CaseSpec]) -> list[dict]:
        self.out.mkdir(parents=True, exist_ok=True)
        jobs, anchor_jobs, invalid = self._plan(cases)
        self.progress = StudyProgress(len(jobs) + len(anchor_jobs) + len(invalid))
        for job, row in invalid:
            self._record(job, row, here=False)
        self._round(list(anchor_jobs.values()))
        tables = self._anchor_tables(anchor_jobs)
        if tables:
            from motionspec.results.io import write_json

            write_json(self.out / "anchors.json", tables)
        jobs = [self._with_scales(job, tables) for job in jobs]
        self._round(jobs, warm=self.warm_start)
        ordered = [self.rows[job.key] for job in jobs] + [row for _, row in invalid]
        by_label = {c.label: i for i, c in enumerate(cases)}
        ordered.sort(key=lambda r: by_label.get(r["case"], len(by_label)))
        _normalize(ordered, tables)
        if self.front:
            ordered = self._front(ordered, jobs, [self.rows[j.key] for j in anchor_jobs.values()], tables)
        return ordered

    def _plan(self, cases: list[CaseSpec]):
        """The case jobs (keys from their resolved specs), the anchor jobs by key, the cases whose spec is invalid."""
        from motionspec.spec.loader import load_spec

        jobs, anchors, invalid = [], {}, []
        structures: list[tuple[str, ...]] = []  # per case job: its phases' derivative-cache keys
        anchor_keys: dict[tuple[str, ...], str] = {}  # effective overrides -> key: weight cases share anchors
        for case in cases:
            overrides = list(case.overrides) + self.extra
            try:
                task = load_spec(self.spec_path, overrides, allow_paths=self.allow_paths)
            except SpecError as exc:
                key = "invalid-" + case_key_of_text(overrides)
                job = self._job(key, case.label, case.values, overrides)
                invalid.append((job, {"case": case.label, "key": key, **case.values, "status": "failed",
                                      "error": f"SpecError: {exc}"}))
                continue
            how = ({"multistart": self.multistart, "scale": MULTISTART_SCALE, "perturbation": "ranges"}
                   if self.multistart > 1 else None)  # "ranges": nlp.multistart.perturbed (not the earlier scheme)
            job = replace(self._job(case_key(task, how), case.label, case.values, overrides), multistart=self.multistart)
            self.solver = self.solver or task.solver.name
            for phase, prefix, term, anchor_overrides in anchor_specs(task, overrides):
                effective = tuple(_replaced(anchor_overrides))
                if effective not in anchor_keys:
                    anchor_keys[effective] = case_key(load_spec(self.spec_path, list(effective),
                                                                allow_paths=self.allow_paths))
                key = anchor_keys[effective]
                anchors.setdefault(key, replace(self._job(key, f"anchor.{phase}.{term}", {}, list(effective)),
                                                kind="anchor"))
                self.anchors_of.setdefault(job.key, {})[phase] = prefix
            jobs.append(job)
            structures.append(structure_of(task))
        shared = Counter(structures)
        jobs = [job if shared[structure] > 1 or job.key in self.anchors_of else replace(job, store_derivatives=False)
                for job, structure in zip(jobs, structures)]
        return jobs, anchors, invalid

    def _job(self, key: str, label: str, values: dict, overrides: list[str]) -> Job:
        return Job(key, label, dict(values), overrides, self.spec_path, str(self.out / "cases" / key),
                   list(self.measured), list(self.allow_paths))

    def _anchor_tables(self, anchor_jobs: dict[str, Job]) -> dict:
        """phase -> the anchor table (values, status, min, max) of the anchors solved in round 1, per anchor set."""
        from motionspec.nlp.anchors import Anchors

        tables: dict[str, dict] = {}
        grouped: dict[tuple, dict[str, dict]] = {}
        for job in anchor_jobs.values():
            _, phase, term = job.label.split(".", 2)
            grouped.setdefault((phase,), {})[term] = self.rows[job.key]
        for (phase,), by_term in grouped.items():
            terms = list(by_term)
            values = {t: {u: by_term[t].get(u, by_term[t].get(f"{phase}.{u}")) for u in terms} for t in terms}
            if any(v is None for row in values.values() for v in row.values()):
                continue  # an anchor failed: the cases keep 'normalize: anchor' and solve their own
            anchors = Anchors(terms, values, {t: by_term[t]["status"] for t in terms})
            tables[phase] = anchors.as_dict() | {"scales": anchors.scales()}
        return tables

    def _with_scales(self, job: Job, tables: dict) -> Job:
        """The job with its anchors' scales as fixed normalization (``normalize: {term: scale}``)."""
        phases = self.anchors_of.get(job.key)
        if not phases:
            return job
        extra = [f"{prefix}.weighted_sum.normalize={json.dumps(tables[phase]['scales'])}"
                 for phase, prefix in phases.items() if phase in tables]
        return replace(job, overrides=job.overrides + extra)

    def _round(self, jobs: list[Job], warm: bool = False) -> None:
        todo, keys = [], set()
        for job in jobs:
            if job.key in keys:  # two spellings of one case: solved once
                continue
            keys.add(job.key)
            previous = read_row(Path(job.directory))
            if previous is not None and (previous.get("status") != "failed" or not self.retry_failed):
                self._record(job, previous, here=False)
            else:
                todo.append(job)
        if todo:
            self.executor.run(self.fn or run_case, self._dispatch(todo, warm), self._done)

    def _dispatch(self, jobs: list[Job], warm: bool) -> Iterator[Job]:
        """The jobs one at a time as the executor can start them, each (with ``warm``) given the nearest
        finished case's folder as its warm start."""
        ranges = _ranges([j.values for j in jobs] + [r for r in self.rows.values()])
        for job in jobs:
            if warm:
                source = nearest(job.values, [r for r in self.rows.values() if _usable(r)], ranges)
                if source is not None:
                    job = replace(job, warm_start=str(self.out / "cases" / source["key"]), warm_from=source["case"])
            (Path(job.directory) / CASE_FILE).unlink(missing_ok=True)  # a failed row retried must not stand
            self._journal("start", job)
            self.progress.start()
            yield job

    def _done(self, job: Job, value) -> None:
        if isinstance(value, LostJob):
            value = {"case": job.label, "key": job.key, **job.values, "status": "failed", "error": value.reason}
            write_row(Path(job.directory), value)
        self._journal("failed" if value.get("status") == "failed" else "done", job)
        self._record(job, value, here=True)

    def _record(self, job: Job, row: dict, here: bool) -> None:
        if job.kind != "resolve":
            self.rows[job.key] = row
        self.progress.finish(row.get("status") == "failed", here=here)
        if here:
            self.progress.workers = self.executor.workers()
        if self.report:
            self.report(row, self.progress)

    def _journal(self, event: str, job: Job) -> None:
        from motionspec.results.io import append_json_line

        append_json_line(self.out / JOURNAL, {"event": event, "key": job.key, "case": job.label, "kind": job.kind,
                                              "time": time.time(), "pid": os.getpid()})

    # ---------------------------------------------------------------- the front
    def _front(self, ordered: list[dict], jobs: list[Job], anchor_rows: list[dict], tables: dict) -> list[dict]:
        """Re-solve the improvable weighted-sum cases from the better point, in rounds until none improves
        (a re-solved case can make its neighbours beaten); each case at most ``MAX_RESOLVES`` times over
        all runs."""
        _normalize(anchor_rows, tables)
        by_key = {job.key: job for job in jobs}
        problem_of = _problem_of(jobs)
        for _ in range(MAX_RESOLVES * len(jobs)):  # an improvement can make a neighbour beaten: a cascade
            points = [r for r in ordered + anchor_rows if _usable(r)]
            resolve = []
            for row in ordered:
                if not _usable(row) or not weights_of(row) or row.get("key") not in by_key:
                    continue
                found = better_point(row, [p for p in points if problem_of(p) == problem_of(row)])
                if found is None or row.get("resolves", 0) >= MAX_RESOLVES:
                    continue
                job, point = by_key[row["key"]], found[0]
                resolve.append(replace(job, kind="resolve", multistart=1, directory=str(self.out / "resolve" / job.key),
                                       overrides=job.overrides + self._resolve_options(),
                                       warm_start=str(self.out / "cases" / point["key"]), warm_from=point["case"]))
            if not resolve:
                break
            self.progress.add(len(resolve))
            self.retry_failed, saved = True, self.retry_failed  # a re-solve always runs
            try:
                self._round(resolve)
            finally:
                self.retry_failed = saved
            improved = [self._adopt(job, tables) for job in resolve]
            ordered = [self.rows.get(r.get("key"), r) for r in ordered]
            _normalize(ordered, tables)
            if not any(improved):
                break
        points = [r for r in ordered + anchor_rows if _usable(r)]
        for row in ordered:
            if not _usable(row) or not weights_of(row):
                continue
            same = [p for p in points if problem_of(p) == problem_of(row)]
            verdict = "dominated" if better_point(row, same) is not None else (
                "resolved" if row.get("resolved_from") else "ok")
            if row.get("front") != verdict:
                row["front"] = verdict
                write_row(self.out / "cases" / row["key"], row)
        return ordered

    def _resolve_options(self) -> list[str]:
        """The re-solve's solver options (``RESOLVE_IPOPT`` for IPOPT; other solvers keep their own)."""
        if self.solver != "ipopt":
            return []
        return [f"solver.options.{name}={value}" for name, value in RESOLVE_IPOPT.items()]

    def _adopt(self, job: Job, tables: dict) -> bool:
        """Keep the re-solve if it is better on the case's own objective (True); count the re-solve either way."""
        from motionspec.study.front import weighted

        old = self.rows[job.key]
        new = read_row(Path(job.directory))
        _normalize([old] + ([new] if new else []), tables)
        weights = weights_of(old)
        better = (new is not None and _usable(new) and weighted(new, weights) is not None
                  and weighted(new, weights) < weighted(old, weights))
        target = self.out / "cases" / job.key
        resolves = old.get("resolves", 0) + 1
        if better:
            new = {**new, "resolved_from": job.warm_from, "resolves": resolves,
                   "first_objective": old.get("first_objective", old.get("objective"))}
            for key in ("kind", "warm_start"):
                new.pop(key, None)
            write_row(Path(job.directory), new)
            retired = self.out / "resolve" / f"{job.key}.old"
            shutil.rmtree(retired, ignore_errors=True)
            os.replace(target, retired)
            os.replace(job.directory, target)
            shutil.rmtree(retired, ignore_errors=True)
            self.rows[job.key] = new
        else:
            old = {**old, "resolves": resolves}
            write_row(target, old)
            shutil.rmtree(job.directory, ignore_errors=True)
            self.rows[job.key] = old
        return better


def structure_of(task) -> tuple[str, ...]:
    """The derivative-cache keys of a task's phases (``nlp.subject.structure_key``, without the phase graph's
    conditions): cases with equal ones share their oracles, so a case whose structure no other case of the
    study has (a subject sweep of a phase with a term that is not subject-parametric: the subject's lengths
    and masses are then constants of the NLP) reads the cache but stores nothing: its entry would serve no
    other case and push the user's entries out of the bounded cache (0.2 s per case for the 2D lift,
    measured; docs/performance.md, "Sweeps").  The subjects of a subject-parametric phase share one key."""
    from motionspec.nlp.subject import structure_key

    return tuple(structure_key(task, name) for name in task.phases)


def _replaced(overrides: list[str]) -> list[str]:
    """``KEY=VALUE`` overrides with a later one of the same KEY replacing an earlier (same spec, one spelling)."""
    seen, kept = set(), []
    for text in reversed(overrides):
        key = text.partition("=")[0].strip()
        if key not in seen:
            seen.add(key)
            kept.append(text)
    return kept[::-1]


def anchor_specs(task, overrides: list[str]) -> list[tuple[str, str, str, list[str]]]:
    """(phase, objective key prefix, term, overrides) of each anchor solve a task's anchor-normalized
    weighted sums need."""
    out = []
    for name in task.phases:
        objective = task.objective_of(name)
        if objective.normalization() != "anchor":
            continue
        prefix = f"phases.{name}.objective" if "objective" in task.phases[name].model_fields_set else "objective"
        terms = list(objective.weighted_sum.terms)
        for term in terms:
            weights = [f"{prefix}.weighted_sum.terms.{t}={1.0 if t == term else 0.0}" for t in terms]
            out.append((name, prefix, term, list(overrides) + weights + [f"{prefix}.weighted_sum.normalize=none"]))
    return out


def case_key_of_text(overrides: list[str]) -> str:
    """A key for a case whose spec does not validate: the hash of its overrides."""
    import hashlib

    return hashlib.sha256("\n".join(overrides).encode("utf-8")).hexdigest()[:16]


def read_row(directory: Path) -> dict | None:
    """The row a case folder's ``case.json`` holds, or None (not run, or cut off: a truncated or foreign file)."""
    from motionspec.results.io import read_json

    try:
        row = read_json(directory / CASE_FILE)
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(row, dict) or row.get("case") is None or row.get("status") is None:
        return None
    return row


def _usable(row: dict) -> bool:
    """A solution worth starting from or comparing with: solved, and converged."""
    return row.get("status") in ("optimal", "acceptable")


def _ranges(values: list[dict]) -> dict[str, float]:
    """Swept key -> the span of its values (the scale of the nearest-case distance)."""
    spans = {}
    keys = {k for v in values for k, x in v.items() if isinstance(x, (int, float)) and not isinstance(x, bool)}
    for key in keys:
        xs = [v[key] for v in values if isinstance(v.get(key), (int, float))]
        spans[key] = (max(xs) - min(xs)) or 1.0
    return spans


def nearest(values: dict, rows: list[dict], ranges: dict[str, float]) -> dict | None:
    """The row closest to ``values`` in the swept parameters (each scaled by its range), or None."""
    keys = [k for k, v in values.items() if isinstance(v, (int, float)) and k in ranges]
    best, best_d = None, None
    for row in rows:
        if row.get("kind") == "anchor" or not all(isinstance(row.get(k), (int, float)) for k in keys) or not keys:
            continue
        d = sum(((row[k] - values[k]) / ranges[k]) ** 2 for k in keys)
        if best_d is None or d < best_d:
            best, best_d = row, d
    return best


def _normalize(rows: list[dict], tables: dict) -> None:
    """Normalized term values (eq. 6) from the anchors: (J - J_min) / (J_max - J_min)."""
    for row in rows:
        for table in tables.values():
            for term, low in table["min"].items():
                span = table["max"][term] - low
                if isinstance(row.get(term), (int, float)) and span:
                    row[f"{term}.normalized"] = (row[term] - low) / span


def _problem_of(jobs: list[Job]):
    """row -> the values of the swept keys that change the problem (not the objective's weights).

    The front check compares the weighted objective of points of one problem only: a case of a sweep over
    the subject, the load or a strength percentile has other constraints than its neighbour, so a lower
    objective there says nothing about this case's optimum."""
    swept = sorted({key for job in jobs for key in job.values})
    problem_keys = [k for k in swept if not _is_weight_key(k)]
    return lambda row: tuple(repr(row.get(k)) for k in problem_keys)


def _is_weight_key(key: str) -> bool:
    """Whether a swept key only re-weights the objective (``objective.weighted_sum.terms.effort``,
    ``phases.lift.objective...``, ``phases.lift.costs[0].weight``)."""
    return "objective" in key.split(".") or key.endswith(".weight")
