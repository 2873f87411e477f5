"""Boundary loops of a triangle mesh: tracing them, and telling holes from outer borders; and the
mesh's adjacency helpers, with the sorts by vertex id they rest on (:func:`lex_order`,
:func:`unique_ids`, :func:`has_opposite`, :func:`in_sorted`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .cancel import checkpoint
from .frame import loop_vector_area, plane_basis
from .vectors import cross, successors


def boundary_halfedges(triangles: np.ndarray) -> np.ndarray:
    """Half-edges ``(a, b)`` of ``triangles`` whose opposite ``(b, a)`` no face uses.

    Returns a ``(h, 2) int64`` array, in the order of the faces' half-edges (first edges, then
    second, then third). An edge that faces use only in one direction is returned once per use,
    also when two faces use it so (inconsistent winding); one used both ways is not, however
    many faces share it. :func:`nonmanifold_edges` lists both kinds of bad edge.
    """
    return edge_census(triangles)[0]


def edge_census(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`boundary_halfedges` and :func:`nonmanifold_edges` of ``triangles`` from one sort
    of their half-edges (the sort is most of the time either takes: 0.35 s on 2M faces)."""
    tri = np.asarray(triangles, dtype=np.int64)
    if tri.size == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros((0, 2), dtype=np.int64)
    he = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    n = int(tri.max()) + 1
    a, b = he[:, 0], he[:, 1]
    order, group, keys, ups, downs = _edge_groups(a, b, n)
    size = np.bincount(group)
    # (a half-edge from a vertex to itself runs neither way: two of them run the same way)
    bad = keys[(size > 2) | (ups > 1) | (downs > 1) | ((size > 1) & (ups + downs == 0))]
    nonmanifold = np.stack([bad // n, bad % n], axis=1) if bad.size else np.zeros((0, 2), dtype=np.int64)
    return he[~_opposite(a, b, order, group, ups, downs)], nonmanifold


def _edge_groups(a: np.ndarray, b: np.ndarray, n: int):
    """The half-edges ``a -> b`` (vertex ids below ``n``, at least one) grouped by undirected
    edge, from one sort: ``(order, group, keys, ups, downs)`` with ``order`` the half-edges by
    undirected key, ``group`` the group of each of them in that order, ``keys`` each group's key
    ``min * n + max`` (ascending), and per group how many run up (``a < b``) and down."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = lex_order(lo, hi, n)
    key = (lo * n + hi)[order]
    starts = np.concatenate([[True], key[1:] != key[:-1]])
    group = np.cumsum(starts) - 1
    ups = np.bincount(group, weights=(a < b)[order])
    downs = np.bincount(group, weights=(a > b)[order])
    return order, group, key[starts], ups, downs


def has_opposite(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """Per half-edge ``a -> b`` (vertex ids below ``n``): whether some half-edge runs
    ``b -> a`` (``np.isin(a * n + b, b * n + a)``, from one sort of the undirected edges). A
    half-edge from a vertex to itself is its own opposite."""
    if len(a) == 0:
        return np.zeros(0, dtype=bool)
    order, group, _, ups, downs = _edge_groups(a, b, n)
    return _opposite(a, b, order, group, ups, downs)


def _opposite(a: np.ndarray, b: np.ndarray, order: np.ndarray, group: np.ndarray, ups: np.ndarray,
              downs: np.ndarray) -> np.ndarray:
    """:func:`has_opposite` from the groups of :func:`_edge_groups`."""
    up = (a < b)[order]
    out = np.empty(len(a), dtype=bool)
    out[order] = np.where(up, downs[group] > 0, ups[group] > 0) | (a == b)[order]
    return out


def nonmanifold_edges(triangles: np.ndarray) -> np.ndarray:
    """Undirected edges ``(a, b)``, ``a < b``, used by more than two faces or twice in one direction."""
    return edge_census(triangles)[1]


def wound_against(triangles: np.ndarray) -> np.ndarray:
    """Per face, whether it is wound against the part of the mesh it lies in (a face turned over
    in a messy scan): ``(m,) bool``.

    Faces joined by edges that exactly two faces share make a part. Where two of them run their
    edge the same way, one is turned over relative to the other; the faces to turn so that the
    whole part is wound alike are its smaller share (at a tie, those wound against the part's
    lowest face). A part that cannot be wound alike (a Moebius strip) keeps its faces as they
    are: none of them is marked. Costs one sort of the half-edges, and where some edge is run
    the same way by its two faces a few rounds over the face pairs (:func:`_parts_with_parity`).
    """
    tri = np.asarray(triangles, dtype=np.int64)
    m = len(tri)
    turned = np.zeros(m, dtype=bool)
    if m == 0:
        return turned
    he = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])  # half-edge h: face h % m
    order, group, _, ups, downs = _edge_groups(he[:, 0], he[:, 1], int(tri.max()) + 1)
    first = np.flatnonzero(np.concatenate([[True], group[1:] != group[:-1]]))  # per group, in ``order``
    pair = np.flatnonzero((np.bincount(group) == 2) & (ups + downs == 2))
    f1, f2 = order[first[pair]] % m, order[first[pair] + 1] % m
    same = (ups[pair] == 2) | (downs[pair] == 2)  # both run it one way: one face is turned
    apart = f1 != f2
    f1, f2, same = f1[apart], f2[apart], same[apart]
    if not same.any():
        return turned
    part, parity = _parts_with_parity(f1, f2, same.astype(np.int8), m)
    # a part whose edges disagree with every parity (it cannot be wound alike) stays as it is
    windable = np.zeros(m, dtype=bool)  # (per part, at its label)
    windable[part[f1[same]]] = True  # (the parts with a face to turn)
    windable[part[f1[(parity[f1] ^ parity[f2]) != same]]] = False
    ones = np.bincount(part, weights=(parity == 1), minlength=m)
    sizes = np.bincount(part, minlength=m)
    keep_low = ones[part] <= sizes[part] - ones[part]  # (the larger share stays)
    good = windable[part]
    turned[good] = np.where(keep_low[good], parity[good] == 1, parity[good] == 0)
    return turned


def _parts_with_parity(a: np.ndarray, b: np.ndarray, change: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The parts of items ``0..n-1`` joined by the pairs ``(a[i], b[i])``, each labelled by its
    smallest item, and each item's parity relative to that item, changed across the pairs with
    ``change[i]`` (int8, 0 or 1). Where a part's pairs contradict each other the parities are
    those of some spanning tree of it.

    :func:`label_components` with a parity carried along: each round hooks the root of a pair's
    one end onto the other's smaller root (one hook per root, with the parity across the pair),
    then pointer jumping takes every item to its root, adding up the parities on the way. A few
    rounds even on a long strip, where walking out from the lowest item takes one step per ring
    (a strip of 800,000 faces: 13 s so, against a fraction of a second)."""
    parent = np.arange(n)
    rel = np.zeros(n, dtype=np.int8)  # the parity of an item against its parent
    while True:
        checkpoint()
        while True:  # pointer jumping, parities summed on the way
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            rel = rel ^ rel[parent]
            parent = grand
        ra, rb = parent[a], parent[b]
        apart = ra != rb
        if not apart.any():
            return parent, rel
        ra, rb = ra[apart], rb[apart]
        across = (rel[a] ^ rel[b] ^ change)[apart]  # (the roots' parities differ by this)
        lo, hi = np.minimum(ra, rb), np.maximum(ra, rb)
        by_hi = np.lexsort((lo, hi))
        first = by_hi[np.concatenate([[True], hi[by_hi][1:] != hi[by_hi][:-1]])]  # per root: its smallest other root
        parent[hi[first]] = lo[first]
        rel[hi[first]] = across[first]


def wound_alike(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The triangles with those :func:`wound_against` their part turned over, and which they
    are. The engine sees a messy scan's mesh so: a hole whose rim has a face turned over is one
    loop, filled as if the face were wound as the rest (:mod:`core.api` then winds each patch as
    most of the faces on its rim's edges are). The triangles themselves where none is turned."""
    turned = wound_against(triangles)
    if not turned.any():
        return triangles, turned
    out = np.array(triangles, dtype=np.int64)
    out[turned] = out[turned][:, ::-1]
    return out, turned


def trace_loops(triangles: np.ndarray, boundary: np.ndarray | None = None) -> list[np.ndarray]:
    """Ordered boundary loops, each in the direction of its boundary half-edges.

    At a vertex where the boundary passes more than once (a pinched or bow-tie vertex) the loop
    follows the fan of faces around the vertex; a loop that still comes back to a vertex it
    visited (two holes touching at one vertex, or a hole touching itself) is split there into
    simple loops, so every loop returned visits each vertex once. Around non-manifold edges the
    boundary may not close: such a chain is returned as it is (its last vertex does not connect
    to its first, and it touches a non-manifold edge, which the filler reports). Every boundary
    half-edge is in exactly one loop. Loops are ordered by their smallest vertex index, each
    starting at that vertex. ``boundary``: :func:`boundary_halfedges` of ``triangles``, if the
    caller has them already.
    """
    tri = np.asarray(triangles, dtype=np.int64)
    bhe = boundary_halfedges(tri) if boundary is None else boundary
    if len(bhe) == 0:
        return []
    loops, bhe = _plain_cycles(np.asarray(bhe, dtype=np.int64))
    if len(bhe):
        loops += _walked_loops(tri, bhe)
    loops.sort(key=lambda lp: int(lp.min()))
    return loops


def _plain_cycles(bhe: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """The loops of :func:`trace_loops` that pass only through vertices with one boundary
    half-edge in and one out, found without a walk (each starting at its smallest vertex), and the
    boundary half-edges left for the walk.

    Such a loop has one way on at each vertex, so it is a cycle of the map from each half-edge to
    the one leaving its end; no other half-edge reaches it. Pointer doubling finds, for each
    half-edge, whether its way on stays on such vertices and the smallest vertex on its cycle, then
    its place in the cycle, in ``log2`` rounds of array operations (a 1.3M-face sheet with 658,000
    boundary half-edges: 11.2 s walked one by one, 0.4 s so)."""
    tail, head = bhe[:, 0], bhe[:, 1]
    n = int(bhe.max()) + 1
    plain = (np.bincount(tail, minlength=n) == 1) & (np.bincount(head, minlength=n) == 1)
    leaving = np.full(n, -1, dtype=np.int64)
    leaving[tail] = np.arange(len(bhe))  # (the half-edge out of a plain vertex: its only one)
    own = np.arange(len(bhe))
    # the next half-edge; a dead end at a half-edge with an end that is not plain
    ok = plain[tail] & plain[head]
    step = np.where(ok, leaving[head], own)
    dead = ~ok
    smallest = tail.copy()
    for _ in range(max(1, int(len(bhe)).bit_length())):
        dead |= dead[step]
        np.minimum(smallest, smallest[step], out=smallest)
        step = step[step]
    cyc = np.flatnonzero(~dead)
    if not len(cyc):
        return [], bhe
    # rank along each cycle: steps to its last half-edge (the one into its smallest vertex)
    local = np.full(len(bhe), -1, dtype=np.int64)
    local[cyc] = np.arange(len(cyc))
    after = local[leaving[head[cyc]]]
    last = tail[cyc[after]] == smallest[cyc]
    step = np.where(last, np.arange(len(cyc)), after)
    to_last = (~last).astype(np.int64)
    for _ in range(max(1, int(len(cyc)).bit_length())):
        to_last += to_last[step]
        step = step[step]
    order = np.lexsort((-to_last, smallest[cyc]))
    verts = tail[cyc[order]]
    cuts = np.flatnonzero(np.diff(smallest[cyc[order]])) + 1
    rest = np.ones(len(bhe), dtype=bool)
    rest[cyc] = False
    return np.split(verts, cuts), bhe[rest]


def _walked_loops(tri: np.ndarray, bhe: np.ndarray) -> list[np.ndarray]:
    """The loops of :func:`trace_loops` through the boundary half-edges ``bhe`` (those that
    :func:`_plain_cycles` left: through pinched vertices or non-manifold edges), walked one
    half-edge after the other, in the order the walk finds them."""
    # Next half-edge inside each face, to walk the fan around a vertex. The walk only turns
    # round boundary vertices, so the faces at them are all it needs (a big scan has few).
    on_boundary = np.zeros(int(tri.max()) + 1, dtype=bool)
    on_boundary[bhe.ravel()] = True
    face_next: dict[tuple[int, int], int] = {}
    for a, b, c in tri[on_boundary[tri].any(axis=1)].tolist():
        face_next[(a, b)] = c
        face_next[(b, c)] = a
        face_next[(c, a)] = b
    degree = np.bincount(tri.ravel(), minlength=int(tri.max()) + 1)
    outgoing: dict[int, list[int]] = {}
    for a, b in bhe.tolist():
        outgoing.setdefault(a, []).append(b)
    # how often each boundary half-edge is still to be walked (twice where two faces use it in
    # the same direction and none the other way)
    unused: dict[tuple[int, int], int] = {}
    for a, b in bhe.tolist():
        unused[(a, b)] = unused.get((a, b), 0) + 1
    n_in = np.bincount(bhe[:, 1], minlength=len(degree))
    n_out = np.bincount(bhe[:, 0], minlength=len(degree))

    def next_boundary(a: int, b: int) -> int | None:
        """The unused boundary half-edge leaving b that follows (a, b) around b's fan of faces,
        any unused one if the fan is not manifold, None if there is none."""
        free = [c for c in dict.fromkeys(outgoing.get(b, ())) if unused.get((b, c), 0)]
        if len(free) <= 1:
            return free[0] if free else None
        # Rotate around b: in the face of (a, b), the edge leaving b is (b, c); cross to the
        # face on the other side of (b, c) until an edge leaving b has no twin.
        c = face_next.get((a, b))
        for _ in range(int(degree[b]) + 1):
            if c is None:
                break
            if (c, b) not in face_next:
                return c if unused.get((b, c), 0) else free[0]
            c = face_next[(c, b)]
        return free[0]

    loops: list[np.ndarray] = []
    # open chains (only at non-manifold edges) are walked from their start: a vertex with more
    # boundary half-edges leaving it than arriving
    starts = sorted(unused, key=lambda e: (n_out[e[0]] <= n_in[e[0]], e))
    for a, b in starts:
        while unused.get((a, b), 0):
            chain = [a]
            cur: tuple[int, int] | None = (a, b)
            while cur is not None and unused.get(cur, 0):
                unused[cur] -= 1
                x, y = cur
                if y == a:
                    break
                chain.append(y)
                nxt = next_boundary(x, y)
                cur = None if nxt is None else (y, nxt)
            closed = cur is not None and cur[1] == a
            for part, part_closed in _split_simple(chain, closed):
                arr = np.asarray(part, dtype=np.int64)
                loops.append(np.roll(arr, -int(np.argmin(arr))) if part_closed else arr)
    return loops


def _split_simple(chain: list[int], closed: bool) -> list[tuple[list[int], bool]]:
    """Split a vertex chain at every vertex it visits again into pieces that visit each vertex
    once (for a closed chain the last vertex connects to the first). The pieces between two
    visits are closed loops; what is left is the rest of the chain, closed if the chain was.
    Returns (piece, closed) pairs."""
    stack: list[int] = []
    pos: dict[int, int] = {}
    out: list[tuple[list[int], bool]] = []
    walk = chain + [chain[0]] if closed else chain
    for k, v in enumerate(walk):
        if v in pos:
            i = pos[v]
            piece = stack[i:]
            for u in piece:
                del pos[u]
            del stack[i:]
            out.append((piece, True))
            if closed and k == len(walk) - 1:
                continue
        pos[v] = len(stack)
        stack.append(v)
    if stack:
        out.append((stack, closed))
    return out


def is_outer_border(vertices: np.ndarray, triangles: np.ndarray, loop: np.ndarray,
                    rim_faces: np.ndarray | None = None) -> bool:
    """Whether ``loop`` is the outer border of an open sheet rather than a hole.

    Around a hole the rim's faces face the same way as the patch that would close it: the loop
    taken against its half-edges winds counter-clockwise seen from the faces' front. Around the
    outer border of a sheet (a terrain, a range scan) it winds the other way. The test compares the
    vector area of the reversed loop with the area-weighted normals of the faces on the rim; only a
    clear disagreement counts as a border, so tubes and other unclear cases are treated as holes.
    ``rim_faces``: the indices of the faces with a corner on the loop, if the caller has them.
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    rev = loop[::-1]
    p = v[rev]
    vector_area = loop_vector_area(p)
    norm = np.linalg.norm(vector_area)
    if norm == 0.0:
        return False
    t = tri[rim_faces] if rim_faces is not None else tri[np.isin(tri, loop).any(axis=1)]
    face_area_vectors = 0.5 * cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    total = np.linalg.norm(face_area_vectors, axis=1).sum()
    if total == 0.0:
        return False
    agreement = float(face_area_vectors.sum(axis=0) @ (vector_area / norm)) / total
    return agreement < -0.25 and not turns_like_a_hole(v, t, loop)


#: A loop whose turning (:func:`turns_like_a_hole`) exceeds this share of a full turn is a hole,
#: however it winds: a hole turns about once (the benchmark's holes 0.18-3.0, curved and pinched
#: ones included), an open sheet's outer border about minus once (its borders -0.52 to -5.4),
#: a tube's open end not at all.
HOLE_TURNING = 0.5


def turns_like_a_hole(vertices: np.ndarray, rim_triangles: np.ndarray, loop: np.ndarray) -> bool:
    """Whether the surface turns round ``loop`` as round a hole (:func:`turning` over
    ``HOLE_TURNING``). Unlike the winding of the rim against its faces' normals it needs no
    plane: a hole that wraps most of the way round a tube (its rim's faces then face every way)
    still turns once."""
    turns = turning(vertices, rim_triangles, loop)
    return turns is not None and turns > HOLE_TURNING


def turning(vertices: np.ndarray, rim_triangles: np.ndarray, loop: np.ndarray) -> float | None:
    """How often the surface turns round ``loop``, measured on the surface itself: at each rim
    vertex its faces span an angle, and the sum over the rim of (that angle minus 180°), in full
    turns, is by the Gauss-Bonnet theorem one less the curvature of the missing disk round a
    hole (a flat hole 1, a hemisphere's rim 0), minus one plus the curvature of the sheet round
    an open sheet's outer border, and 0 round the open end of a tube. ``rim_triangles``: the
    faces with a corner on the loop. ``None`` unless the rim runs along edges of those faces
    (a loop split at coincident vertices jumps between them) and passes each of its vertices
    once, each with one fan of faces (at a pinch the angles of other fans would count)."""
    loop = np.asarray(loop, dtype=np.int64)
    if len(loop) < 3 or len(np.unique(loop)) != len(loop) or len(rim_triangles) == 0:
        return None
    # (in local ids, the vertices of the rim's faces, and in few numpy calls: every hole pays this)
    ids, local = np.unique(np.asarray(rim_triangles, dtype=np.int64), return_inverse=True)
    t = local.reshape(-1, 3)
    at_loop = np.searchsorted(ids, loop)
    if not np.array_equal(ids[np.minimum(at_loop, len(ids) - 1)], loop):
        return None
    n = len(ids)
    on = np.zeros(n, dtype=bool)
    on[at_loop] = True
    # the edges from each rim vertex to its neighbours in its faces (spokes), each once
    keys = np.unique(np.concatenate([t[:, k] * n + t[:, (k + step) % 3] for k in range(3) for step in (1, 2)]))
    keys = keys[on[keys // n]]
    # the rim runs along them, and one fan of faces at a vertex has one spoke more than faces
    if not np.all(in_sorted(at_loop * n + np.roll(at_loop, -1), keys)) or not np.array_equal(
            np.bincount(keys // n, minlength=n)[at_loop], np.bincount(t.ravel(), minlength=n)[at_loop] + 1):
        return None
    # ... and its faces are one fan (a closed fan beside the open one, a loose closed shell
    # touching the rim at the vertex, has as many spokes as faces: the count passes)
    at_rim = on[t]
    rows, corner_k = np.nonzero(at_rim)
    centre = t[rows, corner_k]
    fan = fan_labels(centre, t[rows, (corner_k + 1) % 3], t[rows, (corner_k + 2) % 3])
    if np.any(np.bincount(np.unique(centre * len(fan) + fan) // len(fan), minlength=n)[at_loop] != 1):
        return None
    p = np.asarray(vertices, dtype=np.float64)[ids][t]
    a, b = np.roll(p, -1, axis=1) - p, np.roll(p, -2, axis=1) - p  # (the two edges out of each corner)
    lengths = np.linalg.norm(a, axis=2) * np.linalg.norm(b, axis=2)
    if not np.all(lengths[at_rim] > 0.0):
        return None
    angles = np.arccos(np.clip(np.einsum("ijk,ijk->ij", a, b)[at_rim] / lengths[at_rim], -1.0, 1.0))
    spanned = np.bincount(t[at_rim], weights=angles, minlength=n)[at_loop]
    return float((spanned - np.pi).sum()) / (2.0 * np.pi)


#: A loop that winds like a border is one if it is at least this share of the longest such loop
#: of its connected part; shorter ones are holes (on the CGAL terrain the holes that wind the
#: wrong way have 3-7 edges against the border's 432).
BORDER_SHARE = 0.25


def plane_contact(loop_points: np.ndarray, planes: list[tuple[np.ndarray, np.ndarray, float]]) -> str:
    """How the loop ``loop_points`` meets ``planes`` (each a point, a unit normal and the
    distance within which a point is on it; a mirror's, say): ``"all"`` when each of its edges
    lies on one of them (a mirror's seam; with two mirrors it may run along both), ``"edge"``
    when some edge does, else ``""``."""
    if len(loop_points) == 0:
        return ""
    on_edge = edges_on_planes(loop_points, planes)
    return "all" if on_edge.all() else "edge" if on_edge.any() else ""


def edges_on_planes(loop_points: np.ndarray, planes: list[tuple[np.ndarray, np.ndarray, float]]) -> np.ndarray:
    """Per edge of the loop (from point i to the next): whether both its ends lie on one of
    ``planes`` (see :func:`plane_contact`)."""
    out = np.zeros(len(loop_points), dtype=bool)
    for plane in planes:
        on = on_plane(loop_points, plane)
        out |= on & np.roll(on, -1)
    return out


def on_plane(points: np.ndarray, plane: tuple[np.ndarray, np.ndarray, float]) -> np.ndarray:
    """Per point: whether it lies on ``plane`` (a point, a unit normal, a distance)."""
    at, normal, tol = plane
    return np.abs((points - at) @ normal) <= tol


def fan_labels(centre: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The fans round vertices: for corners of faces (corner ``i`` at vertex ``centre[i]``, the
    face's other two corners ``a[i]``, ``b[i]``), a label per corner, shared by the corners of
    the faces round one vertex that edges from it join (a spoke ``(centre, a or b)`` in common)."""
    m = len(centre)
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    base = int(max(centre.max(), a.max(), b.max())) + 1
    spoke = np.unique(np.concatenate([centre * base + a, centre * base + b]), return_inverse=True)[1].ravel()
    corner = np.arange(m)
    return label_components(np.concatenate([corner, corner]), m + spoke, m + int(spoke.max()) + 1)[:m]


def label_components(a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """A label per item 0..n-1: items joined by the pairs (a[i], b[i]) share the smallest id
    among them. Each round hooks the label (the root) of both ends of every pair onto the smaller
    of the two, then pointer jumping follows labels to their roots: a few rounds even on a long
    chain (on the 166k-face range scan 0.02 s, where moving labels one pair at a time took
    0.56 s)."""
    label = np.arange(n)
    while True:
        ends_a, ends_b = label[a], label[b]
        low = np.minimum(ends_a, ends_b)
        new = label.copy()
        np.minimum.at(new, ends_a, low)
        np.minimum.at(new, ends_b, low)
        while True:  # pointer jumping: follow labels to their roots
            jumped = new[new]
            if np.array_equal(jumped, new):
                break
            new = jumped
        if np.array_equal(new, label):
            return label
        label = new


def unique_pairs(pairs: np.ndarray) -> np.ndarray:
    """The distinct rows of ``(k, 2)`` non-negative integer pairs, sorted (as ``np.unique(axis=0)``,
    through one integer key per row, which is several times faster)."""
    p = np.asarray(pairs, dtype=np.int64)
    if len(p) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    base = int(p.max()) + 1
    key = (p[:, 0] * base + p[:, 1])[lex_order(p[:, 0], p[:, 1], base)]
    key = key[np.concatenate([[True], key[1:] != key[:-1]])]
    return np.stack([key // base, key % base], axis=1)


def unique_edges(triangles: np.ndarray) -> np.ndarray:
    """The undirected edges ``(k, 2)`` of ``triangles``, each once, smaller index first."""
    t = np.asarray(triangles, dtype=np.int64)
    return unique_pairs(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1))


#: Up to this bound :func:`lex_order` sorts by radix (numpy's stable sort of 16-bit integers).
RADIX_MAX = 1 << 16


def lex_order(first: np.ndarray, second: np.ndarray | None, bound: int) -> np.ndarray:
    """The stable order of entries by ``first``, then by ``second`` (integers in ``[0, bound)``):
    ``np.argsort(first * bound + second, kind="stable")``. Up to ``RADIX_MAX`` it is a radix sort
    per key, in linear time (400,000 entries below 14,000: a quarter of the time of the int64 sort
    for one key, a third for two)."""
    if bound > RADIX_MAX:
        key = first.astype(np.int64) if second is None else first.astype(np.int64) * bound + second
        return np.argsort(key, kind="stable")
    if second is None:
        return np.argsort(first.astype(np.uint16), kind="stable")
    order = np.argsort(second.astype(np.uint16), kind="stable")
    return order[np.argsort(first.astype(np.uint16)[order], kind="stable")]


def in_sorted(keys: np.ndarray, sorted_keys: np.ndarray) -> np.ndarray:
    """``np.isin(keys, sorted_keys)`` for sorted ``sorted_keys`` (a search, not a sort of both)."""
    if len(sorted_keys) == 0:
        return np.zeros(len(keys), dtype=bool)
    at = np.minimum(np.searchsorted(sorted_keys, keys), len(sorted_keys) - 1)
    return sorted_keys[at] == keys


def unique_ids(ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(ids, return_inverse=True)`` of non-negative integers, the inverse flat. Where
    the ids are many for their range (a patch and the faces round it) they are marked in a mask
    instead of sorted: linear time (for 130,000 ids below 22,000, as a 500-edge hole has: 2 ms
    against np.unique's 15 ms)."""
    flat = np.asarray(ids).ravel()
    if len(flat) == 0:
        return flat.astype(np.int64), np.zeros(0, dtype=np.int64)
    bound = int(flat.max()) + 1
    if 4 * len(flat) < bound:
        unique, inverse = np.unique(flat, return_inverse=True)
        return unique, inverse.ravel()
    seen = np.zeros(bound, dtype=bool)
    seen[flat] = True
    return np.flatnonzero(seen), (np.cumsum(seen) - 1)[flat]


def edge_twins(triangles: np.ndarray, n: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs of half-edges on one undirected edge. Half-edge ``3 t + k`` runs from corner k
    to corner k + 1 of triangle t. Returns ``(h1, h2, keys)``: the paired half-edges and every
    half-edge's undirected key ``min * n + max`` (``n`` by default the largest vertex id + 1),
    sorted."""
    tri = np.asarray(triangles, dtype=np.int64)
    if len(tri) == 0:
        none = np.zeros(0, dtype=np.int64)
        return none, none, none
    a, b = tri.ravel(), tri[:, [1, 2, 0]].ravel()
    n = int(tri.max()) + 1 if n is None else n
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = lex_order(lo, hi, n)
    keys = (lo * n + hi)[order]
    same = np.flatnonzero(keys[1:] == keys[:-1])
    return order[same], order[same + 1], keys


def edge_neighbours(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j) of triangles that share an edge (each pair once per shared edge)."""
    h1, h2, _ = edge_twins(triangles)
    return h1 // 3, h2 // 3


def vertex_neighbours(triangles: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every edge of ``triangles`` in both directions, ``(i, j)``, and the number of neighbours
    of each of the ``n`` vertices (at least 1, as floats: ready to divide sums over ``i`` by)."""
    e = unique_edges(triangles)
    i, j = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
    return i, j, np.maximum(np.bincount(i, minlength=n), 1).astype(np.float64)


def ranges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Concatenation of ``arange(s, e)`` for each pair, vectorised."""
    lens = ends - starts
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    offsets = np.repeat(starts - np.concatenate([[0], np.cumsum(lens)[:-1]]), lens)
    return np.arange(total) + offsets


def vertex_faces(triangles: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The faces at each of the ``n`` vertices, from one sort of the corners: ``(ptr, faces)``
    with the faces at vertex ``v`` in ``faces[ptr[v]:ptr[v + 1]]`` (see :func:`faces_at`)."""
    corners = np.asarray(triangles, dtype=np.int64).ravel()
    by_vertex = lex_order(corners, None, n)
    ptr = np.concatenate([[0], np.cumsum(np.bincount(corners, minlength=n))]).astype(np.int64)
    return ptr, by_vertex // 3


def faces_at(ptr: np.ndarray, faces: np.ndarray, vertex_ids: np.ndarray) -> np.ndarray:
    """The sorted faces with a corner on any of ``vertex_ids`` (``ptr, faces``: :func:`vertex_faces`)."""
    ids = np.asarray(vertex_ids, dtype=np.int64)
    return np.unique(faces[ranges(ptr[ids], ptr[ids + 1])])


def vertex_components(triangles: np.ndarray, n: int) -> np.ndarray:
    """A label per vertex: vertices joined by triangle edges share the smallest id among them."""
    tri = np.asarray(triangles, dtype=np.int64)
    a = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    b = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    return label_components(a, b, n)


def outer_borders(vertices: np.ndarray, triangles: np.ndarray, loops: list[np.ndarray],
                  all_loops: list[np.ndarray] | Callable[[], list[np.ndarray]] | None = None,
                  faces_by_vertex: tuple[np.ndarray, np.ndarray] | None = None) -> list[bool]:
    """Which of ``loops`` are outer borders of open sheets: of the loops that
    :func:`is_outer_border` flags, in each connected part of the mesh the longest and those at
    least ``BORDER_SHARE`` as long (a border pinched into pieces, two sheets meeting at a
    vertex). A sheet has one outer border; a small hole whose rim faces are flipped or folded
    (scan noise) can wind the wrong way too, and is a hole all the same.

    The longest is sought among every boundary loop of the mesh, ``all_loops`` (or a function
    that gives them, asked only if needed; traced here if ``None``), not among ``loops`` alone:
    a small hole asked for on its own (the one hole selected in Blender) is no border for being
    the only loop asked for. ``faces_by_vertex``: :func:`vertex_faces` of ``triangles``, if the
    caller has it."""
    v = np.asarray(vertices, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    # the faces at each vertex, sorted once (a test per loop over all faces would cost loops x faces)
    ptr, faces = vertex_faces(tri, len(v)) if faces_by_vertex is None else faces_by_vertex

    def flag(loop: np.ndarray) -> bool:
        return len(loop) >= 3 and is_outer_border(v, tri, loop, faces_at(ptr, faces, loop))

    def length(loop: np.ndarray) -> float:
        p = v[loop]
        return float(np.linalg.norm(successors(p) - p, axis=1).sum())

    flagged = [flag(loop) for loop in loops]
    if not any(flagged):
        return flagged
    lengths = [length(loop) for loop in loops]
    # the mesh's other loops: those not made of the loops asked for (which may be one of them,
    # or pieces of one split at coincident points; a loop that only touches one at a pinched
    # vertex is another). Only one longer than every flagged loop asked for over BORDER_SHARE
    # can change a decision.
    asked = np.zeros(len(v), dtype=bool)
    for loop in loops:
        asked[loop] = True
    reach = min(lg for lg, f in zip(lengths, flagged, strict=True) if f) / BORDER_SHARE
    found = trace_loops(tri) if all_loops is None else all_loops() if callable(all_loops) else all_loops
    others = [(lp, lg) for lp in found if len(lp) >= 3 and not asked[lp].all()
              for lg in [length(lp)] if lg > reach and flag(lp)]
    if sum(flagged) == 1 and not others:
        return flagged
    label = vertex_components(triangles, len(v))
    longest: dict[int, float] = {}
    for loop, lg in [*((lp, lg) for lp, lg, f in zip(loops, lengths, flagged, strict=True) if f), *others]:
        part = int(label[loop[0]])
        longest[part] = max(longest.get(part, 0.0), lg)
    return [flagged[k] and lengths[k] >= BORDER_SHARE * longest[int(label[loop[0]])]
            for k, loop in enumerate(loops)]


def points_inside(points: np.ndarray, polygon: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
    """Whether each 2D point lies inside the closed polygon (crossing number; in blocks of
    points, so that a block's points x edges stay under ``chunk``)."""
    a, b = polygon, successors(polygon)
    step = max(1, chunk // max(len(polygon), 1))
    inside = np.zeros(len(points), dtype=bool)
    for start in range(0, len(points), step):
        px, py = points[start:start + step, 0:1], points[start:start + step, 1:2]
        straddles = (a[None, :, 1] > py) != (b[None, :, 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[None, :, 0] + (py - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
        inside[start:start + step] = (np.count_nonzero(straddles & (px < x_cross), axis=1) % 2) == 1
    return inside


def islands(vertices: np.ndarray, triangles: np.ndarray, loops: list[np.ndarray], border: list[bool]) -> dict[int, int]:
    """Outer borders that ring an island: a separate connected piece of surface that lies inside
    a hole (a scan leaves such bits of stray surface behind).

    Returns ``{k: j}`` for each loop ``k`` flagged in ``border`` whose connected part is not that
    of a hole ``j`` (a loop not flagged) and whose every vertex, seen along the normal of ``j``'s
    rim (its vector area), falls inside ``j``'s rim polygon, no farther from the rim's centre than
    the rim's radius. Of several such holes the smallest wins.
    """
    ks = [k for k, b in enumerate(border) if b and len(loops[k])]
    holes = [j for j, b in enumerate(border) if not b and len(loops[j]) >= 3]
    if not ks or not holes:
        return {}
    v = np.asarray(vertices, dtype=np.float64)
    centres = np.array([v[loops[j]].mean(axis=0) for j in holes])
    radii = np.array([np.linalg.norm(v[loops[j]] - c, axis=1).max() for j, c in zip(holes, centres, strict=True)])
    by_size = np.argsort(radii, kind="stable")
    label: np.ndarray | None = None  # (only needed when a loop lies within some hole's reach)
    found: dict[int, int] = {}
    for k in ks:
        ring = v[loops[k]]
        lo, hi = ring.min(axis=0), ring.max(axis=0)
        # the holes whose rim's radius round its centre reaches every point of the loop, smallest
        # first (their boxes first: most loops are nowhere near most holes)
        boxed = by_size[np.all((lo >= centres[by_size] - radii[by_size, None])
                               & (hi <= centres[by_size] + radii[by_size, None]), axis=1)]
        for h in boxed.tolist():
            if np.linalg.norm(ring - centres[h], axis=1).max() > radii[h]:
                continue
            j = holes[h]
            if label is None:
                label = vertex_components(triangles, len(v))
            if label[loops[j][0]] == label[loops[k][0]]:
                continue
            rim = v[loops[j]]
            area = loop_vector_area(rim)
            if not np.all(np.isfinite(area)) or np.linalg.norm(area) == 0.0:
                continue
            axes = plane_basis(area)
            if np.all(points_inside((ring - centres[h]) @ axes.T, (rim - centres[h]) @ axes.T)):
                found[k] = j
                break
    return found
