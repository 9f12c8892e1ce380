"""Hostile and unlucky inputs (issue 9): a spec reads only what its task needs, every resource is bounded,
no NaN or infinity passes ``check``, and a plugin cannot end the process while it is imported.

Each test reproduces a failure seen on the old code: ``velocity_corridor: {file: /etc/shadow}`` printed the
file, a 342-byte alias bomb ran for minutes, deep nesting ended in RecursionError (exit 70), a 10-million-case
sweep ran out of memory, ``duration: 1e308`` passed ``check``, and a plugin calling ``sys.exit(0)`` at import
made ``check`` exit 0 with no output.  Most run in-process; the few CLI runs check exit codes and output.
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from pathlib import Path

import pytest

from conftest import SPECS, one_phase_spec
from motionspec.errors import PluginError, SpecError
from motionspec.spec.loader import load_spec, load_spec_text, validate_data

CORRIDOR = "angle,tau,mean,sd\nalpha_knee,0,1.0,0.1\nalpha_knee,1,1.0,0.1\n"


def _with_corridors(spec_dir: Path, *files: str) -> Path:
    """The bundled five-link MOO spec, copied into ``spec_dir`` with one velocity_corridor entry per file."""
    text = (SPECS / "lift_2d_moo.yaml").read_text()
    entries = "".join(f"      - name: velocity_corridor\n        params: {{file: {json.dumps(f)}}}\n" for f in files)
    assert "    constraints:\n" in text
    path = spec_dir / "spec.yaml"
    path.write_text(text.replace("    constraints:\n", "    constraints:\n" + entries, 1))
    return path


def _problems(path: Path, **kwargs) -> list:
    with pytest.raises(SpecError) as info:
        load_spec(path, **kwargs)
    return info.value.diagnostics


def _rendered(diagnostics) -> str:
    return "\n".join(f"{d.where} {d.message} {d.hint}" for d in diagnostics)


# ------------------------------------------------------------------ files a spec names
def test_etc_passwd_through_a_corridor_file_is_refused_without_its_contents(tmp_path):
    passwd = Path("/etc/passwd").read_text().splitlines()
    (d,) = _problems(_with_corridors(tmp_path, "/etc/passwd"))
    assert "outside the spec's folder" in d.message and "--allow-path" in d.message
    assert d.dotted_path.endswith("params.file") and d.line is not None
    assert not any(line.split(":")[0] + ":" in _rendered([d]) for line in passwd if line), "a line of the file leaked"


def test_an_allowed_file_that_is_no_corridor_shows_one_short_excerpt_at_most(tmp_path):
    """Old code: each line became an 'angle' and 23 of 24 lines of /etc/shadow were printed as unknown names."""
    passwd = [line for line in Path("/etc/passwd").read_text().splitlines() if line]
    (d,) = _problems(_with_corridors(tmp_path, "/etc/passwd"), allow_paths=["/etc"])
    text = _rendered([d])
    assert "not a corridor header" in text
    assert sum(line[:20] in text for line in passwd[1:]) == 0  # nothing beyond the first line
    assert len(d.message) < 400


def test_a_damaged_corridor_in_the_spec_folder_names_the_line_with_an_escaped_excerpt(tmp_path):
    secret = "x" * 200
    (tmp_path / "c.csv").write_text(CORRIDOR + f"alpha_knee,0.5,\x1b[2J{secret}\n")
    (d,) = _problems(_with_corridors(tmp_path, "c.csv"))
    assert "c.csv:4" in d.message and "\\x1b" in d.message and secret not in d.message


@pytest.mark.parametrize("name", ["../outside/c.csv", "link.csv"])
def test_a_path_leaving_the_spec_folder_needs_allow_path(tmp_path, name):
    spec_dir, outside = tmp_path / "spec", tmp_path / "outside"
    spec_dir.mkdir()
    outside.mkdir()
    (outside / "c.csv").write_text(CORRIDOR)
    (spec_dir / "link.csv").symlink_to(outside / "c.csv")  # a symbolic link is followed before the check
    spec = _with_corridors(spec_dir, name)
    (d,) = _problems(spec)
    assert "outside the spec's folder" in d.message
    task = load_spec(spec, allow_paths=[outside])
    corridor = next(t for t in task.phases["lift"].constraints if t.name == "velocity_corridor")
    assert corridor.params.file == (outside / "c.csv").resolve()


def test_a_relative_path_inside_the_spec_folder_needs_nothing(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "c.csv").write_text(CORRIDOR)
    task = load_spec(_with_corridors(tmp_path, "data/c.csv"))
    assert task.phases["lift"].constraints[0].params.file == (tmp_path / "data" / "c.csv").resolve()


def test_devices_and_pipes_are_refused_fast(tmp_path):
    """/dev/zero used to eat memory and a pipe (/dev/stdin) to hang ``check``."""
    os.mkfifo(tmp_path / "pipe.csv")  # no writer: opening it for reading would block forever
    start = time.perf_counter()
    problems = _problems(_with_corridors(tmp_path, "pipe.csv", "/dev/zero", "/dev/stdin"), allow_paths=["/dev"])
    assert time.perf_counter() - start < 5
    text = _rendered(problems)
    assert "pipe.csv is not a regular file (a pipe)" in text
    assert "/dev/zero is not a regular file (a character device)" in text
    assert len(problems) == 3  # /dev/stdin: a device, or (a pipe under pytest) a path outside /dev


def test_a_data_file_above_the_size_limit_is_refused(tmp_path, monkeypatch):
    (tmp_path / "big.csv").write_text(CORRIDOR + "alpha_knee,0.5,1.0,0.1\n" * 100)
    monkeypatch.setenv("MOTIONSPEC_MAX_DATA_FILE_MB", "0.001")
    (d,) = _problems(_with_corridors(tmp_path, "big.csv"))
    assert "above the 0.001 MB limit" in d.message and "MOTIONSPEC_MAX_DATA_FILE_MB" in d.message


def test_measured_files_of_a_sweep_are_confined_and_checked_before_any_case(tmp_path):
    from motionspec.sweep import Case, run_sweep

    spec = tmp_path / "moo.yaml"
    spec.write_text((SPECS / "lift_2d_moo.yaml").read_text().replace(
        "sweep:", "sweep:\n  measured: [/etc/passwd]", 1))
    (d,) = _problems(spec)
    assert d.dotted_path.startswith("sweep.measured") and "outside the spec's folder" in d.message
    os.mkfifo(tmp_path / "trial.csv")
    start = time.perf_counter()
    with pytest.raises(SpecError, match="not a regular file"):
        run_sweep(str(SPECS / "lift_2d_moo.yaml"), [Case("c", {}, [])], tmp_path / "out", 1,
                  measured=[str(tmp_path / "trial.csv")])
    assert time.perf_counter() - start < 5 and not (tmp_path / "out").exists()


def test_cli_allow_path_opens_a_folder_and_refuses_without_echo(run_cli, tmp_path):
    spec_dir, outside = tmp_path / "spec", tmp_path / "outside"
    spec_dir.mkdir()
    outside.mkdir()
    (outside / "c.csv").write_text(CORRIDOR)
    spec = _with_corridors(spec_dir, "../outside/c.csv")
    refused = run_cli("check", str(spec), timeout=120)
    assert refused.returncode == 1, refused.stderr
    assert "--allow-path" in refused.stderr and "Traceback" not in refused.stderr and "alpha_knee,0" not in refused.stderr
    allowed = run_cli("check", str(spec), "--allow-path", str(outside), timeout=120)
    assert allowed.returncode == 0, allowed.stderr


# ------------------------------------------------------------------ YAML bounds
BOMB = ('a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
        + "".join(f"{chr(98 + i)}: &{chr(98 + i)} [" + ",".join([f"*{chr(97 + i)}"] * 9) + "]\n" for i in range(8)))


def test_an_alias_bomb_is_refused_in_under_a_second():
    assert len(BOMB) <= 342  # the size: 9^9 = 387 million strings when expanded
    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        load_spec_text(BOMB, "bomb.yaml")
    assert time.perf_counter() - start < 1.0
    (d,) = info.value.diagnostics
    assert "more than 20000 values" in d.message and "MOTIONSPEC_MAX_SPEC_NODES" in d.hint


def test_the_value_limit_can_be_raised(monkeypatch):
    text = "name: x\nitems: [" + ", ".join(["1"] * 30) + "]\n"
    monkeypatch.setenv("MOTIONSPEC_MAX_SPEC_NODES", "20")
    with pytest.raises(SpecError, match="more than 20 values"):
        load_spec_text(text)
    monkeypatch.setenv("MOTIONSPEC_MAX_SPEC_NODES", "100")
    with pytest.raises(SpecError) as info:
        load_spec_text(text)
    assert "values" not in info.value.diagnostics[0].message  # past the YAML stage: an ordinary schema error


@pytest.mark.parametrize("text,message", [
    ("a: " + "[" * 1000 + "]" * 1000 + "\n", "nests more than 64 levels"),
    ("a: &x [1, *x]\n", "refers to the mapping or list it is part of"),
    ("a: &m {b: 1, <<: *m}\n", "refers to the mapping or list it is part of"),
    ("a: &m {b: {c: [*m]}}\n", "refers to the mapping or list it is part of"),
], ids=["deep", "self-alias", "self-merge", "indirect"])
def test_deep_or_self_referencing_yaml_is_a_spec_error(text, message):
    with pytest.raises(SpecError) as info:
        load_spec_text(text, "x.yaml")
    (d,) = info.value.diagnostics
    assert message in d.message and d.line == 1


def test_merge_keys_still_work():
    from motionspec.spec.yamlio import read_yaml_text

    data, _ = read_yaml_text("base: &b {x: 1, y: 2}\nother: &o {z: 3}\nc: {<<: [*b, *o], y: 5}\n", "m.yaml")
    assert data["c"] == {"x": 1, "y": 5, "z": 3}


def test_cli_self_merge_exits_1_without_a_traceback(run_cli, tmp_path):
    """Old code: RecursionError, reported as a bug in motionspec (exit 70)."""
    spec = tmp_path / "merge.yaml"
    spec.write_text("name: x\na: &m {b: 1, <<: *m}\n")
    result = run_cli("check", str(spec), timeout=120)
    assert result.returncode == 1, result.stderr
    assert "merge.yaml:2" in result.stderr and "Traceback" not in result.stderr and "internal" not in result.stderr


def test_a_spec_above_the_size_limit_is_refused_before_parsing(tmp_path, monkeypatch):
    big = tmp_path / "big.yaml"
    big.write_text("name: x\n" + "# padding\n" * 220_000)  # 2.2 MB of comments
    start = time.perf_counter()
    (d,) = _problems(big)
    assert time.perf_counter() - start < 1.0
    assert "above the 2 MB limit" in d.message and "MOTIONSPEC_MAX_SPEC_MB" in d.hint
    monkeypatch.setenv("MOTIONSPEC_MAX_SPEC_MB", "0.001")
    (d,) = _problems(SPECS / "lift_2d.yaml")
    assert "above the 0.001 MB limit" in d.message


# ------------------------------------------------------------------ sweeps
def test_a_ten_million_case_sweep_is_refused_in_under_a_second():
    from motionspec.sweep import build_cases

    start = time.perf_counter()
    with pytest.raises(SpecError) as info:
        build_cases(["objective.weighted_sum.terms.effort=0:0.0000001:1"], ["load_jerk=1-effort"])
    assert time.perf_counter() - start < 1.0
    (d,) = info.value.diagnostics
    assert "10000001 cases" in d.message and "limit of 10000" in d.message and "--max-cases" in d.hint
    with pytest.raises(SpecError, match="25000000 cases"):  # the product, not each range, is bounded
        build_cases(["a.x=0:1:4999", "a.y=0:1:4999"], [], max_cases=10**7)
    assert len(build_cases(["a.x=0:1:4999", "a.y=0:1:1"], [], max_cases=10**4)) == 10_000


def test_a_typo_range_in_the_spec_is_checked_without_building_it(tmp_path):
    """The sweep section's ranges are validated by counting: '0:1e-12:1' once meant building 10^12 floats."""
    from motionspec.sweep import build_cases

    spec = tmp_path / "moo.yaml"
    text = (SPECS / "lift_2d_moo.yaml").read_text()
    assert '"0:0.1:1"' in text
    spec.write_text(text.replace('"0:0.1:1"', '"0:1e-12:1"'))
    start = time.perf_counter()
    section = load_spec(spec).sweep
    with pytest.raises(SpecError, match="1000000000001 cases"):
        build_cases(section.set_options(), section.couple_options())
    assert time.perf_counter() - start < 2.0


@pytest.mark.parametrize("text,message", [
    ("a.x=1:-0.1:0", "must be positive"), ("a.x=1:0.1:0", "below its start"),
    ("a.x=0:1e-320:1", "cases"), ("a.x=nan:1:2", "finite"), ("a.x=0:inf:1", "finite"),
])
def test_bad_ranges_are_spec_errors(text, message):
    from motionspec.sweep import build_cases

    with pytest.raises(SpecError, match=message):
        build_cases([text], [])


def test_a_coupling_that_divides_by_zero_is_a_spec_error():
    """Old code: ZeroDivisionError, exit 70."""
    from motionspec.sweep import build_cases

    with pytest.raises(SpecError, match="divides by zero"):
        build_cases(["a.effort=0:0.5:1"], ["load_jerk=1/0"])
    with pytest.raises(SpecError, match="not a finite number"):
        build_cases(["a.effort=0:0.5:1"], ["load_jerk=1e308*1e308"])


def test_cli_sweep_refuses_ten_million_cases_quickly(run_cli, tmp_path):
    start = time.perf_counter()
    result = run_cli("sweep", str(SPECS / "lift_2d_moo.yaml"), "-o", str(tmp_path / "s"),
                     "--set", "objective.weighted_sum.terms.effort=0:0.0000001:1", timeout=120)
    assert result.returncode == 1, result.stderr
    assert "--max-cases" in result.stderr and not (tmp_path / "s").exists()
    assert time.perf_counter() - start < 30  # the interpreter and the spec load, not 10^7 cases


def test_sweep_files_are_strict_json_and_csv(tmp_path):
    from motionspec.sweep import _finished, write_json, write_table

    row = {"case": "case000", "a.effort": 0.5, "status": "optimal", "objective": math.nan, "rmse_deg": math.inf}
    write_json(tmp_path / "case.json", row)
    text = (tmp_path / "case.json").read_text()
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))["objective"] is None
    write_table(tmp_path / "sweep.csv", [row])
    assert (tmp_path / "sweep.csv").read_text().splitlines()[1] == "case000,0.5,optimal,,"
    assert _finished(tmp_path / "case.json")["case"] == "case000"
    (tmp_path / "case.json").write_text(text[: len(text) // 2])  # truncated by a killed run: re-run, not a crash
    assert _finished(tmp_path / "case.json") is None
    assert not list(tmp_path.glob(".*.tmp"))


def test_measured_errors_are_short_and_escaped():
    from motionspec.sweep import short_message

    text = "could not convert string 'root:x:0:0\n" + "secret," * 200
    short = short_message(text)
    assert "\n" not in short and len(short) <= 303 and short.endswith("...")


# ------------------------------------------------------------------ non-finite and absurd numbers
@pytest.mark.parametrize("old,new", [
    ("mass: 10.16 kg", "mass: .nan"), ("mass: 10.16 kg", "mass: .inf"), ("mass: 10.16 kg", "mass: 1e308"),
    ("mass: 71.77 kg", "mass: 1e308 kg"), ("mass: 71.77 kg", "mass: nan kg"),
    ("duration: 1.2 s", "duration: .nan"), ("duration: 1.2 s", "duration: .inf"),
    ("duration: 1.2 s", "duration: -.inf"), ("duration: 1.2 s", "duration: 1e308"),
    ("duration: 1.2 s", "duration: 1e400 s"), ("duration: 1.2 s", "duration: inf s"),
    ("duration: 1.2 s", "duration: 1e300 ms"), ("duration: 1.2 s", "duration: 1e-300"),
])
def test_non_finite_or_absurd_mass_and_duration_are_rejected_by_check(old, new):
    text = (SPECS / "lift_2d.yaml").read_text()
    assert old in text
    with pytest.raises(SpecError) as info:
        load_spec_text(text.replace(old, new, 1), "lift.yaml")
    (d,) = [d for d in info.value.diagnostics if d.path and d.path[-1] == old.split(":")[0]]
    assert d.line is not None and any(w in d.message for w in ("finite", "out of range", "too short"))


QUANTITY = re.compile(r"\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*([^\s\d].*)")


def _numbers(value, path=()):
    """Every (path, number) of a YAML document: numbers, and quantities with units ('10 deg') as (path, unit)."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _numbers(v, (*path, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _numbers(v, (*path, i))
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path, None
    elif isinstance(value, str) and QUANTITY.fullmatch(value):
        yield path, QUANTITY.fullmatch(value).group(3)


def _replaced(data, path, new):
    import copy

    out = copy.deepcopy(data)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = new
    return out


@pytest.mark.parametrize("spec", ["lift_2d.yaml", "lift_2d_moo.yaml"])
@pytest.mark.parametrize("bad", [math.nan, -math.inf])
def test_no_number_of_a_bundled_spec_may_be_nan_or_infinite(spec, bad):
    """Everywhere: with any single number of a bundled spec replaced by NaN or -inf (a quantity's number
    too: '10 deg' -> 'nan deg'), ``check`` fails."""
    from motionspec.spec.yamlio import read_yaml_file

    data, smap = read_yaml_file(SPECS / spec)
    validate_data(data, smap)  # valid as bundled: each failure below is the replaced number's
    numbers = [(path, unit) for path, unit in _numbers(data) if path[:2] != ("sweep", "couple")]  # expressions
    assert len(numbers) > 25  # the lift's postures come from inverse kinematics, its targets from quantities
    passed = []
    for path, unit in numbers:
        try:
            validate_data(_replaced(data, path, bad if unit is None else f"{bad} {unit}"), smap)
        except SpecError:
            continue
        passed.append(path)
    assert not passed, f"{bad} accepted at {passed}"


def test_nan_in_a_plugin_parameter_and_a_set_override_is_rejected():
    with pytest.raises(SpecError, match="finite"):
        load_spec(SPECS / "lift_2d.yaml", ["solver.options.tol=.nan"])
    with pytest.raises(SpecError):
        load_spec(SPECS / "lift_2d.yaml", ["phases.lift.constraints[2].params.tolerance=.inf"])


@pytest.mark.parametrize("name", ['"lift\\n"', '"li/ft"', "x" * 101, '"..\\\\x"'])
def test_a_phase_name_that_cannot_be_a_folder_name_is_rejected(name):
    """Old code: 'lift\\n' matched the identifier pattern (re.match with '$') and became a folder name."""
    text = (SPECS / "lift_2d.yaml").read_text().replace("\n  lift:\n", f"\n  {name}:\n", 1)
    assert text != (SPECS / "lift_2d.yaml").read_text()
    with pytest.raises(SpecError) as info:
        load_spec_text(text, "lift.yaml")
    assert any("phase names must be identifiers" in d.message for d in info.value.diagnostics)


# ------------------------------------------------------------------ plugins cannot end the process
EXITING = "import sys\nsys.exit(0)\n"
NOT_AN_EXCEPTION = "class Odd(BaseException):\n    pass\n\nraise Odd('from a plugin')\n"


def _fake_distribution(root: Path, module: str, source: str, name: str = "exit_cost",
                       group: str = "motionspec.costs") -> None:
    """An installed distribution 'exiting-plugin' whose module ``module`` runs ``source`` at import."""
    info = root / "exiting_plugin-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: exiting-plugin\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n{name} = {module}:Cost\n")
    (root / f"{module}.py").write_text(source)


@pytest.mark.parametrize("source,what", [(EXITING, "SystemExit"), (NOT_AN_EXCEPTION, "Odd: from a plugin")],
                         ids=["sys.exit", "BaseException"])
def test_a_plugin_ending_the_process_at_import_is_a_plugin_error(tmp_path, monkeypatch, source, what):
    from motionspec.registry import Registry
    from motionspec.registry.plugin import CostTerm

    module = f"exiting_module_{what[:3].lower()}"
    _fake_distribution(tmp_path, module, source)
    monkeypatch.syspath_prepend(str(tmp_path))
    registry = Registry("cost", "motionspec.costs", CostTerm)
    with pytest.raises(PluginError) as info:
        registry.get("exit_cost")
    message = str(info.value)
    assert "'exit_cost'" in message and "'exiting-plugin'" in message and what in message
    assert f"exit_cost = {module}:Cost" in message and info.value.exit_code == 4
    assert "torque_squared" in registry.names()  # the others still load


def test_ctrl_c_during_a_plugin_import_still_interrupts(tmp_path, monkeypatch):
    from motionspec.registry import Registry
    from motionspec.registry.plugin import CostTerm

    _fake_distribution(tmp_path, "interrupting_module", "raise KeyboardInterrupt\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(KeyboardInterrupt):
        Registry("cost", "motionspec.costs", CostTerm).get("exit_cost")


def test_cli_a_plugin_calling_sys_exit_makes_check_exit_4_naming_it(run_cli, tmp_path):
    """Old code: ``check`` (and solve, plugins list, schema) exited 0 with no output."""
    _fake_distribution(tmp_path, "exiting_module_cli", EXITING)
    spec = tmp_path / "uses.yaml"
    spec.write_text(one_phase_spec("uses_exit", "[{name: exit_cost}]"))
    env = {"PYTHONPATH": str(tmp_path)}
    result = run_cli("check", str(spec), env=env, timeout=120)
    assert result.returncode == 4, (result.stdout, result.stderr)
    assert "exit_cost" in result.stderr and "exiting-plugin" in result.stderr
    assert "exiting_module_cli:Cost" in result.stderr and "sys.exit()" in result.stderr
    listing = run_cli("plugins", "list", env=env, timeout=120)
    assert listing.returncode == 0 and "torque_squared" in listing.stdout
    assert "exiting-plugin" in listing.stderr
