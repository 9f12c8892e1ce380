"""Progress of a solve on the console: phase steps, solver iterations, outcome.

``motionspec.solve(progress=True)`` and ``motionspec solve`` print the same lines (rich; in Jupyter too).
"""

from __future__ import annotations

import time
from pathlib import Path


def _console():
    from rich.console import Console

    return Console(highlight=False, soft_wrap=True)


class ConsoleProgress:
    """Prints one line per step; solver iterations every ``every`` iterations (every one on a terminal).

    A progress callback of ``pipeline.solve_task``: called as ``(phase, event, data)``.
    """

    def __init__(self, quiet: bool = False, every: int = 10, out=None):
        self.out = out if out is not None else _console()
        self.quiet = quiet
        self.every = 1 if self.out.is_terminal else every
        self._t0 = time.perf_counter()
        self._status = None

    def __call__(self, phase: str, event: str, data: dict) -> None:
        if self.quiet:
            return
        handler = getattr(self, f"_on_{event}", None)
        if handler is not None:
            handler(phase, data)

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
        self.out.print("      iter   objective      infeasibility", style="dim")

    def _on_iteration(self, phase, data):
        it = data["iteration"]
        if it % self.every == 0:
            self.out.print(f"    {it:6d}   {data['objective']:.6e}   {data['infeasibility']:.2e}", highlight=False)

    def _on_done(self, phase, data):
        o = data["outcome"]
        r = o.result
        style = "green" if r.status.value == "optimal" else ("yellow" if r.status.converged else "red")
        t = o.timings
        self.out.print(
            f"[bold]{phase}[/bold]: [{style}]{r.status.value}[/{style}] after {r.iterations} iterations, "
            f"objective {r.objective:.6g}; build {t.get('build_s', 0):.2f} s, derivatives "
            f"{t.get('derivative_setup_s', 0):.2f} s ({o.cache if o.cache != 'off' else 'no cache'}), "
            f"solve {t.get('solve_s', 0):.2f} s"
        )
        free = [f"T = {o.problem.split(r.x)[1]:.4g} s"] if o.problem.free_duration else []
        if o.problem.free_load_mass:
            mass = o.problem.load_mass(r.x)
            free.append(f"load W = {mass * o.problem.skeleton.gravity:.5g} N ({mass:.4g} kg)")
        if free:
            self.out.print(f"    design parameters: {', '.join(free)}", highlight=False)
        if not r.status.converged:
            self.out.print(f"    solver: {r.message}", style="red", markup=False)
            for w in o.rows.worst(5):
                self.out.print(f"    violated: {w['term']} {w['row']}: {w['value']:.4g} outside "
                               f"[{w['lower']}, {w['upper']}] by {w['violation']:.3g}", style="red", markup=False)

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
        lines.append(f"  lumbar load ({where}): peak compression {lumbar['peak_compression_n']:.0f} N, "
                     f"{lumbar['verdict']} ({lumbar['action_limit_n']:.0f} N) for "
                     f"{lumbar['time_above_action_limit_s']:.2f} s; shear {abs(lumbar['peak_shear_n']):.0f} N")
    joints = block.get("strength", {}).get("joints", {})
    top = sorted(joints.items(), key=lambda kv: -kv[1]["peak_percent"])[:3]
    if top:
        lines.append("  percent of strength (peak): " + ", ".join(f"{dof} {j['peak_percent']:.0f} %" for dof, j in top))
    return lines if len(lines) > 1 else []
