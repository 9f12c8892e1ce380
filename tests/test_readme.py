"""The README's two quickstart commands exist, and CI runs the test command verbatim."""

from __future__ import annotations

import re

from conftest import ROOT


def _bash_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", text, flags=re.S)]


def test_quickstart_has_run_and_test_commands():
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    assert any("motionspec " in b and "pip install" in b for b in blocks[:2])
    assert any("pytest" in b and "pip install" in b for b in blocks[:2])


def test_ci_runs_the_readme_test_command():
    blocks = _bash_blocks((ROOT / "README.md").read_text())
    test_cmd = next(b for b in blocks if "pytest" in b).split("&&", 2)[-1].strip()
    assert test_cmd in (ROOT / ".ci" / "run").read_text()
