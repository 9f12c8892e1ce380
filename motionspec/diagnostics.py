"""Diagnostics: what is wrong, where (file:line:column and field path) and how to fix it.

The payload of ``SpecError``.  It sits in the lowest layer with ``errors`` (it
imports nothing of motionspec), so the exception can render itself without
depending on the spec package; ``motionspec.spec.diagnostics`` re-exports it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass


@dataclass(frozen=True)
class Diagnostic:
    file: str | None
    line: int | None
    column: int | None
    path: tuple[str | int, ...]
    message: str
    hint: str = ""

    @property
    def where(self) -> str:
        parts = [self.file or "<spec>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)

    @property
    def dotted_path(self) -> str:
        return format_path(self.path)

    def as_dict(self) -> dict:
        return {
            "file": self.file,
            "line": self.line,
            "column": self.column,
            "path": self.dotted_path,
            "message": self.message,
            "hint": self.hint,
        }


def format_path(path: Sequence[str | int]) -> str:
    """('phases', 'lift', 'costs', 1, 'params') -> 'phases.lift.costs[1].params'."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def dedupe(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    seen = set()
    out = []
    for d in diagnostics:
        key = (d.file, d.line, d.column, d.path, d.message)
        if key not in seen:
            seen.add(key)
            out.append(d)
    return sorted(out, key=lambda d: (d.file or "", d.line or 0, d.column or 0))


def render_plain(diagnostics: Sequence[Diagnostic]) -> str:
    lines = []
    for d in diagnostics:
        head = f"{d.where}: "
        if d.path:
            head += f"{d.dotted_path}: "
        lines.append(head + d.message)
        if d.hint:
            lines.append(f"    fix: {d.hint}")
    count = len(diagnostics)
    lines.append(f"{count} problem{'s' if count != 1 else ''} found")
    return "\n".join(lines)
