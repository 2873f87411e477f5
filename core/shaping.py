"""Shaping a hole's patch: from the front's layout in its frame to shapes in space.

The front lays the patch out flat. This module makes the shapes the patch may take, in the order
they are tried (:meth:`Shaper.candidates`): faired in space (the most faithful to the surface
around), then, for a planar frame, faired in height over the frame alone, then unfaired, each
shape settled by edge flips and tangential relaxation (:meth:`Shaper.settled`). The caller keeps
the first that does not cut through the mesh (:func:`core.hole._fill_in_frame`).

The shapes are computed over a :class:`LocalPatch`: the patch and the old faces around its rim,
renumbered, whose old vertices stay fixed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from .cancel import checkpoint
from .fairing import fair, fair_height, relax_tangentially
from .flips import flip_edges
from .frame import Frame
from .loops import in_sorted, unique_edges
from .options import FillOptions
from .quality import quality_summary, triangle_angles
from .report import HoleReport
from .vectors import cross

#: A shape settled by :meth:`Shaper.settled`: positions, the patch's triangles, how many of its
#: edges differ from the front's, and the positions to use with the front's own triangles.
SettledShape = tuple[np.ndarray, np.ndarray, int, np.ndarray]


@dataclass
class LocalPatch:
    """The patch and the old faces around its rim, over local vertex ids: the old vertices
    first (``n_old`` of them, fixed), then the new ones (``free``)."""

    #: ``(k, 3)``: the old vertices' positions (the new vertices' rows are unset: each shape's
    #: start fills them, see :meth:`Shaper.candidates`)
    positions: np.ndarray
    #: the patch's triangles (the first ``n_patch`` rows, as the front made them), then the old
    #: faces around the rim
    triangles: np.ndarray
    free: np.ndarray
    n_old: int
    n_patch: int
    #: the new vertices relaxation may move (the front's ear splits stay put)
    relaxing: np.ndarray
    #: pairs ``(i, j)``, ``i < j``, of rim vertices the mesh around already joins: no flip may
    #: add such an edge
    chords: set[tuple[int, int]]
    #: a planar frame's normal (``None`` for a developed frame)
    up: np.ndarray | None
    #: the rim's mean edge length in space
    rim_edge: float

    @property
    def front_patch(self) -> np.ndarray:
        return self.triangles[:self.n_patch]


def _flips(before: np.ndarray, after: np.ndarray, tris: np.ndarray, up: np.ndarray | None) -> bool:
    """Whether any triangle turned over between two sets of positions: its normal reversed, or
    (for a hole with a planar frame, normal ``up``) it folded over as seen along ``up``."""
    def normals(p: np.ndarray) -> np.ndarray:
        return cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])
    n_before, n_after = normals(before), normals(after)
    if np.any(np.einsum("ij,ij->i", n_before, n_after) <= 0.0):
        return True
    return up is not None and bool(np.any((n_after @ up <= 0.0) & (n_before @ up > 0.0)))


def edge_keys(tris: np.ndarray, n: int) -> np.ndarray:
    """The triangles' undirected edges as sorted keys ``i * n + j``, ``i < j``."""
    e = unique_edges(tris)
    return e[:, 0] * n + e[:, 1]


#: A triangle with an angle above this is a needle, whose normal's sign says little: a patch
#: with one is not taken to face up (:func:`faces_up`). (A crack's chord-split part of 5 needles,
#: angles to 179.1°, all facing up, had two folded onto each other across their shared edge.)
NEEDLE_DEG = 170.0


def faces_up(points: np.ndarray, tris: np.ndarray, up: np.ndarray | None) -> bool:
    """Whether every triangle faces along ``up`` (a planar frame's normal): then the patch, a disk
    whose border is the rim, projects one-to-one onto the rim's polygon and cannot cross itself.
    Not for a patch with a needle (``NEEDLE_DEG``)."""
    if up is None:
        return False
    p = points[tris]
    if not np.all(cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) @ up > 0.0):
        return False
    return not len(tris) or float(triangle_angles(points, tris).max()) <= NEEDLE_DEG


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
#:
#: On a large hole a move of a rim edge or two is a small share of the patch: the start was a
#: close model of the surface there, and rounds only cost time. So the move must also exceed
#: ``REFAIR_SHARE`` of the diagonal of the new vertices' bounding box. Measured (move over that
#: diagonal): the cylinders' 160° and 210° holes 0.20 and 0.037, the shark's 0.063-0.35, all
#: still faired again; a face scan hole 0.015 and a noisy scan's 730- and 985-edge holes 0.005
#: and 0.006, whose rounds were all turned down (the 985-edge hole: 8.6 s -> 4.7 s, same patch).
REFAIR_TRIGGER = 1.0
REFAIR_SHARE = 0.02
REFAIR_SETTLED = 0.25
REFAIR_ROUNDS = 3


def fair_in_space(positions: np.ndarray, local_tris: np.ndarray, free: np.ndarray, opts: FillOptions,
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
    kept unless its triangles degenerate. A kept result far from its start is faired again
    (``REFAIR_TRIGGER``; the report counts the rounds as ``fairing_rounds``). Returns the shape,
    and the first spatial result if rounds followed it (else ``None``): the caller keeps the
    rounds only if their shape settles into triangles about as good (:func:`settles_as_well`).
    """
    patch = local_tris[free[local_tris].any(axis=1)]
    before = quality_summary(positions, patch)
    spatial = fair(positions, local_tris, free, opts.fairing, opts.fairing_weights, plan)
    if _keeps_shape(positions, before, spatial, patch, up):
        first, moved = spatial, _moved(positions, spatial, free)
        if moved > REFAIR_TRIGGER * rim_edge and moved > REFAIR_SHARE * _diagonal(positions[free]):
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
    ``patch`` is ``before``): finite, no triangle turned over, and its triangles about as good.

    The smallest angle is one triangle's, so on a big patch one triangle can tip the choice
    (see ``ThresholdCircle.only_if_better``). A bar on the count of skewed triangles as well
    (at most k + 2 (sqrt k + 1) of skewness > 0.5 where the start has k) was tried: it keeps the
    500-edge scaling hole's choice steady, but refuses the spatial shape of the F1 sheet hole in
    ``tests/core/test_accuracy.py`` (8 -> 17 skewed of 257), which lies 0.30 rim edges RMS from
    the surface against 0.43 for the height-only fairing. Not used."""
    if not np.all(np.isfinite(shape)) or _flips(start, shape, patch, up):
        return False
    after = quality_summary(shape, patch)
    min_before = before["min_angle_deg"] or 0.0
    min_after = after["min_angle_deg"] or 0.0
    if up is None and min_after >= min(min_before, 10.0):
        return True
    return min_after >= 0.8 * min(min_before, 20.0) and (after["mean_skewness"] or 1.0) <= (before["mean_skewness"] or 0.0) + 0.1


def _diagonal(points: np.ndarray) -> float:
    """The length of the diagonal of the bounding box of ``points`` (0 for none)."""
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) if len(points) else 0.0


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


def settles_as_well(shape: tuple[np.ndarray, np.ndarray], first: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether the settled ``(positions, triangles)`` of the fairing rounds are about as good
    as those of the first spatial result (:data:`REFAIR_QUALITY_SLACK`)."""
    a, b = quality_summary(*shape), quality_summary(*first)
    return ((a["mean_skewness"] or 1.0) <= (b["mean_skewness"] or 0.0) + REFAIR_QUALITY_SLACK
            and (a["skewed_share"] or 0.0) <= (b["skewed_share"] or 0.0) + REFAIR_QUALITY_SLACK)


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


def height_fairing(frame: Frame, start: np.ndarray, uv_new: np.ndarray, local_tris: np.ndarray,
                   free: np.ndarray, opts: FillOptions, plan: dict, other_plan: dict) -> Callable[[str], np.ndarray]:
    """For a planar frame: ``faired(mode)``, the patch ``start`` (the lifted layout) with only
    its height over the frame faired in that mode, each mode solved once. The front's layout in
    the plane stays. The solver's plan (:func:`core.fairing.solve_spd`) is ``plan`` for the
    options' own mode, which the spatial fairing shares, else ``other_plan``.

    Where this and the spatial fairing lie at different distances from the true surface, the
    difference is in the heights, not in the vertices sliding sideways: moving the spatial
    result's new vertices back to the front's layout along their tangent planes changes the
    deviation of the benchmark's 30 ground-truth cases by at most 5 % (F3 scattered ordinary:
    0.0585 rim edges RMS either way, 0.0291 with the heights alone)."""
    cache: dict[str, np.ndarray] = {}

    def faired(mode: str) -> np.ndarray:
        if mode not in cache:
            frame_basis = np.vstack([frame.axes, frame.normal])
            uvh = (start - frame.origin) @ frame_basis.T
            uvh[free, :2] = uv_new
            uvh[:, 2] = fair_height(uvh, local_tris, free, mode, opts.fairing_weights,
                                    plan if mode == opts.fairing else other_plan)
            out = start.copy()
            out[free] = frame.origin + uvh[free] @ frame_basis
            cache[mode] = out
        return cache[mode]

    return faired


class Shaper:
    """The shapes of one hole's patch (:meth:`candidates`), each settled by flips and relaxation.

    ``report`` is the hole's: a shape's fallbacks (height-only fairing, fairing rounds, skipped
    relaxations) are counted there as it is made, and where one shape is kept over another the
    report holds the counts of the one kept."""

    def __init__(self, patch: LocalPatch, opts: FillOptions, report: HoleReport, flipping: bool):
        self.patch = patch
        self.opts = opts
        self.report = report
        self.flipping = flipping  # (a patch that failed its certificate is no disk to flip)
        self.front_edges = edge_keys(patch.front_patch, len(patch.positions))

    def settled(self, shape: np.ndarray, relax: bool) -> SettledShape:
        """A shape with its edges flipped for better triangles in 3D; with ``relax``, relaxed
        tangentially over the flipped connectivity in blocks of ``RELAX_BLOCK`` rounds, flipped
        again after each (flips first: the relaxation evens out a patch far better once the
        stretched diagonals are gone). Returns the positions, the triangles, how many edges
        differ from the front's and the positions to use with the front's own triangles (the
        relaxation, over other triangles, may have turned one of those over)."""
        lp = self.patch
        unflipped = shape
        patch = lp.front_patch
        flips = 0
        if self.flipping:
            patch, flips = flip_edges(shape, patch, lp.n_old, lp.chords, up=lp.up)
        left = self.opts.relax_iterations if relax else 0
        moves = bool(lp.relaxing.any())  # (a small hole's patch may have no new vertex to move)
        while left > 0:
            block = min(left, RELAX_BLOCK)
            left -= block
            if moves:
                shape = _relaxed(shape, np.vstack([patch, lp.triangles[lp.n_patch:]]), lp.relaxing, block,
                                 self.report, lp.up)
            if self.flipping and (moves or flips):  # (the same shape and triangles flip no further)
                patch, flips = flip_edges(shape, patch, lp.n_old, lp.chords, up=lp.up)
            elif not self.flipping:
                unflipped = shape
        changed = int(np.count_nonzero(~in_sorted(edge_keys(patch, len(shape)), self.front_edges)))
        return shape, patch, changed, unflipped

    def kept_unless_worse(self, preferred: SettledShape, counted: dict[str, int],
                          other: Callable[[], SettledShape]) -> SettledShape:
        """``preferred`` (a settled shape, whose counts the report holds on top of ``counted``)
        unless it settles into worse triangles than ``other()`` (:func:`settles_as_well`); the
        report then holds ``counted`` and the counts of ``other()``: those of the shape kept."""
        report = self.report
        counted_preferred, report.fallbacks = report.fallbacks, dict(counted)
        fallback = other()
        if settles_as_well(preferred[:2], fallback[:2]):
            report.fallbacks = counted_preferred
            return preferred
        return fallback

    def spatially_settled(self, fairing_opts: FillOptions, heights: Callable[[], np.ndarray] | None,
                          solver_plan: dict, start: np.ndarray) -> SettledShape:
        """The spatially faired shape from ``start``, settled; of fairing rounds
        (``REFAIR_TRIGGER``) and the first spatial result, the rounds' unless they settle into
        worse triangles."""
        lp = self.patch
        counted = dict(self.report.fallbacks)
        shape, first = fair_in_space(start, lp.triangles, lp.free, fairing_opts, self.report, lp.up, heights,
                                     solver_plan, lp.rim_edge)
        result = self.settled(shape, True)
        return result if first is None else self.kept_unless_worse(result, counted, lambda: self.settled(first, True))

    def from_either_start(self, rounder: np.ndarray, membrane: np.ndarray, plan: dict) -> SettledShape:
        """A developed hole's spatially faired shape, settled, from the thin plate's start
        (``rounder``) unless that settles into worse triangles than the membrane's (the shark's
        developed 96-edge hole keeps the membrane's: mean skewness 0.227 from the other start,
        0.159 from it)."""
        counted = dict(self.report.fallbacks)
        return self.kept_unless_worse(self.spatially_settled(self.opts, None, plan, rounder), counted,
                                      lambda: self.spatially_settled(self.opts, None, plan, membrane))

    def candidates(self, frame: Frame, uv_new: np.ndarray, lifted: np.ndarray | None,
                   ) -> list[Callable[[], SettledShape]]:
        """The patch's shapes in the order they are tried. Their starts (the lift and the faired
        height field, or a developed hole's membrane and thin plate) are made here; each shape
        is faired and settled from its start when it is asked for.

        ``lifted``: a planar frame's lift of the new points (``None`` for a developed frame).
        Planar: faired in space from the faired height field (the tri-harmonic mode: from the
        thin plate's; where it is turned down, the thin plate's spatial shape next), then the
        height field alone, then the start unfaired, relaxed and not, then the plain lift.
        Developed: faired in space from a membrane or a thin plate with uniform weights
        (:meth:`from_either_start`), then the membrane unfaired, relaxed and not.
        """
        lp, opts = self.patch, self.opts
        positions = lp.positions.copy()
        free = lp.free
        plan: dict = {}  # the solver's dissection, shared by the height and the spatial fairing
        thin_plan: dict = {}  # (the same for the thin plate's two, which the tri-harmonic mode also solves)
        height_faired: Callable[[], np.ndarray] | None = None
        lift_only = None
        if lifted is not None:
            positions[free] = lifted
            heights_faired = height_fairing(frame, positions.copy(), uv_new, lp.triangles, free, opts, plan, thin_plan)

            def height_faired() -> np.ndarray:
                return heights_faired(opts.fairing)

            lift_only = positions.copy()
            if opts.fairing != "none":
                # fairing in space starts from the faired height field, not the quadric: its
                # cotangent weights then come from a shape close to the surface (measured: half
                # the deviation on non-convex holes, and the spatial result is rarely turned
                # down). The tri-harmonic one starts from the thin plate's: a curvature-
                # continuous height field overshoots where the mesh is coarse, and its weights
                # would carry that over (the 20-edge scaling hole: 1.50 rim edges RMS from the
                # surface, 0.21 so)
                positions = heights_faired("biharmonic" if opts.fairing == "triharmonic" else opts.fairing).copy()
        else:
            # developed frame: no height field; start from the membrane
            positions[free] = fair(positions, lp.triangles, free, "harmonic", "uniform")[free]
        rounder = None
        if frame.kind == "developed" and opts.fairing != "none" and len(uv_new):
            # ... or from the thin plate with uniform weights, whichever settles better (see
            # from_either_start): a membrane sags across a hole that wraps round a sleeve, and
            # the spatial fairing's weights keep part of that (the benchmark's hole 210° round a
            # capped cylinder: 0.78 rim edges RMS from it so, 0.38 from the thin plate's start,
            # CGAL's C1 fairing 0.49)
            rounder = positions.copy()
            rounder[free] = fair(positions, lp.triangles, free, "biharmonic", "uniform")[free]
        shapes: list[Callable[[], SettledShape]] = []
        if opts.fairing != "none" and len(uv_new):
            if rounder is not None:
                shapes.append(lambda: self.from_either_start(rounder, positions, plan))
            else:
                shapes.append(lambda: self.spatially_settled(opts, height_faired, plan, positions))
            if opts.fairing == "triharmonic":
                # a curvature-continuous patch turned down (it would cut through the mesh, fold
                # onto the rim or stray) gives way to the thin plate's, made as the default makes
                # it (over the wider local mesh, which changes its weights' floors only)
                thin = replace(opts, fairing="biharmonic")
                thin_heights = (lambda: heights_faired("biharmonic")) if lifted is not None else None
                shapes.append(lambda: self.spatially_settled(thin, thin_heights, thin_plan, positions))
            if height_faired is not None:
                shapes.append(lambda: self.settled(height_faired(), False))
        shapes.append(lambda: self.settled(positions, True))
        shapes.append(lambda: self.settled(positions, False))
        if lift_only is not None and opts.fairing != "none":
            shapes.append(lambda: self.settled(lift_only, False))
        return shapes
