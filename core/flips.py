"""Edge flips in 3D: the last touch on a faired patch.

The front lays the patch out in a plane; lifted onto a curved or steep surface some of its
triangles stretch, and a rim that the plane sees at a slant leaves slivers along it. Flipping the
diagonal of two such triangles needs no new vertex and moves none, so the surface stays where
fairing put it and the rim stays exactly as it was.
"""

from __future__ import annotations

import numpy as np

from .cancel import checkpoint
from .loops import edge_twins, in_sorted
from .quality import triangle_skewness
from .vectors import cross

#: A flip must lower the larger skewness of its two triangles by at least this much.
MIN_GAIN = 0.02
#: The two new triangles may meet at a sharper dihedral angle than the old two only up to this
#: cosine (about 20°): a flip must not put a crease into a smooth patch.
CREASE_COSINE = 0.94


def _normals(points: np.ndarray, tris: np.ndarray) -> np.ndarray:
    p = points[tris]
    n = cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def flip_edges(points: np.ndarray, triangles: np.ndarray, fixed: int,
               taken: set[tuple[int, int]] | frozenset[tuple[int, int]] = frozenset(),
               rounds: int = 8, up: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Flip inner edges of a patch where that gives better-shaped triangles.

    ``points`` ``(n, 3)``, ``triangles`` ``(m, 3)`` the patch (consistently wound); vertices
    ``< fixed`` are old ones (the rim, and whatever else of the mesh ``points`` holds). An edge
    shared by two patch triangles is flipped when the larger equiangle skewness of the two drops
    by :data:`MIN_GAIN`, both new triangles face the way the old pair did, and the new pair meets
    at an angle no sharper than the old pair's or than :data:`CREASE_COSINE` allows.
    The new edge must not exist yet, in the patch or, between two old vertices, in ``taken``
    (pairs ``(i, j)``, ``i < j``, that the mesh around the hole already joins). Each round flips
    an independent set of edges (no triangle twice), best first. With ``up`` (the normal of the
    plane the patch was laid out in) both new triangles must also face along it, so a patch that
    is a height field over that plane stays one. Returns the triangles and the number of flips.
    """
    tris = np.array(triangles, dtype=np.int64, copy=True)
    n = len(points)
    taken_keys = np.array(sorted(i * n + j for i, j in taken), dtype=np.int64)
    skew = triangle_skewness(points, tris)
    region = np.arange(len(tris))  # the triangles a round looks at
    dirty = np.ones(len(tris), dtype=bool)  # ... and those of them that changed last round
    total = 0
    for _ in range(rounds):
        checkpoint()
        if len(region) < 2:
            break
        t1, t2, new1, new2 = _round(points, tris[region], skew[region], dirty, fixed, taken_keys, up)
        if len(t1) == 0:
            break
        t1, t2 = region[t1], region[t2]
        tris[t1], tris[t2] = new1, new2
        changed = np.concatenate([t1, t2])
        skew[changed] = triangle_skewness(points, tris[changed])
        total += len(changed) // 2
        # next round: the changed triangles and every triangle sharing a vertex with them, so
        # that each edge next to a change and each edge its flip could collide with is in view
        touched = np.zeros(n, dtype=bool)
        touched[tris[changed].ravel()] = True
        region = np.flatnonzero(touched[tris].any(axis=1))
        is_changed = np.zeros(len(tris), dtype=bool)
        is_changed[changed] = True
        dirty = is_changed[region]
    return tris, total


def _round(points: np.ndarray, tris: np.ndarray, skew: np.ndarray, dirty: np.ndarray, fixed: int,
           taken_keys: np.ndarray, up: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One round of :func:`flip_edges` over ``tris``: the two triangles of each flip (indices
    into ``tris``) and what they become."""
    n = len(points)
    m = len(tris)
    none = np.zeros(0, dtype=np.int64)
    a_all = tris.ravel()
    b_all = tris[:, [1, 2, 0]].ravel()
    opposite = tris[:, [2, 0, 1]].ravel()
    owner = np.repeat(np.arange(m), 3)
    h1, h2, ks = edge_twins(tris, n)
    # only edges next to a triangle that changed in the last round can have become worth flipping
    near = dirty[owner[h1]] | dirty[owner[h2]]
    h1, h2 = h1[near], h2[near]
    a, b, c, d = a_all[h1], b_all[h1], opposite[h1], opposite[h2]
    t1, t2 = owner[h1], owner[h2]
    new1 = np.stack([a, d, c], axis=1)
    new2 = np.stack([b, c, d], axis=1)
    both = triangle_skewness(points, np.concatenate([new1, new2]))  # (one call: a small patch pays per call)
    new_skew = np.maximum(both[:len(new1)], both[len(new1):])
    gain = np.maximum(skew[t1], skew[t2]) - new_skew
    ok = (gain >= MIN_GAIN) & (c != d)
    if ok.any():
        idx = np.flatnonzero(ok)
        lo, hi = np.minimum(c[idx], d[idx]), np.maximum(c[idx], d[idx])
        exists = in_sorted(lo * n + hi, ks)
        if len(taken_keys):
            exists |= (hi < fixed) & in_sorted(lo * n + hi, taken_keys)
        n1, n2 = _normals(points, tris[t1[idx]]), _normals(points, tris[t2[idx]])
        m1, m2 = _normals(points, new1[idx]), _normals(points, new2[idx])
        mean = n1 + n2
        facing = (np.einsum("ij,ij->i", m1, mean) > 0.0) & (np.einsum("ij,ij->i", m2, mean) > 0.0)
        if up is not None:
            facing &= (m1 @ up > 0.0) & (m2 @ up > 0.0)
        creased = np.einsum("ij,ij->i", m1, m2) < np.minimum(np.einsum("ij,ij->i", n1, n2), CREASE_COSINE)
        ok[idx] = facing & ~creased & ~exists
    if not ok.any():
        return none, none, np.zeros((0, 3), dtype=np.int64), np.zeros((0, 3), dtype=np.int64)
    cand = np.flatnonzero(ok)
    # an independent set: each candidate must be the best on both of its triangles
    score = gain[cand] + np.arange(len(cand)) * 1e-12
    best = np.full(m, -np.inf)
    np.maximum.at(best, t1[cand], score)
    np.maximum.at(best, t2[cand], score)
    chosen = cand[(score == best[t1[cand]]) & (score == best[t2[cand]])]
    # two flips of one round must not make the same edge
    new_key = np.minimum(c[chosen], d[chosen]) * n + np.maximum(c[chosen], d[chosen])
    _, first = np.unique(new_key, return_index=True)
    chosen = chosen[np.sort(first)]
    return t1[chosen], t2[chosen], new1[chosen], new2[chosen]
