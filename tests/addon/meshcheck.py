"""Test meshes and the geometry checks every add-on test makes (real bpy meshes, read as arrays)."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import bmesh
import bpy
import numpy as np

DATA = Path(__file__).resolve().parents[1] / "data"

# --- building test objects ------------------------------------------------------------------


def link_object(name: str, bm: bmesh.types.BMesh) -> bpy.types.Object:
    """A new mesh object from ``bm`` (freed), linked to the scene, selected and active."""
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    return obj


def uv_sphere_bmesh(segments: int = 32, rings: int = 16) -> bmesh.types.BMesh:
    bm = bmesh.new()
    bm.loops.layers.uv.new("UVMap")
    bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings, radius=1.0, calc_uvs=True)
    return bm


def delete_faces(bm: bmesh.types.BMesh, predicate) -> int:
    """Delete the faces whose centre satisfies ``predicate(centre)``; returns how many."""
    faces = [f for f in bm.faces if predicate(f.calc_center_median())]
    bmesh.ops.delete(bm, geom=faces, context="FACES_ONLY")
    return len(faces)


def sphere_with_cap_hole(name: str = "Sphere") -> bpy.types.Object:
    """UV sphere (with UVs, smooth, material 1) missing the faces above z = 0.8."""
    bm = uv_sphere_bmesh()
    for f in bm.faces:
        f.smooth = True
        f.material_index = 1
    assert delete_faces(bm, lambda c: c.z > 0.8) > 0
    return link_object(name, bm)


def sphere_with_three_holes(name: str = "Sphere3") -> bpy.types.Object:
    """UV sphere with holes at the top, at the bottom and on the side (+x)."""
    bm = uv_sphere_bmesh()
    delete_faces(bm, lambda c: c.z > 0.85 or c.z < -0.85 or (c.x > 0.8 and abs(c.z) < 0.3 and abs(c.y) < 0.3))
    return link_object(name, bm)


def grid_with_hole(name: str = "Grid", segments: int = 10) -> bpy.types.Object:
    """Open square grid (quads) with an interior hole of 2x2 quads."""
    bm = bmesh.new()
    bm.loops.layers.uv.new("UVMap")
    bmesh.ops.create_grid(bm, x_segments=segments, y_segments=segments, size=1.0, calc_uvs=True)
    cell = 2.0 / segments
    assert delete_faces(bm, lambda c: abs(c.x) < cell * 1.01 and abs(c.y) < cell * 1.01) == 4
    return link_object(name, bm)


def object_from_arrays(name: str, vertices: np.ndarray, faces: np.ndarray) -> bpy.types.Object:
    """A mesh object with exactly these vertices (in this order) and faces."""
    bm = bmesh.new()
    verts = [bm.verts.new(p) for p in vertices.tolist()]
    for face in faces.tolist():
        bm.faces.new([verts[i] for i in face])
    return link_object(name, bm)


def face_positions(mesh: MeshArrays, faces: list[list[int]] | None = None) -> set[tuple]:
    """Each face as the cycle of its corner positions, started at its smallest (winding kept)."""
    out = set()
    for face in mesh.faces if faces is None else faces:
        corners = [tuple(mesh.vertices[i].tolist()) for i in face]
        k = corners.index(min(corners))
        out.add(tuple(corners[k:] + corners[:k]))
    return out


def import_obj(filename: str) -> bpy.types.Object:
    bpy.ops.wm.obj_import(filepath=str(DATA / filename))
    obj = bpy.context.selected_objects[0]
    bpy.context.view_layer.objects.active = obj
    return obj


def set_edit_mode(obj: bpy.types.Object, select: str = "DESELECT") -> None:
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action=select)


def select_edge(obj: bpy.types.Object, a: int, b: int) -> None:
    """Select the edge between vertices ``a`` and ``b`` of ``obj``, in Edit Mode."""
    bm = bmesh.from_edit_mesh(obj.data)
    bm.verts.ensure_lookup_table()
    bm.edges.get([bm.verts[a], bm.verts[b]]).select_set(True)
    bmesh.update_edit_mesh(obj.data)


def object_mode() -> None:
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")


# --- reading meshes as arrays ----------------------------------------------------------------

_ATTR_FIELD = {
    "FLOAT": ("value", 1, np.float32),
    "INT": ("value", 1, np.int32),
    "INT8": ("value", 1, np.int32),
    "BOOLEAN": ("value", 1, bool),
    "FLOAT_VECTOR": ("vector", 3, np.float32),
    "FLOAT2": ("vector", 2, np.float32),
    "INT32_2D": ("value", 2, np.int32),
    "FLOAT_COLOR": ("color", 4, np.float32),
    "BYTE_COLOR": ("color_srgb", 4, np.float32),
    "QUATERNION": ("value", 4, np.float32),
}
_SELECTION_PREFIXES = (".select", ".uv_select", ".vs.", ".es.", ".pn.")


def attribute_array(attr: bpy.types.Attribute) -> np.ndarray:
    field, width, dtype = _ATTR_FIELD[attr.data_type]
    buf = np.empty(len(attr.data) * width, dtype=dtype)
    attr.data.foreach_get(field, buf)
    return buf.reshape(len(attr.data), width)


@dataclass
class Snapshot:
    """Everything of a mesh that a fill must leave alone for the original elements."""

    counts: dict[str, int]  # POINT, EDGE, FACE, CORNER
    attributes: dict[str, tuple[str, np.ndarray]]  # name -> (domain, values)
    loop_start: np.ndarray
    loop_total: np.ndarray


def sync(obj: bpy.types.Object) -> bpy.types.Mesh:
    if obj.mode == "EDIT":
        obj.update_from_editmode()
    return obj.data


def snapshot(obj: bpy.types.Object) -> Snapshot:
    # In Edit Mode, Mesh.attributes lists the edit-mesh's layers (no "position"): read in Object Mode.
    assert obj.mode == "OBJECT", "take snapshots in Object Mode"
    me = obj.data
    attrs = {}
    for attr in me.attributes:
        if attr.name.startswith(_SELECTION_PREFIXES) or attr.data_type == "STRING":
            continue
        attrs[attr.name] = (attr.domain, attribute_array(attr))
    n_f = len(me.polygons)
    loop_start = np.empty(n_f, dtype=np.int32)
    loop_total = np.empty(n_f, dtype=np.int32)
    me.polygons.foreach_get("loop_start", loop_start)
    me.polygons.foreach_get("loop_total", loop_total)
    counts = {"POINT": len(me.vertices), "EDGE": len(me.edges), "FACE": n_f, "CORNER": len(me.loops)}
    return Snapshot(counts, attrs, loop_start, loop_total)


def assert_originals_untouched(before: Snapshot, obj: bpy.types.Object) -> Snapshot:
    """The original elements' positions, faces, UVs and attributes are bit-for-bit the same.

    Attributes the fill created (such as ``eafm_patch``) must hold zero on the original elements.
    """
    after = snapshot(obj)
    for domain, count in before.counts.items():
        assert after.counts[domain] >= count, f"{domain} elements were removed"
    assert np.array_equal(after.loop_start[: len(before.loop_start)], before.loop_start)
    assert np.array_equal(after.loop_total[: len(before.loop_total)], before.loop_total)
    for name, (domain, values) in before.attributes.items():
        if name not in after.attributes:
            # Blender drops built-in attributes that hold only their default (material_index 0).
            assert not values.any(), f"attribute {name!r} was removed"
            continue
        new_domain, new_values = after.attributes[name]
        assert new_domain == domain
        old_part = new_values[: len(values)]
        assert old_part.tobytes() == values.tobytes(), f"attribute {name!r} changed on original elements"
    for name, (domain, values) in after.attributes.items():
        if name not in before.attributes:
            assert not values[: before.counts[domain]].any(), f"new attribute {name!r} is set on originals"
    return after


@dataclass
class MeshArrays:
    vertices: np.ndarray  # (n, 3)
    faces: list[list[int]]
    face_patch: np.ndarray  # (f,) bool, the eafm_patch attribute (False if absent)
    face_selected: np.ndarray
    edge_selected_keys: set[tuple[int, int]]
    material_index: np.ndarray
    smooth: np.ndarray


def mesh_arrays(obj: bpy.types.Object) -> MeshArrays:
    me = sync(obj)
    n = len(me.vertices)
    co = np.empty(n * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    corner = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", corner)
    faces = [corner[p.loop_start : p.loop_start + p.loop_total].tolist() for p in me.polygons]
    f = len(me.polygons)
    patch = np.zeros(f, dtype=bool)
    if "eafm_patch" in me.attributes:
        me.attributes["eafm_patch"].data.foreach_get("value", patch)
    sel = np.empty(f, dtype=bool)
    me.polygons.foreach_get("select", sel)
    mat = np.empty(f, dtype=np.int32)
    me.polygons.foreach_get("material_index", mat)
    smooth = np.empty(f, dtype=bool)
    me.polygons.foreach_get("use_smooth", smooth)
    edge_sel = {tuple(sorted(e.vertices)) for e in me.edges if e.select}
    return MeshArrays(co.reshape(n, 3).astype(np.float64), faces, patch, sel, edge_sel, mat, smooth)


def halfedges(faces: list[list[int]]) -> list[tuple[int, int]]:
    return [(f[i], f[(i + 1) % len(f)]) for f in faces for i in range(len(f))]


def boundary_edges(faces: list[list[int]]) -> set[tuple[int, int]]:
    """Undirected edges with exactly one face."""
    counts = Counter(tuple(sorted(h)) for h in halfedges(faces))
    return {e for e, c in counts.items() if c == 1}


def evaluated_edge_faces(obj: bpy.types.Object) -> Counter:
    """How many faces each edge of ``obj``'s evaluated mesh (its modifiers applied) has."""
    owner = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    faces = [tuple(p.vertices) for p in owner.to_mesh().polygons]
    owner.to_mesh_clear()
    return Counter(tuple(sorted(e)) for f in faces for e in zip(f, f[1:] + f[:1], strict=True))


def assert_manifold_and_consistent(faces: list[list[int]]) -> None:
    """No edge with more than two faces, every directed edge used once (consistent winding)."""
    directed = Counter(halfedges(faces))
    twice = [h for h, c in directed.items() if c > 1]
    assert not twice, f"inconsistent winding or duplicate faces at directed edges {twice[:5]}"
    undirected = Counter(tuple(sorted(h)) for h in directed)
    over = [e for e, c in undirected.items() if c > 2]
    assert not over, f"non-manifold edges {over[:5]}"
    for f in faces:
        assert len(set(f)) == len(f), f"degenerate face {f}"


def assert_patch_sound(before: MeshArrays, after: MeshArrays) -> list[list[int]]:
    """The new faces are triangles, marked, selected, and the whole mesh is manifold and consistent."""
    n_old = len(before.faces)
    new = after.faces[n_old:]
    assert new, "no faces were added"
    assert all(len(f) == 3 for f in new)
    assert after.face_patch[n_old:].all() and not after.face_patch[:n_old].any()
    assert after.face_selected[n_old:].all()
    assert not after.face_selected[:n_old].any()
    assert_manifold_and_consistent(after.faces)
    assert np.isfinite(after.vertices).all()
    return new


def corner_uvs(obj: bpy.types.Object, layer: str = "UVMap") -> np.ndarray:
    me = sync(obj)
    data = me.uv_layers[layer].data
    buf = np.empty(len(data) * 2, dtype=np.float32)
    data.foreach_get("uv", buf)
    return buf.reshape(-1, 2)


def face_corner_ranges(obj: bpy.types.Object) -> list[range]:
    me = sync(obj)
    return [range(p.loop_start, p.loop_start + p.loop_total) for p in me.polygons]


def signed_uv_area(uv: np.ndarray) -> float:
    x, y = uv[:, 0], uv[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def connected_face_sets(faces: list[list[int]]) -> list[list[int]]:
    """Indices into ``faces`` grouped by connection through shared vertices."""
    parent = list(range(len(faces)))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[int, int] = {}
    for i, f in enumerate(faces):
        for v in f:
            if v in owner:
                parent[find(i)] = find(owner[v])
            else:
                owner[v] = i
    groups: dict[int, list[int]] = {}
    for i in range(len(faces)):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())
