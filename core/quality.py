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
        return np.degrees(np.arccos(np.clip(np.nan_to_num(cos, nan=1.0), -1.0, 1.0)))

    return np.stack([angle(la, lb, lc), angle(lb, lc, la), angle(lc, la, lb)], axis=1)


def equiangle_skewness(angles_deg: np.ndarray) -> np.ndarray:
    """``max((θmax − 60°)/120°, (60° − θmin)/60°)`` per triangle: 0 equilateral, 1 degenerate."""
    if len(angles_deg) == 0:
        return np.zeros(0)
    return np.maximum((angles_deg.max(axis=1) - 60.0) / 120.0, (60.0 - angles_deg.min(axis=1)) / 60.0)


def quality_summary(points: np.ndarray, triangles: np.ndarray) -> dict[str, float | None]:
    """Smallest angle, mean and max skewness, and the share of triangles with skewness > 0.5."""
    if len(triangles) == 0:
        return {"min_angle_deg": None, "mean_skewness": None, "max_skewness": None, "skewed_share": None}
    ang = triangle_angles(points, triangles)
    skew = equiangle_skewness(ang)
    return {
        "min_angle_deg": float(ang.min()),
        "mean_skewness": float(skew.mean()),
        "max_skewness": float(skew.max()),
        "skewed_share": float((skew > 0.5).mean()),
    }
