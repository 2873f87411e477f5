"""EAFM hole filling: the engine. Plain numpy arrays in, arrays out; nothing from Blender.

Typical use::

    from core import fill_holes, FillOptions
    result = fill_holes(vertices, triangles)            # every hole, outer borders left open
    all_v = np.vstack([vertices, result.vertices])
    all_f = np.vstack([triangles, result.triangles])
    for hole in result.holes:
        print(hole.status, hole.reason, hole.triangles)
"""

from .api import fill_holes, interpolate_new_values
from .cancel import Cancelled
from .loops import boundary_halfedges, is_outer_border, nonmanifold_edges, trace_loops
from .options import BoundaryGuard, FillOptions, OverlapCheck, ThresholdCircle
from .quality import equiangle_skewness, quality_summary, triangle_angles
from .report import FAILED, FILLED, REASON_OUTER_BORDER, SKIPPED, FillResult, HoleReport

__all__ = [
    "FAILED",
    "FILLED",
    "REASON_OUTER_BORDER",
    "SKIPPED",
    "BoundaryGuard",
    "Cancelled",
    "FillOptions",
    "FillResult",
    "HoleReport",
    "OverlapCheck",
    "ThresholdCircle",
    "boundary_halfedges",
    "equiangle_skewness",
    "fill_holes",
    "interpolate_new_values",
    "is_outer_border",
    "nonmanifold_edges",
    "quality_summary",
    "trace_loops",
    "triangle_angles",
]
