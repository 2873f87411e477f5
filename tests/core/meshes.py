"""Synthetic meshes with holes for the engine's tests (numpy only)."""

from __future__ import annotations

import numpy as np


def grid(nx: int, ny: int, size: float = 1.0, height=None, jitter: float = 0.0, seed: int = 0):
    """A triangulated (nx+1) x (ny+1) grid on [0, size]^2, z = height(x, y)."""
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(0, size, nx + 1), np.linspace(0, size, ny + 1), indexing="xy")
    pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
    if jitter:
        h = size / max(nx, ny)
        inner = (pts[:, 0] > 0) & (pts[:, 0] < size) & (pts[:, 1] > 0) & (pts[:, 1] < size)
        pts[inner] += rng.uniform(-jitter * h, jitter * h, size=(int(inner.sum()), 2))
    z = np.zeros(len(pts)) if height is None else height(pts[:, 0], pts[:, 1])
    v = np.column_stack([pts, z])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return v, f


def cracked_grid(nx: int, ny: int, width: float, ends: int = 4, height=None):
    """A grid of (nx) x (ny) cells on [0, nx] x [0, ny] (edges of length 1) with a straight crack
    along its middle row: the row's points between columns ``ends`` and ``nx - ends`` have a
    twin ``width`` above them, which the cells above use. The crack is a hole of
    ``2 * (nx - 2 * ends)`` edges, ``width`` wide, pointed at both ends. z = height(x, y)."""
    mid = ny // 2
    xs, ys = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), indexing="xy")
    v = [np.column_stack([xs.ravel(), ys.ravel()])]
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    upper = idx[mid].copy()
    inner = np.arange(ends + 1, nx - ends)
    upper[inner] = (nx + 1) * (ny + 1) + np.arange(len(inner))
    v.append(np.column_stack([inner.astype(float), np.full(len(inner), mid + width)]))
    pts = np.vstack(v)
    z = np.zeros(len(pts)) if height is None else height(pts[:, 0], pts[:, 1])
    below = idx.copy()
    below[mid] = upper  # (the cells above the crack start from the twins)
    a, b = below[:-1, :-1].copy(), below[:-1, 1:].copy()
    a[mid - 1], b[mid - 1] = idx[mid - 1, :-1], idx[mid - 1, 1:]  # (the row below keeps its own top)
    c, d = idx[1:, 1:].copy(), idx[1:, :-1].copy()
    c[mid - 1], d[mid - 1] = idx[mid, 1:], idx[mid, :-1]
    f = np.concatenate([np.stack([a.ravel(), b.ravel(), c.ravel()], 1), np.stack([a.ravel(), c.ravel(), d.ravel()], 1)])
    return np.column_stack([pts, z]), f


def seamed_grid(seam: int, n: int = 12):
    """A grid of n x n unit cells with a hole of 2 x 2 cells in its middle and an unmerged seam of
    ``seam`` edges running up from the hole's top along x = n / 2: the seam's points but its tip
    have a twin at the same position, which the faces right of the seam use (as a scan exported
    in patches has). Returns the vertices, the faces and the (twin, original) pairs."""
    v, f = grid(n, n, size=float(n))
    c = v[f].mean(axis=1)
    m = n / 2
    f = f[~((abs(c[:, 0] - m) < 1) & (abs(c[:, 1] - m) < 1))]
    right = v[f].mean(axis=1)[:, 0] > m
    pairs = []
    for j in range(seam):
        original = int(round(m + 1 + j)) * (n + 1) + int(round(m))
        twin = len(v)
        v = np.vstack([v, v[original]])
        f[right[:, None] & (f == original)] = twin
        pairs.append((twin, original))
    return v, f, pairs


def slit_grid(length: int, n: int = 8):
    """A grid of n x n unit cells cut along its middle row over ``length`` edges from x = 2 (an
    edge split along a path, as Blender's Rip leaves it): the points between the two tips have a
    twin at the same position, which the cells below the cut use. Returns the vertices, the
    faces and the (twin, original) pairs."""
    v, f = grid(n, n, size=float(n))
    mid = n // 2
    below = v[f].mean(axis=1)[:, 1] < mid
    pairs = []
    for x in range(3, 2 + length):
        original = mid * (n + 1) + x
        twin = len(v)
        v = np.vstack([v, v[original]])
        f[below[:, None] & (f == original)] = twin
        pairs.append((twin, original))
    return v, f, pairs


def remove_faces(v, f, inside):
    """Drop faces whose centroid satisfies ``inside(x, y, z)``; returns the new faces."""
    c = v[f].mean(axis=1)
    keep = ~inside(c[:, 0], c[:, 1], c[:, 2])
    return f[keep]


def island_with_a_slit():
    """A flat 20 x 20 grid on [0, 1]^2 with a ring of cells taken out round a 6 x 6 island; the
    island's faces on one side of a line running in from its lower border use twins of the 3
    vertices on it: an unmerged seam (a slit of 3 edges) in the island's 30-edge border. The
    hole's rim has 48 edges, the sheet's outer border 80."""
    v, f = grid(20, 20)
    c = v[f].mean(axis=1)
    cell = np.floor(c[:, :2] * 20).astype(int)
    ring = (cell >= 4).all(axis=1) & (cell < 16).all(axis=1) & ~((cell >= 7).all(axis=1) & (cell <= 12).all(axis=1))
    f = f[~ring]
    c = v[f].mean(axis=1)
    right = (c[:, 0] > 0.5) & (np.abs(c[:, 0] - 0.5) < 0.15) & (np.abs(c[:, 1] - 0.5) < 0.15)
    for j in (7, 8, 9):
        at = j * 21 + 10
        v = np.vstack([v, v[at]])
        f[right[:, None] & (f == at)] = len(v) - 1
    return v, f


def uv_sphere(n_lat: int = 24, n_lon: int = 48, radius: float = 1.0):
    lat = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    lon = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    pts = np.stack([np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), np.cos(la)], -1).reshape(-1, 3)
    v = np.vstack([pts, [[0, 0, 1], [0, 0, -1]]]) * radius
    north, south = len(v) - 2, len(v) - 1
    f = []
    for i in range(n_lat - 2):
        for j in range(n_lon):
            a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
            c, d = (i + 1) * n_lon + (j + 1) % n_lon, (i + 1) * n_lon + j
            f += [[a, d, c], [a, c, b]]
    for j in range(n_lon):
        f.append([north, j, (j + 1) % n_lon])
        base = (n_lat - 2) * n_lon
        f.append([south, base + (j + 1) % n_lon, base + j])
    return v, np.asarray(f, dtype=np.int64)


def capped_cylinder(n_around: int = 48, n_along: int = 40, radius: float = 1.0, height: float = 4.0):
    """A closed cylinder round the z axis from z = 0 to ``height``: ``n_around`` x ``n_along``
    vertex rings, their quads split in two, and a fan over each end, wound outward."""
    angle = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    z = np.linspace(0, height, n_along)
    a, h = np.meshgrid(angle, z, indexing="ij")
    v = np.stack([radius * np.cos(a), radius * np.sin(a), h], -1).reshape(-1, 3)
    v = np.vstack([v, [[0.0, 0.0, 0.0], [0.0, 0.0, height]]])
    bottom, top = len(v) - 2, len(v) - 1
    i, j = np.meshgrid(np.arange(n_around), np.arange(n_along - 1), indexing="ij")
    p, q = (i * n_along + j).ravel(), (((i + 1) % n_around) * n_along + j).ravel()
    ring = np.arange(n_around)
    lo, lo_next = ring * n_along, ((ring + 1) % n_around) * n_along
    f = np.concatenate([
        np.stack([p, q, q + 1], 1), np.stack([p, q + 1, p + 1], 1),
        np.stack([np.full(n_around, bottom), lo_next, lo], 1),
        np.stack([np.full(n_around, top), lo + n_along - 1, lo_next + n_along - 1], 1),
    ])
    return v, f.astype(np.int64)


def open_tube(segments: int = 24, rings: int = 80, radius: float = 0.2, length: float = 4.0,
              hole: tuple[int, int, int] = (0, 0, 0)):
    """A tube round the z axis, open at both ends (a scanned pipe or limb): ``rings`` vertex
    rings of ``segments``, their quads split in two and wound outward. ``hole = (first, last,
    span)``: the cells of rows ``first`` to ``last - 1`` and the first ``span`` columns are
    left out."""
    angle = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    a, z = np.meshgrid(angle, np.linspace(0, length, rings), indexing="xy")
    v = np.stack([radius * np.cos(a), radius * np.sin(a), z], -1).reshape(-1, 3)
    col, row = np.meshgrid(np.arange(segments), np.arange(rings - 1), indexing="xy")
    first, last, span = hole
    keep = ~((row >= first) & (row < last) & (col < span))
    col, row = col[keep], row[keep]
    p, q = row * segments + col, row * segments + (col + 1) % segments
    f = np.concatenate([np.stack([p, q, q + segments], 1), np.stack([p, q + segments, p + segments], 1)])
    return v, f.astype(np.int64)


def pinched_grid(n: int = 8):
    """An n x n grid sheet on the unit square, gently curved, with two holes of 2 x 2 cells that
    touch at one corner, the vertex there split in two copies at the same position (each keeps
    the faces on its side), as tools that cut holes leave a pinched vertex. One boundary loop
    passes that point twice, once through each copy.

    Returns ``(v, f, vertex, copy)``.
    """
    v, f = grid(n, n, height=lambda x, y: 0.1 * np.sin(2.0 * x) * np.cos(1.5 * y))
    h = 1.0 / n
    c = v[f].mean(axis=1)
    in_a = (c[:, 0] > 2 * h) & (c[:, 0] < 4 * h) & (c[:, 1] > 2 * h) & (c[:, 1] < 4 * h)
    in_b = (c[:, 0] > 4 * h) & (c[:, 0] < 6 * h) & (c[:, 1] > 4 * h) & (c[:, 1] < 6 * h)
    f = f[~(in_a | in_b)]
    vertex = 4 * (n + 1) + 4
    right = (f == vertex).any(axis=1) & (v[f].mean(axis=1)[:, 0] > 4 * h)
    # the copy comes right after the vertex (the vertices after it move up by one)
    copy = vertex + 1
    v = np.insert(v, copy, v[vertex], axis=0)
    f = np.where(f >= copy, f + 1, f)
    f[right] = np.where(f[right] == vertex, copy, f[right])
    return v, f, vertex, copy
