"""The engine's contract: shapes and dtypes, reports for bad data, policy, determinism."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from checks import assert_disk_closing, fuzz_run, patch_of
from holes import circle, ring_mesh
from meshes import grid, open_tube, remove_faces, uv_sphere

import core

DATA = Path(__file__).resolve().parents[1] / "data"


def _hole_in_grid():
    v, f = grid(20, 20)
    return v, remove_faces(v, f, lambda x, y, z: (x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.2**2)


@pytest.mark.parametrize(
    ("vertices", "triangles", "message"),
    [
        (np.zeros((4, 2)), np.zeros((1, 3), dtype=int), "vertices must have shape"),
        (np.zeros((4, 3), dtype=complex), np.zeros((1, 3), dtype=int), "float array"),
        (np.zeros((4, 3)), np.zeros((1, 4), dtype=int), "triangles must have shape"),
        (np.zeros((4, 3)), np.zeros((1, 3)), "integer array"),
        (np.zeros((4, 3)), np.array([[0, 1, 7]]), "indices must lie in"),
    ],
)
def test_wrong_shapes_and_dtypes_raise_value_error(vertices, triangles, message):
    with pytest.raises(ValueError, match=message):
        core.fill_holes(vertices, triangles)


def test_bad_loop_argument_raises_value_error():
    v, f = _hole_in_grid()
    with pytest.raises(ValueError, match="1-D sequence"):
        core.fill_holes(v, f, loops=[np.zeros((2, 2), dtype=int)])
    with pytest.raises(ValueError, match="outside"):
        core.fill_holes(v, f, loops=[[0, 1, 10**6]])


def test_options_are_validated():
    with pytest.raises(ValueError, match="fairing"):
        core.FillOptions(fairing="cubic")
    with pytest.raises(ValueError, match="edge_length_scale"):
        core.FillOptions(edge_length_scale=0.0)
    # factors far beyond any use would make every front step search the whole hole
    with pytest.raises(ValueError, match="radius_factor"):
        core.FillOptions(threshold_circle=core.ThresholdCircle(radius_factor=1e30))
    with pytest.raises(ValueError, match="enlarge_factor"):
        core.FillOptions(boundary_guard=core.BoundaryGuard(enlarge_factor=float("inf")))
    with pytest.raises(ValueError, match="lattice_smoothing"):
        core.FillOptions(lattice_smoothing=10**6)
    with pytest.raises(ValueError, match="max_patch_triangles"):
        core.FillOptions(max_patch_triangles=-1)


@pytest.mark.parametrize(("option", "value"), [
    ("edge_length_scale", float("inf")), ("target_edge_length", float("inf")), ("max_steps_factor", float("nan")),
    ("max_patch_triangles", float("nan")), ("relax_iterations", 2.5), ("relax_iterations", "5"), ("flip_edges", 1),
    ("threshold_circle", {"enabled": False}), ("snap_min_angle_deg", float("nan")), ("snap_min_angle_deg", 70.0),
    ("max_steps_factor", -1.0)])
def test_options_of_the_wrong_kind_or_not_finite_are_refused(option, value):
    # (before: inf raised ZeroDivisionError in the fill, a NaN limit turned the memory guard off,
    # 2.5 rounds raised TypeError)
    with pytest.raises(ValueError, match=option):
        core.FillOptions(**{option: value})
    # numpy's numbers are numbers
    assert core.FillOptions(relax_iterations=np.int64(5), edge_length_scale=np.float32(1.5)).relax_iterations == 5
    v, f, _ = ring_mesh(circle(12))
    with pytest.raises(ValueError, match="FillOptions"):
        core.fill_holes(v, f, options={"fairing": "none"})  # type: ignore[arg-type]


def test_a_patch_too_large_for_memory_fails_before_it_is_made():
    v, f, loop = ring_mesh(circle(40))
    result = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(target_edge_length=1e-5))
    hole = result.holes[0]
    assert hole.status == core.FAILED and "more than the limit of 2,000,000" in hole.reason
    assert len(result.triangles) == 0 and len(result.vertices) == 0
    # the limit is the option's: a tighter one refuses the hole at its own rim density
    small = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(max_patch_triangles=100))
    assert small.holes[0].status == core.FAILED and "limit of 100 " in small.holes[0].reason
    assert core.fill_holes(v, f, loops=[loop]).holes[0].status == core.FILLED
    # however a frame shows the hole: its 40 rim edges need 38 triangles at the least
    lean = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(max_patch_triangles=37, target_edge_length=1e3))
    assert lean.holes[0].status == core.FAILED and "limit of 37 " in lean.holes[0].reason


def _report_for(rim_xy, mutate=None):
    v, f, loop = ring_mesh(rim_xy)
    if mutate is not None:
        v, loop = mutate(v.copy(), loop.copy())
    result = core.fill_holes(v, f, loops=[loop])
    return result.holes[0], result


def test_too_few_points_is_skipped_with_reason():
    v, f = _hole_in_grid()
    result = core.fill_holes(v, f, loops=[[0, 1]])
    assert result.holes[0].status == core.SKIPPED
    assert "too few points" in result.holes[0].reason


@pytest.mark.parametrize(
    ("mutate", "reason"),
    [
        (lambda v, lp: (np.where(np.arange(len(v))[:, None] == lp[3], np.nan, v), lp), "non-finite"),
        (lambda v, lp: (np.where(np.arange(len(v))[:, None] == lp[3], v[lp[4]], v), lp), "zero-length"),
    ],
    ids=["nan", "zero-length-edge"],
)
def test_bad_rims_fail_with_reason_and_add_nothing(mutate, reason):
    hole, result = _report_for(circle(24), mutate)
    assert hole.status == core.FAILED
    assert reason in hole.reason
    assert len(result.triangles) == 0 and len(result.vertices) == 0


@pytest.mark.parametrize(
    "mutate",
    [
        lambda v, lp: (v, np.concatenate([lp[:8], lp[2:3], lp[8:]])),
        lambda v, lp: (np.where(np.arange(len(v))[:, None] == lp[4], v[lp[14]], v), lp),
    ],
    ids=["same-vertex-twice", "two-vertices-at-one-point"],
)
def test_rim_through_one_point_twice_is_split_into_simple_loops(mutate):
    v, f, loop = ring_mesh(circle(24))
    v, loop = mutate(v.copy(), loop.copy())
    result = core.fill_holes(v, f, loops=[loop])
    assert len(result.holes) == 2
    assert all("split at coincident vertices" in h.reason for h in result.holes)
    assert all(len(np.unique(h.loop)) == len(h.loop) >= 3 for h in result.holes)
    assert sorted(len(h.loop) for h in result.holes) != [len(loop)]


def test_a_loop_given_off_the_boundary_fails_with_the_reason():
    # interior edges, or a loop closed across the mesh: before, the front was tried on it and
    # said it was stuck
    v, f = grid(8, 8)
    hole = remove_faces(v, f, lambda x, y, z: (np.abs(x - 0.5) < 0.15) & (np.abs(y - 0.5) < 0.15))
    inside = [10, 11, 20, 19]  # (four vertices round an interior cell)
    result = core.fill_holes(v, hole, loops=[inside, inside[::-1], [0, 1, 2, 3]])
    for h in result.holes:
        assert h.status == core.FAILED and "does not run along the mesh's boundary" in h.reason, h.reason
    assert len(result.triangles) == 0
    assert "4 of its 4 steps are" in result.holes[0].reason and "1 of its 4 steps is" in result.holes[2].reason
    # the same with a mirror plane (the sheet's edge at x = 0 its seam)
    mirrored = core.fill_holes(v, hole, loops=[inside, [0, 1, 2, 3]], planes=[(np.zeros(3), np.array([1.0, 0, 0]), 1e-9)])
    assert [h.reason for h in mirrored.holes] == [result.holes[0].reason, result.holes[2].reason]
    assert all(h.status == core.FAILED for h in mirrored.holes) and len(mirrored.triangles) == 0
    # ... judged on the faces as the fill sees them: a face turned over elsewhere changes nothing
    turned = hole.copy()
    turned[-1] = turned[-1, ::-1]
    again = core.fill_holes(v, turned, loops=[inside, [0, 1, 2, 3]], planes=[(np.zeros(3), np.array([1.0, 0, 0]), 1e-9)])
    assert [h.reason for h in again.holes] == [h.reason for h in mirrored.holes]


def test_a_non_finite_vertex_round_a_rim_fails_that_hole_alone_and_quietly(capfd):
    # a NaN off the rim, among the faces the fairing takes in: before, a numerical failure
    # ("SVD did not converge") with LAPACK's own complaint on the console
    v, f = grid(16, 8)
    f = remove_faces(v, f, lambda x, y, z: ((np.abs(x - 0.25) < 0.07) | (np.abs(x - 0.75) < 0.07)) & (np.abs(y - 0.5) < 0.15))
    loops = sorted((lp for lp in core.trace_loops(f) if len(lp) < 20), key=lambda lp: v[lp, 0].mean())
    assert len(loops) == 2
    near = np.unique(f[np.isin(f, loops[0]).any(axis=1)])
    bad = v.copy()
    bad[np.setdiff1d(near, loops[0])[0]] = np.nan
    capfd.readouterr()
    result = core.fill_holes(bad, f, loops=loops)
    left, right = result.holes
    assert left.status == core.FAILED and "non-finite" in left.reason and "vertex" in left.reason
    assert right.status == core.FILLED and np.isfinite(result.vertices).all()
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_a_hole_that_fails_in_a_mesh_with_a_non_finite_vertex_says_so():
    # a NaN one ring inside a flat island's border: the island is no island the engine can
    # judge, and the patch laid over it fails; its reason names the vertex (before: 'the patch
    # would cut through' alone)
    from test_messy_input import remove_cells

    cells = [(i, j) for i in range(3, 13) for j in range(3, 13) if not (6 <= i <= 9 and 6 <= j <= 9)]
    v, f = remove_cells(16, 16, cells)
    island = min(core.trace_loops(f), key=len)
    inner = np.setdiff1d(np.unique(f[np.isin(f, island).any(axis=1)]), island)
    v = v.copy()
    v[inner[0]] = np.nan
    for loops in (None, [sorted(core.trace_loops(f), key=len)[1]]):
        result = core.fill_holes(v, f, loops=loops)
        hole = max((h for h in result.holes if h.reason != core.REASON_OUTER_BORDER), key=lambda h: h.boundary_edges)
        assert hole.status == core.FAILED and "non-finite (NaN or infinite) coordinates" in hole.reason
        assert f"vertex {int(inner[0])}" in hole.reason and np.isfinite(result.vertices).all()


def test_collinear_rim_fails_with_reason():
    out = np.stack([np.linspace(0, 1, 11), np.zeros(11)], 1)
    back = np.stack([np.linspace(0.95, 0.05, 10), np.full(10, 1e-9)], 1)
    rim = np.vstack([out, back])
    v = np.column_stack([rim, np.zeros(len(rim))])
    result = core.fill_holes(v, np.zeros((0, 3), dtype=int), loops=[np.arange(len(rim))[::-1]])
    assert result.holes[0].status == core.FAILED
    assert "collinear" in result.holes[0].reason or "simple polygon" in result.holes[0].reason


def test_self_intersecting_rim_fails_with_reason():
    # a figure eight: the rim crosses itself
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False) + 0.05  # no vertex on the crossing
    rim = np.stack([np.sin(t), np.sin(t) * np.cos(t)], 1)
    v = np.column_stack([rim, np.zeros(len(rim))])
    result = core.fill_holes(v, np.zeros((0, 3), dtype=int), loops=[np.arange(len(rim))])
    assert result.holes[0].status == core.FAILED
    assert "simple polygon" in result.holes[0].reason


def test_outer_border_of_a_sheet_is_left_open_by_default():
    v, f = _hole_in_grid()
    result = core.fill_holes(v, f)
    statuses = sorted((h.boundary_edges, h.status) for h in result.holes)
    assert statuses[-1][1] == core.SKIPPED  # the longest loop is the sheet's border
    border = max(result.holes, key=lambda h: h.boundary_edges)
    assert border.reason == core.REASON_OUTER_BORDER
    inner = [h for h in result.holes if h is not border]
    assert [h.status for h in inner] == [core.FILLED]


def test_outer_border_filled_when_asked():
    # a bowl: a sphere with more than its upper half removed; its rim is a border, not a hole
    v, f = uv_sphere()
    bowl = remove_faces(v, f, lambda x, y, z: z > -0.5)
    default = core.fill_holes(v, bowl)
    assert [h.status for h in default.holes] == [core.SKIPPED]
    asked = core.fill_holes(v, bowl, options=core.FillOptions(fill_outer_border=True))
    assert [h.status for h in asked.holes] == [core.FILLED]


def test_filling_the_border_of_a_flat_sheet_fails_instead_of_covering_the_sheet():
    v, f = _hole_in_grid()
    result = core.fill_holes(v, f, options=core.FillOptions(fill_outer_border=True))
    border = max(result.holes, key=lambda h: h.boundary_edges)
    assert border.status == core.FAILED and "cut through" in border.reason
    assert sum(h.status == core.FILLED for h in result.holes) == 1


def test_hole_larger_than_limit_is_skipped():
    v, f = _hole_in_grid()
    inner = [lp for lp in core.trace_loops(f) if not core.is_outer_border(v, f, lp)][0]
    result = core.fill_holes(v, f, loops=[inner], options=core.FillOptions(max_hole_edges=len(inner) - 1))
    assert result.holes[0].status == core.SKIPPED
    assert "more than the limit" in result.holes[0].reason


def test_fill_closes_the_hole_and_reports_what_it_added():
    v, f = _hole_in_grid()
    v0, f0 = v.copy(), f.copy()
    result = core.fill_holes(v, f)
    hole = next(h for h in result.holes if h.status == core.FILLED)
    tris = patch_of(result, hole.index)
    assert_disk_closing(tris, np.asarray(hole.loop))
    assert hole.triangles == len(tris) and hole.new_vertices == len(result.vertices)
    assert hole.min_angle_deg is not None and hole.min_angle_deg > 20.0
    assert 0.0 <= hole.mean_skewness <= hole.max_skewness < 1.0
    assert np.array_equal(v, v0) and np.array_equal(f, f0), "inputs were modified"
    assert set(hole.as_dict()) >= {"status", "reason", "boundary_edges", "corrections", "fallbacks", "seconds"}


def test_result_is_deterministic():
    v, f = _hole_in_grid()
    a = core.fill_holes(v, f)
    b = core.fill_holes(v, f)
    assert np.array_equal(a.vertices, b.vertices)
    assert np.array_equal(a.triangles, b.triangles)


def test_progress_is_called_per_hole():
    v, f = _hole_in_grid()
    calls = []
    core.fill_holes(v, f, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 2), (2, 2)]


def test_new_values_interpolate_linear_data_closely():
    v, f = _hole_in_grid()
    result = core.fill_holes(v, f)
    values = np.column_stack([2 * v[:, 0] + 1, v[:, 1] - v[:, 0]])
    new = core.interpolate_new_values(v, f, result, values)
    expected = np.column_stack([2 * result.vertices[:, 0] + 1, result.vertices[:, 1] - result.vertices[:, 0]])
    # cotangent weights are clamped at zero on obtuse triangles, so linear data is reproduced
    # closely rather than exactly
    span = np.ptp(values, axis=0)
    assert np.all(np.abs(new - expected) <= 1e-3 * span)


def test_smooth_new_values_carry_an_affine_displacement_over_a_curved_patch():
    # a sphere with a cap hole, displaced as a shape key squashing it would move it: the
    # bi-harmonic interpolation moves the patch with the surface; the harmonic one flattens it
    v, f = uv_sphere(16, 32)
    f = remove_faces(v, f, lambda x, y, z: z > 0.8)
    result = core.fill_holes(v, f)
    assert len(result.vertices) > 20
    squash = np.diag([1.0, 1.0, 0.5])
    expected = result.vertices @ squash - result.vertices
    smooth = core.interpolate_new_values(v, f, result, v @ squash - v, smooth=True)
    harmonic = core.interpolate_new_values(v, f, result, v @ squash - v)
    assert np.abs(smooth - expected).max() < 0.01
    assert np.abs(harmonic - expected).max() > 5.0 * np.abs(smooth - expected).max()


def test_each_sheet_keeps_its_one_outer_border_and_every_other_loop_is_a_hole():
    # the CGAL terrain: 12 loops, of which 7 small holes wind like borders (slivers, folds)
    v, f = fuzz_run().generate.read_obj(DATA / "polygon_mesh.obj")
    flagged = [core.is_outer_border(v, f, lp) for lp in core.trace_loops(f)]
    assert sum(flagged) > 1
    result = core.fill_holes(v, f)
    skipped = [h for h in result.holes if h.status == core.SKIPPED]
    assert len(skipped) == 1 and skipped[0].reason == core.REASON_OUTER_BORDER
    assert skipped[0].boundary_edges == max(h.boundary_edges for h in result.holes)
    assert result.filled >= 10
    # each of the small holes that wind like borders asked for alone (one hole selected in
    # Blender) is still a hole, and the border asked for alone is still the border
    loops = core.trace_loops(f)
    for lp, is_flagged in zip(loops, flagged, strict=True):
        alone = core.fill_holes(v, f, loops=[lp]).holes[0]
        is_border = len(lp) == max(len(q) for q in loops)
        assert (alone.reason == core.REASON_OUTER_BORDER) == is_border, (len(lp), is_flagged, alone.reason)
    # a small separate sheet beside a holed one keeps its own border open
    v1, f1 = _hole_in_grid()
    island = remove_faces(v1, f1, lambda x, y, z: (x > 0.3) | (y > 0.3))
    both = core.fill_holes(np.vstack([v1, v1 + [3.0, 0.0, 0.0]]), np.vstack([f1, island + len(v1)]))
    island_loops = [h for h in both.holes if min(h.loop) >= len(v1)]
    assert [h.status for h in island_loops] == [core.SKIPPED]
    assert sorted(h.status for h in both.holes) == [core.FILLED, core.SKIPPED, core.SKIPPED]
    assert not any("island" in h.reason for h in both.holes)  # beside the hole, not inside


def test_a_hole_wrapping_most_of_the_way_round_an_open_tube_is_a_hole_and_its_ends_say_what_they_are():
    """An open tube (a scanned pipe or limb) with a hole 315° round its side: the side hole's
    rim faces face every way and its rim winds against their sum, as a border's does, yet the
    surface turns once round it, as round any hole (``core.loops.turning``). Before, it was
    skipped as an outer border while both ends were capped. The ends, round which the surface
    turns neither way, are filled with a note that says so."""
    v, f = open_tube(hole=(30, 40, 21))  # (21 of its 24 columns)
    loops = core.trace_loops(f)
    side = next(lp for lp in loops if len(lp) > 24)
    faces = f[np.isin(f, side).any(axis=1)]
    assert core.loops.turning(v, faces, side) == pytest.approx(1.0, abs=0.01)
    result = core.fill_holes(v, f)
    by_length = sorted(result.holes, key=lambda h: h.boundary_edges)
    assert [h.status for h in by_length] == [core.FILLED] * 3
    assert [h.boundary_edges for h in by_length] == [24, 24, len(side)]
    assert all(core.api.NOTE_TUBE_END in h.reason for h in by_length[:2]) and by_length[2].reason == ""
    # a flat sheet turns once round its hole and minus once round its border
    v1, f1 = _hole_in_grid()
    hole, border = sorted(core.trace_loops(f1), key=len)
    assert [round(core.loops.turning(v1, f1[np.isin(f1, lp).any(axis=1)], lp), 6) for lp in (hole, border)] == [1.0, -1.0]


def test_a_closed_fan_touching_a_border_vertex_does_not_turn_the_border_into_a_hole():
    """Found in review: two closed cones (loose debris) touching a sheet's border at one vertex
    add as many spokes as faces there, which the spoke count alone let through; their angles
    then made the border turn +0.84 instead of -1, and the border was taken for a hole (filling
    it failed, cutting through the sheet). The vertex has two fans: no turning is measured."""
    v, f = grid(10, 10)
    border = max(core.trace_loops(f), key=len)
    b = int(border[len(border) // 3])
    points, faces = [v], [f]
    for side in (1.0, -1.0):
        base = sum(len(p) for p in points)
        ring = [v[b] + [0.05 * np.cos(a), 0.05 * np.sin(a), 0.02 * side] for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)]
        points.append(np.array(ring + [v[b] + [0.0, 0.0, 0.3 * side]]))
        faces += [np.array([[b, base + i, base + (i + 1) % 6], [base + i, base + 6, base + (i + 1) % 6]]) for i in range(6)]
    vv, ff = np.vstack(points), np.vstack(faces)
    assert core.loops.turning(vv, ff[np.isin(ff, border).any(axis=1)], border) is None
    holes = core.fill_holes(vv, ff).holes
    assert [(h.boundary_edges, h.code) for h in holes] == [(len(border), "outer_border")]


def test_every_reason_the_engine_defines_has_a_code_and_the_reports_carry_it():
    """``HoleReport.code`` (``core.report.REASON_CODES``) is written out apart from the modules
    that give the reasons: each reason they define must open with one of its openings."""
    import string

    defined = {f"{module.__name__}.{name}": text for module in (core.api, core.hole, core.mirror, core.report)
               for name, text in vars(module).items()
               if (name.startswith("REASON_") or name == "REPEATED_LOOP") and isinstance(text, str)}
    assert len(defined) > 20
    for name, text in defined.items():
        fields = {field: 1 for _, field, _, _ in string.Formatter().parse(text) if field}
        assert core.report.reason_code(core.FAILED, text.format(**fields)) != "other", name
    v, f = _hole_in_grid()
    result = core.fill_holes(v, f)
    assert sorted(h.code for h in result.holes) == ["filled", "outer_border"]
    assert all(h.as_dict()["code"] == h.code for h in result.holes)
    too_large = core.fill_holes(v, f, options=core.FillOptions(max_hole_edges=10))
    assert sorted(h.code for h in too_large.holes) == ["outer_border", "too_large"]
    bad = v.copy()
    hole = min(core.trace_loops(f), key=len)
    bad[hole[1]] = bad[hole[0]]
    assert core.fill_holes(bad, f, loops=[hole]).holes[0].code == "zero_length_edge"
    bad[hole[1]] = np.nan
    assert core.fill_holes(bad, f, loops=[hole]).holes[0].code == "non_finite"
    assert core.fill_holes(v, f, loops=[hole[:2]]).holes[0].code == "too_few_points"


def test_a_loop_with_no_faces_around_it_is_filled_without_an_exception():
    # found in review: the fold test indexed an empty list of old faces
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 0], [6, 5, 0], [5, 6, 0]])
    result = core.fill_holes(v, np.array([[4, 5, 6]]), loops=[[0, 1, 2, 3]])
    assert result.holes[0].status == core.FILLED


def test_two_sheets_meeting_at_one_vertex_keep_both_borders_open():
    # found in review: the border of the smaller sheet (the same connected part) was filled
    va, fa = grid(4, 4)
    vb, fb = grid(3, 3)
    v = np.vstack([va, vb + [1.0, 1.0, 0.0]])
    f = np.vstack([fa, fb + len(va)])
    corner = len(va)  # the second sheet's (0, 0) corner lies on the first's (1, 1) corner
    f[f == corner] = len(va) - 1
    result = core.fill_holes(v, f)
    assert result.holes and all(h.status == core.SKIPPED for h in result.holes), \
        [(h.boundary_edges, h.status, h.reason) for h in result.holes]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_label_components_gives_each_part_its_smallest_id(seed):
    # random pairs, and a long chain over shuffled ids (where labels must travel far)
    rng = np.random.default_rng(seed)
    n = 3000
    a, b = rng.integers(0, n, 2000), rng.integers(0, n, 2000)
    chain = rng.permutation(n)
    a, b = np.concatenate([a, chain[:1000]]), np.concatenate([b, chain[1:1001]])
    parent = list(range(n))  # plain union-find as the reference

    def root(i: int) -> int:
        while parent[i] != i:
            i = parent[i]
        return i

    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        rx, ry = root(x), root(y)
        parent[max(rx, ry)] = min(rx, ry)
    expected = np.array([root(i) for i in range(n)])
    smallest = {int(r): int(np.flatnonzero(expected == r).min()) for r in np.unique(expected)}
    assert np.array_equal(core.loops.label_components(a, b, n), [smallest[int(r)] for r in expected])


@pytest.mark.parametrize("size", [1e-155, 1e-120, 1e160, 1e300])
def test_a_mesh_far_from_ordinary_sizes_is_filled_as_at_size_one(size):
    # (before: 1e-155 raised ZeroDivisionError, 1e-120 "does not flatten", 1e160 "zero-length rim edge")
    v, f, _ = ring_mesh(circle(24))
    at_one = core.fill_holes(v, f)
    with np.errstate(all="raise"):  # (no overflow or underflow on the way)
        result = core.fill_holes(v * size, f)
    assert [h.status for h in result.holes] == [h.status for h in at_one.holes]
    assert [h.triangles for h in result.holes] == [h.triangles for h in at_one.holes]
    assert np.abs(result.vertices).max() <= 2.0 * size
    # scaled by a power of two, the fill is the one at size one, digit for digit
    exact = core.fill_holes(v * 2.0**-70, f)
    assert np.array_equal(exact.triangles, at_one.triangles) and np.array_equal(exact.vertices * 2.0**70, at_one.vertices)


def test_a_loop_given_twice_is_filled_once():
    # (before: both copies were filled, two patches on one rim: edges with four faces)
    v, f, loop = ring_mesh(circle(16))
    for again in (loop, np.roll(loop, 5), loop[::-1]):
        result = core.fill_holes(v, f, loops=[loop, again])
        first, second = result.holes
        assert first.status == core.FILLED and second.status == core.SKIPPED
        assert second.reason.startswith(core.api.REPEATED_LOOP + "0,") and second.triangles == 0
        assert len(result.triangles) == first.triangles
    # with a mirror plane too, the report naming the loop the call gave
    plane = (np.array([10.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 1e-6)
    mirrored = core.fill_holes(v, f, loops=[loop, loop], planes=[plane])
    assert [h.status for h in mirrored.holes] == [core.FILLED, core.SKIPPED]
    assert mirrored.holes[1].reason.startswith(core.api.REPEATED_LOOP + "0,")
