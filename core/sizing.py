"""The patch's target edge length at each point of a hole (``FillOptions.sizing``).

``"rim"`` follows the rim: each rim point takes the mean length of its two rim edges, smoothed
along the loop, and a point inside the hole takes the inverse-distance-weighted mean of the rim
points' lengths (weights 1/d²). Next to the rim that is the nearest rim stretch's length, so a
rim that runs from a dense part of the mesh to a coarse one gets a patch graded the same way;
deep inside it tends to the rim's mean. ``"uniform"`` gives every point the mean rim edge (one
length for the whole hole).
"""

from __future__ import annotations

import numpy as np

#: Rounds of [1/4, 1/2, 1/4] smoothing of the rim points' lengths along the loop: a jagged rim's
#: alternating short and long edges are one density, not two.
RIM_SMOOTHING = 32


def widths(polygon: np.ndarray) -> np.ndarray:
    """How far each point of the closed ``polygon`` ``(n, 2)`` lies from the far side of the
    region: the distance to the nearest other point that is no neighbour along the rim, i.e.
    whose way round the rim is over twice as long as the straight line (inf if none)."""
    n = len(polygon)
    edges = np.linalg.norm(np.roll(polygon, -1, axis=0) - polygon, axis=1)
    at = np.concatenate([[0.0], np.cumsum(edges)[:-1]])  # arc length at each point
    perimeter = float(edges.sum())
    out = np.full(n, np.inf)
    for s in range(0, n, 256):  # (n x n in blocks)
        d = np.linalg.norm(polygon[s:s + 256, None, :] - polygon[None, :, :], axis=2)
        arc = np.abs(at[s:s + 256, None] - at[None, :])
        arc = np.minimum(arc, perimeter - arc)
        d[arc <= 2.0 * d] = np.inf
        out[s:s + 256] = d.min(axis=1)
    return out


def rim_sizes(polygon: np.ndarray, rounds: int = RIM_SMOOTHING, inside: bool = True) -> np.ndarray:
    """Length at each point of the closed ``polygon`` ``(n, 2)``: the mean of its two edges, at
    most the region's width there (:func:`widths`: a narrow channel gets triangles that fit
    across it), smoothed ``rounds`` times along the loop. ``inside`` False: the region lies
    outside the polygon (an island's border), whose own width says nothing of it."""
    edges = np.linalg.norm(np.roll(polygon, -1, axis=0) - polygon, axis=1)  # edge k: k -> k+1
    sizes = 0.5 * (edges + np.roll(edges, 1))
    if inside:
        sizes = np.minimum(sizes, widths(polygon))
    for _ in range(rounds):
        sizes = 0.25 * np.roll(sizes, 1) + 0.5 * sizes + 0.25 * np.roll(sizes, -1)
    return sizes


#: The field interpolates between at most this many of the border's points (evenly spaced
#: along it): the lengths are smooth over several edges already, and every new point of the
#: front asks the field once.
MAX_SUPPORT = 128


class SizeField:
    """Target edge length anywhere in a hole, from lengths at points on its border."""

    def __init__(self, points: np.ndarray, sizes: np.ndarray) -> None:
        points = np.asarray(points, dtype=np.float64)
        sizes = np.asarray(sizes, dtype=np.float64)
        every = -(-len(points) // MAX_SUPPORT)
        self.points = points[::every]
        self.sizes = sizes[::every]
        self.mean = float(sizes.mean())
        #: largest over smallest length on the border
        self.ratio = float(sizes.max() / sizes.min())
        #: every length the same (to rounding): no interpolation needed
        self.uniform = self.ratio <= 1.0 + 1e-9
        # a point on the border gets its own length (not a division by zero)
        self._eps = (1e-6 * self.mean) ** 2

    def at(self, x: float, y: float) -> float:
        if self.uniform:
            return self.mean
        d2 = (self.points[:, 0] - x) ** 2 + (self.points[:, 1] - y) ** 2
        w = 1.0 / (d2 + self._eps)
        return float(w @ self.sizes / w.sum())

    def many(self, points: np.ndarray) -> np.ndarray:
        """Lengths at ``points`` ``(m, 2)``."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        if self.uniform:
            return np.full(len(points), self.mean)
        out = np.empty(len(points))
        for s in range(0, len(points), 512):  # (m x n distances in blocks)
            p = points[s:s + 512]
            d2 = ((p[:, None, :] - self.points[None, :, :]) ** 2).sum(axis=2)
            w = 1.0 / (d2 + self._eps)
            out[s:s + 512] = (w @ self.sizes) / w.sum(axis=1)
        return out
