"""The Fill Holes (EAFM) operator and fill_object on real Blender meshes.

Every test checks the geometry: the hole is closed, the mesh manifold with consistent winding,
and the original vertices, faces, UVs and attributes unchanged.
"""

from __future__ import annotations

import bmesh
import bpy
import numpy as np
import pytest

from tests.addon import meshcheck as mc
from tests.core.meshes import (
    grid,
    island_with_a_slit,
    open_tube,
    pinched_grid,
    remove_faces,
    seamed_grid,
    slit_grid,
)


def fill(**props) -> set[str]:
    return bpy.ops.mesh.eafm_fill_holes(**props)


def settings():
    return bpy.context.scene.eafm_hole_fill


def filled_in_edit_mode(obj: bpy.types.Object, sound: bool = True) -> tuple[mc.MeshArrays, mc.MeshArrays, mc.Snapshot]:
    """Fill every hole of ``obj`` with the operator in Edit Mode, back in Object Mode check that
    the originals are untouched and (``sound``) the patch sound; the mesh before and after, and
    the snapshot taken before. (A mesh with faces turned over fails the soundness check's
    winding test by design: its tests check the winding themselves.)"""
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    mc.set_edit_mode(obj)
    assert fill() == {"FINISHED"}
    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    if sound:
        mc.assert_patch_sound(before, after)
    return before, after, snap


def filled_from_one_rim_edge(addon, obj: bpy.types.Object, rim_edges: int) -> tuple[mc.MeshArrays, mc.MeshArrays]:
    """Select one edge of ``obj``'s loop of ``rim_edges`` edges in Edit Mode, fill, and return
    the mesh before and after (back in Object Mode)."""
    before = mc.mesh_arrays(obj)
    rim = next(lp for lp in addon.core.trace_loops(np.asarray(before.faces)) if len(lp) == rim_edges)
    mc.set_edit_mode(obj)
    mc.select_edge(obj, int(rim[0]), int(rim[1]))
    assert fill() == {"FINISHED"}
    mc.object_mode()
    return before, mc.mesh_arrays(obj)


# --- the basic cases ---------------------------------------------------------------------------


def test_sphere_cap_hole_is_closed_with_neighbour_material_and_shading(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    rim = mc.boundary_edges(before.faces)
    assert len(rim) == 32
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    new = mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == set()
    assert (after.material_index[len(before.faces):] == 1).all()
    assert after.smooth[len(before.faces):].all()
    # The patch follows the sphere: new vertices lie above the rim and near the unit sphere.
    new_ids = np.unique([v for f in new for v in f if v >= len(before.vertices)])
    assert len(new_ids) > 0
    rim_z = before.vertices[[v for e in rim for v in e], 2].max()
    assert (after.vertices[new_ids, 2] > rim_z - 1e-4).all()
    radius = np.linalg.norm(after.vertices[new_ids], axis=1)
    assert np.abs(radius - 1.0).max() < 0.1
    assert settings().last_summary.startswith("1 filled, 0 skipped, 0 failed")


def test_open_grid_interior_hole_filled_and_outer_border_left_open(addon) -> None:
    obj = mc.grid_with_hole()
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    border = mc.boundary_edges(before.faces)
    assert len(border) == 4 * 10 + 8
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    remaining = mc.boundary_edges(after.faces)
    assert len(remaining) == 4 * 10  # the outer border, and only it
    assert remaining < border
    # The outer border was skipped as a border, so it is not selected as a problem loop.
    assert not (after.edge_selected_keys & remaining)
    assert "1 filled, 1 skipped" in settings().last_summary
    # The flat grid stays flat.
    assert np.abs(after.vertices[:, 2]).max() < 1e-5


def test_an_absolute_edge_length_fills_every_hole_of_a_sphere_with_three(addon) -> None:
    # (before, the second patch's report raised an IndexError: "Fill Holes (EAFM) failed")
    obj = mc.sphere_with_three_holes()
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill(edge_length_mode="ABSOLUTE", target_edge_length=0.1) == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert not mc.boundary_edges(after.faces)
    assert settings().last_summary.startswith("3 filled, 0 skipped, 0 failed"), settings().last_summary


def test_only_the_hole_touched_by_the_selection_is_filled(addon) -> None:
    obj = mc.sphere_with_three_holes()
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    rims = mc.boundary_edges(before.faces)
    side = {e for e in rims if before.vertices[list(e), 0].min() > 0.5 and np.abs(before.vertices[list(e), 2]).max() < 0.5}
    assert 0 < len(side) < len(rims)
    mc.set_edit_mode(obj)
    mc.select_edge(obj, *next(iter(side)))  # one rim edge of the side hole

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == rims - side


def test_a_small_hole_that_winds_like_a_border_is_filled_when_selected_alone(addon) -> None:
    """On the terrain, small holes whose rim faces are folded wind like an outer border; selected
    on its own, such a hole is still filled, and the terrain's border stays open."""
    obj = mc.import_obj("polygon_mesh.obj")
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    faces = np.array(before.faces)
    loops = addon.core.trace_loops(faces)
    flagged = [lp for lp in loops if addon.core.is_outer_border(before.vertices, faces, lp)]
    border = max(loops, key=len)
    small = [lp for lp in flagged if len(lp) < len(border)]
    filled_alone = [lp for lp in small if addon.core.fill_holes(before.vertices, faces, loops=[lp]).filled]
    assert filled_alone, "some small hole winding like a border fills on its own"
    hole = filled_alone[0]
    mc.set_edit_mode(obj)
    mc.select_edge(obj, int(hole[0]), int(hole[1]))

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    hole_edges = {(min(a, b), max(a, b)) for a, b in zip(hole.tolist(), np.roll(hole, -1).tolist(), strict=True)}
    assert mc.boundary_edges(after.faces) == mc.boundary_edges(before.faces) - hole_edges
    assert settings().last_summary.startswith("1 filled, 0 skipped")


def test_nothing_selected_fills_every_hole(addon) -> None:
    obj = mc.sphere_with_three_holes()
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)
    assert fill() == {"FINISHED"}
    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == set()
    assert settings().last_summary.startswith("3 filled")


def test_an_open_tube_s_side_hole_is_filled_and_its_capped_ends_are_named(addon) -> None:
    """A pipe scan open at both ends with a hole 21 of 24 columns round its side, nothing
    selected: the side hole is filled (before: skipped as an outer border), the ends are capped
    as holes, and the report line says they look like the open ends of a tube."""
    v, f = open_tube(hole=(30, 40, 21))
    obj = mc.object_from_arrays("Tube", v, f)
    _, after, _ = filled_in_edit_mode(obj)
    assert mc.boundary_edges(after.faces) == set()
    assert settings().last_summary.startswith("3 filled")
    assert "2 of the filled look like the open end of a tube or a bowl" in settings().last_summary


def test_selection_touching_no_hole_is_a_warning_and_changes_nothing(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)
    bm = bmesh.from_edit_mesh(obj.data)
    min(bm.faces, key=lambda f: f.calc_center_median().z).select_set(True)  # at the bottom pole
    bmesh.update_edit_mesh(obj.data)

    assert fill() == {"CANCELLED"}

    mc.object_mode()
    after = mc.assert_originals_untouched(snap, obj)
    assert after.counts == snap.counts
    assert "no hole touches the selection" in settings().last_summary


def test_closed_mesh_reports_no_holes_as_a_warning(addon) -> None:
    bpy.ops.mesh.primitive_ico_sphere_add()
    obj = bpy.context.active_object
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)
    assert fill() == {"CANCELLED"}
    mc.object_mode()
    assert mc.snapshot(obj).counts == snap.counts
    assert "no holes found" in settings().last_summary


def test_a_closed_mesh_with_faces_turned_over_says_so_with_no_holes(addon) -> None:
    # nothing to fill, but two faces wound against the rest are worth a word (before: "no holes
    # found" alone)
    bpy.ops.mesh.primitive_ico_sphere_add()
    obj = bpy.context.active_object
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.reverse_faces(bm, faces=[bm.faces[3], bm.faces[11]])
    bm.to_mesh(obj.data)
    bm.free()
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)
    assert fill() == {"CANCELLED"}
    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    line = settings().last_summary
    assert line.startswith("no holes found (the mesh has no open boundary)"), line
    assert "; 2 faces are wound against the rest of the mesh" in line and "Recalculate Outside" in line


def test_quads_and_ngons_around_the_hole_stay_as_they_are(addon) -> None:
    bm = bmesh.new()
    bm.loops.layers.uv.new("UVMap")
    bmesh.ops.create_grid(bm, x_segments=10, y_segments=10, size=1.0, calc_uvs=True)
    cell = 2.0 / 10
    mc.delete_faces(bm, lambda c: abs(c.x) < cell * 1.01 and abs(c.y) < cell * 1.01)
    # Merge rim quads of the interior hole into n-gons.
    rim_faces = [
        f for f in bm.faces
        if any(e.is_boundary and max(abs(v.co.x) + abs(v.co.y) for v in e.verts) < 0.5 for e in f.edges)
    ]
    assert len(rim_faces) == 8
    shared = [e for e in bm.edges if len(e.link_faces) == 2 and all(f in rim_faces for f in e.link_faces)]
    bmesh.ops.dissolve_edges(bm, edges=shared[:3])
    sizes = sorted(len(f.verts) for f in bm.faces)
    assert sizes[-1] >= 6 and sizes[0] == 4
    obj = mc.link_object("Ngons", bm)
    before, after, _ = filled_in_edit_mode(obj)
    assert after.faces[: len(before.faces)] == before.faces
    assert len(mc.boundary_edges(after.faces)) == 4 * 10


def test_rim_faces_with_collapsed_uvs_still_get_a_patch_with_finite_uvs(addon) -> None:
    # faces added after unwrapping have all their UVs at one point; two of them on the rim
    bm = mc.uv_sphere_bmesh()
    mc.delete_faces(bm, lambda c: c.z > 0.8)
    layer = bm.loops.layers.uv.active
    for face in [f for f in bm.faces if any(e.is_boundary for e in f.edges)][:2]:
        for corner in face.loops:
            corner[layer].uv = (0.0, 0.0)
    obj = mc.link_object("Collapsed", bm)
    before, after, _ = filled_in_edit_mode(obj)
    assert mc.boundary_edges(after.faces) == set()
    assert np.all(np.isfinite(mc.corner_uvs(obj)))


def test_uv_mapped_bunny_gets_uvs_inside_the_rim_range_without_flips(addon) -> None:
    obj = mc.import_obj("bunny10k_textured.obj")
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    rims = mc.boundary_edges(before.faces)
    assert rims
    uv_before = mc.corner_uvs(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == set()
    result_line = settings().last_summary
    assert result_line.startswith("5 filled, 0 skipped, 0 failed"), result_line

    uv = mc.corner_uvs(obj)
    ranges = mc.face_corner_ranges(obj)
    n_old, n_faces = len(before.vertices), len(before.faces)
    original_uvs: dict[int, set[tuple[float, float]]] = {}
    for f, r in zip(before.faces, ranges, strict=False):
        for v, c in zip(f, r, strict=True):
            original_uvs.setdefault(v, set()).add(tuple(uv_before[c]))
    patches = mc.connected_face_sets(after.faces[n_faces:])
    assert len(patches) == 5
    seamless = 0
    for patch in patches:
        corners = [(v, c) for i in patch for v, c in zip(after.faces[n_faces + i], ranges[n_faces + i], strict=True)]
        rim_uv = np.array([uv[c] for v, c in corners if v < n_old])
        new_uv = np.array([uv[c] for v, c in corners if v >= n_old])
        assert np.isfinite(new_uv).all()
        # Harmonic interpolation: the new UVs stay inside the range of the patch's rim UVs ...
        assert (new_uv >= rim_uv.min(axis=0) - 1e-6).all() and (new_uv <= rim_uv.max(axis=0) + 1e-6).all()
        # ... which are the rim faces' own UVs (all of them where no UV seam runs into the hole,
        # most of them where one does: that stretch is mapped across the seam).
        matches = [tuple(uv[c]) in original_uvs[v] for v, c in corners if v < n_old]
        rim = {v for v, _ in corners if v < n_old}
        if all(len(original_uvs[v]) == 1 for v in rim):
            seamless += 1
            assert all(matches)
        assert np.mean(matches) >= 0.5
    assert seamless >= 3
    # No flipped UV triangle: every patch triangle has the UV orientation of the rim faces. The
    # one exception the UVs cannot avoid: a triangle over three rim vertices whose own UVs are
    # (nearly) collinear gets their orientation; it must then be degenerate, not folded over.
    rim_verts = {v for e in rims for v in e}
    rim_sign = np.sign(np.median([
        mc.signed_uv_area(uv_before[list(r)]) for f, r in zip(before.faces, ranges, strict=False)
        if rim_verts & set(f)
    ]))
    assert rim_sign != 0
    areas = np.array([mc.signed_uv_area(uv[list(r)]) for r in ranges[n_faces:]]) * rim_sign
    flipped = np.flatnonzero(areas <= 0)
    typical = float(np.median(np.abs(areas)))
    for i in flipped:
        assert all(v < n_old for v in after.faces[n_faces + i]), "flipped UV triangle at a new vertex"
        assert -areas[i] < 0.02 * typical, "UV triangle folded over"
    assert len(flipped) <= 2


# --- options, corrections, selection of problem loops ---------------------------------------------


def test_settings_map_onto_fill_options(addon) -> None:
    s = settings()
    default = addon.eafm_addon.props.to_options(s)
    assert default == addon.core.FillOptions()  # the panel's defaults are the engine's defaults
    s.edge_length_mode, s.target_edge_length, s.edge_length_scale = "ABSOLUTE", 0.25, 0.5
    s.fairing, s.fairing_weights, s.max_hole_edges, s.skip_outer_border = "harmonic", "uniform", 40, False
    s.interior, s.flip_edges, s.weld_pinches = "front", False, False
    s.threshold_circle, s.threshold_radius_factor, s.overlap_check = False, 0.9, False
    s.threshold_only_if_better = True
    s.boundary_guard, s.guard_distance_factor, s.guard_enlarge_factor, s.guard_max_bisections = False, 0.2, 2.0, 5
    o = addon.eafm_addon.props.to_options(s)
    assert (o.target_edge_length, o.edge_length_scale) == (0.25, 0.5)
    assert (o.fairing, o.fairing_weights, o.max_hole_edges, o.fill_outer_border) == ("harmonic", "uniform", 40, True)
    assert (o.interior, o.flip_edges, o.weld_pinches) == ("front", False, False)
    assert o.threshold_circle == addon.core.ThresholdCircle(enabled=False, radius_factor=pytest.approx(0.9), only_if_better=True)
    assert o.overlap_check == addon.core.OverlapCheck(enabled=False)
    g = o.boundary_guard
    assert (g.enabled, g.max_bisections) == (False, 5)
    assert (g.distance_factor, g.enlarge_factor) == (pytest.approx(0.2), pytest.approx(2.0))
    assert o.sizing == "uniform"  # (an absolute length is one length)
    s.edge_length_mode = "MEAN"
    assert (addon.eafm_addon.props.to_options(s).target_edge_length, addon.eafm_addon.props.to_options(s).sizing) == (0.0, "uniform")
    s.edge_length_mode = "AUTO"
    o = addon.eafm_addon.props.to_options(s)
    assert (o.target_edge_length, o.sizing) == (0.0, "rim")


def test_the_panel_offers_every_fairing_of_the_engine_and_the_triharmonic_one_fills(addon) -> None:
    s = settings()
    offered = {item.identifier for item in s.bl_rna.properties["fairing"].enum_items}
    assert offered == set(addon.core.options.FAIRING_MODES)
    obj = mc.sphere_with_cap_hole()
    before = len(obj.data.polygons)
    mc.set_edit_mode(obj)
    assert fill(fairing="triharmonic") == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    assert len(obj.data.polygons) > before
    assert settings().fairing == "triharmonic"
    assert addon.eafm_addon.props.to_options(settings()).fairing == "triharmonic"


def test_operator_writes_its_settings_back_to_the_scene(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    mc.set_edit_mode(obj)
    assert fill(fairing="harmonic", max_hole_edges=500, boundary_guard=False) == {"FINISHED"}
    s = settings()
    assert (s.fairing, s.max_hole_edges, s.boundary_guard) == ("harmonic", 500, False)


@pytest.mark.parametrize("switch", ["threshold_circle", "overlap_check", "boundary_guard", "all"])
def test_each_correction_can_be_switched_off_through_the_operator(addon, switch: str) -> None:
    names = ["threshold_circle", "overlap_check", "boundary_guard"] if switch == "all" else [switch]
    obj = mc.import_obj("bunny10k_textured.obj")
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill(**dict.fromkeys(names, False)) == {"FINISHED"}

    mc.object_mode()
    s = settings()
    for name in names:
        assert getattr(s, name) is False
        assert getattr(s, f"last_{name}_uses") == 0
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert "failed" in s.last_summary


def test_switching_the_threshold_circle_off_changes_the_patch(addon) -> None:
    """It acts on the bunny's holes with the defaults; without it the patch comes out differently;
    with Only If Better it takes fewer snaps there."""
    patches, uses = {}, {}
    for run, switches in (("default", {}), ("off", {"threshold_circle": False}),
                          ("better", {"threshold_only_if_better": True})):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        import addon_utils

        assert addon_utils.enable(addon.__name__, default_set=True) is not None
        obj = mc.import_obj("bunny10k_textured.obj")
        mc.set_edit_mode(obj)
        assert fill(**switches) == {"FINISHED"}
        mc.object_mode()
        uses[run] = settings().last_threshold_circle_uses
        patches[run] = mc.mesh_arrays(obj)
    assert uses["default"] > 0 and uses["off"] == 0 and uses["better"] < uses["default"]
    assert len(patches["default"].faces) != len(patches["off"].faces) or not np.array_equal(
        patches["default"].vertices, patches["off"].vertices
    )


def test_skipped_holes_stay_selected_and_open(addon) -> None:
    obj = mc.sphere_with_three_holes()
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    rims = mc.boundary_edges(before.faces)
    caps = {e for e in rims if np.abs(before.vertices[list(e), 2]).min() > 0.5}
    mc.set_edit_mode(obj)

    assert fill(max_hole_edges=20) == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == caps
    assert caps <= after.edge_selected_keys
    line = settings().last_summary
    assert line.startswith("1 filled, 2 skipped, 0 failed")
    assert "skipped: the hole has 32 rim edges, more than the limit of 20 (x2)" in line


def test_hidden_geometry_is_left_alone(addon) -> None:
    obj = mc.sphere_with_three_holes()
    before = mc.mesh_arrays(obj)
    rims = mc.boundary_edges(before.faces)
    top = {e for e in rims if before.vertices[list(e), 2].min() > 0.5}
    mc.set_edit_mode(obj)
    bpy.ops.mesh.select_mode(type="FACE")  # hide exactly the selected faces
    bm = bmesh.from_edit_mesh(obj.data)
    hidden = [f for f in bm.faces if f.calc_center_median().z > 0.6]
    for f in hidden:
        f.select_set(True)
    bmesh.update_edit_mesh(obj.data)
    bpy.ops.mesh.hide(unselected=False)
    mc.object_mode()
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    assert settings().last_summary.startswith("2 filled"), settings().last_summary
    assert mc.boundary_edges(after.faces) == top
    hide = np.empty(len(obj.data.polygons), dtype=bool)
    obj.data.polygons.foreach_get("hide", hide)
    assert hide.sum() == len(hidden) and not hide[len(before.faces):].any()
    assert settings().last_summary.startswith("2 filled")
    assert "1 hole next to hidden geometry left alone" in settings().last_summary  # (not silently)


def test_colour_attributes_are_interpolated_into_the_patch(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    me = obj.data
    point = me.color_attributes.new("PointColour", "FLOAT_COLOR", "POINT")
    corner = me.color_attributes.new("CornerColour", "BYTE_COLOR", "CORNER")
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    rgba = np.column_stack([0.5 + 0.5 * co, np.ones(len(co))]).astype(np.float32)
    point.data.foreach_set("color", rgba.ravel())
    corner.data.foreach_set("color", np.tile([0.2, 0.4, 0.6, 1.0], len(me.loops)).astype(np.float32))
    before, after, snap = filled_in_edit_mode(obj)
    n = len(before.vertices)
    new_point = mc.attribute_array(obj.data.attributes["PointColour"])[n:]
    expected = 0.5 + 0.5 * after.vertices[n:]
    assert np.abs(new_point[:, :3] - expected).max() < 0.1  # close to the rim's (linear) colour field
    assert np.allclose(new_point[:, 3], 1.0)
    new_corner = mc.attribute_array(obj.data.attributes["CornerColour"])[len(snap.attributes["CornerColour"][1]):]
    assert np.abs(new_corner - mc.attribute_array(obj.data.attributes["CornerColour"])[0]).max() < 0.01


def test_float_and_vector_attributes_are_interpolated_into_the_patch(addon) -> None:
    # a float on points that grows with x, a vector on corners that is the corner's position:
    # the new elements continue both (not 0, a generic attribute's value on new elements)
    obj = mc.sphere_with_cap_hole()
    me = obj.data
    co = np.empty(len(me.vertices) * 3, dtype=np.float32)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    me.attributes.new("height", "FLOAT", "POINT").data.foreach_set("value", (2.0 + co[:, 0]).astype(np.float32))
    corner_vertex = np.empty(len(me.loops), dtype=np.int32)
    me.loops.foreach_get("vertex_index", corner_vertex)
    me.attributes.new("where", "FLOAT_VECTOR", "CORNER").data.foreach_set(
        "vector", co[corner_vertex].ravel().astype(np.float32))
    before, after, snap = filled_in_edit_mode(obj)
    n = len(before.vertices)
    height = mc.attribute_array(obj.data.attributes["height"])[n:, 0]
    assert np.abs(height - (2.0 + after.vertices[n:, 0])).max() < 0.05
    corners = len(snap.attributes["where"][1])
    where = mc.attribute_array(obj.data.attributes["where"])[corners:]
    corner_vertex = np.empty(len(obj.data.loops), dtype=np.int32)
    obj.data.loops.foreach_get("vertex_index", corner_vertex)
    # (across the rim's plane a harmonic interpolation is flat: z stays the rim's, 0.83)
    assert np.abs(where[:, :2] - after.vertices[corner_vertex[corners:], :2]).max() < 0.05
    assert np.all(where[:, 2] > 0.8)


def test_discrete_and_face_attributes_carry_on_into_the_patch(addon) -> None:
    # integers and booleans on points and corners, and attributes on faces (sculpt face sets
    # among them), cannot be interpolated: new elements take the rim's most common value (the
    # mean for a float on faces), not 0
    obj = mc.sphere_with_cap_hole()
    me = obj.data
    faces, points, corners = len(me.polygons), len(me.vertices), len(me.loops)
    face_set = np.full(faces, 4, dtype=np.int32)
    face_set[::7] = 6  # (a few rim faces in another set: the most common one wins)
    me.attributes.new(".sculpt_face_set", "INT", "FACE").data.foreach_set("value", face_set)
    me.attributes.new("part", "INT", "FACE").data.foreach_set("value", np.full(faces, 9, dtype=np.int32))
    me.attributes.new("wear", "FLOAT", "FACE").data.foreach_set("value", np.full(faces, 0.25, dtype=np.float32))
    if bpy.app.version >= (5, 0, 0):  # (Blender 4.2's bmesh has no boolean layers: they read as 0)
        me.attributes.new("keep", "BOOLEAN", "POINT").data.foreach_set("value", np.ones(points, dtype=bool))
    me.attributes.new("label", "INT", "CORNER").data.foreach_set("value", np.full(corners, 3, dtype=np.int32))
    before, after, snap = filled_in_edit_mode(obj)
    attrs = obj.data.attributes
    new_faces = slice(len(before.faces), None)
    assert set(mc.attribute_array(attrs[".sculpt_face_set"])[new_faces, 0]) == {4}
    assert set(mc.attribute_array(attrs["part"])[new_faces, 0]) == {9}
    assert np.allclose(mc.attribute_array(attrs["wear"])[new_faces, 0], 0.25)
    if bpy.app.version >= (5, 0, 0):
        assert mc.attribute_array(attrs["keep"])[len(before.vertices):].all()
    assert set(mc.attribute_array(attrs["label"])[len(snap.attributes["label"][1]):, 0]) == {3}


def _two_spheres() -> tuple[bpy.types.Object, bpy.types.Object]:
    first = mc.sphere_with_cap_hole("A")
    second = mc.sphere_with_cap_hole("B")
    second.location.x = 3.0
    return first, second


def _both_in_edit_mode(first: bpy.types.Object, second: bpy.types.Object) -> None:
    """Both objects in Edit Mode (``first`` active), nothing selected."""
    for o in (first, second):
        o.select_set(True)
    bpy.context.view_layer.objects.active = first
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="DESELECT")


def test_every_mesh_in_edit_mode_is_filled(addon) -> None:
    first, second = _two_spheres()
    snaps = {o.name: (mc.mesh_arrays(o), mc.snapshot(o)) for o in (first, second)}
    _both_in_edit_mode(first, second)

    assert fill() == {"FINISHED"}

    bpy.ops.object.mode_set(mode="OBJECT")
    for o in (first, second):
        before, snap = snaps[o.name]
        mc.assert_originals_untouched(snap, o)
        after = mc.mesh_arrays(o)
        mc.assert_patch_sound(before, after)
        assert mc.boundary_edges(after.faces) == set()
    assert settings().last_summary.startswith("2 objects: 2 filled")


def test_with_several_objects_in_edit_mode_one_without_a_selection_is_left_alone(addon) -> None:
    first, second = _two_spheres()
    snap_b = mc.snapshot(second)
    _both_in_edit_mode(first, second)
    bpy.ops.object.mode_set(mode="OBJECT")
    rim = mc.boundary_edges(mc.mesh_arrays(first).faces)
    a, b = next(iter(rim))
    for i in (a, b):  # one rim edge of A's hole selected; nothing in B
        first.data.vertices[i].select = True
    bpy.ops.object.mode_set(mode="EDIT")

    assert fill() == {"FINISHED"}

    bpy.ops.object.mode_set(mode="OBJECT")
    assert mc.boundary_edges(mc.mesh_arrays(first).faces) == set()
    after_b = mc.assert_originals_untouched(snap_b, second)
    assert after_b.counts == snap_b.counts  # (B's hole still open: no face added)
    assert settings().last_summary.startswith("2 objects: 1 filled")


def test_a_write_failing_after_another_object_s_keeps_and_reports_what_was_written(addon, monkeypatch) -> None:
    first, second = _two_spheres()
    snap_b = mc.snapshot(second)
    _both_in_edit_mode(first, second)
    real = addon.eafm_addon.bridge.apply_fill

    def failing_on_b(item, result):
        if item.obj.name == "B":
            raise addon.eafm_addon.bridge.FillError("B could not be written")
        return real(item, result)

    monkeypatch.setattr(addon.eafm_addon.bridge, "apply_fill", failing_on_b)

    with pytest.raises(RuntimeError, match="B could not be written"):  # (an error report, from Python)
        fill()
    # (the warning that names what was written is reported after the error, which Python sees
    # first; the summary shows the same)

    bpy.ops.object.mode_set(mode="OBJECT")
    assert mc.boundary_edges(mc.mesh_arrays(first).faces) == set()
    after_b = mc.assert_originals_untouched(snap_b, second)
    assert after_b.counts == snap_b.counts
    assert settings().last_summary.startswith("1 filled")  # the sidebar shows what was written


@pytest.mark.parametrize("active", [0, 1])
def test_every_shape_key_gets_the_patch(addon, active: int) -> None:
    # a sphere whose key "Up" is the sphere 1.5 times as large; Edit Mode shows the active key
    obj = mc.sphere_with_cap_hole()
    obj.shape_key_add(name="Basis")
    up = obj.shape_key_add(name="Up")
    for point in up.data:
        point.co = point.co * 1.5
    obj.active_shape_key_index = active
    n = len(obj.data.vertices)
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    keys = obj.data.shape_keys.key_blocks
    radius = {}
    for name in ("Basis", "Up"):
        co = np.array([p.co[:] for p in keys[name].data])
        assert len(co) > n
        radius[name] = np.linalg.norm(co[n:], axis=1)
    # the shape filled is the one shown: its patch lies on its sphere; the other key's patch
    # is moved as the key moves the surface round the hole (a scaling: onto its sphere too)
    filled, other = ("Up", "Basis") if active else ("Basis", "Up")
    assert np.abs(radius[filled] - (1.5 if active else 1.0)).max() < 0.01
    assert np.abs(radius[other] - (1.0 if active else 1.5)).max() < 0.01


@pytest.mark.parametrize("domain", ["CORNER", "POINT", "FACE"])
def test_free_custom_normals_of_new_elements_are_unit_vectors_from_the_rim(addon, domain: str) -> None:
    obj = mc.sphere_with_cap_hole()
    me = obj.data
    normals = me.attributes.new("custom_normal", "FLOAT_VECTOR", domain)
    tilted = np.array([0.0, 0.6, 0.8])
    count = {"CORNER": len(me.loops), "POINT": len(me.vertices), "FACE": len(me.polygons)}[domain]
    normals.data.foreach_set("vector", np.tile(tilted, count).astype(np.float32))
    me.update()
    corners = count
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    values = mc.attribute_array(obj.data.attributes["custom_normal"])
    assert len(values) > corners
    assert np.allclose(values[corners:], tilted, atol=1e-5)  # (not the zero vector: no normal at all)


def test_shape_keys_get_the_patch_in_object_mode_too(addon) -> None:
    # fill_object in Object Mode (scripts, the batch runner): the basis is filled
    obj = mc.sphere_with_cap_hole()
    obj.shape_key_add(name="Basis")
    up = obj.shape_key_add(name="Up")
    for point in up.data:
        point.co = point.co * 1.5
    n, old_faces = len(obj.data.vertices), len(obj.data.polygons)
    obj.data.polygons.foreach_set("select", np.ones(old_faces, dtype=bool))  # all selected before

    result = addon.eafm_addon.bridge.fill_object(obj)

    assert result.filled == 1
    selected = np.zeros(len(obj.data.polygons), dtype=bool)
    obj.data.polygons.foreach_get("select", selected)
    assert np.array_equal(selected, np.arange(len(selected)) >= old_faces)  # the patch only
    keys = obj.data.shape_keys.key_blocks
    basis = np.linalg.norm(np.array([p.co[:] for p in keys["Basis"].data])[n:], axis=1)
    lifted = np.linalg.norm(np.array([p.co[:] for p in keys["Up"].data])[n:], axis=1)
    assert len(basis) > 0 and np.abs(basis - 1.0).max() < 0.01 and np.abs(lifted - 1.5).max() < 0.1


@pytest.mark.parametrize("mode", ["OBJECT", "EDIT"])
def test_custom_split_normals_of_old_corners_keep_their_directions(addon, mode: str) -> None:
    # encoded custom normals are relative to each corner's fan, which the patch widens at the
    # rim; set back after the write (in Edit Mode the operator leaves it for a moment)
    obj = mc.sphere_with_cap_hole()
    me = obj.data
    me.normals_split_custom_set([(0.0, 0.0, 1.0)] * len(me.loops))
    corners, n = len(me.loops), len(me.vertices)
    before = np.array([c.vector[:] for c in me.corner_normals])

    if mode == "EDIT":
        mc.set_edit_mode(obj)
        assert fill() == {"FINISHED"}
        mc.object_mode()
    else:
        assert addon.eafm_addon.bridge.fill_object(obj).filled == 1

    me = obj.data
    after = np.array([c.vector[:] for c in me.corner_normals])
    assert len(after) > corners
    assert np.abs(after[:corners] - before).max() < 1e-3  # (the encoding's precision)
    # the new corners at rim vertices meet them without a seam: the old normal there (+Z)
    at_rim = np.array([c.vertex_index < n for c in me.loops])[corners:]
    assert at_rim.any() and np.abs(after[corners:][at_rim] - [0.0, 0.0, 1.0]).max() < 1e-3
    assert np.all(np.abs(np.linalg.norm(after[corners:], axis=1) - 1.0) < 1e-3)


def test_new_vertices_get_vertex_group_weights_from_the_rim(addon) -> None:
    # a weight that grows along x ("Right") and a group the rim is not in ("Far")
    obj = mc.sphere_with_cap_hole()
    right, far = obj.vertex_groups.new(name="Right"), obj.vertex_groups.new(name="Far")
    co = np.array([v.co[:] for v in obj.data.vertices])
    for i, (x, _, z) in enumerate(co.tolist()):
        right.add([i], 0.5 + 0.5 * x, "REPLACE")
        if z < -0.5:
            far.add([i], 1.0, "REPLACE")
    n = len(co)
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    verts = obj.data.vertices
    assert len(verts) > n
    for v in list(verts)[n:]:
        weights = {obj.vertex_groups[g.group].name: g.weight for g in v.groups}
        assert "Far" not in weights
        assert weights["Right"] == pytest.approx(0.5 + 0.5 * v.co.x, abs=0.05)
    for i in (0, n // 2):  # the old vertices keep theirs
        assert right.weight(i) == pytest.approx(0.5 + 0.5 * co[i, 0], abs=1e-6)


def test_one_undo_step_removes_the_whole_fill(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)
    bpy.ops.ed.undo_push(message="before the fill")
    # Python calls of operators push no undo step unless asked to (the second argument).
    assert bpy.ops.mesh.eafm_fill_holes("EXEC_DEFAULT", True) == {"FINISHED"}
    obj.update_from_editmode()
    assert len(obj.data.polygons) > snap.counts["FACE"]

    bpy.ops.ed.undo()

    obj = bpy.context.active_object
    mc.object_mode()
    restored = mc.assert_originals_untouched(snap, obj)
    assert restored.counts == snap.counts
    assert "eafm_patch" not in obj.data.attributes
    assert mc.boundary_edges(mc.mesh_arrays(obj).faces)


# --- the plain function --------------------------------------------------------------------------


def test_fill_object_works_in_object_mode(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    for seq in (obj.data.vertices, obj.data.edges, obj.data.polygons):  # all selected before
        seq.foreach_set("select", np.ones(len(seq), dtype=bool))
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    meshes = len(bpy.data.meshes)
    calls = []
    core = addon.core

    result = addon.eafm_addon.bridge.fill_object(
        obj, core.FillOptions(fairing="harmonic"), progress=lambda done, total: calls.append((done, total))
    )

    assert obj.mode == "OBJECT"
    assert len(bpy.data.meshes) == meshes  # (no copy of the mesh left behind)
    assert isinstance(result, core.FillResult)
    assert (result.filled, result.skipped, result.failed) == (1, 0, 0)
    assert calls[-1] == (1, 1)
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    new = mc.assert_patch_sound(before, after)
    assert len(new) == len(result.triangles)
    assert len(after.vertices) == len(before.vertices) + len(result.vertices)
    assert mc.boundary_edges(after.faces) == set()
    uv = mc.corner_uvs(obj)[len(obj.data.loops) - 3 * len(new):]
    assert np.isfinite(uv).all() and np.ptp(uv[:, 0]) > 0
    # selected afterwards: the patch and its vertices only
    me = obj.data
    faces, verts = np.zeros(len(me.polygons), dtype=bool), np.zeros(len(me.vertices), dtype=bool)
    me.polygons.foreach_get("select", faces)
    me.vertices.foreach_get("select", verts)
    assert np.array_equal(faces, np.arange(len(faces)) >= len(before.faces))
    patch_verts = {v for p in me.polygons[len(before.faces):] for v in p.vertices}
    assert set(np.flatnonzero(verts).tolist()) == patch_verts


def test_fill_object_selection_only_in_object_mode(addon) -> None:
    obj = mc.sphere_with_three_holes()
    before = mc.mesh_arrays(obj)
    rims = mc.boundary_edges(before.faces)
    top = {e for e in rims if before.vertices[list(e), 2].min() > 0.5}
    sel = np.zeros(len(obj.data.vertices), dtype=bool)
    sel[next(iter(top))[0]] = True
    obj.data.vertices.foreach_set("select", sel)

    result = addon.eafm_addon.bridge.fill_object(obj, selection_only=True)

    assert (result.filled, len(result.holes)) == (1, 1)
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == rims - top


@pytest.mark.parametrize("mode", ["VERT", "FACE"])
def test_after_a_fill_in_edit_mode_with_everything_selected_the_patch_alone_is(addon, mode: str) -> None:
    """Everything selected in Edit Mode: the write clears the selection through the vertices
    and a flush in vertex mode, then selects the patch; the select mode stays the user's."""
    obj = mc.grid_with_hole()
    bpy.context.tool_settings.mesh_select_mode = tuple(m == mode for m in ("VERT", "EDGE", "FACE"))
    mc.set_edit_mode(obj, select="SELECT")
    old_faces = len(obj.data.polygons)

    assert fill() == {"FINISHED"}

    assert bmesh.from_edit_mesh(obj.data).select_mode == {mode}
    mc.object_mode()
    me = obj.data
    faces, verts = np.zeros(len(me.polygons), dtype=bool), np.zeros(len(me.vertices), dtype=bool)
    me.polygons.foreach_get("select", faces)
    me.vertices.foreach_get("select", verts)
    assert len(faces) > old_faces
    assert np.array_equal(faces, np.arange(len(faces)) >= old_faces)
    assert set(np.flatnonzero(verts).tolist()) == {v for p in me.polygons[old_faces:] for v in p.vertices}


def test_fill_object_refuses_a_mesh_in_edit_mode_through_another_object(addon) -> None:
    """Object A in Object Mode, its mesh in Edit Mode through object B: bmesh could not write
    into it (a bare ValueError from to_mesh before); a clear refusal, the mesh as it was."""
    a = mc.sphere_with_cap_hole()
    b = bpy.data.objects.new("Twin", a.data)
    bpy.context.scene.collection.objects.link(b)
    mc.set_edit_mode(b)
    faces = len(a.data.polygons)

    with pytest.raises(addon.eafm_addon.bridge.FillError, match="in Edit Mode through another object"):
        addon.eafm_addon.bridge.fill_object(a)

    mc.object_mode()
    assert len(a.data.polygons) == faces


def test_fill_object_rejects_what_is_not_a_mesh(addon) -> None:
    bpy.ops.object.empty_add()
    with pytest.raises(addon.eafm_addon.bridge.FillError, match="not a mesh"):
        addon.eafm_addon.bridge.fill_object(bpy.context.active_object)


def test_fill_object_on_a_closed_mesh_returns_an_empty_report(addon) -> None:
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.active_object
    snap = mc.snapshot(obj)
    result = addon.eafm_addon.bridge.fill_object(obj)
    assert result.holes == [] and len(result.triangles) == 0
    assert mc.snapshot(obj).counts == snap.counts


def test_patch_is_marked_by_a_face_attribute(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    n_faces = len(obj.data.polygons)
    mc.set_edit_mode(obj)
    assert fill() == {"FINISHED"}
    mc.object_mode()
    attr = obj.data.attributes["eafm_patch"]
    assert attr.domain == "FACE"
    # Boolean where bmesh can write boolean layers (Blender 4.3+); an integer 0/1 on 4.2.
    expected = "BOOLEAN" if hasattr(bmesh.types.BMLayerAccessFace, "bool") else "INT"
    assert attr.data_type == expected
    marks = mc.attribute_array(attr).ravel().astype(bool)
    assert not marks[:n_faces].any() and marks[n_faces:].all()
    # A second fill keeps using the same attribute.
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    mc.delete_faces(bm, lambda c: c.z < -0.8)
    bm.to_mesh(obj.data)
    bm.free()
    before_second = mc.attribute_array(obj.data.attributes["eafm_patch"]).ravel().astype(bool)
    mc.set_edit_mode(obj)
    assert fill() == {"FINISHED"}
    mc.object_mode()
    marks = mc.attribute_array(obj.data.attributes["eafm_patch"]).ravel().astype(bool)
    assert [a.name for a in obj.data.attributes].count("eafm_patch") == 1
    assert np.array_equal(marks[: len(before_second)], before_second)
    assert len(marks) > len(before_second) and marks[len(before_second):].all()


@pytest.mark.parametrize("mode", ["OBJECT", "EDIT"])
def test_the_mesh_is_read_as_its_elements_show_it(addon, mode: str) -> None:
    """read_mesh takes the flags and corner vertices from the mesh's attribute arrays (in Edit
    Mode from a copy of the synced mesh): they must be what the elements say one by one, with
    some vertices, edges and faces hidden and selected, and a mesh of quads and a hexagon."""
    bridge = addon.eafm_addon.bridge
    obj = mc.grid_with_hole(segments=12)
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.dissolve_edges(bm, edges=[e for e in bm.faces[5].edges if not e.is_boundary][:1])
    bm.to_mesh(obj.data)
    bm.free()
    me = obj.data
    rng = np.random.default_rng(4)
    for seq in (me.vertices, me.edges, me.polygons):
        for prop in ("select", "hide"):
            flags = rng.random(len(seq)) < 0.3
            seq.foreach_set(prop, flags)
    me.update()
    if mode == "EDIT":
        bpy.context.view_layer.objects.active = obj
        bpy.ops.object.mode_set(mode="EDIT")  # (keeping the flags set above)
    meshes_before = len(bpy.data.meshes)

    got = bridge.read_mesh(obj)

    assert len(bpy.data.meshes) == meshes_before  # (the copy is gone again)
    me = obj.data
    if mode == "EDIT":
        obj.update_from_editmode()
    tris = me.loop_triangles
    expect_tris = np.array([t.vertices[:] for t in tris])
    assert any(len(p.vertices) > 4 for p in me.polygons)
    assert np.array_equal(got.triangles, expect_tris)
    assert np.array_equal(got.triangle_face, [t.polygon_index for t in tris])
    assert np.array_equal(got.triangle_corners, np.array([t.loops[:] for t in tris]))
    for field, seq, prop in (("vertex_hidden", me.vertices, "hide"), ("vertex_selected", me.vertices, "select"),
                             ("edge_selected", me.edges, "select"), ("face_hidden", me.polygons, "hide"),
                             ("face_selected", me.polygons, "select")):
        expect = np.array([getattr(x, prop) for x in seq])
        assert expect.any() and not expect.all(), field
        assert np.array_equal(getattr(got, field), expect), field


def test_loops_traced_near_the_boundary_are_the_mesh_s_loops(addon) -> None:
    """The bridge traces loops on the faces near the boundary only (fast on big scans), and
    the engine still gets the whole mesh, so the fill is the engine's own on the whole mesh."""
    bridge, core = addon.eafm_addon.bridge, addon.core
    obj = mc.import_obj("bunny10k_textured.obj")
    whole = bridge.read_mesh(obj)
    near = whole.near_boundary()
    assert len(near.triangles) < len(whole.triangles) / 2
    loops_whole, _ = bridge.choose_loops(whole, selection_only=False)
    loops_near, _ = bridge.choose_loops(near, selection_only=False)
    assert len(loops_near) == 5
    assert all(np.array_equal(a, b) for a, b in zip(loops_whole, loops_near, strict=True))
    expected = core.fill_holes(whole.vertices, whole.triangles)

    result = bridge.fill_object(obj)

    assert np.array_equal(result.triangles, expected.triangles)
    assert np.array_equal(result.vertices, expected.vertices)
    assert [h.status for h in result.holes] == [h.status for h in expected.holes]


def test_failed_holes_stay_selected_and_the_rest_is_filled(addon) -> None:
    """A hole with a zero-length rim edge (one rim vertex moved onto the next) fails; its rim
    stays selected, and the other hole is filled."""
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=10, y_segments=10, size=1.0)
    cell = 2.0 / 10
    mc.delete_faces(bm, lambda c: abs(c.x - 0.5) < cell * 1.01 and abs(c.y - 0.5) < cell * 1.01)
    mc.delete_faces(bm, lambda c: abs(c.x + 0.4) < cell * 1.01 and abs(c.y + 0.4) < cell * 1.01)
    bm.verts.ensure_lookup_table()
    corner = next(v for v in bm.verts if abs(v.co.x + 0.6) < 1e-6 and abs(v.co.y + 0.6) < 1e-6)
    corner.co = next(v.co.copy() for v in bm.verts if abs(v.co.x + 0.4) < 1e-6 and abs(v.co.y + 0.6) < 1e-6)
    obj = mc.link_object("Degenerate", bm)
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    rims = mc.boundary_edges(before.faces)
    bad_rim = {e for e in rims if np.abs(before.vertices[list(e), :2] + 0.4).max() < 0.25}
    assert len(bad_rim) == 8
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_originals_untouched(snap, obj)
    mc.assert_patch_sound(before, after)
    line = settings().last_summary
    # filled: the square hole; skipped: the outer border; failed: the hole with the zero-length edge
    assert line.startswith("1 filled, 1 skipped, 1 failed;"), line
    assert "failed: zero-length rim edge" in line
    assert bad_rim <= mc.boundary_edges(after.faces)
    assert bad_rim <= after.edge_selected_keys


def test_a_hole_with_faces_turned_over_at_its_rim_is_filled_and_they_are_left_as_they_were(addon) -> None:
    """Two faces at the rim wound against the rest (a messy scan's): the hole is one loop and
    is filled, the patch wound as the rest of the surface; the two keep their winding, and the
    summary says how to make them agree."""
    obj = mc.grid_with_hole("Turned")
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    rim_faces = [f for f in bm.faces if any(e.is_boundary and max(abs(e.verts[0].co.x), abs(e.verts[0].co.y)) < 0.5
                                            for e in f.edges)]  # (at the hole, not at the outer border)
    turned = [rim_faces[0].index, rim_faces[3].index]
    bmesh.ops.reverse_faces(bm, faces=[bm.faces[i] for i in turned])
    bm.to_mesh(obj.data)
    bm.free()
    cells = mc.mesh_arrays(obj)
    outer = {e for e in mc.boundary_edges(cells.faces) if np.abs(cells.vertices[list(e), :2]).max() > 0.99}
    assert len(mc.boundary_edges(cells.faces) - outer) == 8  # the hole's rim, as edges

    before, after, _ = filled_in_edit_mode(obj, sound=False)  # (the two turned faces' corners kept too)
    assert [after.faces[i] for i in turned] == [before.faces[i] for i in turned]
    assert mc.boundary_edges(after.faces) == outer
    new = after.faces[len(before.faces):]
    assert new and all(len(f) == 3 for f in new) and after.face_patch[len(before.faces):].all()
    # wound as the rest: with the two turned back, the whole mesh is wound alike
    mc.assert_manifold_and_consistent([f[::-1] if i in turned else f for i, f in enumerate(after.faces)])
    line = settings().last_summary
    assert line.startswith("1 filled, 1 skipped, 0 failed"), line
    assert "; 2 faces are wound against the rest of the mesh, left so" in line and "Recalculate" in line


def test_a_hole_in_a_region_turned_over_gets_a_patch_wound_as_that_region(addon) -> None:
    """The faces round the hole, a minority of the grid, are wound against the rest: the patch
    is wound as they are, so that every face it meets agrees with it along their edge."""
    obj = mc.grid_with_hole("TurnedRegion")
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    region = [f for f in bm.faces if np.abs(np.array(f.calc_center_median())[:2]).max() < 0.5]
    bmesh.ops.reverse_faces(bm, faces=region)
    turned = {f.index for f in region}
    bm.to_mesh(obj.data)
    bm.free()

    before, after, _ = filled_in_edit_mode(obj, sound=False)

    assert [after.faces[i] for i in sorted(turned)] == [before.faces[i] for i in sorted(turned)]
    new = after.faces[len(before.faces):]
    assert new
    # the region and the patch wound alike: turned back together, the whole mesh is
    mc.assert_manifold_and_consistent([f[::-1] if i in turned or i >= len(before.faces) else f
                                       for i, f in enumerate(after.faces)])
    line = settings().last_summary
    assert line.startswith("1 filled, 1 skipped, 0 failed"), line
    assert f"; {len(turned)} faces are wound against the rest of the mesh, left so" in line


def test_a_slit_that_a_shape_key_opens_is_not_zipped(addon) -> None:
    # merged, the twins would share one offset in the key, which would then drag the other side
    # along instead of opening the slit: the slit fails with the key's name, the mesh as it was
    v, f, pairs = slit_grid(4)
    obj = mc.object_from_arrays("Slit", v, f)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Open")
    for twin, _ in pairs:
        key.data[twin].co.y -= 0.02
    before = mc.mesh_arrays(obj)
    result = addon.eafm_addon.bridge.fill_object(obj, addon.core.FillOptions(), selection_only=False)
    [slit] = [h for h in result.holes if h.reason != addon.core.REASON_OUTER_BORDER]
    assert slit.status == addon.core.FAILED and "part in shape key 'Open'" in slit.reason and not slit.welds
    after = mc.mesh_arrays(obj)
    assert len(after.vertices) == len(before.vertices) and len(after.faces) == len(before.faces)
    assert np.allclose([key.data[t].co.y for t, _ in pairs], [v[t, 1] - 0.02 for t, _ in pairs])


def test_a_slit_split_along_edges_is_zipped(addon) -> None:
    """Edges split along a path (bmesh split_edges, as Rip or Edge Split leave them): the slit is
    zipped by merging the twins; nothing else changes."""
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=10, y_segments=10, size=1.0)
    slit = [e for e in bm.edges if all(abs(v.co.y + 0.4) < 1e-6 and abs(v.co.x) < 0.5 for v in e.verts)]
    assert len(slit) == 4
    bmesh.ops.split_edges(bm, edges=slit)
    obj = mc.link_object("Slit", bm)
    before = mc.mesh_arrays(obj)
    assert len(mc.boundary_edges(before.faces)) == 40 + 8
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    assert len(after.faces) == len(before.faces) and len(after.vertices) == len(before.vertices) - 3
    assert len(mc.boundary_edges(after.faces)) == 40  # (the grid's border alone)
    assert "merged 3 pinched vertex pairs" in settings().last_summary


@pytest.mark.parametrize(("weld", "mode"), [(True, "VERT"), (True, "EDGE"), (True, "FACE"), (False, "VERT")])
def test_a_pinched_vertex_split_in_two_is_merged_so_the_patch_is_watertight(addon, weld: bool, mode: str) -> None:
    """Two holes touching at a vertex that was split in two copies (one loop through both):
    filled as two holes; with Weld Pinches the copies are merged and no seam stays open. The
    selection afterwards is the patch, whatever the select mode."""
    n = 8
    v, f, vertex, copy = pinched_grid(n)
    # the first hole reaches round one old triangle (in grid cell units its centre is at
    # (4/3, 8/3)), which then has all three corners on the rim: the merge's selection flush would
    # select that old face
    centre = v[f].mean(axis=1)[:, :2] * n
    f = f[np.linalg.norm(centre - [[[5 / 3, 7 / 3]], [[5 / 3, 10 / 3]], [[4 / 3, 11 / 3]]], axis=2).min(axis=0) > 1e-6]
    ear = np.flatnonzero(np.linalg.norm(v[f].mean(axis=1)[:, :2] * n - [4 / 3, 8 / 3], axis=1) < 1e-6)
    obj = mc.object_from_arrays("Pinched", v, f)
    before = mc.mesh_arrays(obj)
    bpy.context.tool_settings.mesh_select_mode = tuple(m == mode for m in ("VERT", "EDGE", "FACE"))
    rim_vertices = {i for e in mc.boundary_edges(before.faces) for i in e}
    assert len(ear) == 1 and set(f[ear[0]].tolist()) <= rim_vertices
    mc.set_edit_mode(obj)

    assert fill(weld_pinches=weld) == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    new = mc.assert_patch_sound(before, after)
    # every original face is still there, with its corners where they were and its winding
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    open_edges = mc.boundary_edges(after.faces)
    line = settings().last_summary
    assert line.startswith("2 filled, 1 skipped"), line
    old_positions = {tuple(p) for p in before.vertices.tolist()}
    new_vertices = len({i for face in new for i in face if tuple(after.vertices[i].tolist()) not in old_positions})
    assert new_vertices > 0
    if weld:
        assert len(open_edges) == 4 * n  # the sheet's outer border, nothing else
        assert len(after.vertices) == len(before.vertices) - 1 + new_vertices
        assert "merged 1 pinched vertex pair" in line
        # the vertex after the merged copy moved up into its place
        np.testing.assert_array_equal(after.vertices[copy], before.vertices[copy + 1])
    else:
        assert len(open_edges) == 4 * n + 4  # a zero-width seam on each side of the point
        assert np.array_equal(after.vertices[: len(before.vertices)], before.vertices)
        assert "merged" not in line



def test_a_face_turned_over_at_a_pinched_vertex_s_copy_does_not_stop_the_fill(addon) -> None:
    """The rim steps across the pinch's two copies there, and the face it steps along is turned
    over: its rim edge is found the other way round too (before, the write-back raised "core
    returned a loop that is not along boundary half-edges" and nothing was filled)."""
    v, f, vertex, copy = pinched_grid(8)
    at_copy = [i for i, face in enumerate(f.tolist()) if copy in face and i % 2 == 0]
    f = f.copy()
    f[at_copy] = f[at_copy][:, ::-1]
    obj = mc.object_from_arrays("PinchedTurned", v, f)
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    # every original face is still there, with its corners where they were and its winding (the
    # merged copy's vertex is gone, the ones after it moved up)
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    line = settings().last_summary
    assert line.startswith("2 filled, 1 skipped, 0 failed"), line
    assert "merged 1 pinched vertex pair" in line
    assert len(mc.boundary_edges(after.faces)) == 4 * 8  # the sheet's outer border, nothing else


def test_a_pinch_whose_two_copies_lie_apart_is_closed_without_moving_them(addon) -> None:
    """The pinched sheet with the copy nudged off its vertex (2 % of an edge): two holes, each
    patch with the sliver that closes its side of the gap, so only the sheet's border stays
    open; no vertex is merged or moved."""
    n = 8
    v, f, vertex, copy = pinched_grid(n)
    v[copy] += np.array([0.6, -0.8, 0.0]) * 0.02 / n
    obj = mc.object_from_arrays("NearPinch", v, f)
    before, after, _ = filled_in_edit_mode(obj)
    assert len(mc.boundary_edges(after.faces)) == 4 * n
    assert np.array_equal(after.vertices[: len(before.vertices)], before.vertices)
    assert sum(1 for face in after.faces[len(before.faces):] if {vertex, copy} <= set(face)) == 2
    line = settings().last_summary
    assert line.startswith("2 filled, 1 skipped") and "merged" not in line, line


@pytest.mark.parametrize("seam", [1, 3])
def test_an_unmerged_seam_running_out_of_a_hole_is_zipped_and_the_hole_closed(addon, seam: int) -> None:
    # (a scan exported in patches: before, the hole failed for its coincident rim points)
    v, f, pairs = seamed_grid(seam)
    obj = mc.object_from_arrays("Seamed", v, f)
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    for _, original in pairs:  # (each twin merged into its original)
        assert np.sum(np.all(after.vertices == before.vertices[original], axis=1)) == 1
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    assert len(mc.boundary_edges(after.faces)) == 48  # (the grid's border alone: the seam and the hole closed)
    line = settings().last_summary
    assert line.startswith("1 filled") and f"merged {seam} pinched vertex pair" in line, line


@pytest.mark.parametrize("mode", ["EDIT", "OBJECT"])
def test_a_slit_is_zipped_without_a_patch(addon, mode: str) -> None:
    # a grid cut along a path (both tips shared), as an edge split or Rip leaves it: before, the
    # loop failed for its coincident rim points; now its twins are merged and nothing else added
    v, f, pairs = slit_grid(4)
    obj = mc.object_from_arrays("Slit", v, f)
    before = mc.mesh_arrays(obj)
    if mode == "EDIT":
        mc.set_edit_mode(obj)
        assert fill() == {"FINISHED"}
        line = settings().last_summary
        assert line.startswith("1 filled") and "+0 triangles" in line and f"merged {len(pairs)} pinched" in line, line
        mc.object_mode()
    else:
        result = addon.eafm_addon.bridge.fill_object(obj, addon.core.FillOptions(), selection_only=False)
        assert result is not None and result.filled == 1 and len(result.welds) == len(pairs)
    after = mc.mesh_arrays(obj)
    assert len(after.vertices) == len(before.vertices) - len(pairs) and len(after.faces) == len(before.faces)
    for _, original in pairs:  # (each twin merged into its original, which stays where it was)
        assert np.sum(np.all(after.vertices == before.vertices[original], axis=1)) == 1
    assert len(mc.boundary_edges(after.faces)) == 32  # (the grid's border alone)


@pytest.mark.parametrize("join", [True, False])
def test_an_island_inside_a_hole_is_joined_by_the_patch(addon, join: bool) -> None:
    """An annular hole in a curved sheet, with the disk in its middle a separate piece: with
    Join Islands the patch fills the band and joins the island; off, it passes the island by."""
    v, f = grid(16, 16, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    f = remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.25) < 0.1)
    obj = mc.object_from_arrays("Island", v, f)
    before = mc.mesh_arrays(obj)
    island_rim = {e for e in mc.boundary_edges(before.faces)
                  if np.hypot(*(before.vertices[list(e), :2] - 0.5).T).max() < 0.2}
    assert island_rim
    mc.set_edit_mode(obj)

    assert fill(join_islands=join) == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    assert np.array_equal(after.vertices[: len(before.vertices)], before.vertices)
    open_edges = mc.boundary_edges(after.faces)
    line = settings().last_summary
    if join:
        assert line.startswith("2 filled, 1 skipped"), line  # the hole and the island's border
        assert len(open_edges) == 4 * 16  # the sheet's outer border, nothing else
    else:
        assert line.startswith("1 filled, 2 skipped"), line
        assert island_rim <= open_edges and len(open_edges) == 4 * 16 + len(island_rim)

def test_an_island_inside_a_selected_hole_is_joined_though_its_border_is_not_selected(addon) -> None:
    """One edge of the hole's outer rim selected: the island inside is joined all the same
    (before, its border was not handed to the engine, and the patch, laid over the island,
    failed for cutting through it)."""
    v, f = grid(16, 16, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    f = remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.25) < 0.1)
    obj = mc.object_from_arrays("IslandSelected", v, f)
    before = mc.mesh_arrays(obj)
    rim = [e for e in mc.boundary_edges(before.faces)
           if 0.3 < np.hypot(*(before.vertices[list(e), :2] - 0.5).T).min() < 0.45]
    assert rim
    mc.set_edit_mode(obj)
    mc.select_edge(obj, *sorted(rim[0]))

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert np.array_equal(after.vertices[: len(before.vertices)], before.vertices)
    line = settings().last_summary
    assert line.startswith("2 filled, 0 skipped, 0 failed"), line  # the hole and the island's border
    assert len(mc.boundary_edges(after.faces)) == 4 * 16  # the sheet's outer border, nothing else


def test_an_unmerged_seam_into_an_island_is_zipped_when_the_island_is_joined(addon) -> None:
    """One edge of the hole's rim selected, the island inside with a slit (3 twin vertex pairs)
    running in from its border: the island is joined and its twins merged, so the sheet's
    outer border alone stays open (before, the slit stayed open and no report said so)."""
    v, f = island_with_a_slit()
    obj = mc.object_from_arrays("IslandSlit", v, f)
    before, after = filled_from_one_rim_edge(addon, obj, 48)
    for original in (7 * 21 + 10, 8 * 21 + 10, 9 * 21 + 10):  # (each twin merged into its original)
        assert np.sum(np.all(after.vertices == before.vertices[original], axis=1)) == 1
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    assert len(mc.boundary_edges(after.faces)) == 80  # the sheet's outer border, nothing else
    line = settings().last_summary
    assert line.startswith("2 filled, 0 skipped, 0 failed") and "merged 3 pinched vertex pair" in line, line


def test_a_hidden_island_inside_a_selected_hole_is_not_joined(addon) -> None:
    """The island's faces hidden: the engine is not given its border, so the patch does not
    use its vertices (before, the engine found the border itself and joined it), nor is it laid
    over the island: the hole fails, saying why."""
    v, f = grid(16, 16, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    f = remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.25) < 0.1)
    obj = mc.object_from_arrays("IslandHidden", v, f)
    before = mc.mesh_arrays(obj)
    island = {i for face in before.faces for i in face
              if np.hypot(*(before.vertices[list(face), :2].mean(axis=0) - 0.5)) < 0.15}
    rim = [e for e in mc.boundary_edges(before.faces)
           if 0.3 < np.hypot(*(before.vertices[list(e), :2] - 0.5).T).min() < 0.45]
    mc.set_edit_mode(obj)
    bm = bmesh.from_edit_mesh(obj.data)
    for face in bm.faces:
        if all(vert.index in island for vert in face.verts):
            face.hide_set(True)
    bmesh.update_edit_mesh(obj.data)
    mc.select_edge(obj, *sorted(rim[0]))

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    assert len(after.faces) == len(before.faces)
    line = settings().last_summary
    assert line.startswith("0 filled, 0 skipped, 1 failed"), line
    assert "may not be joined (in Blender: it has hidden faces" in line


def test_two_islands_inside_one_hole_are_both_joined(addon) -> None:
    """An oblong hole round two disks, each a separate piece: one patch joins both."""
    v, f = grid(24, 12, height=lambda x, y: 0.15 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    c = v[f].mean(axis=1)
    near = np.minimum(np.hypot(c[:, 0] - 0.3, c[:, 1] - 0.5), np.hypot(c[:, 0] - 0.7, c[:, 1] - 0.5))
    f = f[~((near > 0.11) & (np.abs(c[:, 0] - 0.5) < 0.38) & (np.abs(c[:, 1] - 0.5) < 0.28))]
    obj = mc.object_from_arrays("Islands", v, f)
    before = mc.mesh_arrays(obj)
    assert len(mc.boundary_edges(before.faces)) > 2 * (24 + 12)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert mc.face_positions(before) <= mc.face_positions(after, after.faces[: len(before.faces)])
    line = settings().last_summary
    assert line.startswith("3 filled, 1 skipped"), line  # the hole and the two islands' borders
    assert len(mc.boundary_edges(after.faces)) == 2 * (24 + 12)  # the sheet's outer border, nothing else


def test_the_summary_counts_merged_pairs_per_object(addon) -> None:
    core, bridge = addon.core, addon.eafm_addon.bridge

    def result() -> object:  # one filled hole that merged vertex 5 into 3 (numbers are per object)
        hole = core.HoleReport(index=0, status=core.FILLED, reason="", boundary_edges=6, loop=[],
                               triangles=4, min_angle_deg=30.0, mean_skewness=0.2, max_skewness=0.2,
                               skewed_share=0.0, welds=[[5, 3]])
        return core.FillResult(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64),
                               np.zeros(0, dtype=np.int64), [hole])

    assert "merged 2 pinched vertex pairs" in bridge.summarize([result(), result()])
    assert "merged 1 pinched vertex pair;" in bridge.summarize([result()]) + ";"


def test_the_scene_settings_apply_unless_the_caller_sets_an_option(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    mc.set_edit_mode(obj)
    settings().max_hole_edges = 10  # the cap has 32 rim edges

    assert fill() == {"FINISHED"}
    assert settings().last_summary.startswith("0 filled, 1 skipped")

    assert fill(max_hole_edges=0) == {"FINISHED"}
    assert settings().last_summary.startswith("1 filled")
    assert settings().max_hole_edges == 0  # written back: the sidebar shows what was used
    mc.object_mode()
    assert mc.boundary_edges(mc.mesh_arrays(obj).faces) == set()


def test_a_user_error_is_reported_and_leaves_the_mesh_alone(addon) -> None:
    """A float face attribute named eafm_patch: a clear ERROR report, CANCELLED, nothing changed."""
    obj = mc.sphere_with_cap_hole()
    obj.data.attributes.new("eafm_patch", "FLOAT", "FACE")
    snap = mc.snapshot(obj)
    mc.set_edit_mode(obj)

    # An operator's ERROR report reaches a Python caller as a RuntimeError with the message.
    with pytest.raises(RuntimeError, match="attribute .eafm_patch. that is not a boolean face attribute") as err:
        fill()
    assert "Traceback" not in str(err.value)

    mc.object_mode()
    after = mc.assert_originals_untouched(snap, obj)
    assert after.counts == snap.counts


@pytest.mark.parametrize("domain", ["POINT", "FACE"])
def test_a_matrix_attribute_is_refused_before_blender_would_crash(addon, domain: str) -> None:
    # (with a 4x4 matrix attribute on points, bmesh crashes adding a vertex; on faces, adding a
    # face next to another face attribute: the process ended with status -11 before this check)
    obj = mc.sphere_with_cap_hole()
    obj.data.attributes.new("xform", "FLOAT4X4", domain)
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)
    with pytest.raises(RuntimeError, match=f"4x4 matrix attribute \\('xform' on {domain.lower()}s\\)"):
        fill()
    mc.object_mode()
    after = mc.mesh_arrays(obj)
    assert np.array_equal(after.vertices, before.vertices) and len(after.faces) == len(before.faces)
    assert mc.boundary_edges(after.faces) == mc.boundary_edges(before.faces)


def test_an_unusable_object_among_several_stops_the_fill_before_any_change(addon) -> None:
    good = mc.sphere_with_cap_hole("Good")
    bad = mc.sphere_with_cap_hole("Bad")
    bad.data.attributes.new("eafm_patch", "FLOAT", "FACE")
    snaps = {o.name: mc.snapshot(o) for o in (good, bad)}
    for o in (good, bad):
        o.select_set(True)
    bpy.context.view_layer.objects.active = good
    bpy.ops.object.mode_set(mode="EDIT")

    with pytest.raises(RuntimeError, match="not a boolean face attribute"):
        fill()

    bpy.ops.object.mode_set(mode="OBJECT")
    for o in (good, bad):
        assert mc.assert_originals_untouched(snaps[o.name], o).counts == snaps[o.name].counts


def test_a_100k_face_scan_with_100_holes_in_one_operator_call_with_progress(addon, monkeypatch) -> None:
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=230, v_segments=226, radius=1.0)
    bmesh.ops.triangulate(bm, faces=bm.faces[:])
    # 100 small holes at points spread evenly over the sphere, away from the poles
    k = np.arange(100) + 0.5
    z = 0.9 * (1.0 - 2.0 * k / 100)
    phi = np.pi * (1.0 + 5.0**0.5) * k
    centres = np.stack([np.sqrt(1.0 - z * z) * np.cos(phi), np.sqrt(1.0 - z * z) * np.sin(phi), z], axis=1)
    doomed = [f for f in bm.faces if np.min(np.linalg.norm(centres - np.array(f.calc_center_median()), axis=1)) < 0.02]
    bmesh.ops.delete(bm, geom=doomed, context="FACES_ONLY")
    obj = mc.link_object("Scan", bm)
    assert len(obj.data.polygons) >= 100_000
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    assert len(mc.connected_face_sets([list(f) for f in before.faces])) == 1
    calls: list[tuple[int, int]] = []
    compute_fill = addon.eafm_addon.bridge.compute_fill

    def watched(prepared, options=None, progress=None, cancel=None):
        def report(done: int, total: int) -> None:
            calls.append((done, total))
            progress(done, total)
        return compute_fill(prepared, options, report, cancel)

    monkeypatch.setattr(addon.eafm_addon.bridge, "compute_fill", watched)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    holes = calls[-1][1]  # a blob of deleted faces may leave more than one hole
    assert holes >= 100
    assert calls == [(n, holes) for n in range(1, holes + 1)], "progress after each hole"
    mc.assert_originals_untouched(snap, obj)
    after = mc.mesh_arrays(obj)
    mc.assert_patch_sound(before, after)
    assert mc.boundary_edges(after.faces) == set()
    assert settings().last_summary.startswith(f"{holes} filled")


# --- the fill in a worker thread (the operator's interactive run) -------------------------------


def _big_hole_grid(name: str = "Big"):
    """A 140 x 140 grid with a round hole of about 270 rim edges: a fill of a few tenths of a second."""
    v, f = grid(140, 140)
    return mc.object_from_arrays(name, v, remove_faces(v, f, lambda x, y, z: (x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.3**2))


def test_a_fill_job_gives_the_same_patch_as_the_direct_fill(addon) -> None:
    bridge = addon.eafm_addon.bridge
    direct, threaded = _big_hole_grid("Direct"), _big_hole_grid("Threaded")
    before = mc.mesh_arrays(threaded)
    snap = mc.snapshot(threaded)
    bridge.fill_object(direct)
    job = bridge.FillJob([bridge.prepare_fill(threaded)]).start()
    assert job.wait(120.0)
    assert job.holes_done == job.holes_total == 2  # (the grid's border is a loop too, left open)
    runs = job.finish()
    assert runs is not None and runs[0].result.filled == 1
    mc.assert_originals_untouched(snap, threaded)
    after = mc.assert_patch_sound(before, mc.mesh_arrays(threaded))
    assert len(after) > 1000
    np.testing.assert_array_equal(mc.mesh_arrays(threaded).vertices, mc.mesh_arrays(direct).vertices)


def test_a_cancelled_fill_job_writes_nothing(addon) -> None:
    bridge = addon.eafm_addon.bridge
    obj = _big_hole_grid()
    snap = mc.snapshot(obj)
    job = bridge.FillJob([bridge.prepare_fill(obj)])
    job.cancel()  # before it starts: the engine stops at its first check
    job.start()
    assert job.wait(120.0)
    assert job.finish() is None
    mid = _big_hole_grid("Mid")
    mid_snap = mc.snapshot(mid)
    job = bridge.FillJob([bridge.prepare_fill(mid)]).start()
    assert not job.wait(0.05)  # (the big hole takes about half a second)
    job.cancel()
    assert job.wait(120.0)
    assert job.holes_done < job.holes_total  # it stopped inside the big hole
    assert job.finish() is None
    for o, s in ((obj, snap), (mid, mid_snap)):
        after = mc.assert_originals_untouched(s, o)
        assert after.counts == s.counts


def test_an_error_in_the_worker_is_raised_by_finish_and_nothing_is_written(addon, monkeypatch) -> None:
    bridge = addon.eafm_addon.bridge
    obj = mc.sphere_with_cap_hole()
    snap = mc.snapshot(obj)

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug in the engine")

    monkeypatch.setattr(bridge.core, "fill_holes", broken)
    job = bridge.FillJob([bridge.prepare_fill(obj)]).start()
    assert job.wait(60.0)
    with pytest.raises(ZeroDivisionError, match="a bug in the engine"):
        job.finish()
    assert mc.assert_originals_untouched(snap, obj).counts == snap.counts


def test_invoking_the_operator_without_a_window_fills_at_once(addon) -> None:
    obj = mc.sphere_with_cap_hole()
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)

    assert bpy.ops.mesh.eafm_fill_holes("INVOKE_DEFAULT") == {"FINISHED"}

    mc.object_mode()
    mc.assert_patch_sound(before, mc.mesh_arrays(obj))
    assert settings().last_summary.startswith("1 filled")


def test_a_fill_job_counts_the_engine_s_holes_and_refuses_to_finish_early(addon) -> None:
    """A rim pinched at a split vertex is one loop that the engine fills as two holes: the job
    counts the engine's holes, so its progress ends at exactly 1."""
    bridge = addon.eafm_addon.bridge
    v, f, _, _ = pinched_grid(8)
    obj = mc.object_from_arrays("Pinched", v, f)
    prepared = bridge.prepare_fill(obj)
    job = bridge.FillJob([prepared])
    assert not job.done
    with pytest.raises(RuntimeError, match="before the fill has run to its end"):
        job.finish()
    job.start()
    assert job.wait(60.0)
    assert job.holes_total == len(prepared.loops) + 1  # (the pinched loop in two)
    assert job.holes_done == job.holes_total and job.progress == 1.0
    runs = job.finish()
    assert runs is not None and runs[0].result.filled == 2


def test_a_fill_job_writes_nothing_into_a_mesh_edited_meanwhile(addon) -> None:
    bridge = addon.eafm_addon.bridge
    first, second = mc.sphere_with_cap_hole("First"), mc.sphere_with_cap_hole("Second")
    job = bridge.FillJob([bridge.prepare_fill(first), bridge.prepare_fill(second)]).start()
    assert job.wait(60.0)
    second.data.vertices[0].co.z += 0.01  # same counts, one vertex moved
    snaps = {o.name: mc.snapshot(o) for o in (first, second)}
    with pytest.raises(bridge.FillError, match="'Second' changed while its holes were being filled; nothing was written"):
        job.finish()
    for o in (first, second):  # the check comes before any write: the first object too is as it was
        assert mc.assert_originals_untouched(snaps[o.name], o).counts == snaps[o.name].counts


def test_a_loop_on_a_mirror_modifiers_plane_is_left_open_as_its_seam(addon) -> None:
    # the half of a sphere at x >= 0 with a small hole in its side, mirrored across x = 0
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.x < 0.0) > 0
    assert mc.delete_faces(bm, lambda c: c.x > 0.9) > 0
    obj = mc.link_object("Half", bm)
    mirror = obj.modifiers.new("Mirror", "MIRROR")
    mirror.use_clip = True
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    seam = {e for e in mc.boundary_edges(before.faces) if max(abs(before.vertices[list(e), 0])) < 1e-6}
    assert seam and len(seam) < len(mc.boundary_edges(before.faces))
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    after = mc.mesh_arrays(obj)
    assert mc.boundary_edges(after.faces) == seam  # the side hole closed, the seam open
    assert "on a Mirror modifier's plane left open" in settings().last_summary
    mirror.show_viewport = False  # a mirror switched off makes no seam
    mc.set_edit_mode(obj)
    assert fill() == {"FINISHED"}
    mc.object_mode()
    assert mc.boundary_edges(mc.mesh_arrays(obj).faces) == set()


def test_a_hole_opening_onto_a_mirror_modifiers_plane_is_filled_up_to_it(addon) -> None:
    # the half sphere without its top: the hole and the seam make one loop. Its patch stops at the
    # plane, where the mirror joins it to its image: the mirrored sphere is closed. (Filled as one
    # loop, the patch would cap the seam's stretch too and cross the plane; the mirror then gave
    # edges with four faces.)
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.x < 0.0) > 0
    assert mc.delete_faces(bm, lambda c: c.z > 0.8) > 0
    obj = mc.link_object("Half", bm)
    obj.modifiers.new("Mirror", "MIRROR")
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}
    assert settings().last_summary.startswith("1 filled, 0 skipped, 0 failed")

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    after = mc.mesh_arrays(obj)
    new = after.vertices[len(before.vertices):]
    assert len(new) and new[:, 0].min() >= -1e-6 and new[:, 2].max() > 0.95  # (on the mesh's side, up to the pole)
    assert set(mc.evaluated_edge_faces(obj).values()) == {2}  # (closed, no edge with more faces)


def test_an_island_inside_a_selected_hole_is_joined_with_a_mirror_modifier_too(addon) -> None:
    """One rim edge of a hole off the mirror's plane selected, an island inside it: the island is
    joined as without the modifier (before: the patch, laid over the island, failed for cutting
    through it)."""
    v, f = grid(20, 20)
    f = remove_faces(v, f, lambda x, y, z: (np.abs(x - 0.6) < 0.25) & (np.abs(y - 0.5) < 0.3)
                     & ~((np.abs(x - 0.6) < 0.06) & (np.abs(y - 0.5) < 0.06)))
    obj = mc.object_from_arrays("IslandMirrored", v, f)
    obj.modifiers.new("Mirror", "MIRROR")
    before, after = filled_from_one_rim_edge(addon, obj, 44)
    mc.assert_patch_sound(before, after)
    assert settings().last_summary.startswith("2 filled, 0 skipped, 0 failed"), settings().last_summary
    assert len(mc.boundary_edges(after.faces)) == 80  # the sheet's outer border (its seam on the plane), nothing else


def test_a_quarter_model_mirrored_on_two_axes_gets_the_holes_on_both_seams_filled(addon) -> None:
    # a quarter sphere (x >= 0, y >= 0), Mirror on X and Y, a hole on each seam: both are
    # stretches of the one seam loop. Each is filled up to its own plane, and the mirrored sphere
    # is closed (before, the loop failed: "opens onto more than one mirror plane")
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.x < 0.0 or c.y < 0.0) > 0
    assert mc.delete_faces(bm, lambda c: (c.x < 0.3 and c.y > 0.5 and abs(c.z) < 0.3)
                           or (c.y < 0.3 and c.x > 0.5 and abs(c.z) < 0.3)) > 0
    obj = mc.link_object("Quarter", bm)
    mod = obj.modifiers.new("Mirror", "MIRROR")
    mod.use_axis = (True, True, False)
    before, snap = mc.mesh_arrays(obj), mc.snapshot(obj)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}
    assert settings().last_summary.startswith("1 filled, 0 skipped, 0 failed"), settings().last_summary

    mc.object_mode()
    mc.assert_originals_untouched(snap, obj)
    after = mc.mesh_arrays(obj)
    new = after.vertices[len(before.vertices):]
    assert len(new) and new[:, 0].min() >= -1e-6 and new[:, 1].min() >= -1e-6
    assert (new[:, 0] < 1e-6).any() and (new[:, 1] < 1e-6).any()  # (new vertices on both planes)
    assert set(mc.evaluated_edge_faces(obj).values()) == {2}  # (closed, no edge with more faces)


def test_a_mirror_that_bisects_the_mesh_lets_a_hole_across_its_plane_be_filled(addon) -> None:
    # a whole sphere with Mirror X and Bisect X (the modifier cuts at the plane and mirrors the
    # kept half): a cap hole across x = 0 is filled as the mesh has it (before, it failed: 'the
    # patch would reach across a mirror plane'), and the evaluated mesh is closed
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.z > 0.75) > 0
    obj = mc.link_object("Whole", bm)
    mirror = obj.modifiers.new("Mirror", "MIRROR")
    mirror.use_bisect_axis = (True, False, False)
    mc.set_edit_mode(obj)

    assert fill() == {"FINISHED"}
    assert settings().last_summary.startswith("1 filled, 0 skipped, 0 failed"), settings().last_summary

    mc.object_mode()
    assert set(mc.evaluated_edge_faces(obj).values()) == {2}


def test_a_bisecting_mirror_keeps_its_seam_when_the_seam_is_only_nudged_across(addon) -> None:
    # a half sphere whose seam has three vertices 0.002 across the plane (what Bisect is often
    # switched on to trim): the plane stays a plane, so the seam is never capped as a hole (the
    # review's probe: without BISECT_ACROSS, a wall of about 200 triangles on the centre line)
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.x < 0.0) > 0
    bmesh.ops.delete(bm, geom=[v for v in bm.verts if not v.link_faces], context="VERTS")
    seam = [v for v in bm.verts if abs(v.co.x) < 1e-6 and abs(v.co.z) < 0.9]
    for v in seam[:3]:
        v.co.x = -0.002
    obj = mc.link_object("Half", bm)
    mirror = obj.modifiers.new("Mirror", "MIRROR")
    mirror.use_bisect_axis = (True, False, False)
    before = mc.mesh_arrays(obj)
    mc.set_edit_mode(obj)

    fill()

    mc.object_mode()
    assert len(mc.mesh_arrays(obj).faces) == len(before.faces)


def test_a_selection_on_one_hole_on_a_mirror_seam_fills_that_hole_alone(addon) -> None:
    # the half sphere open at both poles, mirrored: the seam and both holes are one loop; one
    # selected rim edge of the top hole fills the top alone (before, both)
    bm = mc.uv_sphere_bmesh()
    assert mc.delete_faces(bm, lambda c: c.x < 0.0) > 0
    assert mc.delete_faces(bm, lambda c: abs(c.z) > 0.8) > 0
    obj = mc.link_object("Half", bm)
    obj.modifiers.new("Mirror", "MIRROR")
    before = mc.mesh_arrays(obj)
    top = [e for e in mc.boundary_edges(before.faces)
           if before.vertices[list(e), 2].min() > 0.7 and before.vertices[list(e), 0].min() > 1e-4]
    mc.set_edit_mode(obj)
    mc.select_edge(obj, *top[0])

    assert fill() == {"FINISHED"}

    mc.object_mode()
    after = mc.mesh_arrays(obj)
    new = after.vertices[len(before.vertices):]
    assert len(new) and new[:, 2].min() > 0.7  # (the top cap alone)
    bottom = {e for e in mc.boundary_edges(before.faces) if before.vertices[list(e), 2].max() < -0.7}
    assert bottom and bottom <= mc.boundary_edges(after.faces)


@pytest.mark.parametrize("mode", ["EDIT", "OBJECT"])
def test_hooks_and_vertex_parents_keep_their_vertices_when_a_pinch_is_welded(addon, mode: str) -> None:
    # the weld removes a vertex, so every old one after it moves up by one: a hook on the last
    # five and a child parented to the last must still hold the same points (leaving Edit Mode,
    # Blender renumbers them itself; in Object Mode the bridge does)
    v, f, _, _ = pinched_grid(8)
    obj = mc.object_from_arrays("Pinched", v, f)
    n = len(obj.data.vertices)
    target = bpy.data.objects.new("Target", None)
    bpy.context.scene.collection.objects.link(target)
    hook = obj.modifiers.new("Hook", "HOOK")
    hook.object = target
    hook.vertex_indices_set(list(range(n - 5, n)))
    child = bpy.data.objects.new("Child", None)
    bpy.context.scene.collection.objects.link(child)
    child.parent, child.parent_type = obj, "VERTEX_3"
    child.parent_vertices = (n - 1, n - 2, 0)
    co = np.array([p.co[:] for p in obj.data.vertices])
    hooked, parents = co[n - 5:], co[[n - 1, n - 2, 0]]

    if mode == "EDIT":
        mc.set_edit_mode(obj)
        assert fill() == {"FINISHED"}
        mc.object_mode()
        assert "merged 1 pinched vertex pair" in settings().last_summary
    else:
        assert len(addon.eafm_addon.bridge.fill_object(obj).welds) == 1

    co = np.array([p.co[:] for p in obj.data.vertices])
    assert np.allclose(co[list(hook.vertex_indices)], hooked)
    assert np.allclose(co[list(child.parent_vertices)], parents)


def test_the_mirror_plane_is_where_blenders_mirror_maps_a_point_onto_itself(addon) -> None:
    # an object scaled unevenly, mirrored across a rotated empty: the plane found must be the
    # one Blender's own modifier mirrors across (a point on it is its own mirror image)
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    on_plane = (-3.0 * s, c, 0.0)
    me = bpy.data.meshes.new("Tri")
    me.from_pydata([on_plane, (2.0, 0.0, 0.5), (2.0, 1.0, 0.5)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("Tri", me)
    bpy.context.scene.collection.objects.link(obj)
    obj.scale = (1.0, 3.0, 1.0)
    mirror_at = bpy.data.objects.new("MirrorAt", None)
    bpy.context.scene.collection.objects.link(mirror_at)
    mirror_at.rotation_euler = (0.0, 0.0, np.pi / 4)
    mirror = obj.modifiers.new("Mirror", "MIRROR")
    mirror.mirror_object, mirror.use_mirror_merge = mirror_at, False
    bpy.context.view_layer.update()
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).to_mesh()
    co = np.array([v.co[:] for v in evaluated.vertices])
    assert len(co) == 6 and np.allclose(co[0], co[3], atol=1e-5)  # (Blender's own test of it)

    planes = addon.eafm_addon.bridge.mirror_planes(obj, 3.0)

    assert addon.core.loops.plane_contact(np.array([on_plane]), planes) == "all"
    assert addon.core.loops.plane_contact(np.array([(2.0, 0.0, 0.5)]), planes) == ""
