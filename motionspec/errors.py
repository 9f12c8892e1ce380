"""motionspec's exceptions.

Each inherits the builtin it refines, so callers can catch either.  The CLI
maps them to documented exit codes (see ``docs/cli.md``):

* 1 - the spec (or another user input) is invalid: ``SpecError``
* 2 - command-line usage error (typer/click)
* 3 - the solver did not converge (results are still written)
* 4 - a plugin failed to load or misbehaved: ``PluginError``
* 70 - an internal error: a bug in motionspec, please report it
* 130 - interrupted by Ctrl-C (SIGINT), 143 - by SIGTERM: ``Interrupted`` (128 + the signal number, the
  shell's convention); the phases solved so far and the interrupted one's current iterate are written
"""

from __future__ import annotations

from collections.abc import Sequence

from motionspec.diagnostics import Diagnostic, render_plain


class MotionspecError(Exception):
    """Base class of every error motionspec raises on purpose."""

    exit_code = 1


class SpecError(MotionspecError, ValueError):
    """A spec file (or override) is invalid.  Carries every problem found, not just the first."""

    exit_code = 1

    def __init__(self, diagnostics: Sequence[Diagnostic], source: str | None = None):
        self.diagnostics = list(diagnostics)
        self.source = source
        super().__init__(self.render())

    def render(self) -> str:
        return render_plain(self.diagnostics)


class SkeletonError(MotionspecError, ValueError):
    """A kinematic tree is inconsistent (unknown body, two parents, cycle, bad axis)."""


class PluginError(MotionspecError, LookupError):
    """A plugin is unknown, failed to import, or does not follow the plugin interface."""

    exit_code = 4


class InternalError(MotionspecError, RuntimeError):
    """Something motionspec assumed cannot happen did happen."""

    exit_code = 70

    def __init__(self, message: str):
        super().__init__(
            f"{message}\nThis is a bug in motionspec, not in your input; please report it with the command you ran."
        )


class Interrupted(KeyboardInterrupt):
    """SIGINT (Ctrl-C) or SIGTERM asked a run to stop; carries what was solved before it stopped.

    A ``KeyboardInterrupt`` (so neither ``except Exception`` in a sweep case or a plugin guard nor anything
    else meant for errors swallows it, and code that cleans up on Ctrl-C does so on SIGTERM too).
    ``result`` is the solver's ``SolverResult`` at the iterate where it stopped (None if no solver was
    running); ``outcomes`` the phase outcomes kept, in solve order, the interrupted phase's last;
    ``written`` the ``motionspec.Result`` of those outcomes once ``motionspec.solve`` has written them
    (None before, or when nothing was solved).
    """

    def __init__(self, signum: int, result=None, outcomes=()):
        import signal

        self.signum = int(signum)
        self.result = result
        self.outcomes = list(outcomes)
        self.written = None
        try:
            self.signal_name = signal.Signals(self.signum).name
        except ValueError:
            self.signal_name = f"signal {self.signum}"
        super().__init__(f"interrupted by {self.signal_name}")

    @property
    def exit_code(self) -> int:
        """128 + the signal number: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum
