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


def remove_faces(v, f, inside):
    """Drop faces whose centroid satisfies ``inside(x, y, z)``; returns the new faces."""
    c = v[f].mean(axis=1)
    keep = ~inside(c[:, 0], c[:, 1], c[:, 2])
    return f[keep]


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

