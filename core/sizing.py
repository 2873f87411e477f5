"""The patch's target edge length at each point of a hole (``FillOptions.sizing``).

``"rim"`` follows the rim: each rim point takes the mean length of its two rim edges (at most
the hole's width there), smoothed along the loop, and a point inside the hole takes the mean of
the rim points' lengths weighted by the rim length each stands for over the squared distance.
Next to the rim that is the nearest rim stretch's length, so a rim that runs from a dense part of
the mesh to a coarse one gets a patch graded the same way; deep inside it tends to the rim's
length-weighted mean. ``"uniform"`` gives every point the mean rim edge (one length for the
whole hole).
"""

from __future__ import annotations

import itertools

import numpy as np

from .cancel import checkpoint
from .loops import ranges
from .vectors import predecessors, successors

#: Rounds of [1/4, 1/2, 1/4] smoothing of the rim points' lengths along the loop: a jagged rim's
#: alternating short and long edges are one density, not two.
RIM_SMOOTHING = 32


def _edges(polygon: np.ndarray) -> np.ndarray:
    return np.linalg.norm(successors(polygon) - polygon, axis=1)  # edge k: k -> k+1


def widths(polygon: np.ndarray, reach: np.ndarray, space: np.ndarray | None = None) -> np.ndarray:
    """How far each point of the closed counter-clockwise ``polygon`` ``(n, 2)`` lies from the far
    side of the region inside it, looked for within ``reach`` (per point; inf beyond): the
    distance to the nearest other point that is no neighbour along the rim (its way round the
    rim is over twice as long as the straight line) and that the point sees across the region
    (the line between them leaves each into the region, not across the mesh outside), among
    the points in the same or a neighbouring cell of a grid in the plane, of cells as large as
    the largest reach (the front works in the plane: two stretches of rim that a developed or
    circle frame lays far apart are no narrow part of the region it fills, however close they
    come in space). ``space``: the points where they really are (3D, in the same order), to
    measure the distances in: a slanted view of a steep rim shows spikes that are not narrow at
    all. A small rim is searched pair by pair; a larger one cell by cell, so the cost grows
    with the number of points, not its square."""
    n = len(polygon)
    space = polygon if space is None else np.asarray(space, dtype=np.float64)
    out = np.full(n, np.inf)
    if n < 4:
        return out
    edges = _edges(space)
    at = np.concatenate([[0.0], np.cumsum(edges)[:-1]])  # arc length at each point
    perimeter = float(edges.sum())
    tangent = successors(polygon) - predecessors(polygon)
    inward = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # left of the rim: the region
    cell = float(np.max(reach))
    if not cell > 0.0 or not np.isfinite(cell):
        return out
    key = np.floor((polygon - polygon.min(axis=0)) / cell).astype(np.int64)
    if n <= ALL_PAIRS:
        # a small rim: every pair of neighbouring cells in one step
        i, j = np.divmod(np.arange(n * n), n)
        near = np.abs(key[i] - key[j]).max(axis=1) <= 1
        _nearest_across(out, i[near], j[near], polygon, space, at, perimeter, inward, reach)
        return out
    cols = int(key[:, 1].max()) + 3
    flat = (key[:, 0] + 1) * cols + (key[:, 1] + 1)
    order = np.argsort(flat, kind="stable")
    sorted_flat = flat[order]
    for di, dj in itertools.product((-1, 0, 1), repeat=2):
        checkpoint()
        target = flat + di * cols + dj
        lo = np.searchsorted(sorted_flat, target, side="left")
        hi = np.searchsorted(sorted_flat, target, side="right")
        _nearest_across(out, np.repeat(np.arange(n), hi - lo), order[ranges(lo, hi)],
                        polygon, space, at, perimeter, inward, reach)
    return out


#: Rims of at most this many points are searched pair by pair in :func:`widths` (a hole of a
#: scan is mostly small: 123 ms -> 26 ms over the elephant's 171 loops), larger ones through a grid.
ALL_PAIRS = 96


def _nearest_across(out: np.ndarray, i: np.ndarray, j: np.ndarray, polygon: np.ndarray, space: np.ndarray,
                    at: np.ndarray, perimeter: float, inward: np.ndarray, reach: np.ndarray) -> None:
    """Lower ``out[i]`` to the distance to ``j`` for the pairs that face each other across the
    region (see :func:`widths`)."""
    d_vec = polygon[j] - polygon[i]
    d = np.linalg.norm(space[j] - space[i], axis=1)
    arc = np.abs(at[i] - at[j])
    arc = np.minimum(arc, perimeter - arc)
    across = ((arc > 2.0 * d) & (d < reach[i])
              & ((d_vec * inward[i]).sum(axis=1) > 0.0) & ((d_vec * inward[j]).sum(axis=1) < 0.0))
    np.minimum.at(out, i[across], d[across])


def rim_sizes(polygon: np.ndarray, rounds: int = RIM_SMOOTHING, inside: bool = True,
              space: np.ndarray | None = None) -> np.ndarray:
    """Length at each point of the closed ``polygon`` ``(n, 2)``: the mean of its two edges, at
    most the region's width there (:func:`widths`, measured in ``space`` if given: a narrow
    channel gets triangles that fit across it), smoothed ``rounds`` times along the loop.
    ``inside`` False: the region lies outside the polygon (an island's border), whose own width
    says nothing of it."""
    edges = _edges(polygon)
    sizes = 0.5 * (edges + predecessors(edges))
    if inside:
        # (the width in space, on the lengths' scale in the plane)
        scale = 1.0 if space is None else float(edges.sum() / max(_edges(np.asarray(space)).sum(), 1e-300))
        sizes = np.minimum(sizes, scale * widths(polygon, sizes / scale, space))
    return smoothed_along_loop(sizes, rounds)


def smoothed_along_loop(values: np.ndarray, rounds: int) -> np.ndarray:
    """``values`` around a closed loop after ``rounds`` of [1/4, 1/2, 1/4] smoothing. (Each
    round reads the loop through one buffer padded with the ends' neighbours; np.roll, twice a
    round, cost nearly four times as much on a scan's small holes. The same operations in the same
    order: the same figures to the last bit, which the front's choices on a symmetric rim can
    hang on.)"""
    out = np.array(values, dtype=np.float64)
    n = len(out)
    if rounds <= 0 or n == 0:
        return out
    padded = np.empty(n + 2)
    for _ in range(rounds):
        padded[1:-1] = out
        padded[0], padded[-1] = out[-1], out[0]
        out = 0.25 * padded[:-2] + 0.5 * out + 0.25 * padded[2:]
    return out


#: The field interpolates between at most about this many of the border's points (evenly spaced
#: along each loop, at least ``MIN_SUPPORT`` of each): the lengths are smooth over several edges
#: already, and every new point of the front asks the field once.
MAX_SUPPORT = 128
MIN_SUPPORT = 8


#: How fast the lengths of a graded field (:class:`SizeField` with ``far``) change from the
#: border's towards the hole's own: by this much per unit of distance from the border, so each
#: row of triangles is about three quarters (or four thirds) of the one before it.
GRADING = 0.25


class SizeField:
    """Target edge length anywhere in a hole, from lengths at points on its border loops.

    With ``far`` (an absolute target length far from the rim's: see ``core.hole``) the lengths
    start as the border's and grade towards ``far`` by ``GRADING`` per unit of distance from the
    border (the nearest of its support points), reaching it where the border's lengths allow."""

    def __init__(self, loops: list[np.ndarray], sizes: list[np.ndarray], far: float | None = None) -> None:
        total = sum(len(p) for p in loops)
        points, values, weights = [], [], []
        for polygon, size in zip(loops, sizes, strict=True):
            polygon = np.asarray(polygon, dtype=np.float64)
            size = np.asarray(size, dtype=np.float64)
            edges = _edges(polygon)
            share = 0.5 * (edges + predecessors(edges))  # the rim length each point stands for
            keep = max(min(len(polygon), MIN_SUPPORT), round(MAX_SUPPORT * len(polygon) / max(total, 1)))
            every = max(1, -(-len(polygon) // keep))
            starts = np.arange(0, len(polygon), every)
            points.append(polygon[starts])
            values.append(size[starts])
            weights.append(np.add.reduceat(share, starts))  # a kept point stands for its stretch
        self.points = np.vstack(points)
        self.sizes = np.concatenate(values)
        self.weights = np.concatenate(weights)
        every_size = np.concatenate([np.asarray(s, dtype=np.float64) for s in sizes])
        self.mean = float(every_size.mean())
        self.far = far
        if far is not None:
            every_size = np.append(every_size, far)
        #: the shortest and the longest length (on the border, and ``far``), and their ratio
        self.shortest, self.longest = float(every_size.min()), float(every_size.max())
        self.ratio = self.longest / self.shortest
        #: every length the same (to rounding): no interpolation needed
        self.uniform = self.ratio <= 1.0 + 1e-9
        # a point on the border gets its own length (not a division by zero)
        self._eps = (1e-6 * self.mean) ** 2

    def _graded(self, base: np.ndarray, d2: np.ndarray) -> np.ndarray:
        """The border's interpolated lengths ``base`` graded towards ``far`` at squared
        distances ``d2`` from the border."""
        if self.far is None:
            return base
        step = GRADING * np.sqrt(d2)
        return np.where(base > self.far, np.maximum(base - step, self.far), np.minimum(base + step, self.far))

    def at(self, x: float, y: float) -> float:
        if self.uniform:
            return self.mean if self.far is None else self.far
        d2 = (self.points[:, 0] - x) ** 2 + (self.points[:, 1] - y) ** 2
        w = self.weights / (d2 + self._eps)
        base = float(w @ self.sizes / w.sum())
        return base if self.far is None else float(self._graded(np.array([base]), np.array([d2.min()]))[0])

    def many(self, points: np.ndarray) -> np.ndarray:
        """Lengths at ``points`` ``(m, 2)``."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if self.uniform:
            return np.full(len(points), self.mean if self.far is None else self.far)
        out = np.empty(len(points))
        for s in range(0, len(points), 512):  # (m x n distances in blocks)
            p = points[s:s + 512]
            d2 = ((p[:, None, :] - self.points[None, :, :]) ** 2).sum(axis=2)
            w = self.weights / (d2 + self._eps)
            out[s:s + 512] = self._graded((w @ self.sizes) / w.sum(axis=1), d2.min(axis=1))
        return out
