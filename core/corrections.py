"""The three EAFM corrections, each a function the front calls when its situation arises.

Each returns candidates (existing active nodes, or new points) for the front to test in order
(correction 1 also the smallest angle of the sliver its candidates would avoid);
the front counts the correction in the hole's report when one of its candidates is committed.
Active nodes of other loops are never candidates: those regions are separate.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING

from .geometry2d import circumcircle, min_angle, point_in_triangle, point_segment_distance

if TYPE_CHECKING:  # pragma: no cover
    from .front import Front

Point = tuple[float, float]


def _near_edges(front: Front, node: int, p: Point, radius: float) -> Iterator[tuple[float, int]]:
    """Front edges of node's loop within ``radius`` of p that do not end at node, with their
    distances, in no particular order."""
    loop, nxt, point, px, py = front.loop, front.nxt, front.node_point, front.px, front.py
    loop_id = loop[node]
    for edge in front.edges_in_box(p[0] - radius, p[1] - radius, p[0] + radius, p[1] + radius):
        if loop[edge] != loop_id or edge == node or nxt[edge] == node:
            continue
        a, b = point[edge], point[nxt[edge]]
        dist = point_segment_distance(p, (px[a], py[a]), (px[b], py[b]))
        if dist < radius:
            yield dist, edge


def _edges_near(front: Front, node: int, p: Point, radius: float) -> list[tuple[float, int]]:
    """:func:`_near_edges`, nearest first."""
    return sorted(_near_edges(front, node, p, radius))


# --------------------------------------------------------------------------- correction 1
def threshold_circle(front: Front, node: int, p: Point, radius: float) -> tuple[list[int], float]:
    """Correction 1: no active point lies inside the threshold circle of p.

    Intersect the circle with the nearby front segments. A segment the circle cuts is a part of
    the front that p would crowd without connecting to it (an *unconnected point*): its
    endpoints become candidates, nearest to p first. Also returned: the smallest angle (radians)
    of the triangles p would later make with those segments (pi when the circle cuts none), the
    defect the candidates are there to avoid.
    """
    a, b = front.prv[node], front.nxt[node]
    found: list[tuple[float, int]] = []
    defect = math.pi
    for _, edge in _edges_near(front, node, p, radius):
        defect = min(defect, min_angle(p, front.xy(edge), front.xy(front.nxt[edge])))
        for end in (edge, front.nxt[edge]):
            if end in (node, a, b):
                continue
            x, y = front.xy(end)
            found.append((math.hypot(x - p[0], y - p[1]), end))
    found.sort()
    seen: set[int] = set()
    out = []
    for _, end in found:
        if end not in seen:
            seen.add(end)
            out.append(end)
    return out, defect


# --------------------------------------------------------------------------- correction 2
def overlap_check(front: Front, node: int, p: Point) -> list[int]:
    """Correction 2: the new triangles (v, next, p) and (v, p, prev) would overlap others.

    An active point inside the circumcircle of a triangle made of the starting points and p
    means the triangles reach over part of the front. The active points found so are returned
    nearest to the proposed point p first: the front connects to the first valid one.
    """
    a, b = front.prv[node], front.nxt[node]
    v = front.xy(node)
    loop_id = front.loop[node]
    found: dict[int, float] = {}
    for s, t in ((front.xy(b), p), (p, front.xy(a))):
        circle = circumcircle(v, s, t)
        if circle is None:
            continue
        cx, cy, r2 = circle
        radius = math.sqrt(r2)
        for other in front.nodes_in_box(cx - radius, cy - radius, cx + radius, cy + radius):
            if other in (node, a, b) or front.loop[other] != loop_id:
                continue
            x, y = front.xy(other)
            if (x - cx) ** 2 + (y - cy) ** 2 < r2 * (1.0 - 1e-9):
                found[other] = math.hypot(x - p[0], y - p[1])
    return sorted(found, key=lambda n: (found[n], n))


def ear_blockers(front: Front, node: int) -> list[int]:
    """Active points inside the ear (prev, v, next), nearest to v first: connecting v to one of
    them splits the front instead of cutting an overlapping ear (correction 2 for ears)."""
    a, b = front.prv[node], front.nxt[node]
    v, pa, pb = front.xy(node), front.xy(a), front.xy(b)
    xs, ys = (v[0], pa[0], pb[0]), (v[1], pa[1], pb[1])
    loop_id = front.loop[node]
    found = []
    for other in front.nodes_in_box(min(xs), min(ys), max(xs), max(ys)):
        if other in (node, a, b) or front.loop[other] != loop_id:
            continue
        q = front.xy(other)
        if point_in_triangle(q, pb, pa, v, front.touch_eps) or point_in_triangle(q, v, pb, pa, front.touch_eps):
            found.append((math.hypot(q[0] - v[0], q[1] - v[1]), other))
    found.sort()
    return [n for _, n in found]


# --------------------------------------------------------------------------- correction 3
def too_close_to_front(front: Front, node: int, p: Point, d: float) -> bool:
    """Whether p lies nearer than ``distance_factor * d`` to a front edge that is not v's own."""
    return any(True for _ in _near_edges(front, node, p, front.options.boundary_guard.distance_factor * d))


def boundary_guard(front: Front, node: int, p: Point, d: float, radius: float) -> tuple[list[int], list[Point]]:
    """Correction 3: the new point p is close to the hole's boundary (the front).

    First the threshold radius is enlarged by ``enlarge_factor``: active points inside it are
    candidates (nearest to p first). If there are none, p is moved to the bisection point between
    v and p, repeatedly (at most ``max_bisections`` times) until it is clear of the front.
    """
    guard = front.options.boundary_guard
    a, b = front.prv[node], front.nxt[node]
    enlarged = front.nodes_near(p[0], p[1], guard.enlarge_factor * radius, front.loop[node], (node, a, b))
    if enlarged:
        return enlarged, []
    v = front.xy(node)
    points: list[Point] = []
    q = p
    step = d
    for _ in range(guard.max_bisections):
        q = (0.5 * (v[0] + q[0]), 0.5 * (v[1] + q[1]))
        step *= 0.5
        points.append(q)
        if not too_close_to_front(front, node, q, step):
            break
    return [], points[-1:]
