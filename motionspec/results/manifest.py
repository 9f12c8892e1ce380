"""The manifest of a results directory, and the check every reader makes before trusting one.

``summary.json`` is written last and holds ``files``: the relative path, size
and SHA-256 of every other file ``motionspec solve`` wrote.  A directory whose
summary is missing, unreadable or without a manifest, or whose files differ
from it (missing, truncated, edited), is refused with :class:`IncompleteResults`
(exit 1) and a message saying how to get a complete one.  Files added later
(``plots/``, ``comparison.json``, a sweep's ``case.json``) are not listed and
not checked.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path, PurePosixPath

from motionspec.errors import MotionspecError

SUMMARY = "summary.json"
MANIFEST_KEY = "files"


class IncompleteResults(MotionspecError, ValueError):
    """A results directory is incomplete, damaged or was changed after it was written."""

    exit_code = 1


def file_record(path: Path) -> dict[str, int | str]:
    """Size (bytes) and SHA-256 of a file."""
    digest = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            digest.update(chunk)
            size += len(chunk)
    return {"bytes": size, "sha256": digest.hexdigest()}


def build_manifest(directory: Path, exclude: tuple[str, ...] = (SUMMARY,)) -> dict[str, dict]:
    """The record of every file below ``directory`` (sorted relative POSIX paths), ``exclude`` left out."""
    directory = Path(directory)
    records = {}
    for path in sorted(p for p in directory.rglob("*") if p.is_file()):
        name = path.relative_to(directory).as_posix()
        if name not in exclude:
            records[name] = file_record(path)
    return records


def _rerun(out: Path) -> str:
    return f"re-run 'motionspec solve' with '-o {out} --overwrite' to get a complete one"


def _reject_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def load_summary(out: Path) -> dict:
    """``out/summary.json`` parsed strictly (no NaN or Infinity); ``IncompleteResults`` if it cannot be."""
    path = Path(out) / SUMMARY
    if not path.is_file():
        raise IncompleteResults(f"{out} holds no results (no {SUMMARY}); run 'motionspec solve' first "
                                "(a solve that was stopped while writing leaves no summary)")
    try:
        summary = json.loads(path.read_text(encoding="utf-8"), parse_constant=_reject_constant)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise IncompleteResults(f"{path} cannot be read ({exc}); {_rerun(out)}") from None
    if not isinstance(summary, dict):
        raise IncompleteResults(f"{path} is not a motionspec summary; {_rerun(out)}")
    return summary


def _manifest(out: Path, summary: dict) -> dict[str, dict]:
    files = summary.get(MANIFEST_KEY)
    if not isinstance(files, dict):
        raise IncompleteResults(f"{Path(out) / SUMMARY} has no file manifest (written by an older motionspec, "
                                f"or not by motionspec), so its files cannot be checked; {_rerun(out)}")
    return files


def _problem(out: Path, name: str, record) -> str | None:
    """Why the file ``name`` does not match its record (None: it does)."""
    relative = PurePosixPath(name)
    if relative.is_absolute() or ".." in relative.parts or not isinstance(record, dict):
        return f"{name!r} is not a valid manifest entry"
    path = Path(out).joinpath(*relative.parts)
    try:
        size = os.stat(path).st_size
    except OSError:
        return f"{name} is missing"
    if size != record.get("bytes"):
        return f"{name} has {size} bytes, the manifest says {record.get('bytes')} (truncated or changed)"
    if file_record(path)["sha256"] != record.get("sha256"):
        return f"{name} was changed after it was written (its SHA-256 differs from the manifest)"
    return None


def verify_results(out: Path) -> dict:
    """The summary of a complete results directory; ``IncompleteResults`` naming every bad file otherwise."""
    summary = load_summary(out)
    problems = [p for name, record in _manifest(out, summary).items() if (p := _problem(out, name, record))]
    if problems:
        shown = "; ".join(problems[:5]) + (f"; and {len(problems) - 5} more" if len(problems) > 5 else "")
        raise IncompleteResults(f"{out} is incomplete or was changed after it was written: {shown}. {_rerun(out)}")
    return summary


def verify_member(path: Path) -> None:
    """If ``path`` is a file of a results directory's manifest, check it against its record.

    Looks for the summary next to the file and two levels up (``OUT/phases/<phase>/...``);
    a file no manifest lists (a measured table, say) is not checked.
    """
    path = Path(path)
    for root in (path.parent, path.parent.parent.parent):
        if not (root / SUMMARY).is_file():
            continue
        try:
            name = path.relative_to(root).as_posix()
        except ValueError:
            continue
        files = _manifest(root, load_summary(root))
        if name in files:
            problem = _problem(root, name, files[name])
            if problem:
                raise IncompleteResults(f"{root} is incomplete or was changed after it was written: {problem}. "
                                        f"{_rerun(root)}")
        return
