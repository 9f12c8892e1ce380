"""Mutation fuzzing through ``motionspec solve``: a broken spec is refused (exit 1) or solved, never exit 70.

``test_fuzz_check.py`` fuzzes ``check``; a mutant that passes ``check`` can still fail later, in the
model build, the derivatives, the solver or the writer (issue 9: infinite or 1e308 masses, NaN
positions).  Each mutant of ``specs/lift_2d.yaml`` here is solved in-process with
``--set solver.options.max_iter=3`` (a few IPOPT iterations are enough to reach every stage), and
the exit code must be a documented one other than 70, with no traceback.  The mutation helpers are
``test_fuzz_check``'s; the values add non-finite text (``nan``, ``.inf``, ``-inf m``) and extremes.
``benchmarks/fuzz.py`` runs many more mutants and prints the exit-code histogram.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from conftest import SPECS
from test_fuzz_check import VALUES, _parent
from test_fuzz_check import mutants as check_mutants

SOLVE_VALUES = (*VALUES, "nan", ".nan", "NaN kg", "inf", ".inf", "-.inf", "-inf m", 1e-300, -0.0, 1e6, 1e-9,
                "1e400 kg", 3.5)
SEED = 20240917
ALLOWED = {0, 1, 2, 3, 4}  # ok, invalid spec, usage/environment, not converged, plugin error (docs/cli.md)


def mutants(spec: Path, count: int, seed: int):
    """``test_fuzz_check.mutants`` with the values of this file (non-finite text and extremes added)."""
    return check_mutants(spec, count, seed, SOLVE_VALUES)


def solve_exit(doc, directory: Path, runner: CliRunner, max_iter: int = 3) -> tuple[int, str]:
    """Exit code and output of ``motionspec solve`` on ``doc`` (written as JSON); 70 for an escaped exception."""
    from motionspec.cli.app import app

    directory.mkdir(parents=True, exist_ok=True)
    path = directory / "mutant.yaml"
    path.write_text(json.dumps(doc, indent=1), encoding="utf-8")
    result = runner.invoke(app, ["solve", str(path), "-o", str(directory / "out"), "--overwrite", "--quiet",
                                 "--set", f"solver.options.max_iter={max_iter}"])
    crashed = result.exception is not None and not isinstance(result.exception, SystemExit)
    return (70 if crashed else result.exit_code), result.output


def bad_outcome(code: int, output: str) -> bool:
    return code not in ALLOWED or "Traceback" in output or "internal error" in output


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONSPEC_CACHE_DIR", str(tmp_path / "cache"))


def test_mutants_of_the_lift_never_crash_solve(tmp_path, private_cache):
    runner = CliRunner()
    bad, codes = [], {}
    for i, (doc, what) in enumerate(mutants(SPECS / "lift_2d.yaml", 40, SEED)):
        code, output = solve_exit(doc, tmp_path / f"m{i:02d}", runner)
        codes[code] = codes.get(code, 0) + 1
        if bad_outcome(code, output):
            bad.append(f"exit {code} for {what}: {output.strip().splitlines()[-3:]}")
    assert not bad, f"{len(bad)} of 40 mutants ({codes}):\n" + "\n".join(bad)
    assert codes.get(1, 0) >= 5 and codes.get(0, 0) + codes.get(3, 0) >= 2, codes  # both refused and solved ones


def _set(path: tuple, value):
    def apply(doc):
        _parent(doc, path)[path[-1]] = value
    return apply


# Mutants that passed check and then failed in the solve (issue 9), kept as fixed cases: the error names the field.
KNOWN = {
    "load_mass_huge": (_set(("load", "mass"), 1e308), "load.mass"),
    "load_mass_inf": (_set(("load", "mass"), ".inf"), "load.mass"),
    "duration_huge": (_set(("phases", "lift", "duration"), 1e308), "phases.lift.duration"),
    "duration_nan": (_set(("phases", "lift", "duration"), "nan s"), "phases.lift.duration"),
    "subject_mass_tiny": (_set(("skeleton", "subject", "mass"), 1e-300), "skeleton.subject.mass"),
}


@pytest.mark.parametrize("case", sorted(KNOWN))
def test_known_solve_mutants(case, tmp_path, private_cache):
    from motionspec.spec.yamlio import read_yaml_file

    doc, _ = read_yaml_file(SPECS / "lift_2d.yaml")
    apply, field = KNOWN[case]
    apply(doc)
    code, output = solve_exit(doc, tmp_path, CliRunner())
    assert code == 1 and not bad_outcome(code, output), output
    assert "mutant.yaml:" in output and f"{field}:" in output, output
