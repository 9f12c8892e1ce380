"""'Did you mean' hints for misspelled names."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(name: str, known: Iterable[str], what: str = "name") -> str:
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    listing = ", ".join(known) if len(known) <= 40 else ", ".join(known[:40]) + ", ..."
    if close:
        return f"did you mean {' or '.join(repr(c) for c in close)}? Known {what}s: {listing}"
    return f"known {what}s: {listing}"
