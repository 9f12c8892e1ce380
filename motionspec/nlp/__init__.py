"""NLP back end: Pyomo -> CasADi translation, the derivative oracle, solver bridges, status map."""
