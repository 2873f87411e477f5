"""Every choice the EAFM method leaves open, as one frozen dataclass with documented defaults.

Lengths are in the mesh's own units. "L" below is the local target edge length: by default the
mean length of the hole's rim edges, so the patch is as dense as the mesh around it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields, replace
from typing import Any

FAIRING_MODES = ("none", "harmonic", "biharmonic", "triharmonic")
FAIRING_WEIGHTS = ("cotangent", "uniform")
INTERIORS = ("lattice", "front")

#: Upper bounds of the options (far above any useful value; see ``FillOptions.__post_init__``).
MAX_STEPS_FACTOR = 1000.0
MAX_FACTOR = 10.0
MAX_BISECTIONS = 64
MAX_ROUNDS = 1000
SIZINGS = ("rim", "uniform")


def _check_kinds(options: Any) -> None:
    """``ValueError`` unless each field of the options dataclass holds a value of its kind: a
    bool for a bool, an integer (not a bool) for an int, a finite number for a float, a string
    for a str, an instance for a nested options class (a NaN would pass every range test)."""
    for f in fields(options):
        value, kind = getattr(options, f.name), str(f.type)
        if kind == "bool":
            ok = isinstance(value, bool)
        elif kind == "int":
            ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
        elif kind == "float":
            ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
        elif kind == "str":
            ok = isinstance(value, str)
        else:
            ok = type(value).__name__ == kind
        if not ok:
            what = {"bool": "True or False", "int": "an integer", "float": "a finite number", "str": "a string"}
            raise ValueError(f"{type(options).__name__}.{f.name} must be {what.get(kind, 'a ' + kind)}, got {value!r}")


@dataclass(frozen=True)
class ThresholdCircle:
    """Correction 1: no active point inside the threshold circle of a new point.

    When no active point lies within ``radius_factor * L`` of a proposed new point, the circle is
    intersected with the nearby front segments; a segment it cuts means the new point would crowd
    that part of the front, so the segment's nearest valid endpoint is used instead.

    Off (the default), an endpoint is used whenever its triangles are valid (the thesis's
    wording; with the boundary guard on, every snap must also keep its angles above
    ``snap_min_angle_deg``). With ``only_if_better`` an endpoint is used only if the triangles it
    makes have a larger smallest angle than both the new point's own and the triangle the new
    point would later make with the segment (the sliver an unconnected point leaves): a segment
    passing half a step from the new point, short enough that the circle misses its ends, leaves
    a well-shaped triangle to come, and snapping to an end makes worse ones now. Measured with it
    on: the benchmark's 18 thesis holes are worse shaped than plain AFM's on 3 instead of 6, and
    a regular hexagon gets its six equilateral triangles instead of four with a 30° angle. It
    stays off for two reasons. The test looks one step ahead only, so the patch it leaves can
    be worse: the elephant's 12-edge hole closes without a new vertex with the snap (smallest
    angle 29°) and with one without it (16°; of its other holes that change, four are shaped
    as well or better). And on the 500-edge scaling hole the lifted patch's smallest angle
    drops from 12.9° to 11.0°, which lets the spatial fairing pass its test (see
    ``core.shaping.fair_in_space``) where it failed before, and the patch comes out slower and
    worse (1.6 s against 1.0 s, skewness 0.301 against 0.279, 5.2 against 4.6 rim edges RMS
    from the true surface).
    """

    enabled: bool = True
    radius_factor: float = 0.6
    only_if_better: bool = False


@dataclass(frozen=True)
class OverlapCheck:
    """Correction 2: a new triangle would overlap others.

    The smallest circle around the starting points (the selected front vertex and its two
    neighbours) and the proposed new point is searched for other active points; if there are any,
    the one nearest to the proposed point is connected instead. With this correction on, every
    candidate triangle is also tested against the front (no crossing edge, no active point inside).
    """

    enabled: bool = True


@dataclass(frozen=True)
class BoundaryGuard:
    """Correction 3: a new point close to the hole's boundary (the current front).

    A proposed point nearer than ``distance_factor * L`` to a front edge that is not its own
    makes a skinny triangle. The guard first looks for an active point within the threshold
    radius enlarged by ``enlarge_factor``; if there is none it moves the point to the bisection
    point (half the step), at most ``max_bisections`` times.
    """

    enabled: bool = True
    distance_factor: float = 0.35
    enlarge_factor: float = 1.6
    max_bisections: int = 3


@dataclass(frozen=True)
class FillOptions:
    """Options of :func:`core.fill_holes`.

    Attributes:
        target_edge_length: absolute edge length of the patch; 0 takes it from each hole's rim.
            A length over 6 times (``core.hole.GRADED_ABSOLUTE_RATIO``) longer or shorter
            than a hole's rim edges is graded to from 6 times longer or shorter than the rim's
            own lengths, by a quarter per unit of distance (``core.sizing.GRADING``), and that
            hole is filled by the front alone. A small hole whose rim's edges are much longer
            than the length can end before the lengths get there: a patch whose edges average
            over 1.5 times the length says so in its report (``core.api.COARSER_NOTE_FACTOR``).
        edge_length_scale: factor on the target edge length (below 1 gives a denser patch).
        sizing: how the target edge length taken from the rim varies over the hole (with
            ``target_edge_length`` 0): ``"rim"`` follows the rim's local edge lengths, so a hole
            whose rim runs from a dense part of the mesh to a coarse one gets a patch graded
            the same way (each rim point takes the mean of its two edges, smoothed along the
            rim; inside, the inverse-distance-weighted mean of those; see core.sizing);
            ``"uniform"``: the rim's mean edge length everywhere.
        fairing: ``"none"`` (the lifted patch as is), ``"harmonic"`` (membrane, flattens),
            ``"biharmonic"`` (thin plate, tangent-continuous with the surrounding surface; the
            rim and the ring of old vertices outside it are its boundary conditions) or
            ``"triharmonic"`` (curvature-continuous: the rim and two rings outside it; carries
            the surface's bending further into large holes on smooth surfaces, but also the
            noise of a scan's rings; a hole whose rim has no old neighbour with its whole star
            in the mesh, where the energy would be singular, gets the thin plate).
        fairing_weights: ``"cotangent"`` (clamped at zero; keeps the shape of flat regions) or
            ``"uniform"`` (graph Laplacian; also evens out the triangles).
        relax_iterations: rounds of tangential relaxation after fairing: each new vertex moves
            half-way towards its neighbours' centroid within its tangent plane. It evens out the
            triangles (the 2D layout is distorted where the surface is steep in the hole's
            frame) without leaving the surface. The rounds run in blocks of ten, the edges
            flipped after each (see ``flip_edges``); a block that would turn a triangle over
            is dropped, and the report counts the dropped blocks (``relaxation_skipped``).
            0 turns it off.
        flip_edges: after fairing, flip the diagonal of two patch triangles wherever that makes
            them better shaped in 3D (lower equiangle skewness); no vertex moves and no rim edge
            changes. The relaxation then runs over the flipped connectivity, and another pass
            of flips follows each block of ten relaxation rounds. It mends the slivers a slanted
            view of the rim leaves and most of the stretch of steep surfaces. The report counts
            the flips (``edge_flips``).
        max_hole_edges: holes with more rim edges than this are skipped; 0 means no limit.
        max_patch_triangles: a hole whose patch would have more triangles than this (estimated
            from its area and the target lengths before any is made) fails with the reason; 0
            means no limit. The default, two million, is about a round 3,300-edge hole at rim
            density (a 2,000-edge one takes ~30 s); a much shorter target edge length than the
            hole's would otherwise run out of memory.
        fill_outer_border: also fill loops that are the outer border of an open sheet.
        weld_pinches: a hole whose rim passes twice through one point over two distinct
            vertices at exactly the same position (a pinched vertex some tool split in two; the
            elephant of the benchmark has 65) is filled as two holes meeting at that point. Each
            part's patch joins one of the two vertices where the mesh has the other, so the pair
            must be merged for the patches to meet the mesh edge to edge. With this on, the
            report lists such pairs (``HoleReport.welds``, ``FillResult.welds``) wherever the
            merge leaves every edge around the point with at most two faces, and the add-on and
            the batch runner merge them (nothing moves; the merged vertex's faces keep their
            winding). Off: nothing is listed and a zero-width seam stays open at each pair.
        chord_split: a hole whose rim flattens in no frame (it wraps round a bend or a limb),
            where the front gets stuck, or (up to 60 rim edges) whose every patch shape would cut
            through the mesh, is split along a chord between two rim
            vertices at most two mean rim edge lengths apart into two holes, filled one after
            the other (the second faired against the first patch). The report counts the splits
            (``chord_split``) and the reason names the chord. Off, such holes fail with the reason.
        overhung_planes: where no other frame shows a rim of up to
            ``core.frame.OVERHUNG_MAX_EDGES`` edges as a simple polygon (a jagged rim round a
            strongly curved part), the planes in which it is simple though more than a tenth of
            the faces round it are seen from behind are tried, fewest so first; a patch made in
            one may fold over no rim face more sharply than 18°, whatever the creases round it
            (with ``check_intersections``). A chord split tries the chords with a part that
            only such planes flatten after the others. The report counts the patches made in
            such planes and the splits they let in (``overhung_plane``). Holes that still fail
            take longer so (``./dev.sh fuzz``, 1,000 cases: 57 more holes filled of 10,774,
            309 s instead of 273 s). Off, such holes go on to a chord split.
        circle_frame: the last resort for a hole that neither its frames nor a chord split could
            fill (its rim flattens in no frame, the front got stuck, or every patch would cut
            through the mesh): its rim laid out on a circle of its length, each edge an arc of
            its own length, is filled and the patch lifted by fairing alone, then checked like
            any other and kept only if no triangle has an angle below 1° (a rim folded onto
            itself gets no sliver cap); a flat rim that crosses itself is not tried. The report
            counts it (``circle_frame``) and names the frame ``"circle"``. Off, or when that
            patch is refused too, such holes fail with their reason.
        join_islands: a hole with islands inside (separate pieces of surface a scan left, each
            border an outer border of its own, see ``core.loops.islands``) is filled as the
            region between its rim and the islands' borders, each joined to the rim by a cut of
            its own, so the patch joins the islands to the surface around; the hole's report
            lists the islands' loops (``HoleReport.islands``), whose own reports say they are
            closed. An island's border must lie flat inside the rim in one of the rim's planar
            frames, apart from the other islands there, and within two mean rim edge lengths of
            the quadric through the rim and its ring (not a separate part above or below the
            hole); the islands that fit share one frame. The others are passed by, as are all
            if no patch joins those that fit, and both reports say so. Off: no island is
            joined. With ``fill_outer_border`` no island is detected (its border is capped like
            any other).
        threshold_circle, overlap_check, boundary_guard: the three EAFM corrections. With all
            three disabled the engine is plain AFM (Zhao et al. 2007), the thesis's baseline.
        snap_min_angle_deg: a correction connects to an existing active point only if every new
            triangle keeps its angles above this; otherwise the next candidate is tried.
        ear_split_min_angle_deg: a rim corner below 75° (in the frame and in space) is closed by
            one triangle (the ear) unless that triangle would have an angle below this and half
            the corner is larger:
            then a point on the corner's bisector makes two better triangles (a corner between
            a short and a long rim edge, common in scans). That point keeps its place through
            the smoothing and the relaxation. 0 always takes the ear. The report counts the
            splits (``ear_split``).
        check_intersections: test every patch in 3D against the faces around it and the patches
            made before it; one that would cut through them is tried with the front's own
            connectivity (no flips), then falls back to a less ambitious shape (height-only
            fairing, no relaxation, the plain lift), or the hole fails.
        reject_invalid_patches: a patch that fails the final overlap certificate is reported as
            failed and not returned. Only the benchmark turns this off, to measure the baseline.
        max_steps_factor: the front may take at most this many steps per expected triangle.
        interior: ``"lattice"``: a large hole's interior is an equilateral lattice at the target
            length, and the advancing front (with the corrections) fills the band between it and
            the rim; ``"front"``: the advancing front fills the whole hole, as in the thesis.
            The lattice is what the front tends to deep inside a hole, made in one vectorised
            step; on a 500-edge hole it cuts the front's steps by about 90 %.
        lattice_margin: the lattice keeps this far from the rim, in target lengths (>= 0.6);
            the band the front fills is about this wide. 1.7 was measured best among 1.0-2.0
            (smallest angles on round, star and steep 500-edge holes; 1.0 left 8° triangles).
        lattice_min_triangles: smaller holes get no lattice (the front fills them alone).
        lattice_smoothing: rounds of smoothing of the patch's layout in the plane after the
            front has filled the band around a lattice (the lattice's stepped border leaves
            uneven gaps; with a 1.0 L margin three rounds cut the band's share of skewed triangles
            from 10 % to 1 %).
    """

    target_edge_length: float = 0.0
    edge_length_scale: float = 1.0
    sizing: str = "rim"
    fairing: str = "biharmonic"
    fairing_weights: str = "cotangent"
    relax_iterations: int = 20
    flip_edges: bool = True
    max_hole_edges: int = 0
    max_patch_triangles: int = 2_000_000
    fill_outer_border: bool = False
    weld_pinches: bool = True
    chord_split: bool = True
    overhung_planes: bool = True
    circle_frame: bool = True
    join_islands: bool = True
    threshold_circle: ThresholdCircle = field(default_factory=ThresholdCircle)
    overlap_check: OverlapCheck = field(default_factory=OverlapCheck)
    boundary_guard: BoundaryGuard = field(default_factory=BoundaryGuard)
    snap_min_angle_deg: float = 25.0
    ear_split_min_angle_deg: float = 15.0
    check_intersections: bool = True
    reject_invalid_patches: bool = True
    max_steps_factor: float = 20.0
    interior: str = "lattice"
    lattice_margin: float = 1.7
    lattice_min_triangles: int = 200
    lattice_smoothing: int = 3

    def __post_init__(self) -> None:
        _check_kinds(self)
        for part in (self.threshold_circle, self.overlap_check, self.boundary_guard):
            _check_kinds(part)
        if not 0.0 < self.max_steps_factor <= MAX_STEPS_FACTOR:
            raise ValueError(f"max_steps_factor must be > 0 and <= {MAX_STEPS_FACTOR:g}")
        if not 0.0 <= self.snap_min_angle_deg < 60.0 or not self.ear_split_min_angle_deg < 60.0:
            raise ValueError("snap_min_angle_deg and ear_split_min_angle_deg must be below 60 (degrees), the former >= 0")
        if self.fairing not in FAIRING_MODES:
            raise ValueError(f"fairing must be one of {FAIRING_MODES}, got {self.fairing!r}")
        if self.fairing_weights not in FAIRING_WEIGHTS:
            raise ValueError(
                f"fairing_weights must be one of {FAIRING_WEIGHTS}, got {self.fairing_weights!r}"
            )
        if self.sizing not in SIZINGS:
            raise ValueError(f"sizing must be one of {SIZINGS}, got {self.sizing!r}")
        if self.interior not in INTERIORS:
            raise ValueError(f"interior must be one of {INTERIORS}, got {self.interior!r}")
        if not self.lattice_margin >= 0.6:
            raise ValueError("lattice_margin must be >= 0.6 (target lengths)")
        if self.lattice_smoothing < 0 or self.lattice_min_triangles < 0:
            raise ValueError("lattice_smoothing and lattice_min_triangles must be >= 0")
        if not self.target_edge_length >= 0.0:
            raise ValueError(f"target_edge_length must be a number >= 0 (0 = from the rim), got {self.target_edge_length!r}")
        if not self.ear_split_min_angle_deg >= 0.0:
            raise ValueError("ear_split_min_angle_deg must be >= 0 (0 = off)")
        if self.relax_iterations < 0:
            raise ValueError("relax_iterations must be >= 0")
        if not self.edge_length_scale > 0.0:
            raise ValueError("edge_length_scale must be > 0")
        if self.max_patch_triangles < 0:
            raise ValueError("max_patch_triangles must be >= 0 (0 = no limit)")
        if self.max_hole_edges < 0:
            raise ValueError("max_hole_edges must be >= 0 (0 = no limit)")
        # (upper bounds: a factor far beyond any sensible one makes every front step search the
        # whole hole, or runs out of memory)
        if not 0.0 < self.threshold_circle.radius_factor <= MAX_FACTOR:
            raise ValueError(f"threshold_circle.radius_factor must be > 0 and <= {MAX_FACTOR:g}")
        guard = self.boundary_guard
        if not (0.0 < guard.distance_factor <= MAX_FACTOR and 1.0 <= guard.enlarge_factor <= MAX_FACTOR):
            raise ValueError(f"boundary_guard needs 0 < distance_factor <= {MAX_FACTOR:g} and 1 <= enlarge_factor <= {MAX_FACTOR:g}")
        if not 0 <= guard.max_bisections <= MAX_BISECTIONS:
            raise ValueError(f"boundary_guard.max_bisections must be between 0 and {MAX_BISECTIONS}")
        if self.lattice_smoothing > MAX_ROUNDS or self.relax_iterations > MAX_ROUNDS:
            raise ValueError(f"lattice_smoothing and relax_iterations must be <= {MAX_ROUNDS}")

    @classmethod
    def plain_afm(cls, **overrides: Any) -> FillOptions:
        """The thesis's baseline: all three corrections off, and the ear split, the chord split,
        the overhung planes and the circle frame (a front rule and three fallbacks Zhao et al.'s
        AFM does not have) too."""
        base = cls(
            threshold_circle=ThresholdCircle(enabled=False),
            overlap_check=OverlapCheck(enabled=False),
            boundary_guard=BoundaryGuard(enabled=False),
            ear_split_min_angle_deg=0.0,
            chord_split=False,
            overhung_planes=False,
            circle_frame=False,
        )
        return replace(base, **overrides)

    def as_dict(self) -> dict[str, Any]:
        """Plain nested dict (for JSON reports)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if hasattr(value, "__dataclass_fields__"):
                value = {g.name: getattr(value, g.name) for g in fields(value)}
            out[f.name] = value
        return out
