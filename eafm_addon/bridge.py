"""The bmesh round trip: a Blender mesh object in, the patch faces written into it, a report out.

:func:`fill_object` is the plain entry point the operator and batch scripts share; it works in
Edit Mode (through the edit-mesh) and in Object Mode (through a temporary bmesh). The geometry is
computed by ``core``; this module only reads arrays from the mesh, chooses which boundary loops
to fill (selection, hidden geometry) and writes the result back, carrying materials, shading,
UVs and the other attributes over to the new elements. Original elements are never modified, apart
from their selection state.
"""

from __future__ import annotations

import threading
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, cast

import bmesh
import bpy
import numpy as np

from .. import core
from . import uv_rim

#: Boolean face attribute set on every face the fill adds.
PATCH_ATTRIBUTE = "eafm_patch"


class FillError(Exception):
    """Something the user can fix (wrong object type, mesh changed underneath); the mesh is untouched."""


@dataclass
class MeshArrays:
    """The mesh as plain arrays: positions, a triangulation of its faces, and per-element flags."""

    vertices: np.ndarray  # (n, 3) float64
    triangles: np.ndarray  # (t, 3) int64, vertex indices, winding of the source face
    triangle_corners: np.ndarray  # (t, 3) int64, mesh loop (face corner) index of each triangle corner
    triangle_face: np.ndarray  # (t,) int64, source face of each triangle
    vertex_hidden: np.ndarray  # (n,) bool
    vertex_selected: np.ndarray  # (n,) bool
    edge_selected: np.ndarray  # (e,) bool
    face_hidden: np.ndarray  # (f,) bool
    face_selected: np.ndarray  # (f,) bool
    on_boundary: np.ndarray | None = None  # (n,) bool, kept when the triangles are cut down

    def boundary_vertices(self) -> np.ndarray:
        """``(n,)`` bool: vertices on a boundary half-edge (one with no opposite half-edge)."""
        if self.on_boundary is not None:
            return self.on_boundary
        mask = np.zeros(len(self.vertices), dtype=bool)
        mask[core.boundary_halfedges(self.triangles)[:, 0]] = True
        return mask

    def near_boundary(self, rings: int = 2) -> MeshArrays:
        """The same mesh with only the triangles within ``rings`` rings of the boundary.

        Enough to trace the boundary loops and look up the rim faces, and much faster on big
        scans; vertex indices stay those of the whole mesh.
        """
        on_boundary = self.boundary_vertices()
        near = on_boundary
        keep = np.zeros(len(self.triangles), dtype=bool)
        for _ in range(rings):
            keep = near[self.triangles].any(axis=1)
            near = near.copy()
            near[self.triangles[keep].ravel()] = True
        return replace(
            self,
            triangles=self.triangles[keep],
            triangle_corners=self.triangle_corners[keep],
            triangle_face=self.triangle_face[keep],
            on_boundary=on_boundary,
        )


@dataclass
class FillRun:
    """What :func:`run_fill` did: the engine's result plus how the loops to fill were chosen."""

    result: core.FillResult
    loops_found: int = 0  # boundary loops of the mesh
    others: list[np.ndarray] = field(default_factory=list, repr=False)  # visible loops not chosen
    loops_hidden: int = 0  # left alone because they touch hidden geometry
    loops_unselected: int = 0  # left alone because the selection does not touch them
    loops_mirrored: int = 0  # left open: seams on the plane of a Mirror modifier
    selected: bool = False  # (choose_loops with selection_only) a visible vertex is selected
    notes: list[str] = field(default_factory=list)
    turned_faces: int = 0  # faces wound against the rest of their part, left so (core.FillResult.turned)


def _foreach(seq: Any, attr: str, count: int, dtype: Any, width: int = 1) -> np.ndarray:
    buf = np.empty(count * width, dtype=dtype)
    if count:
        seq.foreach_get(attr, buf)
    return buf.reshape(count, width) if width > 1 else buf


def mesh_of(obj: bpy.types.Object | None) -> bpy.types.Mesh:
    """The mesh data of ``obj``; :class:`FillError` if it is not a mesh object."""
    me = getattr(obj, "data", None)
    if obj is None or not isinstance(me, bpy.types.Mesh):
        raise FillError(f"{getattr(obj, 'name', 'nothing')!r} is not a mesh object")
    return me


#: Per :class:`MeshArrays` flag: the boolean attribute that holds it (absent: no element has the
#: flag), its domain, and the elements and their property that show it one by one.
_FLAG_ATTRIBUTES = {
    "vertex_hidden": (".hide_vert", "POINT", "vertices", "hide"),
    "vertex_selected": (".select_vert", "POINT", "vertices", "select"),
    "edge_selected": (".select_edge", "EDGE", "edges", "select"),
    "face_hidden": (".hide_poly", "FACE", "polygons", "hide"),
    "face_selected": (".select_poly", "FACE", "polygons", "select"),
}


def _flags(me: bpy.types.Mesh, flat: bpy.types.Mesh, name: str, domain: str, elements: str,
           prop: str) -> np.ndarray:
    """A flag of ``me``'s elements as a bool array: from the boolean attribute ``name`` of
    ``flat`` (``me``, or its copy while the mesh is in Edit Mode), or element by element if
    that attribute is of another kind (Blender 5.0 leaves '.select_edge' an INT32_2D array after
    ``Mesh.update(calc_edges=True)``)."""
    seq = getattr(me, elements)
    count = len(seq)
    layer = flat.attributes.get(name)
    if layer is None:
        return np.zeros(count, dtype=bool)
    if layer.domain == domain and layer.data_type == "BOOLEAN" and len(layer.data) == count:
        return _foreach(layer.data, "value", count, bool)
    return _foreach(seq, prop, count, bool)


def read_mesh(obj: bpy.types.Object) -> MeshArrays:
    """Arrays of ``obj``'s mesh; in Edit Mode the edit-mesh is synced into the mesh first.

    The flags and corner vertices are read from the mesh's attribute arrays, not element by
    element (on 2M faces, Blender 5.0: about 0.001 s each against 0.15-0.35 s). While the mesh
    is in Edit Mode (through ``obj`` or another object) its attributes are the edit-mesh's
    layers, which hold no flags; a copy of the synced mesh (whose arrays Blender shares, not
    copies) has them."""
    me = mesh_of(obj)
    if obj.mode == "EDIT":
        obj.update_from_editmode()
    n = len(me.vertices)
    tris = me.loop_triangles
    t = len(tris)
    positions: Any = me.vertices
    active = int(obj.active_shape_key_index or 0)
    if obj.mode == "EDIT" and me.shape_keys is not None and 0 <= active < len(me.shape_keys.key_blocks):
        # Edit Mode shows (and edits) the active shape key: fill the shape the user sees
        positions = me.shape_keys.key_blocks[active].data
    flat = cast("bpy.types.Mesh", me.copy()) if obj.mode == "EDIT" or me.is_editmode else me
    try:
        corners = _foreach(tris, "loops", t, np.int32, 3).astype(np.int64)
        corner_vert = flat.attributes.get(".corner_vert")
        if corner_vert is not None and corner_vert.domain == "CORNER" and len(corner_vert.data) == len(me.loops):
            triangles = _foreach(corner_vert.data, "value", len(me.loops), np.int32).astype(np.int64)[corners]
        else:
            triangles = _foreach(tris, "vertices", t, np.int32, 3).astype(np.int64)
        flags = {key: _flags(me, flat, *where) for key, where in _FLAG_ATTRIBUTES.items()}
    finally:
        if flat is not me:
            bpy.data.meshes.remove(flat)
    return MeshArrays(
        vertices=_foreach(positions, "co", n, np.float32, 3).astype(np.float64),
        triangles=triangles,
        triangle_corners=corners,
        triangle_face=_foreach(me.loop_triangle_polygons, "value", t, np.int32).astype(np.int64),
        **flags,
    )


class HalfEdges:
    """Look-up from a directed edge ``(a, b)`` of the triangulation to its triangle and corner."""

    def __init__(self, mesh: MeshArrays) -> None:
        tri = mesh.triangles
        self.n = max(len(mesh.vertices), 1)
        keys = (tri * self.n + np.roll(tri, -1, axis=1)).ravel()
        order = np.argsort(keys, kind="stable")
        self.keys = keys[order]
        self.triangle = (order // 3).astype(np.int64)
        self.corner = (order % 3).astype(np.int64)
        # (the same half-edges by their end vertex: keys end * n + start, positions into the above)
        ends = (self.keys % self.n) * self.n + self.keys // self.n
        self.by_end = np.argsort(ends, kind="stable")
        self.end_keys = ends[self.by_end]

    def find(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Flat index (triangle * 3 + corner) of each half-edge ``a[i] -> b[i]``; -1 where absent."""
        want = np.asarray(a, dtype=np.int64) * self.n + np.asarray(b, dtype=np.int64)
        pos = np.searchsorted(self.keys, want)
        pos = np.minimum(pos, len(self.keys) - 1)
        found = self.keys[pos] == want if len(self.keys) else np.zeros(len(want), dtype=bool)
        return np.where(found, self.triangle[pos] * 3 + self.corner[pos], -1)

    def find_either(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """:meth:`find`, or where ``a[i] -> b[i]`` is absent, the half-edge ``b[i] -> a[i]``: a
        rim edge of a face wound against the faces around it (the engine takes it as turned
        over, see ``core.loops.wound_alike``), or of every face round a loop the engine traced
        the other way round."""
        flat = self.find(a, b)
        return np.where(flat >= 0, flat, self.find(b, a))

    def find_via_twins(self, loop: np.ndarray, flat: np.ndarray, positions: np.ndarray) -> np.ndarray:
        """``flat`` with each missing step ``loop[i] -> loop[i + 1]`` replaced by the half-edge
        from ``loop[i]`` to a vertex at the same position as ``loop[i + 1]`` (the engine splits a
        loop at unwelded vertices sharing a position, and a part then closes across the pair),
        or else by the half-edge to ``loop[i + 1]`` from a vertex at the position of ``loop[i]``
        (a zipped seam: the loop goes on from a vertex whose twin the mesh's boundary leaves);
        either of them also the other way round (the step's face turned over, see
        :meth:`find_either`)."""
        out = flat.copy()
        for i in np.flatnonzero(flat < 0).tolist():
            a, b = int(loop[i]), int(loop[(i + 1) % len(loop)])
            for start, end in ((a, b), (b, a)):
                found = self._from_to_twin(start, end, positions)
                if found < 0:
                    found = self._to_from_twin(end, start, positions)
                if found >= 0:
                    out[i] = found
                    break
        return out

    def _from_to_twin(self, a: int, b: int, positions: np.ndarray) -> int:
        """The half-edge from ``a`` to a vertex at the position of ``b`` (flat index), or -1."""
        lo, hi = np.searchsorted(self.keys, [a * self.n, (a + 1) * self.n])
        for pos in range(int(lo), int(hi)):
            if np.array_equal(positions[int(self.keys[pos] % self.n)], positions[b]):
                return int(self.triangle[pos] * 3 + self.corner[pos])
        return -1

    def _to_from_twin(self, b: int, a: int, positions: np.ndarray) -> int:
        """The half-edge to ``b`` from a vertex at the position of ``a`` (flat index), or -1."""
        lo, hi = np.searchsorted(self.end_keys, [b * self.n, (b + 1) * self.n])
        for k in range(int(lo), int(hi)):
            pos = int(self.by_end[k])
            if np.array_equal(positions[int(self.keys[pos] // self.n)], positions[a]):
                return int(self.triangle[pos] * 3 + self.corner[pos])
        return -1


def rim_halfedges(loop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The boundary half-edges ``(loop[i], loop[i + 1])`` of one loop."""
    return loop, np.roll(loop, -1)


def choose_loops(mesh: MeshArrays, *, selection_only: bool) -> tuple[list[np.ndarray], FillRun]:
    """Boundary loops to hand to the engine, and the counts of those left alone (and why).

    Loops touching hidden vertices or hidden faces are never filled. With ``selection_only`` and
    at least one visible vertex selected, only loops with a selected rim vertex are filled.
    """
    empty = _empty_result()
    run = FillRun(result=empty)
    if len(mesh.triangles) == 0:
        return [], run
    # Only loops over boundary vertices: a mesh cut down by near_boundary() has extra borders
    # where it was cut, and those run over interior vertices only.
    on_boundary = mesh.boundary_vertices()
    # (traced as the engine sees the mesh: a face wound against most of its surface taken as
    # turned over, so that a hole with one at its rim is one loop, see core.loops.wound_alike)
    traced = core.trace_loops(core.loops.wound_alike(mesh.triangles)[0])
    loops = [lp for lp in traced if on_boundary[lp].all()]
    run.loops_found = len(loops)
    halfedges = HalfEdges(mesh)
    visible: list[np.ndarray] = []
    for loop in loops:
        flat = halfedges.find_either(*rim_halfedges(loop))
        faces = mesh.triangle_face[flat[flat >= 0] // 3]
        if mesh.vertex_hidden[loop].any() or mesh.face_hidden[faces].any():
            run.loops_hidden += 1
        else:
            visible.append(loop)
    chosen = visible
    if selection_only:
        selected = mesh.vertex_selected & ~mesh.vertex_hidden
        run.selected = bool(selected.any())
        if run.selected:
            chosen = [loop for loop in visible if selected[loop].any()]
            run.loops_unselected = len(visible) - len(chosen)
            # (the engine may join the others as islands inside the holes chosen: visible ones only)
            run.others = [loop for loop in visible if not selected[loop].any()]
    return chosen, run


def leave_unselected_objects(prepared: list[PreparedFill]) -> None:
    """Several objects in Edit Mode, read with ``selection_only``: once any of them has a
    selection, those without one are left alone (their loops count as unselected), as Blender's
    own operators leave them; only with nothing selected in any is every hole of every one filled."""
    if not any(item.run.selected for item in prepared):
        return
    for item in prepared:
        if not item.run.selected and item.loops:
            item.run.loops_unselected += len(item.loops)
            item.loops = []
            item.split_normals = None


def _empty_result() -> core.FillResult:
    return core.FillResult(
        vertices=np.zeros((0, 3)),
        triangles=np.zeros((0, 3), dtype=np.int64),
        triangle_hole=np.zeros(0, dtype=np.int64),
        vertex_hole=np.zeros(0, dtype=np.int64),
        holes=[],
    )


@dataclass
class _Channel:
    """One interpolated per-vertex value on the rim: a UV map, a colour attribute, free custom
    normals (a float vector attribute ``custom_normal``, kept of unit length) or another float
    or float vector attribute on points or corners."""

    layer: Any  # the bmesh layer
    on_corners: bool  # corner (loop) domain: the rim face's corner value; else the vertex value
    width: int  # 2 for UVs, 4 for colours, 3 for vectors, 1 for floats
    is_uv: bool
    offset: int = 0  # columns [offset, offset + width) of the stacked value matrix
    unit: bool = False  # normalised after interpolation (a direction)
    scalar: bool = False  # one float, not a sequence


#: The attribute that holds free custom normals when it is a float vector (on points, corners or
#: faces).
CUSTOM_NORMAL = "custom_normal"


def _channels(bm: bmesh.types.BMesh) -> list[_Channel]:
    chans: list[_Channel] = []
    for layer in bm.loops.layers.uv.values():
        chans.append(_Channel(layer, True, 2, True))
    for coll in (bm.loops.layers.float_color, bm.loops.layers.color):
        for layer in coll.values():
            chans.append(_Channel(layer, True, 4, False))
    for coll in (bm.verts.layers.float_color, bm.verts.layers.color):
        for layer in coll.values():
            chans.append(_Channel(layer, False, 4, False))
    # free custom normals (a zero vector would be no normal at all), and the other float and
    # float vector attributes on points and corners (Blender's internal ones, named ".*", aside)
    for on_corners, coll in ((True, bm.loops.layers.float_vector), (False, bm.verts.layers.float_vector)):
        for name, layer in coll.items():
            if not name.startswith("."):
                chans.append(_Channel(layer, on_corners, 3, False, unit=name == CUSTOM_NORMAL))
    for on_corners, coll in ((True, bm.loops.layers.float), (False, bm.verts.layers.float)):
        for name, layer in coll.items():
            if not name.startswith("."):
                chans.append(_Channel(layer, on_corners, 1, False, scalar=True))
    offset = 0
    for chan in chans:
        chan.offset = offset
        offset += chan.width
    return chans


#: Face attributes Blender keeps under an internal ("."-prefixed) name that new faces should
#: carry on from their neighbours all the same: sculpt face sets.
CARRIED_INTERNAL = (".sculpt_face_set",)


@dataclass
class _Carried:
    """A value the patch takes over whole from the rim, not interpolated: an integer, boolean or
    string attribute on points or corners (the rim's most common value), or any attribute on
    faces (the rim faces' most common value; for floats, vectors and colours their mean)."""

    layer: Any  # the bmesh layer
    domain: str  # "POINT", "CORNER" or "FACE"
    averaged: bool  # the mean of the rim's values, not the most common one


def _carried(bm: bmesh.types.BMesh, skip: Sequence[str]) -> list[_Carried]:
    """The attributes :class:`_Carried` describes; ``skip``: face attributes written otherwise.
    (On edges new elements keep Blender's defaults: a new edge is no seam, not sharp, not creased.)"""
    out: list[_Carried] = []
    discrete = ("int", "bool", "string")  # (no "bool" on Blender 4.2)
    for domain, layers in (("POINT", bm.verts.layers), ("CORNER", bm.loops.layers)):
        for kind in discrete:
            for name, layer in getattr(layers, kind, {}).items():
                if not name.startswith("."):
                    out.append(_Carried(layer, domain, False))
    for kind in (*discrete, "float", "float_vector", "float_color", "color"):
        for name, layer in getattr(bm.faces.layers, kind, {}).items():
            if (not name.startswith(".") or name in CARRIED_INTERNAL) and name not in skip:
                out.append(_Carried(layer, "FACE", kind not in discrete))
    return out


def _typical(carried: _Carried, values: list[Any]) -> Any:
    """The value new elements take from the rim's ``values`` (``None`` without any)."""
    if not values:
        return None
    if not carried.averaged:
        return _mode(values, None)
    mean = np.mean([v if isinstance(v, float) else tuple(v) for v in values], axis=0)
    return float(mean) if mean.ndim == 0 else mean.tolist()


def _read_value(chan: _Channel, elem: Any) -> tuple[float, ...]:
    value = elem[chan.layer]
    if chan.scalar:
        return (float(value),)
    return tuple(value.uv) if chan.is_uv else tuple(value)


def _write_value(chan: _Channel, elem: Any, value: Any) -> None:
    if chan.is_uv:
        elem[chan.layer].uv = value
    elif chan.scalar:
        elem[chan.layer] = value[0]
    else:
        elem[chan.layer] = value


def _check_patch_attribute(me: bpy.types.Mesh) -> None:
    """Refuse early (before the engine runs) an attribute named like the patch mark of another kind."""
    attr = me.attributes.get(PATCH_ATTRIBUTE)
    if attr is not None and (attr.domain != "FACE" or attr.data_type not in {"BOOLEAN", "INT"}):
        raise FillError(
            f"the mesh has a {attr.domain.lower()} attribute {PATCH_ATTRIBUTE!r} that is not a boolean "
            "face attribute; rename it"
        )


def _patch_layer(bm: bmesh.types.BMesh) -> Any:
    """The face layer of :data:`PATCH_ATTRIBUTE`: boolean; integer (1) where bmesh has no boolean
    layers (Blender 4.2) or an integer attribute of that name already exists."""
    layers = bm.faces.layers
    bool_layers = getattr(layers, "bool", None)
    if bool_layers is not None and PATCH_ATTRIBUTE in bool_layers:
        return bool_layers[PATCH_ATTRIBUTE]
    if PATCH_ATTRIBUTE in layers.int:
        return layers.int[PATCH_ATTRIBUTE]
    for other in (layers.float, layers.string, layers.float_vector, layers.float_color, layers.color):
        if PATCH_ATTRIBUTE in other:
            raise FillError(f"the mesh has a face attribute {PATCH_ATTRIBUTE!r} that is not boolean; rename it")
    return bool_layers.new(PATCH_ATTRIBUTE) if bool_layers is not None else layers.int.new(PATCH_ATTRIBUTE)


def _corner(face: Any, vert: Any) -> Any:
    """The corner (BMLoop) of ``face`` at ``vert``, or at an unwelded twin of it (a vertex at the
    same position: where the engine split a loop, a rim face may hold the twin)."""
    for corner in face.loops:
        if corner.vert == vert:
            return corner
    for corner in face.loops:
        if corner.vert.co == vert.co:
            return corner
    raise FillError("a rim face does not contain its rim vertex; the mesh may be corrupt")


def _mode(values: list[Any], default: Any) -> Any:
    return Counter(values).most_common(1)[0][0] if values else default


def _welds_that_keep_shape_keys(bm: bmesh.types.BMesh, result: core.FillResult) -> None:
    """Drop the welds whose two vertices part in a shape key: merged, one of them would follow
    the other's offset there and the key would change (a key that opens a slit would no longer
    open it). A slit (a hole with no patch, closed by its welds alone) whose twins part in a key
    fails; another hole keeps its patch and the zero-width seam at those pairs stays open."""
    layers = list(bm.verts.layers.shape.values())
    if not layers or not len(result.welds):
        return
    for hole in result.holes:
        if hole.status != core.FILLED or not hole.welds:
            continue
        parted: list[str] = []
        kept = []
        for merge, keep in hole.welds:
            a, b = bm.verts[int(merge)], bm.verts[int(keep)]
            names = [layer.name for layer in layers if (a[layer] - b[layer]).length > 0.0]
            if names:
                parted += [name for name in names if name not in parted]
            else:
                kept.append([merge, keep])
        if not parted:
            continue
        keys = ", ".join(repr(name) for name in parted)
        if hole.triangles == 0:
            _fail_hole(hole, f"the slit's twin vertices part in shape key {keys}: merging them would change the key")
        else:
            hole.welds = kept
            hole.reason = hole.reason.replace(core.api.SEAM_ZIPPED, ": zipped where no shape key parts the twins")
            hole.reason += f"; twin vertices that part in shape key {keys} are not merged (the seam stays open there)"


def _fail_hole(hole: core.HoleReport, reason: str) -> None:
    hole.status = core.FAILED
    hole.reason = reason
    hole.new_vertices = 0
    hole.triangles = 0
    hole.min_angle_deg = hole.mean_skewness = hole.max_skewness = hole.skewed_share = None
    hole.welds = []


def write_result(
    obj: bpy.types.Object,
    mesh: MeshArrays,
    result: core.FillResult,
    loops: list[np.ndarray],
    engine_triangles: np.ndarray | None = None,
) -> None:
    """Add the patch of ``result`` to ``obj``'s mesh through bmesh; original elements stay as they
    are, except that each pinched vertex pair in ``result.welds`` is merged into one vertex (nothing
    moves; the faces keep their corners' positions and their winding, the merged vertex is gone and
    the old vertices after it move up by one index).

    ``mesh`` needs the triangles around the rims only (``MeshArrays.near_boundary``);
    ``engine_triangles`` are the triangles the engine was given (default: ``mesh.triangles``).

    Selection afterwards: the new faces, plus the rim edges of every loop that was skipped or
    failed. A hole whose patch cannot be added (a triangle that already exists) is reported as
    failed and none of its faces are added.
    """
    me = mesh_of(obj)
    edit = obj.mode == "EDIT"
    # custom split normals (stored relative to each corner's fan, which the patch widens at the
    # rim): their directions before, to set again after (Object Mode; see README)
    before = _encoded_corner_normals(me) if not edit else None
    bm = bmesh.from_edit_mesh(me) if edit else bmesh.new()
    selected = True
    try:
        if not edit:
            selected = not _read_unselected(bm, me)
        _write_bmesh(bm, mesh, result, loops, mesh.triangles if engine_triangles is None else engine_triangles,
                     selected)
        if edit:
            bmesh.update_edit_mesh(me, loop_triangles=True, destructive=True)
        else:
            bm.to_mesh(me)
            me.update()
    finally:
        if not edit:
            bm.free()
    if not edit and len(result.welds):
        _follow_welds(me, len(mesh.vertices), np.asarray(result.welds, dtype=np.int64).reshape(-1, 2))
    if before is not None:
        keep_split_normals(me, before)


def _follow_welds(me: bpy.types.Mesh, n: int, welds: np.ndarray) -> None:
    """After a write in Object Mode that merged the pinched pairs ``welds`` (``[merge, keep]``)
    of the ``n`` old vertices: the Hook modifiers and the vertex parents of every object using
    ``me`` name the same vertices as before (leaving Edit Mode, Blender does this itself). Each
    old vertex after a merged one moved up by one; a merged one is now its twin."""
    merged = np.zeros(n, dtype=bool)
    merged[welds[:, 0]] = True
    new_index = np.arange(n) - np.cumsum(merged)  # (right for the vertices kept)
    new_index[welds[:, 0]] = new_index[welds[:, 1]]

    def moved(i: int) -> int:
        return int(new_index[i]) if 0 <= i < n else i - int(merged.sum())  # (beyond n: a new vertex)

    users = [ob for ob in bpy.data.objects if ob.data is me]
    for ob in users:
        for mod in ob.modifiers:
            if isinstance(mod, bpy.types.HookModifier):
                hooked: Any = mod.vertex_indices  # (the stubs' array type is not iterable)
                if len(hooked):
                    mod.vertex_indices_set(sorted({moved(int(i)) for i in hooked}))
    for child in bpy.data.objects:
        if child.parent in users and child.parent_type in {"VERTEX", "VERTEX_3"}:
            parents: Any = child.parent_vertices
            child.parent_vertices = cast(Any, [moved(int(i)) for i in parents])


#: The selection's attributes, which :func:`_read_unselected` leaves out.
_SELECTION_ATTRIBUTES = (".select_vert", ".select_edge", ".select_poly")


def _read_unselected(bm: bmesh.types.BMesh, me: bpy.types.Mesh) -> bool:
    """Read ``me`` (Object Mode) into ``bm``, if possible without its selection, which the
    write replaces anyway: from a copy of the mesh (Blender shares, not copies, its arrays)
    without the selection's attributes, so that nothing is deselected element by element
    afterwards (on 2M faces all selected: about 1 s). A mesh with shape keys is read as it is,
    as before: its copy has a key of its own, which bmesh would read and then write into the
    mesh's (that measured the same in a review, but is not tested). Returns whether it read the
    copy."""
    copy = me.copy() if me.shape_keys is None else None
    if copy is None:
        bm.from_mesh(me)
        return False
    try:
        for name in _SELECTION_ATTRIBUTES:
            layer = copy.attributes.get(name)
            if layer is not None:
                copy.attributes.remove(layer)
        bm.from_mesh(copy)
    finally:
        bpy.data.meshes.remove(copy)
    return True


def _encoded_corner_normals(me: bpy.types.Mesh) -> tuple[np.ndarray, np.ndarray] | None:
    """The corner normals and the edges' sharp marks of a mesh with encoded custom split
    normals (not free ones, a float vector attribute, which are carried like UVs), or None."""
    attr = me.attributes.get(CUSTOM_NORMAL)
    if not me.has_custom_normals or (attr is not None and attr.data_type == "FLOAT_VECTOR"):
        return None
    sharp = me.attributes.get("sharp_edge")
    marks = (_foreach(sharp.data, "value", len(me.edges), bool) if sharp is not None and sharp.domain == "EDGE"
             else np.zeros(len(me.edges), dtype=bool))
    return _foreach(me.corner_normals, "vector", len(me.loops), np.float32, 3), marks


def _write_bmesh(
    bm: bmesh.types.BMesh,
    mesh: MeshArrays,
    result: core.FillResult,
    loops: list[np.ndarray],
    engine_triangles: np.ndarray,
    selected: bool = True,
) -> None:
    """Add the patch to ``bm`` (see :func:`write_result`); ``selected``: whether ``bm`` holds the
    mesh's selection (else it was read without one)."""
    n = len(mesh.vertices)
    for seq in (bm.verts, bm.edges, bm.faces):
        seq.ensure_lookup_table()
    if len(bm.verts) != n or len(bm.faces) != len(mesh.face_hidden):
        raise FillError("the mesh changed while it was being read; run the fill again")
    k = len(result.vertices)
    tris = np.asarray(result.triangles, dtype=np.int64).reshape(-1, 3)
    if len(tris) and (tris.min() < 0 or tris.max() >= n + k):
        raise ValueError("core returned triangles with vertex indices out of range")
    tri_hole = np.asarray(result.triangle_hole, dtype=np.int64)
    vert_hole = np.asarray(result.vertex_hole, dtype=np.int64)
    halfedges = HalfEdges(mesh)
    patch_layer = _patch_layer(bm)  # may refuse: before anything is changed
    _welds_that_keep_shape_keys(bm, result)

    # Per hole: the rim faces' corners (for UVs and colours) and their material and shading.
    old_ids = np.unique(np.concatenate([tris[tris < n], result.welds.ravel(), *loops]))
    old = {int(i): bm.verts[int(i)] for i in old_ids}
    chans = _channels(bm)
    width = sum(c.width for c in chans)
    values = np.zeros((n, width))
    hole_material: dict[int, int] = {}
    hole_smooth: dict[int, bool] = {}
    face_normals = bm.faces.layers.float_vector.get(CUSTOM_NORMAL)  # free custom normals per face
    hole_normal: dict[int, list[float]] = {}
    carried = _carried(bm, (PATCH_ATTRIBUTE, CUSTOM_NORMAL))
    hole_carried: dict[int, list[Any]] = {}  # per hole: each carried attribute's value for new elements
    rim_corner_carried: list[dict[int, Any]] = [{} for _ in carried]  # per attribute: rim vertex -> corner value
    for hole in result.holes:
        if hole.status != core.FILLED:
            continue
        loop = np.asarray(hole.loop, dtype=np.int64)
        flat = halfedges.find_either(*rim_halfedges(loop))
        if (flat < 0).any():
            flat = halfedges.find_via_twins(loop, flat, mesh.vertices)
        # a step along no half-edge: the gap a sliver closes between two near-coincident rim
        # vertices (the engine splits a loop there); the faces on the steps either side of it
        # stand in for it
        gap = flat < 0
        # (a gap is one step, between two rim vertices nearer than PINCH_GAP of the edges beside)
        step = np.linalg.norm(mesh.vertices[np.roll(loop, -1)] - mesh.vertices[loop], axis=1)
        wide = step >= core.pinches.PINCH_GAP * np.minimum(np.roll(step, 1), np.roll(step, -1))
        if (gap & (np.roll(gap, 1) | np.roll(gap, -1) | wide)).any():  # pragma: no cover - the engine returns the loops it was given
            raise ValueError("core returned a loop that is not along boundary half-edges")
        leaving = np.where(gap, np.roll(flat, 1), flat)  # per rim vertex: a rim face at the step leaving it
        arriving = np.where(np.roll(gap, 1), flat, np.roll(flat, 1))  # ... and at the step arriving at it
        faces = [bm.faces[int(f)] for f in mesh.triangle_face[flat[~gap] // 3]]
        hole_material[hole.index] = _mode([f.material_index for f in faces], 0)
        hole_smooth[hole.index] = _mode([f.smooth for f in faces], False)
        if face_normals is not None:  # (the rim faces' mean direction: a zero vector is no normal)
            mean = np.mean([tuple(f[face_normals]) for f in faces], axis=0)
            length = float(np.linalg.norm(mean))
            hole_normal[hole.index] = (mean / length).tolist() if length > 1e-12 else [0.0, 0.0, 1.0]
        # The rim faces' corners at each rim vertex: on the rim edge leaving it and arriving at it.
        out_faces = [bm.faces[int(f)] for f in mesh.triangle_face[leaving // 3]]
        in_faces = [bm.faces[int(f)] for f in mesh.triangle_face[arriving // 3]]
        corners_out = [_corner(face, old[vid]) for vid, face in zip(loop.tolist(), out_faces, strict=True)]
        corners_in = [_corner(face, old[vid]) for vid, face in zip(loop.tolist(), in_faces, strict=True)]
        typical = []
        for number, item in enumerate(carried):
            if item.domain == "FACE":
                rim_values = [f[item.layer] for f in faces]
            elif item.domain == "POINT":
                rim_values = [c.vert[item.layer] for c in corners_out]
            else:
                rim_values = [c[item.layer] for c in corners_out]
                rim_corner_carried[number].update(zip(loop.tolist(), rim_values, strict=True))
            typical.append(_typical(item, rim_values))
        hole_carried[hole.index] = typical
        for chan in chans:
            cols = slice(chan.offset, chan.offset + chan.width)
            if chan.is_uv:
                values[loop, cols] = uv_rim.rim_uvs(corners_out, corners_in, chan.layer)
            else:
                values[loop, cols] = [_read_value(chan, c if chan.on_corners else c.vert) for c in corners_out]

    # A triangle over old vertices only may already exist (a 3-edge hole with a duplicate face):
    # fail that hole instead of corrupting the mesh.
    for t in np.flatnonzero((tris < n).all(axis=1)).tolist():
        h = int(tri_hole[t])
        if result.holes[h].status == core.FILLED and bm.faces.get([old[int(i)] for i in tris[t]]) is not None:
            _fail_hole(result.holes[h], "the closing triangle already exists as a face")
            for j in result.holes[h].islands:  # the islands its patch would have joined stay open
                island = result.holes[j]
                island.status = core.SKIPPED
                island.reason = f"{core.REASON_OUTER_BORDER} (the border of an island inside hole {h}, whose patch failed)"
            result.holes[h].islands = []
    keep_hole = np.array([h.status == core.FILLED for h in result.holes], dtype=bool)
    keep_tri = keep_hole[tri_hole] if len(tri_hole) else np.zeros(0, dtype=bool)
    keep_vert = keep_hole[vert_hole] if len(vert_hole) else np.zeros(0, dtype=bool)

    new_values = (
        core.interpolate_new_values(mesh.vertices, engine_triangles, result, values)
        if width and k
        else np.zeros((k, width))
    )
    for chan in chans:
        if chan.unit:
            cols = slice(chan.offset, chan.offset + chan.width)
            length = np.linalg.norm(new_values[:, cols], axis=1, keepdims=True)
            new_values[:, cols] /= np.maximum(length, 1e-12)

    # Selection: clear what is selected now: the vertices one by one (those bmesh has selected:
    # reading a mesh whose faces alone are selected, it selects their vertices too), then the
    # edges and faces from them (in vertex select mode a flush sets each edge and face from its
    # vertices, so none is left; 2M faces all selected: 0.2 s against ~0.9 s one by one)
    if selected:
        for v in bm.verts:
            if v.select:
                v.select = False
        mode = bm.select_mode
        bm.select_mode = {"VERT"}
        bm.select_flush_mode()
        if mode:  # (a bmesh read from a mesh in Blender 4.2 has none, and takes none back)
            bm.select_mode = mode

    new_verts: dict[int, Any] = {}
    on_points = [(number, item.layer) for number, item in enumerate(carried) if item.domain == "POINT"]
    for i in np.flatnonzero(keep_vert).tolist():
        new_verts[n + i] = vertex = bm.verts.new(result.vertices[i].tolist())
        for number, layer in on_points:
            if (value := hole_carried[int(vert_hole[i])][number]) is not None:
                vertex[layer] = value
    _write_shape_keys(bm, mesh, result, engine_triangles, old, new_verts)
    _write_vertex_groups(bm, mesh, result, engine_triangles, old, new_verts)
    # Pinched vertices that the kept patches treat as one (the engine checked that merging them
    # leaves a clean mesh) are merged now: after the new vertices are made (so they stay at the
    # end; every old vertex after a merged one moves up by one) and while nothing is selected
    # (the merge flushes the selection and rebuilds the merged vertex's edges without it).
    alias = {int(a): int(b) for a, b in result.welds.tolist()}
    if alias:
        bmesh.ops.weld_verts(bm, targetmap={old[a]: old[b] for a, b in alias.items()})

    def vert(i: int) -> Any:
        return old[alias.get(i, i)] if i < n else new_verts[i]

    for t in np.flatnonzero(keep_tri).tolist():
        ids = [int(i) for i in tris[t]]
        face = bm.faces.new([vert(i) for i in ids])
        h = int(tri_hole[t])
        face.material_index = hole_material.get(h, 0)
        face.smooth = hole_smooth.get(h, False)
        face[patch_layer] = 1
        if face_normals is not None:
            face[face_normals] = hole_normal.get(h, [0.0, 0.0, 1.0])
        for number, item in enumerate(carried):
            value = hole_carried[h][number]
            if item.domain == "FACE" and value is not None:
                face[item.layer] = value
            elif item.domain == "CORNER":
                for corner, vid in zip(face.loops, ids, strict=True):
                    # (at a rim vertex the rim corner's own value, else the hole's)
                    if (own := rim_corner_carried[number].get(vid, value)) is not None:
                        corner[item.layer] = own
        for corner, vid in zip(face.loops, ids, strict=True):
            for chan in chans:
                if vid < n:
                    value = values[vid, chan.offset : chan.offset + chan.width]
                else:
                    value = new_values[vid - n, chan.offset : chan.offset + chan.width]
                if chan.on_corners:
                    _write_value(chan, corner, value.tolist())
                elif vid >= n:
                    _write_value(chan, corner.vert, value.tolist())
        face.select_set(True)

    for hole in result.holes:
        if hole.status == core.FILLED:
            continue
        if hole.status == core.SKIPPED and hole.reason.startswith(core.REASON_OUTER_BORDER):
            continue  # an open sheet's border, left open on purpose: not a problem to point at
        rim = [alias.get(int(i), int(i)) for i in hole.loop]
        for a, b in zip(rim, rim[1:] + rim[:1], strict=True):
            edge = bm.edges.get([old[a], old[b]]) if a in old and b in old else None
            if edge is not None:
                edge.select_set(True)
    bm.normal_update()


def _write_shape_keys(bm: bmesh.types.BMesh, mesh: MeshArrays, result: core.FillResult,
                      engine_triangles: np.ndarray, old: dict[int, Any], new_verts: dict[int, Any]) -> None:
    """Give the new vertices a place in every shape key: the patch (made on the shape being
    filled, the vertices' ``co``) moved by each key's offset from that shape, carried in from
    the rim and the ring round it bi-harmonically (``interpolate_new_values(smooth=True)``), so
    a key that scales, squashes or shears the part round the hole moves the patch with it. (A
    new vertex's key would otherwise sit at the origin.)"""
    layers = list(bm.verts.layers.shape.values())
    if not layers or not new_verts:
        return
    n = len(mesh.vertices)
    offsets = np.zeros((n, 3 * len(layers)))
    # the rims' vertices and those of the old faces round them (the smooth interpolation reads both)
    rim = np.zeros(n, dtype=bool)
    rim[np.fromiter(old, dtype=np.int64, count=len(old))] = True
    bm.verts.ensure_lookup_table()  # (the new vertices came after the table was made; old ones keep their places)
    for i in np.unique(engine_triangles[rim[engine_triangles].any(axis=1)]).tolist():
        v = bm.verts[i]
        co = np.array(v.co)
        for k, layer in enumerate(layers):
            offsets[i, 3 * k:3 * k + 3] = np.array(v[layer]) - co
    moved = core.interpolate_new_values(mesh.vertices, engine_triangles, result, offsets, smooth=True)
    for vid, v in new_verts.items():
        for k, layer in enumerate(layers):
            v[layer] = (result.vertices[vid - n] + moved[vid - n, 3 * k:3 * k + 3]).tolist()


def _write_vertex_groups(bm: bmesh.types.BMesh, mesh: MeshArrays, result: core.FillResult,
                         engine_triangles: np.ndarray, old: dict[int, Any], new_verts: dict[int, Any]) -> None:
    """Weight the new vertices in every vertex group the rim is in, interpolated from the rim
    like a UV, so a patch on a rigged mesh deforms with the bones around it."""
    layer = bm.verts.layers.deform.active
    if layer is None or not new_verts:
        return
    groups = sorted({g for v in old.values() for g in v[layer].keys()})
    if not groups:
        return
    column = {g: k for k, g in enumerate(groups)}
    n = len(mesh.vertices)
    weights = np.zeros((n, len(groups)))
    for i, v in old.items():
        for g, w in v[layer].items():
            weights[i, column[g]] = w
    new = np.clip(core.interpolate_new_values(mesh.vertices, engine_triangles, result, weights), 0.0, 1.0)
    for vid, v in new_verts.items():
        deform = v[layer]
        for g, k in column.items():
            if new[vid - n, k] > 1e-6:  # (a group the vertex is not in has no entry)
                deform[g] = float(new[vid - n, k])


def check_object(obj: bpy.types.Object) -> None:
    """Raise :class:`FillError` if ``obj`` cannot be filled (not a mesh, wrong mode, name clash)."""
    me = mesh_of(obj)
    if obj.mode not in {"EDIT", "OBJECT"}:
        raise FillError(f"{obj.name!r} is in {obj.mode.title()} Mode; use Edit Mode or Object Mode")
    if obj.mode == "OBJECT" and me.is_editmode:
        raise FillError(f"the mesh of {obj.name!r} is in Edit Mode through another object; "
                        "fill it there or leave Edit Mode first")
    _check_patch_attribute(me)
    _check_matrix_attributes(me)


def _check_matrix_attributes(me: bpy.types.Mesh) -> None:
    """Refuse a mesh with a 4 x 4 matrix attribute (Geometry Nodes' Store Named Attribute writes
    them): Blender's bmesh crashes adding vertices to a mesh with one on points, and faces with
    one on faces next to another face attribute (Blender 5.0.1 and 4.2; its own Fill Holes, which
    runs in C, does not)."""
    matrices = [f"{a.name!r} on {a.domain.lower()}s" for a in me.attributes if a.data_type == "FLOAT4X4"]
    if matrices:
        raise FillError(
            f"the mesh has a 4x4 matrix attribute ({', '.join(matrices)}); Blender crashes when a script adds "
            "faces to such a mesh, so remove the attribute (or apply the modifier that stores it) to fill"
        )


@dataclass
class PreparedFill:
    """One object read for filling (:func:`prepare_fill`): what :func:`compute_fill` needs, as arrays."""

    obj: bpy.types.Object
    whole: MeshArrays  # every face: the engine checks that no patch cuts through one
    near: MeshArrays  # the faces near the boundary: loops were traced on them, the writing uses them
    loops: list[np.ndarray]
    run: FillRun
    #: in Edit Mode, the corner normals (and edges' sharp marks) of a mesh with encoded custom
    #: split normals, to set again in Object Mode after the write (:func:`keep_split_normals`)
    split_normals: tuple[np.ndarray, np.ndarray] | None = None
    #: the planes of the object's Mirror modifiers (:func:`mirror_planes`), for the engine
    planes: list[tuple[np.ndarray, np.ndarray, float]] = field(default_factory=list)
    #: with a selection, the selected vertices: of the loop a Mirror's seam and the holes on it
    #: make, only the holes they touch are filled (``core.fill_holes(through=...)``)
    through: np.ndarray | None = None


def keep_split_normals(me: bpy.types.Mesh, before: tuple[np.ndarray, np.ndarray]) -> None:
    """Set the old corners' custom split normals back to ``before`` (Object Mode; with the
    edges' sharp marks, from :func:`_encoded_corner_normals`): they are stored relative to each
    corner's fan, which the patch widens at the rim. The new corners keep the normals they have."""
    normals, marks = before
    k = len(normals)
    if len(me.loops) < k or len(me.edges) < len(marks):
        return
    after = _foreach(me.corner_normals, "vector", len(me.loops), np.float32, 3).astype(np.float64)
    after[:k] = normals  # (the old faces keep their corners' numbers; new ones follow)
    # a new corner at a rim vertex takes the mean of the old corners' normals there, so the
    # patch meets the old shading without a seam
    corner_vertex = _foreach(me.loops, "vertex_index", len(me.loops), np.int32).astype(np.int64)
    n = int(corner_vertex[:k].max()) + 1 if k else 0
    sums = np.stack([np.bincount(corner_vertex[:k], weights=normals[:, d], minlength=n) for d in range(3)], axis=1)
    new_at_old = np.flatnonzero(corner_vertex[k:] < n) + k
    mean = sums[corner_vertex[new_at_old]]
    length = np.linalg.norm(mean, axis=1, keepdims=True)
    ok = length[:, 0] > 1e-9
    after[new_at_old[ok]] = mean[ok] / length[ok]
    me.normals_split_custom_set(after.tolist())
    me.update()


def prepare_fill(obj: bpy.types.Object, *, selection_only: bool = False) -> PreparedFill:
    """Read ``obj`` and choose the loops to fill (main thread; :class:`FillError` if unusable)."""
    check_object(obj)
    whole = read_mesh(obj)
    # Loops are traced on the faces near the boundary (tracing a big scan in full costs seconds);
    # the engine gets every face, since it checks that a patch cuts through none of them.
    near = whole.near_boundary()
    loops, run = choose_loops(near, selection_only=selection_only)
    planes = mirror_planes(obj, float(np.ptp(whole.vertices, axis=0).max()) if len(whole.vertices) else 0.0,
                           whole.vertices[np.unique(whole.triangles)] if len(whole.triangles) else None)
    if planes:
        # a loop on the plane is the mirror's seam, left open; a hole that runs into the seam (an
        # edge on the plane) the engine fills up to the plane (core.mirror), given the planes
        contact = [core.loops.plane_contact(whole.vertices[loop], planes) for loop in loops]
        run.loops_mirrored = contact.count("all")
        loops = [loop for loop, c in zip(loops, contact, strict=True) if c != "all"]
    if run.loops_found == 0 and len(whole.triangles):
        # a closed mesh: no loop to fill, but faces wound against the rest are worth a word
        turned = core.loops.wound_against(whole.triangles)
        run.turned_faces = len(np.unique(whole.triangle_face[turned])) if turned.any() else 0
    normals = _encoded_corner_normals(mesh_of(obj)) if obj.mode == "EDIT" and loops else None
    through = np.flatnonzero(near.vertex_selected & ~near.vertex_hidden) if selection_only and run.selected else None
    return PreparedFill(obj, whole, near, loops, run, normals, planes, through)


#: A Mirror axis with Bisect on is left to the modifier (not handed to the engine as a plane)
#: when the mesh reaches this share of its size across the plane on both sides.
BISECT_ACROSS = 0.05


def mirror_planes(obj: bpy.types.Object, size: float, points: np.ndarray | None = None,
                  ) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The mirror planes of ``obj``'s Mirror modifiers shown in the viewport, in the object's own
    space: (a point, the unit normal, the distance within which a vertex counts as on it: half
    the modifier's merge distance, at least a millionth of ``size``, the mesh's). An axis with
    Bisect on whose plane the mesh's ``points`` lie well on both sides of (``BISECT_ACROSS``) is
    left out: the modifier cuts the mesh there (the patch with it) rather than laying an image
    over it, so the holes are filled as the mesh has them."""
    out: list[tuple[np.ndarray, np.ndarray, float]] = []
    for mod in obj.modifiers:
        if not isinstance(mod, bpy.types.MirrorModifier) or not mod.show_viewport:
            continue
        # the mirror's own space: the object's, or the mirror object's; the plane is where a
        # coordinate of that space is 0 (its normal a row of the map from the object's space)
        to_mirror = np.eye(4)
        if mod.mirror_object is not None:
            to_mirror = np.array(mod.mirror_object.matrix_world.inverted() @ obj.matrix_world, dtype=np.float64)
        origin = np.linalg.lstsq(to_mirror[:3, :3], -to_mirror[:3, 3], rcond=None)[0]  # (on every such plane)
        # (the mirror merges a vertex with its image when the two are nearer than its merge
        # distance: a vertex within half of it from the plane)
        tolerance = max(0.5 * float(mod.merge_threshold), 1e-6 * size)
        axes: Any = mod.use_axis  # (three booleans; the stubs' array type is not indexable)
        bisect: Any = mod.use_bisect_axis
        for axis in range(3):
            if axes[axis]:
                row = to_mirror[axis, :3]
                normal = row / max(float(np.linalg.norm(row)), 1e-300)
                plane = (origin, normal, tolerance)
                if bisect[axis] and points is not None and core.mirror.reaches_across(points, plane, BISECT_ACROSS * size):
                    continue
                out.append(plane)
    return out


def compute_fill(
    prepared: PreparedFill,
    options: core.FillOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    cancel: Callable[[], bool] | None = None,
) -> core.FillResult | None:
    """The engine's result for a prepared object (``None``: no loop to fill). Touches arrays only,
    never Blender, so it may run in a worker thread. Raises :class:`core.Cancelled` once
    ``cancel`` returns true."""
    if not prepared.loops:
        return None
    # core's annotation says Sequence[Sequence[int]]; it takes int arrays as they are.
    return core.fill_holes(
        prepared.whole.vertices, prepared.whole.triangles, loops=cast("list[Sequence[int]]", prepared.loops),
        options=options, progress=progress, cancel=cancel, planes=prepared.planes or None,
        through=prepared.through if prepared.planes else None,
        island_loops=cast("list[Sequence[int]]", prepared.run.others),
    )


def apply_fill(prepared: PreparedFill, result: core.FillResult | None) -> FillRun:
    """Write ``result`` into the prepared object (main thread) and return the run's account."""
    if result is not None:
        write_result(prepared.obj, prepared.near, result, prepared.loops, engine_triangles=prepared.whole.triangles)
        prepared.run.result = result
        prepared.run.turned_faces = len(np.unique(prepared.whole.triangle_face[result.turned]))
    return prepared.run


def check_unchanged(prepared: PreparedFill) -> None:
    """Raise :class:`FillError` unless the object's mesh is still the one :func:`prepare_fill` read
    (the object still there, in Edit or Object Mode, with the same positions and faces): a fill
    computed in the background must not be written into a mesh edited meanwhile (in another
    window, say)."""
    obj = prepared.obj
    try:
        alive = obj.name in bpy.data.objects and obj.data is not None
    except ReferenceError:  # (the object was deleted)
        alive = False
    if not alive:
        raise FillError("an object was deleted while its holes were being filled; nothing was written")
    now = read_mesh(obj) if obj.mode in {"EDIT", "OBJECT"} else None
    if now is None or not (np.array_equal(now.vertices, prepared.whole.vertices, equal_nan=True)
                           and np.array_equal(now.triangles, prepared.whole.triangles)):
        raise FillError(f"{obj.name!r} changed while its holes were being filled; nothing was written, run the fill again")


def run_fill(
    obj: bpy.types.Object,
    options: core.FillOptions | None = None,
    *,
    selection_only: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> FillRun:
    """Fill the holes of mesh object ``obj`` (see :func:`fill_object`) and say how loops were chosen."""
    prepared = prepare_fill(obj, selection_only=selection_only)
    return apply_fill(prepared, compute_fill(prepared, options, progress))


class FillJob:
    """A fill of several prepared objects computed in a worker thread, so that Blender stays live
    and the user can cancel it (the operator's modal run).

    :meth:`start` begins; ``holes_done`` / ``holes_total`` tell how far it is (``progress`` the
    share, 0 to 1); :meth:`cancel` asks it to stop (within about 0.1 s on holes of a few hundred
    edges, a few seconds on thousands); once :attr:`done`, :meth:`finish` checks that no object
    changed meanwhile and writes every object's patch in the calling (main) thread, returning the
    runs, or returns ``None`` if it was cancelled, with no object changed. An exception in the
    worker, or an object changed meanwhile, is raised by :meth:`finish` with nothing written.
    """

    def __init__(self, prepared: list[PreparedFill], options: core.FillOptions | None = None) -> None:
        self.prepared = prepared
        self.options = options
        # per object: holes done and the engine's count (it splits a rim pinched at a point in two)
        self._counts = [[0, len(p.loops)] for p in prepared]
        self._results: list[core.FillResult | None] = []
        self._error: BaseException | None = None
        self._cancelled = threading.Event()
        self._thread = threading.Thread(target=self._work, name="eafm-fill", daemon=True)

    def start(self) -> FillJob:
        self._thread.start()
        return self

    def _work(self) -> None:
        try:
            for number, prepared in enumerate(self.prepared):

                def progress(done: int, total: int, number: int = number) -> None:
                    self._counts[number] = [done, total]

                self._results.append(compute_fill(prepared, self.options, progress, self._cancelled.is_set))
        except core.Cancelled:
            pass
        except BaseException as exc:  # handed to the main thread by finish()
            self._error = exc

    @property
    def holes_done(self) -> int:
        return sum(done for done, _ in self._counts)

    @property
    def holes_total(self) -> int:
        return sum(total for _, total in self._counts)

    @property
    def progress(self) -> float:
        """Share of the work done, 0 to 1 (each object weighs the same)."""
        shares = [done / total if total else 1.0 for done, total in self._counts]
        return sum(shares) / len(shares) if shares else 1.0

    def cancel(self) -> None:
        self._cancelled.set()

    @property
    def cancelled(self) -> bool:
        return self._cancelled.is_set()

    @property
    def done(self) -> bool:
        """Whether the worker has ended (false before :meth:`start`)."""
        return self._thread.ident is not None and not self._thread.is_alive()

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the worker; whether it is done."""
        if self._thread.ident is not None:
            self._thread.join(timeout)
        return self.done

    def results(self) -> list[tuple[PreparedFill, core.FillResult | None]] | None:
        """Each object with its result, to write (after :attr:`done`; every object checked
        unchanged); ``None`` if cancelled."""
        if not self.done:
            raise RuntimeError("FillJob results asked for before the fill has run to its end")
        if self._error is not None:
            raise self._error
        if self.cancelled:
            return None
        for prepared in self.prepared:  # every object checked before any is written
            check_unchanged(prepared)
        return list(zip(self.prepared, self._results, strict=True))

    def finish(self) -> list[FillRun] | None:
        """Write the results (after :attr:`done`); ``None`` if cancelled, nothing written."""
        pairs = self.results()
        return None if pairs is None else [apply_fill(p, r) for p, r in pairs]


def fill_object(
    obj: bpy.types.Object,
    options: core.FillOptions | None = None,
    *,
    selection_only: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> core.FillResult:
    """Fill the holes of mesh object ``obj`` in place and return the engine's per-hole report.

    Works in Edit Mode and Object Mode. Loops touching hidden geometry are left alone. With
    ``selection_only``, only holes with a selected rim vertex are filled (every hole when nothing
    is selected). Outer borders of open sheets follow ``options.fill_outer_border``. New faces get
    the material and smooth flag of the faces around the hole, interpolated UVs and colours, and
    the boolean face attribute ``eafm_patch``; they end up selected, together with the rims of the
    loops that were skipped or failed. With ``options.weld_pinches`` (the default), the pinched
    vertex pairs the patches join (``FillResult.welds``) are merged: vertex indices after a merged
    vertex move up by one. Raises :class:`FillError` for an unusable object.
    """
    return run_fill(obj, options, selection_only=selection_only, progress=progress).result


def correction_uses(results: list[core.FillResult]) -> dict[str, int]:
    """How often each of the three corrections acted, over all holes of ``results``."""
    counts: Counter[str] = Counter()
    for result in results:
        for hole in result.holes:
            counts.update(hole.corrections)
    return {
        "threshold_circle": counts["threshold_circle"],
        "overlap_check": counts["overlap_check"],
        "boundary_guard": counts["boundary_guard_enlarged"] + counts["boundary_guard_bisection"],
    }


def summarize(results: list[core.FillResult]) -> str:
    """One report line over several objects' results: ``FillResult.summary`` plus why holes were left.

    Parts are separated by "; " (the sidebar shows one part per line).
    """
    merged = core.FillResult(
        vertices=np.zeros((0, 3)),
        triangles=np.zeros((0, 3), dtype=np.int64),
        triangle_hole=np.zeros(0, dtype=np.int64),
        vertex_hole=np.zeros(0, dtype=np.int64),
        holes=[h for r in results for h in r.holes],
        seconds=sum(r.seconds for r in results),
    )
    line = merged.summary()
    welds = sum(len(r.welds) for r in results)  # (vertex numbers are per object)
    if welds:
        line += f"; merged {welds} pinched vertex pair{'s' if welds > 1 else ''}"
    tube_ends = sum(h.status == core.FILLED and core.api.NOTE_TUBE_END in h.reason for h in merged.holes)
    if tube_ends:
        line += (f"; {tube_ends} of the filled {'look' if tube_ends > 1 else 'looks'} like the open end of a tube or a bowl "
                 "(select the other holes to keep them open)")
    reasons = Counter(f"{h.status}: {h.reason}" for h in merged.holes if h.status != core.FILLED)
    for reason, count in reasons.most_common(3):
        line += f"; {reason}" + (f" (x{count})" if count > 1 else "")
    if len(reasons) > 3:
        line += f"; and {len(reasons) - 3} other reasons"
    return line


def turned_note(runs: list[FillRun]) -> str:
    """The report line's part on faces wound against the rest of their part of the mesh (the
    engine took them as turned over: each patch is wound as most of its rim's faces; "" if none)."""
    count = sum(run.turned_faces for run in runs)
    if not count:
        return ""
    patches = ", each patch wound as most faces at its rim" if any(run.result.filled for run in runs) else ""
    return (f"; {count} face{'s' if count > 1 else ''} {'are' if count > 1 else 'is'} wound against the rest of "
            f"the mesh, left so{patches} (Mesh > Normals > Recalculate Outside makes them agree)")


def left_alone(runs: list[FillRun]) -> str:
    """The report line's part on loops not handed to the engine because they touch hidden
    geometry or lie on a Mirror modifier's plane ("" if none; the loops the selection left out
    are the user's choice)."""
    hidden = sum(r.loops_hidden for r in runs)
    mirrored = sum(r.loops_mirrored for r in runs)
    text = f"; {hidden} hole{'s' if hidden > 1 else ''} next to hidden geometry left alone (unhide to fill)" if hidden else ""
    if mirrored:
        text += (f"; {mirrored} loop{'s' if mirrored > 1 else ''} on a Mirror modifier's plane left open "
                 "(the mirror's seam)")
    return text


def nothing_to_fill_message(runs: list[FillRun]) -> str:
    """Why no loop was handed to the engine (for a WARNING report)."""
    found = sum(r.loops_found for r in runs)
    if found == 0:
        turned = sum(r.turned_faces for r in runs)
        also = (f"; {turned} face{'s are' if turned > 1 else ' is'} wound against the rest of the mesh "
                "(Mesh > Normals > Recalculate Outside makes them agree)") if turned else ""
        return "no holes found (the mesh has no open boundary)" + also
    if sum(r.loops_unselected for r in runs):
        return "no hole touches the selection (select a rim edge, or deselect all to fill every hole)"
    if sum(r.loops_mirrored for r in runs):
        return "no holes found: the open loops lie on a Mirror modifier's plane (the mirror's seam)"
    return f"no holes found: all {found} boundary loops touch hidden geometry"
