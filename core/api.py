"""The engine's entry point: fill the holes of a triangle mesh, one report per hole."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from copy import deepcopy
from dataclasses import replace
from typing import Any

import numpy as np

from .cancel import checkpoint, watching
from .fairing import fair, fair_height, relax_tangentially, solve_spd, system
from .flips import flip_edges
from .frame import Frame, Frames, circle_frame, flat_and_crossing, hole_frames, is_simple_polygon, signed_area
from .front import advance_front, check_patch
from .lattice import segments_meet
from .loops import (
    in_sorted,
    islands,
    outer_borders,
    points_inside,
    trace_loops,
    unique_edges,
    unique_ids,
)
from .options import FillOptions
from .pinches import SLIVER_FOLD, list_welds, sliver_fold, split_at_coincident
from .quality import quality_summary
from .report import FAILED, FILLED, REASON_OUTER_BORDER, SKIPPED, FillResult, HoleReport
from .sizing import SizeField, rim_sizes
from .surroundings import (
    Mesh,
    Patches,
    cuts_through,
    earlier_triangles,
    folds_over_rim,
    on_old_faces,
    position_lookup,
    rim_chords,
    rim_triangle_judge,
)
from .vectors import cross, successors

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
        return f"zero-length rim edge between vertices {int(loop[k])} and {int(loop[(k + 1) % len(loop)])}"
    rounded = np.round(p / (1e-7 * scale))
    # rows sorted by x, then y, then z, stably: the first repeat found is where np.unique(axis=0)
    # would find it (a tenth of its time on a small rim), its first row the lowest rim position
    order = np.lexsort(rounded.T[::-1])
    repeats = np.flatnonzero(np.all(rounded[order][1:] == rounded[order][:-1], axis=1))
    if len(repeats):
        k = int(order[repeats[0]])
        return f"coincident rim points (vertex {int(loop[k])} lies on another rim vertex)"
    touching = [int(x) for x in loop.tolist() if x in mesh.nonmanifold_vertices]
    if touching:
        miswound = [x for x in touching if x in mesh.miswound_vertices]
        if miswound:
            return (f"faces at the rim are wound against their neighbours (vertex {miswound[0]}); "
                    "recalculating the normals may fix it")
        return f"non-manifold edge at the rim (vertex {touching[0]})"
    return ""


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
    _set_quality(report, at(ids[:, None])[:, 0], local.reshape(-1, 3))
    report.triangles = len(tris)
    return pos, tris


def _quadric(frame: Frame, rim3d: np.ndarray, ring3d: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """The lift of a planar frame: ``(k, 2)`` frame points to 3D on the least-squares quadric
    height over the frame fitted to the rim and the ring around it."""
    pts = np.vstack([rim3d, ring3d]) - frame.origin
    u, v = pts @ frame.axes[0], pts @ frame.axes[1]
    h = pts @ frame.normal
    scale = max(float(np.abs(np.concatenate([u, v])).max()), 1e-300)
    us, vs = u / scale, v / scale
    basis = np.stack([np.ones_like(us), us, vs, us * us, us * vs, vs * vs], axis=1)
    if len(pts) < 12:
        basis = basis[:, :3]
    coef, *_ = np.linalg.lstsq(basis, h, rcond=1e-10)

    def lift(uv: np.ndarray) -> np.ndarray:
        nu, nv = uv[:, 0] / scale, uv[:, 1] / scale
        nb = np.stack([np.ones_like(nu), nu, nv, nu * nu, nu * nv, nv * nv], axis=1)[:, : len(coef)]
        return frame.origin + uv @ frame.axes + (nb @ coef)[:, None] * frame.normal[None, :]
    return lift


def _flips(before: np.ndarray, after: np.ndarray, tris: np.ndarray, up: np.ndarray | None) -> bool:
    """Whether any triangle turned over between two sets of positions: its normal reversed, or
    (for a hole with a planar frame, normal ``up``) it folded over as seen along ``up``."""
    def normals(p: np.ndarray) -> np.ndarray:
        return cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])
    n_before, n_after = normals(before), normals(after)
    if np.any(np.einsum("ij,ij->i", n_before, n_after) <= 0.0):
        return True
    return up is not None and bool(np.any((n_after @ up <= 0.0) & (n_before @ up > 0.0)))


def _edge_keys(tris: np.ndarray, n: int) -> np.ndarray:
    e = unique_edges(tris)
    return e[:, 0] * n + e[:, 1]


def _faces_up(points: np.ndarray, tris: np.ndarray, up: np.ndarray | None) -> bool:
    """Whether every triangle faces along ``up`` (a planar frame's normal): then the patch, a disk
    whose border is the rim, projects one-to-one onto the rim's polygon and cannot cross itself."""
    if up is None:
        return False
    p = points[tris]
    return bool(np.all(cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) @ up > 0.0))


#: Fairing in space takes its cotangent weights from the shape it starts from. Where that shape
#: is no model of the surface, the result lands far from it, and the weights still carry the
#: start's error: a height field over a plane that sees the surface almost edge-on overshoots
#: (a hole wrapping 160° round a cylinder: 7.5 rim edges RMS off), a developed hole's flat
#: membrane sags. So a spatial result more than ``REFAIR_TRIGGER`` rim edges (RMS over the new
#: vertices) from its start is faired again with weights from itself, up to ``REFAIR_ROUNDS``
#: times, until a round moves it less than ``REFAIR_SETTLED`` rim edges; each round is kept only
#: if it passes the same test as the first. Measured on capped cylinders of radius 1 (48 x 40
#: quads): the 160° hole 0.77 -> 0.040 rim edges RMS from the cylinder (CGAL's C1 0.27), a
#: developed 210° one 1.43 -> 0.62 (CGAL 0.48); on the benchmark's finer cylinder (64 x 48) the
#: 160° hole 0.165 (CGAL 0.240). On its other ground-truth holes (the Franke sheets, the sphere,
#: the elephant, the scaling series) the first spatial result moves at most 0.34 rim edges (the
#: 50- and 100-edge scaling holes), and the one that moves more (the 200-edge scaling hole,
#: 1.34) is turned down for its triangles: no patch there changes. (More rounds drift on: the
#: 160° hole 0.17 after ten.)
REFAIR_TRIGGER = 1.0
REFAIR_SETTLED = 0.25
REFAIR_ROUNDS = 3


def _fair_in_space(positions: np.ndarray, local_tris: np.ndarray, free: np.ndarray, opts: FillOptions,
                   report: HoleReport, up: np.ndarray | None,
                   height_faired: Callable[[], np.ndarray] | None, plan: dict,
                   rim_edge: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Fair all three coordinates, with cotangent weights from the lifted patch.

    Fairing in space follows curved surfaces (caps, sleeves) closely, but the vertices may also
    slide sideways; where the rim's neighbourhood is badly shaped (folded or degenerate faces)
    that ruins the triangles. So the result is kept only if no triangle turns over and the
    triangles stay about as good as the lifted ones. Otherwise a planar hole falls back to
    fairing its height over the frame alone (``height_faired``; the report counts
    ``fairing_height_only``), which cannot move vertices sideways. A developed hole starts from a
    membrane or a thin plate with uniform weights, no shape to hold on to: there the result is
    kept unless its triangles degenerate. A kept result far from its start is faired again (``REFAIR_TRIGGER``; the report
    counts the rounds as ``fairing_rounds``). Returns the shape, and the first spatial result if
    rounds followed it (else ``None``): the caller keeps the rounds only if their shape settles
    into triangles about as good (:func:`_settles_as_well`).
    """
    patch = local_tris[free[local_tris].any(axis=1)]
    before = quality_summary(positions, patch)
    spatial = fair(positions, local_tris, free, opts.fairing, opts.fairing_weights, plan)
    if _keeps_shape(positions, before, spatial, patch, up):
        first, moved = spatial, _moved(positions, spatial, free)
        if moved > REFAIR_TRIGGER * rim_edge:
            for _ in range(REFAIR_ROUNDS):
                again = fair(spatial, local_tris, free, opts.fairing, opts.fairing_weights, plan)
                if not _keeps_shape(positions, before, again, patch, up):
                    break
                moved, spatial = _moved(spatial, again, free), again
                report.fallbacks["fairing_rounds"] += 1
                if moved < REFAIR_SETTLED * rim_edge:
                    break
        return spatial, (first if spatial is not first else None)
    if height_faired is None:
        return positions, None
    report.fallbacks["fairing_height_only"] += 1
    return height_faired(), None


def _keeps_shape(start: np.ndarray, before: dict, shape: np.ndarray, patch: np.ndarray, up: np.ndarray | None) -> bool:
    """Whether a spatially faired ``shape`` may replace ``start`` (whose ``quality_summary`` over
    ``patch`` is ``before``): finite, no triangle turned over, and its triangles about as good."""
    if not np.all(np.isfinite(shape)) or _flips(start, shape, patch, up):
        return False
    after = quality_summary(shape, patch)
    min_before = before["min_angle_deg"] or 0.0
    min_after = after["min_angle_deg"] or 0.0
    if up is None and min_after >= min(min_before, 10.0):
        return True
    return min_after >= 0.8 * min(min_before, 20.0) and (after["mean_skewness"] or 1.0) <= (before["mean_skewness"] or 0.0) + 0.1


def _moved(a: np.ndarray, b: np.ndarray, free: np.ndarray) -> float:
    """How far the free vertices moved from ``a`` to ``b``: the RMS of their displacements."""
    d = b[free] - a[free]
    return float(np.sqrt(np.mean(np.einsum("ij,ij->i", d, d)))) if len(d) else 0.0


#: Rounds of fairing (``REFAIR_TRIGGER``) let the vertices drift over the surface; their shape is
#: kept only if, flipped and relaxed, its mean skewness and share of skewed triangles exceed
#: those of the first spatial result, flipped and relaxed, by at most this. (The shark's 80-edge
#: hole on its flank: the rounds' shape relaxed into a share of 0.21 against 0.006; its 48-edge
#: hole: 0.005 against 0.020, and 0.13 rim edges RMS from CGAL's patch against 1.10.)
REFAIR_QUALITY_SLACK = 0.02


def _settles_as_well(shape: tuple[np.ndarray, np.ndarray], first: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether the settled ``(positions, triangles)`` of the fairing rounds are about as good
    as those of the first spatial result (:data:`REFAIR_QUALITY_SLACK`)."""
    a, b = quality_summary(*shape), quality_summary(*first)
    return ((a["mean_skewness"] or 1.0) <= (b["mean_skewness"] or 0.0) + REFAIR_QUALITY_SLACK
            and (a["skewed_share"] or 0.0) <= (b["skewed_share"] or 0.0) + REFAIR_QUALITY_SLACK)


#: A shape settled by :func:`_fill_in_frame`'s flips and relaxation: positions, the patch's
#: triangles, how many of its edges differ from the front's, and the positions to use with the
#: front's own triangles.
SettledShape = tuple[np.ndarray, np.ndarray, int, np.ndarray]


#: The tangential relaxation runs in blocks of this many rounds, the edges flipped after each:
#: the flips let the next block even out what a fixed connectivity cannot (on a steep 500-edge
#: hole, 2 blocks of 10 against 1 of 20: share of skewness > 0.5 3.8 % against 4.6 %).
RELAX_BLOCK = 10


def _relaxed(positions: np.ndarray, local_tris: np.ndarray, free: np.ndarray, iterations: int,
             report: HoleReport, up: np.ndarray | None) -> np.ndarray:
    """Tangential relaxation, unless it would turn a triangle over."""
    if not iterations or not np.all(np.isfinite(positions)):
        return positions
    checkpoint()
    relaxed = relax_tangentially(positions, local_tris, free, iterations)
    if _flips(positions, relaxed, local_tris[free[local_tris].any(axis=1)], up):
        report.fallbacks["relaxation_skipped"] += 1
        return positions
    return relaxed


def _frames(mesh: Mesh, loop: np.ndarray) -> tuple[Frames, np.ndarray]:
    """The frames in which the loop's rim is a simple polygon (best first, made as they are
    asked for), and the old faces around the rim."""
    front_ids = loop[::-1]  # the patch runs against the rim's half-edges
    faces = mesh.faces_of(loop)
    face_normal = mesh.face_area_vec[faces].sum(axis=0) if len(faces) else np.zeros(3)

    def vertex_normals(fallback: np.ndarray = face_normal) -> np.ndarray:  # (only a developed frame needs them)
        out = np.zeros((len(loop), 3))
        for k, vid in enumerate(front_ids.tolist()):
            f = mesh.vf_faces[mesh.vf_ptr[vid]:mesh.vf_ptr[vid + 1]]
            out[k] = mesh.face_area_vec[f].sum(axis=0) if len(f) else fallback
        return out

    if not np.all(np.isfinite(face_normal)):
        face_normal = np.zeros(3)
    return hole_frames(mesh.v[front_ids], face_normal, vertex_normals, mesh.v[mesh.t[faces]]), faces


#: A chord that splits a hole whose rim flattens in no frame is at most this many mean rim edge
#: lengths long (the chord becomes one edge of both patches).
CHORD_MAX_EDGES = 2.0

#: Chords looked at per hole (the shortest first, relative to how far apart their ends are along
#: the rim), and of those, how many whose two parts both flatten are tried (each try fills up to
#: two holes).
CHORD_CANDIDATES = 24
CHORD_TRIES = 6

#: Holes split along a chord may be split again, this many times in all.
CHORD_DEPTH = 2

REASON_NO_FRAME = "the rim does not flatten to a simple polygon (self-intersecting or folded rim)"
REASON_STUCK = "the front is stuck"
REASON_CUTS = "the patch would cut through the mesh"

#: A hole of at most this many rim edges whose every shape would cut through the mesh is split
#: along a chord too (two smaller patches bulge less); larger ones rarely gain and cost most.
CHORD_CUT_EDGES = 60


def _chords(mesh: Mesh, loop: np.ndarray, prior: list[tuple[np.ndarray, np.ndarray]]) -> list[tuple[int, int]]:
    """Up to ``CHORD_CANDIDATES`` positions ``(a, b)``, ``a < b``, of rim vertex pairs that may
    split the loop: at least three rim edges apart both ways, at most ``CHORD_MAX_EDGES`` mean
    rim edges apart in space, not joined by an edge of the mesh or of an earlier patch; shortest
    relative to their distance along the rim first."""
    p = mesh.v[loop]
    m = len(loop)
    if m < 6 or not np.all(np.isfinite(p)):
        return []
    reach = CHORD_MAX_EDGES * float(np.linalg.norm(successors(p) - p, axis=1).mean())
    found: list[np.ndarray] = []
    for lo in range(0, m, 512):  # in blocks of rows: a long rim has few short chords
        dist = np.linalg.norm(p[lo:lo + 512, None, :] - p[None, :, :], axis=2)
        a, b = np.nonzero(dist <= reach)
        a += lo
        along = np.minimum(np.abs(b - a), m - np.abs(b - a))
        keep = (a < b) & (along >= 3)
        found.append(np.stack([a[keep], b[keep], dist[a[keep] - lo, b[keep]] / along[keep]], axis=1))
    pairs = np.vstack(found)
    pairs = pairs[np.argsort(pairs[:, 2], kind="stable")]
    earlier = earlier_triangles(prior, p.min(axis=0), p.max(axis=0))
    edges = [unique_edges(mesh.t[mesh.faces_of(loop)])] + ([unique_edges(earlier)] if len(earlier) else [])
    taken = {(int(x), int(y)) for e in edges for x, y in e.tolist()}
    out: list[tuple[int, int]] = []
    for a, b, _ in pairs.tolist():
        va, vb = int(loop[int(a)]), int(loop[int(b)])
        if (min(va, vb), max(va, vb)) not in taken:
            out.append((int(a), int(b)))
            if len(out) == CHORD_CANDIDATES:
                break
    return out


def _grown(mesh: Mesh, loop: np.ndarray, prior: list[tuple[np.ndarray, np.ndarray]],
           positions: np.ndarray, tris: np.ndarray) -> Mesh:
    """The mesh around ``loop`` with every patch made so far (the earlier holes' and
    ``tris``, whose new vertices are ``positions``): all vertices, but only the faces whose
    bounding box reaches the box of ``2 STRAY_FACTOR + 1`` rim radii round the rim's centre (no
    patch over a part of the loop gets farther), which is all the per-hole steps look at."""
    v = np.vstack([mesh.v, *[pos for pos, _ in prior], positions])
    t = np.vstack([mesh.t, *[t for _, t in prior], tris])
    rim = mesh.v[loop]
    centre = rim.mean(axis=0)
    reach = (2.0 * STRAY_FACTOR + 1.0) * float(np.linalg.norm(rim - centre, axis=1).max())
    corners = v[t]
    with np.errstate(invalid="ignore"):
        near = np.all((corners.min(axis=1) <= centre + reach) & (corners.max(axis=1) >= centre - reach), axis=1)
    near |= np.isin(t, loop).any(axis=1)
    grown = Mesh(v, t[near])
    grown.patched = np.concatenate([mesh.patched, np.ones(len(t) - len(mesh.t), dtype=bool)])[near]
    return grown


def _set_quality(report: HoleReport, points: np.ndarray, tris: np.ndarray) -> None:
    quality = quality_summary(points, tris)
    report.min_angle_deg = quality["min_angle_deg"]
    report.mean_skewness = quality["mean_skewness"]
    report.max_skewness = quality["max_skewness"]
    report.skewed_share = quality["skewed_share"]


def _fill_split(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                prior: list[tuple[np.ndarray, np.ndarray]], depth: int):
    """Fill a loop as two holes split by a chord between two rim vertices (for a rim that
    flattens in no frame, or a hole no frame could fill, see :func:`_fill_one`): the first part
    is filled, then the second in the mesh grown by the patches made so far (so it is faired
    against the first).
    Returns like :func:`_fill_one`; the report counts ``chord_split`` and its figures cover both
    patches. A failed try leaves the report as it was; if none succeeds, the hole fails with the
    no-frame reason (the caller may restore its own)."""
    tries = 0
    for a, b in _chords(mesh, loop, prior) if opts.chord_split and depth < CHORD_DEPTH else []:
        if tries == CHORD_TRIES:
            break
        first, second = loop[a:b + 1], np.concatenate([loop[b:], loop[:a + 1]])
        first_frames = _frames(mesh, first)
        if not (first_frames[0] and _frames(mesh, second)[0]):
            continue
        tries += 1
        saved = deepcopy(report.__dict__)
        try:
            one = _fill_one(mesh, first, opts, report, first_new, prior, depth + 1, first_frames)
            two = None
            if one is not None:
                pos1, tris1 = one
                kind, reason, lattice = report.frame, report.reason, report.lattice_triangles
                grown = _grown(mesh, loop, prior, pos1, tris1)
                two = _fill_one(grown, second, opts, report, first_new + len(pos1), [], depth + 1)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError):
            two = None
        if two is None:
            report.__dict__.update(deepcopy(saved))
            continue
        pos2, tris2 = two
        tris = np.vstack([tris1, tris2])
        ids, local = np.unique(tris, return_inverse=True)
        _set_quality(report, np.vstack([grown.v, pos2])[ids], local.reshape(-1, 3))
        report.new_vertices = len(pos1) + len(pos2)
        report.triangles = len(tris)
        report.lattice_triangles += lattice
        report.frame = f"{kind}+{report.frame}"
        report.fallbacks["chord_split"] += 1
        notes = [r for r in (reason, report.reason) if r]
        notes.append(f"split along a chord between vertices {int(loop[a])} and {int(loop[b])}")
        report.reason = "; ".join(dict.fromkeys(notes))
        return np.vstack([pos1, pos2]), tris
    report.status, report.reason, report.frame = FAILED, REASON_NO_FRAME, ""
    return None


def _fill_one(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
              prior: list[tuple[np.ndarray, np.ndarray]], depth: int = 0,
              frames_and_faces: tuple[Frames, np.ndarray] | None = None):
    """Fill one simple loop. Returns (new positions (k,3), triangles in global ids) or None.

    ``prior`` holds the patches already made in this call (positions, triangles): the new patch
    must cross neither them nor the old faces. When the faired patch would (with its flipped
    edges, then with the front's own), the less ambitious shapes are tried in turn — height-only
    fairing, no relaxation, the plain lift — before the hole fails. A rim that flattens in no
    frame is split along a chord (:func:`_fill_split`; ``depth`` counts the splits made), and so,
    once, is a hole that no frame filled where the front got stuck or (up to ``CHORD_CUT_EDGES``
    rim edges) every shape of the patch cut through the mesh. A hole still open after all that
    (its last reason one of ``CIRCLE_REASONS``) is tried once more in a circle frame
    (:func:`core.frame.circle_frame`; top level only, not a flat rim that crosses itself), whose
    patch is kept if no triangle has an angle below ``CIRCLE_MIN_ANGLE_DEG``; otherwise the hole
    keeps the reason it had. ``frames_and_faces``: what :func:`_frames` gives for the loop, if
    the caller has it already.
    """
    frames_and_faces = frames_and_faces or _frames(mesh, loop)  # (lazy: frames are made as asked for)
    filled = _fill_framed(mesh, loop, opts, report, first_new, prior, depth, frames_and_faces)
    if filled is None and depth == 0 and opts.circle_frame and report.reason.startswith(CIRCLE_REASONS):
        # the last resort: the rim laid out on a circle (a convex polygon, so the front always
        # has one)
        saved = deepcopy(report.__dict__)
        points = mesh.v[loop[::-1]]
        if np.all(np.isfinite(points)) and not flat_and_crossing(points):  # (crossing in space: no disk fits)
            try:
                filled = _fill_in_frame(mesh, loop, opts, report, first_new, prior, circle_frame(points),
                                        frames_and_faces[1])
            except (np.linalg.LinAlgError, FloatingPointError, ValueError):
                filled = None
        if filled is not None and (report.min_angle_deg or 0.0) < CIRCLE_MIN_ANGLE_DEG:
            filled = None  # a rim folded onto itself: a degenerate cap is no better than the hole
        if filled is None:
            report.__dict__.update(saved)
        else:
            report.fallbacks["circle_frame"] += 1
    return filled


#: The failures after which a hole is tried once more in a circle frame (:func:`_fill_one`).
CIRCLE_REASONS = (REASON_NO_FRAME, REASON_STUCK, REASON_CUTS)

#: A circle frame's patch is kept only if no triangle has an angle below this (in 3D): the
#: frames before it refuse degenerate rims on their own, the circle shows every rim as round.
CIRCLE_MIN_ANGLE_DEG = 1.0


def _fill_framed(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                 prior: list[tuple[np.ndarray, np.ndarray]], depth: int,
                 frames_and_faces: tuple[Frames, np.ndarray]):
    """:func:`_fill_one` without its last resort: the hole's frames in turn, then chord splits."""
    frames, faces = frames_and_faces
    if not frames:
        return _fill_split(mesh, loop, opts, report, first_new, prior, depth)
    worth_splitting = False  # the front got stuck, or a small patch cut through the mesh
    for attempt, frame in enumerate(frames):
        if attempt:
            report.fallbacks["frame_retries"] += 1
        counted = dict(report.corrections), dict(report.fallbacks)
        filled = _fill_in_frame(mesh, loop, opts, report, first_new, prior, frame, faces)
        if filled is None and report.fallbacks["ear_split"] > counted[1]["ear_split"]:
            # an ear split's point sits in a tight corner; without it the patch may fit (the
            # report counts the attempt that is kept)
            report.corrections, report.fallbacks = counted
            filled = _fill_in_frame(mesh, loop, replace(opts, ear_split_min_angle_deg=0.0), report,
                                    first_new, prior, frame, faces)
        if filled is not None or report.reason.startswith("the rim is degenerate"):
            return filled
        worth_splitting |= report.reason.startswith(REASON_STUCK) or (
            report.reason.startswith(REASON_CUTS) and len(loop) <= CHORD_CUT_EDGES)
    if opts.chord_split and depth == 0 and worth_splitting:
        # two smaller holes may each leave the front room to close, or bulge less (split once)
        saved = deepcopy(report.__dict__)
        filled = _fill_split(mesh, loop, opts, report, first_new, prior, max(0, CHORD_DEPTH - 1))
        if filled is None:
            report.__dict__.update(saved)
        return filled
    return None


#: An island is joined only if its border lies within this many mean rim edge lengths of the
#: least-squares quadric through the rim and the ring round it (along the frame's normal).
ISLAND_OFFSET = 2.0


def _fill_with_islands(mesh: Mesh, loop: np.ndarray, islands: dict[int, np.ndarray], opts: FillOptions,
                       report: HoleReport, first_new: int, prior: list[tuple[np.ndarray, np.ndarray]],
                       ) -> tuple[Any, list[int], dict[int, str]]:
    """Fill the region between a hole's rim and the borders of the islands inside it (loop
    index -> loop) as one patch, which joins the islands to the surface around
    (``FillOptions.join_islands``). The islands that fit (:func:`_island_problems`) share one of
    the rim's planar frames; the frames in which most fit are tried first. Returns what
    :func:`_fill_one` does, the joined islands and why each other island is not joined (why the
    last patch with it failed, else why it fits in no frame); with no patch the report is as it
    was."""
    saved = deepcopy(report.__dict__)
    misfit = dict.fromkeys(islands, "the rim flattens in no plane")
    failed: dict[int, str] = {}  # island -> why the last patch with it failed
    try:
        frames, faces = _frames(mesh, loop)
        planar = [(f, _island_problems(mesh, loop, islands, f)) for f in frames if f.planar]
        planar.sort(key=lambda fp: -sum(not p for p in fp[1].values()))  # (stable: ties keep the order)
        for frame, problems in planar:
            fitting = [k for k in islands if not problems[k]]
            misfit.update({k: p for k, p in problems.items() if p})
            if not fitting:
                continue
            chosen = [islands[k] for k in fitting]
            with_islands = np.union1d(faces, mesh.faces_of(np.concatenate(chosen)))
            filled = _fill_in_frame(mesh, loop, opts, report, first_new, prior, frame, with_islands, chosen)
            if filled is not None:
                return filled, fitting, {k: p for k, p in problems.items() if p}
            failed.update(dict.fromkeys(fitting, report.reason))
            report.__dict__.update(deepcopy(saved))
    except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
        failed.update(dict.fromkeys(islands, f"numerical failure: {exc}"))
    report.__dict__.update(deepcopy(saved))
    return None, [], {k: failed.get(k) or misfit[k] for k in islands}


def _island_problems(mesh: Mesh, loop: np.ndarray, islands: dict[int, np.ndarray], frame: Frame) -> dict[int, str]:
    """Why each island (loop index -> loop) cannot be joined in this planar frame ("" if it
    can): it must lie flat inside the rim, on the surface the rim and the ring round it
    suggest (their quadric; a separate part above or below is no island of this surface) and
    apart from the other islands that pass these tests, as the frame sees them."""
    rim3d = mesh.v[loop[::-1]]
    ring = np.setdiff1d(np.unique(mesh.t[mesh.faces_of(loop)]), loop)
    surface = _quadric(frame, rim3d, mesh.v[ring])
    mean_edge = float(np.linalg.norm(successors(rim3d) - rim3d, axis=1).mean())
    uv = {k: (mesh.v[isl] - frame.origin) @ frame.axes.T for k, isl in islands.items()}
    out: dict[int, str] = {}
    for k, isl in islands.items():
        # the island's loop runs along its faces' boundary half-edges, counter-clockwise round
        # it; the patch runs against them, clockwise, as the front walks a lattice's border
        if signed_area(uv[k]) <= 0.0 or not is_simple_polygon(uv[k]) or not np.all(points_inside(uv[k], frame.uv)):
            out[k] = "the island does not lie flat inside the rim"
        elif not np.all(np.abs((mesh.v[isl] - surface(uv[k])) @ frame.normal) <= ISLAND_OFFSET * mean_edge):
            out[k] = "the island lies off the surface round the hole"
        else:
            out[k] = ""
    keys = [k for k in islands if not out[k]]  # (one passed by may lie over another: no matter)
    for x, k in enumerate(keys):
        for j in keys[x + 1:]:
            if not _apart(uv[k], uv[j]):
                for q in (k, j):
                    out[q] = out[q] or "the island overlaps another one as seen from the hole's plane"
    return out


def _apart(a: np.ndarray, b: np.ndarray, chunk: int = 1 << 20) -> bool:
    """Whether two simple polygons neither cross nor contain one another (edges tested in
    blocks of ``a``'s, so that a block's edge pairs stay under ``chunk``)."""
    if np.any(points_inside(a, b)) or np.any(points_inside(b, a)):
        return False
    a_end, b0, b1 = successors(a), b[None], successors(b)[None]
    step = max(1, chunk // len(b))
    return not any(np.any(segments_meet(a[s:s + step, None], a_end[s:s + step, None], b0, b1))
                   for s in range(0, len(a), step))


#: A patch vertex farther from the rim's centre than this many times the rim's radius means the
#: shape went wrong (a hemisphere's cap reaches 1.4); that shape is passed over.
STRAY_FACTOR = 2.5


def _expected_triangles(rim: np.ndarray, islands: list[np.ndarray], target: float,
                        sizes: list[np.ndarray] | None) -> float:
    """About how many triangles the patch of the region inside ``rim`` and outside ``islands``
    (2D) will have: its area over an equilateral triangle's at the target length, the lengths
    (:mod:`core.sizing`) read at sample points inside the region (the rim's alone where none
    falls inside a thin region)."""
    band = _band_area(rim, islands)
    if sizes is None:
        return band / (0.433 * target * target)
    lo, hi = rim.min(axis=0), rim.max(axis=0)
    grid = np.stack(np.meshgrid(*(np.linspace(lo[d], hi[d], EXPECTED_SAMPLES + 2)[1:-1] for d in range(2))), -1)
    samples = grid.reshape(-1, 2)
    keep = points_inside(samples, rim)
    for isl in islands:
        keep &= ~points_inside(samples, isl)
    lengths = (SizeField([rim, *islands], sizes).many(samples[keep]) if keep.any()
               else np.concatenate(sizes))
    return band * float(np.mean(lengths ** -2.0)) / 0.433


def _band_area(rim: np.ndarray, islands: list[np.ndarray]) -> float:
    """The area inside ``rim`` and outside ``islands`` (2D), at least 0."""
    return max(abs(signed_area(rim)) - sum(abs(signed_area(isl)) for isl in islands), 0.0)


def _most_triangles(rim: np.ndarray, islands: list[np.ndarray], target: float,
                    sizes: list[np.ndarray] | None) -> float:
    """An upper bound of :func:`_expected_triangles` without its samples: no length inside the
    hole is shorter than the shortest on its border (the field is a weighted mean of those)."""
    band = _band_area(rim, islands)
    shortest = target if sizes is None else float(min(s.min() for s in sizes))
    if not shortest > 0.0:
        return math.inf
    return band / (0.433 * shortest * shortest)


#: Samples per side of the grid over a hole that :func:`_expected_triangles` reads the lengths at.
EXPECTED_SAMPLES = 24


def _fill_in_frame(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                   prior: list[tuple[np.ndarray, np.ndarray]], frame: Frame, faces: np.ndarray,
                   islands: list[np.ndarray] | None = None):
    """Fill one simple loop in one frame; ``None`` with the report saying why if it fails.

    ``islands``: the border loops of pieces of surface inside the hole, to join, as
    :func:`_island_problems` admits them (see :func:`_fill_with_islands`; planar frames only,
    ``faces`` then include the islands')."""
    front_ids = loop[::-1]
    rim3d = mesh.v[front_ids]
    report.frame = frame.kind
    islands = islands or []
    islands_uv = [(mesh.v[isl] - frame.origin) @ frame.axes.T for isl in islands]
    fixed_ids = np.concatenate([front_ids, *islands])
    uv = frame.uv
    edges2d = np.linalg.norm(successors(uv) - uv, axis=1)
    perimeter = float(edges2d.sum())
    area = signed_area(uv)
    if area <= 1e-6 * perimeter * perimeter:
        report.status, report.reason = FAILED, "the rim is degenerate (its points are collinear)"
        return None
    target = float(edges2d.mean())
    rim_edge = float(np.linalg.norm(successors(rim3d) - rim3d, axis=1).mean())  # (in space)
    if opts.target_edge_length > 0.0:
        target = opts.target_edge_length * target / rim_edge
    target *= opts.edge_length_scale
    sizes = None
    if opts.sizing == "rim" and opts.target_edge_length <= 0.0:
        # the rim's local lengths, in the same proportion to the target as its mean edge
        scale = target / float(edges2d.mean())
        sizes = [rim_sizes(uv, space=rim3d) * scale] + [rim_sizes(isl, inside=False) * scale for isl in islands_uv]
    # the triangles the hole asks for, before any are made (a length far too short for the hole
    # would run out of memory, not fail)
    if opts.max_patch_triangles and (
            _most_triangles(uv, islands_uv, target, sizes) > opts.max_patch_triangles
            and (expected := _expected_triangles(uv, islands_uv, target, sizes)) > opts.max_patch_triangles):
        report.status, report.reason = FAILED, (
            f"the patch would have about {expected:,.0f} triangles, more than the limit of "
            f"{opts.max_patch_triangles:,} (a longer edge length makes fewer)")
        return None
    ring_ids = np.setdiff1d(np.unique(mesh.t[faces]), fixed_ids)
    # the lift of a planar frame, for the front's judge of rim triangles and for the patch
    quadric = _quadric(frame, mesh.v[fixed_ids], mesh.v[ring_ids]) if frame.planar else None
    chords = rim_chords(mesh, fixed_ids, faces, prior, len(loop), [len(isl) for isl in islands])
    outcome = advance_front(uv, target, opts, chords,
                            rim_triangle_judge(mesh, fixed_ids, frame, quadric) if opts.check_intersections else None,
                            rim3d, islands_uv, sizes)
    for counters in (report.corrections, report.fallbacks):
        for k in counters:
            counters[k] += outcome.counters.get(k, 0)
    report.lattice_triangles = outcome.lattice_triangles
    if outcome.error:
        report.status, report.reason = FAILED, outcome.error
        return None
    checkpoint()
    problem = "" if outcome.certified else check_patch(outcome.points, outcome.triangles, len(loop),
                                                       [len(isl) for isl in islands])
    if problem and opts.reject_invalid_patches:
        report.status, report.reason = FAILED, f"the patch failed its overlap check: {problem}"
        return None
    checkpoint()
    n_rim = len(fixed_ids)  # (the rim and the islands: the points that stay)
    uv_new = outcome.points[n_rim:]
    global_ids = np.concatenate([fixed_ids, first_new + np.arange(len(uv_new))])
    tris = global_ids[outcome.triangles]
    # local system: the patch plus the old faces around the rim (and, for an energy of order 3,
    # around the ring outside it too: that ring's Laplacians take part)
    system_faces = faces
    if opts.fairing == "triharmonic":
        system_faces = np.union1d(faces, mesh.faces_of(ring_ids))
    ring_faces = mesh.t[system_faces]
    local_ids, inverse = unique_ids(np.concatenate([tris.ravel(), ring_faces.ravel()]))
    local_tris = inverse.reshape(-1, 3)
    n_old_local = int(np.searchsorted(local_ids, first_new))
    positions = np.zeros((len(local_ids), 3))
    positions[:n_old_local] = mesh.v[local_ids[:n_old_local]]
    free = np.zeros(len(local_ids), dtype=bool)
    free[n_old_local:] = True
    up = frame.normal if frame.planar else None
    lifted = quadric(uv_new) if quadric is not None else None
    plan: dict = {}  # the solver's dissection, shared by the height and the spatial fairing
    thin_plan: dict = {}  # (the same for the thin plate's two, which the tri-harmonic mode also solves)
    height_faired: Callable[[], np.ndarray] | None = None
    if lifted is not None:
        positions[free] = lifted
        start = positions.copy()

        cache: dict[str, np.ndarray] = {}

        def heights_faired(mode: str) -> np.ndarray:
            """Fair only the height over the frame; the front's layout in the plane stays."""
            if mode not in cache:
                frame_basis = np.vstack([frame.axes, frame.normal])
                uvh = (start - frame.origin) @ frame_basis.T
                uvh[free, :2] = uv_new
                uvh[:, 2] = fair_height(uvh, local_tris, free, mode, opts.fairing_weights,
                                        plan if mode == opts.fairing else thin_plan)
                out = start.copy()
                out[free] = frame.origin + uvh[free] @ frame_basis
                cache[mode] = out
            return cache[mode]

        def height_faired() -> np.ndarray:
            return heights_faired(opts.fairing)

        lift_only = positions.copy()
        if opts.fairing != "none":
            # fairing in space starts from the faired height field, not the quadric: its
            # cotangent weights then come from a shape close to the surface (measured: half the
            # deviation on non-convex holes, and the spatial result is rarely turned down). The
            # tri-harmonic one starts from the thin plate's: a curvature-continuous height field
            # overshoots where the mesh is coarse, and its weights would carry that over (the
            # 20-edge scaling hole: 1.50 rim edges RMS from the surface, 0.21 so)
            positions = heights_faired("biharmonic" if opts.fairing == "triharmonic" else opts.fairing).copy()
    else:
        # developed frame: no height field; start from the membrane
        positions[free] = fair(positions, local_tris, free, "harmonic", "uniform")[free]
    rounder = None
    if frame.kind == "developed" and opts.fairing != "none" and len(uv_new):
        # ... or from the thin plate with uniform weights, whichever settles better (see
        # from_either_start): a membrane sags across a hole that wraps round a sleeve, and the
        # spatial fairing's weights keep part of that (the benchmark's hole 210° round a capped
        # cylinder: 0.78 rim edges RMS from it so, 0.38 from the thin plate's start, CGAL's C1
        # fairing 0.49)
        rounder = positions.copy()
        rounder[free] = fair(positions, local_tris, free, "biharmonic", "uniform")[free]
    # the patch is the first rows of local_tris; flips must not add an edge the mesh around the
    # hole already has between two rim vertices
    n_patch = len(tris)
    rim_local = np.searchsorted(local_ids, fixed_ids)
    chords_local = {(min(p, q), max(p, q)) for i, j in chords
                    for p, q in [(int(rim_local[i]), int(rim_local[j]))]}

    relaxing = free.copy()  # the front's ear splits stay put
    relaxing[n_old_local + outcome.pinned - n_rim] = False

    front_patch = local_tris[:n_patch]
    front_edges = _edge_keys(front_patch, len(positions))
    flipping = opts.flip_edges and not problem  # (a patch that failed its certificate is no disk to flip)

    def settled(shape: np.ndarray, relax: bool) -> SettledShape:
        """A shape with its edges flipped for better triangles in 3D; with ``relax``, relaxed
        tangentially over the flipped connectivity in blocks of ``RELAX_BLOCK`` rounds, flipped
        again after each (flips first: the relaxation evens out a patch far better once the
        stretched diagonals are gone). Returns the positions, the triangles, how many edges
        differ from the front's and the positions to use with the front's own triangles (the
        relaxation, over other triangles, may have turned one of those over)."""
        unflipped = shape
        patch = front_patch
        flips = 0
        if flipping:
            patch, flips = flip_edges(shape, patch, n_old_local, chords_local, up=up)
        left = opts.relax_iterations if relax else 0
        moves = bool(relaxing.any())  # (a small hole's patch may have no new vertex to move)
        while left > 0:
            block = min(left, RELAX_BLOCK)
            left -= block
            if moves:
                shape = _relaxed(shape, np.vstack([patch, local_tris[n_patch:]]), relaxing, block, report, up)
            if flipping and (moves or flips):  # (the same shape and triangles flip no further)
                patch, flips = flip_edges(shape, patch, n_old_local, chords_local, up=up)
            elif not flipping:
                unflipped = shape
        changed = int(np.count_nonzero(~in_sorted(_edge_keys(patch, len(shape)), front_edges)))
        return shape, patch, changed, unflipped

    shapes: list[Callable[[], SettledShape]] = []

    def kept_unless_worse(preferred: SettledShape, counted: dict[str, int], other: Callable[[], SettledShape]) -> SettledShape:
        """``preferred`` (a settled shape, whose counts the report holds on top of ``counted``)
        unless it settles into worse triangles than ``other()`` (:func:`_settles_as_well`); the
        report then holds ``counted`` and the counts of ``other()``: those of the shape kept."""
        counted_preferred, report.fallbacks = report.fallbacks, dict(counted)
        fallback = other()
        if _settles_as_well(preferred[:2], fallback[:2]):
            report.fallbacks = counted_preferred
            return preferred
        return fallback

    def spatially_settled(fairing_opts: FillOptions, heights: Callable[[], np.ndarray] | None,
                          solver_plan: dict, start: np.ndarray) -> SettledShape:
        """The spatially faired shape from ``start``, settled; of fairing rounds
        (``REFAIR_TRIGGER``) and the first spatial result, the rounds' unless they settle into
        worse triangles."""
        counted = dict(report.fallbacks)
        shape, first = _fair_in_space(start, local_tris, free, fairing_opts, report, up, heights, solver_plan,
                                      rim_edge)
        result = settled(shape, True)
        return result if first is None else kept_unless_worse(result, counted, lambda: settled(first, True))

    def from_either_start(rounder: np.ndarray) -> SettledShape:
        """A developed hole's spatially faired shape, settled, from the thin plate's start unless
        that settles into worse triangles than the membrane's (the shark's developed 96-edge hole
        keeps the membrane's: mean skewness 0.227 from the other start, 0.159 from it)."""
        counted = dict(report.fallbacks)
        return kept_unless_worse(spatially_settled(opts, None, plan, rounder), counted,
                                 lambda: spatially_settled(opts, None, plan, positions))

    if opts.fairing != "none" and len(uv_new):
        if rounder is not None:
            shapes.append(lambda: from_either_start(rounder))
        else:
            shapes.append(lambda: spatially_settled(opts, height_faired, plan, positions))
        if opts.fairing == "triharmonic":
            # a curvature-continuous patch turned down below (it would cut through the mesh,
            # fold onto the rim or stray) gives way to the thin plate's, made as the default
            # makes it (over the wider local mesh, which changes its weights' floors only)
            thin = replace(opts, fairing="biharmonic")
            thin_heights = (lambda: heights_faired("biharmonic")) if lifted is not None else None
            shapes.append(lambda: spatially_settled(thin, thin_heights, thin_plan, positions))
        if height_faired is not None:
            shapes.append(lambda: settled(height_faired(), False))
    shapes.append(lambda: settled(positions, True))
    shapes.append(lambda: settled(positions, False))
    if lifted is not None and opts.fairing != "none":
        shapes.append(lambda: settled(lift_only, False))
    centre = rim3d.mean(axis=0)
    reach = STRAY_FACTOR * float(np.linalg.norm(rim3d - centre, axis=1).max())
    chosen = None
    for attempt, shape in enumerate(shapes):
        shaped, flipped, count, unflipped = shape()
        # the flipped connectivity first; the front's own if the flips would cut through
        tries = [(shaped, flipped, count)] + ([(unflipped, front_patch, 0)] if count else [])
        for shape_try, patch, flips in tries:
            candidate = shape_try[n_old_local:]
            if not np.all(np.isfinite(candidate)):
                continue
            if len(candidate) and float(np.linalg.norm(candidate - centre, axis=1).max()) > reach:
                continue  # a vertex far out of the hole: an ill-conditioned system, not a surface
            checkpoint()
            if opts.check_intersections and (
                    cuts_through(mesh, prior, candidate, local_ids[patch], itself=not _faces_up(shape_try, patch, up))
                    or folds_over_rim(mesh, prior, faces, candidate, local_ids[patch])):
                continue
            chosen = shape_try, patch
            report.fallbacks["edge_flips"] += flips
            break
        if chosen is not None:
            report.fallbacks["intersection_fallback"] += attempt
            break
    if chosen is None:
        report.status, report.reason = FAILED, (
            "the patch would cut through the mesh around the hole or fold back onto it" if opts.check_intersections
            else "fairing produced non-finite positions")
        return None
    shaped, patch = chosen
    new_positions, tris = shaped[n_old_local:], local_ids[patch]
    _set_quality(report, shaped, patch)
    report.new_vertices = len(new_positions)
    report.triangles = len(tris)
    report.status = FILLED
    report.reason = problem and f"kept despite a failed overlap check: {problem}"
    return new_positions, tris


def fill_holes(
    vertices: np.ndarray,
    triangles: np.ndarray,
    loops: Sequence[Sequence[int] | np.ndarray] | None = None,
    options: FillOptions | None = None,
    progress: Progress | None = None,
    cancel: Callable[[], bool] | None = None,
) -> FillResult:
    """Fill holes of a triangle mesh with the EAFM advancing front.

    Args:
        vertices: ``(n, 3)`` positions (any real dtype; used as float64).
        triangles: ``(m, 3)`` integer vertex indices, consistently wound. Only the faces around
            the holes matter; passing the whole mesh is fine.
        loops: the holes to fill, each an ordered sequence of vertex indices in the direction of
            the mesh's boundary half-edges. ``None`` traces every boundary loop and leaves the outer
            borders of open sheets alone unless ``options.fill_outer_border`` is set (one per
            connected part: see :func:`core.loops.outer_borders`).
        options: see :class:`core.options.FillOptions`.
        progress: called as ``progress(holes_done, holes_total)`` after each hole.
        cancel: asked (no arguments) between holes and at checkpoints inside each; once it
            returns ``True`` the fill stops and raises :class:`core.Cancelled`, returning nothing
            (see :mod:`core.cancel`). It may be called from the thread the fill runs in.

    Returns:
        A :class:`core.report.FillResult`. Data problems (degenerate, self-intersecting or
        non-finite rims, holes too large, ...) never raise: the hole's report says why it was
        skipped or failed. Arrays of the wrong shape or dtype raise ``ValueError``.
    """
    with watching(cancel):
        return _fill_holes(vertices, triangles, loops, options, progress)


def _fill_holes(vertices: np.ndarray, triangles: np.ndarray, loops: Sequence[Sequence[int] | np.ndarray] | None,
                options: FillOptions | None, progress: Progress | None) -> FillResult:
    start = time.perf_counter()
    opts = options or FillOptions()
    v = _as_vertices(vertices)
    t = _as_triangles(triangles, len(v))
    mesh = Mesh(v, t)
    given = trace_loops(t, mesh.boundary_halfedges) if loops is None else _as_loops(loops, len(v))
    split: list[tuple[np.ndarray, str]] = []
    pinches: list[tuple[list[int], list[tuple[int, int]]]] = []  # per split loop: its parts, its pairs
    seams: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # hole -> slivers closing its gaps, its border
    for loop in given:
        parts, pairs, closing = split_at_coincident(mesh, loop)
        if pairs:
            pinches.append((list(range(len(split), len(split) + len(parts))), pairs))
        seams.update({len(split) + n: seam for n, seam in closing.items()})
        split += parts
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

    def mesh_loops() -> list[np.ndarray]:
        """The mesh's own loops, split as the loops asked for are (for the outer-border test)."""
        return [part for lp in trace_loops(t, mesh.boundary_halfedges) for part, _ in split_at_coincident(mesh, lp)[0]]

    border = (outer_borders(v, t, hole_loops, all_loops=hole_loops if loops is None else mesh_loops)
              if not opts.fill_outer_border else [False] * len(hole_loops))
    island_in = islands(v, t, hole_loops, border)  # island loop -> the hole it lies in
    inside: dict[int, list[int]] = {}
    for k, j in island_in.items():
        inside.setdefault(j, []).append(k)
    joined: dict[int, int] = {}
    not_joined: dict[int, str] = {}  # island -> why it could not be joined
    for k, loop in enumerate(hole_loops):
        checkpoint()
        t0 = time.perf_counter()
        border_loop = seams[k][1] if k in seams else loop
        report = HoleReport(index=k, status=FAILED, reason="", boundary_edges=len(border_loop), loop=border_loop.tolist())
        reports.append(report)
        problem = _rim_problem(mesh, loop)
        if problem:
            report.status = SKIPPED if len(loop) < 3 else FAILED
            report.reason = problem
        elif opts.max_hole_edges and len(border_loop) > opts.max_hole_edges:
            report.status = SKIPPED
            report.reason = f"the hole has {len(border_loop)} rim edges, more than the limit of {opts.max_hole_edges}"
        elif len(loop) == 3 and len(on_old_faces(mesh, loop[None])):
            report.status = SKIPPED
            report.reason = REASON_LONE_FACE
        elif border[k]:
            report.status = SKIPPED
            report.reason = REASON_OUTER_BORDER
        else:
            try:
                filled = None
                candidates = {j: hole_loops[j] for j in inside.get(k, []) if not _rim_problem(mesh, hole_loops[j])}
                if opts.join_islands and candidates:
                    filled, taken, why = _fill_with_islands(mesh, loop, candidates, opts, report, next_index, prior)
                    not_joined.update(why)
                    if filled is not None:
                        joined.update(dict.fromkeys(taken, k))
                        report.islands = taken
                if filled is None:
                    filled = _fill_one(mesh, loop, opts, report, next_index, prior)
            except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
                filled = None
                report.status, report.reason = FAILED, f"numerical failure: {exc}"
            if filled is not None and len(on_old_faces(mesh, filled[1])):
                filled = None
                report.status = FAILED
                report.reason = "the patch would lay a triangle on the three corners of an old face"
            if filled is not None and k in seams:
                filled = _closed_seams(mesh, prior, filled, seams[k][0], opts, report)
            if filled is not None:
                pos, tris = filled
                new_vertices.append(pos)
                new_triangles.append(tris)
                prior.append((pos, tris))
                tri_hole.append(np.full(len(tris), k, dtype=np.int64))
                patch_of[k] = tris
                vert_hole.append(np.full(len(pos), k, dtype=np.int64))
                next_index += len(pos)
        if report.status != FILLED:  # (figures a failed attempt may have left)
            report.new_vertices = report.triangles = report.lattice_triangles = 0
            report.min_angle_deg = report.mean_skewness = report.max_skewness = report.skewed_share = None
        if notes[k]:
            report.reason = f"{report.reason} ({notes[k]})" if report.reason else notes[k]
        report.seconds = time.perf_counter() - t0
        if progress is not None:
            progress(k + 1, len(hole_loops))
    for k, j in island_in.items():
        if k in joined:
            reports[k].status = FILLED
            reports[k].reason = f"the border of an island inside hole {j}, whose patch joins it to the surface around"
            note = f"the patch joins the island inside (its border is loop {k})"
        else:
            reports[k].reason += f" (the border of an island inside hole {j}, a separate piece of surface)"
            note = f"an island lies inside (its border is loop {k})"
            if reports[j].status == FILLED:
                note += "; the patch does not join it"
            if not_joined.get(k):
                note += f" (joining it failed: {not_joined[k]})"
        reports[j].reason = f"{reports[j].reason}; {note}" if reports[j].reason else note
    if opts.weld_pinches:
        list_welds(mesh, pinches, hole_loops, patch_of, reports)
    return FillResult(
        vertices=np.vstack(new_vertices) if new_vertices else np.zeros((0, 3)),
        triangles=np.vstack(new_triangles) if new_triangles else np.zeros((0, 3), dtype=np.int64),
        triangle_hole=np.concatenate(tri_hole) if tri_hole else np.zeros(0, dtype=np.int64),
        vertex_hole=np.concatenate(vert_hole) if vert_hole else np.zeros(0, dtype=np.int64),
        holes=reports,
        seconds=time.perf_counter() - start,
    )


def interpolate_new_values(
    vertices: np.ndarray, triangles: np.ndarray, result: FillResult, values: np.ndarray
) -> np.ndarray:
    """Values for the new vertices, interpolated harmonically from the rim.

    ``triangles`` are the mesh's faces as passed to :func:`fill_holes` (the patch alone is read
    from ``result``). ``values`` is ``(n, d)`` per old vertex (only the old vertices the
    patches use are read: the rims, and the borders of joined islands; others may be NaN), e.g.
    UV coordinates or colours. Cotangent weights of the filled 3D patch make the interpolation
    reproduce values that vary linearly over the surface (exactly where no triangle is obtuse:
    negative weights are clamped at zero). Returns ``(k, d)``.
    """
    v = _as_vertices(vertices)
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim != 2 or len(vals) != len(v):
        raise ValueError(f"values must have shape ({len(v)}, d), got {vals.shape}")
    n = len(v)
    out = np.zeros((len(result.vertices), vals.shape[1]))
    all_pos = np.vstack([v, result.vertices])
    for hole in range(len(result.holes)):
        tris = result.triangles[result.triangle_hole == hole]
        new = np.flatnonzero(result.vertex_hole == hole)
        if len(new) == 0:
            continue
        ids, inverse = unique_ids(tris)
        local_tris = inverse.reshape(-1, 3)
        free = ids >= n
        known = np.zeros((len(ids), vals.shape[1]))
        known[~free] = vals[ids[~free]]
        rows, cols, a, rhs = system(all_pos[ids], local_tris, free, 1, "cotangent", values=known)
        out[ids[free] - n] = solve_spd(rows, cols, a, rhs)
    return out
