"""Build the derivative oracle of a compiled phase (see ``nlp.oracle`` for the method).

1. Leaves: q, q', q'' of every node (and samples at other times) are linear
   in the design variables; each gets a positional symbol and a linear map.
2. Fingerprints group every objective piece and constraint row by the nodes
   it touches and hash each group's structure.
3. One representative group per structure class is translated to CasADi
   (memoized, nodes kept alive); its value, gradient/Jacobian and Hessian
   functions are generated once and mapped over all members.

The functions take the cost weights ``w`` and the subject parameters ``p``
(``CompiledPhase.parameters``, empty unless the phase is compiled with them)
as inputs besides the local inputs ``z``; derivatives are with respect to z.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from pyomo.repn import generate_standard_repn

from motionspec.compile.gc_pause import without_gc
from motionspec.compile.pyomo_model import CompiledPhase
from motionspec.nlp.fingerprint import Fingerprinter
from motionspec.nlp.oracle import GroupClass, Oracle, lifted_pattern
from motionspec.nlp.translate import PyomoToCasadi, SquareLifting

# The objective's squares by the lifted chain rule (see _make_class); False: CasADi's Hessian of the whole objective.
LIFT_SQUARES = True


@dataclass
class _Group:
    sites: tuple
    leaf_counts: tuple = ()  # leaves per site: nodes with different contact-force variables differ
    var_ids: set = field(default_factory=set)
    pieces: list = field(default_factory=list)  # (cost term index, coefficient, Pyomo expression, hash)
    rows: list = field(default_factory=list)  # (global row index, Pyomo expression, hash)

    def signature(self) -> tuple:
        return (len(self.sites), self.leaf_counts, tuple(sorted(self.var_ids)),
                tuple((t, c, h) for t, c, _, h in self.pieces), tuple(h for _, _, h in self.rows))


@without_gc  # the fingerprint's and translator's memos: see compile.gc_pause
def build_oracle(compiled: CompiledPhase, derivatives: bool = True) -> Oracle:
    """Exact-derivative oracle of ``compiled`` (see module docstring).

    ``derivatives=False`` builds values only (the finite-difference route needs no more).
    """
    variables = compiled.variables
    n_x = len(variables)
    var_index = {id(v): i for i, v in enumerate(variables)}
    sites, leaf_pos, leaf_maps = _leaves(compiled, var_index)
    param_index = {id(v): i for i, v in enumerate(compiled.parameters)}
    fingerprint = Fingerprinter(leaf_pos, var_index, _site_order, param_index)
    groups: dict[tuple, _Group] = {}

    def group_of(expr):
        digest, touched, var_ids = fingerprint(expr)
        key = tuple(sorted(touched, key=_site_order))
        group = groups.get(key)
        if group is None:
            group = groups[key] = _Group(key, tuple(len(sites[site]) for site in key))
        group.var_ids |= var_ids
        return group, digest

    term_keys = [key for key, _, _ in compiled.cost_terms]
    for index, (_, _, cost) in enumerate(compiled.cost_terms):  # every term, whatever its weight today
        for coefficient, piece in _objective_pieces(cost):
            group, digest = group_of(piece)
            group.pieces.append((index, coefficient, piece, digest))
    for row, data in enumerate(compiled.constraints):
        group, digest = group_of(data.body)
        group.rows.append((row, data.body, digest))
    classes: dict[tuple, list[_Group]] = defaultdict(list)
    for group in groups.values():
        classes[group.signature()].append(group)
    n_terms = len(term_keys)
    params = list(compiled.parameters)
    built = [_make_class(members, sites, leaf_maps, variables, derivatives, n_terms, params)
             for members in classes.values()]
    oracle = Oracle(n_x, len(compiled.constraints), built, term_keys, compiled.parameter_names)
    oracle.set_weights({key: factor for key, factor, _ in compiled.cost_terms})
    if params:
        oracle.set_parameters(np.array([float(v.value) for v in params]))
    return oracle


def _site_order(site) -> tuple:
    """Sites are tuples (phase..., node) or (phase..., 's', time): nodes first, in order."""
    return tuple((0, part) if isinstance(part, (int, float)) else (1, str(part)) for part in site)


def _leaves(compiled, var_index: dict):
    """Leaves by site: (site -> [leaf Expression]), id -> (site, position), site -> [(coefs, constant)]."""
    sites = compiled.leaf_sites()
    leaf_pos = {id(d): (site, pos) for site, datas in sites.items() for pos, d in enumerate(datas)}
    leaf_maps = {site: [_linear(d, var_index) for d in datas] for site, datas in sites.items()}
    return sites, leaf_pos, leaf_maps


def _linear(data, var_index) -> tuple[dict[int, float], float]:
    repn = generate_standard_repn(data.expr, compute_values=True, quadratic=False)
    if not repn.is_linear():
        raise TypeError(f"leaf expression {data.name} is not linear in the design variables")
    return {var_index[id(v)]: float(c) for v, c in zip(repn.linear_vars, repn.linear_coefs)}, float(repn.constant)


def _objective_pieces(expr, coefficient: float = 1.0):
    """Split the objective into a sum of (constant, sub-expression) through sums, scalings and names."""
    from pyomo.core.expr.numvalue import native_numeric_types

    if type(expr) in native_numeric_types:
        return
    if expr.is_named_expression_type():
        yield from _objective_pieces(expr.expr, coefficient)
        return
    name = type(expr).__name__
    if name in ("SumExpression", "LinearExpression"):
        for arg in expr.args:
            yield from _objective_pieces(arg, coefficient)
        return
    if name in ("ProductExpression", "MonomialTermExpression"):
        a, b = expr.args
        if type(a) in native_numeric_types:
            yield from _objective_pieces(b, coefficient * float(a))
            return
        if type(b) in native_numeric_types:
            yield from _objective_pieces(a, coefficient * float(b))
            return
    yield coefficient, expr


def _representative_function(group: _Group, sites: dict, variables: list, n_terms: int, params: list,
                             lift: bool = False) -> tuple[ca.Function, int]:
    """Translate one group into F(z, u, p) -> (f, g, r) with positional input symbols; f has one entry per cost
    term, p are the subject parameters.  With ``lift`` the objective's squares are lifted
    (``translate.SquareLifting``): f is a function of z and of symbols u standing for the squares' bases r(z),
    and f(z) = F(z, r(z)); else u and r are empty."""
    leaf_data = [d for site in group.sites for d in sites[site]]
    var_ids = sorted(group.var_ids)
    z = ca.SX.sym("z", len(leaf_data) + len(var_ids))
    p = ca.SX.sym("p", len(params))
    symbols = {id(d): z[i] for i, d in enumerate(leaf_data)}
    symbols.update({id(variables[v]): z[len(leaf_data) + j] for j, v in enumerate(var_ids)})
    symbols.update({id(v): p[i] for i, v in enumerate(params)})
    translate = PyomoToCasadi(symbols)
    objective = SquareLifting(translate) if lift else translate
    per_term = [ca.SX(0.0) for _ in range(n_terms)]
    for term, c, e, _ in group.pieces:
        per_term[term] = per_term[term] + c * objective(e)
    f = ca.vertcat(*per_term) if n_terms else ca.SX(0, 1)
    g = ca.vertcat(*[translate(e) for _, e, _ in group.rows]) if group.rows else ca.SX(0, 1)
    u = ca.vertcat(*objective.lifted) if lift and objective.lifted else ca.SX(0, 1)
    r = ca.vertcat(*objective.residuals) if lift and objective.residuals else ca.SX(0, 1)
    return ca.Function("F", [z, u, p], [f, g, r]), z.shape[0]


def _make_class(members: list[_Group], sites, leaf_maps, variables, derivatives: bool, n_terms: int,
                params: list = ()) -> GroupClass:
    """One class's functions of (z, w, p): the cost terms' weights w and the subject parameters p are inputs,
    not constants (see Oracle).

    With derivatives, a class whose objective has squares gets its Hessian by the lifted chain rule
    (``GroupClass``, "lifted squares") instead of CasADi's Hessian of the whole objective: the probe's
    torque-squared cost had 967 000 SX instructions in its Hessian alone (issue 11).
    """
    fn, n_z = _representative_function(members[0], sites, variables, n_terms, list(params),
                                       lift=derivatives and LIFT_SQUARES)
    z = ca.SX.sym("z", n_z)
    w = ca.SX.sym("w", n_terms)
    p = ca.SX.sym("p", len(params))
    u = ca.SX.sym("u", fn.size1_in(1))
    f_lifted, g, r = fn(z, u, p)  # one call: r shares its nodes with g (a torque in the cost and in the rows)
    n_r = r.shape[0]
    f_terms = ca.substitute(f_lifted, u, r) if n_r else f_lifted
    f = ca.dot(w, f_terms) if n_terms else ca.SX(0.0)
    n_rows = g.shape[0]
    n = len(members)
    value = ca.Function("value", [z, w, p], [ca.densify(f), ca.densify(g)])
    first = second = lifted = None
    res_nz = lifted_nz = None
    jac = ca.SX(ca.jacobian_sparsity(g, z)) if n_rows else ca.SX(0, n_z)  # structure, for any route
    hess_nz = _nonzeros(ca.SX(n_z, n_z))
    if derivatives:
        lam = ca.SX.sym("lam", n_rows)
        constraint_part = ca.dot(lam, g) if n_rows else 0
        # IPOPT's sigma folds into the weights: sigma * w . f is w' . f with w' = sigma * w.
        if n_r:
            mu = ca.SX.sym("mu", n_r)
            f_w = ca.dot(w, f_lifted)
            # One Jacobian of the rows and the squares' bases: they share the dynamics (a torque in the cost and
            # in the torque rows), so J_r costs 18 500 SX instructions beside J_g on the probe, against 99 000
            # in a function of its own.  The gradient is F_z + J_r^T mu (GroupClass.lifted_first), without a
            # reverse sweep; r, J_r and mu serve the Hessian at the same point.
            jac_all = ca.jacobian(ca.vertcat(g, r), z)
            jac, jac_r = jac_all[:n_rows, :], jac_all[n_rows:, :]
            mu_w = ca.substitute(ca.gradient(f_w, u), u, r)  # dF/du at u = r: linear in w
            f_z = ca.substitute(ca.gradient(f_w, z), u, r)  # F's own dependence on z (none for pure squares)
            first = ca.Function("first", [z, w, p], [ca.densify(f_z), jac, ca.densify(r), jac_r, ca.densify(mu_w)])
            hess, _ = ca.hessian(f_w + constraint_part + ca.dot(mu, r), ca.vertcat(z, u))
            lifted = ca.Function("lifted", [z, u, w, lam, mu, p], [hess])
            res_nz, lifted_nz = _nonzeros(jac_r), _nonzeros(hess)
            hess_nz = lifted_pattern(n_z, n_r, res_nz, lifted_nz)
        else:
            grad = ca.gradient(f, z)
            jac = ca.jacobian(g, z)
            first = ca.Function("first", [z, w, p], [ca.densify(grad), jac])
            hess, _ = ca.hessian(f + constraint_part, z)
            second = ca.Function("second", [z, w, lam, p], [hess])
            hess_nz = _nonzeros(hess)
    maps = [_linear_map(grp, leaf_maps) for grp in members]
    n_cols = max(1, max(len(cols) for cols, _, _ in maps))
    A = np.zeros((n, n_z, n_cols))
    C = np.zeros((n, n_z))
    cols = np.zeros((n, n_cols), dtype=int)
    for i, (c_list, block, const) in enumerate(maps):
        width = len(c_list)
        cols[i, :width] = c_list
        cols[i, width:] = c_list[0] if c_list else 0  # padding columns carry zero coefficients
        A[i, :, :width] = block
        C[i] = const
    rows = np.array([[r for r, _, _ in grp.rows] for grp in members], dtype=int).reshape(n, n_rows)
    return GroupClass(n_z, n_rows, value, first, second, _nonzeros(jac), hess_nz, A, C, cols, rows,
                      lifted, res_nz, lifted_nz)


def _nonzeros(expr) -> tuple[np.ndarray, np.ndarray]:
    """(rows, columns) of a sparse matrix's nonzeros in CasADi's (column-major) storage order."""
    sp = expr.sparsity()
    rows = np.array(sp.row(), dtype=int)
    cols = np.repeat(np.arange(sp.size2()), np.diff(np.array(sp.colind(), dtype=int)))
    return rows, cols


def _linear_map(group: _Group, leaf_maps: dict):
    """(columns, dense block (n_z, len(columns)), constants) of z = A x + c for one group."""
    entries = [leaf for site in group.sites for leaf in leaf_maps[site]]
    entries += [({i: 1.0}, 0.0) for i in sorted(group.var_ids)]
    cols = sorted({c for coefs, _ in entries for c in coefs})
    position = {c: j for j, c in enumerate(cols)}
    block = np.zeros((len(entries), len(cols)))
    for r, (coefs, _) in enumerate(entries):
        for c, v in coefs.items():
            block[r, position[c]] = v
    const = np.array([c for _, c in entries])
    return cols, block, const
