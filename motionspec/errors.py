"""motionspec's exceptions.

Each inherits the builtin it refines, so callers can catch either.  The CLI
maps them to documented exit codes (see ``docs/cli.md``):

* 1 - the spec (or another user input) is invalid: ``SpecError``
* 2 - command-line usage error (typer/click)
* 3 - the solver did not converge (results are still written)
* 4 - a plugin failed to load or misbehaved: ``PluginError``
* 70 - an internal error: a bug in motionspec, please report it
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from motionspec.spec.diagnostics import Diagnostic


class MotionspecError(Exception):
    """Base class of every error motionspec raises on purpose."""

    exit_code = 1


class SpecError(MotionspecError, ValueError):
    """A spec file (or override) is invalid.  Carries every problem found, not just the first."""

    exit_code = 1

    def __init__(self, diagnostics: Sequence["Diagnostic"], source: str | None = None):
        self.diagnostics = list(diagnostics)
        self.source = source
        super().__init__(self.render())

    def render(self) -> str:
        from motionspec.spec.diagnostics import render_plain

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
