"""What a fill must never do to a mesh, as checks that return a list of problems (numpy only).

``check_fill(v, f, result)`` runs them all on the input and a :class:`core.FillResult`:

- every hole is filled, skipped or failed, and a hole that was not filled has a reason; a reason
  starting with "numerical failure" is a bug (an exception escaped the engine's own checks), and
  so is a reason with no code (``core.report.REASON_CODES``);
- with traced loops, the reported loops cover every boundary half-edge of the input once;
- a filled hole's patch uses only its own rim vertices and new vertices of its own, and its border
  is exactly its rim, wound against the rim's half-edges;
- new vertices are finite, new triangles index valid vertices and are not degenerate in index;
- no edge gets a third face and no directed half-edge a second use from the new triangles (the
  input's own non-manifold edges are not counted against the engine);
- no new triangle intersects another triangle of the mesh (old or new): see
  :func:`intersecting_pairs`.

``check_unchanged`` compares the input arrays with copies taken before the fill.

The mesh is checked as the engine saw it: the faces it took as turned over (``result.turned``:
every face wound against most of its part, :func:`core.loops.wound_against`, and islands wound
against the surface round their hole) turned; their own winding is the input's, which
``check_unchanged`` holds to. The patch of a hole whose rim faces are mostly such faces is wound
as they are (its report says ``core.api.NOTE_TURNED_ROUND``): it is checked turned back.
"""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np

from core.api import NOTE_TURNED_ROUND
from core.intersect import intersecting_pairs
from core.loops import wound_against
from core.report import weld_pairs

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


def check_reports(f: np.ndarray, result, traced: bool, v: np.ndarray | None = None) -> list[str]:
    out = []
    for h in result.holes:
        if h.status not in STATUSES:
            out.append(f"hole {h.index}: unknown status {h.status!r}")
        if h.status != "filled" and not h.reason.strip():
            out.append(f"hole {h.index}: {h.status} without a reason")
        if h.code == "other":
            out.append(f"hole {h.index}: {h.status} with a reason that has no code (core.report.REASON_CODES): {h.reason}")
        if h.reason.startswith("numerical failure"):
            out.append(f"hole {h.index}: {h.reason}")
        if h.status != "filled" and (h.new_vertices or h.triangles or h.lattice_triangles or h.welds
                                     or h.min_angle_deg is not None or h.mean_skewness is not None):
            out.append(f"hole {h.index}: {h.status} but its report still has a patch's figures")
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
            if v is not None and ("split at coincident vertices" in h.reason or "unmerged seam" in h.reason):
                # the engine split the loop at unwelded vertices sharing a position: a part may
                # step from a vertex to the twin of the boundary's next vertex
                size = float(np.ptp(v[loop], axis=0).max()) or 1.0
                for k in np.flatnonzero(~on).tolist():
                    a, b = int(loop[k]), int(loop[(k + 1) % len(loop)])
                    ends = boundary[boundary // n == a] % n
                    twins = ends[np.linalg.norm(v[ends] - v[b], axis=1) <= 1e-6 * size]
                    starts = boundary[boundary % n == b] // n  # (or from the twin of a: a zipped seam)
                    twins_a = starts[np.linalg.norm(v[starts] - v[a], axis=1) <= 1e-6 * size]
                    if len(twins):
                        pairs[k] = a * n + int(twins[0])
                        on[k] = True
                    elif len(twins_a) and "unmerged seam" in h.reason:
                        pairs[k] = int(twins_a[0]) * n + b
                        on[k] = True
            chord = np.zeros(len(loop), dtype=bool)
            if "split at near-coincident vertices" in h.reason:
                # a part closes the gap between two vertices near each other with a sliver, so its
                # border steps once straight from one to the other
                named = {tuple(sorted(map(int, m))) for m in re.findall(r"near-coincident vertices (\d+) and (\d+)", h.reason)}
                chord = np.array([tuple(sorted((int(a), int(b)))) in named
                                  for a, b in zip(loop.tolist(), np.roll(loop, -1).tolist(), strict=True)])
                on |= chord
            if not on[:-1].all():
                out.append(f"hole {h.index}: loop steps along edges that are not boundary half-edges")
            if not on[-1] and h.status == "filled":
                out.append(f"hole {h.index}: an open boundary chain was filled")
            if len(np.unique(loop)) != len(loop):
                out.append(f"hole {h.index}: the traced loop visits a vertex twice")
            walked.append(pairs[:-1][~chord[:-1]])
            covered.append(pairs[on & ~chord])
        if walked:
            w, wc = np.unique(np.concatenate(walked), return_counts=True)
            too_often = wc > multiplicity[np.searchsorted(boundary, w).clip(0, len(boundary) - 1)]
            if np.any(too_often):
                out.append(f"{int(too_often.sum())} boundary half-edges are walked by more than one loop")
        # (the half-edges of a zipped seam, see core.pinches.zip_seams, are in no loop: the
        # welds close them, each meeting its twin's the other way round)
        alias = {int(a): int(b) for a, b in np.asarray(result.welds, dtype=np.int64).reshape(-1, 2).tolist()}
        if alias:
            ends = np.vectorize(lambda x: alias.get(int(x), int(x)), otypes=[np.int64])
            welded = ends(boundary // n) * n + ends(boundary % n)
            closed = np.isin((welded % n) * n + welded // n, welded)
            covered.append(boundary[closed])
        open_seams = [h for h in result.holes if "the seam stays open" in h.reason]
        if v is not None and open_seams:
            # (a zipped seam whose twins were not merged: a slit of no width, each half-edge
            # running back along a twin of the other, left open as it came; only the slit
            # half-edges reached from the hole's own rim points)
            rounded = np.round(v / (1e-9 * (float(np.ptp(v, axis=0).max()) or 1.0))).astype(np.int64)
            place = np.unique(rounded, axis=0, return_inverse=True)[1].ravel()
            a, b = place[boundary // n], place[boundary % n]
            m = int(place.max()) + 1
            slit = np.flatnonzero(np.isin(b * m + a, a * m + b) & (a != b))
            reached = set(place[np.concatenate([np.asarray(h.loop, dtype=np.int64) for h in open_seams])].tolist())
            taken = np.zeros(len(slit), dtype=bool)
            grown = True
            while grown:
                new = ~taken & (np.isin(a[slit], list(reached)) | np.isin(b[slit], list(reached)))
                grown = bool(new.any())
                taken |= new
                reached |= set(a[slit][new].tolist()) | set(b[slit][new].tolist())
            covered.append(boundary[slit[taken]])
        if not np.isin(boundary, np.concatenate(covered) if covered else []).all():
            out.append("some boundary half-edges are in no reported loop")
    return out


def _zipped_slits(result) -> list[str]:
    """The holes filled with no triangles (slits zipped by their welds alone): merged, each rim
    half-edge must meet its reverse."""
    out = []
    joined = {k for h in result.holes for k in h.islands}  # (an island's loop: its patch is another hole's)
    for h in result.holes:
        if h.status != "filled" or h.triangles or h.index in joined:
            continue
        merge = {int(a): int(b) for a, b in weld_pairs([h]).tolist()}  # (a group merged into its smallest)
        ring = [merge.get(int(x), int(x)) for x in h.loop]
        steps = {(a, b) for a, b in zip(ring, ring[1:] + ring[:1], strict=True)}
        if not h.welds or any((b, a) not in steps for a, b in steps):
            out.append(f"hole {h.index} is filled with no triangles, but its welds do not close its loop")
    return out


def check_patches(v: np.ndarray, f: np.ndarray, result) -> list[str]:
    out = []
    n = len(v)
    nv = np.asarray(result.vertices)
    nt = np.asarray(result.triangles)
    if nv.shape != (len(nv), 3) or nt.shape != (len(nt), 3):
        return [f"bad result shapes {nv.shape}, {nt.shape}"]
    if len(nt) == 0:
        return out + _zipped_slits(result)
    if not np.all(np.isfinite(nv)):
        out.append(f"{int((~np.isfinite(nv).all(axis=1)).sum())} new vertices are NaN or infinite")
    if nt.min() < 0 or nt.max() >= n + len(nv):
        return out + ["new triangles index vertices that do not exist"]
    if np.any((nt[:, 0] == nt[:, 1]) | (nt[:, 1] == nt[:, 2]) | (nt[:, 2] == nt[:, 0])):
        out.append("a new triangle repeats a vertex")
    if len(result.triangle_hole) != len(nt) or len(result.vertex_hole) != len(nv):
        return out + ["triangle_hole / vertex_hole lengths do not match"]
    m = n + len(nv)
    joined = {k for h in result.holes for k in h.islands}  # island loops another hole's patch closes
    for h in result.holes:
        tris = nt[result.triangle_hole == h.index]
        if h.status != "filled":
            if len(tris):
                out.append(f"hole {h.index} is {h.status} but has {len(tris)} triangles")
            continue
        if len(tris) != h.triangles:
            out.append(f"hole {h.index}: report says {h.triangles} triangles, result has {len(tris)}")
        if h.index in joined:
            continue  # its border is checked with the patch that joins it
        if not len(tris):
            continue  # (a slit zipped by its welds alone: _zipped_slits)
        # a patch that joins an island inside the hole is bounded by the island's loop too
        rings = [np.asarray(h.loop)] + [np.asarray(result.holes[k].loop) for k in h.islands]
        loop = np.concatenate(rings)
        own_new = n + np.flatnonzero(result.vertex_hole == h.index)
        used = np.unique(tris)
        stray = np.setdiff1d(used, np.concatenate([loop, own_new]))
        if len(stray):
            out.append(f"hole {h.index}: the patch uses vertices {stray[:5].tolist()} that are neither its rim nor its own")
        he = halfedges(tris)
        key = he[:, 0] * m + he[:, 1]
        border = np.sort(key[~np.isin(key, he[:, 1] * m + he[:, 0])])
        rim = np.sort(np.concatenate([np.roll(r, -1) * m + r for r in rings]))  # against the rim's half-edges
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
    return out + _zipped_slits(result)


# --------------------------------------------------------------------------- intersections
# (the engine's own test, core.intersect, which came from here)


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


#: a new triangle whose normal turns from an old face's across their shared rim edge by more
#: than about 160 degrees (the two meet at a dihedral angle under about 18 degrees) lies folded
#: back over it, which a test for crossing faces that share an edge sees only when the two lie
#: in one plane; unless the surface at the hole's rim has a crease at least twice that sharp
#: itself (messy input, which the engine's own fold test allows for in the same way)
FOLD_COS = -0.95


def _normals(p: np.ndarray, t: np.ndarray) -> np.ndarray:
    c = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    return c / np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-300)


def _across(halfedges_a: np.ndarray, halfedges_b: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (row in a, row in b) of half-edges that run against each other."""
    key_b = halfedges_b[:, 0] * m + halfedges_b[:, 1]
    order = np.argsort(key_b)
    want = halfedges_a[:, 1] * m + halfedges_a[:, 0]
    at = np.clip(np.searchsorted(key_b[order], want), 0, len(order) - 1)
    hit = key_b[order[at]] == want
    return np.flatnonzero(hit), order[at[hit]]


def check_folds(v: np.ndarray, f: np.ndarray, result) -> list[str]:
    nt = np.asarray(result.triangles)
    if len(nt) == 0 or len(f) == 0 or not np.all(np.isfinite(result.vertices)):
        return []
    points = np.vstack([v, result.vertices])
    m = len(points)
    ia, ib = _across(halfedges(nt), halfedges(f), m)
    a, b = nt[ia % len(nt)], f[ib % len(f)]
    cos = np.einsum("ij,ij->i", _normals(points, a), _normals(points, b))
    folded = np.isfinite(points[b]).all(axis=(1, 2)) & (cos < FOLD_COS)
    for k in np.flatnonzero(folded):  # (few) the sharpest crease of the old surface at the rim
        loop = np.asarray(result.holes[int(result.triangle_hole[ia[k] % len(nt)])].loop)
        rim = f[np.isin(f, loop).any(axis=1)]
        pa, pb = _across(halfedges(rim), halfedges(rim), m)
        if len(pa) == 0:
            continue
        crease = np.einsum("ij,ij->i", _normals(points, rim[pa % len(rim)]), _normals(points, rim[pb % len(rim)]))
        sharpest = np.pi - np.arccos(np.clip(crease, -1.0, 1.0)).max()  # as a dihedral angle
        if np.pi - np.arccos(np.clip(cos[k], -1.0, 1.0)) >= 0.5 * sharpest:
            folded[k] = False
    if not np.any(folded):
        return []
    k = int(np.flatnonzero(folded)[0])
    return [f"{int(folded.sum())} new triangles fold back over the old face across their rim edge, e.g. "
            f"{a[k].tolist()} over {b[k].tolist()} (normals' cosine {cos[k]:.3f})"]


def check_welds(v: np.ndarray, f: np.ndarray, result) -> list[str]:
    """The pairs the engine lists for merging are old vertices at one position, and merging them
    leaves the faces around them (old and new) clean: no repeated corner, no half-edge twice, no
    edge with more than two faces."""
    welds = np.asarray(result.welds, dtype=np.int64).reshape(-1, 2)
    if len(welds) == 0:
        return []
    n = len(v)
    if welds.min() < 0 or welds.max() >= n:
        return ["a weld names a vertex that is not an old vertex"]
    if not np.array_equal(v[welds[:, 0]], v[welds[:, 1]]):
        return ["a weld joins two vertices at different positions"]
    if np.isin(welds[:, 1], welds[:, 0]).any():
        return ["a weld keeps a vertex another weld merges"]
    remap = np.arange(n + len(result.vertices))
    remap[welds[:, 0]] = welds[:, 1]
    all_f = remap[np.vstack([f, result.triangles]) if len(f) else np.asarray(result.triangles)]
    near = all_f[np.isin(all_f, welds[:, 1]).any(axis=1)]
    if np.any((near[:, 0] == near[:, 1]) | (near[:, 1] == near[:, 2]) | (near[:, 2] == near[:, 0])):
        return ["after the welds a face repeats a vertex"]
    he = halfedges(near)
    he = he[np.isin(he, welds[:, 1]).any(axis=1)]
    if len(np.unique(he, axis=0)) < len(he):
        return ["after the welds a half-edge is used twice in one direction"]
    _, counts = np.unique(np.sort(he, axis=1), axis=0, return_counts=True)
    if counts.max() > 2:
        return ["after the welds an edge has more than two faces"]
    return []


def check_fill(v: np.ndarray, f: np.ndarray, result, traced: bool = True) -> list[str]:
    # (the mesh as the engine saw it: the faces it took as turned over turned, which must hold
    # every face wound against most of its part)
    turned = np.asarray(result.turned, dtype=np.int64)
    missed = np.setdiff1d(np.flatnonzero(wound_against(f)), turned) if len(f) else turned[:0]
    if len(f) and len(turned):
        f = f.copy()
        f[turned] = f[turned][:, ::-1]
    rounds = [k for k, h in enumerate(result.holes) if NOTE_TURNED_ROUND in h.reason]
    if rounds:
        back = np.isin(result.triangle_hole, rounds)
        tris = result.triangles.copy()
        tris[back] = tris[back][:, ::-1]
        result = replace(result, triangles=tris)
    return ([f"{len(missed)} faces wound against most of their part not taken as turned over"] if len(missed) else []) + (check_reports(f, result, traced, v) + check_patches(v, f, result)
            + check_intersections(v, f, result) + check_folds(v, f, result) + check_welds(v, f, result))
