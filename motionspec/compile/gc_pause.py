"""Python's cyclic garbage collector paused while a model is built: half of a cold build's CPU went to it.

Building a phase allocates about a million Python objects that all stay alive: the Pyomo
expression nodes and named ``Expression`` components of every node, then the fingerprint's
and the translator's memos.  Each allocation counts towards the collector's thresholds, and
every collection it triggers traverses the objects of its generation; the oldest one holds the
whole model, so the full collections cost more as the model grows.  None of these objects is
garbage, so the traversals find nothing.  Measured on the 40-DOF probe (issue 11, 2880
variables): ``compile_phase`` 1.8 s with the collector, 0.7 s without it; the fingerprint walk
of ``build_oracle`` 1.7-2.1 s against 0.8-0.95 s.

``paused_gc`` disables the collector for the enclosed block and enables it again afterwards
if it was enabled when the outermost block was entered (nested and concurrent blocks count
depth under a lock, so the collector resumes when the last one ends).  Reference counting goes
on meanwhile: only cyclic garbage waits until the collector runs again.

On resuming, the objects allocated meanwhile are moved to the oldest generation
(``gc.freeze()`` then ``gc.unfreeze()``, which the documentation defines as moving every
tracked object to the permanent generation and back into the oldest one) instead of being left
in the youngest: else the first allocation after the block starts a young collection that
traverses the whole new model once more (0.3 s on the probe) and the next generation's does
it again.  They are still collected, by the collector's next full collection.  Skipped when
the process has frozen objects of its own (``gc.get_freeze_count()``), which unfreezing would
release.

Those objects bypass the generation the collector counts its full collections by, so the collector
alone would rarely run one again: a process that builds phase after phase (a sweep's worker) kept
every old model's cyclic garbage (the Pyomo model is garbage in cycles once its oracle is built,
550 000 objects on the probe; +11 MB per build of a 12-node squat, never collected).  The first
block entered after an earlier one has ended therefore runs a full collection first
(``gc.collect()``), which frees the previous build's model: one traversal per build, where the
collector without the pause ran three per build.
"""

from __future__ import annotations

import functools
import gc
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

_lock = threading.Lock()
_depth = 0
_resume = False  # whether the outermost block found the collector enabled
_pending = False  # an earlier block's objects went to the oldest generation: collect before the next block

F = TypeVar("F", bound=Callable)


@contextmanager
def paused_gc() -> Iterator[None]:
    """The enclosed block runs without the cyclic garbage collector (see module docstring)."""
    global _depth, _resume, _pending
    with _lock:
        collect = _depth == 0 and _pending and gc.isenabled()
        if collect:
            _pending = False
    if collect:  # outside the lock: a finalizer run by the collection may enter a block itself
        gc.collect()
    entered = False  # set with the count: an interrupt before it leaves nothing to undo, after it is undone
    try:
        with _lock:
            if _depth == 0:
                _resume = gc.isenabled()
                gc.disable()
            _depth += 1
            entered = True
        yield
    finally:
        if entered:
            _leave()


def _leave() -> None:
    """The end of a block: the collector resumes when the outermost one ends (see ``paused_gc``)."""
    global _depth, _pending
    with _lock:
        _depth -= 1
        if _depth == 0 and _resume:
            if gc.get_freeze_count() == 0:
                gc.freeze()  # the young objects into the oldest generation, without a traversal
                gc.unfreeze()
                _pending = True
            gc.enable()


def without_gc(function: F) -> F:
    """``function`` run inside ``paused_gc``."""

    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with paused_gc():
            return function(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
