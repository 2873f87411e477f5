"""Holes as explicit rims with a ring of faces around them, for the engine's tests.

``ring_mesh(rim_xy, height)`` builds vertices and faces: the rim polygon (counter-clockwise in
the xy plane, seen from +z) and an outer ring offset outwards, lifted onto z = height(x, y). The
hole's loop (in boundary half-edge direction) is returned too.
"""

from __future__ import annotations

import numpy as np


def ring_mesh(rim_xy: np.ndarray, height=None, offset: float | None = None):
    p = np.asarray(rim_xy, dtype=np.float64)
    n = len(p)
    edge = np.linalg.norm(np.roll(p, -1, 0) - p, axis=1)
    off = float(edge.mean()) if offset is None else offset
    t_prev = p - np.roll(p, 1, 0)
    t_next = np.roll(p, -1, 0) - p
    tangent = t_prev / np.linalg.norm(t_prev, axis=1, keepdims=True) + t_next / np.linalg.norm(t_next, axis=1, keepdims=True)
    outward = np.stack([tangent[:, 1], -tangent[:, 0]], 1)
    outward /= np.maximum(np.linalg.norm(outward, axis=1, keepdims=True), 1e-12)
    q = p + off * outward
    xy = np.vstack([p, q])
    z = np.zeros(len(xy)) if height is None else height(xy[:, 0], xy[:, 1])
    v = np.column_stack([xy, z])
    i = np.arange(n)
    j = (i + 1) % n
    # faces outside the hole, wound counter-clockwise seen from +z
    f = np.concatenate([np.stack([j, i, n + i], 1), np.stack([j, n + i, n + j], 1)])
    loop = i[::-1].copy()  # boundary half-edges (j -> i) run clockwise around the hole
    loop = np.roll(loop, 1)
    return v, f.astype(np.int64), loop


def circle(n: int, r: float = 1.0, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rr = r * (1 + noise * rng.uniform(-1, 1, n))
    return np.stack([rr * np.cos(t), rr * np.sin(t)], 1)


def star(n: int, r: float = 1.0, depth: float = 0.4, spikes: int = 5) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    rr = r * (1 - depth * 0.5 * (1 + np.cos(spikes * t)))
    return np.stack([rr * np.cos(t), rr * np.sin(t)], 1)


def resample(poly: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the closed polyline at about ``spacing`` apart (corners kept)."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, 0), strict=True):
        k = max(1, int(round(np.linalg.norm(b - a) / spacing)))
        out += [a + (b - a) * s / k for s in range(k)]
    return np.asarray(out)


def comb(teeth: int = 4, tooth_w: float = 0.6, gap: float = 0.6, depth: float = 2.0, base: float = 0.8,
         spacing: float = 0.2) -> np.ndarray:
    """A comb-shaped counter-clockwise rim: a base bar with ``teeth`` slots cut upwards."""
    width = teeth * tooth_w + (teeth - 1) * gap
    pts = [(0.0, 0.0), (width, 0.0), (width, base + depth)]
    x = width
    for k in range(teeth):
        pts.append((x - tooth_w, base + depth))
        x -= tooth_w
        if k < teeth - 1:
            pts += [(x, base), (x - gap, base)]
            x -= gap
            pts.append((x, base + depth))
    return resample(np.asarray(pts[:-1] if pts[-1] == pts[0] else pts), spacing)


def spiral(turns: float = 1.5, width: float = 0.5, spacing: float = 0.12) -> np.ndarray:
    """A spiral corridor of constant ``width``, as a counter-clockwise rim."""
    ts = np.linspace(0.0, turns * 2 * np.pi, int(60 * turns) + 2)
    pitch = 2.2 * width
    r = 1.0 + pitch * ts / (2 * np.pi)
    inner = np.stack([(r - width / 2) * np.cos(ts), (r - width / 2) * np.sin(ts)], 1)
    outer = np.stack([(r + width / 2) * np.cos(ts), (r + width / 2) * np.sin(ts)], 1)
    poly = np.vstack([outer, inner[::-1]])
    if signed_area(poly) < 0:
        poly = poly[::-1]
    return resample(poly, spacing)


def slot(length: float, width: float, spacing: float) -> np.ndarray:
    rect = np.array([[0.0, 0.0], [length, 0.0], [length, width], [0.0, width]])
    return resample(rect, spacing)


def signed_area(p: np.ndarray) -> float:
    return 0.5 * float(np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )
