"""The tool's settings: one set of properties shared by the scene settings and the operator.

:func:`_setting_properties` declares every option once. The scene's ``PropertyGroup`` (saved with
the .blend file, shown in the sidebar) and the operator (shown in the Adjust Last Operation panel)
both take their properties from it, and :func:`to_options` turns either into ``core.FillOptions``.
"""

from typing import Any

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, StringProperty

from .. import core

_FAIRING_ITEMS = [
    ("none", "None", "Keep the patch as the front built it, lifted onto the hole's frame"),
    ("harmonic", "Harmonic", "Membrane fairing: the patch spans the rim like a soap film (flattens)"),
    (
        "biharmonic",
        "Bi-harmonic",
        "Thin-plate fairing: the patch meets the surrounding surface with matching tangents",
    ),
    (
        "triharmonic",
        "Tri-harmonic",
        "Curvature-continuous fairing: carries the surface's bending further into large holes on "
        "smooth surfaces; on small holes or noisy scans it can overshoot",
    ),
]
_WEIGHT_ITEMS = [
    ("cotangent", "Cotangent", "Geometric weights (clamped at zero); keep the shape of flat regions"),
    ("uniform", "Uniform", "Graph Laplacian; also evens out the triangle sizes"),
]
_INTERIOR_ITEMS = [
    (
        "lattice",
        "Lattice",
        "A large hole's interior is a regular lattice; the advancing front fills the band around it (fast)",
    ),
    ("front", "Advancing Front", "The advancing front fills the whole hole, as the EAFM thesis describes"),
]
_EDGE_LENGTH_ITEMS = [
    (
        "AUTO",
        "From Rim",
        "Follow the rim's local edge lengths, so the patch is as dense as the mesh next to it, "
        "graded where the rim runs from a dense part to a coarse one",
    ),
    ("MEAN", "Rim Mean", "Use each hole's mean rim edge length over the whole patch"),
    ("ABSOLUTE", "Absolute", "Use the same edge length, in object units, for every hole"),
]


def _setting_properties(options: Any) -> dict[str, Any]:
    """The options of one fill as Blender properties (names match the panels and the redo panel).

    Used as the ``__annotations__`` of both the scene settings and the operator, so each option
    is declared once; the operator passes ``{"SKIP_SAVE"}`` so that it starts from the scene's
    settings rather than from Blender's memory of its last run.
    """
    return {
        "edge_length_mode": EnumProperty(
            options=options,
            name="Edge Length",
            description="How the target edge length of the patch is chosen",
            items=_EDGE_LENGTH_ITEMS,
            default="AUTO",
        ),
        "target_edge_length": FloatProperty(
            options=options,
            name="Length",
            description="Target edge length of the patch, in object units (used when Edge Length is Absolute)",
            default=0.1,
            min=1e-6,
            soft_max=10.0,
            subtype="DISTANCE",
            unit="LENGTH",
            precision=4,
        ),
        "edge_length_scale": FloatProperty(
            options=options,
            name="Density Scale",
            description="Factor on the target edge length: below 1 gives a denser patch, above 1 a coarser one",
            default=1.0,
            min=0.05,
            max=20.0,
            soft_min=0.25,
            soft_max=4.0,
        ),
        "interior": EnumProperty(
            options=options,
            name="Interior",
            description="How the inside of a large hole is filled",
            items=_INTERIOR_ITEMS,
            default="lattice",
        ),
        "fairing": EnumProperty(
            options=options,
            name="Fairing",
            description="How the new vertices are smoothed into the surrounding surface",
            items=_FAIRING_ITEMS,
            default="biharmonic",
        ),
        "fairing_weights": EnumProperty(
            options=options,
            name="Weights",
            description="Laplacian weights used by the fairing",
            items=_WEIGHT_ITEMS,
            default="cotangent",
        ),
        "flip_edges": BoolProperty(
            options=options,
            name="Flip Edges",
            description=(
                "After fairing, flip patch edges wherever that gives better-shaped triangles on the "
                "surface (mends the stretch of steep holes; the rim never changes)"
            ),
            default=True,
        ),
        "weld_pinches": BoolProperty(
            options=options,
            name="Weld Pinches",
            description=(
                "Where a hole's rim passes twice through one point over two vertices at the same "
                "position, fill it as two holes and merge the two vertices, so the patch is "
                "watertight (nothing moves)"
            ),
            default=True,
        ),
        "join_islands": BoolProperty(
            options=options,
            name="Join Islands",
            description=(
                "Fill a hole with separate pieces of surface inside it (islands a scan left) as "
                "the region between its rim and the islands' borders, joining the islands to the "
                "surface around"
            ),
            default=True,
        ),
        "max_hole_edges": IntProperty(
            options=options,
            name="Max Hole Edges",
            description="Holes with more rim edges than this are skipped (0: no limit)",
            default=0,
            min=0,
            soft_max=10000,
        ),
        "skip_outer_border": BoolProperty(
            options=options,
            name="Skip Outer Border",
            description=(
                "Leave the outer border of an open sheet (a terrain, a single-sided scan) open; "
                "only real holes are filled"
            ),
            default=True,
        ),

        "threshold_circle": BoolProperty(
            options=options,
            name="Threshold Circle",
            description=(
                "Correction 1: when a new point would crowd a nearby part of the front, use that "
                "segment's nearest valid endpoint instead"
            ),
            default=True,
        ),
        "threshold_radius_factor": FloatProperty(
            options=options,
            name="Radius",
            description=(
                "Radius of the threshold circle around a proposed point, as a multiple of the target "
                "edge length; larger values merge with the front sooner"
            ),
            default=0.6,
            min=0.01,
            max=10.0,
            soft_min=0.2,
            soft_max=1.5,
        ),
        "threshold_only_if_better": BoolProperty(
            options=options,
            name="Only If Better",
            description=(
                "Use a segment's endpoint only if its triangles are better shaped than the new "
                "point's and than the sliver the new point would later make with the segment"
            ),
            default=False,
        ),
        "overlap_check": BoolProperty(
            options=options,
            name="Overlap Check",
            description=(
                "Correction 2: search the circle through the starting points and the proposed point "
                "for other front points and connect to the nearest one, so new triangles never overlap; "
                "also tests every candidate triangle against the front"
            ),
            default=True,
        ),
        "boundary_guard": BoolProperty(
            options=options,
            name="Boundary Guard",
            description=(
                "Correction 3: a proposed point too close to another part of the front would make a "
                "skinny triangle; connect to a front point in an enlarged circle or move the point back"
            ),
            default=True,
        ),
        "guard_distance_factor": FloatProperty(
            options=options,
            name="Distance",
            description=(
                "A proposed point nearer than this multiple of the target edge length to a front edge "
                "that is not its own triggers the guard"
            ),
            default=0.35,
            min=0.001,
            max=10.0,
            soft_min=0.05,
            soft_max=1.0,
        ),
        "guard_enlarge_factor": FloatProperty(
            options=options,
            name="Enlarge",
            description="Factor on the threshold radius when the guard looks for a front point to connect to",
            default=1.6,
            min=1.0,
            max=10.0,
            soft_max=4.0,
        ),
        "guard_max_bisections": IntProperty(
            options=options,
            name="Max Bisections",
            description="How many times the guard may halve the step towards the proposed point",
            default=3,
            min=0,
            max=16,
        ),
    }


#: Names of the fill options (copied between the scene settings and the operator).
SETTING_NAMES: tuple[str, ...] = tuple(_setting_properties(set()))


def operator_properties() -> dict[str, Any]:
    """``__annotations__`` for the operator: every fill option, not remembered between runs."""
    return _setting_properties({"SKIP_SAVE"})


def _real(value: float) -> float:
    """A float property's value without its float32 noise (0.6, not 0.6000000238)."""
    return float(f"{value:.7g}")


def to_options(settings: Any) -> core.FillOptions:
    """``core.FillOptions`` from the scene settings or the operator (anything with the fill options)."""
    s = settings
    return core.FillOptions(
        target_edge_length=_real(s.target_edge_length) if s.edge_length_mode == "ABSOLUTE" else 0.0,
        edge_length_scale=_real(s.edge_length_scale),
        sizing="rim" if s.edge_length_mode == "AUTO" else "uniform",
        fairing=str(s.fairing),
        fairing_weights=str(s.fairing_weights),
        flip_edges=bool(s.flip_edges),
        weld_pinches=bool(s.weld_pinches),
        join_islands=bool(s.join_islands),
        max_hole_edges=int(s.max_hole_edges),
        fill_outer_border=not s.skip_outer_border,
        interior=str(s.interior),
        threshold_circle=core.ThresholdCircle(
            enabled=bool(s.threshold_circle),
            radius_factor=_real(s.threshold_radius_factor),
            only_if_better=bool(s.threshold_only_if_better),
        ),
        overlap_check=core.OverlapCheck(enabled=bool(s.overlap_check)),
        boundary_guard=core.BoundaryGuard(
            enabled=bool(s.boundary_guard),
            distance_factor=_real(s.guard_distance_factor),
            enlarge_factor=_real(s.guard_enlarge_factor),
            max_bisections=int(s.guard_max_bisections),
        ),
    )


def fill_unset(operator: Any, settings: Any) -> None:
    """Give ``operator`` the scene's value of every option its caller did not set."""
    for name in SETTING_NAMES:
        if not operator.properties.is_property_set(name):
            setattr(operator, name, getattr(settings, name))


def scene_settings(context: bpy.types.Context) -> Any:
    """The scene's ``EAFM_PG_settings``."""
    scene = context.scene
    if scene is None:
        raise RuntimeError("no scene in this context")
    return scene.eafm_hole_fill  # type: ignore[attr-defined]


class EAFM_PG_settings(bpy.types.PropertyGroup):
    """Per-scene settings of EAFM Hole Fill (saved with the .blend file)."""

    __annotations__ = {
        **_setting_properties(set()),
        "last_summary": StringProperty(
            name="Last Run", description="Summary of the last fill in this scene", default=""
        ),
        # How often each correction acted in the last run (shown in its sub-panel).
        "last_threshold_circle_uses": IntProperty(default=0, min=0),
        "last_overlap_check_uses": IntProperty(default=0, min=0),
        "last_boundary_guard_uses": IntProperty(default=0, min=0),
    }


def register() -> None:
    bpy.utils.register_class(EAFM_PG_settings)
    bpy.types.Scene.eafm_hole_fill = PointerProperty(type=EAFM_PG_settings)  # type: ignore[attr-defined]


def unregister() -> None:
    del bpy.types.Scene.eafm_hole_fill  # type: ignore[attr-defined]
    bpy.utils.unregister_class(EAFM_PG_settings)
