"""The add-on's fill of a big mesh with few holes, in real Blender: reading, the engine, writing.

A 1000 x 1000 grid (2M triangles, gently wavy) with 10 small holes, made into a mesh object and
filled through ``eafm_addon.bridge`` as the operator does, in Object Mode and in Edit Mode. On
a scan of that size the time is mostly reading the mesh out of Blender and writing the patch
back, not the engine.

    .venv/bin/python tests/benchmark/blender_big_mesh.py              # Blender from bpy (5.0)
    .venv-bl42/bin/python tests/benchmark/blender_big_mesh.py 600     # 4.2, a 600 x 600 grid

Prints one line per mode: faces, holes filled, and the seconds of the three steps.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="eafm-bench-user-"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

# the repository is the extension's package (as inside Blender): import it under that name
_link = Path(tempfile.mkdtemp(prefix="eafm-bench-pkg-")) / "eafm_hole_fill"
_link.symlink_to(ROOT)
sys.path.insert(0, str(_link.parent))
from eafm_hole_fill.eafm_addon import bridge  # noqa: E402


def grid_object(n: int, holes: int = 10) -> bpy.types.Object:
    """An n x n grid of quads split into triangles, wavy in z, with ``holes`` holes (the 6
    triangles round a vertex removed), as a new mesh object."""
    x, y = np.meshgrid(np.linspace(0.0, 1.0, n + 1), np.linspace(0.0, 1.0, n + 1))
    v = np.column_stack([x.ravel(), y.ravel(), 0.05 * np.sin(6 * x.ravel()) * np.cos(5 * y.ravel())])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    rng = np.random.default_rng(0)
    rows, cols = rng.integers(n // 10, n - n // 10, size=(2, holes))
    centres = idx[rows, cols]
    f = f[~np.isin(f, centres).any(axis=1)]
    me = bpy.data.meshes.new("grid")
    me.vertices.add(len(v))
    me.vertices.foreach_set("co", v.astype(np.float32).ravel())
    me.loops.add(3 * len(f))
    me.loops.foreach_set("vertex_index", f.astype(np.int32).ravel())
    me.polygons.add(len(f))
    me.polygons.foreach_set("loop_start", np.arange(0, 3 * len(f), 3, dtype=np.int32))
    me.polygons.foreach_set("loop_total", np.full(len(f), 3, dtype=np.int32))
    me.update(calc_edges=True)
    obj = bpy.data.objects.new("grid", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    # once through Edit Mode, as a mesh that was ever edited has been: Blender 5.0's edge
    # calculation leaves '.select_edge' an INT32_2D attribute, which the add-on then reads
    # element by element (0.95 s on these 3M edges); the round trip stores it as booleans
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.object.mode_set(mode="OBJECT")
    _ = len(me.loop_triangles)  # (Blender's own triangulation, as a displayed mesh has it)
    return obj


def main(argv: list[str]) -> int:
    n = int(argv[0]) if argv else 1000
    print(f"Blender {bpy.app.version_string}, a {n} x {n} grid")
    for mode in ("OBJECT", "EDIT"):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        obj = grid_object(n)
        if mode == "EDIT":
            bpy.ops.object.mode_set(mode="EDIT")
        t0 = time.perf_counter()
        prepared = bridge.prepare_fill(obj)
        t1 = time.perf_counter()
        result = bridge.compute_fill(prepared)
        t2 = time.perf_counter()
        bridge.apply_fill(prepared, result)
        t3 = time.perf_counter()
        filled = sum(h.status == "filled" for h in result.holes) if result else 0
        print(f"{mode:6s} {len(prepared.whole.triangles):>9,} faces  {filled:>3} filled  read {t1 - t0:5.2f} s  "
              f"engine {t2 - t1:5.2f} s  write {t3 - t2:5.2f} s  all {t3 - t0:5.2f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
