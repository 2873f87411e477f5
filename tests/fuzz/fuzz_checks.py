"""What a fill must never do to a mesh, as checks that return a list of problems (numpy only).

``check_fill(v, f, result)`` runs them all on the input and a :class:`core.FillResult`:

- every hole is filled, skipped or failed, and a hole that was not filled has a reason; a reason
  starting with "numerical failure" is a bug (an exception escaped the engine's own checks);
- with traced loops, the reported loops cover every boundary half-edge of the input once;
- a filled hole's patch uses only its own rim vertices and new vertices of its own, and its border
  is exactly its rim, wound against the rim's half-edges;
- new vertices are finite, new triangles index valid vertices and are not degenerate in index;
- no edge gets a third face and no directed half-edge a second use from the new triangles (the
  input's own non-manifold edges are not counted against the engine);
- no new triangle intersects another triangle of the mesh (old or new): see
  :func:`intersecting_pairs`.

``check_unchanged`` compares the input arrays with copies taken before the fill.
"""

from __future__ import annotations

import numpy as np

STATUSES = ("filled", "skipped", "failed")


def halfedges(f: np.ndarray) -> np.ndarray:
    return np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])


def check_unchanged(v: np.ndarray, f: np.ndarray, v_before: np.ndarray, f_before: np.ndarray) -> list[str]:
    out = []
    if v.shape != v_before.shape or not np.array_equal(v, v_before, equal_nan=True):
        out.append("the input vertices were modified")
    if f.shape != f_before.shape or not np.array_equal(f, f_before):
        out.append("the input triangles were modified")
    return out


def check_reports(f: np.ndarray, result, traced: bool) -> list[str]:
    out = []
    for h in result.holes:
        if h.status not in STATUSES:
            out.append(f"hole {h.index}: unknown status {h.status!r}")
        if h.status != "filled" and not h.reason.strip():
            out.append(f"hole {h.index}: {h.status} without a reason")
        if h.reason.startswith("numerical failure"):
            out.append(f"hole {h.index}: {h.reason}")
    if traced:
        # every boundary half-edge in exactly one loop; a loop may be an open chain (its closing
        # pair no boundary half-edge) only at a non-manifold edge, and then it is not filled
        n = int(f.max()) + 1 if len(f) else 0
        he = halfedges(f) if len(f) else np.zeros((0, 2), dtype=np.int64)
        key = he[:, 0] * n + he[:, 1]
        boundary, multiplicity = np.unique(key[~np.isin(key, he[:, 1] * n + he[:, 0])], return_counts=True)
        walked: list[np.ndarray] = []
        covered: list[np.ndarray] = []
        for h in result.holes:
            loop = np.asarray(h.loop, dtype=np.int64)
            if len(loop) == 0:
                out.append(f"hole {h.index}: empty loop")
                continue
            pairs = loop * n + np.roll(loop, -1)
            on = np.isin(pairs, boundary)
            if not on[:-1].all():
                out.append(f"hole {h.index}: loop steps along edges that are not boundary half-edges")
            if not on[-1] and h.status == "filled":
                out.append(f"hole {h.index}: an open boundary chain was filled")
            if len(np.unique(loop)) != len(loop):
                out.append(f"hole {h.index}: the traced loop visits a vertex twice")
            walked.append(pairs[:-1])
            covered.append(pairs[on])
        if walked:
            w, wc = np.unique(np.concatenate(walked), return_counts=True)
            too_often = wc > multiplicity[np.searchsorted(boundary, w).clip(0, len(boundary) - 1)]
            if np.any(too_often):
                out.append(f"{int(too_often.sum())} boundary half-edges are walked by more than one loop")
        if not np.isin(boundary, np.concatenate(covered) if covered else []).all():
            out.append("some boundary half-edges are in no reported loop")
    return out


def check_patches(v: np.ndarray, f: np.ndarray, result) -> list[str]:
    out = []
    n = len(v)
    nv = np.asarray(result.vertices)
    nt = np.asarray(result.triangles)
    if nv.shape != (len(nv), 3) or nt.shape != (len(nt), 3):
        return [f"bad result shapes {nv.shape}, {nt.shape}"]
    if len(nt) == 0:
        return out
    if not np.all(np.isfinite(nv)):
        out.append(f"{int((~np.isfinite(nv).all(axis=1)).sum())} new vertices are NaN or infinite")
    if nt.min() < 0 or nt.max() >= n + len(nv):
        return out + ["new triangles index vertices that do not exist"]
    if np.any((nt[:, 0] == nt[:, 1]) | (nt[:, 1] == nt[:, 2]) | (nt[:, 2] == nt[:, 0])):
        out.append("a new triangle repeats a vertex")
    if len(result.triangle_hole) != len(nt) or len(result.vertex_hole) != len(nv):
        return out + ["triangle_hole / vertex_hole lengths do not match"]
    m = n + len(nv)
    for h in result.holes:
        tris = nt[result.triangle_hole == h.index]
        if h.status != "filled":
            if len(tris):
                out.append(f"hole {h.index} is {h.status} but has {len(tris)} triangles")
            continue
        if len(tris) != h.triangles:
            out.append(f"hole {h.index}: report says {h.triangles} triangles, result has {len(tris)}")
        loop = np.asarray(h.loop)
        own_new = n + np.flatnonzero(result.vertex_hole == h.index)
        used = np.unique(tris)
        stray = np.setdiff1d(used, np.concatenate([loop, own_new]))
        if len(stray):
            out.append(f"hole {h.index}: the patch uses vertices {stray[:5].tolist()} that are neither its rim nor its own")
        he = halfedges(tris)
        key = he[:, 0] * m + he[:, 1]
        border = np.sort(key[~np.isin(key, he[:, 1] * m + he[:, 0])])
        rim = np.sort(np.roll(loop, -1) * m + loop)  # against the rim's half-edges
        if not np.array_equal(border, rim):
            out.append(f"hole {h.index}: the patch border is not its rim ({len(border)} border edges, {len(loop)} rim edges)")
    # edges and half-edges over old + new; only those a new triangle touches count
    all_f = np.vstack([f, nt]) if len(f) else nt
    he = halfedges(all_f)
    is_new = np.tile(np.arange(len(all_f)) >= len(f), 3)
    dkey = he[:, 0] * m + he[:, 1]
    uniq, inv, counts = np.unique(dkey, return_inverse=True, return_counts=True)
    twice = counts[inv] > 1
    if np.any(twice & is_new):
        k = int(np.flatnonzero(twice & is_new)[0])
        out.append(f"winding: half-edge {he[k].tolist()} is used twice in one direction")
    und = np.sort(he, axis=1)
    ukey = und[:, 0] * m + und[:, 1]
    uniq, inv, counts = np.unique(ukey, return_inverse=True, return_counts=True)
    new_count = np.bincount(inv, weights=is_new, minlength=len(uniq))
    bad = (counts > 2) & (new_count > 0)
    if np.any(bad):
        k = int(np.flatnonzero(bad)[0])
        out.append(f"non-manifold: edge {[int(uniq[k] // m), int(uniq[k] % m)]} has {int(counts[k])} faces after the fill")
    return out


# --------------------------------------------------------------------------- intersections
def _bbox_pairs(lo_a, hi_a, lo_b, hi_b, cell: float, max_pairs: int = 20_000_000):
    """Index pairs (i into a, j into b) whose boxes overlap, through a uniform grid."""
    origin = np.minimum(lo_a.min(axis=0), lo_b.min(axis=0))

    def expand(lo, hi):
        c0 = np.floor((lo - origin) / cell).astype(np.int64)
        c1 = np.floor((hi - origin) / cell).astype(np.int64)
        span = c1 - c0 + 1
        cnt = span.prod(axis=1)
        owner = np.repeat(np.arange(len(lo)), cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        sp = span[owner]
        ix = c0[owner, 0] + local % sp[:, 0]
        iy = c0[owner, 1] + (local // sp[:, 0]) % sp[:, 1]
        iz = c0[owner, 2] + local // (sp[:, 0] * sp[:, 1])
        return owner, (ix * 1_000_003 + iy) * 1_000_033 + iz

    oa, ka = expand(lo_a, hi_a)
    ob, kb = expand(lo_b, hi_b)
    order = np.argsort(kb, kind="stable")
    ob, kb = ob[order], kb[order]
    left = np.searchsorted(kb, ka, "left")
    right = np.searchsorted(kb, ka, "right")
    cnt = right - left
    total = int(cnt.sum())
    if total > max_pairs:
        raise MemoryError(f"{total} candidate pairs")
    ia = np.repeat(oa, cnt)
    jb = ob[np.repeat(left, cnt) + np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)]
    pairs = np.unique(np.stack([ia, jb], 1), axis=0) if total else np.zeros((0, 2), dtype=np.int64)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        keep = np.all((lo_a[i] <= hi_b[j]) & (lo_b[j] <= hi_a[i]), axis=1)
        pairs = pairs[keep]
    return pairs


def _orient3(a, b, c, d):
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a)


def _segment_crosses(p, q, a, b, c, eps):
    """Segment pq passes strictly through the interior of triangle abc (all arrays (k, 3))."""
    n = np.cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    ok = nn > 0
    nn = np.where(ok, nn, 1.0)
    dp = np.einsum("ij,ij->i", n, p - a) / nn
    dq = np.einsum("ij,ij->i", n, q - a) / nn
    cross = ok & (((dp > eps) & (dq < -eps)) | ((dp < -eps) & (dq > eps)))
    t = np.where(cross, dp / np.where(cross, dp - dq, 1.0), 0.0)
    x = p + t[:, None] * (q - p)
    # barycentric signs: x strictly inside abc, by more than eps (as a distance) from each edge
    inside = cross.copy()
    for s, e in ((a, b), (b, c), (c, a)):
        edge = e - s
        le = np.maximum(np.linalg.norm(edge, axis=1), 1e-300)
        side = np.einsum("ij,ij->i", np.cross(edge, x - s), n) / (nn * le)
        inside &= side > eps
    return inside


def _coplanar_overlap(t1, t2, eps):
    """Triangles (k, 3, 3) known to be nearly coplanar overlap in the plane of t1: an edge of one
    properly crosses an edge of the other, or a vertex of one lies strictly inside the other."""
    n = np.cross(t1[:, 1] - t1[:, 0], t1[:, 2] - t1[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    ax = np.cross(n, helper)
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    ay = np.cross(n, ax)
    o = t1[:, :1]

    def flat(t):
        d = t - o
        return np.stack([np.einsum("ikj,ij->ik", d, ax), np.einsum("ikj,ij->ik", d, ay)], -1)

    u1, u2 = flat(t1), flat(t2)

    def orient(a, b, c):
        return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])

    size = np.maximum(np.ptp(np.concatenate([u1, u2], 1), axis=1).max(axis=1), 1e-300)
    e2 = eps * size * size  # an area tolerance
    hit = np.zeros(len(t1), dtype=bool)
    for i in range(3):
        p, q = u1[:, i], u1[:, (i + 1) % 3]
        for j in range(3):
            r, s = u2[:, j], u2[:, (j + 1) % 3]
            d1, d2 = orient(p, q, r), orient(p, q, s)
            d3, d4 = orient(r, s, p), orient(r, s, q)
            hit |= (((d1 > e2) & (d2 < -e2)) | ((d1 < -e2) & (d2 > e2))) & (
                ((d3 > e2) & (d4 < -e2)) | ((d3 < -e2) & (d4 > e2)))

    def strictly_inside(pt, tri):
        s0 = orient(tri[:, 0], tri[:, 1], pt)
        s1 = orient(tri[:, 1], tri[:, 2], pt)
        s2 = orient(tri[:, 2], tri[:, 0], pt)
        pos = (s0 > e2) & (s1 > e2) & (s2 > e2)
        neg = (s0 < -e2) & (s1 < -e2) & (s2 < -e2)
        return pos | neg

    for i in range(3):
        hit |= strictly_inside(u1[:, i], u2) | strictly_inside(u2[:, i], u1)
    return hit


def intersecting_pairs(points: np.ndarray, tris: np.ndarray, query: np.ndarray,
                       eps: float = 1e-7, coplanar_tol: float = 1e-4) -> np.ndarray:
    """Pairs ``(q, j)`` with ``q`` in ``query`` (triangle ids) and ``j`` any other triangle of
    ``tris`` that intersect.

    Triangles sharing no vertex: an edge of one passes strictly through the other (tolerances
    relative to the pair's size). Sharing one vertex: the edge opposite the shared vertex of one
    passes through the other (the same test covers it: the edges at the shared vertex meet the
    other's plane only there). Nearly coplanar pairs (every vertex within ``coplanar_tol`` of
    the other's plane, relative) are also tested for overlap in the plane — this catches a patch
    lying over the flat mesh next to it, and two triangles on one edge folded onto each other.
    """
    if len(query) == 0 or len(tris) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    p = points[tris]
    lo, hi = p.min(axis=1), p.max(axis=1)
    ext = (hi - lo).max(axis=1)
    qlo, qhi = lo[query], hi[query]
    scope = np.all((lo <= qhi.max(axis=0)) & (hi >= qlo.min(axis=0)), axis=1)
    cand = np.flatnonzero(scope)
    cell = float(np.percentile(ext[query], 75)) * 2.0 or 1.0
    pairs = _bbox_pairs(qlo, qhi, lo[cand], hi[cand], cell)
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    qi, cj = query[pairs[:, 0]], cand[pairs[:, 1]]
    keep = qi != cj
    qi, cj = qi[keep], cj[keep]
    ta, tb = tris[qi], tris[cj]
    shared = (ta[:, :, None] == tb[:, None, :]).sum(axis=(1, 2))
    pa, pb = points[ta], points[tb]
    size = np.maximum((np.maximum(pa.max(1), pb.max(1)) - np.minimum(pa.min(1), pb.min(1))).max(1), 1e-300)
    tol = eps * size
    hit = np.zeros(len(qi), dtype=bool)
    m = shared <= 1
    for k in range(3):
        e0, e1 = k, (k + 1) % 3
        hit[m] |= _segment_crosses(pa[m, e0], pa[m, e1], pb[m, 0], pb[m, 1], pb[m, 2], tol[m])
        hit[m] |= _segment_crosses(pb[m, e0], pb[m, e1], pa[m, 0], pa[m, 1], pa[m, 2], tol[m])

    def plane_dist(t_from, t_to):
        n = np.cross(t_to[:, 1] - t_to[:, 0], t_to[:, 2] - t_to[:, 0])
        nn = np.linalg.norm(n, axis=1)
        d = np.abs(np.einsum("ikj,ij->ik", t_from - t_to[:, :1], n)).max(axis=1)
        return np.where(nn > 0, d / np.where(nn > 0, nn, 1.0), np.inf)

    cop = (shared <= 2) & (np.maximum(plane_dist(pb, pa), plane_dist(pa, pb)) <= coplanar_tol * size)
    if np.any(cop):
        hit[cop] |= _coplanar_overlap(pa[cop], pb[cop], eps)
    out = np.stack([qi[hit], cj[hit]], 1)
    # each unordered pair once
    if len(out):
        out = np.unique(np.sort(out, axis=1), axis=0)
    return out


def check_intersections(v: np.ndarray, f: np.ndarray, result) -> list[str]:
    nt = np.asarray(result.triangles)
    if len(nt) == 0 or not np.all(np.isfinite(result.vertices)):
        return []
    points = np.vstack([v, result.vertices])
    all_f = np.vstack([f, nt]) if len(f) else nt
    # input faces with non-finite corners take no part
    keep = np.flatnonzero(np.isfinite(points[all_f]).all(axis=(1, 2)))
    local_query = np.flatnonzero(keep >= len(f))
    pairs = intersecting_pairs(points, all_f[keep], local_query)
    pairs = keep[pairs] if len(pairs) else pairs
    if len(pairs) == 0:
        return []
    a, b = pairs[0].tolist()
    old = int(np.sum(pairs.min(axis=1) < len(f)))
    return [f"{len(pairs)} intersecting triangle pairs ({old} with old faces), e.g. faces {a} {all_f[a].tolist()} "
            f"and {b} {all_f[b].tolist()}"]


def check_fill(v: np.ndarray, f: np.ndarray, result, traced: bool = True) -> list[str]:
    return (check_reports(f, result, traced) + check_patches(v, f, result)
            + check_intersections(v, f, result))
