"""The syntax of a swept value, ``start:step:stop`` (inclusive): part of the spec's ``sweep:`` schema.

It lives in the spec layer so that ``SweepSpec`` can check a range while the
spec is validated; the sweep runner (``motionspec.sweep``) builds the values
from the same function.
"""

from __future__ import annotations

import math


def range_count(text: str) -> int:
    """How many values 'start:step:stop' stands for (inclusive), without building them; ValueError if invalid."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError(f"{text!r} is not start:step:stop")
    try:
        start, step, stop = (float(v) for v in parts)
    except ValueError:
        raise ValueError(f"{text!r} is not start:step:stop (three numbers)") from None
    if not all(math.isfinite(v) for v in (start, step, stop)):
        raise ValueError(f"{text!r}: start, step and stop must be finite numbers")
    if step <= 0:
        raise ValueError(f"the step of {text!r} must be positive")
    if stop < start:
        raise ValueError(f"the stop of {text!r} is below its start")
    count = math.floor((stop - start) / step + 1e-9) + 1 if (stop - start) / step < 1e18 else 10**18
    return int(count)
