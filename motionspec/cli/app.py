"""``motionspec`` commands.  Each is a thin wrapper over the API; heavy imports happen inside."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from motionspec.cli.output import console, handle_errors

app = typer.Typer(
    name="motionspec",
    help="Predict how a person moves when handling a load, from a declarative task spec.\n\n"
    "Exit codes: 0 ok, 1 invalid spec, 2 usage error, 3 solver did not converge, 4 plugin error, 70 internal error, "
    "130/143 interrupted (Ctrl-C/SIGTERM; what was solved is written).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help and usage errors: typer's rich panels import rich.markdown & co. (0.13 s of 0.27)
)
plugins_app = typer.Typer(help="List and inspect installed cost, constraint and skeleton plugins.", no_args_is_help=True)
skeleton_app = typer.Typer(help="Inspect and export skeletons.", no_args_is_help=True)
app.add_typer(plugins_app, name="plugins")
app.add_typer(skeleton_app, name="skeleton")

SpecArg = Annotated[Path, typer.Argument(help="Path of the spec (YAML).", show_default=False)]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", help="Override a spec value: KEY=VALUE, e.g. phases.lift.nodes=80 (repeatable)."),
]
AllowPathOpt = Annotated[
    Optional[list[Path]],
    typer.Option("--allow-path", help="A folder outside the spec's own whose files the spec may read "
                 "(corridors, measured motions; repeatable). See docs/cli.md, 'Limits and file access'.",
                 exists=True, file_okay=False, dir_okay=True),
]


def _version(value: bool) -> None:
    if value:
        from motionspec import __version__

        typer.echo(f"motionspec {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version.")] = False,
) -> None:
    """motionspec command line."""


@app.command()
@handle_errors
def check(
    spec: SpecArg,
    set_: SetOpt = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the result as JSON (for editors and scripts).")] = False,
    allow_path: AllowPathOpt = None,
) -> None:
    """Validate a spec: schema, units, plugin parameters and references to the skeleton."""
    from motionspec.errors import SpecError
    from motionspec.spec.loader import load_spec

    try:
        task = load_spec(spec, set_ or (), allow_paths=allow_path or ())
    except SpecError as exc:
        if json_out:
            import json

            typer.echo(json.dumps({"valid": False, "problems": [d.as_dict() for d in exc.diagnostics]}, indent=2))
            raise typer.Exit(exc.exit_code) from None
        raise
    if json_out:
        import json

        typer.echo(json.dumps({"valid": True, "name": task.name, "phases": list(task.phases)}, indent=2))
        return
    from motionspec.skeleton.build import build_skeleton

    sk = build_skeleton(task.skeleton)
    out = console()
    out.print(f"[green]ok[/green]: {spec} is a valid spec '{task.name}'", highlight=False)
    out.print(f"  skeleton: {sk.name}, {sk.n_dof} DOF, {sk.total_mass:.2f} kg")
    if task.load is not None:
        bounds = task.load.mass_bounds
        mass = f"{task.load.mass_kg:.2f} kg" if bounds is None else f"free in [{bounds[0]:g}, {bounds[1]:g}] kg"
        out.print(f"  load: {task.load.name}, {mass}")
    for name, phase in task.phases.items():
        costs = ", ".join(t.key for t in phase.costs if t.enabled) or "-"
        n_con = sum(1 for t in phase.constraints if t.enabled)
        out.print(f"  phase {name}: {phase.nodes} nodes; costs: {costs}; {n_con} constraint terms")


@app.command()
@handle_errors
def schema(
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Write to this file instead of stdout.")] = None,
    builtin: Annotated[bool, typer.Option("--builtin", help="Only plugins shipped with motionspec (as in docs/).")] = False,
    markdown: Annotated[bool, typer.Option("--markdown", help="Print the human-readable reference instead.")] = False,
) -> None:
    """Print the JSON Schema of specs (with every installed plugin's parameters), for editors."""
    from motionspec.spec.schema import schema_json, spec_schema

    if markdown:
        from motionspec.spec.reference import markdown as to_markdown

        text = to_markdown(spec_schema(builtin_only=builtin)).rstrip("\n")
    else:
        text = schema_json(builtin_only=builtin)
    if output is None:
        typer.echo(text)
    else:
        from motionspec.results.io import write_text

        write_text(output, text + "\n")
        console().print(f"wrote {output}")


BUNDLED_LIFT = "lift_2d.yaml"


def _bundled(name: str) -> Path:
    from importlib import resources

    return Path(str(resources.files("motionspec").joinpath("specs", name)))


@app.command()
@handle_errors
def solve(
    spec: Annotated[Optional[Path], typer.Argument(help="Spec to solve; default: the bundled 2D lift.",
                                                   show_default=False)] = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Result directory "
                                                   "(default: motionspec-results/<task name>, never reused).")] = None,
    set_: SetOpt = None,
    phase: Annotated[Optional[list[str]], typer.Option("--phase", help="Solve only this phase (repeatable).")] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help="Replace results in an existing -o directory.")] = False,
    no_cache: Annotated[bool, typer.Option("--no-cache", help="Do not read or write the derivative cache.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Only print the outcome.")] = False,
    allow_path: AllowPathOpt = None,
) -> None:
    """Solve a task and write trajectories, torques, ground reactions and a summary (exit 3 if not converged)."""
    import time

    from motionspec.api.progress import ConsoleProgress
    from motionspec.api.run import solve_loaded
    from motionspec.cli.output import EXIT_NOT_CONVERGED
    from motionspec.errors import Interrupted
    from motionspec.results.files import default_output
    from motionspec.spec.loader import load_spec

    start = time.perf_counter()
    spec_path = spec if spec is not None else _bundled(BUNDLED_LIFT)
    task = load_spec(spec_path, set_ or (), allow_paths=allow_path or ())
    _known_phases(phase or [], task)  # a usage error (exit 2), before the output directory is made
    out = output if output is not None else default_output(task.name)
    progress = ConsoleProgress(quiet=quiet)
    interrupted = None
    try:
        result = solve_loaded(task, out, source=str(spec_path), overwrite=overwrite, phases=phase,
                              cache=not no_cache, progress=progress, started=start)
    except Interrupted as exc:  # what was solved is written (exc.written), then exit 130 / 143
        if exc.written is None:
            raise
        interrupted, result = exc, exc.written
    progress.report_checks(result.directory / "summary.json")
    progress.report_ergonomics(result.directory / "summary.json")
    progress.report_analysis(result.directory / "summary.json")
    console().print(f"results written to {out}/ (summary.json, phases/*/trajectory.csv)")
    if interrupted is not None:
        _report_interrupt(interrupted, phase or list(task.phases))
    if not result.converged:
        raise typer.Exit(EXIT_NOT_CONVERGED)


def _report_interrupt(exc, requested: list[str]) -> None:
    """Which phases were kept after SIGINT/SIGTERM; exit 130 / 143."""
    kept = [o.name for o in exc.outcomes if o.status.value != "interrupted"]
    stopped = [o.name for o in exc.outcomes if o.status.value == "interrupted"]
    written = {o.name for o in exc.outcomes}
    missing = [name for name in requested if name not in written]
    console(True).print(
        f"interrupted by {exc.signal_name}: kept {len(kept)} solved phase(s)"
        + (f" ({', '.join(kept)})" if kept else "")
        + (f" and the current iterate of {', '.join(stopped)} (status 'interrupted')" if stopped else "")
        + (f"; not solved: {', '.join(missing)}" if missing else ""), style="yellow", markup=False)
    raise typer.Exit(exc.exit_code)


def _known_phases(names: list[str], task) -> None:
    """A usage error (exit 2) naming the first --phase the spec does not have, with a close match."""
    from motionspec.registry.suggest import did_you_mean

    for name in names:
        if name not in task.phases:
            raise typer.BadParameter(f"the spec has no phase {name!r}; {did_you_mean(name, task.phases, 'phase')}",
                                     param_hint="'--phase'")


@app.command("compile")
@handle_errors
def compile_(
    spec: SpecArg,
    phase: Annotated[Optional[str], typer.Option("--phase", help="Phase to compile (default: the first).")] = None,
    pprint: Annotated[bool, typer.Option("--pprint", help="Print every component (named sub-expressions by name).")
                      ] = False,
    nl: Annotated[Optional[Path], typer.Option("--nl", help="Write the model as an AMPL .nl file.")] = None,
    set_: SetOpt = None,
) -> None:
    """Build a phase's Pyomo model; print its size, its components, or export it as an .nl file."""
    from motionspec.compile.problem import build_problem
    from motionspec.compile.pyomo_model import compile_phase
    from motionspec.spec.loader import load_spec

    task = load_spec(spec, set_ or ())
    name = phase or next(iter(task.phases))
    _known_phases([name], task)
    from motionspec.graph.model import phase_conditions

    compiled = compile_phase(build_problem(task, name, extra_constraints=phase_conditions(task, name)))
    m = compiled.model
    if pprint:
        import sys

        from motionspec.compile.inspect import describe

        describe(m, sys.stdout)
    if nl is not None:
        import pyomo.environ  # noqa: F401 - registers Pyomo's writers (the .nl one); the model needs only pyomo.core
        m.write(str(nl), format="nl", io_options={"symbolic_solver_labels": True})
        console().print(f"wrote {nl} (variable and constraint names in {nl.with_suffix('.col')} / .row)")
    import pyomo.core as pyo

    n_expr = sum(len(c) for c in m.component_objects(pyo.Expression, active=True))
    console().print(f"phase {name}: {len(compiled.variables)} variables, {len(compiled.constraints)} constraints, "
                    f"{n_expr} named expressions, {len(compiled.cost_terms)} cost terms")


@app.command()
@handle_errors
def plot(
    output: Annotated[Path, typer.Argument(help="A results directory written by 'motionspec solve'.")],
    fmt: Annotated[Optional[list[str]], typer.Option("--format", help="png and/or svg (repeatable).")] = None,
) -> None:
    """Figures of a solved task: joint angles, torques, stick-figure snapshots, ground reaction and ZMP
    (docs/figures.md); a solve that did not converge gets a NOT CONVERGED banner on every figure."""
    from motionspec.errors import MotionspecError
    from motionspec.results.io import read_json
    from motionspec.results.plots import plot_results

    if not (output / "summary.json").exists():
        raise MotionspecError(f"{output} holds no results (no summary.json); run 'motionspec solve' first")
    paths = plot_results(output, tuple(fmt or ("png", "svg")))
    console().print(f"wrote {len(paths)} files to {output / 'plots'}/")
    failed = [p["name"] for p in read_json(output / "summary.json")["phases"]
              if p.get("status") not in ("optimal", "acceptable")]
    if failed:
        console().print(f"[yellow]not converged ({', '.join(failed)}): every figure carries a NOT CONVERGED "
                        "banner[/yellow]")


@app.command("export")
@handle_errors
def export_cmd(
    output: Annotated[Path, typer.Argument(help="A results directory written by 'motionspec solve'.")],
    fmt: Annotated[str, typer.Option("--format", "-f", help="mot (joint angles, OpenSim), sto (ground reactions, "
                                     "OpenSim), osim (OpenSim model), glb (animated 3D scene), mjcf (MuJoCo model "
                                     "with keyframes) or csv (trajectory table).")],
    path: Annotated[Optional[Path], typer.Option("-o", "--output", help="File to write (default: "
                                                 "OUT/exports/<task>.<ext>).")] = None,
    phase: Annotated[Optional[str], typer.Option("--phase", help="Export this phase's motion (needed when several "
                                                 "phases were solved without a timeline).")] = None,
) -> None:
    """Export a solved motion for OpenSim, MuJoCo or a 3D viewer (docs/exports.md)."""
    from motionspec.api.result import load_result
    from motionspec.results.export import FORMATS

    if fmt not in FORMATS:
        from motionspec.registry.suggest import did_you_mean

        raise typer.BadParameter(f"no export format {fmt!r}; {did_you_mean(fmt, FORMATS, 'format')}",
                                 param_hint="'--format'")
    if not (output / "summary.json").exists():
        from motionspec.errors import MotionspecError

        raise MotionspecError(f"{output} holds no results (no summary.json); run 'motionspec solve' first")
    result = load_result(output)
    written = result.export(fmt, path, phase=phase)
    console().print(f"wrote {written}", markup=False)
    if fmt == "sto":
        from motionspec.results.export.sto import external_loads_path

        loads = external_loads_path(written)
        if loads.exists():
            console().print(f"wrote {loads} (OpenSim ExternalLoads applying it, one force per foot)", markup=False)
    if not result.converged:
        console(True).print(f"warning: the solve did not converge (status {result.status.value}); the exported "
                            "motion is the solver's last iterate, not a solution", style="yellow", markup=False)


@app.command("report")
@handle_errors
def report_cmd(
    output: Annotated[Path, typer.Argument(help="A results directory written by 'motionspec solve'.")],
    path: Annotated[Optional[Path], typer.Option("-o", "--output", help="File to write (default: "
                                                 "OUT/report.html).")] = None,
    measured: Annotated[Optional[list[Path]], typer.Option("--measured", help="Measured joint angles to compare "
                                                           "with (a CSV as 'motionspec compare' reads; repeatable): "
                                                           "an RMSE / r table and the curves overlaid.")] = None,
    radians: Annotated[bool, typer.Option("--radians", help="The measured angles named like the DOFs are in "
                                          "radians, not degrees.")] = False,
) -> None:
    """Write one self-contained HTML page of a solved task: figures, checks, ergonomics, 3D motion, and the
    comparison with measured angles when --measured is given (docs/report.md)."""
    from motionspec.api.result import load_result

    if not (output / "summary.json").exists():
        from motionspec.errors import MotionspecError

        raise MotionspecError(f"{output} holds no results (no summary.json); run 'motionspec solve' first")
    result = load_result(output)
    written = result.report(path, measured=measured or None, radians=radians)
    console().print(f"wrote {written} ({written.stat().st_size / 1e6:.1f} MB); open it in a web browser", markup=False)
    for trial in result.compare(measured, radians=radians) if measured else ():
        console().print(f"measured {trial.source}: overall RMSE {trial.overall_rmse_deg:.2f} deg, r "
                        f"{trial.overall_r:.2f} over {', '.join(trial.rmse_deg)} (read as {trial.assumed})",
                        markup=False)
    if not result.converged:
        console(True).print(f"warning: the solve did not converge (status {result.status.value}); the report "
                            "shows the solver's last iterate under a NOT CONVERGED banner", style="yellow",
                            markup=False)


@app.command()
@handle_errors
def sweep(
    spec: SpecArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="Sweep directory (resumed if it exists).")],
    set_: Annotated[Optional[list[str]], typer.Option("--set", help="KEY=start:step:stop sweeps a value; "
                                                      "KEY=VALUE fixes one (repeatable).")] = None,
    couple: Annotated[Optional[list[str]], typer.Option("--couple", help="NAME=EXPR: a key next to a swept one, "
                                                        "computed from the swept names, e.g. load_jerk=1-effort.")] = None,
    workers: Annotated[int, typer.Option(help="Worker processes (default: the CPU count).")] = 0,
    measured: Annotated[Optional[list[Path]], typer.Option("--measured", help="Measured angles (CSV, degrees) to "
                                                           "rank the cases by RMSE (repeatable).")] = None,
    max_cases: Annotated[int, typer.Option("--max-cases", min=1, help="Refuse a sweep of more cases than this "
                                           "(counted before any is built).")] = 10_000,
    executor: Annotated[str, typer.Option("--executor", help="Where the cases run: 'local' (persistent worker "
                                          "processes) or 'dask' (a Dask cluster, --scheduler).")] = "local",
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="The Dask scheduler's address "
                                                     "(tcp://HOST:PORT), for --executor dask.")] = None,
    retry_failed: Annotated[bool, typer.Option("--retry-failed", help="Solve again the cases an earlier run "
                                               "recorded as failed.")] = False,
    warm_start: Annotated[bool, typer.Option("--warm-start", help="Start each case from the solution of the "
                                             "nearest finished case (in the swept values).")] = False,
    multistart: Annotated[int, typer.Option("--multistart", min=0, help="Starts per case (the best converged one is "
                                            "kept); 0: the spec's sweep.multistart (default 1).")] = 0,
    front: Annotated[bool, typer.Option("--front/--no-front", help="Weighted sums: re-solve a case that another "
                                        "solution beats on its own objective, from that solution.")] = True,
    allow_path: AllowPathOpt = None,
) -> None:
    """Solve one spec for many cases in parallel; write OUT/sweep.csv (resumable; failed cases recorded).

    The cases come from the spec's ``sweep:`` section and from --set/--couple (which replace entries of
    the same key).  Each case is a folder OUT/cases/<hash of its resolved spec>/, solved once.
    """
    import os

    from motionspec.spec.loader import load_spec
    from motionspec.sweep import build_cases, make_executor, merge_options, run_sweep

    allowed = [str(p) for p in allow_path or []]
    section = load_spec(spec, allow_paths=allowed).sweep
    sets = merge_options(section.set_options() if section else [], set_ or [])
    couples = merge_options(section.couple_options() if section else [], couple or [])
    measured = measured or (section.measured if section else [])
    cases = build_cases(sets, couples, max_cases=max_cases, samples=section.samples if section else None,
                        population=section.population if section else None)
    for case in cases[:1]:
        load_spec(spec, case.overrides, allow_paths=allowed)  # a wrong key or value is a spec error before anything runs
    out = console()
    n_workers = workers or (section.workers if section else 0) or os.cpu_count() or 1
    if executor == "local":
        runner = make_executor("local", {"workers": min(n_workers, max(1, len(cases)))})
    elif executor == "dask" and not scheduler:
        raise typer.BadParameter("--executor dask needs --scheduler tcp://HOST:PORT (the address 'dask scheduler' "
                                 "prints)", param_hint="'--scheduler'")
    else:
        runner = make_executor(executor, {"scheduler": scheduler} if scheduler else {})
    out.print(f"{len(cases)} cases on {runner.describe()}", markup=False)

    def report(row: dict, progress) -> None:
        values = " ".join(f"{k.rsplit('.', 1)[-1]}={v:g}" for k, v in row.items()
                          if k not in ("case",) and isinstance(v, float) and "." in k and not k.startswith(
                              ("weight.", "check.")) and not k.endswith(".normalized"))
        if isinstance(row.get("skeleton.subject.sex"), str):
            values = f"{row['skeleton.subject.sex']} {values}"
        extra = f" rmse {row['rmse_deg']:.2f} deg" if "rmse_deg" in row else ""
        kind = f" ({row['kind']})" if row.get("kind") else ""
        out.print(f"[{progress.done}/{progress.total}] {row['case']}{kind} {values}: {row['status']}{extra} "
                  f"| {progress.line()}", markup=False)

    from motionspec.errors import Interrupted
    from motionspec.nlp.interrupts import raise_on_signal

    try:
        with raise_on_signal():  # Ctrl-C and SIGTERM stop the workers; finished cases are kept
            rows = run_sweep(str(spec), cases, output, n_workers, measured=[str(m) for m in measured or []],
                             report=report, allow_paths=allowed, executor=runner, retry_failed=retry_failed,
                             warm_start=warm_start, front=front,
                             multistart=multistart or (section.multistart if section else 1))
    except Interrupted:
        out.print(f"stopped; the finished cases are in {output}/ ({output / 'sweep.csv'}); run the same command "
                  "again to resume the others", markup=False)
        raise
    failed = [r for r in rows if r["status"] == "failed"]
    tables = output / "sweep.csv", output / "sweep.parquet"
    out.print(f"{len(rows)} cases, {len(failed)} failed; table: "
              f"{' and '.join(str(t) for t in tables if t.exists())}", markup=False)
    resolved = [r["case"] for r in rows if r.get("front") == "resolved"]
    dominated = [r["case"] for r in rows if r.get("front") == "dominated"]
    if resolved or dominated:
        out.print(f"front check: {len(resolved)} case(s) re-solved to a better optimum ({', '.join(resolved) or '-'}); "
                  f"{len(dominated)} still beaten by another solution ({', '.join(dominated) or '-'})", markup=False)
    ranked = [r for r in rows if "rmse_deg" in r]
    if ranked:
        best = min(ranked, key=lambda r: r["rmse_deg"])
        out.print(f"lowest error against the measured motion: {best['case']} ({best['rmse_deg']:.2f} deg)")


@app.command("sweep-plot")
@handle_errors
def sweep_plot(
    output: Annotated[Path, typer.Argument(help="A sweep directory written by 'motionspec sweep -o'.")],
    x: Annotated[str, typer.Option("--x", help="The column along the x axis: a swept parameter, e.g. "
                                   "skeleton.subject.stature (or its last part, 'stature').")],
    y: Annotated[str, typer.Option("--y", help="The column plotted: any figure of sweep.csv, e.g. "
                                   "peak_lumbar_moment_n_m, objective, niosh_lifting_index.")],
    by: Annotated[Optional[str], typer.Option("--by", help="A column whose values each get a line, e.g. "
                                              "skeleton.subject.sex.")] = None,
    path: Annotated[Optional[Path], typer.Option("-o", "--out", help="Where to write, without the suffix "
                                                 "(default OUT/plots/Y_vs_X[_by_BY]).")] = None,
) -> None:
    """Plot a column of a sweep's table against a swept parameter, a line per value of --by (PNG and SVG)."""
    from motionspec.study.result import load_study

    written = load_study(output).plot(x, y, by=by, out=path)
    for p in written:
        console().print(f"wrote {p}", markup=False)


@app.command("compare")
@handle_errors
def compare_cmd(
    output: Annotated[Path, typer.Argument(help="A results directory written by 'motionspec solve'.")],
    measured: Annotated[list[Path], typer.Argument(help="Measured joint angles: CSV with 'time' (s) and angle "
                                                   "columns named like the DOFs or derived angles (degrees), or a "
                                                   "trajectory.csv written by motionspec ('q.<dof>', radians).")],
    radians: Annotated[bool, typer.Option("--radians", help="Angles named like the DOFs are in radians, not degrees "
                                          "(motionspec's own 'q.<dof>' columns always are).")] = False,
) -> None:
    """RMSE (degrees) and Pearson r of predicted against measured joint angles, per joint and overall."""
    from rich.table import Table

    from motionspec.analysis.compare import compare, load_prediction, read_table, summarize
    from motionspec.results.io import write_json

    predicted = load_prediction(output)  # refuses a directory without complete results
    results = [compare(predicted, read_table(m), str(m), degrees=not radians) for m in measured]
    for r in results:
        console().print(f"{r.source}: read as {r.assumed}", markup=False)
    table = Table("trial", *[f"{j} RMSE / r" for j in results[0].rmse_deg], "overall RMSE / r", box=None)
    for r in results:
        table.add_row(Path(r.source).name, *[f"{r.rmse_deg[j]:.2f} / {r.pearson_r[j]:.2f}" for j in r.rmse_deg],
                      f"{r.overall_rmse_deg:.2f} / {r.overall_r:.2f}")
    console().print(table)
    stats = summarize(results)
    if len(results) > 1:
        s = stats["overall_rmse_deg"]
        console().print(f"overall RMSE over {s['n']} trials: mean {s['mean']:.2f}, median {s['median']:.2f}, "
                        f"min {s['min']:.2f}, max {s['max']:.2f} deg")
    report = {"trials": [{"source": r.source, "assumed": r.assumed, "rmse_deg": r.rmse_deg, "pearson_r": r.pearson_r,
                          "overall_rmse_deg": r.overall_rmse_deg, "overall_r": r.overall_r} for r in results],
              "summary": stats}
    write_json(output / "comparison.json", report)  # strict JSON: an undefined r is null, not NaN
    console().print(f"wrote {output / 'comparison.json'}")


corridors_app = typer.Typer(help="Data-based velocity corridors (paper 002, eqs. 8-9).", no_args_is_help=True)
app.add_typer(corridors_app, name="corridors")


@corridors_app.command("fit")
@handle_errors
def corridors_fit(
    trials: Annotated[list[Path], typer.Argument(help="Trial CSVs: 'time' (s) and included-angle columns.")],
    predictors: Annotated[Path, typer.Option("--predictors", help="CSV with trial,W,H,A per trial file name.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Corridor file to write.")] = Path("corridors.csv"),
    degrees: Annotated[bool, typer.Option("--degrees", help="The trial angles are in degrees.")] = False,
) -> None:
    """Fit the functional regression of eq. 8 and write the corridor file 'velocity_corridor' reads."""
    from motionspec.analysis.corridors import fit, read_predictors, read_trials
    from motionspec.errors import MotionspecError

    try:
        model = fit(read_trials(trials, degrees), read_predictors(predictors))
    except ValueError as exc:
        raise MotionspecError(str(exc)) from None
    model.write(output)
    console().print(f"wrote {output}: {len(model.coefficients)} angles, {model.n_trials} trials, "
                    f"{len(model.tau)} normalized times")


@plugins_app.command("list")
@handle_errors
def plugins_list(
    kind: Annotated[Optional[str], typer.Option(help="Only this kind: cost, constraint or skeleton.")] = None,
) -> None:
    """Name, kind, origin distribution and summary of every installed plugin."""
    from rich.table import Table

    from motionspec.errors import PluginError
    from motionspec.registry import REGISTRIES

    if kind is not None and kind not in REGISTRIES:
        from motionspec.registry.suggest import did_you_mean

        raise typer.BadParameter(f"no plugin kind {kind!r}; {did_you_mean(kind, REGISTRIES, 'kind')}",
                                 param_hint="'--kind'")
    table = Table(box=None, pad_edge=False)
    for col in ("name", "kind", "distribution", "summary"):
        table.add_column(col)
    broken = []
    for reg_kind, registry in REGISTRIES.items():
        if kind is not None and reg_kind != kind:
            continue
        for entry in registry.entries():
            try:
                summary = registry.get(entry.name).summary()
            except PluginError as exc:
                broken.append(str(exc))
                summary = "[red]failed to load (see below)[/red]"
            table.add_row(entry.name, entry.kind, entry.distribution, summary)
            if entry.note:  # a name collision: the entry is only reachable by its qualified name
                broken.append(f"{entry.kind} {entry.name.split(':', 1)[1]!r} of {entry.distribution} is listed as "
                              f"{entry.name!r}: {entry.note}")
    out = console()
    out.print(table)
    for message in broken:
        console(True).print(f"warning: {message}", style="yellow", markup=False)


@plugins_app.command("show")
@handle_errors
def plugins_show(name: Annotated[str, typer.Argument(help="Plugin name.")]) -> None:
    """The docstring and the parameter schema of a plugin."""
    import inspect
    import json

    from motionspec.errors import PluginError
    from motionspec.registry import REGISTRIES
    from motionspec.registry.suggest import did_you_mean

    matches = [(k, r) for k, r in REGISTRIES.items() if name in r]
    if not matches:
        every = sorted({n for r in REGISTRIES.values() for n in r.names()})
        raise PluginError(f"no plugin named {name!r}; {did_you_mean(name, every, 'plugin')}")
    out = console()
    for kind, registry in matches:
        cls = registry.get(name)
        entry = next(e for e in registry.entries() if e.name == name)
        out.print(f"[bold]{name}[/bold] ({kind}, from {entry.distribution}: {entry.target})")
        out.print(inspect.cleandoc(cls.__doc__ or ""), markup=False)
        out.print("\n[bold]parameters[/bold] (JSON Schema):")
        out.print(json.dumps(cls.Params.model_json_schema(), indent=2), markup=False)


@skeleton_app.command("show")
@handle_errors
def skeleton_show(
    preset: Annotated[str, typer.Argument(help="Preset name, e.g. sagittal-14dof.")],
    stature: Annotated[float, typer.Option(help="Stature (m).")] = 1.755,
    mass: Annotated[float, typer.Option(help="Body mass (kg).")] = 71.8,
    sex: Annotated[str, typer.Option(help="male or female.")] = "male",
) -> None:
    """DOFs, limits, bodies and points of a preset scaled to a subject."""
    import math

    from rich.table import Table

    from motionspec.skeleton.model import JointKind, Skeleton

    sk = Skeleton.from_preset(preset, stature=stature, mass=mass, sex=sex)
    out = console()
    out.print(f"[bold]{sk.description or sk.name}[/bold]: {sk.n_dof} DOF, {sk.total_mass:.3f} kg")
    joints = Table("dof", "type", "parent -> child", "range", "effort limits", box=None)
    for j in sk.joints:
        if j.limits is None:
            rng = "-"
        elif j.kind is JointKind.REVOLUTE:
            rng = f"{math.degrees(j.limits[0]):.0f} .. {math.degrees(j.limits[1]):.0f} deg"
        else:
            rng = f"{j.limits[0]:.3g} .. {j.limits[1]:.3g} m"
        eff = f"{j.effort_limits[0]:.1f} .. {j.effort_limits[1]:.1f}" if j.effort_limits else "(floating base)"
        joints.add_row(j.name, j.kind.value, f"{j.parent} -> {j.child}", rng, eff)
    out.print(joints)
    bodies = Table("body", "mass (kg)", "com (m)", box=None)
    for b in sk.bodies.values():
        bodies.add_row(b.name, f"{b.mass:.3f}", " ".join(f"{c:+.4f}" for c in b.com))
    out.print(bodies)
    points = Table("point", "body", "kind", "radius (m)", box=None)
    for p in sk.points.values():
        points.add_row(p.name, p.body, p.kind, f"{p.radius:.3f}" if p.radius else "")
    out.print(points)
    for source in sk.sources:
        out.print(f"source: {source}", style="dim")


@skeleton_app.command("landmarks")
@handle_errors
def skeleton_landmarks(
    spec: SpecArg,
    set_: SetOpt = None,
    allow_path: AllowPathOpt = None,
) -> None:
    """The landmarks and named quantities a spec's values may use, and its inverse-kinematics postures."""
    from motionspec.spec.loader import load_spec

    task = load_spec(spec, set_ or (), allow_paths=allow_path or ())
    out = console()
    _print_references(out, task)
    _print_ik_postures(out, task)


def _print_references(out, task) -> None:
    from rich.table import Table

    from motionspec.skeleton.landmarks import describe

    refs = task.references
    subject = task.skeleton.subject
    if subject is not None:
        out.print(f"[bold]subject[/bold]: {subject.stature:.4g} m, {subject.mass:.4g} kg, {subject.sex}")
    table = Table("name", "value", "meaning", box=None, title="landmarks (standing, ankles at x = 0 for the presets)")
    for name in sorted(n for n in refs if n not in refs.user):
        value = refs[name]
        meaning = "the held load" if name.startswith("load_") else describe(name)
        table.add_row(name, f"{value:~.4g}", meaning)
    out.print(table)
    if refs.user:
        mine = Table("name", "value (SI)", "written as", box=None, title="quantities of the spec")
        for name, resolved in refs.resolved_user().items():
            mine.add_row(name, f"{resolved['value']:.6g} {resolved['unit']}", str(task.quantities[name]))
        out.print(mine)


def _print_ik_postures(out, task) -> None:
    import math

    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.skeleton.model import JointKind

    skeleton = build_skeleton(task.skeleton)
    load = build_load(task.load, skeleton) if task.load is not None else None
    if skeleton.roles.postures:
        out.print("reference postures: " + ", ".join(skeleton.roles.postures))
    for phase_name, phase in task.phases.items():
        for term in phase.constraints:
            params = getattr(term, "params", None)
            if getattr(params, "ik", None) is None:  # a posture term computed by inverse kinematics
                continue
            plugin = term.plugin()
            q = plugin.guess(skeleton, load)[0][1]
            angles = ", ".join(f"{dof}: {math.degrees(q[dof]):.1f} deg" for dof in skeleton.dof_names
                               if skeleton.joint(dof).kind is JointKind.REVOLUTE)
            out.print(f"[bold]{phase_name}.{term.key}[/bold] at {params.at} (ik, reference "
                      f"{params.ik.reference if isinstance(params.ik.reference, str) else 'given'}): {angles}",
                      highlight=False)


@skeleton_app.command("mjcf")
@handle_errors
def skeleton_mjcf(
    spec: SpecArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="MJCF file to write.")] = Path("model.xml"),
    set_: SetOpt = None,
) -> None:
    """Export the skeleton of a spec (with its load) as MuJoCo MJCF."""
    from motionspec.results.io import write_text
    from motionspec.skeleton.build import build_load, build_skeleton
    from motionspec.spec.loader import load_spec

    task = load_spec(spec, set_ or ())
    sk = build_skeleton(task.skeleton)
    loads = [build_load(task.load, sk)] if task.load is not None else []
    write_text(output, sk.to_mjcf(loads))
    console().print(f"wrote {output} ({sk.n_dof} DOF)")


cache_app = typer.Typer(help="The derivative cache (see docs/cli.md): where it is, how big, clear it.",
                        no_args_is_help=True)
app.add_typer(cache_app, name="cache")


@cache_app.command("info")
@handle_errors
def cache_info() -> None:
    """Location, number and size of the cached derivative entries, and the size bound."""
    import datetime

    from motionspec.nlp.cache import ENV_DIR, ENV_MAX_MB, default_cache

    info = default_cache().info()
    out = console()
    out.print(f"location: {info.directory} (set {ENV_DIR} to move it)", markup=False)
    if info.problem:
        out.print(f"not used: {info.problem}", style="yellow", markup=False)
    out.print(f"entries: {info.entries}, {info.size_bytes / 1e6:.1f} MB of at most {info.max_bytes / 1e6:.0f} MB "
              f"(set {ENV_MAX_MB}); least recently used are evicted first", markup=False)
    if info.newest_use is not None:
        def when(t: float) -> str:
            return datetime.datetime.fromtimestamp(t).isoformat(sep=" ", timespec="seconds")

        out.print(f"last used: {when(info.newest_use)}; least recently used: {when(info.oldest_use)}", markup=False)
    if info.legacy_files:
        out.print(f"{info.legacy_files} file(s) of the old pickle format (never loaded; 'motionspec cache clear' "
                  "removes them)", markup=False)


@cache_app.command("clear")
@handle_errors
def cache_clear() -> None:
    """Remove every cached derivative entry (the next solve of each spec rebuilds its derivatives)."""
    from motionspec.cli.output import EXIT_USAGE
    from motionspec.nlp.cache import default_cache

    cache = default_cache()
    try:
        removed, freed = cache.clear()
    except PermissionError as exc:
        console(True).print(f"error: {exc}", style="red", markup=False)
        raise typer.Exit(EXIT_USAGE) from None
    console().print(f"removed {removed} file(s), {freed / 1e6:.1f} MB, from {cache.directory}", markup=False)


from motionspec.cli.grf import grf as _grf  # noqa: E402 - the command lives in its own module

app.command("grf")(_grf)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
