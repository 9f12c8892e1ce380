"""Phase -> Pyomo model: design variables, named Expressions for kinematics and dynamics, plugin rows."""
