"""Measures of a filled mesh (design/algorithm.md section 5), written independently of ``core``.

Everything works on the method's output mapped back onto the input's vertex numbering
(:func:`map_to_input`), so every method is measured by the same code.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from bench_mesh import halfedges


# ------------------------------------------------------------------------------------ mapping back
def map_to_input(V: np.ndarray, V_out: np.ndarray, F_out: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Express the output in the input's vertex numbering: returns ``(Vc, Fc)`` with ``Vc[:n] == V``.

    Output vertices are matched to input ones by position (at float32 precision, since Blender
    stores float32); unmatched output vertices are the method's new vertices.
    """
    n = len(V)
    if len(V_out) >= n and np.allclose(V_out[:n], V, rtol=0, atol=1e-6 * (np.ptp(V, axis=0).max() + 1e-30)):
        return np.vstack([V, V_out[n:]]), F_out
    key_in = {row.tobytes(): i for i, row in enumerate(V.astype(np.float32))}
    remap = np.empty(len(V_out), dtype=np.int64)
    new_pts = []
    for j, row in enumerate(V_out.astype(np.float32)):
        i = key_in.get(row.tobytes())
        if i is None:
            remap[j] = n + len(new_pts)
            new_pts.append(V_out[j])
        else:
            remap[j] = i
    Vc = np.vstack([V, np.asarray(new_pts).reshape(-1, 3)])
    return Vc, remap[F_out]


def face_keys(F: np.ndarray, n: int) -> np.ndarray:
    s = np.sort(F, axis=1)
    return (s[:, 0] * n + s[:, 1]) * n + s[:, 2]


# ------------------------------------------------------------------------------------------ quality
def triangle_angles(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]

    def ang(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        nu = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("ij,ij->i", u, v) / nu
        return np.degrees(np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1, 1)))

    return np.stack([ang(b - a, c - a), ang(a - b, c - b), ang(a - c, b - c)], axis=1)


def skewness(angles: np.ndarray) -> np.ndarray:
    return np.maximum((angles.max(axis=1) - 60.0) / 120.0, (60.0 - angles.min(axis=1)) / 60.0)


# ------------------------------------------------------------------------------------ intersections
def _seg_tri(p0: np.ndarray, p1: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, eps: float) -> np.ndarray:
    """Whether open segments p0-p1 cross the interior of triangles abc (row-wise), non-coplanar."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1) + 1e-300
    d0 = np.einsum("ij,ij->i", n, p0 - a) / nn
    d1 = np.einsum("ij,ij->i", n, p1 - a) / nn
    cross = ((d0 > eps) & (d1 < -eps)) | ((d0 < -eps) & (d1 > eps))
    with np.errstate(invalid="ignore", divide="ignore"):
        t = d0 / (d0 - d1)
        x = p0 + t[:, None] * (p1 - p0)
    # barycentric sign test, strictly inside
    s1 = np.einsum("ij,ij->i", np.cross(b - a, x - a), n) / nn
    s2 = np.einsum("ij,ij->i", np.cross(c - b, x - b), n) / nn
    s3 = np.einsum("ij,ij->i", np.cross(a - c, x - c), n) / nn
    tol = eps * np.linalg.norm(b - a, axis=1)
    return cross & (s1 > tol) & (s2 > tol) & (s3 > tol)


def _coplanar_overlap(A: np.ndarray, B: np.ndarray, eps: float) -> np.ndarray:
    """Row-wise: coplanar triangles A, B (k,3,3) whose interiors overlap (2D edge crossings or
    a vertex strictly inside the other); shared vertices are ignored by the strict tests."""
    n = np.cross(B[:, 1] - B[:, 0], B[:, 2] - B[:, 0])
    ax = np.abs(n).argmax(axis=1)
    keep = np.array([[1, 2], [0, 2], [0, 1]])[ax]
    A2 = np.take_along_axis(A, keep[:, None, :], axis=2)
    B2 = np.take_along_axis(B, keep[:, None, :], axis=2)

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    hit = np.zeros(len(A), dtype=bool)
    scale = np.abs(B2).max(axis=(1, 2)) + 1.0
    tol = eps * scale
    for i in range(3):
        p, q = A2[:, i], A2[:, (i + 1) % 3]
        for j in range(3):
            r, s = B2[:, j], B2[:, (j + 1) % 3]
            o1, o2 = orient(p, q, r), orient(p, q, s)
            o3, o4 = orient(r, s, p), orient(r, s, q)
            hit |= (o1 * o2 < -tol**2) & (o3 * o4 < -tol**2)
    for X, Y in ((A2, B2), (B2, A2)):
        sign = np.sign(orient(Y[:, 0], Y[:, 1], Y[:, 2]))
        for i in range(3):
            p = X[:, i]
            inside = np.ones(len(A), dtype=bool)
            for j in range(3):
                inside &= sign * orient(Y[:, j], Y[:, (j + 1) % 3], p) > tol**2
            hit |= inside
    return hit


def _pairs_grid(P: np.ndarray, T: np.ndarray, query: np.ndarray, cell: float) -> np.ndarray:
    """Candidate pairs (q, t) of query triangles and all triangles with overlapping bounding boxes."""
    tri = P[T]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    origin = lo.min(axis=0)
    clo = np.floor((lo - origin) / cell).astype(np.int64)
    chi = np.floor((hi - origin) / cell).astype(np.int64)
    span = (chi - clo + 1).prod(axis=1)
    dims = chi.max(axis=0) + 2
    big = span > 64
    # cells of all small triangles
    ids, cells = [], []
    small = np.nonzero(~big)[0]
    for dx in range(4):
        for dy in range(4):
            for dz in range(4):
                c = clo[small] + np.array([dx, dy, dz])
                ok = np.all(c <= chi[small], axis=1)
                ids.append(small[ok])
                cells.append((c[ok, 0] * dims[1] + c[ok, 1]) * dims[2] + c[ok, 2])
    ids_a = np.concatenate(ids)
    cells_a = np.concatenate(cells)
    order = np.argsort(cells_a, kind="stable")
    ids_a, cells_a = ids_a[order], cells_a[order]
    is_query = np.zeros(len(T), dtype=bool)
    is_query[query] = True
    out = []
    # pair every entry with every entry of the same cell (vectorised), keep pairs led by a query
    starts = np.nonzero(np.r_[True, cells_a[1:] != cells_a[:-1]])[0]
    sizes = np.diff(np.r_[starts, len(cells_a)])
    gid = np.repeat(np.arange(len(starts)), sizes)
    lead = np.nonzero(is_query[ids_a])[0]
    reps = sizes[gid[lead]]
    ii = np.repeat(lead, reps)
    offs = np.arange(len(ii)) - np.repeat(np.cumsum(reps) - reps, reps)
    jj = starts[gid[ii]] + offs
    out.append(np.stack([ids_a[ii], ids_a[jj]], axis=1))
    # big query triangles (long slivers) and big others: brute-force bounding boxes
    for q in np.nonzero(big & is_query)[0].tolist() + [None]:
        if q is None:
            break
        ov = np.all((lo <= hi[q]) & (hi >= lo[q]), axis=1)
        b = np.nonzero(ov)[0]
        out.append(np.stack([np.full(len(b), q), b], axis=1))
    for t in np.nonzero(big & ~is_query)[0].tolist():
        ov = np.all((lo[query] <= hi[t]) & (hi[query] >= lo[t]), axis=1)
        a = query[ov]
        out.append(np.stack([a, np.full(len(a), t)], axis=1))
    if not out:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.concatenate(out)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    # one direction per unordered pair
    both = is_query[pairs[:, 1]]
    pairs[both] = np.sort(pairs[both], axis=1)
    pairs = np.unique(pairs, axis=0)
    ov = np.all((lo[pairs[:, 0]] <= hi[pairs[:, 1]]) & (hi[pairs[:, 0]] >= lo[pairs[:, 1]]), axis=1)
    return pairs[ov]


def intersecting_patch_triangles(P: np.ndarray, T: np.ndarray, patch: np.ndarray) -> int:
    """Number of patch triangles that intersect another triangle of the mesh (patch or not).

    Pairs sharing no vertex: any edge of one crossing the other's interior, or coplanar overlap.
    Pairs sharing one vertex: the edge opposite the shared vertex crossing the other triangle, or
    coplanar overlap. Pairs sharing an edge: folded onto each other (normals nearly opposite).
    """
    if len(patch) == 0:
        return 0
    L = float(np.linalg.norm(P[T[:, 0]] - P[T[:, 1]], axis=1).mean())
    pairs = _pairs_grid(P, T, patch, 2.0 * L)
    if len(pairs) == 0:
        return 0
    A, B = T[pairs[:, 0]], T[pairs[:, 1]]
    shared = (A[:, :, None] == B[:, None, :]).sum(axis=(1, 2))
    eps = 1e-9 * L
    hit = np.zeros(len(pairs), dtype=bool)
    pa, pb = P[A], P[B]
    # coplanarity of the pair
    nb = np.cross(pb[:, 1] - pb[:, 0], pb[:, 2] - pb[:, 0])
    nb /= np.linalg.norm(nb, axis=1, keepdims=True) + 1e-300
    na = np.cross(pa[:, 1] - pa[:, 0], pa[:, 2] - pa[:, 0])
    na /= np.linalg.norm(na, axis=1, keepdims=True) + 1e-300
    dist_a = np.abs(np.einsum("ikj,ij->ik", pa - pb[:, :1], nb)).max(axis=1)
    coplanar = dist_a < 1e-7 * L
    s0 = shared == 0
    if s0.any():
        idx = np.nonzero(s0 & ~coplanar)[0]
        h = np.zeros(len(idx), dtype=bool)
        for X, Y in ((pa, pb), (pb, pa)):
            for i in range(3):
                h |= _seg_tri(X[idx, i], X[idx, (i + 1) % 3], Y[idx, 0], Y[idx, 1], Y[idx, 2], eps)
        hit[idx] = h
    s1 = shared == 1
    if s1.any():
        idx = np.nonzero(s1 & ~coplanar)[0]
        h = np.zeros(len(idx), dtype=bool)
        for X, Y, XI, YI in ((pa, pb, A, B), (pb, pa, B, A)):
            own = (XI[idx][:, :, None] != YI[idx][:, None, :]).all(axis=2)
            # the edge of X opposite the shared vertex: its two unshared vertices
            order = np.argsort(~own, axis=1, kind="stable")[:, :2]
            p0 = X[idx, order[:, 0]]
            p1 = X[idx, order[:, 1]]
            h |= _seg_tri(p0, p1, Y[idx, 0], Y[idx, 1], Y[idx, 2], eps)
        hit[idx] = h
    cop = np.nonzero(coplanar & (shared < 2))[0]
    if len(cop):
        hit[cop] = _coplanar_overlap(pa[cop], pb[cop], 1e-9)
    s2 = np.nonzero(shared == 2)[0]
    if len(s2):
        hit[s2] = np.einsum("ij,ij->i", na[s2], nb[s2]) < -0.95
    bad = np.unique(np.concatenate([pairs[hit, 0], pairs[hit, 1]]))
    return int(np.isin(bad, patch).sum())


# ------------------------------------------------------------------------------------------ distance
def point_triangle_distance(X: np.ndarray, P: np.ndarray, T: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Unsigned distance of each point in X to the triangle mesh (P, T), brute force in chunks."""
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    nu = n / (nn[:, None] + 1e-300)
    out = np.empty(len(X))
    # visit the points in spatial order so that each chunk is compact and meets few triangles
    span = X.max(axis=0) - X.min(axis=0) + 1e-30
    g = np.floor((X - X.min(axis=0)) / span * 15.999).astype(np.int64)
    order = np.lexsort((g[:, 2], g[:, 1], g[:, 0]))
    Xs = X[order]

    def seg(x: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
        d = q - p
        t = np.clip(np.einsum("qtj,tj->qt", x[:, None, :] - p[None], d) / (np.einsum("tj,tj->t", d, d) + 1e-300), 0, 1)
        proj = p[None] + t[..., None] * d[None]
        return np.linalg.norm(x[:, None, :] - proj, axis=2)

    for s in range(0, len(Xs), chunk):
        x = Xs[s : s + chunk]
        # restrict to triangles near this chunk
        lo, hi = x.min(axis=0), x.max(axis=0)
        pad = 0.25 * np.linalg.norm(hi - lo) + 1e-12
        near = np.nonzero(np.all((np.minimum(np.minimum(a, b), c) <= hi + pad) & (np.maximum(np.maximum(a, b), c) >= lo - pad), axis=1))[0]
        if len(near) == 0:
            near = np.arange(len(T))
        A, B, C, N = a[near], b[near], c[near], nu[near]
        d_plane = np.einsum("qtj,tj->qt", x[:, None, :] - A[None], N)
        proj = x[:, None, :] - d_plane[..., None] * N[None]
        inside = np.ones(d_plane.shape, dtype=bool)
        for p, q in ((A, B), (B, C), (C, A)):
            inside &= np.einsum("qtj,tj->qt", np.cross(q - p, proj - p[None]), N) >= 0
        d = np.where(inside, np.abs(d_plane), np.inf)
        d = np.minimum(d, seg(x, A, B))
        d = np.minimum(d, seg(x, B, C))
        d = np.minimum(d, seg(x, C, A))
        out[order[s : s + chunk]] = d.min(axis=1)
    return out


def patch_samples(P: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Points on the patch: centroids, edge midpoints and the vertices of its triangles."""
    tri = P[T]
    mids = 0.5 * (tri + np.roll(tri, -1, axis=1))
    return np.concatenate([tri.mean(axis=1), mids.reshape(-1, 3), tri.reshape(-1, 3)])


#: Weights of the centroid, each edge midpoint and each corner in the quadrature rule over a
#: triangle that ``patch_samples`` provides points for (exact for cubic polynomials; sums to 1).
QUADRATURE = (9.0 / 20.0, 2.0 / 15.0, 1.0 / 20.0)


def deviation(truth, P: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """RMS and largest distance of the patch ``(P, T)`` from the true surface.

    The RMS is over the patch's area, every triangle's share weighted by its area (a quadrature
    over the points of :func:`patch_samples`), so two patches of the same surface score the same
    however they are triangulated. (A plain mean over each triangle's points would weigh a
    region by how many triangles it has: a method that puts fewer, larger triangles where it
    strays furthest, the middle of a hole, would look closer than it is.) The largest distance
    is over all the points."""
    d = truth(patch_samples(P, T))
    t = len(T)
    tri = P[T]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    wc, wm, wv = QUADRATURE
    sq = d**2
    per_tri = wc * sq[:t] + wm * sq[t : 4 * t].reshape(t, 3).sum(axis=1) + wv * sq[4 * t :].reshape(t, 3).sum(axis=1)
    total = float(area.sum())
    rms = float(np.sqrt((area * per_tri).sum() / total)) if total > 0 else float(np.sqrt(sq.mean()))
    return rms, float(d.max())


def patch_holes(PT: np.ndarray, loops: list[np.ndarray], nk: int) -> np.ndarray:
    """For each patch triangle the index of the loop whose patch it belongs to (-1: none): the
    patch triangles joined by shared edges into pieces, each loop taking the pieces on its rim
    edges. Lets measures compare methods on the holes both closed."""
    t = len(PT)
    owner = np.full(t, -1, dtype=np.int64)
    if t == 0:
        return owner
    e = np.sort(np.stack([PT[:, [0, 1]], PT[:, [1, 2]], PT[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
    key = e[:, 0] * nk + e[:, 1]
    tri = np.repeat(np.arange(t), 3)
    order = np.argsort(key, kind="stable")
    ks, ts = key[order], tri[order]
    same = ks[1:] == ks[:-1]
    a, b = ts[:-1][same], ts[1:][same]
    # connected pieces by repeated min-label propagation over the shared edges
    label = np.arange(t)
    while True:
        low = np.minimum(label[a], label[b])
        new = label.copy()
        np.minimum.at(new, a, low)
        np.minimum.at(new, b, low)
        new = new[new]
        if np.array_equal(new, label):
            break
        label = new
    for k, lp in enumerate(loops):
        r = np.sort(np.stack([lp, np.roll(lp, -1)], axis=1), axis=1)
        hit = np.isin(key, r[:, 0] * nk + r[:, 1])
        pieces = np.unique(label[tri[hit]])
        owner[np.isin(label, pieces) & (owner < 0)] = k
    return owner


# --------------------------------------------------------------------------------------- the record
def measure(
    V: np.ndarray,
    F: np.ndarray,
    loops: list[np.ndarray],
    border_loops: list[np.ndarray],
    V_out: np.ndarray,
    F_out: np.ndarray,
    truth: Callable[[np.ndarray], np.ndarray] | None,
    check_intersections: bool = True,
    welds: np.ndarray | None = None,
) -> dict[str, Any]:
    n, m = len(V), len(F)
    if welds is not None and len(welds):
        # the method merged these pairs of coincident input vertices ([merge, keep]): the input's
        # faces and loops are read through the same merge
        remap = np.arange(max(n, len(V_out)))
        remap[welds[:, 0]] = welds[:, 1]
        F, F_out = remap[F], remap[F_out]
        loops = [remap[lp] for lp in loops]
        border_loops = [remap[lp] for lp in border_loops]
    Vc, Fc = map_to_input(V, V_out, F_out)
    nk = len(Vc)
    in_keys = face_keys(F, nk)
    out_keys = face_keys(Fc, nk)
    kept = float(np.isin(in_keys, out_keys).mean()) if m else 1.0
    is_new = ~np.isin(out_keys, in_keys)
    patch = np.nonzero(is_new)[0]
    PT = Fc[patch]
    # topology over the whole output
    he = halfedges(Fc)
    dkey = he[:, 0] * nk + he[:, 1]
    _, dcount = np.unique(dkey, return_counts=True)
    miswound = int((dcount > 1).sum())
    und = np.sort(he, axis=1)
    ukey, ucount = np.unique(und[:, 0] * nk + und[:, 1], return_counts=True)
    nonmanifold = int((ucount > 2).sum())
    count_of = dict(zip(ukey.tolist(), ucount.tolist(), strict=True))

    def edges_used(lp: np.ndarray) -> list[int]:
        a, b = lp, np.roll(lp, -1)
        k = np.minimum(a, b) * nk + np.maximum(a, b)
        return [count_of.get(int(x), 0) for x in k]

    closed = sum(1 for lp in loops if all(c == 2 for c in edges_used(lp)))
    border_open = all(all(c == 1 for c in edges_used(lp)) for lp in border_loops) if border_loops else None
    rim_len = float(np.mean(np.concatenate([np.linalg.norm(V[lp] - V[np.roll(lp, -1)], axis=1) for lp in loops])))
    rim_angles = []
    for lp in loops:
        p = V[lp]
        u, w = np.roll(p, 1, axis=0) - p, np.roll(p, -1, axis=0) - p
        cos = np.einsum("ij,ij->i", u, w) / (np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1) + 1e-300)
        rim_angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))).min())
    rec: dict[str, Any] = {
        "rim_min_angle": float(min(rim_angles)) if rim_angles else None,
        "holes": len(loops),
        "closed": closed,
        "kept": kept,
        "new_vertices": int(nk - n),
        "patch_triangles": int(len(PT)),
        "nonmanifold": nonmanifold,
        "miswound": miswound,
        "border_open": border_open,
        "rim_edge": rim_len,
    }
    if len(PT) == 0:
        return rec | {"skew": np.zeros(0)}
    ang = triangle_angles(Vc, PT)
    sk = skewness(ang)
    pe = halfedges(PT)
    rec.update(
        min_angle=float(ang.min()),
        mean_skew=float(sk.mean()),
        max_skew=float(sk.max()),
        share_skewed=float((sk > 0.5).mean()),
        edge_ratio=float(np.linalg.norm(Vc[pe[:, 0]] - Vc[pe[:, 1]], axis=1).mean() / rim_len),
        skew=sk,
        tri_hole=patch_holes(PT, loops, nk),
        closed_loops=np.array([all(c == 2 for c in edges_used(lp)) for lp in loops], dtype=bool),
    )
    if check_intersections:
        rec["intersecting"] = intersecting_patch_triangles(Vc, Fc, patch)
    if truth is not None:
        rms, largest = deviation(truth, Vc, PT)
        rec["dev_rms"] = rms / rim_len
        rec["dev_max"] = largest / rim_len
    return rec
