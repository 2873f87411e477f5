"""What happened to each hole: the per-hole report and the result of a fill."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from .loops import label_components

FILLED = "filled"
SKIPPED = "skipped"
FAILED = "failed"

#: Counter names of the three corrections (see core.options).
CORRECTION_COUNTERS = (
    "threshold_circle",
    "overlap_check",
    "boundary_guard_enlarged",
    "boundary_guard_bisection",
)
#: Counter names of the baseline rules and the fallbacks that keep the front terminating.
FALLBACK_COUNTERS = (
    "merged",
    "deferred",
    "ear_clip_closure",
    "rejected_candidates",
    "fairing_height_only",
    "fairing_rounds",
    "relaxation_skipped",
    "intersection_fallback",
    "frame_retries",
    "lattice_fallback",
    "edge_flips",
    "ear_split",
    "chord_split",
    "overhung_plane",
    "circle_frame",
)

#: Reason given for loops left open by the outer-border policy (tools may match on it).
REASON_OUTER_BORDER = "outer border of an open sheet (filling outer borders is off)"


#: What happened to a loop, as a word a tool can branch on (``HoleReport.code``; the reason is
#: prose, which may change): a loop not filled gets the code of the first of these its reason
#: opens with, else ``"other"``; a filled loop ``"filled"``, or ``"partly_open"`` where part of
#: it was left open. (Written out here, not taken from the modules that give the reasons, which
#: import this one; ``tests/core/test_api_contract.py`` checks that every reason they define
#: has a code, and so do the fuzz checks for every reason a fill gives; the add-on's own two,
#: on shape keys and on a closing triangle Blender has already, are here too.)
REASON_CODES: tuple[tuple[str, str], ...] = (
    ("outer border of an open sheet", "outer_border"),
    ("the loop is the border of a single face", "lone_face"),
    ("the same loop as loop ", "repeated_loop"),
    ("the hole has ", "too_large"),
    ("the patch would have about", "too_many_triangles"),
    ("a separate piece of surface lies inside the hole", "island_held"),
    ("no patch joins the island inside", "island_unjoined"),
    ("no clear cut joins the rim to", "island_unjoined"),
    ("faces inside the hole hang on its rim", "hanging_faces"),
    ("the loop is an unmerged seam", "unmerged_seam"),
    ("the slit's twin vertices part in shape key", "unmerged_seam"),
    ("the loop does not run along the mesh's boundary", "not_boundary"),
    ("too few points", "too_few_points"),
    ("the rim visits vertex", "repeated_vertex"),
    ("the rim has non-finite", "non_finite"),
    ("a vertex of the faces round the rim has non-finite", "non_finite"),
    ("zero-length rim edge", "zero_length_edge"),
    ("coincident rim points", "coincident_points"),
    ("faces at the rim are wound against their neighbours", "miswound_rim"),
    ("non-manifold edge at the rim", "non_manifold"),
    ("the rim is degenerate", "degenerate_rim"),
    ("the rim does not flatten", "no_frame"),
    ("the front ", "front_stuck"),
    ("the patch border is not the rim", "front_stuck"),
    ("the patch would cut through the mesh", "cuts_through"),
    ("the patch failed its overlap check", "cuts_through"),
    ("the one triangle that closes", "cuts_through"),
    ("the sliver that would close the gap", "cuts_through"),
    ("the patch would lay a triangle on the three corners", "on_old_face"),
    ("the patch would run an edge between two rim vertices", "on_old_face"),
    ("the closing triangle already exists as a face", "on_old_face"),
    ("numerical failure", "numerical"),
    ("fairing produced non-finite", "numerical"),
    ("the loop lies on a mirror plane", "mirror_seam"),
    ("no stretch of the loop off the mirror plane is selected", "mirror_unselected"),
    ("the mesh reaches across the mirror plane", "mirror"),
    ("the patch would reach across a mirror plane", "mirror"),
    ("the patch would touch the mirror plane", "mirror"),
    ("the patch lies wholly beyond the mirror plane", "mirror"),
    ("the hole opens onto another mirror plane", "mirror"),
    ("the hole opens onto more than one mirror plane", "mirror"),
)


def reason_code(status: str, reason: str) -> str:
    """The code of a loop reported ``status`` with ``reason`` (:data:`REASON_CODES`)."""
    if status == FILLED:
        return "partly_open" if partly_open(status, reason) else "filled"
    return next((code for opening, code in REASON_CODES if reason.startswith(opening)), "other")


#: In the reason of a filled loop part of which was left open (a loop along a mirror seam whose
#: holes are filled each on its own: see core.mirror.NOTE_PART_OPEN).
PART_OPEN = (" of the loop failed, left open", " of the loop skipped, left open")


def partly_open(status: str, reason: str) -> bool:
    """Whether a loop reported ``status`` with ``reason`` was filled with part of it left open."""
    return status == FILLED and any(mark in reason for mark in PART_OPEN)


@dataclass
class HoleReport:
    """One boundary loop and what the engine did with it.

    Quality figures are over the patch's triangles in 3D: ``min_angle_deg`` the smallest angle,
    skewness the equiangle skewness (0 equilateral, 1 degenerate), ``skewed_share`` the share of
    triangles with skewness above 0.5. They are ``None`` when nothing was filled. ``welds``:
    pairs ``[merge, keep]`` of old vertices at one position that this patch treats as one (see
    ``FillOptions.weld_pinches``); the caller merges ``merge`` into ``keep``. ``islands``: the
    indices of the loops round islands inside the hole that this patch joins (see
    ``FillOptions.join_islands``); the patch's border is then the rim and those loops, and their
    own reports are ``filled`` with no figures of their own.
    """

    index: int
    status: str
    reason: str
    boundary_edges: int
    loop: list[int] = field(repr=False)
    new_vertices: int = 0
    triangles: int = 0
    frame: str = ""
    lattice_triangles: int = 0
    corrections: dict[str, int] = field(default_factory=lambda: dict.fromkeys(CORRECTION_COUNTERS, 0))
    fallbacks: dict[str, int] = field(default_factory=lambda: dict.fromkeys(FALLBACK_COUNTERS, 0))
    min_angle_deg: float | None = None
    mean_skewness: float | None = None
    max_skewness: float | None = None
    skewed_share: float | None = None
    welds: list[list[int]] = field(default_factory=list)
    islands: list[int] = field(default_factory=list)
    seconds: float = 0.0

    def add_note(self, note: str) -> None:
        """Append ``note`` to the reason, after a "; " if there is one."""
        self.reason = f"{self.reason}; {note}" if self.reason else note

    def add_counts(self, other: HoleReport) -> None:
        """Add the correction and fallback counters of ``other`` (a part of this hole) to these."""
        for mine, theirs in ((self.corrections, other.corrections), (self.fallbacks, other.fallbacks)):
            for key in mine:
                mine[key] += theirs.get(key, 0)

    @property
    def code(self) -> str:
        """What happened, as a word a tool can branch on (:data:`REASON_CODES`)."""
        return reason_code(self.status, self.reason)

    def as_dict(self, with_loop: bool = False) -> dict[str, Any]:
        """The fields as a dict (with ``code`` after ``reason``), the loop only ``with_loop``."""
        data = asdict(self)
        data = {**{k: data[k] for k in ("index", "status", "reason")}, "code": self.code, **data}
        if not with_loop:
            data.pop("loop")
        return data


def weld_pairs(holes: Iterable[HoleReport]) -> np.ndarray:
    """The ``welds`` of ``holes`` as ``(k, 2)`` pairs ``[merge, keep]``, each group of vertices
    joined by them merged into its smallest index."""
    pairs = np.array([pair for hole in holes for pair in hole.welds], dtype=np.int64).reshape(-1, 2)
    ids, local = np.unique(pairs, return_inverse=True)
    local = local.reshape(-1, 2)
    keep = ids[label_components(local[:, 0], local[:, 1], len(ids))]
    merged = keep != ids
    return np.stack([ids[merged], keep[merged]], axis=1)


@dataclass
class FillResult:
    """Output of :func:`core.fill_holes`.

    Attributes:
        vertices: ``(k, 3) float64`` positions of the new vertices; their indices follow the
            input's, so new vertex ``i`` has index ``n + i``.
        triangles: ``(t, 3) int64`` new triangles, indices into the old vertices followed by the
            new ones, wound so that every rim edge is used opposite to its boundary half-edge
            (of the mesh with the faces turned over that :func:`core.loops.wound_alike` turns),
            except the patch of a hole whose rim faces are mostly such faces, which is wound as
            they are (its report says ``core.api.NOTE_TURNED_ROUND``).
        triangle_hole: ``(t,)`` index of the hole (into ``holes``) that each new triangle fills.
        vertex_hole: ``(k,)`` index of the hole that each new vertex belongs to.
        holes: one report per boundary loop that was considered.
        turned: ``(k,) int64`` the input triangles the engine took as turned over: those wound
            against most of their part of the mesh (:func:`core.loops.wound_alike`), and the
            faces of islands wound against the surface round their hole. They are left as they
            are; each patch is wound as most of the faces at its rim.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    triangle_hole: np.ndarray
    vertex_hole: np.ndarray
    holes: list[HoleReport]
    seconds: float = 0.0
    turned: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def welds(self) -> np.ndarray:
        """``(k, 2) int64`` pairs ``[merge, keep]`` of old vertices to merge, over the filled
        holes: every ``keep`` is itself kept, so merging them in any order gives the same mesh.
        The triangles reference both vertices of a pair, as the mesh around each one does."""
        return weld_pairs(h for h in self.holes if h.status == FILLED)

    @classmethod
    def assembled(cls, vertices: list[np.ndarray], triangles: list[np.ndarray], triangle_hole: list[np.ndarray],
                  vertex_hole: list[np.ndarray], holes: list[HoleReport], seconds: float) -> FillResult:
        """A result from the patches' pieces, hole by hole (each list may be empty)."""
        return cls(
            vertices=np.vstack(vertices) if vertices else np.zeros((0, 3)),
            triangles=np.vstack(triangles) if triangles else np.zeros((0, 3), dtype=np.int64),
            triangle_hole=np.concatenate(triangle_hole) if triangle_hole else np.zeros(0, dtype=np.int64),
            vertex_hole=np.concatenate(vertex_hole) if vertex_hole else np.zeros(0, dtype=np.int64),
            holes=holes,
            seconds=seconds,
        )

    def count(self, status: str) -> int:
        return sum(1 for h in self.holes if h.status == status)

    @property
    def filled(self) -> int:
        return self.count(FILLED)

    @property
    def skipped(self) -> int:
        return self.count(SKIPPED)

    @property
    def failed(self) -> int:
        return self.count(FAILED)

    def totals(self) -> dict[str, Any]:
        """Totals over all holes (the same field names as the per-hole entries where they apply)."""
        filled = [h for h in self.holes if h.status == FILLED]
        tri_counts = [h.triangles for h in filled]
        weighted = sum(h.triangles * (h.mean_skewness or 0.0) for h in filled)
        skewed = sum(h.triangles * (h.skewed_share or 0.0) for h in filled)
        n_tri = sum(tri_counts)
        return {
            "holes": len(self.holes),
            "filled": len(filled),
            "skipped": self.skipped,
            "failed": self.failed,
            "new_vertices": sum(h.new_vertices for h in filled),
            "triangles": n_tri,
            "min_angle_deg": min((h.min_angle_deg for h in filled if h.min_angle_deg is not None), default=None),
            "mean_skewness": weighted / n_tri if n_tri else None,
            "max_skewness": max((h.max_skewness for h in filled if h.max_skewness is not None), default=None),
            "skewed_share": skewed / n_tri if n_tri else None,
            "seconds": self.seconds,
        }

    def summary(self) -> str:
        """One line for a status bar or a log."""
        t = self.totals()
        text = f"{t['filled']} filled, {t['skipped']} skipped, {t['failed']} failed"
        partly = sum(partly_open(h.status, h.reason) for h in self.holes)
        if partly:  # (a loop along a mirror seam whose holes are filled each on its own)
            text += f" ({partly} of the filled with part of the loop left open)"
        text += f"; +{t['triangles']} triangles"
        if t["triangles"]:
            text += f", min angle {t['min_angle_deg']:.1f}°, mean skewness {t['mean_skewness']:.3f}"
        return text + f", {t['seconds']:.2f} s"
