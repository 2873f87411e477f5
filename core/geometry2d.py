"""Small 2D predicates on plain floats (the front calls them millions of times: no numpy here)."""

from __future__ import annotations

import math

Point = tuple[float, float]


def orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    """Twice the signed area of triangle abc: positive when a, b, c turn counter-clockwise."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_touch(p1: Point, p2: Point, q1: Point, q2: Point, eps: float) -> bool:
    """True if segments p1p2 and q1q2 cross or touch (within ``eps`` of area)."""
    d1 = orient(p1[0], p1[1], p2[0], p2[1], q1[0], q1[1])
    d2 = orient(p1[0], p1[1], p2[0], p2[1], q2[0], q2[1])
    if (d1 > eps and d2 > eps) or (d1 < -eps and d2 < -eps):
        return False
    d3 = orient(q1[0], q1[1], q2[0], q2[1], p1[0], p1[1])
    d4 = orient(q1[0], q1[1], q2[0], q2[1], p2[0], p2[1])
    if (d3 > eps and d4 > eps) or (d3 < -eps and d4 < -eps):
        return False
    if abs(d1) <= eps and abs(d2) <= eps:
        # collinear: overlap of the projections on the longer axis
        axis = 0 if abs(p2[0] - p1[0]) + abs(q2[0] - q1[0]) >= abs(p2[1] - p1[1]) + abs(q2[1] - q1[1]) else 1
        lo1, hi1 = sorted((p1[axis], p2[axis]))
        lo2, hi2 = sorted((q1[axis], q2[axis]))
        return hi1 >= lo2 and hi2 >= lo1
    return True


def point_in_triangle(p: Point, a: Point, b: Point, c: Point, eps: float) -> bool:
    """True if p lies inside or on (within ``eps`` of area) the counter-clockwise triangle abc."""
    return (
        orient(a[0], a[1], b[0], b[1], p[0], p[1]) >= -eps
        and orient(b[0], b[1], c[0], c[1], p[0], p[1]) >= -eps
        and orient(c[0], c[1], a[0], a[1], p[0], p[1]) >= -eps
    )


def point_segment_distance(p: Point, a: Point, b: Point) -> float:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    length2 = dx * dx + dy * dy
    t = 0.0 if length2 == 0.0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / length2))
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)


def circumcircle(a: Point, b: Point, c: Point) -> tuple[float, float, float] | None:
    """Centre and squared radius of the circle through a, b, c; ``None`` if they are collinear."""
    bx, by = b[0] - a[0], b[1] - a[1]
    cx, cy = c[0] - a[0], c[1] - a[1]
    d = 2.0 * (bx * cy - by * cx)
    if d == 0.0:
        return None
    b2, c2 = bx * bx + by * by, cx * cx + cy * cy
    ux = (cy * b2 - by * c2) / d
    uy = (bx * c2 - cx * b2) / d
    return a[0] + ux, a[1] + uy, ux * ux + uy * uy


def min_angle(a: Point, b: Point, c: Point) -> float:
    """Smallest interior angle of triangle abc in radians (0 for a degenerate one)."""
    la = math.hypot(b[0] - c[0], b[1] - c[1])
    lb = math.hypot(c[0] - a[0], c[1] - a[1])
    lc = math.hypot(a[0] - b[0], a[1] - b[1])
    area2 = abs(orient(a[0], a[1], b[0], b[1], c[0], c[1]))
    if area2 == 0.0:
        return 0.0
    # the smallest angle is opposite the shortest side: sin = 2A / (product of the other two)
    sides = sorted((la, lb, lc))
    s = area2 / (sides[1] * sides[2])
    return math.asin(min(1.0, s))
