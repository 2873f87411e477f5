"""Triangle–triangle intersection in 3D, numpy only: does a patch cut through the mesh?

Candidate pairs come from a uniform grid over the triangles' bounding boxes. A pair intersects
when an edge of one passes strictly through the other (this also covers pairs that share a
vertex), or, for nearly coplanar pairs, when they overlap in their common plane.
"""

from __future__ import annotations

import numpy as np

from .loops import unique_pairs
from .vectors import cross


def _bbox_pairs(lo_a, hi_a, lo_b, hi_b, cell: float, max_cells: int = 64):
    """Index pairs (i into a, j into b) whose boxes overlap, through a uniform grid.

    A box spanning more than ``max_cells`` cells (a face much larger than the patch's, say) is
    not put in the grid — that could take gigabytes — but compared with every box of the other
    side directly.
    """
    origin = np.minimum(lo_a.min(axis=0), lo_b.min(axis=0))

    def spans(lo, hi):
        c0 = np.floor((lo - origin) / cell).astype(np.int64)
        c1 = np.floor((hi - origin) / cell).astype(np.int64)
        return c0, c1 - c0 + 1

    def expand(c0, span, rows):
        cnt = span[rows].prod(axis=1)
        owner = np.repeat(rows, cnt)
        local = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        sp = span[owner]
        ix = c0[owner, 0] + local % sp[:, 0]
        iy = c0[owner, 1] + (local // sp[:, 0]) % sp[:, 1]
        iz = c0[owner, 2] + local // (sp[:, 0] * sp[:, 1])
        return owner, (ix * 1_000_003 + iy) * 1_000_033 + iz

    ca, sa = spans(lo_a, hi_a)
    cb, sb = spans(lo_b, hi_b)
    big_a = sa.prod(axis=1) > max_cells
    big_b = sb.prod(axis=1) > max_cells
    oa, ka = expand(ca, sa, np.flatnonzero(~big_a))
    ob, kb = expand(cb, sb, np.flatnonzero(~big_b))
    order = np.argsort(kb, kind="stable")
    ob, kb = ob[order], kb[order]
    left = np.searchsorted(kb, ka, "left")
    right = np.searchsorted(kb, ka, "right")
    cnt = right - left
    total = int(cnt.sum())
    ia = np.repeat(oa, cnt)
    jb = ob[np.repeat(left, cnt) + np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)]
    found = [np.stack([ia, jb], 1)]
    # the big boxes against everything on the other side
    for big, lo_big, hi_big, lo_all, hi_all, flip in ((np.flatnonzero(big_a), lo_a, hi_a, lo_b, hi_b, False),
                                                       (np.flatnonzero(big_b), lo_b, hi_b, lo_a, hi_a, True)):
        for k in big.tolist():
            hit = np.flatnonzero(np.all((lo_all <= hi_big[k]) & (lo_big[k] <= hi_all), axis=1))
            pair = np.stack([np.full(len(hit), k), hit], 1)
            found.append(pair[:, ::-1] if flip else pair)
    pairs = np.concatenate(found)
    pairs = unique_pairs(pairs)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        keep = np.all((lo_a[i] <= hi_b[j]) & (lo_b[j] <= hi_a[i]), axis=1)
        pairs = pairs[keep]
    return pairs


def _segment_crosses(p, q, a, b, c, eps):
    """Segment pq passes strictly through the interior of triangle abc (all arrays (k, 3))."""
    n = cross(b - a, c - a)
    nn = np.linalg.norm(n, axis=1)
    ok = nn > 0
    nn = np.where(ok, nn, 1.0)
    dp = (n * (p - a)).sum(axis=1) / nn
    dq = (n * (q - a)).sum(axis=1) / nn
    through = ok & (((dp > eps) & (dq < -eps)) | ((dp < -eps) & (dq > eps)))
    t = np.where(through, dp / np.where(through, dp - dq, 1.0), 0.0)
    x = p + t[:, None] * (q - p)
    # barycentric signs: x strictly inside abc, by more than eps (as a distance) from each edge
    inside = through.copy()
    for s, e in ((a, b), (b, c), (c, a)):
        edge = e - s
        le = np.maximum(np.linalg.norm(edge, axis=1), 1e-300)
        side = (cross(edge, x - s) * n).sum(axis=1) / (nn * le)
        inside &= side > eps
    return inside


def _coplanar_overlap(t1, t2, eps):
    """Triangles (k, 3, 3) known to be nearly coplanar overlap in the plane of t1: an edge of one
    properly crosses an edge of the other, or a vertex of one lies strictly inside the other."""
    n = cross(t1[:, 1] - t1[:, 0], t1[:, 2] - t1[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    helper = np.where(np.abs(n[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
    ax = cross(n, helper)
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    ay = cross(n, ax)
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


#: Up to this many (query, candidate) box pairs are compared all at once; more go through the
#: grid of :func:`_bbox_pairs`.
DIRECT_PAIRS = 20_000


def intersecting_pairs(points: np.ndarray, tris: np.ndarray, query: np.ndarray,
                       eps: float = 1e-7, coplanar_tol: float = 1e-4,
                       candidates: np.ndarray | None = None) -> np.ndarray:
    """Pairs ``(q, j)`` with ``q`` in ``query`` (triangle ids) and ``j`` any other triangle of
    ``tris`` that intersect.

    Triangles sharing no vertex: an edge of one passes strictly through the other (tolerances
    relative to the pair's size). Sharing one vertex: the edge opposite the shared vertex of one
    passes through the other (the same test covers it: the edges at the shared vertex meet the
    other's plane only there). Nearly coplanar pairs (every vertex within ``coplanar_tol`` of
    the other's plane, relative) are also tested for overlap in the plane — this catches a patch
    lying over the flat mesh next to it, and two triangles on one edge folded onto each other.
    ``candidates`` limits the other side of each pair to those triangle ids.
    """
    if len(query) == 0 or len(tris) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    p = points[tris]
    lo, hi = p.min(axis=1), p.max(axis=1)
    ext = (hi - lo).max(axis=1)
    qlo, qhi = lo[query], hi[query]
    scope = np.all((lo <= qhi.max(axis=0)) & (hi >= qlo.min(axis=0)), axis=1)
    cand = np.flatnonzero(scope)
    if candidates is not None:
        cand = np.intersect1d(cand, candidates)
        if len(cand) == 0:
            return np.zeros((0, 2), dtype=np.int64)
    if len(query) * len(cand) <= DIRECT_PAIRS:
        # few enough to compare every box with every box at once (a small hole's patch)
        overlap = np.all((qlo[:, None] <= hi[cand][None]) & (lo[cand][None] <= qhi[:, None]), axis=2)
        pairs = np.argwhere(overlap)
    else:
        cell = float(np.percentile(ext[query], 75)) * 2.0 or 1.0
        pairs = _bbox_pairs(qlo, qhi, lo[cand], hi[cand], cell)
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    qi, cj = query[pairs[:, 0]], cand[pairs[:, 1]]
    keep = qi != cj
    qi, cj = qi[keep], cj[keep]
    hit = pair_hits(tris[qi], tris[cj], points, eps, coplanar_tol)
    out = np.stack([qi[hit], cj[hit]], 1)
    # each unordered pair once
    if len(out):
        out = unique_pairs(np.sort(out, axis=1))
    return out


def _one_side(pa: np.ndarray, pb: np.ndarray, corner_shared: np.ndarray, margin: np.ndarray) -> np.ndarray:
    """Pairs whose triangle ``pb`` lies farther than ``margin`` on one side of ``pa``'s plane,
    but for the corners the two share (``corner_shared``, per corner of ``pb``). Only a plane
    that ``pa`` defines is trusted: a sliver whose corners are all but in a line has a normal
    of rounding noise, its own corners far off the "plane" (no pair of it is settled here)."""
    e1, e2 = pa[:, 1] - pa[:, 0], pa[:, 2] - pa[:, 0]
    n = cross(e1, e2)
    nn = np.linalg.norm(n, axis=1)
    defined = nn > PLANE_SINE * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
    d = np.einsum("ikj,ij->ik", pb - pa[:, :1], n)  # (distances times |n|)
    m = (margin * nn)[:, None]
    above = ((d > m) | corner_shared).all(axis=1)
    below = ((d < -m) | corner_shared).all(axis=1)
    return defined & (above | below)


#: The sine of its corner angle above which a triangle's plane is trusted by :func:`_one_side`.
PLANE_SINE = 1e-9


def pair_hits(ta: np.ndarray, tb: np.ndarray, points: np.ndarray, eps: float = 1e-7,
              coplanar_tol: float = 1e-4) -> np.ndarray:
    """For triangles ``ta[i]`` and ``tb[i]`` (vertex ids into ``points``): whether they
    intersect, by the test :func:`intersecting_pairs` describes.

    Pairs where one triangle lies clear of the other's plane (but for shared corners) meet at
    most in those corners, and are settled by that alone (most pairs near a patch are such: the
    rest take the full test)."""
    same = ta[:, :, None] == tb[:, None, :]  # [i, corner of a, corner of b]
    pa, pb = points[ta], points[tb]
    size = np.maximum((np.maximum(pa.max(1), pb.max(1)) - np.minimum(pa.min(1), pb.min(1))).max(1), 1e-300)
    # clear by twice the coplanar tolerance: neither the coplanar test nor a strict crossing
    # (which needs a point of the other triangle in the plane, away from the shared corners)
    margin = 2.0 * max(coplanar_tol, eps) * size
    hit = np.zeros(len(ta), dtype=bool)
    rest = np.flatnonzero(~(_one_side(pa, pb, same.any(axis=1), margin) | _one_side(pb, pa, same.any(axis=2), margin)))
    if len(rest):
        hit[rest] = _full_pair_hits(same[rest], pa[rest], pb[rest], size[rest], eps, coplanar_tol)
    return hit


def _full_pair_hits(same: np.ndarray, pa: np.ndarray, pb: np.ndarray, size: np.ndarray, eps: float,
                    coplanar_tol: float) -> np.ndarray:
    """The test of :func:`pair_hits` on corner points ``pa``, ``pb`` ``(k, 3, 3)``."""
    shared = same.sum(axis=(1, 2))
    tol = eps * size
    hit = np.zeros(len(pa), dtype=bool)
    m = shared <= 1
    if m.any():
        # the six edge-against-triangle tests of every pair in one vectorised call
        sa, sb, tm = pa[m], pb[m], tol[m]
        k = len(sa)
        starts = np.concatenate([sa[:, e] for e in range(3)] + [sb[:, e] for e in range(3)])
        ends = np.concatenate([sa[:, (e + 1) % 3] for e in range(3)] + [sb[:, (e + 1) % 3] for e in range(3)])
        other = np.concatenate([sb, sb, sb, sa, sa, sa])
        crossed = _segment_crosses(starts, ends, other[:, 0], other[:, 1], other[:, 2], np.tile(tm, 6))
        hit[m] |= crossed.reshape(6, k).any(axis=0)

    def plane_dist(t_from, t_to):
        n = cross(t_to[:, 1] - t_to[:, 0], t_to[:, 2] - t_to[:, 0])
        nn = np.linalg.norm(n, axis=1)
        d = np.abs(np.einsum("ikj,ij->ik", t_from - t_to[:, :1], n)).max(axis=1)
        return np.where(nn > 0, d / np.where(nn > 0, nn, 1.0), np.inf)

    cop = (shared <= 2) & (np.maximum(plane_dist(pb, pa), plane_dist(pa, pb)) <= coplanar_tol * size)
    if np.any(cop):
        hit[cop] |= _coplanar_overlap(pa[cop], pb[cop], eps)
    return hit
