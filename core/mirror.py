"""Holes that open onto a mirror plane: filled up to the plane.

A model built as one half with a mirror (Blender's Mirror modifier) has its seam on the plane: a
boundary the mirror closes. A hole whose rim runs into the seam is one loop with it: the seam's
stretch along the plane and the hole's rim off it. Filled as it is, the patch would cap the seam
too, and the mirror would double that cap onto the other half. Filled here instead:

1. the mesh is mirrored across the plane (the vertices on it shared), so the seam closes and the
   hole is whole: its rim off the plane and that rim's mirror image (:func:`mirrored`);
2. the whole hole is filled like any other (:func:`core.api.fill_holes` on the mirrored mesh, so
   the outer-border rule, the checks against the mesh and the fairing all see the surface the
   mirror makes);
3. the patch is cut at the plane and the half on the model's side kept (:func:`cut_at_plane`):
   its border is the rim off the plane and a new row of vertices on the plane, which the mirror
   joins to their images.

Holes that do not touch a plane, in the same call, are filled in the mirrored mesh too, so that
their patches are checked against the mirror's half as well. The mesh is mirrored across one
plane at a time: with two (a quarter model, whose holes on both seams are stretches of one loop),
the holes onto the other plane are filled next, in the mesh grown by the first patches and
mirrored across theirs (:func:`fill_plane_by_plane`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .hole import set_quality
from .loops import edges_on_planes, has_opposite, islands, on_plane, trace_loops, unique_ids, wound_alike
from .options import FillOptions
from .report import FAILED, FILLED, REASON_OUTER_BORDER, SKIPPED, FillResult, HoleReport

#: A plane: a point on it, its unit normal and the distance within which a vertex is on it (a
#: Mirror modifier's merge distance, say).
Plane = tuple[np.ndarray, np.ndarray, float]

#: A new vertex of the patch nearer to the plane than this share of the rim's mean edge length
#: is moved onto it before the cut (unless that would turn a triangle over): the cut then runs
#: through it instead of leaving a sliver beside it.
PLANE_SNAP = 0.3

REASON_SEAM = "the loop lies on a mirror plane: the mirror's seam, which the mirror closes"
REASON_CROSSES = "the mesh reaches across the mirror plane it opens onto (the mirror would overlap it)"
REASON_ACROSS = "the patch would reach across a mirror plane (the mirror would lay its image over it)"
REASON_FOLD = ("the patch would touch the mirror plane inside itself, not along its border (the mirror would "
               "give an edge there four faces)")
REASON_UNSELECTED = ("no stretch of the loop off the mirror plane is selected (the loop is the seam and the holes "
                     "on it; select a rim edge of a hole, off the plane)")
NOTE_UNSELECTED = "{what} of the loop off the plane not selected, left open"
REASON_EMPTY = "the patch lies wholly beyond the mirror plane"
REASON_OTHER_PLANE = ("the hole opens onto another mirror plane than the one the mesh was mirrored across (a "
                      "fill across that plane found no loop through it)")
REASON_TWO_PLANES = "the hole opens onto more than one mirror plane"
NOTE_FILLED = "filled up to the mirror plane: {on} on it, which the mirror joins to their images"
NOTE_FILLED_BOTH = "filled up to the mirror planes, each stretch to its own: {on} on them, which the mirrors join to their images"
NOTE_BORDER_LEFT = "{what} of the loop off the plane left open: {why}"
NOTE_PART_OPEN = "{what} of the loop {status}, left open: {why}"
NOTE_MERGE = (" (in the mesh as mirrored, where vertices within the plane's distance of it, a Mirror's merge "
              "distance, meet their images: one as large as the mesh's edges joins vertices that are not on it)")
NOTE_MIRRORED = " (counted over the whole hole, the rim with its mirror image)"


@dataclass
class Mirrored:
    """A mesh with its mirror image across one plane: the vertices on the plane shared."""

    vertices: np.ndarray  # (n + m, 3): the mesh's, then the images of the m off the plane
    triangles: np.ndarray  # the mesh's, then their images (wound the other way)
    image: np.ndarray  # (n,) the image of each of the mesh's vertices (itself on the plane)
    side: np.ndarray  # (n + m,) signed distance from the plane, positive on the mesh's side
    n: int
    sign: float  # +1 if the mesh lies on the side the plane's normal points to, else -1
    crosses: bool  # the mesh has vertices on both sides of the plane

    def rim_edge(self, ids: np.ndarray) -> float:
        """The mean length of the mesh's edges between the vertices ``ids`` in a row (a rim)."""
        p = self.vertices[ids]
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).mean()) if len(p) > 1 else 1.0


def mirrored(vertices: np.ndarray, triangles: np.ndarray, plane: Plane) -> Mirrored:
    """The mesh and its mirror image across ``plane`` (see :class:`Mirrored`)."""
    at, normal, tol = plane
    n = len(vertices)
    d = (vertices - at) @ normal
    on = np.abs(d) <= tol
    used = np.zeros(n, dtype=bool)
    used[triangles] = True  # (loose vertices are no part of the surface the mirror doubles)
    sign = _mesh_side(vertices[used], plane)
    crosses = bool(np.any(d[used & ~on] * sign < 0.0))
    off = np.flatnonzero(~on)
    image = np.arange(n)
    image[off] = n + np.arange(len(off))
    reflected = vertices[off] - 2.0 * d[off, None] * normal
    v = np.vstack([vertices, reflected])
    t = np.vstack([triangles, image[triangles][:, ::-1]])
    side = np.concatenate([np.where(on, 0.0, d * sign), -d[off] * sign])
    return Mirrored(v, t, image, side, n, sign, crosses)


def detours(loop: np.ndarray, edge_on: np.ndarray) -> list[np.ndarray]:
    """The stretches of ``loop`` off the planes: each maximal run of its edges not on a plane
    (``edge_on`` per edge, from point i to the next: :func:`core.loops.edges_on_planes`), from a
    point on a plane to the next, both included."""
    m = len(loop)
    if edge_on.all() or not edge_on.any():
        return []
    start = int(np.flatnonzero(edge_on)[0]) + 1  # (the first point after an edge on a plane)
    out: list[np.ndarray] = []
    run: list[int] = []
    for j in range(m):
        i = (start + j) % m
        if edge_on[i]:
            if run:
                out.append(loop[np.array(run + [i])])
                run = []
            continue
        run.append(i)
    if run:
        out.append(loop[np.array(run + [(start + m) % m])])
    return out


def closed_over(chain: np.ndarray, mirror: Mirrored) -> np.ndarray:
    """The whole hole in the mirrored mesh: the stretch off the plane (from a point on it to
    another) and its image back, in the direction of the mirrored mesh's boundary half-edges."""
    return np.concatenate([chain, mirror.image[chain[1:-1][::-1]]])


def cut_at_plane(points: np.ndarray, tris: np.ndarray, side: np.ndarray, movable: np.ndarray,
                 normal: np.ndarray, rim_edge: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The part of the patch ``tris`` (ids into ``points``) on the positive side of the plane.

    ``side``: the signed distance of each point along ``normal`` (0 on the plane); ``movable``: the patch's own
    new points, which may be moved onto the plane first (``PLANE_SNAP``). Returns the points
    (the kept ones moved, then one new point per patch edge the plane crosses), the kept
    triangles over them, wound as before, and a flag per point of whether it lies on the plane.
    Triangles across the plane are cut: a kept corner and two crossings make one triangle, two
    kept corners and two crossings two, split along the shorter diagonal.

    Only points next to the cut (with a neighbour across the plane) are moved onto it. The kept
    part must meet the plane along its border alone: an edge on the plane with kept triangles on
    both sides would get the mirror's image triangles too (four faces). If moving points made
    one, the cut is made again without moving any; ``None`` if even that has one."""
    he = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    across = np.zeros(len(points), dtype=bool)
    across[he[side[he[:, 1]] < 0.0, 0]] = True
    for snap in (PLANE_SNAP, 0.0):
        near = movable & across & (np.abs(side) > 0.0) & (np.abs(side) < snap * rim_edge)
        out = _cut(points, tris, side, near, normal)
        if _meets_plane_on_border(out[1], out[2]):
            return out
    return None


def _meets_plane_on_border(tris: np.ndarray, on: np.ndarray) -> bool:
    """Whether no edge with both ends on the plane has a triangle on both sides."""
    he = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    flat = he[on[he[:, 0]] & on[he[:, 1]]]
    return not has_opposite(flat[:, 0], flat[:, 1], len(on)).any()


def _cut(points: np.ndarray, tris: np.ndarray, side: np.ndarray, near: np.ndarray,
         normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`cut_at_plane` with the points ``near`` moved onto the plane (unless that turns a
    triangle over)."""
    p = points.copy()
    d = side.copy()
    near = near.copy()
    before = _normals(p, tris)
    for _ in range(3):
        trial_p, trial_d = p.copy(), d.copy()
        trial_p[near] -= trial_d[near, None] * normal
        trial_d[near] = 0.0
        kept = (trial_d[tris] >= 0.0).all(axis=1) & (trial_d[tris] > 0.0).any(axis=1)
        bad = kept & (np.einsum("ij,ij->i", _normals(trial_p, tris), before) <= 0.0)
        if not bad.any():
            p, d = trial_p, trial_d
            break
        near[tris[bad].ravel()] = False  # (those stay where they are)
    crossing: dict[tuple[int, int], int] = {}
    extra: list[np.ndarray] = []
    out: list[tuple[int, int, int]] = []

    def cross(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in crossing:
            s = d[a] / (d[a] - d[b])
            q = p[a] + s * (p[b] - p[a])
            crossing[key] = len(p) + len(extra)
            extra.append(q)
        return crossing[key]

    signs = np.sign(d[tris])
    for t, s in zip(tris.tolist(), signs.tolist(), strict=True):
        if min(s) >= 0.0:
            if max(s) > 0.0:
                out.append((t[0], t[1], t[2]))
            continue
        if max(s) <= 0.0:
            continue
        poly: list[int] = []
        for k in range(3):
            a, b = t[k], t[(k + 1) % 3]
            if d[a] >= 0.0:
                poly.append(a)
            if d[a] * d[b] < 0.0:
                poly.append(cross(a, b))
        if len(poly) == 3:
            out.append((poly[0], poly[1], poly[2]))
        elif len(poly) == 4:
            at = np.vstack([p, np.array(extra)]) if extra else p
            if np.linalg.norm(at[poly[0]] - at[poly[2]]) <= np.linalg.norm(at[poly[1]] - at[poly[3]]):
                out += [(poly[0], poly[1], poly[2]), (poly[0], poly[2], poly[3])]
            else:
                out += [(poly[1], poly[2], poly[3]), (poly[1], poly[3], poly[0])]
    on = np.concatenate([d == 0.0, np.ones(len(extra), dtype=bool)])
    if extra:
        p = np.vstack([p, np.array(extra)])
    return p, np.array(out, dtype=np.int64).reshape(-1, 3), on


def _normals(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    return np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])


#: Where a note names a hole or a loop by its number (which the inner fills' numbers must be
#: turned into the call's).
_LOOP_MENTION = re.compile(r"(inside hole |its border is loop |the same loop as loop )(\d+)")

FillCall = Callable[[np.ndarray, np.ndarray, list[np.ndarray], FillOptions, Callable[[int, int], object] | None,
                     list[int]], FillResult]


def fill_with_planes(vertices: np.ndarray, triangles: np.ndarray, loops: list[np.ndarray] | None,
                     planes: Sequence[Plane], opts: FillOptions, progress: Callable[[int, int], object] | None,
                     fill: FillCall, through: np.ndarray | None, later: dict[int, list[np.ndarray]],
                     note_unselected: bool = True) -> FillResult:
    """:func:`core.api.fill_holes` for a mesh mirrored across ``planes`` (see the module's
    notes); ``fill`` is the fill itself, given the loops. One report per loop, in order: a loop
    on a plane is skipped (the mirror's seam); one that opens onto a plane is filled up to it,
    each stretch off the plane a hole of its own (the loop's report is filled if one of them
    is, with a note on the others). The mesh is mirrored across
    one plane: the first that a hole opens onto, else the first a rim touches at a point (that
    hole's patch is cut at it too: the hole and its image meet there). A patch that would
    reach across a plane otherwise fails. ``through``: if given (vertex ids), of a loop that
    opens onto the plane only the stretches off it that pass through one of them are filled
    (the plane mirrored across is then the first such stretch's), and the loop's report says
    how many it left (unless ``note_unselected`` is off).

    The stretches that open onto another plane are left: ``later`` gets them per loop (a loop
    with none of its own stretches filled reports ``REASON_OTHER_PLANE``), for
    :func:`fill_plane_by_plane` to fill across their plane."""
    given = trace_loops(triangles) if loops is None else loops
    contact = [_contact(vertices[loop], planes) for loop in given]
    touches = [[i for i, plane in enumerate(planes) if on_plane(vertices[loop], plane).any()] for loop in given]
    # per loop that opens onto planes: its stretches off them, each with the plane it opens onto
    onto_planes = {k: [(ch, _stretch_plane(vertices[ch[[0, -1]]], planes))
                       for ch in detours(loop, edges_on_planes(vertices[loop], list(planes)))]
                   for k, (loop, c) in enumerate(zip(given, contact, strict=True)) if isinstance(c, int) or c in ("mixed", "two")}
    first = [pl for k in sorted(onto_planes) for ch, pl in onto_planes[k]
             if pl is not None and (through is None or np.isin(ch[1:-1], through).any())]  # (a selected stretch's)
    chosen = first[0] if first else next((t[0] for t in touches if t), None)
    mirror = None
    if chosen is not None:
        mirror = mirrored(vertices, triangles, planes[chosen])
        if mirror.crosses:
            mirror = None  # (the mesh reaches across the plane: no mirror image to fill in)
    # the inner fill's loop k is the call's loop k (an empty one, which it skips at once, where
    # the call's loop is a seam, fails first or opens onto the plane): so the indices its notes
    # give (islands, the holes they lie in) stay right; the whole holes over the stretches off
    # the plane follow
    empty = np.zeros(0, dtype=np.int64)
    sub_loops: list[np.ndarray] = [empty] * len(given)
    owner: dict[int, list[int]] = {}
    chains: dict[int, np.ndarray] = {}  # inner loop -> the rim it closes on the mesh's side, to cut at the plane
    failed: dict[int, tuple[str, str]] = {}  # loop -> the status and reason it gets before or after the fill
    passed_over: dict[int, int] = {}  # loop -> its stretches off the plane that ``through`` misses
    between: dict[int, int] = {}  # loop -> its stretches between two planes, which fail (its others are filled)
    unselected: list[int] = []  # loops none of whose stretches it meets
    for k, (loop, c) in enumerate(zip(given, contact, strict=True)):
        if c == "all":
            continue
        if k in onto_planes and mirror is None and chosen in {pl for _, pl in onto_planes[k]}:
            failed[k] = FAILED, REASON_CROSSES
        elif k in onto_planes:
            stretches = onto_planes[k]
            if through is not None:
                chosen_ones = [(ch, pl) for ch, pl in stretches if np.isin(ch[1:-1], through).any()]
                if chosen_ones and len(chosen_ones) < len(stretches):
                    passed_over[k] = len(stretches) - len(chosen_ones)
                stretches = chosen_ones
                if not stretches:
                    unselected.append(k)
                    continue
            # a stretch between two planes (a hole at the corner of a quarter model) fails alone
            corner = sum(pl is None for _, pl in stretches)
            stretches = [(ch, pl) for ch, pl in stretches if pl is not None]
            if corner:
                between[k] = corner
            if not stretches:
                failed[k] = FAILED, REASON_TWO_PLANES + "; apply the mirrors to fill it"
                continue
            own = [ch for ch, pl in stretches if pl == chosen and mirror is not None]
            rest = [ch for ch, pl in stretches if pl != chosen]
            if rest:
                later[k] = rest
            if mirror is None or not own:
                failed[k] = FAILED, REASON_OTHER_PLANE
                continue
            owner[k] = []
            for chain in own:
                owner[k].append(len(sub_loops))
                chains[len(sub_loops)] = chain
                sub_loops.append(closed_over(chain, mirror))
        else:
            if mirror is not None and chosen in touches[k]:
                chains[k] = loop
            owner[k] = [k]
            sub_loops[k] = loop
    images = _island_images(mirror, given, owner, chains, sub_loops) if mirror is not None and chains else []
    inner_v, inner_t = (mirror.vertices, mirror.triangles) if mirror is not None else (vertices, triangles)
    origin: list[int] = []  # per inner report, the inner loop it came from (one loop may give several)
    inner = fill(inner_v, inner_t, sub_loops + images, opts, _progress(progress, len(given), owner, origin, later),
                 origin)
    # from here on in the inner fill's reports: the call's loop k owns the reports of its loops
    loop_of = {j: k for k, parts in owner.items() for j in parts}
    owner = {k: [r for r, j in enumerate(origin) if loop_of.get(j) == k] for k in owner}
    cut = {r: chains[j] for r, j in enumerate(origin) if j in chains}

    def call_index(match: re.Match) -> str:
        r = int(match.group(2))
        k = loop_of.get(origin[r], r) if r < len(origin) else r
        return f"{match.group(1)}{k}"

    image_reports = {r for r, j in enumerate(origin) if j >= len(sub_loops)}
    mentions = tuple(f"(its border is loop {r})" for r in image_reports)
    for r, h in enumerate(inner.holes):
        if r in image_reports:
            continue
        if mentions and any(m in h.reason for m in mentions):  # (the images' own reports go, and notes naming them)
            h.reason = "; ".join(part for part in h.reason.split("; ") if not any(m in part for m in mentions))
        # (notes name holes and loops by the inner fill's reports; the call's are its loops)
        h.reason = _LOOP_MENTION.sub(call_index, h.reason)
        h.islands = sorted({loop_of[origin[i]] for i in h.islands if i not in image_reports and origin[i] in loop_of})
    # a patch not cut at the chosen plane must keep to the mesh's side of every plane
    sides = [_mesh_side(vertices[np.unique(triangles)], pl) for pl in planes]
    for k, parts in owner.items():
        for r in parts:
            if inner.holes[r].status != FILLED:
                continue
            new = inner.vertices[inner.vertex_hole == r]
            if any(np.any(((new - at) @ normal) * sign < -tol)
                   for i, ((at, normal, tol), sign) in enumerate(zip(planes, sides, strict=True))
                   if not (r in cut and i == chosen)):  # (the plane a patch is cut at it may cross)
                failed[k] = FAILED, REASON_ACROSS
    for k in unselected:
        failed[k] = SKIPPED, REASON_UNSELECTED
    result = _renumbered(inner, vertices, given, owner, contact, mirror,
                         planes[chosen] if chosen is not None else None, cut, failed)
    result.turned = inner.turned[inner.turned < len(triangles)]  # (the mirrored mesh's first are the call's)
    for k, count in between.items():
        h = result.holes[k]
        note = NOTE_PART_OPEN.format(what="another stretch" if count == 1 else f"{count} other stretches",
                                     status=FAILED, why=REASON_TWO_PLANES + " (apply the mirrors to fill it)")
        h.add_note(note)
    for k, count in passed_over.items() if note_unselected else ():
        h = result.holes[k]
        note = NOTE_UNSELECTED.format(what="another stretch" if count == 1 else f"{count} other stretches")
        h.add_note(note)
    return result


def fill_plane_by_plane(vertices: np.ndarray, triangles: np.ndarray, loops: list[np.ndarray] | None,
                        planes: Sequence[Plane], opts: FillOptions, progress: Callable[[int, int], object] | None,
                        fill: FillCall, through: np.ndarray | None = None) -> FillResult:
    """:func:`fill_with_planes`, then again for the stretches of loops that open onto a plane
    other than the one it mirrored the mesh across (a quarter model's holes on its two seams,
    which are stretches of one loop): each further fill takes the mesh grown by the patches so
    far, whose loops through those stretches it fills across the plane of the first of them,
    until none is left. A loop's report sums those of its stretches' fills."""
    later: dict[int, list[np.ndarray]] = {}
    shown = [0]

    def step(done: int, total: int) -> None:  # (the passes' counts, never going back)
        if progress is not None and done > shown[0]:
            shown[0] = done
            progress(done, total)

    result = fill_with_planes(vertices, triangles, loops, planes, opts, step, fill, through, later)
    total = len(result.holes)
    turned = [result.turned]
    for _ in range(len(planes) - 1):
        if not later:
            break
        grown_v = np.vstack([vertices, result.vertices])
        grown_t = np.vstack([triangles, result.triangles]) if len(result.triangles) else triangles
        # the grown mesh's loops through the stretches left (a patch of a loop's other stretch
        # has changed its loop: it now runs along that patch's border on the plane)
        of_vertex = {int(x): k for k, rest in later.items() for ch in rest for x in ch[1:-1].tolist()}
        # ... and the loops left open as borders (an island's among them: the next fill may find
        # it inside one of its holes, and join it)
        borders = {frozenset(h.loop): k for k, h in enumerate(result.holes)
                   if h.status == SKIPPED and h.reason.startswith(REASON_OUTER_BORDER)}
        found: dict[int, int] = {}  # grown loop -> the call's loop
        grown_loops: list[np.ndarray] = []
        for loop in trace_loops(wound_alike(grown_t)[0]):  # (faces turned over seen as the fill sees them)
            k = next((of_vertex[x] for x in loop.tolist() if x in of_vertex), borders.get(frozenset(loop.tolist())))
            if k is not None:
                found[len(grown_loops)] = k
                grown_loops.append(loop)
        if not grown_loops:
            break
        picked = np.array(sorted(of_vertex), dtype=np.int64)
        base, left = total - len(later), len(later)
        later = {}

        def passed(done: int, of: int, base: int = base, left: int = left) -> None:
            step(base + left * done // max(of, 1), total)  # (the loops left, in proportion)

        # (through the stretches left: a stretch the first fill left open is no unselected one)
        more = fill_with_planes(grown_v, grown_t, grown_loops, planes, opts, passed, fill, picked, later,
                                note_unselected=False)
        later = {found[g]: rest for g, rest in later.items()}
        result = _joined(result, more, found, len(vertices))
        turned.append(more.turned[more.turned < len(triangles)])  # (of the call's triangles)
    result.turned = np.unique(np.concatenate(turned))
    step(total, total)
    return result


def _joined(first: FillResult, more: FillResult, found: dict[int, int], n: int) -> FillResult:
    """``first`` with the reports of ``more``, a fill of the loops ``found`` (its loop -> the
    call's loop) in the mesh grown by ``first``'s patches, summed into those of the call's
    loops: one report per loop still. (``more``'s new vertices follow ``first``'s, so their
    ids hold.)"""
    def call_index(match: re.Match) -> str:
        g = int(match.group(2))
        return f"{match.group(1)}{found.get(g, g)}"

    holes = list(first.holes)
    for g, k in found.items():
        h = more.holes[g]
        h.islands = [found[i] for i in h.islands if i in found]
        h.welds = [w for w in h.welds if max(w) < n]  # (old vertices only, as every weld is)
        h.reason = _LOOP_MENTION.sub(call_index, h.reason)
        holes[k] = _summed_reports(holes[k], h)
    at = np.array([found.get(g, -1) for g in range(len(more.holes))], dtype=np.int64)
    return FillResult.assembled([first.vertices, more.vertices], [first.triangles, more.triangles],
                                [first.triangle_hole, at[more.triangle_hole]], [first.vertex_hole, at[more.vertex_hole]],
                                holes, first.seconds + more.seconds)


def _summed_reports(a: HoleReport, b: HoleReport) -> HoleReport:
    """One loop's report from those of two fills of its stretches (``b`` the later one, over
    the grown mesh's loop): filled if either filled, counts and figures over both patches,
    notes of both, the other's failure as a note."""
    if a.status == SKIPPED and a.reason.startswith(REASON_OUTER_BORDER):
        return _with_figures(a, b)  # (a border judged again, with the holes of the later fill)
    if a.status != FILLED and a.reason.startswith(REASON_OTHER_PLANE):
        # (none of the loop's stretches was filled before: the later fill's report, with the
        # notes the first had on the loop as a whole)
        extra = a.reason[len(REASON_OTHER_PLANE):].lstrip("; ")
        a = _with_figures(a, b)
        a.reason = "; ".join(dict.fromkeys(part for r in (a.reason, extra) if r for part in r.split("; ")))
        return a
    if a.status != FILLED and b.status != FILLED:
        note = NOTE_PART_OPEN.format(what="another stretch", status=b.status, why=b.reason)
        a.add_note(note)
        a.status = FAILED if FAILED in (a.status, b.status) else a.status
        return a
    if a.status != FILLED:
        note = NOTE_PART_OPEN.format(what="another stretch", status=a.status, why=a.reason)
        a = _with_figures(a, b)
        a.add_note(note)
        return a
    if b.status != FILLED:
        note = NOTE_PART_OPEN.format(what="another stretch", status=b.status, why=b.reason)
        a.add_note(note)
        return a
    t_a, t_b = a.triangles, b.triangles
    a.min_angle_deg = min(x for x in (a.min_angle_deg, b.min_angle_deg) if x is not None) \
        if a.min_angle_deg is not None or b.min_angle_deg is not None else None
    for name in ("mean_skewness", "skewed_share"):
        va, vb = getattr(a, name), getattr(b, name)
        if va is not None and vb is not None and t_a + t_b:
            setattr(a, name, (va * t_a + vb * t_b) / (t_a + t_b))
        elif va is None:
            setattr(a, name, vb)
    if b.max_skewness is not None:
        a.max_skewness = b.max_skewness if a.max_skewness is None else max(a.max_skewness, b.max_skewness)
    a.new_vertices += b.new_vertices
    a.triangles += b.triangles
    a.lattice_triangles += b.lattice_triangles
    a.add_counts(b)
    a.welds += [w for w in b.welds if w not in a.welds]
    a.islands = sorted(set(a.islands) | set(b.islands))
    a.seconds += b.seconds
    # (the new vertices on the planes counted over both)
    parts = [part for r in (a.reason, b.reason) if r for part in r.split("; ")]
    on = [int(m.group(1)) for part in parts if (m := _ON_PLANE.match(part))]
    notes = [part for part in parts if not _ON_PLANE.match(part)]
    if on:  # (two fills, each up to its own plane)
        notes.append(NOTE_FILLED_BOTH.format(on="1 new vertex" if sum(on) == 1 else f"{sum(on)} new vertices"))
    a.reason = "; ".join(dict.fromkeys(notes))
    return a


#: A note of :data:`NOTE_FILLED` or :data:`NOTE_FILLED_BOTH`, with its count.
_ON_PLANE = re.compile("(?:" + re.escape(NOTE_FILLED.split("{on}")[0]) + "|" + re.escape(NOTE_FILLED_BOTH.split("{on}")[0])
                       + r")(\d+) new vert")


def _with_figures(a: HoleReport, b: HoleReport) -> HoleReport:
    """``a`` (the call's loop and index) with the status, figures and notes of ``b``."""
    for name in ("status", "reason", "frame", "new_vertices", "triangles", "lattice_triangles", "min_angle_deg",
                 "mean_skewness", "max_skewness", "skewed_share", "corrections", "fallbacks", "welds", "islands"):
        setattr(a, name, getattr(b, name))
    a.seconds += b.seconds
    return a


def _island_images(mirror: Mirrored, given: list[np.ndarray], owner: dict[int, list[int]],
                   chains: dict[int, np.ndarray], sub_loops: list[np.ndarray]) -> list[np.ndarray]:
    """The mirror images of the call's loops that ring an island inside a whole hole over the
    plane: that hole's patch must join the image as well as the island (a piece of surface in
    a hole on the centre line has its image in the same hole), or it would pass over it."""
    whole = [j for j in chains if j >= len(given)]
    others = [k for k, parts in owner.items() if parts == [k] and k not in chains]
    if not whole or not others:
        return []
    images = [mirror.image[given[k]][::-1] for k in others]  # (the image's boundary runs the other way)
    loops = [sub_loops[j] for j in whole] + images
    found = islands(mirror.vertices, mirror.triangles, loops, [False] * len(whole) + [True] * len(images))
    return [images[i - len(whole)] for i in sorted(found)]


def reaches_across(points: np.ndarray, plane: Plane, reach: float) -> bool:
    """Whether ``points`` lie farther than ``reach`` from ``plane`` on both of its sides (a whole
    model, not a half whose seam is merely nudged across)."""
    at, normal, _ = plane
    d = (points - at) @ normal
    return bool(len(d)) and float(d.max()) > reach and float(d.min()) < -reach


def _mesh_side(vertices: np.ndarray, plane: Plane) -> float:
    """+1 if most of the mesh's vertices off ``plane`` lie on the side its normal points to, else -1."""
    at, normal, tol = plane
    d = (vertices - at) @ normal
    return 1.0 if np.count_nonzero(d > tol) >= np.count_nonzero(d < -tol) else -1.0


def _contact(points: np.ndarray, planes: Sequence[Plane]) -> str | int:
    """``"all"`` (a seam: each edge on a plane), ``""`` (no edge on one), the index of the plane
    every stretch of the loop off the planes opens onto (both its ends on it), ``"mixed"``
    (each stretch opens onto one plane, not all onto the same: holes on both seams of a
    quarter model) or ``"two"`` (a stretch between two planes)."""
    if len(points) < 3:
        return ""  # (too few points: the fill says so)
    edge_on = edges_on_planes(points, list(planes))
    if edge_on.all():
        return "all"
    if not edge_on.any():
        return ""
    ends = [_stretch_plane(points[chain[[0, -1]]], planes) for chain in detours(np.arange(len(points)), edge_on)]
    onto = {pl for pl in ends if pl is not None}
    if len(onto) == 0 or None in ends:
        return "two"
    return onto.pop() if len(onto) == 1 else "mixed"


def _stretch_plane(ends: np.ndarray, planes: Sequence[Plane]) -> int | None:
    """The first plane both ``ends`` of a stretch lie on, or None."""
    return next((i for i, plane in enumerate(planes) if on_plane(ends, plane).all()), None)


def _progress(progress: Callable[[int, int], object] | None, total: int, owner: dict[int, list[int]],
              origin: list[int], later: dict[int, list[np.ndarray]]) -> Callable[[int, int], object] | None:
    """The inner fill's progress (over its reports) as loops of the call done: loop k once the
    inner fill is past the reports of the inner loops ``owner[k]`` (past inner loop k itself if
    it has none), unless stretches of it are left for a later fill (``later``). ``origin``: the
    inner loop of each inner report, filled in by the inner fill before its first report."""
    if progress is None:
        return None
    last_loop = {k: max(owner.get(k) or [k]) for k in range(total) if k not in later}
    shown = [0]

    def inner(done: int, _total: int) -> object:
        # (reports come in the order of their loops: those before the next report's are done)
        passed = origin[done] if done < len(origin) else max(origin, default=-1) + 1
        count = sum(1 for last in last_loop.values() if last < passed)
        if count > shown[0]:
            shown[0] = count
            progress(count, total)
        return None

    return inner


def _renumbered(inner: FillResult, vertices: np.ndarray, given: list[np.ndarray], owner: dict[int, list[int]],
                contact: list, mirror: Mirrored | None, plane: Plane | None, chains: dict[int, np.ndarray],
                failed: dict[int, tuple[str, str]]) -> FillResult:
    """The inner fill's result over the call's own loops and vertices: one report per loop, the
    patches of stretches off a plane cut at it, no id of the mirrored mesh's images left."""
    n = len(vertices)
    inner_points = np.vstack([mirror.vertices if mirror is not None else vertices, inner.vertices])
    n_inner = len(inner_points) - len(inner.vertices)
    reports: list[HoleReport] = []
    new_v: list[np.ndarray] = []
    new_t: list[np.ndarray] = []
    t_hole: list[np.ndarray] = []
    v_hole: list[np.ndarray] = []
    next_id = n
    for k, loop in enumerate(given):
        report = HoleReport(index=k, status=FAILED, reason="", boundary_edges=len(loop), loop=loop.tolist())
        reports.append(report)
        if contact[k] == "all":
            report.status, report.reason = SKIPPED, REASON_SEAM
            continue
        if k in failed:
            report.status, report.reason = failed[k]
            continue
        # the parts are holes of their own (the stretches off the plane, the parts of a split):
        # those filled are kept, with a note on the others; a part that is an outer border in the
        # mirrored mesh (a half sheet's border, with its image) is left open
        left = [j for j in owner[k] if inner.holes[j].status == SKIPPED and inner.holes[j].reason.startswith(REASON_OUTER_BORDER)]
        open_parts = [j for j in owner[k] if j not in left and inner.holes[j].status != FILLED]
        parts = [j for j in owner[k] if j not in left and j not in open_parts]
        subs = [inner.holes[j] for j in parts]
        if not subs:
            one = inner.holes[open_parts[0]] if open_parts else inner.holes[left[0]]
            report.status, report.reason = one.status, one.reason
            if contact[k] != "" and one.reason.startswith(("the hole has", "the patch would have about")):
                report.reason += NOTE_MIRRORED
            if contact[k] != "" and one.reason.startswith("non-manifold edge at the rim"):
                report.reason += NOTE_MERGE
            continue
        old_parts: list[np.ndarray] = []  # per part: its triangles, old ids >= 0, new points -1 - i
        new_parts: list[np.ndarray] = []
        on_plane = 0
        notes: list[str] = []  # (those of the parts with triangles on the mesh's side: the others' are the image's)
        for j in parts:
            tris = inner.triangles[inner.triangle_hole == j]
            if j in chains and mirror is not None and plane is not None:
                cut = _cut_part(tris, inner_points, mirror, plane, n, chains[j])
                if cut is None:
                    old_parts = []
                    break
                mixed, points, on = cut
                on_plane += on
            else:
                fresh = np.unique(tris[tris >= n_inner])
                mixed = np.where(tris >= n_inner, -1 - np.searchsorted(fresh, tris), tris)
                points = inner_points[fresh]
            shift = sum(len(p) for p in new_parts)
            old_parts.append(np.where(mixed >= 0, mixed, mixed - shift))
            new_parts.append(points)
            note = inner.holes[j].reason if j not in chains else _own_side(inner.holes[j], n)
            if (len(mixed) or j not in chains or not inner.holes[j].triangles) and note:
                notes.append(note)
        # (a part with no patch of its own, a joined island's border, keeps its report)
        had_patch = any(j in chains and inner.holes[j].triangles for j in parts)
        if not old_parts or not sum(len(p) for p in old_parts) and had_patch:
            report.reason = REASON_FOLD if not old_parts else REASON_EMPTY
            continue
        mixed = np.vstack(old_parts)
        points = np.vstack(new_parts)
        tris_k = np.where(mixed >= 0, mixed, next_id - 1 - mixed)
        new_v.append(points)
        new_t.append(tris_k)
        t_hole.append(np.full(len(tris_k), k, dtype=np.int64))
        v_hole.append(np.full(len(points), k, dtype=np.int64))
        next_id += len(points)
        # one report from the parts: their notes, counts summed, figures over the whole
        report.status, report.reason, report.frame = FILLED, "; ".join(dict.fromkeys(notes)), subs[0].frame
        for h in subs:
            report.add_counts(h)
            report.welds += [w for w in h.welds if max(w) < n and w not in report.welds]
        report.seconds = sum(h.seconds for h in subs)
        report.islands = sorted({i for h in subs for i in h.islands})
        report.new_vertices, report.triangles = len(points), len(tris_k)
        # (the counters count the whole hole, with its image; the lattice share of a cut patch is
        # not known, at most all of it)
        report.lattice_triangles = min(sum(h.lattice_triangles for h in subs), report.triangles)
        ids, local = np.unique(mixed, return_inverse=True)
        at = np.empty((len(ids), 3))
        old = ids >= 0
        at[old] = inner_points[ids[old]]
        at[~old] = points[-1 - ids[~old]]
        set_quality(report, at, local.reshape(-1, 3))
        notes = [report.reason] if report.reason else []
        if on_plane:
            notes.append(NOTE_FILLED.format(on="1 new vertex" if on_plane == 1 else f"{on_plane} new vertices"))
        if left:
            what = "another stretch" if len(left) == 1 else f"{len(left)} other stretches"
            notes.append(NOTE_BORDER_LEFT.format(what=what, why=inner.holes[left[0]].reason))
        if open_parts:
            what = "another part" if len(open_parts) == 1 else f"{len(open_parts)} other parts"
            why = inner.holes[open_parts[0]].reason
            notes.append(NOTE_PART_OPEN.format(what=what, status=inner.holes[open_parts[0]].status, why=why))
        report.reason = "; ".join(notes)
    # an island whose hole was not filled after all (a part of it failed) is no joined island
    joined = {i for r in reports if r.status == FILLED for i in r.islands}
    for r in reports:
        if r.status == FILLED and r.triangles == 0 and not r.welds and r.index not in joined:
            r.status = SKIPPED
            r.reason = REASON_OUTER_BORDER + " (the border of an island in a hole that was not filled)"
    return FillResult.assembled(new_v, new_t, t_hole, v_hole, reports, inner.seconds)


def _own_side(hole: HoleReport, n: int) -> str:
    """A whole hole's notes as they concern the mesh's side: notes naming a vertex of the
    image (an id from ``n`` on) dropped, seams counted by the pairs merged on this side."""
    if not any(x >= n for x in hole.loop):  # (a hole of the mesh's own, merely cut at the plane)
        return hole.reason
    kept = []
    pairs = len([w for w in hole.welds if max(w) < n])
    for part in hole.reason.split("; "):
        if any(int(x) >= n for x in re.findall(r"vert(?:ex|ices) (\d+)(?: and (\d+))?", part) for x in x if x):
            continue
        part = re.sub(r"\d+ unmerged seams \(\d+ edges\) run out of the hole",
                      f"unmerged seams ({pairs} edges on this side of the plane) run out of the hole", part)
        part = re.sub(r"\(a slit of \d+ edges\)", f"(a slit, {pairs} twin pairs on this side of the plane)", part)
        kept.append(part)
    return "; ".join(kept)


def _cut_part(tris: np.ndarray, inner_points: np.ndarray, mirror: Mirrored, plane: Plane, n: int,
              chain: np.ndarray) -> tuple[np.ndarray, np.ndarray, int] | None:
    """A whole hole's patch (ids into ``inner_points``: the mirrored mesh's, then the inner
    fill's new vertices) cut at the plane: its triangles with the mesh's vertices as their ids
    and new points as ``-1 - i``, the new points, and how many of them lie on the plane; ``None``
    if the cut part would meet the plane inside itself (:func:`cut_at_plane`)."""
    at, normal, _ = plane
    ids, local = unique_ids(tris)
    points = inner_points[ids]
    fresh = ids >= len(mirror.vertices)
    side = np.empty(len(ids))
    side[~fresh] = mirror.side[ids[~fresh]]
    side[fresh] = ((points[fresh] - at) @ normal) * mirror.sign
    # (the normal towards the mesh's side, along which ``side`` is measured)
    cut = cut_at_plane(points, local.reshape(-1, 3), side, fresh, normal * mirror.sign, mirror.rim_edge(chain))
    if cut is None:
        return None
    cut_points, cut_tris, on = cut
    old = np.zeros(len(cut_points), dtype=bool)
    old[:len(ids)] = ~fresh
    code = np.zeros(len(cut_points), dtype=np.int64)  # (old points: their ids; new ones: -1 - i)
    code[:len(ids)] = ids
    used = np.unique(cut_tris)
    if np.any(old[used] & (code[used] >= n)):
        raise ValueError("a cut patch kept a vertex of the mirror image")  # (side < 0: never kept)
    new_pts = used[~old[used]]
    code[new_pts] = -1 - np.arange(len(new_pts))
    return code[cut_tris], cut_points[new_pts], int(np.count_nonzero(on[new_pts]))
