"""Triangle quality measures: angles and equiangle skewness."""

from __future__ import annotations

import numpy as np


def triangle_angles(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Interior angles in degrees, ``(t, 3)``, of ``triangles`` over ``points`` (2D or 3D)."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    if len(t) == 0:
        return np.zeros((0, 3))
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    la = np.linalg.norm(b - c, axis=1)
    lb = np.linalg.norm(c - a, axis=1)
    lc = np.linalg.norm(a - b, axis=1)

    def angle(opposite: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (s1 * s1 + s2 * s2 - opposite * opposite) / (2.0 * s1 * s2)
        # NaN (a zero-length side) counts as 0°; clip takes ±inf to ±1 (np.nan_to_num does the
        # same, several times slower)
        return np.degrees(np.arccos(np.clip(np.where(np.isnan(cos), 1.0, cos), -1.0, 1.0)))

    return np.stack([angle(la, lb, lc), angle(lb, lc, la), angle(lc, la, lb)], axis=1)


def equiangle_skewness(angles_deg: np.ndarray) -> np.ndarray:
    """``max((θmax − 60°)/120°, (60° − θmin)/60°)`` per triangle: 0 equilateral, 1 degenerate."""
    if len(angles_deg) == 0:
        return np.zeros(0)
    return _skewness(angles_deg.min(axis=1), angles_deg.max(axis=1))


def _skewness(smallest: np.ndarray, largest: np.ndarray) -> np.ndarray:
    """The equiangle skewness from each triangle's smallest and largest angle (degrees)."""
    return np.maximum((largest - 60.0) / 120.0, (60.0 - smallest) / 60.0)


def _extreme_angles(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest interior angle of each triangle in degrees, from the cosines at its
    corners (two arccosines a triangle instead of three); a degenerate triangle (a side of length
    zero) gets 0° and 180°, so its skewness is 1."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    ab, bc, ca = b - a, c - b, a - c
    lab, lbc, lca = (np.einsum("ij,ij->i", e, e) for e in (ab, bc, ca))
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_a = -np.einsum("ij,ij->i", ab, ca) / np.sqrt(lab * lca)
        cos_b = -np.einsum("ij,ij->i", ab, bc) / np.sqrt(lab * lbc)
        cos_c = -np.einsum("ij,ij->i", bc, ca) / np.sqrt(lbc * lca)
    # (1D reductions: min/max over a short axis of a 2D array is several times slower)
    hi = np.maximum(np.maximum(cos_a, cos_b), cos_c)
    lo = np.minimum(np.minimum(cos_a, cos_b), cos_c)
    bad = ~(np.isfinite(hi) & np.isfinite(lo))
    smallest = np.degrees(np.arccos(np.clip(hi, -1.0, 1.0)))
    largest = np.degrees(np.arccos(np.clip(lo, -1.0, 1.0)))
    smallest[bad], largest[bad] = 0.0, 180.0
    return smallest, largest


def triangle_skewness(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Equiangle skewness per triangle straight from the corners (as ``equiangle_skewness`` of
    ``triangle_angles``, but with two arccosines a triangle instead of three); 1 for a
    degenerate triangle."""
    if len(triangles) == 0:
        return np.zeros(0)
    return _skewness(*_extreme_angles(points, triangles))


def quality_summary(points: np.ndarray, triangles: np.ndarray) -> dict[str, float | None]:
    """Smallest angle, mean and max skewness, and the share of triangles with skewness > 0.5."""
    if len(triangles) == 0:
        return {"min_angle_deg": None, "mean_skewness": None, "max_skewness": None, "skewed_share": None}
    smallest, largest = _extreme_angles(points, triangles)
    skew = _skewness(smallest, largest)
    return {
        "min_angle_deg": float(smallest.min()),
        "mean_skewness": float(skew.mean()),
        "max_skewness": float(skew.max()),
        "skewed_share": float((skew > 0.5).mean()),
    }
