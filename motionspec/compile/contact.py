"""Ground contact of a phase: which bodies touch the floor when, their force variables and their rows.

Formulation (docs/lift.md, "Contact").  At every node, each body in contact
carries its own ground wrench, made of forces at its support points
(``Foot.supports``: heel and ball of the hindfoot, ball and toe of the
forefoot in 2D; a polygon's corners in 3D).  Each point force is a
non-negative combination of the edges of the friction pyramid,

    f_i = W * sum_e lambda_ie * (g_e, 1),   lambda_ie >= 0,

with g_e = +-mu in 2D (+-mu/sqrt 2 in x and y in 3D, the pyramid inscribed
in the cone) and W the subject's weight.  So every wrench a body can carry
is unilateral, within friction and has its centre of pressure inside its
support *by construction*: these are bounds on the variables, not rows.
(The earlier form, the wrench components as variables with normal,
friction and centre-of-pressure rows, put an unloaded body at the apex of
five active rows on three variables: the constraint Jacobian lost rank at
every foot in the air or about to land, and IPOPT's multipliers grew to
1e4-1e7.)  With ``margin`` the points move that far inwards along the
support.  The rows of the framework-made term ``ground_contact`` are then,
per node,

* the floating-base equations of motion: the bodies' wrenches add up to the
  ground wrench the motion needs (zero where nothing touches the floor);
* the support points of every body in contact on the floor, |z| <= tolerance;
* optionally (``between_nodes``), between two nodes on a single foot, the
  whole reaction pushing, within friction and inside that foot (dynamics at
  the midpoint: ``_between_rows``);
* optionally (``no_slip``), the support points of every body that carries
  force moving at most that fast, at its nodes and midpoints (``no_slip_rows``);

and a body's forces are zero (bounds) at its last node before it lifts off
(a foot leaves the floor unloaded).  Between the nodes (the result files'
100 Hz samples) ``sample_table`` interpolates every body's wrench and
``project_table`` moves them, per sample, to the nearest wrenches that obey
the contact conditions and add up to the total, so the equations of motion
hold at every sample; ``results.checks`` reports any sample where a contact
condition cannot hold.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motionspec.dynamics.contact import COMPONENTS, ContactWrench, is_sagittal, spanned_components
from motionspec.registry.plugin import ConstraintTerm, Row

WINDOW_SLACK = 1e-9  # a node at a window's end is in contact


@dataclass(frozen=True)
class ContactModel:
    """The contact bodies of a phase, when they touch the floor, and the friction (see module docstring)."""

    bodies: tuple[str, ...]
    windows: tuple[tuple[tuple[float, float], ...], ...]  # per body
    supports: tuple[tuple[str, ...], ...]  # per body: skeleton point names
    friction: float
    tolerance: float  # support points within this height of the floor (m)
    components: tuple[int, ...]  # indices into COMPONENTS that carry load (the floating base's span)
    weight: float  # W (N): the scale of the wrench variables
    margin: float = 0.0  # the centres of pressure this far inside their supports at the nodes (m)
    feet: tuple[tuple[int, int], ...] = ()  # per body: (index of its foot, its place in the foot, rear first)
    between_nodes: bool = False  # rows on the total reaction between the nodes in single support
    friction_margin: float = 0.0  # the NLP's forces within (1 - this) mu; the result samples are judged with mu
    no_slip: float | None = None  # m/s: loaded support points move at most this fast (None: not held)

    @property
    def friction_in_rows(self) -> float:
        """The coefficient the NLP's forces obey: mu less the margin (a band for the motion between the nodes)."""
        return self.friction * (1.0 - self.friction_margin)

    @property
    def planar(self) -> bool:
        """A sagittal model: forces in x and z, moments about y only."""
        return is_sagittal(self.components)

    def active(self, s: float) -> tuple[int, ...]:
        """Indices of the bodies in contact at normalized time s."""
        return tuple(b for b, windows in enumerate(self.windows)
                     if any(a - WINDOW_SLACK <= s <= e + WINDOW_SLACK for a, e in windows))

    @property
    def generators(self) -> tuple[tuple[float, float, float], ...]:
        """Edges (g_x, g_y, 1) of the friction pyramid; a point force is W * sum lambda_e * edge_e, lambda >= 0."""
        mu = self.friction_in_rows
        if self.planar:
            return ((mu, 0.0, 1.0), (-mu, 0.0, 1.0))
        m = mu / np.sqrt(2.0)
        return tuple((sx * m, sy * m, 1.0) for sx in (1.0, -1.0) for sy in (1.0, -1.0))

    def n_forces(self, b: int) -> int:
        """Force variables of body ``b`` at a node: one per support point and pyramid edge."""
        return len(self.supports[b]) * len(self.generators)

    def layout(self, s_nodes: Sequence[float]) -> list[tuple[int, int, int]]:
        """(node, body index, force index) of each force variable, node-major: every body in contact."""
        return [(k, b, j) for k, s in enumerate(s_nodes) for b in self.active(float(s)) for j in range(self.n_forces(b))]

    def variable_names(self, s_nodes: Sequence[float]) -> list[str]:
        n_gen = len(self.generators)
        return [f"L[{k},{self.bodies[b]},{self.supports[b][j // n_gen]}.{j % n_gen}]"
                for k, b, j in self.layout(s_nodes)]

    def leaving(self, s_nodes: Sequence[float]) -> np.ndarray:
        """Per force variable: True at a body's last node before it lifts off (its forces are zero there)."""
        out = []
        for k, b, _ in self.layout(s_nodes):
            nxt = self.active(float(s_nodes[k + 1])) if k + 1 < len(s_nodes) else (b,)
            out.append(b not in nxt)
        return np.array(out, dtype=bool)


def contact_model(spec, skeleton, load_mass: float = 0.0) -> ContactModel | None:
    """The ``ContactModel`` of a phase's validated ``ground_contact`` section (None without one)."""
    if spec is None:
        return None
    windows = spec.windows()
    bodies = tuple(windows)
    weight = (skeleton.total_mass + load_mass) * skeleton.gravity
    feet = {body: (i, foot.bodies.index(body)) for i, foot in enumerate(skeleton.roles.feet) for body in foot.bodies}
    return ContactModel(bodies, tuple(tuple(windows[b]) for b in bodies),
                        tuple(skeleton.roles.support_of(b) for b in bodies), float(spec.friction),
                        float(spec.tolerance), spanned_components(skeleton), float(weight), float(spec.margin),
                        tuple(feet.get(b, (-1 - i, 0)) for i, b in enumerate(bodies)), bool(spec.between_nodes),
                        float(spec.friction_margin), None if spec.no_slip is None else float(spec.no_slip))


# ------------------------------------------------------------------ wrenches at nodes
def force_points(model: ContactModel, b: int, corners: Sequence) -> list:
    """Where body ``b``'s point forces act: its support points, moved ``margin`` inwards (2D: along x;
    3D: towards the support's centroid)."""
    d = model.margin
    if not d:
        return list(corners)
    if model.planar:
        (xr, yr, zr), (xf, yf, zf) = corners[0], corners[-1]
        return [(xr + d, yr, zr), (xf - d, yf, zf)] if len(corners) == 2 else list(corners)
    cx = sum(c[0] for c in corners) / len(corners)
    cy = sum(c[1] for c in corners) / len(corners)
    out = []
    for x, y, z in corners:
        shrink = d / ((x - cx) ** 2 + (y - cy) ** 2) ** 0.5
        out.append((x - shrink * (x - cx), y - shrink * (y - cy), z))
    return out


def body_wrench(model: ContactModel, b: int, lambdas: Sequence, corners: Sequence) -> ContactWrench:
    """The wrench (force, moment about the world origin) of body ``b``'s point forces W * lambda * edge."""
    W, gens = model.weight, model.generators
    force = [0.0, 0.0, 0.0]
    moment = [0.0, 0.0, 0.0]
    for i, p in enumerate(force_points(model, b, corners)):
        f = [0.0, 0.0, 0.0]
        for e, g in enumerate(gens):
            lam = lambdas[i * len(gens) + e]
            f = [f[a] + W * g[a] * lam for a in range(3)]
        force = [force[a] + f[a] for a in range(3)]
        r_x_f = (p[1] * f[2] - p[2] * f[1], p[2] * f[0] - p[0] * f[2], p[0] * f[1] - p[1] * f[0])
        moment = [moment[a] + r_x_f[a] for a in range(3)]
    return ContactWrench(model.bodies[b], tuple(force), tuple(moment))


def node_wrenches(model: ContactModel, active: Sequence[int], lambdas: Sequence[Sequence], corners: Sequence
                  ) -> list[ContactWrench]:
    """The wrenches of the bodies ``active`` at one node from their force variables and support points."""
    return [body_wrench(model, b, lam, pts) for b, lam, pts in zip(active, lambdas, corners)]


def value_table(model: ContactModel, s_nodes: Sequence[float], values: np.ndarray, supports: list[np.ndarray]
                ) -> np.ndarray:
    """(n_nodes, n_bodies, 6) wrenches (N, N m) from the design vector's force part and the support points
    (``support_positions``, numeric) at the nodes."""
    table = np.zeros((len(s_nodes), len(model.bodies), 6))
    values = np.asarray(values, dtype=float)
    start = 0
    for k, s in enumerate(s_nodes):
        for b in model.active(float(s)):
            n = model.n_forces(b)
            corners = [tuple(float(v) for v in supports[b][i, :, k]) for i in range(supports[b].shape[0])]
            w = body_wrench(model, b, list(values[start:start + n]), corners)
            table[k, b] = (*w.force, *w.moment)
            start += n
    return table


def wrenches_of(model: ContactModel, table: np.ndarray) -> list[ContactWrench]:
    """Per-body ``ContactWrench`` arrays from a (n, n_bodies, 6) table, as they are (the node values)."""
    return [ContactWrench(body, tuple(table[:, b, j] for j in range(3)), tuple(table[:, b, j] for j in range(3, 6)))
            for b, body in enumerate(model.bodies)]


def node_offsets(model: ContactModel, s_nodes: Sequence[float]) -> np.ndarray:
    """Where each node's force variables start in the force part of the design vector (length n_nodes + 1)."""
    counts = [sum(model.n_forces(b) for b in model.active(float(s))) for s in s_nodes]
    return np.concatenate([[0], np.cumsum(counts)]).astype(int)


def table_wrenches(model: ContactModel, s: np.ndarray, table: np.ndarray, total_force, total_moment
                   ) -> list[ContactWrench]:
    """Per-body wrench arrays over all nodes from ``table`` (n_nodes, n_bodies, 6) of wrenches in N, N m.

    Only the active, non-last bodies' entries are read: at each node the last
    body in contact gets the rest of the total ground wrench, and bodies not
    in contact get nothing.
    """
    n = len(s)
    out = np.zeros((n, len(model.bodies), 6))
    totals = _totals(total_force, total_moment, n)
    for k, sk in enumerate(s):
        active = model.active(float(sk))
        if not active:
            continue
        free = list(active[:-1])
        out[k, free] = table[k, free]
        out[k, active[-1]] = totals[k] - out[k, free].sum(axis=0)
    return [ContactWrench(body, tuple(out[:, b, j] for j in range(3)), tuple(out[:, b, j] for j in range(3, 6)))
            for b, body in enumerate(model.bodies)]


def wrench_table(model: ContactModel, wrenches: dict, n: int) -> np.ndarray:
    """(n, n_bodies, 6) array of per-body ``ContactWrench`` values (zeros for a body without one)."""
    table = np.zeros((n, len(model.bodies), 6))
    for b, body in enumerate(model.bodies):
        w = wrenches.get(body)
        if w is not None:
            table[:, b] = np.stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (*w.force, *w.moment)],
                                   axis=1)
    return table


def sample_table(model: ContactModel, s_nodes: np.ndarray, node_table: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Every body's wrench at the samples ``s``, linear between the nodes (the last body in contact is then
    given the rest of the total by ``table_wrenches``, so the equations of motion hold at each sample)."""
    out = np.zeros((len(s), *node_table.shape[1:]))
    for b in range(node_table.shape[1]):
        for c in range(6):
            out[:, b, c] = np.interp(s, s_nodes, node_table[:, b, c])
    return out


def between_wrenches(ctx, s: float) -> list[ContactWrench]:
    """The bodies' contact wrenches at normalized time s between two nodes, as the result files define them.

    The result samples interpolate every body's wrench linearly between the
    nodes (``sample_table``) and ``project_table`` then moves them to the
    nearest wrenches (least squares, the same scale for every body) that add up
    to the total the motion needs and obey the contact conditions.  While no
    contact condition binds there, that nearest point is closed-form: each
    body in contact gets its interpolated wrench plus an equal share of what
    the interpolation misses.  That is the expression used here (smooth, for
    rows such as ``torque_limits`` with ``between_nodes``); where the
    projection has to move a body onto its friction or support limits the
    samples differ, and ``results.checks`` judges the samples.
    """
    model = ctx.contact
    if model is None:
        return []
    active = model.active(s)
    if not active:
        return []
    k = int(np.clip(np.searchsorted(ctx.s, s, side="right") - 1, 0, ctx.n_nodes - 2))
    s0, s1 = float(ctx.s[k]), float(ctx.s[k + 1])
    t = (s - s0) / (s1 - s0)
    needed = ctx.ground_wrench_at(s)
    wrenches = []
    for b in active:
        body = model.bodies[b]
        w0, w1 = ctx.contact_wrench(k, body), ctx.contact_wrench(k + 1, body)
        wrenches.append([[(1.0 - t) * a + t * c for a, c in zip(w0[part], w1[part])] for part in (0, 1)])
    share = 1.0 / len(active)
    for part in (0, 1):
        for axis in range(3):
            if (3 * part + axis) not in model.components:
                continue  # not spanned: every body's value is zero (planar models)
            missing = needed[part][axis] - sum(w[part][axis] for w in wrenches)
            for w in wrenches:
                w[part][axis] = w[part][axis] + share * missing
    return [ContactWrench(model.bodies[b], tuple(w[0]), tuple(w[1])) for b, w in zip(active, wrenches)]


def support_positions(model: ContactModel, skeleton, kinematics, n: int) -> list[np.ndarray]:
    """Per body: world positions of its support points at ``n`` nodes, shape (n_points, 3, n)."""
    from motionspec.dynamics.kinematics import point_kinematics

    out = []
    for support in model.supports:
        corners = []
        for name in support:
            point = skeleton.points[name]
            p = point_kinematics(kinematics, point.body, point.position).p
            corners.append([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in p])
        out.append(np.array(corners, dtype=float).reshape(len(support), 3, n))
    return out


def _static_point_forces(model: ContactModel, totals_k, active: Sequence[int], supports: list[np.ndarray], k: int):
    """[(body, support-point index, x, y, vertical force)] splitting one node's total vertical force and moment
    over the support points of the bodies in contact (non-negative least squares, drawn towards an even split);
    [] when nothing pushes."""
    from scipy.optimize import nnls

    fx, fy, fz, mx, my, mz = totals_k
    points = [(b, i, supports[b][i, :, k]) for b in active for i in range(supports[b].shape[0])]
    if not points or fz <= 0:
        return []
    xy = np.array([p[:2] for _, _, p in points])
    m = len(points)
    rows = [np.ones(m), xy[:, 0]] + ([] if model.planar else [xy[:, 1]])
    rhs = [fz, -my] + ([] if model.planar else [mx])
    lam = 1e-6  # the even split only breaks ties: the totals dominate
    A = np.vstack([np.array(rows), np.sqrt(lam) * np.eye(m)])
    rhs_all = np.concatenate([rhs, np.sqrt(lam) * np.full(m, fz / m)])
    f, _ = nnls(A, rhs_all / fz)  # in units of the total vertical force
    return [(b, i, float(x), float(y), float(v * fz)) for (b, i, _), (x, y), v in zip(points, xy, f)]


def static_table(model: ContactModel, s: np.ndarray, supports: list[np.ndarray], total_force, total_moment
                 ) -> np.ndarray:
    """A plausible split of the total ground wrench over the bodies at each node (``_static_point_forces``);
    each body's horizontal force and free moment in proportion to its vertical force."""
    n = len(s)
    totals = _totals(total_force, total_moment, n)
    table = np.zeros((n, len(model.bodies), 6))
    for k, sk in enumerate(s):
        active = model.active(float(sk))
        split = _static_point_forces(model, totals[k], active, supports, k)
        fx, fy, fz, _, _, mz = totals[k]
        for b_index in active:
            mine = [(x, y, f) for b, _, x, y, f in split if b == b_index]
            fz_b = sum(f for _, _, f in mine)
            if fz_b <= 0.0:
                continue
            x_b = sum(x * f for x, _, f in mine) / fz_b
            y_b = sum(y * f for _, y, f in mine) / fz_b
            share = fz_b / fz
            table[k, b_index] = (share * fx, share * fy, fz_b, y_b * fz_b, -x_b * fz_b, share * mz)
    return table


def static_values(model: ContactModel, s: np.ndarray, supports: list[np.ndarray], total_force, total_moment
                  ) -> np.ndarray:
    """Force variables (layout order) of the static split: each support point's share of the vertical force,
    the horizontal force in proportion, written on the pyramid's edges (clipped at zero where the split
    would need more friction than mu)."""
    n = len(s)
    totals = _totals(total_force, total_moment, n)
    W, gens = model.weight, model.generators
    m = abs(gens[0][0])
    values = []
    for k, sk in enumerate(s):
        active = model.active(float(sk))
        split = {(b, i): f for b, i, _, _, f in _static_point_forces(model, totals[k], active, supports, k)}
        fx, fy, fz = totals[k][:3]
        for b in active:
            for i in range(len(model.supports[b])):
                f = split.get((b, i), 0.0)
                tx, ty = (fx * f / fz, fy * f / fz) if fz > 0 else (0.0, 0.0)
                for g in gens:
                    lateral = 0.0 if model.planar else np.sign(g[1]) * ty / m
                    lam = (f + np.sign(g[0]) * tx / m + lateral) / (len(gens) * W)
                    values.append(max(0.0, lam))
    return np.array(values)


# Weights of the equations' slack against the distance to the interpolated wrenches (both scaled to order one).
# 1e8 made Clarabel fail on a sample of a 190 cm subject's transition_1 whose motion needs |Fx|/Fz = 0.51
# (the fallback, the interpolation, then put -38 N on one foot); 1e6 solves it, 1e3 is the fallback.
SLACK_PENALTIES = (1e6, 1e3)


def project_table(model: ContactModel, s: np.ndarray, table: np.ndarray, supports: list[np.ndarray],
                  total_force, total_moment) -> np.ndarray:
    """The wrenches nearest to ``table`` that obey the contact conditions and add up to the total, per sample.

    Used between the nodes: linear interpolation of the node wrenches alone
    would leave the last body in contact whatever the interpolation misses
    (its centre of pressure ran 10 cm off its support in the lift).  A small
    QP per sample (Clarabel through qpsolvers): minimize the scaled distance
    to the interpolated wrenches subject to the rows of ``GroundContact`` and
    to the floating-base equations, the latter with a heavily penalized slack
    so that a motion no contact can carry still gets its nearest wrenches
    (and the plausibility report says where).
    """
    from qpsolvers import solve_qp
    from scipy.sparse import csc_matrix

    n = len(s)
    totals = _totals(total_force, total_moment, n)
    out = table.copy()
    comps = list(model.components)
    sigma = np.array([model.weight if c < 3 else 0.1 * model.weight for c in comps])
    for k, sk in enumerate(s):
        active = model.active(float(sk))
        if not active:
            continue
        nb, nc = len(active), len(comps)
        nv = nb * nc + nc  # wrenches, then the slack of the equations, all in units of sigma (W, 0.1 W m)
        scale = np.tile(sigma, nb + 1)
        # Slack (used only when no contact can carry the motion) on the tangential forces and the moments, not
        # on F_z: the report then shows friction beyond mu or a centre of pressure off the foot, never a foot
        # pulling on the floor (a negative total F_z has no solution: the interpolation is kept and reported).
        free = np.array([c != 2 for c in comps])
        target = np.concatenate([table[k, b, comps] for b in active] + [np.zeros(nc)]) / scale
        A = np.hstack([np.tile(np.eye(nc), nb), np.diag(free.astype(float))])
        G = np.vstack([_contact_inequalities(model, supports[b][:, :, k], j * nc, nv) for j, b in enumerate(active)])
        G = G * scale[None, :]
        G /= np.maximum(np.abs(G).max(axis=1, keepdims=True), 1e-12)  # each row of order one
        x = None
        for penalty in SLACK_PENALTIES:  # a stiffer penalty first; a softer one where Clarabel fails on it
            P = np.diag(np.concatenate([np.ones(nb * nc), np.where(free, penalty, 1.0)]))
            with warnings.catch_warnings():  # an inexact QP ("almost solved") is still the nearest we have
                warnings.simplefilter("ignore")
                x = solve_qp(csc_matrix(P), -P @ target, csc_matrix(G), np.zeros(len(G)), csc_matrix(A),
                             totals[k, comps] / sigma, solver="clarabel")
            if x is not None:
                break
        if x is None:
            continue
        x = x * scale
        for j, b in enumerate(active):
            out[k, b, comps] = x[j * nc:(j + 1) * nc]
    return out


def _contact_inequalities(model: ContactModel, corners: np.ndarray, offset: int, nv: int) -> np.ndarray:
    """Rows G of G w <= 0 for one body's wrench at ``offset`` (the rows of ``GroundContact``, linear in w)."""
    col = {c: offset + j for j, c in enumerate(model.components)}
    rows = []

    def row(**coefs) -> None:
        r = np.zeros(nv)
        for name, value in coefs.items():
            c = COMPONENTS.index(name)
            if c in col:
                r[col[c]] += value
        rows.append(r)

    mu_t = model.friction if model.planar else model.friction / np.sqrt(2.0)
    row(fz=-1.0)
    row(fx=1.0, fz=-mu_t)
    row(fx=-1.0, fz=-mu_t)
    if not model.planar:
        row(fy=1.0, fz=-mu_t)
        row(fy=-1.0, fz=-mu_t)
        for i in range(len(corners)):
            a, b = corners[i], corners[(i + 1) % len(corners)]
            nx, ny = b[1] - a[1], a[0] - b[0]
            row(my=-nx, mx=ny, fz=-(nx * a[0] + ny * a[1]))
    else:
        row(my=1.0, fz=corners[0][0])  # My + x_rear Fz <= 0
        row(my=-1.0, fz=-corners[-1][0])  # -My - x_front Fz <= 0
    return np.array(rows)


def _totals(total_force, total_moment, n: int) -> np.ndarray:
    """(n, 6) total ground wrench over the nodes or samples."""
    return np.stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in (*total_force, *total_moment)],
                    axis=1)


# ------------------------------------------------------------------ seams
MIRROR_SIGNS = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)  # a wrench seen in the sagittal mirror: fy, mx, mz flip


def seam_wrench(ctx, k: int, body: str) -> list:
    """The spanned components of ``body``'s ground wrench at node k in units of W (moments in W m about the
    body's origin, so a phase solved in a shifted frame compares alike)."""
    model = ctx.contact
    force, moment = ctx.contact_wrench(k, body)
    origin = ctx.body_point(k, body, (0.0, 0.0, 0.0)).p
    lever = [moment[i] - (origin[(i + 1) % 3] * force[(i + 2) % 3] - origin[(i + 2) % 3] * force[(i + 1) % 3])
             for i in range(3)]
    full = list(force) + lever
    return [full[c] / model.weight for c in model.components]


def wrench_seam_rows(target, k_target: int, source, k_source: int, rename, mirror: bool):
    """(label, expression) rows: each body's wrench at the target end equal to its counterpart's at the source end.

    ``rename`` maps a target body to the source body it continues (its mirror
    image across a mirrored edge).  Bodies in contact at only one of the two
    ends are left free (a foot landing or lifting off at the seam), and so is
    one of the shared bodies: the total ground wrench is already continuous
    through q, q-dot, q-ddot, so the last body's equations would repeat them.
    """
    if target.contact is None or source.contact is None:
        return []
    there = set(source.contact_bodies(k_source))
    shared = [b for b in target.contact_bodies(k_target) if rename(b) in there]
    rows = []
    for body in shared[:-1]:
        signs = [MIRROR_SIGNS[c] if mirror else 1.0 for c in target.contact.components]
        here, other = seam_wrench(target, k_target, body), seam_wrench(source, k_source, rename(body))
        for c, a, b, sign in zip(target.contact.components, here, other, signs):
            rows.append((f"wrench.{body}.{COMPONENTS[c]}", a - sign * b))
    return rows


def rest_components(model: ContactModel, bodies: Sequence[str]) -> list[tuple[str, str, int]]:
    """(body, support point, axis 0 = x or 2 = z) whose velocities, all zero, hold ``bodies`` still (planar).

    Each rigid contact body's motion (v_x, v_z, pitch rate) is fixed once: v_z of every support point (two
    points a foot length apart: no pitch rate) and v_x of one point per group of bodies sharing a point (a
    hindfoot and a forefoot share the ball), so no component is implied by the others (a foot flat on the
    floor, hindfoot and forefoot: four components for its four degrees of freedom).  Empty for a 3D model.
    """
    if not model.planar:
        return []
    out, seen = [], set()
    for body in bodies:
        support = model.supports[model.bodies.index(body)]
        joined = any(name in seen for name in support)
        for i, name in enumerate(support):
            if i == 0 and not joined:
                out.append((body, name, 0))
            if name not in seen:
                out.append((body, name, 2))
            seen.add(name)
    return out


def at_rest_rows(ctx, k: int) -> list[tuple[str, object]]:
    """(label, value) rows, each = 0: the bodies in contact at node ``k`` do not slide (``rest_components``;
    empty for a 3D model)."""
    model = ctx.contact
    if model is None:
        return []
    return [(f"{body}.{name}.v{'xyz'[axis]}@{k}", ctx.point(k, name).v[axis])
            for body, name, axis in rest_components(model, ctx.contact_bodies(k))]


def no_slip_rows(ctx, model: ContactModel):
    """Rows |v| <= ``model.no_slip`` on the support points of the bodies that carry load (planar models).

    A point that carries ground reaction under static friction does not slide.  Holding the feet's
    points within a band of their positions at the nodes does not say so: a 2 mm band every 25 ms lets a
    point move 4 mm between two nodes, 16 cm/s, and a support point that no ``foot_contact`` target names
    (the toe of a forefoot while ball and heel are held) is held on the floor only.  These rows bound the
    velocities of ``rest_components`` (a set with no component implied by the others, so the bands stay
    independent where they bind) of every body in contact: at each of its nodes (at the last before it lifts
    off its forces are zero, but the samples before it carry their share of the previous node's: without a
    row there the carry's pushing-off forefoot slid at 11 cm/s 10 ms before it left the floor) and at the
    midpoint between two nodes both in contact.  A body leaves the floor, and lands on it, at rest.  A band, not v = 0: with equalities
    at every node the feet's splines would be over-determined, as for ``foot_contact``'s positions.
    """
    speed = model.no_slip
    n = ctx.n_nodes
    for k in range(n):
        s = float(ctx.s[k])
        for body, name, axis in rest_components(model, ctx.contact_bodies(k)):
            yield Row(f"no_slip.{body}.{name}.v{'xyz'[axis]}@{k}", ctx.point(k, name).v[axis], -speed, speed, s=s)
        if k + 1 < n:
            mid = 0.5 * (s + float(ctx.s[k + 1]))
            touching = set(model.active(mid))  # not in a flight shorter than a node interval between two windows
            both = [model.bodies[b] for b in model.active(s) if b in model.active(float(ctx.s[k + 1])) and b in touching]
            for body, name, axis in rest_components(model, both):
                v = ctx.point_state_at(mid, name).v[axis]
                yield Row(f"no_slip.{body}.{name}.v{'xyz'[axis]}@{k}+", v, -speed, speed, s=mid)


# ------------------------------------------------------------------ the constraint term
class GroundContact(ConstraintTerm):
    """Contact physics of the phase's ``ground_contact`` bodies (framework-made; see the module docstring).

    Rows per node, in units of the subject's weight W (moments W m): the
    bodies' wrenches add up to the ground wrench the motion needs (the
    floating-base equations of motion; zero where nothing touches the floor),
    and the support points of the bodies in contact lie on the floor (and,
    with ``no_slip``, do not slide while they carry force).  Unilateral
    contact, friction and the centres of pressure hold by the construction
    of the wrenches (bounds on the force variables).
    """

    subject_parametric = True  # reads the subject through the context only (registry.plugin.Plugin)

    def rows(self, ctx):
        model = ctx.contact
        if model is None:
            return
        W = model.weight
        for k in range(ctx.n_nodes):
            active = ctx.contact_bodies(k)
            s = float(ctx.s[k])
            needed = ctx.ground_wrench(k)
            carried = [ctx.contact_wrench(k, body) for body in active]
            label = "balance" if active else "flight"
            for c in model.components:
                part, axis = (0, c) if c < 3 else (1, c - 3)
                value = needed[part][axis] - sum(w[part][axis] for w in carried)
                yield Row(f"{label}.{COMPONENTS[c]}@{k}", value / W, 0.0, 0.0, s=s)
            for body in active:
                support = model.supports[model.bodies.index(body)]
                for name in support:
                    yield Row(f"{body}.{name}.z@{k}", ctx.point(k, name).p[2], -model.tolerance, model.tolerance, s=s)
            if model.between_nodes and k + 1 < ctx.n_nodes:  # at the midpoint (what the bundled delivery was
                # measured with for all six subjects; the knots too, as torque_limits does, is not measured yet)
                yield from self._between_rows(ctx, model, f"{k}+", 0.5 * (s + float(ctx.s[k + 1])))
        if model.no_slip is not None:
            yield from no_slip_rows(ctx, model)

    def _between_rows(self, ctx, model: ContactModel, suffix: str, s: float):
        """Between nodes k and k+1, on one foot: the whole reaction pushes, within friction, inside that foot.

        The wrench variables live at the nodes only, but the motion between them
        still needs a ground reaction the feet can give.  With every body in
        contact on one foot (single support, the case where the nodes alone let
        the centre of pressure run 1.6 cm off the toes between them), that
        exists exactly when the total's centre of pressure lies between the
        foot's rear-most and front-most support points.  (With two feet on the
        floor the region spans both and is rarely binding; 3D is not done yet.)
        The instant is the midpoint between the two nodes.
        """
        active = model.active(s)
        if not active or not model.planar or not model.feet or len({model.feet[b][0] for b in active}) != 1:
            return
        W, mu = model.weight, model.friction_in_rows
        (fx, _, fz), (_, my, _) = ctx.ground_wrench_at(s)
        ordered = sorted(active, key=lambda b: model.feet[b][1])
        rear = ctx.point_at(s, model.supports[ordered[0]][0])
        front = ctx.point_at(s, model.supports[ordered[-1]][-1])
        label = f"between.{model.bodies[ordered[0]]}"
        yield Row(f"{label}.normal@{suffix}", fz / W, 0.0, None, s=s)
        yield Row(f"{label}.friction_x+@{suffix}", (mu * fz - fx) / W, 0.0, None, s=s)
        yield Row(f"{label}.friction_x-@{suffix}", (mu * fz + fx) / W, 0.0, None, s=s)
        yield Row(f"{label}.cop_rear@{suffix}", (-my - rear[0] * fz) / W, 0.0, None, s=s)
        yield Row(f"{label}.cop_front@{suffix}", (front[0] * fz + my) / W, 0.0, None, s=s)
