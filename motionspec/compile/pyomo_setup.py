"""Pyomo without the scipy subpackages it would import for nothing (0.5 s of CPU in every cold solve).

``pyomo.common.dependencies`` (imported by every part of Pyomo) registers a
callback for scipy that imports ``scipy.stats``, ``scipy.integrate``,
``scipy.spatial`` and ``scipy.sparse``: at once if scipy is already imported,
else through an import hook as soon as anything imports scipy.  Here scipy is
always imported (cyipopt's scipy interface, pint), and motionspec's use of
Pyomo (building models, ``generate_standard_repn``, the expression walkers)
needs none of them: measured on the lift, ``scipy.stats`` alone was 0.5 s of
the 1.0 s that Pyomo's import cost a cold solve.

``without_scipy_hook`` imports ``pyomo.common.dependencies`` while scipy is
not imported yet and takes scipy's entry out of that hook.  Pyomo's own
deferred ``scipy`` object is untouched: Pyomo code that uses it still imports
the subpackages (and runs the callback) when it does.  Called when
``motionspec.compile`` is imported, which ``motionspec solve`` (through
``motionspec.results.files``) and ``motionspec.solve`` do before they load
the spec (pint imports scipy).  Imported after scipy (``load_spec`` first,
or scipy imported by the caller), nothing changes: Pyomo imports the
subpackages as before.  If Pyomo's internals change, this does nothing.
"""

from __future__ import annotations

import sys


def without_scipy_hook() -> bool:
    """True if scipy's import hook of Pyomo was removed (scipy not imported yet and Pyomo as expected)."""
    if "scipy" in sys.modules:
        return False  # too late: Pyomo imported after scipy resolves the subpackages at once; before, the hook did
    import pyomo.common.dependencies as dependencies

    callbacks = getattr(getattr(dependencies, "DeferredImportCallbackFinder", None), "_callbacks", None)
    if not isinstance(callbacks, dict) or "scipy" in sys.modules:
        return False
    return callbacks.pop("scipy", None) is not None
