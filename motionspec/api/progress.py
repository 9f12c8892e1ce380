"""Progress of a solve on the console: phase k of n with the time left, phase steps, solver iterations, outcome.

``motionspec.solve(progress=True)`` and ``motionspec solve`` print the same lines (rich; in Jupyter too).
``motionspec solve -q`` prints only what went wrong in a phase and the task's final status.

The time left (``PhaseClock``) is estimated for phases solved one at a time (the sequential strategy,
``--phase``): the wall time of the phases finished so far, per unit of their size (``pipeline.phase_size``:
their evaluation nodes), times the size of what is left (the phases
not started and the rest of the current one).  Phases differ in how many iterations they need, so it is a
guide that improves as phases finish, not a promise; before the first phase has finished there is none.
The simultaneous strategy solves one NLP whose iteration count is not known beforehand: its iteration
lines give the time so far and, from the pace so far, the most it can still take (to ``max_iter``).
"""

from __future__ import annotations

import time
from pathlib import Path


def _console():
    from rich.console import Console

    return Console(highlight=False, soft_wrap=True)


def duration(seconds: float) -> str:
    """``42 s``, ``3 min 05 s``, ``1 h 02 min``: a wall time as people read it."""
    seconds = max(0.0, float(seconds))
    if seconds < 60:
        return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {rest:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class PhaseClock:
    """Phase k of n and an estimate of the time left (see the module docstring), from the ``plan`` event's
    solve order and sizes and the wall time of each finished phase."""

    def __init__(self, order: list[str], sizes: dict[str, float], clock=time.perf_counter):
        self.order = list(order)
        self.sizes = {name: max(float(sizes.get(name, 1.0)), 1e-9) for name in self.order}
        self.finished: dict[str, float] = {}  # phase -> wall time (s)
        self.current: str | None = None
        self._clock = clock
        self._started = 0.0

    def start(self, name: str) -> None:
        self.current, self._started = name, self._clock()

    def end(self, name: str, elapsed_s: float) -> None:
        self.finished[name] = float(elapsed_s)
        self.current = None

    @property
    def seconds_per_size(self) -> float | None:
        """Wall time per unit of size over the finished phases (None before one has finished)."""
        if not self.finished:
            return None
        return sum(self.finished.values()) / sum(self.sizes[name] for name in self.finished)

    def remaining_s(self) -> float | None:
        """Seconds left: the phases not finished at the finished ones' pace, less what the current one has
        already taken (not below zero for it); None before a phase has finished."""
        rate = self.seconds_per_size
        if rate is None:
            return None
        left = [name for name in self.order if name not in self.finished]
        later = sum(self.sizes[name] for name in left if name != self.current)
        current = 0.0
        if self.current is not None and self.current not in self.finished:
            current = max(0.0, rate * self.sizes[self.current] - (self._clock() - self._started))
        return rate * later + current

    def describe(self, name: str, index: int, total: int) -> str:
        """``phase 2 of 5: carry (about 1 min 05 s left, from 12 s for 1 phase solved)``."""
        left = self.remaining_s()
        if left is None:
            note = "the time left is estimated once a phase is solved" if total > 1 else ""
        else:
            n = len(self.finished)
            note = (f"about {duration(left)} left, from {duration(sum(self.finished.values()))} for the "
                    f"{n} phase{'s' if n > 1 else ''} solved, scaled by size")
        return f"phase {index} of {total}: {name}" + (f" ({note})" if note else "")


class ConsoleProgress:
    """Prints one line per step; solver iterations every ``every`` iterations (every one on a terminal).

    A progress callback of ``pipeline.solve_task``: called as ``(phase, event, data)``.  ``quiet``: only a
    phase that did not converge (with the solver's message and the worst rows) and the task's final status.
    """

    QUIET_EVENTS = ("done", "finished")

    def __init__(self, quiet: bool = False, every: int = 10, out=None, clock=time.perf_counter):
        self.out = out if out is not None else _console()
        self.quiet = quiet
        self.every = 1 if self.out.is_terminal else every
        self._clock = clock
        self._t0 = clock()
        self._status = None
        self._phases: PhaseClock | None = None
        self._strategy = None
        self._max_iter = None
        self._solve_started = None

    def __call__(self, phase: str, event: str, data: dict) -> None:
        if self.quiet and event not in self.QUIET_EVENTS:
            return
        handler = getattr(self, f"_on_{event}", None)
        if handler is not None:
            handler(phase, data)

    def _on_plan(self, task, data):
        order = list(data["phases"])
        self._strategy, self._max_iter = data.get("strategy"), data.get("max_iter")
        self._phases = PhaseClock(order, data.get("sizes", {}), self._clock)
        if self._strategy == "simultaneous" and len(order) > 1:
            limit = f"; at most {self._max_iter} iterations (max_iter)" if self._max_iter else ""
            self.out.print(f"[bold]{task}[/bold]: {len(order)} phases ({', '.join(order)}) in one NLP (simultaneous "
                           f"strategy): the time left is bounded from the pace of its iterations{limit}")
        elif len(order) > 1:
            self.out.print(f"[bold]{task}[/bold]: {len(order)} phases solved one after another: {', '.join(order)}")

    def _on_phase_start(self, phase, data):
        if self._phases is None or data["total"] < 2:
            return
        self._phases.start(phase)
        self.out.print(f"[bold]{self._phases.describe(phase, data['index'], data['total'])}[/bold]")

    def _on_phase_end(self, phase, data):
        if self._phases is not None:
            self._phases.end(phase, data["elapsed_s"])

    def _on_build(self, phase, data):
        self.out.print(f"[bold]{phase}[/bold]: building the Pyomo model")

    def _on_derivatives(self, phase, data):
        self.out.print(f"[bold]{phase}[/bold]: generating exact derivatives")

    def _on_anchors(self, phase, data):
        self.out.print(f"[bold]{phase}[/bold]: solving each objective alone for the anchor normalization")

    def _on_cache(self, phase, data):
        where = ("reused from an earlier solve of the same structure in this run" if data.get("source") == "memory"
                 else "loaded from the cache")
        self.out.print(f"[bold]{phase}[/bold]: derivatives {where}")

    def _on_solve(self, phase, data):
        self.out.print(f"[bold]{phase}[/bold]: solving with {data['solver']} "
                       f"({data['n_x']} variables, {data['n_g']} constraints)")
        self.out.print("      iter   objective      infeasibility   time", style="dim")
        self._solve_started = self._clock()

    def _on_start(self, phase, data):
        """A multistart's next start (``solver.multistart``): 0 is the usual initial guess."""
        which = "the usual initial guess" if data["index"] == 0 else "a perturbed initial guess"
        self.out.print(f"[bold]{phase}[/bold]: start {data['index']} (of {data['total']}), from {which}")
        self._solve_started = self._clock()

    def _on_start_done(self, phase, data):
        r = data["result"]
        self.out.print(f"    start {data['index']}: {r.status.value} after {r.iterations} iterations, objective "
                       f"{r.objective:.6g} ({r.solve_time_s:.2f} s)", highlight=False)

    def _on_iteration(self, phase, data):
        it = data["iteration"]
        if it % self.every == 0:
            elapsed = self._clock() - (self._solve_started if self._solve_started is not None else self._t0)
            line = f"    {it:6d}   {data['objective']:.6e}   {data['infeasibility']:.2e}   {duration(elapsed)}"
            if self._strategy == "simultaneous" and self._max_iter and it > 0:
                line += f" (at most {duration(elapsed / it * max(0, self._max_iter - it))} left at this pace)"
            self.out.print(line, highlight=False)

    def _on_done(self, phase, data):
        """A solved phase, or the one NLP of a task (``data``'s ``objective`` and ``worst`` rows then are the
        whole task's; its ``outcome`` is the first phase's, for the timings and the status)."""
        o = data["outcome"]
        r = o.result
        if self.quiet and r.status.converged:
            return
        style = "green" if r.status.value == "optimal" else ("yellow" if r.status.converged else "red")
        t = o.timings
        self.out.print(
            f"[bold]{phase}[/bold]: [{style}]{r.status.value}[/{style}] after {r.iterations} iterations, "
            f"objective {data.get('objective', r.objective):.6g}; build {t.get('build_s', 0):.2f} s, derivatives "
            f"{t.get('derivative_setup_s', 0):.2f} s ({o.cache if o.cache != 'off' else 'no cache'}), "
            f"solve {t.get('solve_s', 0):.2f} s"
        )
        free = [f"T = {o.problem.split(r.x)[1]:.4g} s"] if o.problem.free_duration else []
        if o.problem.free_load_mass:
            mass = o.problem.load_mass(r.x)
            free.append(f"load W = {mass * o.problem.skeleton.gravity:.5g} N ({mass:.4g} kg)")
        if free:
            self.out.print(f"    design parameters: {', '.join(free)}", highlight=False)
        multistart = o.extra.get("multistart")
        if multistart is not None and len(multistart["runs"]) > 1:
            self.out.print(f"    {starts_line(multistart)}", highlight=False)
        if not r.status.converged:
            self.out.print(f"    solver: {r.message}", style="red", markup=False)
            for w in data.get("worst", o.rows.worst(5)):
                self.out.print(f"    violated: {w['term']} {w['row']}: {w['value']:.4g} outside "
                               f"[{w['lower']}, {w['upper']}] by {w['violation']:.3g}", style="red", markup=False)

    def _on_finished(self, task, data):
        """The task's final status, printed in quiet mode too: every phase's, or which did not converge."""
        outcomes = data["outcomes"]
        failed = [o for o in outcomes if not o.result.status.converged]
        took = duration(data["elapsed_s"])
        n = f"{len(outcomes)} phase{'s' if len(outcomes) != 1 else ''}"
        if not failed:
            statuses = sorted({o.result.status.value for o in outcomes})
            self.out.print(f"[bold]{task}[/bold]: [green]{' and '.join(statuses)}[/green] ({n} in {took})")
            return
        which = "; ".join(f"{o.name}: {o.result.status.value} after {o.result.iterations} iterations"
                          for o in failed)
        self.out.print(f"[bold]{task}[/bold]: [red]NOT CONVERGED[/red] ({len(failed)} of {n} in {took}: {which})",
                       highlight=False)

    def report_checks(self, summary_path) -> None:
        """The plausibility warnings of the written ``summary.json`` (``checks.warnings``), one line each."""
        import json

        if self.quiet:
            return
        try:
            lines = json.loads(Path(summary_path).read_text(encoding="utf-8"))["checks"]["warnings"]
        except (OSError, ValueError, KeyError, TypeError):
            return
        if not lines:
            self.out.print("plausibility: no warnings (summary.json, 'checks')", style="green")
            return
        self.out.print(f"plausibility: {len(lines)} warning{'s' if len(lines) > 1 else ''} (details in summary.json, "
                       "'checks'; see docs/plausibility.md)", style="yellow")
        shown = 12  # a short list: the rest is in summary.json
        for line in lines[:shown]:
            self.out.print(f"  ! {line}", style="yellow", markup=False, highlight=False)
        if len(lines) > shown:
            self.out.print(f"  ... and {len(lines) - shown} more in summary.json", style="yellow")

    def report_ergonomics(self, summary_path) -> None:
        """The ergonomic indices of the written ``summary.json`` (``ergonomics``): NIOSH lifts, lumbar load,
        the joints nearest their strength (docs/ergonomics.md)."""
        import json

        if self.quiet:
            return
        try:
            block = json.loads(Path(summary_path).read_text(encoding="utf-8"))["ergonomics"]
        except (OSError, ValueError, KeyError, TypeError):
            return
        for line in ergonomics_lines(block):
            self.out.print(line, markup=False, highlight=False)

    def report_analysis(self, summary_path) -> None:
        """What the spec's ``analysis:`` step did (``summary.json`` ``analysis``): a line per analysis; a failed
        or skipped one as a warning on stderr even when quiet (the solve's results are kept either way)."""
        import json

        try:
            block = json.loads(Path(summary_path).read_text(encoding="utf-8")).get("analysis") or {}
        except (OSError, ValueError, AttributeError):
            return
        for name, entry in block.items():
            if not isinstance(entry, dict):
                continue
            if entry.get("status") == "ok":
                if not self.quiet:
                    bad = entry.get("infeasible_frames", 0)
                    self.out.print(f"analysis {name}: {entry.get('frames')} frames of {entry.get('motion')} -> "
                                   f"{', '.join(entry.get('files', []))}"
                                   + (f"; contact cannot carry the motion at {bad} frames (flagged)" if bad else ""),
                                   markup=False, highlight=False)
                continue
            from rich.console import Console

            Console(stderr=True, highlight=False, soft_wrap=True).print(f"warning: analysis {name} {entry.get('status')}: {entry.get('error')}; the solve's "
                                "results are kept (summary.json 'analysis')", style="yellow", markup=False)


def starts_line(multistart: dict) -> str:
    """A multistart in one line: which start was kept, each start's status, iterations, objective (and weight)."""
    def run(r: dict) -> str:
        objective = "-" if r.get("objective") is None else f"{r['objective']:.6g}"
        weight = f", W = {r['load_weight_N']:.4g} N" if r.get("load_weight_N") is not None else ""
        return f"{r['start']}: {r['status']} {r['iterations']} it {objective}{weight}"

    return (f"{len(multistart['runs'])} starts, kept start {multistart['kept']}: "
            + "; ".join(run(r) for r in multistart["runs"]))


def ergonomics_lines(block: dict) -> list[str]:
    """The console's summary of a task's ``ergonomics`` block, one line per index."""
    lines = ["ergonomics (summary.json, 'ergonomics'; docs/ergonomics.md):"]
    inputs = block.get("inputs", {})
    niosh = inputs.get("niosh", {})
    defaults = [d.split(".", 1)[1] for d in inputs.get("defaults", []) if d.startswith("niosh.")]
    task = (f"{niosh.get('frequency_per_min', 0):.3g}/min, {niosh.get('duration')} duration, "
            f"{niosh.get('coupling')} coupling" + (f" ({', '.join(defaults)}: defaults, set them in 'ergonomics: "
                                                    "niosh:')" if defaults else ""))
    for lift in block.get("niosh", {}).get("lifts", []):
        o, d = lift["origin"], lift["destination"]
        li = lift["lifting_index"]
        verdict = (f"lifting index {li:.2f}" + (" (> 1: increased risk)" if li > 1 else "")
                   if li is not None else "outside the equation's range (a multiplier is 0)")
        other = "destination" if lift["governing"] == "origin" else "origin"
        if lift[other]["lifting_index"] is None:
            verdict += f" ({other} outside the equation's range: a multiplier is 0)"
        lines.append(f"  NIOSH {lift['phase']}: RWL {lift['rwl_kg']:.1f} kg for {lift['load_kg']:.1f} kg, {verdict}; "
                     f"H {100 * o['h_m']:.0f} -> {100 * d['h_m']:.0f} cm, V {100 * o['v_m']:.0f} -> "
                     f"{100 * d['v_m']:.0f} cm; {task}")
    lumbar = block.get("lumbar")
    if lumbar:
        where = lumbar["joint"] + (", not L5/S1" if "not L5/S1" in lumbar.get("level", "") else "")
        above_maximum = "maximum permissible" in lumbar["verdict"]  # name the limit the verdict is about
        limit, seconds = ((lumbar["maximum_permissible_limit_n"], lumbar["time_above_maximum_permissible_limit_s"])
                          if above_maximum else (lumbar["action_limit_n"], lumbar["time_above_action_limit_s"]))
        lines.append(f"  lumbar load ({where}): peak compression {lumbar['peak_compression_n']:.0f} N, "
                     f"{lumbar['verdict']} ({limit:.0f} N) for {seconds:.2f} s"
                     + (f" (above the action limit, {lumbar['action_limit_n']:.0f} N, for "
                        f"{lumbar['time_above_action_limit_s']:.2f} s)" if above_maximum else "")
                     + f"; shear {abs(lumbar['peak_shear_n']):.0f} N")
    joints = block.get("strength", {}).get("joints", {})
    top = sorted(joints.items(), key=lambda kv: -kv[1]["peak_percent"])[:3]
    if top:
        lines.append("  percent of strength (peak): " + ", ".join(f"{dof} {j['peak_percent']:.0f} %" for dof, j in top))
    return lines if len(lines) > 1 else []
