"""Rims that pass twice through one point: pinches.

A scan's processing or an export often leaves a hole whose rim runs through one point twice, over
two vertices at the same position (a pinched vertex split in two) or merely near each other. No
frame shows such a rim as a simple polygon, and no front can pass between the two. So the rim is
split there into loops that pass once (:func:`split_at_coincident`), each filled on its own: a
coincident pair is merged afterwards where that leaves a clean mesh (:func:`list_welds`), the gap
of a near pair is closed by a sliver triangle on each side.
"""

from __future__ import annotations

import numpy as np

from .intersect import intersecting_pairs
from .loops import label_components, nonmanifold_edges, ranges
from .report import HoleReport
from .surroundings import Mesh, edge_folds
from .vectors import predecessors, successors

#: Two rim vertices at least three rim edges apart both ways and nearer to each other than this
#: share of the shortest rim edge at either are taken for one point: a pinch whose two vertices
#: were not welded exactly (duplicates a scan's processing or an export nudged apart). The front
#: cannot pass between them (their gap is a sliver whatever fills it), and a rim that crosses
#: itself there flattens in no frame.
PINCH_GAP = 0.1


def near_pairs(p: np.ndarray, edge: np.ndarray) -> list[tuple[int, int]]:
    """Positions ``(i, j)``, ``i < j``, of the rim points ``p`` nearer to each other than
    ``PINCH_GAP`` times the shortest rim edge at either (``edge[k]`` runs from point k to the
    next), but not at the same place (those are coincident).

    A short rim compares all pairs. A long one groups its points by reach, each group within a
    factor of two: a group's points look for partners among the points of at least their reach,
    hashed into cells the size of the group's largest reach, in their own cell and the 26
    around it. A hashed point has rim edges over five cells long, so a cell holds about one
    point per pass of the rim through it: the work is linear in the points whatever the rim's
    shape (a straight stretch, one long edge)."""
    m = len(p)
    local = np.minimum(edge, predecessors(edge))
    reach = PINCH_GAP * local
    if m <= NEAR_PAIRS_BRUTE:
        gap = np.linalg.norm(p[:, None] - p[None], axis=2)
        i, j = np.nonzero(np.triu((gap < np.minimum(reach[:, None], reach[None])) & (gap > 0.0), 1))
        return list(zip(i.tolist(), j.tolist(), strict=True))
    if not np.any(reach > 0.0):
        return []  # (a point with no reach, at a zero-length edge, is near nothing)
    offsets = np.array([(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)], dtype=np.int64)
    mix = np.array([73856093, 19349663, 83492791], dtype=np.int64)
    low = p.min(axis=0)
    positive = np.flatnonzero(reach > 0.0)
    level = np.floor(np.log2(reach[positive] / reach[positive].min())).astype(np.int64)
    found: set[tuple[int, int]] = set()
    for k in np.unique(level).tolist():
        asking = positive[level == k]
        cell = float(reach[asking].max())
        hashed = np.flatnonzero(reach >= reach[asking].min())
        # (a hash of the cell: a collision only adds a candidate)
        key = (np.floor((p[hashed] - low) / cell).astype(np.int64) * mix).sum(axis=1)
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        for start in range(0, len(asking), 8192):  # (in blocks: 27 cells per point)
            block = asking[start:start + 8192]
            cells = np.floor((p[block] - low) / cell).astype(np.int64)
            want = ((cells[:, None, :] + offsets[None]) * mix).sum(axis=2).ravel()
            lo = np.searchsorted(sorted_key, want, side="left")
            counts = np.searchsorted(sorted_key, want, side="right") - lo
            rows = np.repeat(np.arange(len(want)) // len(offsets), counts)
            at = ranges(lo, lo + counts)
            i, j = block[rows], hashed[order[at]]
            gap = np.linalg.norm(p[i] - p[j], axis=1)
            near = (gap < np.minimum(reach[i], reach[j])) & (gap > 0.0)
            found.update(zip(np.minimum(i, j)[near].tolist(), np.maximum(i, j)[near].tolist(), strict=True))
    return sorted(found)


#: Rims of up to this many points are searched for near pairs by comparing every pair.
NEAR_PAIRS_BRUTE = 96


def split_at_coincident(mesh: Mesh, loop: np.ndarray,
                         ) -> tuple[list[tuple[np.ndarray, str]], list[tuple[int, int]],
                                    dict[int, tuple[np.ndarray, np.ndarray]]]:
    """Split a loop that passes twice through one position (two unwelded vertices, a pinch the
    topology does not show) into loops that pass once, with a note naming the pair.

    Each part closes over the coincident pair: the patch's border there runs to the first of the
    two vertices where the mesh has the second, a seam of zero width until the two are merged
    (see ``FillOptions.weld_pinches``). Loops at non-manifold edges (possibly open chains) are
    left whole: they fail with that reason. Two vertices merely near each other (``PINCH_GAP``)
    split the loop the same way, but their seam has a width, so each part also gets the sliver
    triangle that closes its side of it: (second, the vertex before it, first) for the part
    that starts at the first, (first, the vertex before it, second) for the other; the two share
    the edge between the pair, so the mesh is closed there and nothing moves. Returns the parts,
    the pairs of distinct vertices at exactly the same position that the parts close over, and
    for each part with slivers (by its index among the parts) the slivers (``(k, 3)`` vertex
    ids) and the border the part's patch closes with them (the part with the pair's other vertex
    where its sliver sits): the loop its report gives.
    """
    whole: tuple[list[tuple[np.ndarray, str]], list[tuple[int, int]], dict[int, tuple[np.ndarray, np.ndarray]]] = (
        [(loop, "")], [], {})
    p = mesh.v[loop]
    if len(loop) < 4 or not np.all(np.isfinite(p)) or mesh.nonmanifold_vertices.intersection(loop.tolist()):
        return whole
    edge = np.linalg.norm(successors(p) - p, axis=1)
    scale = float(edge.mean())
    if scale == 0.0 or np.any(edge <= 1e-9 * scale):
        return whole
    keys = [tuple(k) for k in np.round(p / (1e-7 * scale)).astype(np.int64).tolist()]
    zipped, seam_pairs, seams = zip_seams(loop, keys, mesh.v[loop])
    if seam_pairs and (len(zipped) < 3 or len(split_at_coincident(mesh, zipped)[0]) == 1):
        # (a zipped loop that would still split, at a pinch elsewhere, is split as it is: which
        # part a seam's welds belong to is then no longer clear)
        # (what became of the seam, core.api says: ZIPPED and the rest)
        edges = f"{len(seam_pairs)} edge{'s' if len(seam_pairs) > 1 else ''}"
        note = (f"an unmerged seam of {edges} runs out of the hole" if seams == 1
                else f"{seams} unmerged seams ({edges}) run out of the hole")
        if len(zipped) < 3:
            note = f"the loop is an unmerged seam (a slit of {len(loop) // 2} edges)"
        return [(zipped, note)], seam_pairs, {}
    if len(loop) < 6:  # (a slit of two edges zips above; no pair is three rim edges apart both ways)
        return whole
    # one label per place: the coincident points share their rounded position, near ones join
    places = np.unique(np.array(keys, dtype=np.int64).reshape(len(loop), -1), axis=0, return_inverse=True)[1].ravel()
    near = [(i, j) for i, j in near_pairs(p, edge)
            if 3 <= j - i <= len(loop) - 3 and int(loop[j]) not in mesh.t[mesh.faces_of(loop[[i]])]]
    if near:
        ends = np.array(near)
        parted = _split_at_places(mesh, loop, keys, scale,
                                  label_components(places[ends[:, 0]], places[ends[:, 1]], len(loop))[places])
        if parted is not None:
            return parted
    # (near pairs that cannot all be split apart: at least the coincident ones)
    return _split_at_places(mesh, loop, keys, scale, places) or whole


def zip_seams(loop: np.ndarray, keys: list[tuple[int, ...]], points: np.ndarray,
              ) -> tuple[np.ndarray, list[tuple[int, int]], int]:
    """A rim that runs out along an unmerged seam and back over the twins of the same points
    (..., a, tip, a', ...: ``a`` and ``a'`` distinct vertices at exactly one position, ``points``,
    which ``keys`` rounds): the seam is a slit of no width, which no patch can fill and a merge
    closes. Zip it from its tip: drop the tip and ``a'``, pair ``a'`` with ``a`` for welding, and
    go on while the next twins meet (a seam of k edges, k pairs). A loop that is nothing but
    such seams (a slit, straight or branching) zips down to two points. Returns the zipped loop,
    the pairs and how many seams they zip (``loop``, none and 0 if there is no such seam)."""
    m = len(loop)
    ids = loop.tolist()
    # start where no seam can straddle the start: at a point whose position is its own and whose
    # neighbours are no twins (not a seam's tip)
    count: dict[tuple[int, ...], int] = {}
    for k in keys:
        count[k] = count.get(k, 0) + 1
    if all(c == 1 for c in count.values()):
        return loop, [], 0
    start = next((i for i in range(m) if count[keys[i]] == 1 and keys[i - 1] != keys[(i + 1) % m]), None)
    if start is None:
        # a loop that may be nothing but a seam (a slit: out from one tip along the seam to the
        # other and back over the twins; or a branching one, round a tree of cuts): zipped from
        # a tip it comes down to one edge, which the merge closes (no patch needed); kept only
        # if it does
        tip = next((i for i in range(m) if count[keys[i]] == 1 and keys[i - 1] == keys[(i + 1) % m]), None)
        if tip is None:
            return loop, [], 0
        # (from the point after it, so that the tip comes last: every seam zips but the tip's own,
        # which straddles the start; a hole with a seam out of every rim point keeps points of
        # its own after this pass, and the second zips the tip's seam from one of them)
        start = (tip + 1) % m
        second = True
    else:
        second = False
    kept: list[int] = []  # positions of loop
    pairs: list[tuple[int, int]] = []
    seams, survivor = 0, -1
    for i in [(start + j) % m for j in range(m)]:
        if (len(kept) >= 2 and keys[kept[-2]] == keys[i] and ids[kept[-2]] != ids[i]
                and np.array_equal(points[kept[-2]], points[i])):
            tip = kept.pop()
            seams += tip != survivor  # (a tip that no zip left behind starts a seam of its own)
            survivor = kept[-1]
            pairs.append((ids[i], ids[survivor]))
            continue
        kept.append(i)
    if not pairs:
        return loop, [], 0
    order = sorted(kept)  # (the loop's own order, from its own start)
    if second and len(order) >= 3:
        again, more, more_seams = zip_seams(loop[np.array(order)], [keys[i] for i in order], points[np.array(order)])
        if not more:
            return loop, [], 0  # (the tip's seam would stay: no zip is better than half of one)
        return again, pairs + more, seams + more_seams
    return loop[np.array(order)], pairs, seams


def sliver_fold(mesh: Mesh, ids: np.ndarray) -> float:
    """How far the sliver ``ids`` folds back over the old faces across its edges: the largest
    :func:`edge_folds` cosine (1 folded flat onto one, -1 a flat continuation; -1 with none).
    The test for crossing faces misses such a fold: it tests two faces that share an edge only
    when they lie in one plane."""
    faces = mesh.t[mesh.faces_of(ids)]
    folds = edge_folds(mesh.v, np.repeat(ids[None], len(faces), axis=0), faces)
    return float(folds.max()) if len(folds) else -1.0


#: A sliver closing the gap of a near-coincident pinch that folds back over an old face across
#: its edge further than this (:func:`sliver_fold`; 0.9: the two meet at under about 25
#: degrees) lies over it: that way of closing the gap is not taken, and a part with no other
#: fails. (Where the pair's offset is noise, the slivers of both ways stand at any angle to the
#: faces beside them: a tighter bound would fail many such pinches whose slivers, a few percent
#: of an edge wide, harm nothing.)
SLIVER_FOLD = 0.9


def _split_at_places(mesh: Mesh, loop: np.ndarray, keys: list[tuple[int, ...]], scale: float, label: np.ndarray,
                     ) -> tuple[list[tuple[np.ndarray, str]], list[tuple[int, int]],
                                dict[int, tuple[np.ndarray, np.ndarray]]] | None:
    """The work of :func:`split_at_coincident`: split ``loop`` where positions share a
    ``label`` (``keys`` tells coincident ones from near ones); None if it cannot be split so."""
    pairs: list[tuple[int, int]] = []
    # per near pair and part: the sliver (loop positions) and the two positions in a row that
    # the part's border runs along beside it
    slivers: list[tuple[tuple[int, int, int], tuple[int, int], str]] = []

    def clear(tri: tuple[int, int, int]) -> tuple[bool, float]:
        """Whether a sliver crosses none of the old faces at its corners and does not fold back
        over one (the wrong one of a part's two lies over the face beside it), and how far it
        turns from them (the less it folds, the larger: the negated :func:`sliver_fold`)."""
        ids = loop[list(tri)]
        tris = np.vstack([ids[None], mesh.t[mesh.faces_of(ids)]])
        used, local = np.unique(tris, return_inverse=True)
        fold = sliver_fold(mesh, ids)
        crossing = intersecting_pairs(mesh.v[used], local.reshape(-1, 3), np.array([0]))
        return fold < SLIVER_FOLD and len(crossing) == 0, -fold

    def closing(options: list[tuple[tuple[int, int, int], tuple[int, int]]]) -> int:
        """Which of a part's two ways to close its gap to take: the one whose sliver is clear of
        the faces around it, of two or none the one that turns less from them (with none the
        part fails, see :func:`core.api._closed_seams`)."""
        return int(clear(options[1][0]) > clear(options[0][0]))

    def split(idx: np.ndarray) -> list[tuple[np.ndarray, str]] | None:
        """Parts of the loop positions ``idx``; None if a pair cannot be split apart (a slit
        two or fewer edges deep): then :func:`split_at_coincident` tries the coincident pairs
        alone, or leaves the loop whole to fail with its reason."""
        seen: dict[int, int] = {}
        m = len(idx)
        for jj, pos in enumerate(idx.tolist()):
            ii = seen.setdefault(int(label[pos]), jj)
            if ii == jj:
                continue
            if not 3 <= jj - ii <= m - 3:
                return None
            va, vb = int(loop[idx[ii]]), int(loop[pos])
            one, two = idx[ii:jj].copy(), np.concatenate([idx[jj:], idx[:ii]])
            if keys[idx[ii]] != keys[pos]:
                gap = float(np.linalg.norm(mesh.v[va] - mesh.v[vb]) / scale)
                note = (f"split at near-coincident vertices {va} and {vb} ({gap:.1%} of a rim edge apart; "
                        "a sliver triangle closes the gap)")
                a, b = int(idx[ii]), pos
                u, y, x, w = int(idx[jj - 1]), int(idx[ii + 1]), int(idx[ii - 1]), int(idx[(jj + 1) % m])
                # the first part runs a, y, ..., u and closes from u to a where the mesh has b
                # (or runs b, y, ..., u, closing to the mesh's u -> b, its gap at y); the second
                # likewise from b or a to x
                first_ways = [((b, u, a), (u, a)), ((y, a, b), (b, y))]
                second_ways = [((a, x, b), (x, b)), ((w, b, a), (a, w))]
                k1, k2 = closing(first_ways), closing(second_ways)
                if k1:
                    one[0] = b
                if k2:
                    two[0] = a
                slivers.extend([(*first_ways[k1], note), (*second_ways[k2], note)])
            else:
                note = (f"split at coincident vertices {va} and {vb}" if va != vb
                        else f"split at coincident vertices: the rim passes vertex {va} twice")
                if va != vb and np.array_equal(mesh.v[va], mesh.v[vb]):
                    pairs.append((va, vb))
            first, second = split(one), split(two)
            if first is None or second is None:
                return None
            return [(part, part_note or note) for part, part_note in first + second]
        return [(idx, "")]

    parts = split(np.arange(len(loop)))
    if parts is None:
        return None
    if len(parts) == 1:
        return [(loop, "")], [], {}
    # each sliver goes with the part whose border runs beside it
    runs = {(int(idx[k - 1]), int(idx[k])): n for n, (idx, _) in enumerate(parts) for k in range(len(idx))}
    seams: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    notes: dict[int, list[str]] = {}
    for tri, beside, note in slivers:
        n = runs.get(beside)
        if n is None:
            return None  # (split again right there: no part runs beside it)
        tris, border = seams.get(n, (np.zeros((0, 3), dtype=np.int64), parts[n][0]))
        # the part's border runs through the sliver's third corner between the two beside it
        at = int(np.flatnonzero(border == beside[1])[0])
        third = next(q for q in tri if q not in beside)
        seams[n] = (np.vstack([tris, loop[list(tri)]]), np.insert(border, at, third))
        notes.setdefault(n, []).append(note)
    for n, said in notes.items():  # (every gap the part closes, and a coincident pair it splits at)
        own = [parts[n][1]] if parts[n][1] and "near-coincident" not in parts[n][1] else []
        parts[n] = (parts[n][0], "; ".join(dict.fromkeys(own + said)))
    return ([(loop[idx], note) for idx, note in parts], pairs,
            {n: (tris, loop[border]) for n, (tris, border) in seams.items()})


def weld_is_clean(mesh: Mesh, pairs: list[tuple[int, int]], patches: np.ndarray) -> bool:
    """Whether merging every pair (each into its group's smallest vertex) leaves the faces around
    them (old ones and the triangles of the ``patches``, stacked) clean: no face with a repeated
    vertex, no two faces on the same three vertices (Blender's merge would delete one), no
    half-edge twice and no edge with more than two faces."""
    ids = np.unique(np.array(pairs, dtype=np.int64))
    local = np.searchsorted(ids, np.array(pairs, dtype=np.int64))
    target = ids[label_components(local[:, 0], local[:, 1], len(ids))]
    around = [mesh.t[mesh.faces_of(ids)], patches[np.isin(patches, ids).any(axis=1)]]
    tris = np.vstack(around)
    moved = np.isin(tris, ids)
    tris[moved] = target[np.searchsorted(ids, tris[moved])]
    if np.any((tris[:, 0] == tris[:, 1]) | (tris[:, 1] == tris[:, 2]) | (tris[:, 2] == tris[:, 0])):
        return False
    if len(np.unique(np.sort(tris, axis=1), axis=0)) < len(tris):
        return False
    return len(nonmanifold_edges(tris)) == 0


def list_welds(mesh: Mesh, pinches: list[tuple[list[int], list[tuple[int, int]]]], hole_loops: list[np.ndarray],
                patch_of: dict[int, np.ndarray], reports: list[HoleReport]) -> None:
    """Put each pinched pair a filled part closes over into that part's report (``welds``),
    for every group of coincident vertices whose merge leaves a clean mesh around it. A pair no
    part's loop holds is one further along a zipped seam (:func:`zip_seams`): the loop's filled
    parts report it."""
    wanted: list[tuple[tuple[int, int], list[int]]] = []
    for part_ids, pair_list in pinches:
        filled_parts = [k for k in part_ids if k in patch_of]
        for pair in pair_list:
            users = [k for k in filled_parts if np.isin(hole_loops[k], pair).any()]
            if not any(np.isin(hole_loops[k], pair).any() for k in part_ids):
                users = filled_parts
            if users:
                wanted.append((pair, users))
    if not wanted:
        return
    ids, local = np.unique(np.array([pair for pair, _ in wanted], dtype=np.int64), return_inverse=True)
    ends = local.reshape(-1, 2)
    group = label_components(ends[:, 0], ends[:, 1], len(ids))[ends[:, 0]]  # a label per pair
    patches = np.vstack(list(patch_of.values()))
    for g in np.unique(group).tolist():
        members = [wanted[i] for i in np.flatnonzero(group == g).tolist()]
        if weld_is_clean(mesh, [pair for pair, _ in members], patches):
            for pair, users in members:
                for k in users:
                    reports[k].welds.append([max(pair), min(pair)])
