"""Console output: diagnostics with source excerpts, error handling and exit codes."""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

EXIT_OK = 0
EXIT_SPEC = 1
EXIT_USAGE = 2
EXIT_NOT_CONVERGED = 3
EXIT_PLUGIN = 4
EXIT_INTERNAL = 70
EXIT_INTERRUPTED = 130  # 128 + SIGINT; SIGTERM is 143 (motionspec.errors.Interrupted.exit_code)


def console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr, highlight=False, soft_wrap=True)


def print_diagnostics(diagnostics: Sequence[Any], stderr: bool = True) -> None:
    """Each problem as 'file:line:col: path: message', the offending line, and the fix."""
    from rich.markup import escape

    out = console(stderr)
    for d in diagnostics:
        path = f" [cyan]{escape(d.dotted_path)}[/cyan]:" if d.path else ""
        out.print(f"[bold]{escape(d.where)}[/bold]:{path} [red]{escape(d.message)}[/red]")
        excerpt = _excerpt(d.file, d.line, d.column)
        if excerpt:
            out.print(escape(excerpt), style="dim")
        if d.hint:
            out.print(f"    [green]fix:[/green] {escape(d.hint)}")
    n = len(diagnostics)
    out.print(f"[bold red]{n} problem{'s' if n != 1 else ''}[/bold red] found; nothing was run.")


@functools.lru_cache(maxsize=16)
def _lines(file: str) -> list[str]:
    try:
        return Path(file).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError, ValueError):
        return []


def _excerpt(file: str | None, line: int | None, column: int | None) -> str:
    if not file or line is None:
        return ""
    lines = _lines(file)
    if not 0 < line <= len(lines):
        return ""
    text = lines[line - 1]
    caret = " " * (max(column or 1, 1) - 1) + "^"
    return f"    {line:>4} | {text}\n         | {caret}"


def handle_errors(fn: Callable) -> Callable:
    """Map motionspec errors to documented exit codes; never show a traceback for user errors.

    Usage errors raised by a command (``typer.BadParameter``, e.g. an unknown
    ``--phase``) go to click, which prints them with the usage line (exit 2).
    With ``MOTIONSPEC_DEBUG=1`` a plugin's exception is shown with its traceback.
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        import typer
        from typer.exceptions import TyperException

        from motionspec.errors import Interrupted, MotionspecError, SpecError

        try:
            return fn(*args, **kwargs)
        except (typer.Exit, typer.Abort, TyperException):  # TyperException: BadParameter and other usage errors
            raise
        except SpecError as exc:
            print_diagnostics(exc.diagnostics)
            raise typer.Exit(exc.exit_code) from None
        except MotionspecError as exc:
            if os.environ.get("MOTIONSPEC_DEBUG") and exc.__cause__ is not None:
                raise
            console(True).print(f"error: {exc}", style="red", markup=False)
            raise typer.Exit(getattr(exc, "exit_code", EXIT_SPEC)) from None
        except Interrupted as exc:  # SIGINT/SIGTERM (nlp.interrupts): 128 + the signal number
            console(True).print(f"interrupted by {exc.signal_name}", style="yellow",
                                markup=False)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt:
            console(True).print("interrupted", style="yellow")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        except Exception as exc:  # noqa: BLE001 - the last line of defence
            if os.environ.get("MOTIONSPEC_DEBUG"):
                raise
            console(True).print(
                f"internal error: {type(exc).__name__}: {exc}\n"
                "This is a bug in motionspec, not in your input. Re-run with MOTIONSPEC_DEBUG=1 for the traceback "
                "and please report it.",
                style="red",
                markup=False,
            )
            raise typer.Exit(EXIT_INTERNAL) from None

    return wrapper


def is_tty() -> bool:
    return sys.stdout.isatty()
