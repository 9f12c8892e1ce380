"""Deprecated: the helpers that used to live here are public in :mod:`motionspec.plugin`.

Kept only so that code written against the old location keeps importing;
built-in plugins must not use it (``tests/test_plugin_contract.py``).
"""

from motionspec.plugin import PhaseTime, Window, check_dofs, check_points, check_window, dof_quantity, fraction, nodes_in

__all__ = ["PhaseTime", "Window", "check_dofs", "check_points", "check_window", "dof_quantity", "fraction", "nodes_in"]
