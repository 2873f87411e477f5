"""Minimal reproductions of engine problems the benchmark found. Run from the repo root:

    .venv/bin/python tests/benchmark/repro/repro.py

1. elephant_coincident_rim.npz: a rim that passes twice through the same position via two
   different vertex indices (the CGAL elephant has 65 duplicated positions). The engine reports
   "coincident rim points" and fails the hole; Blender and PyMeshLab fill such holes (38 of the
   106 elephant holes fail this way). Splitting the loop at the coincident pair would fill them.
2. terrain_small_holes.npz: with loops=None (the default policy) 7 of the 12 small holes
   (3-7 edges) of the CGAL terrain are skipped as "outer border of an open sheet"; only the
   432-edge loop is the real border. (Their rims may wind against their faces - flipped slivers;
   then the skip is defensible, but the reason text should say so.)
3. scaling_500_edges.npz: one 500-edge hole at rim density on Franke's F1. The patch's mean edge
   is ~0.56 of the rim's (about 3x the triangles CGAL makes at density sqrt(2)), and fill +
   fairing takes ~10 s here (floor: about 1 s, and 3x faster than CGAL's 1.3 s).
4. tests/data/mech-holes-shark.obj: 2-3 of the 4 holes (96, 80[, 80] edges, depending on the
   engine revision) fail with "the rim does not flatten to a simple polygon"; CGAL, PyMeshLab and Blender fill all four (issue 2 asks
   for curved/folded rims to be filled, e.g. with per-vertex frames or splitting).
5. tests/benchmark/data/face000.ply, default policy: ~20 missing-data holes (3-64 edges) are
   skipped as "outer border of an open sheet" (only the 2,468-edge loop is the border; an earlier
   revision also failed that one with "the rim visits vertex 34296 more than once").
6. bunny10k (tests/data): 3 EAFM patch triangles intersect the rest of the mesh (the benchmark's
   triangle-triangle check): `./dev.sh bench --groups scan --methods eafm`.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent.parent))

import core  # noqa: E402


def edge_ratio(V: np.ndarray, res: core.FillResult, loop: np.ndarray) -> float:
    P = np.vstack([V, res.vertices])
    T = res.triangles
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    rim = np.linalg.norm(V[loop] - V[np.roll(loop, -1)], axis=1).mean()
    return float(np.linalg.norm(P[e[:, 0]] - P[e[:, 1]], axis=1).mean() / rim)


def main() -> None:
    d = np.load(HERE / "elephant_coincident_rim.npz")
    res = core.fill_holes(d["V"], d["F"], loops=[d["loop"]])
    print("1. elephant rim with a repeated position:", res.holes[0].status, "-", res.holes[0].reason)

    d = np.load(HERE / "terrain_small_holes.npz")
    res = core.fill_holes(d["V"], d["F"])
    skipped = [(h.boundary_edges, h.reason) for h in res.holes if h.status == "skipped"]
    print(f"2. terrain, default policy: {res.filled} filled, skipped {len(skipped)}:", skipped[:4])

    d = np.load(HERE / "scaling_500_edges.npz")
    t0 = time.perf_counter()
    res = core.fill_holes(d["V"], d["F"], loops=[d["loop"]])
    dt = time.perf_counter() - t0
    print(f"3. 500-edge hole: {res.holes[0].status}, {len(res.triangles)} triangles, "
          f"patch edge / rim edge {edge_ratio(d['V'], res, d['loop']):.2f}, {dt:.2f} s")

    sys.path.insert(0, str(HERE.parent))
    import bench_mesh

    V, F = bench_mesh.read_obj(HERE.parent.parent / "data" / "mech-holes-shark.obj")
    res = core.fill_holes(V, F)
    print("4. shark:", [(h.boundary_edges, h.status, h.reason) for h in res.holes])

    V, F = bench_mesh.compact(*bench_mesh.read_ply(HERE.parent / "data" / "face000.ply"))
    res = core.fill_holes(V, F)
    small = [h.boundary_edges for h in res.holes if h.status == "skipped" and h.boundary_edges < 100]
    big = [(h.boundary_edges, h.status, h.reason) for h in res.holes if h.boundary_edges >= 1000]
    print(f"5. face scan: {res.filled} filled; small holes skipped as outer border: {small}; border: {big}")


if __name__ == "__main__":
    main()
