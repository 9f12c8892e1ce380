"""One stick figure at one instant, as the model declares it, seen in one view of the world.

``pose`` turns a row of the trajectory into what is drawn, in world
coordinates (x forward, y to the subject's left, z up) — the segments
(``roles.segments``), the head (``roles.head``: a sphere under the vertex and
the neck to it), the hands (``Hand.wrist`` through the hand's contact set:
the forearm ends at the wrist, the hand reaches into the load), the soles
(``Foot.sole``) and the feet's contact polygons (``Foot.supports`` of three
or more corners), and the load's box (its eight corners: a level box keeps
the world's orientation, a rigid one turns with its body) — and ``draw``
projects it onto an axes in one of ``VIEWS``: ``sagittal`` (x-z, seen from
the subject's right), ``frontal`` (y-z, seen from the front: the subject's
left on the right) or ``top`` (x-y, seen from above).  Positions are true:
a projection drops one world coordinate and scales nothing.  In the
sagittal view the far side (the left names of ``roles.mirror_names``) is
drawn paler; the load is behind the body (before it in the frontal view)
and the hands in front of it.  ``views(skeleton)`` is what the snapshots
show: the sagittal view alone for a model that moves in the x-z plane only,
the sagittal, frontal and top views for a spatial one.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Point3 = tuple[float, float, float]

# view -> (world axis drawn horizontally, world axis drawn vertically, the axis labels)
VIEWS = {
    "sagittal": (0, 2, "x (m)", "z (m)"),
    "frontal": (1, 2, "y (m)", "z (m)"),
    "top": (0, 1, "x (m)", "y (m)"),
}


@dataclass
class Pose:
    segments: list[tuple[Point3, Point3, bool]] = field(default_factory=list)  # (from, to, on the far side)
    neck: tuple[Point3, Point3] | None = None
    head: tuple[Point3, float] | None = None  # centre, radius
    hands: list[list[Point3]] = field(default_factory=list)
    soles: list[tuple[list[Point3], bool, bool]] = field(default_factory=list)  # (points, far side, closed)
    load: list[Point3] | None = None  # the box's eight corners

    def extent(self, view: str = "sagittal") -> tuple[list[float], list[float]]:
        """Every horizontal and every vertical coordinate drawn in ``view`` (for the axes' limits)."""
        h, v, *_ = VIEWS[view]
        points = [p for a, b, _ in self.segments for p in (a, b)]
        points += [p for line in self.hands for p in line] + [p for line, *_ in self.soles for p in line]
        points += list(self.load or ())
        hs, vs = [p[h] for p in points], [p[v] for p in points]
        if self.head:
            centre, radius = self.head
            hs += [centre[h] - radius, centre[h] + radius]
            vs += [centre[v] - radius, centre[v] + radius]
        return hs, vs


def views(skeleton) -> tuple[str, ...]:
    """('sagittal',) for a model whose joints all move in the x-z plane (revolute axes along y, slides
    across it, at q = 0), ('sagittal', 'frontal', 'top') otherwise."""
    kin = skeleton.kinematics(np.zeros(skeleton.n_dof))
    for joint in skeleton.joints:
        axis = np.asarray(kin.axes[joint.name], dtype=float).ravel()
        revolute = joint.kind.name == "REVOLUTE"
        if (revolute and abs(abs(axis[1]) - 1.0) > 1e-9) or (not revolute and abs(axis[1]) > 1e-9):
            return ("sagittal", "frontal", "top")
    return ("sagittal",)


def _place(sk, kin, name: str) -> Point3:
    """World position of a point, or of a body frame's origin (from the row's kinematics, computed once)."""
    from motionspec.dynamics.kinematics import point_position

    point = sk.points.get(name)
    p = point_position(kin, point.body, point.position) if point is not None else kin.bodies[name].p
    return (float(p[0]), float(p[1]), float(p[2]))


def pose(motion, i: int) -> Pose:
    """What row ``i`` of the motion draws."""
    sk = motion.skeleton
    roles = sk.roles
    kin = sk.kinematics(motion.q(i))
    far = {left for left, _ in roles.mirror_names}
    out = Pose()

    def at(name):
        return _place(sk, kin, name)

    for a, b in roles.segments:
        out.segments.append((at(a), at(b), a in far or b in far))
    if roles.head is not None:
        base, top = np.array(at(roles.head.base)), np.array(at(roles.head.top))
        length = float(np.linalg.norm(top - base))
        if length > 0:
            radius = 0.5 * roles.head.size * length
            up = (top - base) / length
            out.head = (tuple(top - radius * up), radius)
            out.neck = (tuple(base), tuple(top - 2 * radius * up))
    for hand in roles.hands:
        names = ((hand.wrist,) if hand.wrist else ()) + tuple(hand.contact_set)
        if len(names) > 1:
            out.hands.append([at(n) for n in names])
    for foot in roles.feet:
        side = any(n in far for n in (*foot.bodies, *foot.sole))
        if foot.sole:
            out.soles.append(([at(p) for p in foot.sole], side, False))
        for support in foot.supports:
            if len(support) >= 3:  # a polygon (in 2D a support is a heel-to-ball line: the sole draws it)
                out.soles.append(([at(p) for p in support], side, True))
    out.load = _load_corners(motion, kin, i)
    return out


def _load_corners(motion, kin, i: int) -> list[Point3] | None:
    """The load box's eight world corners: a level box around its centre column, a rigid one with its body."""
    load, table = motion.load, motion.table
    if load is None or getattr(load, "size", None) is None:
        return None
    half = np.asarray(load.size, dtype=float) / 2
    local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    placement = getattr(load, "placement", None)
    if placement is None:  # level: translates with the grip, keeps the world's orientation
        if f"{load.name}.x" not in table:
            return None
        y = table[f"{load.name}.y"][i] if f"{load.name}.y" in table else 0.0
        world = np.array([table[f"{load.name}.x"][i], y, table[f"{load.name}.z"][i]]) + local
    else:  # rigid: welded to its body
        body = kin.bodies[load.body]
        R_B, p_B = np.asarray(body.R, dtype=float), np.asarray(body.p, dtype=float)
        R_L, p_L = np.asarray(placement.rotation, dtype=float), np.asarray(placement.translation, dtype=float)
        centre_L = np.asarray(getattr(load, "com", (0.0, 0.0, 0.0)), dtype=float)
        world = (p_B[:, None] + R_B @ (p_L[:, None] + R_L @ (centre_L[:, None] + local.T))).T
    return [tuple(float(c) for c in corner) for corner in world]


def outline(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The convex hull of 2D points, counter-clockwise (Andrew's monotone chain): a box's silhouette."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def half(seq):
        chain: list[tuple[float, float]] = []
        for p in seq:
            while len(chain) >= 2 and ((chain[-1][0] - chain[-2][0]) * (p[1] - chain[-2][1])
                                       - (chain[-1][1] - chain[-2][1]) * (p[0] - chain[-2][0])) <= 1e-15:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(reversed(pts))
    return lower[:-1] + upper[:-1]


def draw(ax, p: Pose, colour, lw: float = 1.5, view: str = "sagittal") -> None:
    """Put a pose on ``ax`` in ``view``: load (behind; in the frontal view before the body), far side (pale,
    sagittal view), near side, head, hands (thick, in front)."""
    from matplotlib.patches import Circle, Polygon

    h, v, *_ = VIEWS[view]

    def flat(point):
        return (point[h], point[v])

    def pale(far):
        return 0.45 if far and view == "sagittal" else 1.0

    if p.load:  # held in front: behind the body seen from the side or from above, before it from the front
        ax.add_patch(Polygon(outline([flat(c) for c in p.load]), closed=True, fc=(*colour[:3], 0.10), ec=colour,
                             lw=0.9 * lw, zorder=5 if view == "frontal" else 2))
    for a, b, far in p.segments:
        ax.plot([a[h], b[h]], [a[v], b[v]], color=colour, lw=lw, alpha=pale(far), zorder=3 if pale(far) < 1 else 4,
                solid_capstyle="round")
    for line, far, closed in p.soles:
        line = [flat(q) for q in line] + ([flat(line[0])] if closed else [])
        ax.plot(*zip(*line), color=colour, lw=(0.6 if closed else 0.8) * lw, alpha=pale(far),
                zorder=3 if pale(far) < 1 else 4, solid_capstyle="round")
    if p.neck:
        ax.plot(*zip(*(flat(q) for q in p.neck)), color=colour, lw=lw, zorder=4, solid_capstyle="round")
    if p.head:
        ax.add_patch(Circle(flat(p.head[0]), p.head[1], fc="none", ec=colour, lw=lw, zorder=5))
    for line in p.hands:
        ax.plot(*zip(*(flat(q) for q in line)), color=colour, lw=2.4 * lw, zorder=6, solid_capstyle="round")
