"""Spec diagnostics; defined in :mod:`motionspec.diagnostics` (the lowest layer, next to ``errors``)."""

from motionspec.diagnostics import Diagnostic, dedupe, format_path, render_plain

__all__ = ["Diagnostic", "dedupe", "format_path", "render_plain"]
