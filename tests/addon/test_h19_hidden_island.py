"""The island inside a selected hole is hidden (H in Edit Mode): the add-on promises that loops
touching hidden geometry are left alone, yet the engine now adds the island's border and joins
its hidden faces."""
from __future__ import annotations

import bmesh
import bpy
import numpy as np

from tests.addon import meshcheck as mc
from tests.core.meshes import grid, remove_faces


def test_hidden_island_inside_selected_hole(addon) -> None:
    v, f = grid(16, 16, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    f = remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.25) < 0.1)
    obj = mc.object_from_arrays("IslandHidden", v, f)
    before = mc.mesh_arrays(obj)
    rim = [e for e in mc.boundary_edges(before.faces)
           if 0.3 < np.hypot(*(before.vertices[list(e), :2] - 0.5).T).min() < 0.45]
    mc.set_edit_mode(obj)
    bm = bmesh.from_edit_mesh(obj.data)
    island = [fa for fa in bm.faces if np.hypot(*(np.array(fa.calc_center_median())[:2] - 0.5)) < 0.12]
    assert island
    for fa in island:          # hide the island's faces (and their vertices: as H does)
        fa.hide_set(True)
    bmesh.update_edit_mesh(obj.data)
    mc.select_edge(obj, *sorted(rim[0]))
    result = bpy.ops.mesh.eafm_fill_holes()
    mc.object_mode()
    after = mc.mesh_arrays(obj)
    line = bpy.context.scene.eafm_hole_fill.last_summary
    print("\nRESULT", result, "\nREPORT LINE:", line)
    hidden_verts = {i for fa in obj.data.polygons if fa.hide for i in fa.vertices}
    new = after.faces[len(before.faces):]
    touching = sum(1 for fa in new if set(fa) & hidden_verts)
    print("new faces", len(new), "of them touching the hidden island:", touching)
    assert touching == 0, "the patch joins hidden faces"
