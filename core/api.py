"""The engine's entry point: fill the holes of a triangle mesh, one report per hole."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from .cancel import checkpoint, watching
from .fairing import solve_spd, system
from .frame import loop_vector_area, plane_basis
from .hole import ISLAND_OFF_SURFACE, fill_one, fill_with_islands, set_quality
from .loops import (
    boundary_halfedges,
    edge_census,
    edge_neighbours,
    faces_at,
    fan_labels,
    islands,
    label_components,
    on_plane,
    outer_borders,
    points_inside,
    trace_loops,
    turning,
    unique_ids,
    vertex_components,
    vertex_faces,
    wound_alike,
)
from .mirror import Plane, fill_plane_by_plane
from .options import FillOptions
from .pinches import SLIVER_FOLD, list_welds, sliver_fold, split_at_coincident
from .report import FAILED, FILLED, REASON_OUTER_BORDER, SKIPPED, FillResult, HoleReport
from .surroundings import (
    Mesh,
    Patches,
    along_old_faces,
    cuts_through,
    on_old_faces,
    position_lookup,
)
from .vectors import successors

Progress = Callable[[int, int], object]


def _as_vertices(vertices: np.ndarray) -> np.ndarray:
    v = np.asarray(vertices)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
    if not np.issubdtype(v.dtype, np.floating) and not np.issubdtype(v.dtype, np.integer):
        raise ValueError(f"vertices must be a float array, got dtype {v.dtype}")
    return v.astype(np.float64, copy=False)


def _as_triangles(triangles: np.ndarray, n: int) -> np.ndarray:
    t = np.asarray(triangles)
    if t.size == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"triangles must have shape (m, 3), got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"triangles must be an integer array, got dtype {t.dtype}")
    if t.min() < 0 or t.max() >= n:
        raise ValueError(f"triangle indices must lie in [0, {n}), got [{t.min()}, {t.max()}]")
    return t.astype(np.int64, copy=False)


def _as_loops(loops: Sequence[Sequence[int] | np.ndarray], n: int) -> list[np.ndarray]:
    out = []
    for k, loop in enumerate(loops):
        arr = np.asarray(loop)
        if arr.ndim != 1 or (arr.size and not np.issubdtype(arr.dtype, np.integer)):
            raise ValueError(f"loop {k} must be a 1-D sequence of vertex indices, got shape {arr.shape}, dtype {arr.dtype}")
        if arr.size and (arr.min() < 0 or arr.max() >= n):
            raise ValueError(f"loop {k} has vertex indices outside [0, {n})")
        out.append(arr.astype(np.int64))
    return out


def _rim_problem(mesh: Mesh, loop: np.ndarray) -> str:
    """Why a loop cannot be filled as given, or "" if it can."""
    if len(loop) < 3:
        return f"too few points: a hole needs at least 3 rim vertices, this loop has {len(loop)}"
    uniq, counts = np.unique(loop, return_counts=True)
    if np.any(counts > 1):
        return f"the rim visits vertex {int(uniq[counts > 1][0])} more than once"
    p = mesh.v[loop]
    if not np.all(np.isfinite(p)):
        return "the rim has non-finite (NaN or infinite) coordinates"
    edge = np.linalg.norm(successors(p) - p, axis=1)
    scale = float(edge.mean())
    if scale == 0.0 or np.any(edge <= 1e-9 * scale):
        k = int(np.argmin(edge))
        return (f"zero-length rim edge between vertices {int(loop[k])} and {int(loop[(k + 1) % len(loop)])} "
                "(two vertices at one point: merging by distance joins them)")
    rounded = np.round(p / (1e-7 * scale))
    # rows sorted by x, then y, then z, stably: the first repeat found is where np.unique(axis=0)
    # would find it (a tenth of its time on a small rim), its first row the lowest rim position
    order = np.lexsort(rounded.T[::-1])
    repeats = np.flatnonzero(np.all(rounded[order][1:] == rounded[order][:-1], axis=1))
    if len(repeats):
        k = int(order[repeats[0]])
        return (f"coincident rim points (vertex {int(loop[k])} lies on another rim vertex: an unmerged seam? "
                "merging by distance joins it)")
    touching = [int(x) for x in loop.tolist() if x in mesh.nonmanifold_vertices]
    if touching:
        miswound = [x for x in touching if x in mesh.miswound_vertices]
        if miswound:
            return (f"faces at the rim are wound against their neighbours (vertex {miswound[0]}), and no winding "
                    "makes them agree: the surface is one-sided there, as a Moebius band is")
        return f"non-manifold edge at the rim (vertex {touching[0]})"
    return ""


#: Why a hole fails that has an island inside whose border is not among the loops that may be
#: joined (``fill_holes(island_loops=...)``).
REASON_ISLAND_HELD = ("a separate piece of surface lies inside the hole (its border runs through vertex {vertex}) "
                      "that may not be joined (in Blender: it has hidden faces; unhide them, or select its border too)")

#: The reason a hole fails where faces inside it hang on its rim at one vertex (a bow-tie): the
#: loops traced part there, the hole's rim passes them by, and its patch would lie over them.
REASON_HANGING = ("faces inside the hole hang on its rim at vertex {vertex}, joined to the surface round it "
                  "there alone: a patch would lie over them (deleting them, or joining them to the rim by an "
                  "edge, lets the hole fill)")


def _hanging_inside(mesh: Mesh, loop: np.ndarray, pinched: np.ndarray) -> int | None:
    """A rim vertex of ``loop`` at which faces hang into the hole: faces round it (``pinched``
    marks the vertices the boundary passes more than once) that no edge joins to the faces on the
    rim's two edges there, and that lie inside the rim as seen along its vector area. ``None``
    if there is none."""
    at = loop[pinched[loop]]
    if not len(at):
        return None
    rim = mesh.v[loop]
    normal = loop_vector_area(rim)
    length = float(np.linalg.norm(normal))
    if not np.isfinite(length) or length == 0.0:
        return None
    basis = plane_basis(normal).T  # (which side it faces does not matter to what lies inside)
    polygon = (rim - rim.mean(axis=0)) @ basis
    position = {int(x): i for i, x in enumerate(loop.tolist())}
    for vertex in at.tolist():
        i = position[vertex]
        ends = {int(loop[i - 1]), int(loop[(i + 1) % len(loop)])}
        faces = mesh.faces_of(np.array([vertex]))
        corners = mesh.t[faces]
        corners = corners[(corners == vertex).sum(axis=1) == 1]  # (a face with the vertex twice is no fan's)
        # the fans round the vertex: faces joined by an edge from it (a corner other than it in common)
        others = corners[corners != vertex].reshape(-1, 2)
        fan = fan_labels(np.full(len(others), vertex), others[:, 0], others[:, 1])
        rim_fans = fan[np.isin(others, list(ends)).any(axis=1)]
        hanging = np.flatnonzero(~np.isin(fan, rim_fans))
        if not len(hanging):
            continue
        centres = (mesh.v[corners[hanging]].mean(axis=1) - rim.mean(axis=0)) @ basis
        if points_inside(centres, polygon).any():
            return int(vertex)
    return None


#: The note on a hole filled with outer borders left open, round which the surface turns less than
#: ``TUBE_END_TURNING`` of a full turn either way (:func:`core.loops.turning`): a hole in a
#: surface turns once, an open sheet's outer border minus once, the open end of a straight tube
#: (a scanned pipe or limb) not at all, nor does the rim of a bowl (a missing hemisphere). Its
#: rim does not wind against its faces as a border's does, so it is filled. (A tapered tube's
#: wide end does, beyond a taper of about 15°: it is left open as a border, the narrow end filled.)
NOTE_TUBE_END = ("the surface turns neither way round its rim, as round the open end of a tube or a bowl: "
                 "filled as a hole (to keep it open, fill the other holes alone)")
TUBE_END_TURNING = 0.1

#: The note on an outer border at least ``SEAM_BORDER_MIN`` of whose edges lie exactly on other
#: boundary edges with the faces on the other side (a sheet exported in pieces, or cut by an
#: unmerged seam that runs border to border): the pieces' borders lie on each other, and a hole
#: on the seam is part of both, left open with them. (Double-sided cards, each back on its
#: front's corners, have their faces on the same side: no seam.)
NOTE_BORDER_SEAM = ("{count} of its edges lie on other boundary edges: an unmerged seam? merging by "
                    "distance joins them, and the holes on it can then be filled")
SEAM_BORDER_MIN = 2


def _seam_edges(mesh: Mesh) -> set[tuple[int, int]]:
    """The boundary half-edges ``(a, b)`` that another boundary half-edge runs back along, at
    the very positions of their ends, with its face on the other side of the edge. (Only the
    boundary vertices are compared, and faces looked up only for such pairs: on a 2M-face sheet
    with no seam, a few milliseconds.)"""
    bhe = mesh.boundary_halfedges
    if len(bhe) < 2 or not mesh.finite:
        return set()
    ids, inverse = np.unique(bhe.ravel(), return_inverse=True)
    p = mesh.v[ids]
    order = np.lexsort(p.T[::-1])
    new_position = np.concatenate([[True], np.any(p[order][1:] != p[order][:-1], axis=1)])
    if new_position.all():
        return set()  # (no two boundary vertices at one position)
    label = np.empty(len(ids), dtype=np.int64)
    label[order] = np.cumsum(new_position) - 1
    position = label[inverse.ravel()].reshape(-1, 2)
    m = int(label.max()) + 1
    forward = position[:, 0] * m + position[:, 1]
    backward = position[:, 1] * m + position[:, 0]
    order = np.argsort(forward, kind="stable")
    at = np.minimum(np.searchsorted(forward[order], backward), len(order) - 1)
    twin = order[at]
    hit = np.flatnonzero((forward[twin] == backward) & (bhe[twin, 0] != bhe[:, 1]))
    if not len(hit):
        return set()

    def apex(k: int) -> int:
        """The third corner of the face whose half-edge boundary half-edge ``k`` is."""
        a, b = int(bhe[k, 0]), int(bhe[k, 1])
        for tri in mesh.t[mesh.faces_of(np.array([a]))].tolist():
            i = tri.index(a)
            if tri[(i + 1) % 3] == b:
                return int(tri[(i + 2) % 3])
        return a

    a, b = mesh.v[bhe[hit, 0]], mesh.v[bhe[hit, 1]]
    edge = b - a
    length2 = np.maximum(np.einsum("ij,ij->i", edge, edge), 1e-300)

    def across(c: np.ndarray) -> np.ndarray:
        """From the edge to the points ``c``, square to it."""
        d = c - a
        return d - (np.einsum("ij,ij->i", d, edge) / length2)[:, None] * edge

    own = np.array([apex(int(k)) for k in hit])
    other = np.array([apex(int(k)) for k in twin[hit]])
    sides = np.einsum("ij,ij->i", across(mesh.v[own]), across(mesh.v[other]))
    return {(int(x), int(y)) for x, y in bhe[hit[sides < 0.0]].tolist()}


#: The note on a loop that fails with ``fill_outer_border`` on where it is the outer border of an
#: open sheet (one the default would skip): the patch over it would lie across the sheet itself,
#: which has no inside to close.
NOTE_BORDER_CAP = ("the loop is the outer border of an open sheet: a patch over it would lie on the sheet "
                   "itself, which has no inside to close")


#: The reason a hole fails whose islands on the surface no patch joins (the cut to one fails, say):
#: a patch passing them by would lie over them. (An island off the surface is passed by.)
REASON_ISLAND_UNJOINED = ("no patch joins the island inside (its border is loop {loop}), and one passing it by "
                          "would lie over it")


#: The reason a loop given twice (the same vertices, in any order) is skipped the second time,
#: before the first one's report index.
REPEATED_LOOP = "the same loop as loop "


#: A patch whose edges (those with a new end) are this much longer on average than an absolute
#: target length asks for says so in its report.
COARSER_NOTE_FACTOR = 1.5


def _coarser_than_asked(v: np.ndarray, pos: np.ndarray, first: int, tris: np.ndarray, opts: FillOptions) -> str:
    """The note for a patch well coarser than ``opts.target_edge_length`` (its new vertices
    ``pos`` numbered from ``first``, after the old ``v`` and earlier patches' new ones), or "".
    A rim's edges far longer than the length asked for can leave a small hole so: the front
    grows its rows from them, and they end before the lengths get there."""
    target = opts.target_edge_length * opts.edge_length_scale
    a, b = tris.ravel(), tris[:, [1, 2, 0]].ravel()
    new = (a >= len(v)) | (b >= len(v))
    if not new.any():
        return ""
    every = np.vstack([v, pos])
    a, b = a[new], b[new]
    a, b = np.where(a >= first, a - first + len(v), a), np.where(b >= first, b - first + len(v), b)
    mean = float(np.linalg.norm(every[a] - every[b], axis=1).mean())
    if mean <= COARSER_NOTE_FACTOR * target:
        return ""
    return (f"the patch's edges are {mean / target:.1f} times the length asked for on average ({mean:.3g} "
            f"against {target:.3g}): its rim's edges are much longer, and a hole this small ends before the "
            "lengths get there")


def _off_boundary(mesh: Mesh, loop: np.ndarray) -> str:
    """Why a loop asked for is no boundary loop of the mesh ("" if it is one): a step between
    two of its vertices that both lie on faces, but along no boundary edge (an edge with faces
    on both sides, or none). (A rim with no faces at all, a bare polygon, is filled as given.)"""
    return _off_edges(mesh.boundary, mesh.vf_ptr[1:] > mesh.vf_ptr[:-1], mesh.nonmanifold_vertices, loop)


def _off_edges(boundary: set[tuple[int, int]], on_faces: np.ndarray, fins: set[int], loop: np.ndarray) -> str:
    """:func:`_off_boundary` from the mesh's boundary half-edges, which vertices lie on faces,
    and the vertices on edges with more than two faces (:func:`_rim_problem` names those)."""
    if len(loop) < 3 or len(np.unique(loop)) < len(loop):  # (a rim through a vertex twice is split there)
        return ""
    here = on_faces[loop].tolist()
    steps = zip(loop.tolist(), np.roll(loop, -1).tolist(), here, np.roll(here, -1).tolist(), strict=True)
    off = [(a, b) for a, b, fa, fb in steps
           if fa and fb and (a, b) not in boundary and (b, a) not in boundary and not (a in fins and b in fins)]
    if not off:
        return ""
    a, b = off[0]
    return (f"the loop does not run along the mesh's boundary: {len(off)} of its {len(loop)} steps "
            f"{'are' if len(off) > 1 else 'is'} no boundary edge (the first from vertex {a} to {b})")


def _near_non_finite(mesh: Mesh, loop: np.ndarray) -> str:
    """Why the mesh round a rim cannot be read ("" if it can): a vertex of the two rings of
    faces round it (those the fairing and the frame take in) has a NaN or infinite coordinate."""
    if mesh.finite:
        return ""
    ring = np.unique(mesh.t[mesh.faces_of(loop)])
    ring = np.unique(mesh.t[mesh.faces_of(ring)])
    bad = ring[~np.isfinite(mesh.v[ring]).all(axis=1)]
    if not len(bad):
        return ""
    return f"a vertex of the faces round the rim has non-finite (NaN or infinite) coordinates (vertex {int(bad[0])})"


#: What became of the unmerged seams a hole's rim runs out along (core.pinches.zip_seams), after
#: the note that names them: zipped, the twins merged; the hole filled but the twins not merged
#: (then the cause); the hole not filled.
SEAM_ZIPPED = ": zipped, the twin vertices merged"
SEAM_OPEN = ": left out of the patch, the seam stays open: "
SEAM_LEFT = "; merging by distance joins the twin vertices"
SLIT_OPEN = ": left open: "

#: The reason a hole fails whose patch would run an edge the way an old face runs it.
REASON_ALONG_OLD = ("the patch would run an edge between two rim vertices the way a face of the mesh already runs "
                    "it (a stray face lies across the hole's rim there)")

#: The reason a 3-edge loop that is the border of one face is not filled.
REASON_LONE_FACE = ("the loop is the border of a single face (a loose triangle, joined to the mesh at its corners "
                    "at most): filling it would lay a second face on the same three corners")


def _closed_seams(mesh: Mesh, prior: list[tuple[np.ndarray, np.ndarray]], filled: tuple[np.ndarray, np.ndarray],
                  slivers: np.ndarray, opts: FillOptions, report: HoleReport) -> tuple[np.ndarray, np.ndarray] | None:
    """A part's patch with the sliver triangles that close its seams at near-coincident rim
    vertices (:func:`split_at_coincident`), its figures counting them; None (the hole failed,
    the report says why) if a sliver would fold back over an old face or cross the mesh or a
    patch."""
    pos, tris = filled
    if any(not sliver_fold(mesh, sliver) < SLIVER_FOLD for sliver in slivers):
        report.status = FAILED
        report.reason = ("the sliver that would close the gap between two near-coincident rim vertices folds back "
                         "over the face beside it")
        return None
    if opts.check_intersections and cuts_through(mesh, [*prior, (pos, tris)], np.zeros((0, 3)), slivers, itself=False):
        report.status = FAILED
        report.reason = "the sliver that would close the gap between two near-coincident rim vertices cuts through the mesh"
        return None
    tris = np.vstack([tris, slivers])
    at = position_lookup(mesh, prior, pos)
    ids, local = np.unique(tris, return_inverse=True)
    set_quality(report, at(ids[:, None])[:, 0], local.reshape(-1, 3))
    report.triangles = len(tris)
    return pos, tris


#: Meshes whose largest coordinate lies outside 2^-UNIT_RANGE .. 2^UNIT_RANGE (about 1e-18 ..
#: 1e18) are filled scaled by a power of two to a largest coordinate near 1: the geometry's
#: squares and products would underflow or overflow (a rim of 1e-155: "float division by zero";
#: of 1e160: "zero-length rim edge"). Inside the range nothing is scaled.
UNIT_RANGE = 60


def _unit_scale(v: np.ndarray) -> float:
    """The power of two :data:`UNIT_RANGE` scales ``v`` by (1.0 for a mesh of ordinary size)."""
    finite = v[np.isfinite(v).all(axis=1)] if len(v) else v
    largest = float(np.abs(finite).max()) if finite.size else 0.0
    if largest == 0.0 or 2.0 ** -UNIT_RANGE <= largest <= 2.0 ** UNIT_RANGE:
        return 1.0
    exponent = math.frexp(largest)[1]
    return float(2.0 ** -exponent) if abs(exponent) <= 1000 else 1.0  # (2^-exponent itself in range)


def fill_holes(
    vertices: np.ndarray,
    triangles: np.ndarray,
    loops: Sequence[Sequence[int] | np.ndarray] | None = None,
    options: FillOptions | None = None,
    progress: Progress | None = None,
    cancel: Callable[[], bool] | None = None,
    planes: Sequence[Plane] | None = None,
    through: Sequence[int] | np.ndarray | None = None,
    island_loops: Sequence[Sequence[int] | np.ndarray] | None = None,
) -> FillResult:
    """Fill holes of a triangle mesh with the EAFM advancing front.

    Args:
        vertices: ``(n, 3)`` positions (any real dtype; used as float64).
        triangles: ``(m, 3)`` integer vertex indices. Only the faces around the holes matter;
            passing the whole mesh is fine. A face wound against most of its part (turned over)
            is taken as wound as the rest (:func:`core.loops.wound_alike`); it is left as it is,
            and the reports of the holes at it say so. A patch is wound as most of the faces on
            its rim's edges are (:data:`NOTE_TURNED_ROUND`).
        loops: the holes to fill, each an ordered sequence of vertex indices in the direction of
            the mesh's boundary half-edges (of the mesh so wound; one that runs against most of
            them is taken the other way round). ``None`` traces every boundary loop and leaves the outer
            borders of open sheets alone unless ``options.fill_outer_border`` is set (one per
            connected part: see :func:`core.loops.outer_borders`). With loops given (and no
            ``planes``), the borders of islands inside them (:func:`core.loops.islands`) that are
            not among them are taken too, after them, so that ``options.join_islands`` joins
            them: their reports follow those of the loops given.
        options: see :class:`core.options.FillOptions`.
        progress: called as ``progress(holes_done, holes_total)`` after each hole.
        cancel: asked (no arguments) between holes and at checkpoints inside each; once it
            returns ``True`` the fill stops and raises :class:`core.Cancelled`, returning nothing
            (see :mod:`core.cancel`). It may be called from the thread the fill runs in.
        planes: mirror planes of a model built as one part and mirrored (Blender's Mirror
            modifier), each ``(a point on it (3,), its normal (3,), the distance within which a
            vertex is on it)``. A loop on a plane is the mirror's seam: skipped. A hole that
            opens onto one plane (a rim edge on it) is filled as the mirrored mesh has it, and its
            patch cut at the plane: the half on the mesh's side is returned, its border on the
            plane new vertices that the mirror joins to their images (see :mod:`core.mirror`).
            Every other hole is filled as the mirrored mesh has it too, so that its patch is
            checked against the mirror's half as well. One report per loop, in order.
        through: with ``planes``, vertex ids (a selection): a loop that opens onto a plane is the
            seam and every hole on it, so only its stretches off the plane that pass through one
            of these are filled (the others are left open and its report says so).
        island_loops: with ``loops`` given, the boundary loops that may be joined as islands
            inside them (see ``loops``), taken round and split as loops are; ``None``: every
            other loop of the mesh. A hole with an island inside whose border is not among them
            fails (:data:`REASON_ISLAND_HELD`), rather than have a patch laid over the island.
            (The add-on gives the visible loops it did not choose: an island with hidden faces
            is not joined.) With ``planes``, islands are sought so only inside the holes given
            that touch no plane, and an island held back fails its hole as cutting through it.

    Returns:
        A :class:`core.report.FillResult`. Data problems (degenerate, self-intersecting or
        non-finite rims, holes too large, ...) never raise: the hole's report says why it was
        skipped or failed. Arrays of the wrong shape or dtype raise ``ValueError``.
    """
    if options is not None and not isinstance(options, FillOptions):
        raise ValueError(f"options must be a core.FillOptions (or None for the defaults), got {type(options).__name__}")
    scale = _unit_scale(_as_vertices(vertices))
    if scale != 1.0:
        # a mesh far from ordinary sizes is filled at one: scaled by a power of two, which
        # changes no digit of any coordinate, and the new vertices scaled back
        opts = options or FillOptions()
        result = fill_holes(_as_vertices(vertices) * scale, triangles, loops,
                            replace(opts, target_edge_length=opts.target_edge_length * scale), progress, cancel,
                            planes and [(at * scale, normal, tol * scale) for at, normal, tol in _as_planes(planes)],
                            through, island_loops)
        result.vertices = result.vertices / scale
        return result
    with watching(cancel):
        if planes:
            v = _as_vertices(vertices)
            t = _as_triangles(triangles, len(v))
            # (loops given: the fill in the mirrored mesh sees faces turned over, and sets them
            # right in given loops; the loops traced here must see them first: one sort of the
            # half-edges tells whether any edge is run twice one way, and gives the loops)
            seen, turned = t, np.zeros(len(t), dtype=bool)
            if loops is None:
                boundary, bad = edge_census(t)
                if len(bad):
                    seen, turned = wound_alike(t)
                given = trace_loops(seen) if turned.any() else trace_loops(t, boundary)
            else:
                given = _as_loops(loops, len(v))
                edges, fin_edges = edge_census(seen)
                if len(fin_edges):  # (judged on the faces as the fill sees them: turned faces turned)
                    edges, fin_edges = edge_census(wound_alike(seen)[0])
                on_faces = np.zeros(len(v), dtype=bool)
                on_faces[seen.ravel()] = True
                boundary_set = {(int(a), int(b)) for a, b in edges.tolist()}
                fins = set(fin_edges.ravel().tolist())
                off = {k: why for k, loop in enumerate(given) if (why := _off_edges(boundary_set, on_faces, fins, loop))}
                given_loops = given
                given = [np.zeros(0, dtype=np.int64) if k in off else loop for k, loop in enumerate(given)]
                opts = options or FillOptions()
                if opts.join_islands and not opts.fill_outer_border:
                    extra = _islands_off_planes(v, seen, given, _as_planes(planes), island_loops)
                    given, given_loops = given + extra, given_loops + extra
            result = fill_plane_by_plane(v, seen, given, _as_planes(planes), options or FillOptions(), progress,
                                         _fill_holes, None if through is None else np.asarray(through, dtype=np.int64).ravel())
            if loops is not None:
                for k, why in off.items():  # (handed in empty, to be reported so)
                    result.holes[k] = HoleReport(index=k, status=FAILED, reason=why, boundary_edges=len(given_loops[k]),
                                                 loop=given_loops[k].tolist())
            _wind_as_rims(result, seen, turned, len(v))
            if turned.any():
                result.turned = np.flatnonzero(turned)
            return result
        return _fill_holes(vertices, triangles, loops, options, progress,
                           island_loops=None if island_loops is None else _as_loops(island_loops, len(_as_vertices(vertices))))


#: What a hole's report says where faces at its rim are wound against the faces beyond them
#: (the engine took them as turned over: :func:`core.loops.wound_alike`); ``TURNED`` is in every
#: such note. Where most of the faces on the rim's edges are such faces (the hole lies in a region
#: turned over), the patch is wound as they are (``NOTE_TURNED_ROUND``), else as the others
#: (``NOTE_TURNED``): either way it agrees with most of the faces it meets.
TURNED = "wound against the faces beyond them"
NOTE_TURNED = ("faces at the rim are " + TURNED + ", left as they were: the patch is wound as the other "
               "faces at the rim are (recalculating the normals makes them agree)")
NOTE_ISLAND_AGAINST = ("the island's faces are wound against the patch that joins it, left as they were "
                       "(recalculating the normals makes them agree)")
NOTE_TURNED_ROUND = ("the faces round the hole are mostly " + TURNED + ", left as they were: the patch is "
                     "wound as they are (recalculating the normals makes them agree)")


def _along_boundary(loops: list[np.ndarray], boundary: set[tuple[int, int]]) -> list[np.ndarray]:
    """The loops asked for, each turned round if most of its steps run against the boundary
    half-edges of the mesh as the engine sees it (a loop traced where other faces were taken to
    be the turned ones)."""
    out = []
    for loop in loops:
        steps = list(zip(loop.tolist(), np.roll(loop, -1).tolist(), strict=True))
        along = sum((a, b) in boundary for a, b in steps)
        against = sum((b, a) in boundary for a, b in steps)
        out.append(loop[::-1].copy() if against > along else loop)
    return out


def _islands_off_planes(v: np.ndarray, t: np.ndarray, given: list[np.ndarray], planes: list[Plane],
                        island_loops: Sequence[Sequence[int] | np.ndarray] | None) -> list[np.ndarray]:
    """With mirror planes and loops given: the borders of islands inside the holes given that
    touch no plane, themselves touching none (:func:`_islands_not_asked`; of ``island_loops``
    if given), to be filled with them, as without planes. (Islands in a hole that opens onto a
    plane are sought only among the loops given.)"""
    def off(loop: np.ndarray) -> bool:
        return len(loop) >= 3 and not any(on_plane(v[loop], plane).any() for plane in planes)

    holes = [loop for loop in given if off(loop)]
    if not holes:
        return []
    mesh = Mesh(v, t)
    if island_loops is None:
        candidates = [lp for lp in trace_loops(t, mesh.boundary_halfedges) if off(lp)]
    else:
        candidates = [lp for lp in _along_boundary(_as_loops(island_loops, len(v)), mesh.boundary) if off(lp)]
    found = _islands_not_asked(v, t, mesh, holes, [False] * len(holes), lambda: candidates)
    return [loop for loop, _ in found]


def _turned_islands(v: np.ndarray, t: np.ndarray, loops: list[np.ndarray], island_in: dict[int, int]) -> np.ndarray:
    """The faces of the islands (``island_in``: island loop -> the hole it lies in) that are
    wound against the surface round their hole: a hole's rim runs round it the other way than
    an island's border runs round the island, as seen along the hole's vector area, when the two
    are wound alike."""
    flip = np.zeros(len(t), dtype=bool)
    against = [k for k, j in island_in.items()
               if float(loop_vector_area(v[loops[k]]) @ loop_vector_area(v[loops[j]])) > 0.0]
    if against:
        label = vertex_components(t, len(v))
        flip = np.isin(label[t[:, 0]], label[[int(loops[k][0]) for k in against]])
    return flip


def _islands_not_asked(v: np.ndarray, t: np.ndarray, mesh: Mesh, asked: list[np.ndarray], border: list[bool],
                       candidates: Callable[[], list[np.ndarray]]) -> list[tuple[np.ndarray, int]]:
    """Of the loops ``candidates()`` gives (the mesh's own, or those the caller allows), those not
    among the loops ``asked`` for that ring an island inside one of the holes asked for (not
    flagged in ``border``; :func:`core.loops.islands`). Asked only if some boundary vertex not on
    a loop asked for, in another connected part than the hole's, lies within a hole's reach
    (each hole's reach searched in the boundary vertices sorted along x, without those of the
    part most of them are on for the holes in that part: 166 slits of 1,982 edges given in a
    1.3M-face sheet, 3.5 s -> 0.3 s).
    Returns ``(island loop, the index in asked of the hole it lies in)`` pairs."""
    hole_ids = [k for k, (loop, b) in enumerate(zip(asked, border, strict=True)) if not b and len(loop) >= 3]
    holes = [asked[k] for k in hole_ids]
    if not holes or not len(mesh.boundary_halfedges):
        return []
    on_asked = np.zeros(len(v), dtype=bool)
    for loop in asked:
        on_asked[loop] = True
    rest = np.unique(mesh.boundary_halfedges)
    rest = rest[~on_asked[rest]]
    if not len(rest):
        return []
    label = vertex_components(t, len(v))
    # the part most of those vertices are on (a scan's sheet, with its outer border): the holes
    # in it look only among the others' (long holes along x would each scan most of the sheet)
    main = int(np.argmax(np.bincount(label[rest])))
    pools: dict[bool, tuple[np.ndarray, np.ndarray]] = {}
    near = np.zeros(len(v), dtype=bool)  # boundary vertices of other parts within a hole's reach
    for loop in holes:
        in_main = bool(label[loop[0]] == main)
        if in_main not in pools:
            pool = rest[label[rest] != main] if in_main else rest
            pool = pool[np.argsort(v[pool, 0], kind="stable")]
            pools[in_main] = pool, v[pool, 0]
        pool, xs = pools[in_main]
        rim = v[loop]
        centre = rim.mean(axis=0)
        reach = float(np.linalg.norm(rim - centre, axis=1).max())
        lo, hi = np.searchsorted(xs, [centre[0] - reach, centre[0] + reach], side="left")
        if hi <= lo:
            continue
        ids = pool[lo:hi]
        d = v[ids] - centre
        ids = ids[np.einsum("ij,ij->i", d, d) <= reach * reach]
        near[ids[label[ids] != label[loop[0]]]] = True
    if not near.any():
        return []
    every = candidates()
    others = [lp for lp in every if len(lp) >= 3 and near[lp].any() and not on_asked[lp].all()]
    if not others:
        return []
    # (an island's border is the outer border of its piece; a hole in the island is none)
    flags = outer_borders(v, t, others, all_loops=every, faces_by_vertex=(mesh.vf_ptr, mesh.vf_faces))
    found = islands(v, t, holes + others, [False] * len(holes) + flags)
    return [(others[k - len(holes)], hole_ids[found[k]]) for k in sorted(found)]


def _wind_as_rims(result: FillResult, t: np.ndarray, turned: np.ndarray, n: int) -> None:
    """Wind each patch as most of the old faces it meets along its rim are, and say so where it
    meets faces the engine took as turned over (``turned``, of the faces ``t`` as it saw them:
    :func:`core.loops.wound_alike`). The patch is made to agree with ``t``; where most of the
    rim faces it meets are turned ones (a hole in a region turned over), it is turned over too
    (:data:`NOTE_TURNED_ROUND`), else it is left (:data:`NOTE_TURNED`). The faces of islands it
    joins (separate pieces, whose winding says nothing of the surface round the hole) do not
    count; an island whose faces the patch then runs against gets a note of its own."""
    if not turned.any() or not len(result.triangles):
        return
    ptr, faces = vertex_faces(t, n)
    keys = (t * n + t[:, [1, 2, 0]]).ravel()  # the faces' half-edges, as the engine saw them
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    over = np.zeros(len(result.triangles), dtype=bool)
    for number, report in enumerate(result.holes):
        mine = np.flatnonzero(result.triangle_hole == number)
        if report.status != FILLED or not len(mine):
            continue
        # (one report may hold several patches, the holes on one mirror seam: each its own)
        piece = label_components(*edge_neighbours(result.triangles[mine]), len(mine))
        notes: set[str] = set()
        for label in np.unique(piece).tolist():
            _wind_piece(result, mine[piece == label], report, t, turned, n, sorted_keys, order, (ptr, faces),
                        over, notes)
        for note in sorted(notes):
            report.reason = f"{report.reason} ({note})" if report.reason else note
    if over.any():
        result.triangles[over] = result.triangles[over][:, ::-1]


def _wind_piece(result: FillResult, which: np.ndarray, report: HoleReport, t: np.ndarray, turned: np.ndarray,
                n: int, sorted_keys: np.ndarray, order: np.ndarray, by_vertex: tuple[np.ndarray, np.ndarray],
                over: np.ndarray, notes: set[str]) -> None:
    """:func:`_wind_as_rims` for one connected piece of a report's patch (its triangles
    ``which``): marks them in ``over`` to turn over, and adds the hole's note to ``notes``."""
    ptr, faces = by_vertex
    tris = result.triangles[which]
    a, b = tris.ravel(), tris[:, [1, 2, 0]].ravel()
    old = (a < n) & (b < n)
    wanted = b[old] * n + a[old]  # (the face across a patch edge runs it the other way)
    at = np.minimum(np.searchsorted(sorted_keys, wanted), len(sorted_keys) - 1)
    met = np.unique(order[at[sorted_keys[at] == wanted]] // 3)
    island_vertices = [np.asarray(result.holes[j].loop, dtype=np.int64) for j in report.islands]
    loop = np.unique(np.concatenate([a[a < n], b[b < n]]))  # (the piece's old vertices: its rim's ...)
    if island_vertices:
        loop = np.setdiff1d(loop, np.concatenate(island_vertices))  # (... less the islands')
    if not turned[met].any() and not turned[faces_at(ptr, faces, loop)].any():
        return
    on_island = (np.isin(t[met], np.concatenate(island_vertices)).any(axis=1) if island_vertices
                 else np.zeros(len(met), dtype=bool))
    rim = met[~on_island]
    round_ = 2 * np.count_nonzero(turned[rim]) > len(rim)
    over[which] = round_
    if turned[faces_at(ptr, faces, loop)].any():  # (at a rim vertex, if not on a rim edge)
        notes.add(NOTE_TURNED_ROUND if round_ else NOTE_TURNED)
    for j, ring in zip(report.islands, island_vertices, strict=True):
        island_faces = met[on_island & np.isin(t[met], ring).any(axis=1)]
        if len(island_faces) and np.any(turned[island_faces] != round_):  # (against the island's own winding)
            if NOTE_ISLAND_AGAINST not in result.holes[j].reason:
                result.holes[j].add_note(NOTE_ISLAND_AGAINST)


def _as_planes(planes: Sequence[Plane]) -> list[Plane]:
    out = []
    for k, plane in enumerate(planes):
        try:
            at, normal, tol = plane
            at = np.asarray(at, dtype=np.float64).reshape(3)
            normal = np.asarray(normal, dtype=np.float64).reshape(3)
            tol = float(tol)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"plane {k} must be (a point (3,), a normal (3,), a distance), got {plane!r}") from exc
        length = float(np.linalg.norm(normal))
        if not (np.all(np.isfinite(at)) and np.isfinite(length) and length > 0.0 and tol >= 0.0):
            raise ValueError(f"plane {k} needs a finite point, a non-zero normal and a distance >= 0")
        out.append((at, normal / length, tol))
    return out


def _fill_holes(vertices: np.ndarray, triangles: np.ndarray, loops: Sequence[Sequence[int] | np.ndarray] | None,
                options: FillOptions | None, progress: Progress | None, origin: list[int] | None = None,
                island_loops: list[np.ndarray] | None = None) -> FillResult:
    """:func:`fill_holes` without planes. ``origin``, if given, gets for each report the index of
    the loop it came from (a loop split at coincident vertices gives several)."""
    start = time.perf_counter()
    opts = options or FillOptions()
    v = _as_vertices(vertices)
    t = _as_triangles(triangles, len(v))
    mesh = Mesh(v, t)
    turned = np.zeros(len(t), dtype=bool)
    if mesh.miswound_vertices:  # (a mesh wound alike has none: it pays nothing for this)
        t, turned = wound_alike(t)
        if turned.any():
            mesh = Mesh(v, t)
    given = trace_loops(t, mesh.boundary_halfedges) if loops is None else _along_boundary(_as_loops(loops, len(v)),
                                                                                        mesh.boundary)
    split: list[tuple[np.ndarray, str]] = []
    pinches: list[tuple[list[int], list[tuple[int, int]]]] = []  # per split loop: its parts, its pairs
    seams: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # hole -> slivers closing its gaps, its border
    unzipped: dict[int, np.ndarray] = {}  # hole -> its loop before a seam was zipped (core.pinches.zip_seams)
    seam_pairs: dict[int, list[tuple[int, int]]] = {}  # ... and the seam's twin pairs
    off_boundary: dict[int, str] = {}  # report -> why the loop asked for is no boundary loop
    held: dict[int, int] = {}  # hole -> a vertex of an island inside it that may not be joined
    seen_loops: dict[frozenset[int], int] = {}  # (loops given: each vertex set once)
    repeated: dict[int, int] = {}  # report -> the report of the loop given before it with its vertices
    for number, loop in enumerate(given):
        if loops is not None and origin is None and (off := _off_boundary(mesh, loop)):
            off_boundary[len(split)] = off
            split.append((loop, ""))
            continue
        if loops is not None and len(loop):
            earlier = seen_loops.setdefault(frozenset(loop.tolist()), len(split))
            if earlier != len(split):
                repeated[len(split)] = earlier
                split.append((loop, ""))
                if origin is not None:
                    origin.append(number)
                continue
        parts, pairs, closing = split_at_coincident(mesh, loop)
        if len(parts) == 1 and len(parts[0][0]) < len(loop):
            unzipped[len(split)] = loop
            seam_pairs[len(split)] = pairs
        if pairs:
            pinches.append((list(range(len(split), len(split) + len(parts))), pairs))
        seams.update({len(split) + n: seam for n, seam in closing.items()})
        split += parts
        if origin is not None:
            origin += [number] * len(parts)
    hole_loops = [loop for loop, _ in split]
    notes = [note for _, note in split]
    patch_of: dict[int, np.ndarray] = {}
    new_vertices: list[np.ndarray] = []
    new_triangles: list[np.ndarray] = []
    tri_hole: list[np.ndarray] = []
    vert_hole: list[np.ndarray] = []
    reports: list[HoleReport] = []
    prior = Patches(mesh)
    next_index = len(v)

    traced: list[tuple[np.ndarray, list[tuple[int, int]] | None]] = []  # (see mesh_loops)

    def mesh_loops() -> list[np.ndarray]:
        """The mesh's own loops, split as the loops asked for are (for the outer-border test and
        the islands' search; traced once). ``traced`` gets each with the twin pairs of the seams
        zipped in it (``None`` where its loop was split into several or not at all)."""
        if not traced:
            for lp in trace_loops(t, mesh.boundary_halfedges):
                parts, pairs, _ = split_at_coincident(mesh, lp)
                zipped = len(parts) == 1 and len(parts[0][0]) < len(lp)
                traced.extend((part, pairs if zipped else None) for part, _ in parts)
        return [part for part, _ in traced]

    border = (outer_borders(v, t, hole_loops, all_loops=hole_loops if loops is None else mesh_loops,
                            faces_by_vertex=(mesh.vf_ptr, mesh.vf_faces))
              if not opts.fill_outer_border else [False] * len(hole_loops))
    if loops is not None and origin is None and opts.join_islands and not opts.fill_outer_border:
        # islands inside the holes asked for, whose borders were not asked for (the rim alone
        # selected in Blender): their loops follow the loops asked for, so that they are joined
        # (else the patch would be laid over them, and fail for cutting through them)
        # (the caller's island loops as the mesh's own are traced: along the boundary, split at
        # coincident vertices; an island the caller holds back, in Blender one with hidden faces,
        # is not joined, nor is a patch laid over it: its hole fails)
        joinable = None if island_loops is None else {
            frozenset(part.tolist()) for lp in _along_boundary(island_loops, mesh.boundary)
            for part, _ in split_at_coincident(mesh, lp)[0]}
        for extra, j in _islands_not_asked(v, t, mesh, list(hole_loops), border, mesh_loops):
            if joinable is None or frozenset(extra.tolist()) in joinable:
                # (an island's border with an unmerged seam running in is zipped, as a loop
                # asked for is: the seam's twins merge if the island is joined)
                twins = next((found for part, found in traced if part is extra), None)
                if twins:
                    seam_pairs[len(hole_loops)] = twins
                    pinches.append(([len(hole_loops)], twins))
                hole_loops.append(extra)
                notes.append("")
                border.append(True)
            else:
                held.setdefault(j, int(extra.min()))
    island_in = islands(v, t, hole_loops, border)  # island loop -> the hole it lies in
    flip = _turned_islands(v, t, hole_loops, island_in)
    if flip.any():
        # an island wound against the surface round its hole (a separate piece of a messy scan,
        # which no edge ties to that surface's winding) is taken as turned over too
        t = t.copy()
        t[flip] = t[flip][:, ::-1]
        turned |= flip
        mesh = Mesh(v, t)
        prior = Patches(mesh)
        for k in island_in:
            if flip[mesh.faces_of(hole_loops[k][:1])].any():  # (from its lowest vertex, as traced)
                back = hole_loops[k][::-1]
                hole_loops[k] = np.roll(back, -int(np.argmin(back)))
    inside: dict[int, list[int]] = {}
    for k, j in island_in.items():
        inside.setdefault(j, []).append(k)
    joined: dict[int, int] = {}
    not_joined: dict[int, str] = {}  # island -> why it could not be joined
    # the vertices the boundary leaves more than once (bow-ties), where faces may hang into a hole
    pinched = np.bincount(mesh.boundary_halfedges[:, 0].ravel(), minlength=len(v)) > 1
    non_finite: np.ndarray | None = None  # (the vertices with NaN or infinite coordinates, if needed)
    on_twins: set[tuple[int, int]] | None = None  # (the boundary half-edges on a seam: _seam_edges, if needed)
    for k, loop in enumerate(hole_loops):
        checkpoint()
        t0 = time.perf_counter()
        border_loop = seams[k][1] if k in seams else loop
        tried = False  # (whether a patch was tried: a failure in a mesh with NaN vertices may be theirs)
        report = HoleReport(index=k, status=FAILED, reason="", boundary_edges=len(border_loop), loop=border_loop.tolist())
        reports.append(report)
        slit = k in unzipped and len(loop) < 3
        problem = "" if slit else off_boundary.get(k) or _rim_problem(mesh, loop)
        if slit:
            # a slit: the loop is nothing but an unmerged seam, which merging its twins closes (no
            # patch; the welds are listed below, with the other pinches')
            report.loop, report.boundary_edges = unzipped[k].tolist(), len(unzipped[k])
            report.status = FILLED
            patch_of[k] = np.zeros((0, 3), dtype=np.int64)
        elif problem:
            report.status = SKIPPED if len(loop) < 3 else FAILED
            report.reason = problem
        elif len(loop) == 3 and len(on_old_faces(mesh, loop[None])):
            report.status = SKIPPED
            report.reason = REASON_LONE_FACE
        elif border[k]:  # (before the size limit: an outer border is no hole that is too large)
            report.status = SKIPPED
            report.reason = REASON_OUTER_BORDER
            if on_twins is None:
                on_twins = _seam_edges(mesh)
            if on_twins and (count := sum((int(p), int(q)) in on_twins
                                          for p, q in zip(loop.tolist(), np.roll(loop, -1).tolist(), strict=True))
                             ) >= SEAM_BORDER_MIN:
                report.add_note(NOTE_BORDER_SEAM.format(count=count))
        elif opts.max_hole_edges and len(border_loop) > opts.max_hole_edges:
            report.status = SKIPPED
            seam = f" ({len(unzipped[k])} along the mesh's boundary)" if k in unzipped else ""
            report.reason = f"the hole has {len(border_loop)} rim edges{seam}, more than the limit of {opts.max_hole_edges}"
        elif k in repeated:
            report.status = SKIPPED
            report.reason = f"{REPEATED_LOOP}{repeated[k]}, given again (filled once)"
        elif k in held:
            report.reason = REASON_ISLAND_HELD.format(vertex=held[k])
        elif (hanging := _hanging_inside(mesh, loop, pinched)) is not None:
            report.reason = REASON_HANGING.format(vertex=hanging)
        elif unreadable := _near_non_finite(mesh, loop) or next(
                (f"{bad} (round the island inside, loop {j})" for j in inside.get(k, [])
                 if (bad := _near_non_finite(mesh, hole_loops[j]))), ""):
            report.reason = unreadable
        else:
            tried = True
            try:
                filled = None
                candidates = {j: hole_loops[j] for j in inside.get(k, []) if not _rim_problem(mesh, hole_loops[j])}
                on_surface: list[int] = []
                if opts.join_islands and candidates:
                    filled, taken, why = fill_with_islands(mesh, loop, candidates, opts, report, next_index, prior)
                    not_joined.update(why)
                    if filled is not None:
                        joined.update(dict.fromkeys(taken, k))
                        report.islands = taken
                    else:  # (an island on the surface the patch takes would lie under it)
                        on_surface = [j for j, reason in why.items() if reason != ISLAND_OFF_SURFACE]
                if on_surface:
                    report.status, report.reason = FAILED, REASON_ISLAND_UNJOINED.format(loop=on_surface[0])
                elif filled is None:
                    filled = fill_one(mesh, loop, opts, report, next_index, prior)
            except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
                filled = None
                report.status, report.reason = FAILED, f"numerical failure: {exc}"
            on_old = "" if filled is None else (
                "the patch would lay a triangle on the three corners of an old face" if len(on_old_faces(mesh, filled[1]))
                else REASON_ALONG_OLD if along_old_faces(mesh, filled[1]) else "")
            if on_old:
                filled = None
                report.status, report.reason = FAILED, on_old
            if filled is not None and k in seams:
                filled = _closed_seams(mesh, prior, filled, seams[k][0], opts, report)
            if filled is not None:
                pos, tris = filled
                if opts.target_edge_length > 0.0 and (note := _coarser_than_asked(v, pos, next_index, tris, opts)):
                    report.add_note(note)
                if not opts.fill_outer_border and k not in seams and (turns := turning(v, t[mesh.faces_of(loop)], loop)) is not None \
                        and abs(turns) < TUBE_END_TURNING:
                    report.add_note(NOTE_TUBE_END)
                new_vertices.append(pos)
                new_triangles.append(tris)
                prior.append((pos, tris))
                tri_hole.append(np.full(len(tris), k, dtype=np.int64))
                patch_of[k] = tris
                vert_hole.append(np.full(len(pos), k, dtype=np.int64))
                next_index += len(pos)
        if tried and report.status == FAILED and opts.fill_outer_border and outer_borders(
                v, t, [loop], all_loops=hole_loops, faces_by_vertex=(mesh.vf_ptr, mesh.vf_faces))[0]:
            report.add_note(NOTE_BORDER_CAP)
        if tried and report.status == FAILED and not mesh.finite and "non-finite" not in report.reason:
            if non_finite is None:
                non_finite = np.flatnonzero(~np.isfinite(v).all(axis=1))
            report.add_note(f"the mesh has vertices with non-finite (NaN or infinite) coordinates, which may be in "
                            f"the way (vertex {int(non_finite[0])})")
        if report.status != FILLED:  # (figures a failed attempt may have left)
            report.new_vertices = report.triangles = report.lattice_triangles = 0
            report.min_angle_deg = report.mean_skewness = report.max_skewness = report.skewed_share = None
            if k in unzipped:  # (left open, its seam too: the loop as the mesh has it)
                report.loop, report.boundary_edges = unzipped[k].tolist(), len(unzipped[k])
                notes[k] += SEAM_LEFT
        if notes[k]:
            report.reason = f"{report.reason} ({notes[k]})" if report.reason else notes[k]
        report.seconds = time.perf_counter() - t0
        if progress is not None:
            progress(k + 1, len(hole_loops))
    for k in joined:  # (a joined island's border is a filled part with no patch of its own: its seams' twins merge)
        patch_of.setdefault(k, np.zeros((0, 3), dtype=np.int64))
    if opts.weld_pinches:
        list_welds(mesh, pinches, hole_loops, patch_of, reports)
    for k, pairs in seam_pairs.items():  # (what became of a filled hole's zipped seam: see split_at_coincident)
        if reports[k].status == FILLED:
            welded = {(a, b) for a, b in reports[k].welds}
            cause = "weld_pinches is off" if not opts.weld_pinches else "merging the twin vertices would not leave a clean mesh"
            zipped = all((max(p), min(p)) in welded for p in pairs)
            if len(hole_loops[k]) < 3 and not zipped:  # (a slit: nothing else was done)
                reports[k].status = SKIPPED if not opts.weld_pinches else FAILED
                reports[k].welds = []
                reports[k].reason += SLIT_OPEN + cause
            else:
                reports[k].reason += SEAM_ZIPPED if zipped else SEAM_OPEN + cause
    for k, j in island_in.items():
        if k in joined:
            reports[k].status = FILLED
            reports[k].reason = f"the border of an island inside hole {j}, whose patch joins it to the surface around"
            if k in seam_pairs:  # (an unmerged seam running into the island, zipped as a hole's)
                pairs = seam_pairs[k]
                reports[k].loop, reports[k].boundary_edges = hole_loops[k].tolist(), len(hole_loops[k])
                welded = {(a, b) for a, b in reports[k].welds}
                edges = f"{len(pairs)} edge{'s' if len(pairs) > 1 else ''}"
                reports[k].reason += f" (an unmerged seam of {edges} runs into the island" + (
                    SEAM_ZIPPED if all((max(p), min(p)) in welded for p in pairs) else
                    SLIT_OPEN + ("weld_pinches is off" if not opts.weld_pinches
                                 else "merging the twin vertices would not leave a clean mesh") + SEAM_LEFT) + ")"
            note = f"the patch joins the island inside (its border is loop {k})"
        else:
            reports[k].reason += f" (the border of an island inside hole {j}, a separate piece of surface)"
            note = f"an island lies inside (its border is loop {k})"
            if reports[j].status == FILLED:
                note += "; the patch does not join it"
            if not_joined.get(k):
                note += f" (joining it failed: {not_joined[k]})"
        reports[j].add_note(note)
    result = FillResult.assembled(new_vertices, new_triangles, tri_hole, vert_hole, reports, time.perf_counter() - start)
    _wind_as_rims(result, t, turned, len(v))
    result.turned = np.flatnonzero(turned)
    return result


def interpolate_new_values(
    vertices: np.ndarray, triangles: np.ndarray, result: FillResult, values: np.ndarray, smooth: bool = False
) -> np.ndarray:
    """Values for the new vertices, interpolated harmonically from the rim.

    ``triangles`` are the mesh's faces as passed to :func:`fill_holes` (the patch alone is read
    from ``result``). ``values`` is ``(n, d)`` per old vertex (only the old vertices the
    patches use are read: the rims, and the borders of joined islands; others may be NaN), e.g.
    UV coordinates or colours. Cotangent weights of the filled 3D patch make the interpolation
    reproduce values that vary linearly over the surface (exactly where no triangle is obtuse:
    negative weights are clamped at zero). Returns ``(k, d)``.

    ``smooth``: bi-harmonic instead, with the old faces round each rim (the values of their
    vertices are read too), as the patch itself is faired: a displacement of the mesh that is
    affine in space (a shape key that scales, squashes or shears the part round the hole)
    carries over to the patch about as it moves the surface, where a harmonic one would flatten
    it across a curved patch.
    """
    v = _as_vertices(vertices)
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim != 2 or len(vals) != len(v):
        raise ValueError(f"values must have shape ({len(v)}, d), got {vals.shape}")
    n = len(v)
    out = np.zeros((len(result.vertices), vals.shape[1]))
    all_pos = np.vstack([v, result.vertices])
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if smooth and len(result.triangles):
        # the old faces round every rim, found once for all holes
        on_rim = np.zeros(n, dtype=bool)
        old = result.triangles[result.triangles < n]
        on_rim[old] = True
        t = t[on_rim[t].any(axis=1)]
    for hole in range(len(result.holes)):
        tris = result.triangles[result.triangle_hole == hole]
        new = np.flatnonzero(result.vertex_hole == hole)
        if len(new) == 0:
            continue
        if smooth:
            rim = np.zeros(n, dtype=bool)
            rim[tris[tris < n]] = True
            tris = np.vstack([tris, t[rim[t].any(axis=1)]])
        ids, inverse = unique_ids(tris)
        local_tris = inverse.reshape(-1, 3)
        free = ids >= n
        known = np.zeros((len(ids), vals.shape[1]))
        known[~free] = vals[ids[~free]]
        order = 2 if smooth else 1
        chains = _open_border(result.triangles[result.triangle_hole == hole], n)
        loose = None
        if chains and smooth and vals.shape[1] % 3 == 0:
            # (displacements: along the border only their part across the plane is pinned, the
            # rest is as the solve without pins gives it, which follows the surface better)
            loose = known.copy()
            loose[free] = _interpolated(all_pos[ids], local_tris, known, free, order)
        for chain in chains:
            # new points on the patch's own border (where it was cut at a mirror plane): values
            # along it from one old end to the other, so that the mirror's image meets them
            at = all_pos[chain]
            run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(at, axis=0), axis=1))])
            share = run / run[-1] if run[-1] > 0.0 else np.linspace(0.0, 1.0, len(chain))
            where = np.searchsorted(ids, chain[1:-1])
            known[where] = (1.0 - share[1:-1, None]) * vals[chain[0]] + share[1:-1, None] * vals[chain[-1]]
            across = _chain_plane_normal(at) if loose is not None else None
            if loose is not None and across is not None:
                pinned = known[where].reshape(len(where), -1, 3)
                unpinned = loose[where].reshape(len(where), -1, 3)
                shift = np.einsum("ijk,k->ij", pinned - unpinned, across)  # (each 3-vector's part across the plane)
                known[where] = (unpinned + shift[:, :, None] * across).reshape(len(where), -1)
            free[where] = False
        if not free.any():
            out[ids[ids >= n] - n] = known[ids >= n]
            continue
        out[ids[free] - n] = _interpolated(all_pos[ids], local_tris, known, free, order)
        fixed_new = (~free) & (ids >= n)
        out[ids[fixed_new] - n] = known[fixed_new]
    return out


def _interpolated(points: np.ndarray, tris: np.ndarray, known: np.ndarray, free: np.ndarray, order: int) -> np.ndarray:
    """The values at the ``free`` points that minimise the Laplacian energy of that order
    (cotangent weights) with the others' ``known``."""
    rows, cols, a, rhs = system(points, tris, free, order, "cotangent", values=known)
    return solve_spd(rows, cols, a, rhs, coords=points[free])


def _chain_plane_normal(points: np.ndarray) -> np.ndarray | None:
    """The normal of the plane a border run lies in (a mirror's), or ``None`` if the run is too
    straight to tell."""
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if len(sv) < 3 or sv[1] <= 1e-6 * sv[0]:
        return None
    return vt[2]


def _open_border(tris: np.ndarray, n: int) -> list[np.ndarray]:
    """The runs of a patch's border through its own new vertices (ids ``>= n``) from one old
    vertex to another: where the patch was cut at a mirror plane (a patch's border is otherwise
    its rim). Each run in order, both old ends included."""
    if not len(tris):
        return []
    border = [(a, b) for a, b in boundary_halfedges(tris).tolist() if a >= n or b >= n]
    if not border:
        return []
    step = dict(border)
    runs = []
    for a, b in border:
        if a < n:  # (a run starts at an old vertex)
            run = [a, b]
            while run[-1] >= n and run[-1] in step and len(run) <= len(border) + 1:
                run.append(step[run[-1]])
            if run[-1] < n:
                runs.append(np.array(run, dtype=np.int64))
    return runs
