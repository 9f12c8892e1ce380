"""Golden files: each bad spec next to the exact diagnostics it must produce."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from motionspec.errors import SpecError
from motionspec.spec.loader import load_spec

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted(GOLDEN.glob("bad_specs/*.yaml")) + sorted(GOLDEN.glob("bad_graphs/*.yaml"))


def test_there_are_golden_cases():
    assert len(list(GOLDEN.glob("bad_specs/*.yaml"))) >= 10
    assert len(list(GOLDEN.glob("bad_graphs/*.yaml"))) >= 5


@pytest.mark.parametrize("spec", CASES, ids=lambda p: p.stem)
def test_bad_spec_reports_expected_diagnostics(spec: Path):
    expected = json.loads(spec.with_suffix(".expected.json").read_text())
    with pytest.raises(SpecError) as info:
        load_spec(spec)
    got = [d.as_dict() for d in info.value.diagnostics]
    assert all(d["file"] == str(spec) for d in got)
    assert [{k: v for k, v in d.items() if k != "file"} for d in got] == expected


@pytest.mark.parametrize("spec", CASES, ids=lambda p: p.stem)
def test_cli_check_fails_without_traceback(spec: Path, run_cli):
    result = run_cli("check", str(spec))
    assert result.returncode == 1
    assert "Traceback" not in result.stderr + result.stdout
    assert str(spec) in result.stderr
