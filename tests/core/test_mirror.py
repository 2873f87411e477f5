"""Holes that open onto a mirror plane (core.mirror): filled up to the plane, as the mirror needs."""

from __future__ import annotations

import re
from collections import Counter

import numpy as np
import pytest

import core
from core.mirror import REASON_CROSSES, REASON_SEAM, cut_at_plane

from .meshes import grid, pinched_grid, uv_sphere

X0 = (np.zeros(3), np.array([1.0, 0.0, 0.0]), 1e-6)


def half(v: np.ndarray, f: np.ndarray, keep_face) -> tuple[np.ndarray, np.ndarray]:
    """The faces whose vertices all have x >= 0 and whose centroid passes ``keep_face``, compacted."""
    v = v.copy()
    v[np.abs(v[:, 0]) < 1e-9, 0] = 0.0
    f = f[(v[f][:, :, 0] >= 0.0).all(axis=1)]
    f = f[keep_face(v[f].mean(axis=1))]
    used, inverse = np.unique(f, return_inverse=True)
    return v[used], inverse.reshape(-1, 3)


def half_sphere_with_cap_hole() -> tuple[np.ndarray, np.ndarray]:
    v, f = uv_sphere(16, 32)
    return half(v, f, lambda c: c[:, 2] < 0.8)


def mirror_across_x(v: np.ndarray, f: np.ndarray, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """What a Mirror modifier on X with merging makes of (v, f): the half and its image, the
    vertices on the plane merged."""
    n = len(v)
    off = np.flatnonzero(np.abs(v[:, 0]) > tol)
    image = np.arange(n)
    image[off] = n + np.arange(len(off))
    vv = np.vstack([v, v[off] * [-1.0, 1.0, 1.0]])
    return vv, np.vstack([f, image[f][:, ::-1]])


def edge_counts(f: np.ndarray) -> tuple[int, int, int]:
    """(boundary edges, edges with more than two faces, directed edges used twice)."""
    he = Counter(map(tuple, np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]).tolist()))
    und = Counter()
    for (a, b), k in he.items():
        und[(min(a, b), max(a, b))] += k
    return (sum(1 for k in und.values() if k == 1), sum(1 for k in und.values() if k > 2),
            sum(1 for k in he.values() if k > 1))


def test_a_hole_opening_onto_the_plane_is_filled_up_to_it_and_the_mirror_closes_it():
    v, f = half_sphere_with_cap_hole()
    result = core.fill_holes(v, f, planes=[X0])
    assert len(result.holes) == 1
    hole = result.holes[0]
    assert hole.status == core.FILLED, hole.reason
    assert "filled up to the mirror plane" in hole.reason
    new = result.vertices
    assert new[:, 0].min() >= -1e-12  # nothing on the mirror's side
    on_plane = int(np.count_nonzero(np.abs(new[:, 0]) <= 1e-12))
    assert f"{on_plane} new vertices on it" in hole.reason and on_plane >= 3
    # the cap follows the sphere (bi-harmonic fairing continues it) and rises to the pole
    radius = np.linalg.norm(new, axis=1)
    assert np.abs(radius - 1.0).max() < 0.03 and new[:, 2].max() > 0.98
    assert hole.min_angle_deg is not None and hole.min_angle_deg > 15.0
    all_v = np.vstack([v, new])
    assert hole.min_angle_deg == pytest.approx(core.quality_summary(all_v, result.triangles)["min_angle_deg"])
    # mirrored and merged, the sphere is closed: no border, no edge with three faces, one winding
    assert edge_counts(mirror_across_x(all_v, np.vstack([f, result.triangles]))[1]) == (0, 0, 0)
    # a lattice interior is counted over the whole hole, but never as more than the half kept
    # (a finer sphere's big cap: 466 lattice triangles in the whole, 384 triangles kept)
    fine_v, fine_f = half(*uv_sphere(32, 64), lambda c: c[:, 2] < 0.3)
    lattice = core.fill_holes(fine_v, fine_f, planes=[X0]).holes[0]
    assert lattice.status == core.FILLED and 0 < lattice.lattice_triangles <= lattice.triangles
    # without the plane the loop (the seam and the hole) gets one patch, which the mirror doubles
    plain = core.fill_holes(v, f)
    all_plain = np.vstack([v, plain.vertices])
    assert edge_counts(mirror_across_x(all_plain, np.vstack([f, plain.triangles]))[1])[1] > 0


@pytest.mark.parametrize("flip", ["mesh", "normal"])
def test_a_half_on_the_side_the_normal_points_away_from_is_filled_the_same(flip):
    # the half at x <= 0 (or the plane's normal turned round): the cut keeps that side, and the
    # points moved onto the plane move towards it (before, away from it: new vertices up to 0.06
    # across the plane, and a seam the mirror could not close)
    v, f = half_sphere_with_cap_hole()
    plane = X0
    if flip == "mesh":
        v = v * [-1.0, 1.0, 1.0]
        f = f[:, ::-1]
    else:
        plane = (np.zeros(3), np.array([-1.0, 0.0, 0.0]), 1e-6)
    result = core.fill_holes(v, f, planes=[plane])
    assert result.holes[0].status == core.FILLED
    x = result.vertices[:, 0] * (-1.0 if flip == "mesh" else 1.0)
    assert x.min() >= -1e-12
    assert np.count_nonzero(np.abs(x) <= 1e-12) >= 3
    all_v = np.vstack([v, result.vertices])
    assert edge_counts(mirror_across_x(all_v, np.vstack([f, result.triangles]))[1]) == (0, 0, 0)


def test_the_seam_alone_is_left_open_and_a_hole_off_the_plane_is_filled_as_before():
    v, f = uv_sphere(16, 32)
    v, f = half(v, f, lambda c: ~((np.abs(c[:, 1]) < 0.3) & (np.abs(c[:, 2]) < 0.3)))  # (a hole at +x)
    result = core.fill_holes(v, f, planes=[X0])
    by_reason = {h.reason: h for h in result.holes}
    assert by_reason[REASON_SEAM].status == core.SKIPPED
    holes = [h for h in result.holes if h.reason != REASON_SEAM]
    assert len(holes) == 3 and all(h.status == core.FILLED for h in holes)  # (a 16-edge hole, two lone faces)
    plain = core.fill_holes(v, f, loops=[np.array(h.loop) for h in holes])
    assert np.allclose(plain.vertices, result.vertices)
    assert [h.min_angle_deg for h in plain.holes] == pytest.approx([h.min_angle_deg for h in holes])


def test_a_half_sheet_keeps_its_border_open_and_fills_the_hole_on_its_seam():
    v, f = grid(12, 12, size=1.0)
    c = v[f].mean(axis=1)
    f = f[~((c[:, 0] < 0.25) & (np.abs(c[:, 1] - 0.5) < 0.17))]  # (a hole opening onto x = 0)
    result = core.fill_holes(v, f, planes=[X0])
    assert len(result.holes) == 1  # (the sheet's border and the hole are one loop)
    hole = result.holes[0]
    assert hole.status == core.FILLED, hole.reason
    assert "another stretch of the loop off the plane left open: outer border" in hole.reason
    all_v = np.vstack([v, result.vertices])
    # only the hole is covered: the patch lies within it, flat, and the mirror closes it
    assert np.all(result.vertices[:, 0] <= 0.25 + 1e-9) and np.abs(result.vertices[:, 2]).max() < 1e-9
    area = 0.5 * np.linalg.norm(np.cross(all_v[result.triangles[:, 1]] - all_v[result.triangles[:, 0]],
                                         all_v[result.triangles[:, 2]] - all_v[result.triangles[:, 0]]), axis=1)
    assert area.sum() == pytest.approx(0.25 * (4 / 12), rel=1e-6)
    mv, mf = mirror_across_x(all_v, np.vstack([f, result.triangles]))
    boundary, nonmanifold, twice = edge_counts(mf)
    assert nonmanifold == 0 and twice == 0 and boundary == 2 * 24 + 2 * 12  # (the mirrored sheet's own border)


def test_values_carried_into_a_cut_patch_meet_the_plane_as_the_rim_does():
    # UVs, say, with u = x on a flat half sheet: on the seam every old vertex has u = 0, and so
    # must the patch's new vertices on the plane, or a mirror of the UVs would split there (before
    # they floated to u = 0.026..0.063 over a hole 0.075 wide)
    v, f = grid(12, 12, size=1.0)
    c = v[f].mean(axis=1)
    f = f[~((c[:, 0] < 0.25) & (np.abs(c[:, 1] - 0.5) < 0.17))]
    result = core.fill_holes(v, f, planes=[X0])
    values = core.interpolate_new_values(v, f, result, v[:, [0, 1]])
    on_plane = np.abs(result.vertices[:, 0]) <= 1e-12
    assert on_plane.sum() >= 3 and np.abs(values[on_plane, 0]).max() <= 1e-12
    assert np.abs(values - result.vertices[:, :2]).max() < 0.02  # (linear values carried over, near enough)


def test_displacements_carried_into_a_cut_patch_stay_on_the_plane_and_follow_the_surface():
    # a shape key that stretches the half sphere's cap upwards (offset z/2 in z): carried in
    # bi-harmonically, the patch's new vertices on the plane keep off-plane offsets at 0 (the
    # mirror still merges them in the key) and their offsets near the true ones
    v, f = half_sphere_with_cap_hole()
    result = core.fill_holes(v, f, planes=[X0])
    offsets = np.column_stack([np.zeros(len(v)), np.zeros(len(v)), 0.5 * v[:, 2]])
    carried = core.interpolate_new_values(v, f, result, offsets, smooth=True)
    on_plane = np.abs(result.vertices[:, 0]) <= 1e-12
    assert on_plane.sum() >= 3 and np.abs(carried[on_plane, 0]).max() <= 1e-12
    truth = 0.5 * result.vertices[:, 2]
    assert np.abs(carried[:, 2] - truth).max() < 0.05


def test_an_island_in_a_hole_on_the_seam_is_joined_with_its_image():
    # a piece of surface inside the hole has its image in the same (mirrored) hole: the patch
    # joins both, or it would pass over the image (and fail for cutting through it)
    v, f = grid(20, 20, size=1.0)
    c = v[f].mean(axis=1)
    hole = (c[:, 0] < 0.4) & (np.abs(c[:, 1] - 0.5) < 0.3)
    island = (np.abs(c[:, 0] - 0.2) < 0.06) & (np.abs(c[:, 1] - 0.5) < 0.06)
    f = f[~hole | island]
    result = core.fill_holes(v, f, planes=[X0])
    rim, isle = result.holes
    assert rim.status == core.FILLED and rim.islands == [1], rim.reason
    assert isle.status == core.FILLED and "inside hole 0, whose patch joins it" in isle.reason
    assert "loop 2" not in rim.reason  # (the image's loop is the engine's own, not the call's)
    all_v = np.vstack([v, result.vertices])
    _, mf = mirror_across_x(all_v, np.vstack([f, result.triangles]))
    boundary, nonmanifold, twice = edge_counts(mf)
    assert (boundary, nonmanifold, twice) == (2 * 40 + 2 * 20, 0, 0)  # (the mirrored sheet's border alone)


def test_with_two_mirrors_the_seam_along_both_is_left_and_a_hole_onto_one_is_filled():
    # a quarter sphere (x >= 0, y >= 0) mirrored on X and Y: its seam runs along both planes
    # (before, it was taken for a hole opening onto two planes, and failed); a hole next to the
    # plane x = 0 alone opens onto that plane and is filled up to it
    y0 = (np.zeros(3), np.array([0.0, 1.0, 0.0]), 1e-6)
    v, f = uv_sphere(16, 32)
    v[np.abs(v[:, 1]) < 1e-9, 1] = 0.0
    v, f = half(v, f, lambda c: c[:, 1] >= 0.0)
    assert [h.reason for h in core.fill_holes(v, f, planes=[X0, y0]).holes] == [REASON_SEAM]
    c = v[f].mean(axis=1)
    f = f[~((c[:, 0] < 0.3) & (c[:, 1] > 0.5) & (np.abs(c[:, 2]) < 0.3))]
    result = core.fill_holes(v, f, planes=[X0, y0])
    assert result.filled == len(result.holes)  # (the hole, and a lone face the cut took too)
    assert "filled up to the mirror plane" in result.holes[0].reason
    assert result.vertices[:, 0].min() >= -1e-12 and result.vertices[:, 1].min() > 0.0
    all_v, all_f = mirror_across_x(np.vstack([v, result.vertices]), np.vstack([f, result.triangles]))
    swap = all_v[:, [1, 0, 2]]  # (and across y = 0: x and y swapped, mirrored on x, swapped back)
    full_v, full_f = mirror_across_x(swap, all_f[:, ::-1])
    assert edge_counts(full_f) == (0, 0, 0)


def test_holes_onto_two_mirror_planes_are_both_filled_each_up_to_its_plane():
    # a quarter sphere mirrored on X and Y with a hole next to each plane: the fill mirrors the
    # mesh across the first hole's plane, then the mesh with that patch across the other's
    # (before, the second hole failed: "fill it on its own")
    y0 = (np.zeros(3), np.array([0.0, 1.0, 0.0]), 1e-6)
    v, f = uv_sphere(16, 32)
    v[np.abs(v[:, 1]) < 1e-9, 1] = 0.0
    v, f = half(v, f, lambda c: c[:, 1] >= 0.0)
    c = v[f].mean(axis=1)
    near_x = (c[:, 0] < 0.3) & (c[:, 1] > 0.5) & (np.abs(c[:, 2]) < 0.3)
    near_y = (c[:, 1] < 0.3) & (c[:, 0] > 0.5) & (np.abs(c[:, 2]) < 0.3)
    x_rim = np.unique(f[near_x])
    f = f[~(near_x | near_y)]
    result = core.fill_holes(v, f, planes=[X0, y0])
    # the seam runs along both planes, and both holes are stretches of it: its loop's report
    # (the first) is filled, with the new vertices on both planes
    seam = result.holes[0]
    assert seam.status == core.FILLED, seam.reason
    on = [int(x) for x in re.findall(r"filled up to the mirror planes, each stretch to its own: (\d+) new vert",
                                      seam.reason)]
    assert len(on) == 1 and on[0] >= 4
    assert all(h.status == core.FILLED for h in result.holes)  # (and faces the cut left alone)
    for h in result.holes:  # (each report's triangles and vertices carry its index)
        assert len(result.triangles[result.triangle_hole == h.index]) == h.triangles
        assert np.count_nonzero(result.vertex_hole == h.index) == h.new_vertices
    assert result.vertices[:, 0].min() >= -1e-12 and result.vertices[:, 1].min() >= -1e-12
    all_v, all_f = mirror_across_x(np.vstack([v, result.vertices]), np.vstack([f, result.triangles]))
    swap = all_v[:, [1, 0, 2]]
    full_v, full_f = mirror_across_x(swap, all_f[:, ::-1])
    assert edge_counts(full_f) == (0, 0, 0)
    # a selection of the hole on one seam fills that one alone
    one = core.fill_holes(v, f, planes=[X0, y0], through=x_rim)
    assert one.holes[0].status == core.FILLED and "another stretch of the loop off the plane not selected" in one.holes[0].reason
    assert len(one.vertices) and one.vertices[:, 1].min() > 0.3  # (all by the hole on x = 0)


def quarter_sphere_with_holes_by_both_seams(tall: float = 0.3):
    """A quarter sphere (x >= 0, y >= 0) with a hole by the plane x = 0 and one by y = 0 (``tall``
    above and below the equator), and the rim vertices of the first."""
    v, f = uv_sphere(16, 32)
    v[np.abs(v[:, 1]) < 1e-9, 1] = 0.0
    v, f = half(v, f, lambda c: c[:, 1] >= 0.0)
    c = v[f].mean(axis=1)
    near_x = (c[:, 0] < 0.3) & (c[:, 1] > 0.5) & (np.abs(c[:, 2]) < 0.3)
    near_y = (c[:, 1] < 0.3) & (c[:, 0] > 0.5) & (np.abs(c[:, 2]) < tall)
    return v, f[~(near_x | near_y)], np.unique(f[near_x])


Y0 = (np.zeros(3), np.array([0.0, 1.0, 0.0]), 1e-6)


def test_a_stretch_the_second_fill_cannot_take_is_noted_as_left_open_and_the_first_kept():
    v, f, _ = quarter_sphere_with_holes_by_both_seams(tall=0.6)
    whole = core.fill_holes(v, f, planes=[X0, Y0]).holes[0]
    # a limit between the two stretches' holes (each counted with its image): the one by y = 0
    # is the larger here, and is skipped
    result = core.fill_holes(v, f, planes=[X0, Y0], options=core.FillOptions(max_hole_edges=15))
    seam = result.holes[0]
    assert seam.status == core.FILLED and 0 < seam.triangles < whole.triangles, seam.reason
    assert "another stretch of the loop skipped, left open: the hole has" in seam.reason
    assert "not selected" not in seam.reason  # (nothing was selected)
    assert len(result.triangles[result.triangle_hole == 0]) == seam.triangles
    # both too large: the loop is skipped, its report names both
    neither = core.fill_holes(v, f, planes=[X0, Y0], options=core.FillOptions(max_hole_edges=6)).holes[0]
    assert neither.status == core.SKIPPED and neither.reason.count("the hole has") == 2


def test_an_island_in_a_hole_on_the_second_seam_is_joined_in_the_second_fill():
    # a quarter sphere; a hole by x = 0 with an island in it, and a hole by y = 0: whichever
    # plane the first fill takes, the island is joined by the patch of its own hole
    v, f = uv_sphere(24, 48)
    v[np.abs(v[:, 1]) < 1e-9, 1] = 0.0
    v, f = half(v, f, lambda c: c[:, 1] >= 0.0)
    c = v[f].mean(axis=1)
    by_x = (c[:, 0] < 0.6) & (c[:, 1] > 0.5) & (np.abs(c[:, 2]) < 0.5)
    island = by_x & (c[:, 0] > 0.2) & (c[:, 0] < 0.35) & (np.abs(c[:, 2]) < 0.12)
    by_y = (c[:, 1] < 0.3) & (c[:, 0] > 0.5) & (np.abs(c[:, 2] - 0.6) < 0.2)
    for y_hole in (False, True):
        g = f[~((by_x & ~island) | (by_y & y_hole))]
        result = core.fill_holes(v, g, planes=[X0, Y0])
        joined = [h for h in result.holes if "the border of an island inside hole" in h.reason]
        assert len(joined) == 1 and joined[0].status == core.FILLED, [h.reason for h in result.holes]
        assert result.holes[0].status == core.FILLED and result.holes[0].islands == [joined[0].index]


def test_a_hole_at_the_corner_between_two_planes_fails_alone():
    # a quarter sphere with a hole at the corner (on both planes) and one by x = 0: the corner's
    # stretch fails, saying why; the other hole on the same seam loop is filled
    v, f = uv_sphere(16, 32)
    v[np.abs(v[:, 1]) < 1e-9, 1] = 0.0
    v, f = half(v, f, lambda c: c[:, 1] >= 0.0)
    c = v[f].mean(axis=1)
    corner = c[:, 2] > 0.85  # (round the pole, where the two planes meet)
    by_x = (c[:, 0] < 0.3) & (c[:, 1] > 0.5) & (np.abs(c[:, 2]) < 0.3)
    alone = core.fill_holes(v, f[~corner], planes=[X0, Y0]).holes[0]
    assert alone.status == core.FAILED and alone.reason.startswith("the hole opens onto more than one mirror plane")
    result = core.fill_holes(v, f[~(corner | by_x)], planes=[X0, Y0])
    seam = result.holes[0]
    assert seam.status == core.FILLED and seam.triangles > 0
    assert "another stretch of the loop failed, left open: the hole opens onto more than one mirror plane" in seam.reason
    assert result.vertices[:, 1].min() > 0.3  # (all by the hole on x = 0)
    # the report line says that a filled loop was left open in part
    assert "0 failed (1 of the filled with part of the loop left open);" in result.summary()


def test_a_face_turned_over_at_a_hole_by_the_plane_is_taken_as_the_rest_are():
    v, f, x_rim = quarter_sphere_with_holes_by_both_seams()
    at = np.flatnonzero(np.isin(f, x_rim).sum(axis=1) == 2)[:1]  # a face on the first hole's rim
    turned = f.copy()
    turned[at] = turned[at, ::-1]
    clean = core.fill_holes(v, f, planes=[X0, Y0])
    for loops in (None, core.trace_loops(core.loops.wound_alike(turned)[0])):
        result = core.fill_holes(v, turned, planes=[X0, Y0], loops=loops)
        assert np.array_equal(result.turned, at)
        assert result.holes[0].status == core.FILLED and core.api.NOTE_TURNED in result.holes[0].reason
        assert np.array_equal(result.triangles, clean.triangles)  # (the patch the mesh wound alike gets)


def test_a_loop_given_the_other_way_round_is_filled_as_the_traced_one():
    v, f, _ = quarter_sphere_with_holes_by_both_seams()
    loops = core.trace_loops(f)
    forward = core.fill_holes(v, f, planes=[X0, Y0], loops=loops)
    backward = core.fill_holes(v, f, planes=[X0, Y0], loops=[lp[::-1] for lp in loops])
    assert [h.status for h in backward.holes] == [h.status for h in forward.holes]
    assert len(backward.triangles) == len(forward.triangles)
    plain = core.fill_holes(v, f)  # (and without planes)
    again = core.fill_holes(v, f, loops=[lp[::-1] for lp in core.trace_loops(f)])
    assert len(again.triangles) == len(plain.triangles) and again.filled == plain.filled


def test_a_loop_split_at_a_pinch_keeps_its_parts_together_with_planes():
    # the inner fill gives a loop split at coincident vertices two reports: both parts belong to
    # the loop (before, the second was taken for the next loop's: half the patch dropped, or
    # put on the sheet's border), whether or not the plane is anywhere near
    v, f, _, _ = pinched_grid(8)
    plain = core.fill_holes(v, f)
    far = core.fill_holes(v, f, planes=[(np.array([5.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 1e-6)])
    assert len(far.triangles) == len(plain.triangles) and far.filled + far.skipped == len(far.holes)
    assert sorted(map(tuple, far.welds.tolist())) == sorted(map(tuple, plain.welds.tolist()))
    for h in far.holes:
        assert h.triangles == int(np.count_nonzero(far.triangle_hole == h.index))
        assert (h.status == core.SKIPPED) == (h.reason == core.REASON_OUTER_BORDER)


def test_an_island_on_the_plane_inside_a_hole_on_it_is_reported_joined():
    # the island's own border opens onto the plane too: its whole hole (with the image) is an
    # island of the big one, joined with no patch of its own (before, it was reported failed,
    # 'the patch lies wholly beyond the mirror plane', while the big hole's report joined it)
    v, f = grid(20, 20, size=1.0)
    c = v[f].mean(axis=1)
    hole = (c[:, 0] < 0.4) & (np.abs(c[:, 1] - 0.5) < 0.4)
    island = (c[:, 0] < 0.15) & (np.abs(c[:, 1] - 0.5) < 0.1)
    f = f[~hole | island]
    result = core.fill_holes(v, f, planes=[X0])
    rim, isle = result.holes
    assert rim.status == core.FILLED and rim.islands == [1]
    assert isle.status == core.FILLED and isle.reason.startswith("the border of an island inside hole 0")
    _, mf = mirror_across_x(np.vstack([v, result.vertices]), np.vstack([f, result.triangles]))
    assert edge_counts(mf) == (2 * 40 + 2 * 20, 0, 0)


def test_a_hole_on_the_seam_fills_though_another_on_it_fails_and_its_island_is_not_joined():
    # two holes on the seam (one loop with the seam): the one with an island has a NaN on its
    # rim and fails, so its island is no joined island; the other is filled all the same (before,
    # one failing stretch failed the whole loop, and the island was reported joined)
    v, f = grid(20, 20, size=1.0)
    c = v[f].mean(axis=1)
    hole = (c[:, 0] < 0.4) & (np.abs(c[:, 1] - 0.3) < 0.2)
    island = (np.abs(c[:, 0] - 0.2) < 0.06) & (np.abs(c[:, 1] - 0.3) < 0.06)
    other = (c[:, 0] < 0.2) & (np.abs(c[:, 1] - 0.8) < 0.1)
    f = f[~(hole | other) | island]
    v = v.copy()
    v[np.flatnonzero((np.abs(v[:, 0] - 0.4) < 1e-9) & (np.abs(v[:, 1] - 0.3) < 1e-9))[0]] = np.nan
    result = core.fill_holes(v, f, planes=[X0])
    rim, isle = result.holes
    assert rim.status == core.FILLED and len(result.triangles) and rim.islands == []
    assert "another part of the loop failed, left open: the rim has non-finite" in rim.reason
    assert np.all(result.vertices[:, 1] > 0.6)  # (the other hole's patch alone)
    assert isle.status == core.SKIPPED and isle.reason.startswith(core.REASON_OUTER_BORDER)


def test_with_vertices_given_only_the_holes_on_the_seam_through_them_are_filled():
    # a half sphere open at both poles: the seam and the two holes are one loop; a selection on
    # the top hole's rim fills that hole alone (before, both)
    v, f = uv_sphere(16, 32)
    v, f = half(v, f, lambda c: np.abs(c[:, 2]) < 0.8)
    [loop] = core.trace_loops(f)
    top = loop[v[loop, 2] > 0.7]
    top = top[np.abs(v[top, 0]) > 1e-6][:1]
    result = core.fill_holes(v, f, planes=[X0], through=top)
    [hole] = result.holes
    assert hole.status == core.FILLED and "another stretch of the loop off the plane not selected" in hole.reason
    assert result.vertices[:, 2].min() > 0.7  # (the top cap alone)
    seam = loop[np.abs(v[loop, 0]) <= 1e-6][:1]
    nothing = core.fill_holes(v, f, planes=[X0], through=seam)
    assert nothing.holes[0].status == core.SKIPPED and not len(nothing.triangles)
    assert "no stretch of the loop off the mirror plane is selected" in nothing.holes[0].reason
    both = core.fill_holes(v, f, planes=[X0])
    assert both.vertices[:, 2].min() < -0.7 and both.vertices[:, 2].max() > 0.7


def test_a_mesh_reaching_across_the_plane_fails_with_a_reason_and_adds_nothing():
    v, f = half_sphere_with_cap_hole()
    v = v.copy()
    v[np.argmin(v[:, 2]), 0] = -0.2  # (the south pole pulled over to the mirror's side)
    result = core.fill_holes(v, f, planes=[X0])
    assert [h.reason for h in result.holes] == [REASON_CROSSES]
    assert result.holes[0].status == core.FAILED and len(result.triangles) == 0
    # a loose vertex across the plane is no part of the surface: the hole fills
    v, f = half_sphere_with_cap_hole()
    result = core.fill_holes(np.vstack([v, [[-0.5, 0.0, 0.0]]]), f, planes=[X0])
    assert result.holes[0].status == core.FILLED, result.holes[0].reason


def test_a_hole_onto_the_plane_in_a_region_turned_over_gets_a_patch_wound_as_the_region():
    # the faces round a half sphere's cap turned over (a minority): the patch half, mirrored,
    # meets them the right way, traced or given (before, with the loops traced, it was wound
    # by the faces round the whole seam loop, most of which it never meets, and ran against them)
    v, f = half_sphere_with_cap_hole()
    region = np.flatnonzero(v[f].mean(axis=1)[:, 2] > 0.55)
    turned = f.copy()
    turned[region] = turned[region, ::-1]
    for loops in (None, core.trace_loops(core.loops.wound_alike(turned)[0])):
        result = core.fill_holes(v, turned, loops=loops, planes=[X0])
        assert result.holes[0].status == core.FILLED and core.api.NOTE_TURNED_ROUND in result.holes[0].reason
        he = np.vstack([turned, result.triangles])
        he = np.concatenate([he[:, [0, 1]], he[:, [1, 2]], he[:, [2, 0]]])
        pairs = he[:, 0] * len(v) * 2 + he[:, 1]
        mine = np.concatenate([turned[:, [0, 1]], turned[:, [1, 2]], turned[:, [2, 0]]])
        assert len(pairs) - len(np.unique(pairs)) == len(mine) - len(np.unique(mine[:, 0] * len(v) * 2 + mine[:, 1]))


def _run_twice(faces: np.ndarray) -> int:
    """How many directed edges two faces run the same way."""
    he = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    return len(he) - len(np.unique(he, axis=0))


def test_two_holes_on_one_seam_loop_are_each_wound_as_the_faces_they_meet():
    # both caps of a half sphere open onto the plane: one seam loop holds both holes, and only
    # the faces round the top cap are turned over (before, one winding for both patches: the
    # top one ran against its rim)
    v, f = half(*uv_sphere(16, 32), lambda c: np.abs(c[:, 2]) < 0.8)
    region = np.flatnonzero(v[f].mean(axis=1)[:, 2] > 0.55)
    turned = f.copy()
    turned[region] = turned[region, ::-1]
    for loops in (None, core.trace_loops(core.loops.wound_alike(turned)[0])):
        result = core.fill_holes(v, turned, loops=loops, planes=[X0])
        assert result.holes[0].status == core.FILLED and len(result.triangles)
        every = np.vstack([v, result.vertices])
        top = every[result.triangles].mean(axis=1)[:, 2] > 0
        assert top.any() and (~top).any()
        for part in (top, ~top):
            assert _run_twice(np.vstack([turned, result.triangles[part]])) == _run_twice(turned)


def test_progress_counts_the_loops_of_the_call():
    v, f = uv_sphere(16, 32)
    v, f = half(v, f, lambda c: (c[:, 2] < 0.8) & ~((np.abs(c[:, 1]) < 0.3) & (np.abs(c[:, 2]) < 0.3)))
    calls: list[tuple[int, int]] = []
    result = core.fill_holes(v, f, planes=[X0], progress=lambda done, total: calls.append((done, total)))
    total = len(result.holes)
    assert total == 4 and result.filled == 4  # (the cap opening onto the plane, a hole off it, two lone faces)
    assert calls[-1] == (total, total) and all(a[0] < b[0] for a, b in zip(calls, calls[1:], strict=False))
    assert all(t == total for _, t in calls)


def test_progress_goes_on_over_the_second_plane_s_fill(monkeypatch):
    # a quarter model's seam loop with a hole by each plane: the loop is done only once the
    # second fill is (before, the first fill counted every loop done, the second nothing)
    v, f, _ = quarter_sphere_with_holes_by_both_seams()
    seen: list[tuple[int, int]] = []
    at_fill: list[int] = []  # per inner fill: the most loops counted done when it starts
    inner = core.api._fill_holes

    def counted(*args, **kw):
        at_fill.append(max((done for done, _ in seen), default=0))
        return inner(*args, **kw)

    monkeypatch.setattr(core.api, "_fill_holes", counted)
    result = core.fill_holes(v, f, planes=[X0, Y0], progress=lambda done, total: seen.append((done, total)))
    total = len(result.holes)
    assert result.holes[0].status == core.FILLED and "each stretch to its own" in result.holes[0].reason
    assert len(at_fill) == 2 and at_fill[1] < total
    assert seen[-1] == (total, total) and all(a[0] < b[0] for a, b in zip(seen, seen[1:], strict=False))
    assert all(t == total for _, t in seen)


def test_planes_are_checked():
    v, f = half_sphere_with_cap_hole()
    with pytest.raises(ValueError, match="plane 0"):
        core.fill_holes(v, f, planes=[(np.zeros(3), np.zeros(3), 1e-6)])
    with pytest.raises(ValueError, match="plane 0"):
        core.fill_holes(v, f, planes=[(np.zeros(2), np.ones(3))])


def test_the_cut_keeps_the_side_moves_near_points_onto_the_plane_and_keeps_the_winding():
    # a fan of 6 triangles round a centre at x = 0.05 (near the plane x = 0), rim points on both sides
    angles = np.linspace(0.0, 2 * np.pi, 7)[:-1]
    rim = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])
    points = np.vstack([rim, [[0.05, 0.0, 0.0]]])
    tris = np.array([[6, k, (k + 1) % 6] for k in range(6)])
    side = points[:, 0].copy()
    movable = np.zeros(7, dtype=bool)
    movable[6] = True
    cut_points, cut_tris, on = cut_at_plane(points, tris, side, movable, np.array([1.0, 0.0, 0.0]), 1.0)
    assert cut_points[6, 0] == 0.0  # (the centre, 0.05 from the plane, moved onto it)
    used = np.unique(cut_tris)
    assert cut_points[used, 0].min() >= 0.0
    normals = np.cross(cut_points[cut_tris[:, 1]] - cut_points[cut_tris[:, 0]],
                       cut_points[cut_tris[:, 2]] - cut_points[cut_tris[:, 0]])
    assert np.all(normals[:, 2] > 0.0)  # (wound as the fan was)
    # the kept part is the hexagon's half with x >= 0: half its area
    assert 0.5 * normals[:, 2].sum() == pytest.approx(0.5 * 6 * 0.5 * np.sin(np.pi / 3), rel=1e-9)
    assert on[6] and all(on[len(points):]) and len(cut_points) == 7 + 2  # (two edges of the rim crossed)


def test_an_island_inside_a_hole_given_off_the_plane_is_joined_with_planes_too():
    # the hole's rim given alone (the add-on's selection) in a model with a mirror plane: the
    # island inside is found and joined as without planes (before: the patch was laid over it
    # and failed for cutting through it); an island the caller holds back is not joined
    v, f = grid(20, 20, size=1.0)
    c = v[f].mean(axis=1)
    hole = (np.abs(c[:, 0] - 0.6) < 0.25) & (np.abs(c[:, 1] - 0.5) < 0.3)
    island = (np.abs(c[:, 0] - 0.6) < 0.06) & (np.abs(c[:, 1] - 0.5) < 0.06)
    f = f[~hole | island]
    loops = core.trace_loops(f)
    rim = next(lp for lp in loops if len(lp) == 44)
    plane = (np.zeros(3), np.array([1.0, 0.0, 0.0]), 1e-6)
    result = core.fill_holes(v, f, loops=[rim], planes=[plane], through=rim)
    assert [h.status for h in result.holes] == [core.FILLED, core.FILLED] and result.holes[0].islands == [1]
    assert "border of an island inside hole 0" in result.holes[1].reason
    assert np.array_equal(result.triangles, core.fill_holes(v, f, loops=[rim]).triangles)
    held = core.fill_holes(v, f, loops=[rim], planes=[plane], through=rim, island_loops=[])
    assert [h.status for h in held.holes] == [core.FAILED] and len(held.triangles) == 0
