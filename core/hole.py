"""Filling one hole: its frames in turn, chord splits, islands, and the circle frame last.

:func:`fill_one` fills a simple loop: in each of the frames its rim flattens in
(:func:`core.frame.hole_frames`), the front lays the patch out (:func:`core.front.advance_front`)
and :mod:`core.shaping` makes its shapes, of which the first that cuts through nothing is kept
(:func:`_fill_in_frame`). A rim that flattens in no frame, or a hole no frame filled, is split
along a chord (:func:`_fill_split`), and the circle frame is the last resort.
:func:`fill_with_islands` fills the region between a rim and the islands inside it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from copy import deepcopy
from dataclasses import replace
from typing import Any

import numpy as np

from .cancel import checkpoint
from .frame import Frame, Frames, circle_frame, flat_and_crossing, hole_frames, is_simple_polygon, signed_area
from .front import advance_front, check_patch
from .lattice import segments_meet
from .loops import points_inside, unique_edges, unique_ids
from .options import FillOptions
from .quality import quality_summary
from .report import FAILED, FILLED, HoleReport
from .shaping import LocalPatch, SettledShape, Shaper, faces_up
from .sizing import SizeField, rim_sizes
from .surroundings import (
    Mesh,
    cuts_through,
    earlier_triangles,
    folds_over_rim,
    rim_chords,
    rim_triangle_judge,
)
from .vectors import successors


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


def _frames(mesh: Mesh, loop: np.ndarray, opts: FillOptions) -> tuple[Frames, np.ndarray]:
    """The frames in which the loop's rim is a simple polygon (best first, made as they are
    asked for; :func:`core.frame.hole_frames`), and the old faces around the rim."""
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
    return hole_frames(mesh.v[front_ids], face_normal, vertex_normals, mesh.v[mesh.t[faces]],
                       opts.overhung_planes), faces


#: A chord that splits a hole whose rim flattens in no frame is at most this many mean rim edge
#: lengths long (the chord becomes one edge of both patches).
CHORD_MAX_EDGES = 2.0

#: Chords looked at per hole (the shortest first, relative to how far apart their ends are along
#: the rim), and of those, how many whose two parts both flatten are tried (each try fills up to
#: two holes).
CHORD_CANDIDATES = 24
CHORD_TRIES = 6

#: Of the chords with a part that only planes seeing its faces from behind flatten
#: (``FillOptions.overhung_planes``), tried after the others and only for a hole no frame
#: flattens, this many (each try of such a part costs a fill per plane and may split it again).
OVERHUNG_CHORD_TRIES = 2

#: Holes split along a chord may be split again, this many times in all.
CHORD_DEPTH = 2

REASON_NO_FRAME = "the rim does not flatten to a simple polygon (self-intersecting or folded rim)"
REASON_STUCK = "the front is stuck"
REASON_CUTS = "the patch would cut through the mesh"
REASON_ONE_TRIANGLE = ("the one triangle that closes this 3-edge hole would fold back over the faces beside it or "
                       "cut through the mesh (the surface is folded there)")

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


def set_quality(report: HoleReport, points: np.ndarray, tris: np.ndarray) -> None:
    quality = quality_summary(points, tris)
    report.min_angle_deg = quality["min_angle_deg"]
    report.mean_skewness = quality["mean_skewness"]
    report.max_skewness = quality["max_skewness"]
    report.skewed_share = quality["skewed_share"]


def _fill_split(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                prior: list[tuple[np.ndarray, np.ndarray]], depth: int):
    """Fill a loop as two holes split by a chord between two rim vertices (for a rim that
    flattens in no frame, or a hole no frame could fill, see :func:`fill_one`): the first part
    is filled, then the second in the mesh grown by the patches made so far (so it is faired
    against the first). Chords whose parts flatten in frames of their own are tried first (up
    to ``CHORD_TRIES``, the chords a hole has without ``FillOptions.overhung_planes``); then,
    at ``depth`` 0 only (a hole no frame flattens, not a part of one nor a hole split once
    because its front got stuck), up to ``OVERHUNG_CHORD_TRIES`` of those with a part that only
    planes seeing its faces from behind flatten.
    Returns like :func:`fill_one`; the report counts ``chord_split`` and its figures cover both
    patches. A failed try leaves the report as it was; if none succeeds, the hole fails with the
    no-frame reason (the caller may restore its own)."""
    tries = 0
    later: list[tuple[int, int, tuple[Frames, np.ndarray]]] = []
    for a, b in _chords(mesh, loop, prior) if opts.chord_split and depth < CHORD_DEPTH else []:
        if tries == CHORD_TRIES:
            break
        first_frames = _frames(mesh, loop[a:b + 1], opts)
        second_frames = _frames(mesh, np.concatenate([loop[b:], loop[:a + 1]]), opts)[0]
        if not (first_frames[0] and second_frames):
            continue
        if first_frames[0][0].overhung or second_frames[0].overhung:
            later.append((a, b, first_frames))
            continue
        tries += 1
        filled = _split_along(mesh, loop, a, b, first_frames, opts, report, first_new, prior, depth)
        if filled is not None:
            return filled
    for a, b, first_frames in later[:OVERHUNG_CHORD_TRIES] if depth == 0 else []:
        filled = _split_along(mesh, loop, a, b, first_frames, opts, report, first_new, prior, depth)
        if filled is not None:
            report.fallbacks["overhung_plane"] += 1  # (the split such a plane let in)
            return filled
    report.status, report.reason, report.frame = FAILED, REASON_NO_FRAME, ""
    return None


def _split_along(mesh: Mesh, loop: np.ndarray, a: int, b: int, first_frames: tuple[Frames, np.ndarray],
                 opts: FillOptions, report: HoleReport, first_new: int, prior: list[tuple[np.ndarray, np.ndarray]],
                 depth: int):
    """One try of :func:`_fill_split`: the loop split along the chord between its positions
    ``a < b`` (``first_frames``: the first part's frames), or ``None`` with the report as it was."""
    first, second = loop[a:b + 1], np.concatenate([loop[b:], loop[:a + 1]])
    saved = deepcopy(report.__dict__)
    try:
        one = fill_one(mesh, first, opts, report, first_new, prior, depth + 1, first_frames)
        two = None
        if one is not None:
            pos1, tris1 = one
            kind, reason, lattice = report.frame, report.reason, report.lattice_triangles
            grown = _grown(mesh, loop, prior, pos1, tris1)
            two = fill_one(grown, second, opts, report, first_new + len(pos1), [], depth + 1)
    except (np.linalg.LinAlgError, FloatingPointError, ValueError):
        two = None
    if two is None:
        report.__dict__.update(deepcopy(saved))
        return None
    pos2, tris2 = two
    tris = np.vstack([tris1, tris2])
    ids, local = np.unique(tris, return_inverse=True)
    set_quality(report, np.vstack([grown.v, pos2])[ids], local.reshape(-1, 3))
    report.new_vertices = len(pos1) + len(pos2)
    report.triangles = len(tris)
    report.lattice_triangles += lattice
    report.frame = f"{kind}+{report.frame}"
    report.fallbacks["chord_split"] += 1
    notes = [r for r in (reason, report.reason) if r]
    notes.append(f"split along a chord between vertices {int(loop[a])} and {int(loop[b])}")
    report.reason = "; ".join(dict.fromkeys(notes))
    return np.vstack([pos1, pos2]), tris


def fill_one(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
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
    frames_and_faces = frames_and_faces or _frames(mesh, loop, opts)  # (lazy: frames are made as asked for)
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
    if filled is None and depth == 0 and len(loop) == 3 and report.reason.startswith((REASON_STUCK, REASON_CUTS)):
        report.reason = REASON_ONE_TRIANGLE  # (what "stuck" or "cuts" means for a triangle)
    return filled


#: The failures after which a hole is tried once more in a circle frame (:func:`fill_one`).
CIRCLE_REASONS = (REASON_NO_FRAME, REASON_STUCK, REASON_CUTS)

#: A circle frame's patch is kept only if no triangle has an angle below this (in 3D): the
#: frames before it refuse degenerate rims on their own, the circle shows every rim as round.
CIRCLE_MIN_ANGLE_DEG = 1.0


def _fill_framed(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                 prior: list[tuple[np.ndarray, np.ndarray]], depth: int,
                 frames_and_faces: tuple[Frames, np.ndarray]):
    """:func:`fill_one` without its last resort: the hole's frames in turn, then chord splits.
    A rim that only planes seeing its faces from behind flatten (``Frame.overhung``) is split
    after them as one that no frame flattens, and fails as that."""
    frames, faces = frames_and_faces
    if not frames:
        return _fill_split(mesh, loop, opts, report, first_new, prior, depth)
    overhung_only = frames[0].overhung  # (those come last, and only where no other frame does)
    before = deepcopy(report.__dict__) if overhung_only else {}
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
        if filled is not None or (report.reason.startswith("the rim is degenerate") and not frame.overhung):
            return filled
        worth_splitting |= report.reason.startswith(REASON_STUCK) or (
            report.reason.startswith(REASON_CUTS) and len(loop) <= CHORD_CUT_EDGES)
    if overhung_only:
        report.__dict__.update(before)  # (as a rim that no frame flattens)
        return _fill_split(mesh, loop, opts, report, first_new, prior, depth)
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
#: Why an island farther than that is not joined: the one kind a patch may pass by, as it keeps
#: clear of it (an island on the surface it passes would lie under it).
ISLAND_OFF_SURFACE = "the island lies off the surface round the hole"


def fill_with_islands(mesh: Mesh, loop: np.ndarray, islands: dict[int, np.ndarray], opts: FillOptions,
                       report: HoleReport, first_new: int, prior: list[tuple[np.ndarray, np.ndarray]],
                       ) -> tuple[Any, list[int], dict[int, str]]:
    """Fill the region between a hole's rim and the borders of the islands inside it (loop
    index -> loop) as one patch, which joins the islands to the surface around
    (``FillOptions.join_islands``). The islands that fit (:func:`_island_problems`) share one of
    the rim's planar frames; the frames in which most fit are tried first. Returns what
    :func:`fill_one` does, the joined islands and why each other island is not joined (why the
    last patch with it failed, else why it fits in no frame); with no patch the report is as it
    was."""
    saved = deepcopy(report.__dict__)
    misfit = dict.fromkeys(islands, "the rim flattens in no plane")
    failed: dict[int, str] = {}  # island -> why the last patch with it failed
    try:
        frames, faces = _frames(mesh, loop, opts)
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
            out[k] = ISLAND_OFF_SURFACE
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
                        sizes: list[np.ndarray] | None, far: float | None = None) -> float:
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
    lengths = (SizeField([rim, *islands], sizes, far).many(samples[keep]) if keep.any()
               else np.concatenate(sizes))
    return band * float(np.mean(lengths ** -2.0)) / 0.433


def _band_area(rim: np.ndarray, islands: list[np.ndarray]) -> float:
    """The area inside ``rim`` and outside ``islands`` (2D), at least 0."""
    return max(abs(signed_area(rim)) - sum(abs(signed_area(isl)) for isl in islands), 0.0)


def _most_triangles(rim: np.ndarray, islands: list[np.ndarray], target: float,
                    sizes: list[np.ndarray] | None, far: float | None = None) -> float:
    """An upper bound of :func:`_expected_triangles` without its samples: no length inside the
    hole is shorter than the shortest on its border (the field is a weighted mean of those) or
    than ``far``, where it grades to that."""
    band = _band_area(rim, islands)
    shortest = target if sizes is None else float(min(s.min() for s in sizes))
    if far is not None:
        shortest = min(shortest, far)
    if not shortest > 0.0:
        return math.inf
    return band / (0.433 * shortest * shortest)


#: An absolute target length (``FillOptions.target_edge_length``) more than this many times
#: longer or shorter than the rim's mean edge is graded to (see :class:`core.sizing.SizeField`)
#: from this many times the rim's lengths (the first row next to a long rim edge is a sixth of
#: it, as at the ratio itself); closer to it, the patch takes it everywhere. So a large hole's
#: patch gets denser as the length asked for gets shorter, with no step at the ratio. (Graded from the
#: rim's own lengths, the patch never came near a short length in a small hole: a 48-edge
#: circle asked for 1/5.9 of its rim edges got 11,928 triangles, for 1/6.1 4,902, for 1/10
#: 11,388, an 8-edge hole the default 8 from 1/6.1 on; now 12,398 at 1/6.1 and 32,434 at 1/10,
#: smallest angles 28 and 23 deg.) Such a hole is filled by the front alone,
#: about 2,500-5,000 triangles a second here (a 32-edge sphere cap at 1/55 of its rim edges: 397,558
#: triangles, 79 s); ``FillOptions.max_patch_triangles`` refuses one that asks for too many. A
#: small hole's front can end before the lengths get near one far shorter than its rim's edges
#: (a 12-edge circle at 1/6.01: 196 triangles, at 1/5.99, with a lattice, 712 and a smallest
#: angle of 12 deg); its report says so (``core.api.COARSER_NOTE_FACTOR``).
GRADED_ABSOLUTE_RATIO = 6.0

#: Samples per side of the grid over a hole that :func:`_expected_triangles` reads the lengths at.
EXPECTED_SAMPLES = 24


def _fill_in_frame(mesh: Mesh, loop: np.ndarray, opts: FillOptions, report: HoleReport, first_new: int,
                   prior: list[tuple[np.ndarray, np.ndarray]], frame: Frame, faces: np.ndarray,
                   islands: list[np.ndarray] | None = None):
    """Fill one simple loop in one frame: the target lengths and the patch's size limit, the
    front's layout (:func:`core.front.advance_front`), the patch and the old faces round its rim
    renumbered (:class:`core.shaping.LocalPatch`), the patch's shapes
    (:meth:`core.shaping.Shaper.candidates`) and the first of them clear of the mesh
    (:func:`_first_clear`). Returns the new positions and the triangles (global ids), or
    ``None`` with the report saying why.

    ``islands``: the border loops of pieces of surface inside the hole, to join, as
    :func:`_island_problems` admits them (see :func:`fill_with_islands`; planar frames only,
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
    if area <= 1e-9 * perimeter * perimeter:
        report.status, report.reason = FAILED, "the rim is degenerate (its points are collinear)"
        return None
    mean_edge = float(edges2d.mean())  # (in the frame)
    rim_edge = float(np.linalg.norm(successors(rim3d) - rim3d, axis=1).mean())  # (in space)
    target = mean_edge
    if opts.target_edge_length > 0.0:
        target = opts.target_edge_length * target / rim_edge
    target *= opts.edge_length_scale
    sizes = None
    far = None
    if opts.sizing == "rim" and opts.target_edge_length <= 0.0:
        # the rim's local lengths, in the same proportion to the target as its mean edge
        scale = target / mean_edge
        sizes = [rim_sizes(uv, space=rim3d) * scale] + [rim_sizes(isl, inside=False) * scale for isl in islands_uv]
    elif opts.target_edge_length > 0.0 and max(target, mean_edge) > GRADED_ABSOLUTE_RATIO * min(target, mean_edge):
        # an absolute length far from the rim's: the patch starts at a sixth (or six times) of the
        # rim's lengths and grades to it (core.sizing.GRADING); a row of triangles cannot span both
        start = GRADED_ABSOLUTE_RATIO if target > mean_edge else 1.0 / GRADED_ABSOLUTE_RATIO
        sizes = [rim_sizes(uv, space=rim3d) * start] + [rim_sizes(isl, inside=False) * start for isl in islands_uv]
        far = target
    # the triangles the hole asks for, before any are made (a length far too short for the hole
    # would run out of memory, not fail)
    # (any patch has at least the triangles of the rim and islands joined with no new point)
    fewest = len(uv) + sum(len(isl) + 2 for isl in islands_uv) - 2
    if opts.max_patch_triangles and (
            max(fewest, _most_triangles(uv, islands_uv, target, sizes, far)) > opts.max_patch_triangles
            and (expected := max(fewest, _expected_triangles(uv, islands_uv, target, sizes, far)))
            > opts.max_patch_triangles):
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
                            rim3d, islands_uv, sizes, far)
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
    relaxing = free.copy()  # the front's ear splits stay put
    relaxing[n_old_local + outcome.pinned - n_rim] = False
    # the patch is the first rows of local_tris; flips must not add an edge the mesh around the
    # hole already has between two rim vertices
    rim_local = np.searchsorted(local_ids, fixed_ids)
    chords_local = {(min(p, q), max(p, q)) for i, j in chords
                    for p, q in [(int(rim_local[i]), int(rim_local[j]))]}
    local = LocalPatch(positions, local_tris, free, n_old_local, len(tris), relaxing, chords_local,
                       frame.normal if frame.planar else None, rim_edge)
    shaper = Shaper(local, opts, report, flipping=opts.flip_edges and not problem)
    shapes = shaper.candidates(frame, uv_new, quadric(uv_new) if quadric is not None else None)
    chosen = _first_clear(mesh, prior, faces, rim3d, local, local_ids, shapes, opts, report, frame.overhung)
    if chosen is None:
        report.status, report.reason = FAILED, (
            "the patch would cut through the mesh around the hole or fold back onto it" if opts.check_intersections
            else "fairing produced non-finite positions")
        return None
    shaped, patch = chosen
    new_positions, tris = shaped[n_old_local:], local_ids[patch]
    set_quality(report, shaped, patch)
    report.new_vertices = len(new_positions)
    report.triangles = len(tris)
    report.status = FILLED
    report.fallbacks["overhung_plane"] += frame.overhung
    report.reason = problem and f"kept despite a failed overlap check: {problem}"
    return new_positions, tris


def _first_clear(mesh: Mesh, prior: list[tuple[np.ndarray, np.ndarray]], faces: np.ndarray, rim3d: np.ndarray,
                 local: LocalPatch, local_ids: np.ndarray, shapes: list[Callable[[], SettledShape]],
                 opts: FillOptions, report: HoleReport, strict: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
    """The first of the patch's ``shapes`` (each with its flipped triangles, then with the
    front's own) that is finite, keeps near the hole (``STRAY_FACTOR``) and, with
    ``opts.check_intersections``, neither cuts through the mesh or an earlier patch nor folds
    back onto the faces round the rim: its local positions and triangles, or ``None``. The
    report counts the flips kept (``edge_flips``) and the shapes passed over
    (``intersection_fallback``)."""
    centre = rim3d.mean(axis=0)
    reach = STRAY_FACTOR * float(np.linalg.norm(rim3d - centre, axis=1).max())
    for attempt, shape in enumerate(shapes):
        shaped, flipped, count, unflipped = shape()
        # the flipped connectivity first; the front's own if the flips would cut through
        tries = [(shaped, flipped, count)] + ([(unflipped, local.front_patch, 0)] if count else [])
        for shape_try, patch, flips in tries:
            candidate = shape_try[local.n_old:]
            if not np.all(np.isfinite(candidate)):
                continue
            if len(candidate) and float(np.linalg.norm(candidate - centre, axis=1).max()) > reach:
                continue  # a vertex far out of the hole: an ill-conditioned system, not a surface
            checkpoint()
            if opts.check_intersections and (
                    cuts_through(mesh, prior, candidate, local_ids[patch],
                                 itself=not faces_up(shape_try, patch, local.up))
                    or folds_over_rim(mesh, prior, faces, candidate, local_ids[patch], strict)):
                continue
            report.fallbacks["edge_flips"] += flips
            report.fallbacks["intersection_fallback"] += attempt
            return shape_try, patch
    return None
