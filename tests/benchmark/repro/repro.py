"""Minimal reproductions of the engine's open problems. Run from the repo root:

    .venv-bench/bin/python tests/benchmark/repro/repro.py          # EAFM alone
    .venv-bench/bin/python tests/benchmark/repro/repro.py --cgal   # and CGAL's fill beside it

Each case prints what the engine does and the figure that is wrong. The hole cases were cut into
meshes in tests/data by an audit on holes the benchmark does not have (2026-12-18): the ``.npz``
files hold the indices of the faces removed from the file named in them, after the benchmark's
own cleaning (``bench_mesh.remove_faces_clean`` keeps every rim simple), so the removed faces are
the ground truth.

1. scaling_500_edges.npz: one 500-edge hole at rim density on Franke's F1. Fill and fairing take
   about 2 s on this 2-core machine (the floor: about 1 s, and 3x faster than CGAL's 1.0-1.2 s).
2. tests/data/mech-holes-shark.obj: the second 80-edge hole runs along a fin whose faces meet at
   8°; every patch folds onto the fin's slivers, and the hole fails (CGAL's fill there has 3
   triangles crossing the mesh).
3. bunny10k_jagged_hole.npz: a 40-edge hole with a zigzag rim round a strongly curved part of
   the bunny. It failed "the rim does not flatten": the plane of its vector area shows the rim
   as a simple polygon, but 36 % of the rim's faces are seen from behind in it (more than
   ``core.frame.FLIPPED_FACE_SHARE``), and developed, the rim crosses itself. Such planes are now
   tried where nothing else flattens a rim (``FillOptions.overhung_planes``). So it is filled,
   split along chords: 42 triangles, 14.8°, 0.362 rim edges RMS from the truth, about 1.3 s.
   Open: CGAL's fill is closer (64 triangles, 20.0°, 0.311), in milliseconds.
4. elephant_trunk_tip_wrap.npz: a 21-edge hole 330° round the trunk's tip, filled in a developed
   frame, gets a 9.3° triangle of three rim vertices (103.7/67.0/9.3 in space; in the developed
   frame an ear of 55.8°): an earlier merge joined the front to the far rim vertex. The rim's
   smallest corner is 31° (CGAL: 24.5°, and 0.18 rim edges RMS from the truth against 0.19).
5. elephant_leg_wrap.npz: a 26-edge hole 330° round a leg: 0.37 rim edges RMS from the removed
   surface and a 10.7° triangle, CGAL 0.12 and 20.7° (fairing rounds, which a move of 0.86 rim
   edges does not trigger, give 0.29 and 22.8°; a trigger of half a rim edge makes the benchmark's
   120° cylinder hole 0.077 instead of 0.031).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE.parent))

import bench_mesh  # noqa: E402
import measures  # noqa: E402

import core  # noqa: E402


def cut_case(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, Callable[[np.ndarray], np.ndarray]]:
    """The mesh of a cut case, its hole's loop, and the distance to the removed faces (the truth)."""
    d = np.load(HERE / name)
    v0, f0 = bench_mesh.read_obj(ROOT / "tests" / "data" / str(d["source"]))
    keep = np.ones(len(f0), dtype=bool)
    keep[d["removed"]] = False
    v, f = bench_mesh.compact(v0, f0[keep])
    touched = np.zeros(len(v0), dtype=bool)
    touched[f0[~keep].ravel()] = True
    used = np.unique(f0[keep])
    loop = next(lp for lp in core.trace_loops(f) if touched[used[lp]].any())
    removed = f0[~keep]
    return v, f, loop, lambda points: measures.point_triangle_distance(points, v0, removed)


def report(label: str, v: np.ndarray, f: np.ndarray, loop: np.ndarray, truth: Callable[[np.ndarray], np.ndarray] | None,
           with_cgal: bool) -> None:
    t0 = time.perf_counter()
    res = core.fill_holes(v, f, loops=[loop])
    seconds = time.perf_counter() - t0
    hole = res.holes[0]
    rim = float(np.linalg.norm(v[loop] - v[np.roll(loop, -1)], axis=1).mean())
    text = f"{label}: EAFM {hole.status} ({hole.code}, frame {hole.frame or '-'}), {len(res.triangles)} triangles"
    if hole.status == core.FILLED:
        points = np.vstack([v, res.vertices])
        text += f", smallest angle {hole.min_angle_deg:.1f}°"
        if truth is not None:
            text += f", {measures.deviation(truth, points, res.triangles)[0] / rim:.3f} rim edges RMS from the truth"
    print(text + f", {seconds:.2f} s")
    if with_cgal:
        import methods

        out = methods.fill_cgal("cgal", v, f, [loop], False)
        new = out["F_out"][len(f):]
        angles = measures.triangle_angles(out["V_out"], new)
        text = f"{' ' * len(label)}  CGAL {len(new)} triangles, smallest angle {float(angles.min()):.1f}°"
        if truth is not None:
            text += f", {measures.deviation(truth, out['V_out'], new)[0] / rim:.3f} rim edges RMS from the truth"
        print(text + f", {out['seconds']:.2f} s")


def main() -> None:
    with_cgal = "--cgal" in sys.argv[1:]
    d = np.load(HERE / "scaling_500_edges.npz")
    report("1. 500-edge scaling hole", d["V"], d["F"], d["loop"], None, with_cgal)
    v, f = bench_mesh.read_obj(ROOT / "tests" / "data" / "mech-holes-shark.obj")
    res = core.fill_holes(v, f)
    print("2. shark:", [(h.boundary_edges, h.status, h.code) for h in res.holes])
    for k, name in ((3, "bunny10k_jagged_hole.npz"), (4, "elephant_trunk_tip_wrap.npz"), (5, "elephant_leg_wrap.npz")):
        report(f"{k}. {name[:-4]}", *cut_case(name), with_cgal)


if __name__ == "__main__":
    main()
