"""Ctrl-C (SIGINT) and SIGTERM: stop a solve at its next iteration and keep what was solved.

Why not just let ``KeyboardInterrupt`` fly: a Python exception raised inside a
cyipopt callback never reaches the caller reliably.  cyipopt catches every
exception in its C callbacks and stores it for ``solve`` to re-raise, but its
Hessian callback stores it through an untyped ``self`` (``self.__exception``
is not name-mangled there, the assignment itself fails) and then
``finally: return ret_val`` discards both errors and reports success with the
Hessian values unfilled: IPOPT goes on along a different path and the run
exits 0.  So during a solve the two signals only set a flag
(:func:`stop_on_signal`); the solver route asks IPOPT to stop from its
``intermediate`` callback (``return False``: User_Requested_Stop, the
current iterate is returned), restores the previous handlers and raises
:class:`~motionspec.errors.Interrupted` with its partial result.

Outside a solve (model build, derivative generation, writing), the CLI uses
:func:`raise_on_signal`, which turns both signals into ``Interrupted`` at
once.  A signal that is ignored (``SIG_IGN``, e.g. SIGINT of a background job
or of a sweep worker) stays ignored.  Handlers can only be installed from the
main thread; elsewhere both context managers do nothing.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from motionspec.errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopRequest:
    """Set by the signal handler; solver routes poll :attr:`requested` at every iteration."""

    def __init__(self) -> None:
        self.signum: int | None = None

    @property
    def requested(self) -> bool:
        return self.signum is not None

    def set(self, signum: int, _frame=None) -> None:
        if self.signum is None:  # the first signal names the stop
            self.signum = int(signum)

    def interrupted(self, result=None) -> Interrupted:
        """The exception to raise once the solver has returned (only if :attr:`requested`)."""
        assert self.signum is not None
        return Interrupted(self.signum, result)


@contextmanager
def _handlers(handler) -> Iterator[None]:
    """Install ``handler`` for SIGINT and SIGTERM (not for an ignored one); restore the previous ones after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    try:
        for signum in SIGNALS:
            old = signal.getsignal(signum)
            if old is signal.SIG_IGN:
                continue
            signal.signal(signum, handler)
            previous[signum] = old
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old if old is not None else signal.SIG_DFL)


@contextmanager
def stop_on_signal() -> Iterator[StopRequest]:
    """For the duration of one solve: SIGINT/SIGTERM set the yielded flag instead of raising anything."""
    request = StopRequest()
    with _handlers(request.set):
        yield request


def _raise(signum: int, _frame) -> None:
    raise Interrupted(signum)


@contextmanager
def raise_on_signal() -> Iterator[None]:
    """SIGINT and SIGTERM raise ``Interrupted`` (SIGTERM would otherwise kill the process, saving nothing)."""
    with _handlers(_raise):
        yield
