"""Assertions on filled patches shared by the engine's tests."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

import core

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"


def fuzz_run() -> ModuleType:
    """tests/fuzz/run.py (and through it the fuzz suite's ``generate`` and ``checks``), loaded
    once: it is a script, not a package."""
    if "eafm_fuzz_run" not in sys.modules:
        spec = importlib.util.spec_from_file_location("eafm_fuzz_run", FUZZ / "run.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules["eafm_fuzz_run"] = module
        spec.loader.exec_module(module)
    return sys.modules["eafm_fuzz_run"]


def patch_of(result: core.FillResult, hole: int) -> np.ndarray:
    return result.triangles[result.triangle_hole == hole]


def assert_disk_closing(tris: np.ndarray, loop: np.ndarray) -> None:
    """The patch is an edge-manifold disk whose border is the loop, traversed the other way."""
    he = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    keys = {tuple(e) for e in he.tolist()}
    assert len(keys) == len(he), "a directed edge is used twice (winding or manifoldness broken)"
    border = {e for e in keys if (e[1], e[0]) not in keys}
    expected = {(int(loop[(i + 1) % len(loop)]), int(loop[i])) for i in range(len(loop))}
    assert border == expected, "the patch border is not the reversed rim"
    # a disk: V - E + F == 1
    n_v = len(np.unique(tris))
    n_e = len({tuple(sorted(e)) for e in keys})
    assert n_v - n_e + len(tris) == 1, "the patch is not a topological disk"


def assert_embedded_in_plane(points2d: np.ndarray, tris: np.ndarray, rim2d: np.ndarray) -> None:
    """Seen in the plane, every triangle is positively oriented and they tile the rim polygon
    exactly once: no overlap, no fold."""
    a, b, c = points2d[tris[:, 0]], points2d[tris[:, 1]], points2d[tris[:, 2]]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    assert area2.min() > 0.0, f"{int((area2 <= 0).sum())} triangles fold over in the plane"
    x, y = rim2d[:, 0], rim2d[:, 1]
    poly2 = abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))
    assert abs(area2.sum() - poly2) <= 1e-6 * poly2, "patch triangles overlap"


def points_in_polygon(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule, vectorised."""
    x, y = pts[:, 0][:, None], pts[:, 1][:, None]
    x1, y1 = poly[:, 0][None, :], poly[:, 1][None, :]
    x2, y2 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    crosses = ((y1 > y) != (y2 > y)) & (x < (x2 - x1) * (y - y1) / np.where(y2 == y1, 1e-300, y2 - y1) + x1)
    return crosses.sum(axis=1) % 2 == 1


def min_patch_angle(vertices: np.ndarray, result: core.FillResult) -> float:
    allv = np.vstack([vertices, result.vertices])
    return float(core.triangle_angles(allv, result.triangles).min())
