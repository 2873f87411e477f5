"""A regular interior for large holes: an equilateral lattice, clear of the rim, as one disk.

An advancing front spends nearly all its steps deep inside a large hole, where nothing
constrains it and its best possible outcome is a field of near-equilateral triangles at the
target length. This module builds that field directly, vectorised: the lattice points of the
hole's polygon that stay at least ``margin * L`` from the rim, the lattice triangles over them,
trimmed to one disk. The front then only fills the band between the rim and the lattice's
border (core.front), where the rim's shape and the three corrections matter.

With ``margin`` of 0.6 L or more no lattice edge or triangle can reach the rim: a rim point
inside a lattice triangle, or a rim segment crossing a lattice edge, would come within
h/sqrt(3) ~ 0.58 L of one of its corners.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .loops import boundary_halfedges, edge_neighbours, label_components, unique_ids
from .vectors import successors

#: A lattice thinner than this (triangles per border edge; about the lattice's half-width in
#: target lengths, for a round one) is not used: in a narrow channel most lattice triangles
#: would touch the band, whose stepped border the front fills less well than it fills the
#: channel on its own (measured on spiral and comb rims).
MIN_TRIANGLES_PER_BORDER_EDGE = 3.0


@dataclass
class Lattice:
    """Points ``(k, 2)``, counter-clockwise triangles ``(t, 3)`` over them, and the border loop
    (point ids, counter-clockwise around the lattice)."""

    points: np.ndarray
    triangles: np.ndarray
    border: np.ndarray


def _inside(rim: np.ndarray, xs: np.ndarray, y: float) -> np.ndarray:
    """Which of the x positions on the horizontal line at y lie inside the polygon (even-odd)."""
    a, b = rim, successors(rim)
    crosses = (a[:, 1] <= y) != (b[:, 1] <= y)
    if not crosses.any():
        return np.zeros(len(xs), dtype=bool)
    a, b = a[crosses], b[crosses]
    x_at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return np.searchsorted(np.sort(x_at), xs) % 2 == 1


def _near_rim(rim: np.ndarray, x0: float, y0: float, spacing: float, shape: tuple[int, int],
              margin: float) -> np.ndarray:
    """Which lattice points (rows x columns, as laid out by :func:`build`) lie closer than
    ``margin`` to the rim. Each rim edge, cut into pieces no longer than ``spacing``, is measured
    against the few lattice points in a fixed window around it."""
    n_rows, n_cols = shape
    row_h = spacing * np.sqrt(3.0) / 2.0
    a, b = rim, successors(rim)
    pieces = np.maximum(np.ceil(np.linalg.norm(b - a, axis=1) / spacing), 1).astype(np.int64)
    edge = np.repeat(np.arange(len(rim)), pieces)
    k = np.arange(len(edge)) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    t0, t1 = (k / pieces[edge])[:, None], ((k + 1) / pieces[edge])[:, None]
    pa = a[edge] + t0 * (b[edge] - a[edge])
    pb = a[edge] + t1 * (b[edge] - a[edge])
    lo = np.minimum(pa, pb) - margin  # the window starts at the low corner of the box
    j0 = np.floor((lo[:, 1] - y0) / row_h).astype(np.int64)
    i0 = np.floor((lo[:, 0] - x0) / spacing).astype(np.int64) - 1
    n_r = int(np.ceil((2.0 * margin + spacing) / row_h)) + 2
    n_c = int(np.ceil((2.0 * margin + spacing) / spacing)) + 3
    jj = (j0[:, None, None] + np.arange(n_r)[None, :, None]) + np.zeros((1, 1, n_c), dtype=np.int64)
    ii = (i0[:, None, None] + np.arange(n_c)[None, None, :]) + np.zeros((1, n_r, 1), dtype=np.int64)
    valid = (jj >= 0) & (jj < n_rows) & (ii >= 0) & (ii < n_cols)
    piece = np.broadcast_to(np.arange(len(edge))[:, None, None], jj.shape)[valid]
    jj, ii = jj[valid], ii[valid]
    px = x0 + ii * spacing + 0.5 * spacing * (jj % 2)
    py = y0 + jj * row_h
    rel = np.stack([px, py], axis=1) - pa[piece]
    d = pb[piece] - pa[piece]
    t = np.clip((rel * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-300), 0.0, 1.0)
    gap = rel - t[:, None] * d
    close = (gap * gap).sum(axis=1) < margin * margin
    near = np.zeros(shape, dtype=bool)
    near[jj[close], ii[close]] = True
    return near


def _largest_component(tris: np.ndarray) -> np.ndarray:
    """The triangles of the largest edge-connected component."""
    if len(tris) == 0:
        return tris
    label = label_components(*edge_neighbours(tris), len(tris))
    return tris[label == np.bincount(label).argmax()]


def _drop_pinches(tris: np.ndarray, n_points: int) -> np.ndarray:
    """Remove the triangles around vertices where the set is not a disk locally (two fans
    meeting at a point), until there are none."""
    for _ in range(64):
        if len(tris) == 0:
            return tris
        border = boundary_halfedges(tris)
        # a vertex on the border of a disk starts exactly one border edge
        starts = np.bincount(border[:, 0], minlength=n_points)
        bad = np.flatnonzero(starts > 1)
        if bad.size == 0:
            return tris
        tris = tris[~np.isin(tris, bad).any(axis=1)]
    return tris


def _border_loop(tris: np.ndarray) -> np.ndarray | None:
    """The border of the triangles as one loop of point ids, or None if it is not one loop."""
    border = boundary_halfedges(tris)
    if len(border) < 3 or len(np.unique(border[:, 0])) != len(border):
        return None
    nxt = dict(zip(border[:, 0].tolist(), border[:, 1].tolist(), strict=True))
    start = int(border[0, 0])
    loop = [start]
    cur = nxt[start]
    while cur != start and len(loop) <= len(border):
        loop.append(cur)
        cur = nxt[cur]
    if len(loop) != len(border):
        return None  # more than one border loop: not a disk
    return np.asarray(loop, dtype=np.int64)


def build(rim: np.ndarray, spacing: float, margin: float, min_triangles: int) -> Lattice | None:
    """The lattice interior of the counter-clockwise polygon ``rim`` ``(n, 2)``, or None when
    the hole is too small for ``min_triangles`` lattice triangles or the lattice would be thin
    (``MIN_TRIANGLES_PER_BORDER_EDGE``)."""
    lo, hi = rim.min(axis=0) + margin * spacing, rim.max(axis=0) - margin * spacing
    if np.any(hi <= lo):
        return None
    row_h = spacing * np.sqrt(3.0) / 2.0
    n_rows = int((hi[1] - lo[1]) / row_h) + 1
    n_cols = int((hi[0] - lo[0]) / spacing) + 2
    if n_rows < 2 or n_cols < 2 or n_rows * n_cols < min_triangles // 2:
        return None
    # centre the lattice in the box, so that neither side of the hole gets the leftovers
    y0 = lo[1] + 0.5 * ((hi[1] - lo[1]) - (n_rows - 1) * row_h)
    x0 = lo[0] + 0.5 * ((hi[0] - lo[0]) - (n_cols - 0.5) * spacing)
    rows = np.arange(n_rows)
    ys = y0 + rows * row_h
    xs = x0 + np.arange(n_cols)[None, :] * spacing + 0.5 * spacing * (rows % 2)[:, None]
    inside = np.stack([_inside(rim, xs[j], float(ys[j])) for j in range(n_rows)])
    grid_pts = np.stack([xs, np.broadcast_to(ys[:, None], xs.shape)], axis=2).reshape(-1, 2)
    keep = (inside & ~_near_rim(rim, x0, y0, spacing, inside.shape, margin * spacing)).ravel()
    # triangles between rows j and j + 1; even rows sit half a step left of odd rows
    idx = np.arange(n_rows * n_cols).reshape(n_rows, n_cols)
    tris = []
    for j in range(n_rows - 1):
        lower, upper = idx[j], idx[j + 1]
        if j % 2 == 0:  # upper row shifted right
            tris.append(np.stack([lower[:-1], lower[1:], upper[:-1]], axis=1))
            tris.append(np.stack([lower[1:], upper[1:], upper[:-1]], axis=1))
        else:  # upper row shifted left
            tris.append(np.stack([lower[:-1], upper[1:], upper[:-1]], axis=1))
            tris.append(np.stack([lower[:-1], lower[1:], upper[1:]], axis=1))
    t = np.concatenate(tris)
    t = t[keep[t].all(axis=1)]
    t = _largest_component(_drop_pinches(_largest_component(t), len(grid_pts)))
    if len(t) == 0 or len(t) < min_triangles:
        return None
    used, local = unique_ids(t)
    t = local.reshape(-1, 3)
    border = _border_loop(t)
    if border is None or len(t) < MIN_TRIANGLES_PER_BORDER_EDGE * len(border):
        return None
    return Lattice(points=grid_pts[used], triangles=t, border=border)


def segments_meet(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether segments p-q and a-b meet (touching counts), elementwise over broadcast ``(..., 2)``
    arrays. Collinear segments meet only where they overlap."""
    def orient(u, v, w):
        return (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    boxes = np.all((np.minimum(p, q) <= np.maximum(a, b)) & (np.minimum(a, b) <= np.maximum(p, q)), axis=-1)
    return (d1 * d2 <= 0.0) & (d3 * d4 <= 0.0) & boxes


def bridge(rim: np.ndarray, lattice: Lattice, others: list[np.ndarray] | None = None,
           cuts: list[tuple[np.ndarray, np.ndarray]] | None = None, taken: set[int] | None = None,
           ) -> tuple[int, int] | None:
    """A rim point and a lattice border point (an index into ``lattice.border``) whose segment
    crosses neither the rim nor the lattice: the cut that turns the band between them into one
    loop for the front. Short ones first; None if none of the nearest few is clear.

    With several loops inside one rim (islands): the cut must also miss the ``others`` (closed
    polygons) and the earlier ``cuts`` (segments), and start at a rim point not ``taken`` by one."""
    border_pts = lattice.points[lattice.border]
    n, k = len(rim), len(border_pts)
    # the three nearest rim points of each border point (in chunks: both may be long)
    near = min(3, n)
    pairs, dists = [], []
    step = max(1, (1 << 20) // n)
    for start in range(0, k, step):
        d2 = ((border_pts[start:start + step, None, :] - rim[None, :, :]) ** 2).sum(axis=2)
        idx = np.argpartition(d2, near - 1, axis=1)[:, :near]
        rows = np.arange(len(d2))[:, None]
        pairs.append(np.stack([np.broadcast_to(rows + start, idx.shape), idx], axis=2).reshape(-1, 2))
        dists.append(d2[rows, idx].ravel())
    cand = np.concatenate(pairs)[np.argsort(np.concatenate(dists), kind="stable")[:64]]
    rim_a, rim_b = rim, successors(rim)
    lat_a, lat_b = border_pts, successors(border_pts)
    walls = [(poly, successors(poly)) for poly in others or []]
    if cuts:
        walls.append((np.array([a for a, _ in cuts]), np.array([b for _, b in cuts])))
    for li, ri in cand.tolist():
        if taken and ri in taken:
            continue
        p, q = rim[ri], border_pts[li]
        if any(segments_meet(p, q, a, b).any() for a, b in walls):
            continue
        rim_ok = np.ones(n, dtype=bool)
        rim_ok[[ri, (ri - 1) % n]] = False  # the rim edges at ri
        lat_ok = np.ones(k, dtype=bool)
        lat_ok[[li, (li - 1) % k]] = False
        if segments_meet(p, q, rim_a[rim_ok], rim_b[rim_ok]).any():
            continue
        if segments_meet(p, q, lat_a[lat_ok], lat_b[lat_ok]).any():
            continue
        mid = 0.5 * (p + q)
        if _inside(border_pts, np.array([mid[0]]), float(mid[1]))[0]:
            continue  # the cut runs through the lattice
        if not _inside(rim, np.array([mid[0]]), float(mid[1]))[0]:
            continue  # the cut leaves the hole
        return ri, li
    return None
