"""Phase -> Pyomo model: design variables, named Expressions for kinematics and dynamics, plugin rows."""

from motionspec.compile.pyomo_setup import without_scipy_hook

without_scipy_hook()  # before scipy is imported: Pyomo would import scipy.stats & co. for nothing (see there)
