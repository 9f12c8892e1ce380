"""Rewrite the expected diagnostics of every bad spec.  Run by hand, then review the diff:

    python tests/golden/regenerate.py && git diff tests/golden
"""

import json
from pathlib import Path

from motionspec.errors import SpecError
from motionspec.spec.loader import load_spec

HERE = Path(__file__).parent
FOLDERS = ("bad_specs", "bad_graphs")


def expected_for(spec: Path) -> list[dict]:
    try:
        load_spec(spec)
    except SpecError as exc:
        return [{k: v for k, v in d.as_dict().items() if k != "file"} for d in exc.diagnostics]
    raise SystemExit(f"{spec} is valid; a golden bad spec must fail")


if __name__ == "__main__":
    for spec in sorted(p for folder in FOLDERS for p in (HERE / folder).glob("*.yaml")):
        out = spec.with_suffix(".expected.json")
        out.write_text(json.dumps(expected_for(spec), indent=2) + "\n", encoding="utf-8")
        print("wrote", out)
