"""Messy input at the engine level (issue 6): the engine fills it or says why, and never
damages the mesh. Every fill here goes through the fuzz suite's damage checks."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from checks import fuzz_run
from meshes import cracked_grid, grid, island_with_a_slit, pinched_grid, remove_faces, seamed_grid, slit_grid

import core
import core.pinches

_run = fuzz_run()
checks, generate = _run.checks, _run.generate


def fill_clean(v, f, **kw):
    """Fill and assert that nothing was damaged; returns the result."""
    v0, f0 = v.copy(), f.copy()
    result = core.fill_holes(v, f, **kw)
    problems = checks.check_unchanged(v, f, v0, f0) + checks.check_fill(v0, f0, result, traced=kw.get("loops") is None)
    assert problems == []
    return result


def reasons(result, status=None):
    return [h.reason for h in result.holes if status is None or h.status == status]


def remove_cells(nx, ny, cells, height=None):
    """A grid with the two triangles of each (i, j) cell removed."""
    v, f = generate.grid(nx, ny)
    if height is not None:
        v[:, 2] = height(v[:, 0], v[:, 1])
    cell = np.concatenate([np.arange(nx * ny), np.arange(nx * ny)])
    drop = np.isin(cell, [j * nx + i for i, j in cells])
    return v, f[~drop]


def interior_holes(result):
    return [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]


# --------------------------------------------------------------------------- pinched rims
def test_bow_tie_two_holes_touching_at_a_vertex_are_traced_and_filled_as_simple_loops():
    # cells (3,3) .. (4,4) and (5,5) .. (6,6) touch at the grid vertex (5, 5) only
    v, f = remove_cells(10, 10, [(3, 3), (4, 3), (3, 4), (4, 4), (5, 5), (6, 5), (5, 6), (6, 6)])
    pinch = 5 * 11 + 5
    loops = core.trace_loops(f)
    through = [lp for lp in loops if pinch in lp]
    assert len(through) == 2 and all(len(np.unique(lp)) == len(lp) == 8 for lp in through)
    result = fill_clean(v, f)
    holes = interior_holes(result)
    assert [h.status for h in holes] == ["filled", "filled"]


def test_hole_touching_itself_at_a_vertex_is_split_into_simple_loops():
    v, f = remove_cells(10, 10, [(3, 3), (4, 3), (5, 3), (5, 4), (5, 5), (4, 5), (3, 5), (2, 4)])
    for lp in core.trace_loops(f):
        assert len(np.unique(lp)) == len(lp)


ISLAND_BUG = ("BUG island: a hole around an island (kept faces inside it, here attached at one vertex) is "
              "filled as a disk over the island: the outer loop's patch reuses the island's edges and overlaps "
              "its faces; api.py does not detect loops nested inside a hole")


def test_hole_around_an_island_pinched_at_a_vertex_does_not_damage():
    # an L of cells whose ends meet diagonally at one vertex around a kept cell: the boundary
    # passes the pinch twice; every traced loop is simple and the fill damages nothing
    cells = [(3, 3), (4, 3), (5, 3), (5, 4), (5, 5), (4, 5), (3, 5), (2, 4)]
    v, f = remove_cells(10, 10, cells)
    for lp in core.trace_loops(f):
        assert len(np.unique(lp)) == len(lp)
    result = fill_clean(v, f)
    assert all(h.status == "filled" or h.reason for h in result.holes)


# --------------------------------------------------------------------------- non-manifold
def test_non_manifold_edge_at_the_rim_fails_with_a_reason_and_other_holes_fill():
    v, f = remove_cells(12, 12, [(3, 3), (4, 3), (8, 8)])
    a, c = 3 * 13 + 3, 2 * 13 + 3  # an interior edge from the first hole's rim vertex a
    v = np.vstack([v, [[0.28, 0.24, 0.3]]])
    f = np.vstack([f, [[a, c, len(v) - 1]]])  # a third face on that edge: a fin
    assert len(core.nonmanifold_edges(f)) == 1
    result = fill_clean(v, f)
    holes = interior_holes(result)
    assert any("non-manifold" in h.reason for h in holes if h.status != "filled")
    assert any(h.status == "filled" and h.boundary_edges == 4 for h in holes)


@pytest.mark.parametrize("count", [1, 7, 60])
def test_the_faces_wound_against_their_part_are_its_smaller_share(count):
    v, f = grid(12, 12)
    f2 = f + len(v)  # a second part, turned over in a different way
    rng = np.random.default_rng(count)
    pick = rng.choice(len(f), count, replace=False)
    pick2 = rng.choice(len(f), len(f) - count, replace=False)  # most of it
    both = np.vstack([f, f2])
    both[pick] = both[pick][:, ::-1]
    both[len(f) + pick2] = both[len(f) + pick2][:, ::-1]
    turned = core.loops.wound_against(both)
    expected = np.zeros(2 * len(f), dtype=bool)
    expected[pick] = True
    expected[len(f):] = True
    expected[len(f) + pick2] = False  # (of the second part, the few not turned are the odd ones)
    assert np.array_equal(turned, expected)
    assert not core.loops.wound_against(np.vstack([f, f2])).any()
    # at a tie, the faces wound against the part's lowest face
    half = f.copy()
    half[1::2] = half[1::2, ::-1]
    assert np.array_equal(np.flatnonzero(core.loops.wound_against(half)), np.arange(1, len(f), 2))


def test_a_hole_whose_rim_has_a_face_turned_over_is_filled_as_the_surface_around_is_wound():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5), (5, 5)])
    hole = min(core.trace_loops(f), key=len)
    at = np.flatnonzero(np.isin(f, hole).any(axis=1))[[0, 5]]  # two faces on the hole's rim
    border = max(core.trace_loops(f), key=len)
    by_border = np.flatnonzero(np.isin(f, border).any(axis=1))[:1]  # and one by the outer border
    turned = f.copy()
    turned[at] = turned[at, ::-1]  # turned over: their edges now run the same way as their neighbours'
    turned[by_border] = turned[by_border, ::-1]
    result = fill_clean(v, turned)
    (filled,) = interior_holes(result)
    assert filled.status == core.FILLED and filled.boundary_edges == len(hole)
    assert core.api.NOTE_TURNED in filled.reason
    assert np.array_equal(result.turned, np.sort(np.concatenate([at, by_border])))
    (outer,) = [h for h in result.holes if h.status != core.FILLED]  # (left open: no patch to note)
    assert outer.reason == core.REASON_OUTER_BORDER, outer.reason
    # the patch is the one the mesh wound alike gets, and the faces turned over are as they were
    same = core.fill_holes(v, f)
    assert np.array_equal(result.triangles, same.triangles) and np.allclose(result.vertices, same.vertices)
    # ... also with the loop given the other way round: traced on a mesh where the two were the
    # right ones (here every other face is turned over, and the engine takes the two to be)
    most = f[:, ::-1].copy()
    most[at] = f[at]
    again = fill_clean(v, most, loops=[hole])
    assert again.holes[0].status == core.FILLED
    assert core.api.NOTE_TURNED in again.holes[0].reason


def _directed_twice(f):
    """The directed edges that two faces of ``f`` run the same way."""
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, counts = np.unique(he, axis=0, return_counts=True)
    return int(np.count_nonzero(counts > 1))


def test_a_hole_in_a_region_turned_over_gets_a_patch_wound_as_the_faces_round_it():
    # the faces round the hole (a minority of the sheet) are turned over: the patch agrees with
    # them, not with the sheet beyond, so that it meets every face it touches the right way
    v, f = remove_cells(14, 14, [(6, 6), (7, 6), (6, 7), (7, 7)])
    centre = v[f].mean(axis=1)[:, :2]
    region = np.flatnonzero(np.abs(centre - 0.5).max(axis=1) < 0.25)
    turned = f.copy()
    turned[region] = turned[region, ::-1]
    result = fill_clean(v, turned)
    (filled,) = interior_holes(result)
    assert filled.status == core.FILLED and core.api.NOTE_TURNED_ROUND in filled.reason
    assert np.array_equal(result.turned, region)
    assert _directed_twice(np.vstack([turned, result.triangles])) == _directed_twice(turned)
    # the same patch as the mesh wound alike gets, turned over
    same = core.fill_holes(v, f)
    assert np.array_equal(result.triangles, same.triangles[:, ::-1]) and np.allclose(result.vertices, same.vertices)
    # one face turned at the rim leaves the patch wound as the others
    one = f.copy()
    at = np.flatnonzero(np.isin(f, filled.loop).any(axis=1))[:1]
    one[at] = one[at, ::-1]
    again = fill_clean(v, one)
    (hole,) = interior_holes(again)
    assert core.api.NOTE_TURNED in hole.reason and core.api.NOTE_TURNED_ROUND not in hole.reason
    assert np.array_equal(again.triangles, same.triangles)


def test_holes_on_both_halves_of_a_sheet_half_turned_over_each_agree_with_their_rims():
    v, f = remove_cells(16, 8, [(3, 3), (4, 3), (3, 4), (4, 4), (11, 3), (12, 3), (11, 4), (12, 4)])
    left = np.flatnonzero(v[f].mean(axis=1)[:, 0] < 0.5)
    half = f.copy()
    half[left] = half[left, ::-1]  # (exactly half: the faces against the lowest face are the turned ones)
    result = fill_clean(v, half)
    holes = interior_holes(result)
    assert [h.status for h in holes] == [core.FILLED, core.FILLED]
    assert _directed_twice(np.vstack([half, result.triangles])) == _directed_twice(half)
    assert sum(core.api.NOTE_TURNED_ROUND in h.reason for h in holes) == 1


def moebius_band(around: int = 40, across: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A Moebius band of ``around`` x ``across`` cells, each cut in two triangles: no winding
    makes its faces agree (across the join, one edge of each pair runs the same way)."""
    rows = across + 1
    t = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    s = np.linspace(-0.4, 0.4, rows)
    a, w = np.meshgrid(t, s, indexing="ij")
    v = np.stack([np.cos(a) * (1 + w * np.cos(a / 2)), np.sin(a) * (1 + w * np.cos(a / 2)),
                  w * np.sin(a / 2)], axis=-1).reshape(-1, 3)
    f = []
    for i in range(around):
        for j in range(across):
            p, q = i * rows + j, i * rows + j + 1
            if i + 1 < around:
                r, u = (i + 1) * rows + j, (i + 1) * rows + j + 1
            else:  # the join: the band comes back turned over
                r, u = across - j, across - j - 1
            f += [[p, r, q], [q, r, u]]
    return v, np.array(f, dtype=np.int64)


def test_a_rim_face_on_a_band_that_no_winding_makes_agree_is_named_as_such():
    around, across = 40, 6
    v, f = moebius_band(around, across)
    assert not core.loops.wound_against(f).any()  # (no face can be said to be the turned one)

    def cells(i, js):  # the two faces of each cell (i, j), as moebius_band lists them
        return [2 * (i * across + j) + k for j in js for k in (0, 1)]

    # two holes of two by two cells: one at the join, one a quarter of the way round
    drop = cells(around - 1, (2, 3)) + cells(0, (2, 3)) + cells(10, (2, 3)) + cells(11, (2, 3))
    result = fill_clean(v, np.delete(f, drop, axis=0))
    # the one away from the join is filled; at the join the boundary runs on along edges two
    # faces run the same way, and the loops there fail, saying so
    assert [h.boundary_edges for h in result.holes if h.status == core.FILLED] == [8]
    failed = [h.reason for h in result.holes if h.status == core.FAILED]
    assert failed and all("wound against their neighbours" in r and "no winding makes them agree" in r for r in failed)


CHORD_BUG = ("BUG chord: the patch connects two rim vertices that are already joined by an edge of the mesh "
             "(a face glued into the hole, or a hole wrapping round a thin part): the new triangles reuse that "
             "edge, giving an edge with 3-4 faces and a half-edge used twice")


def test_face_sticking_into_the_hole_does_not_make_the_patch_reuse_its_edge():
    v, f = remove_cells(12, 12, [(3, 3), (4, 3)])
    a, b = 3 * 13 + 3, 3 * 13 + 4  # the hole's bottom edge; the old face below uses (b, a)
    v = np.vstack([v, [[0.28, 0.24, 0.3]]])
    f = np.vstack([f, [[a, b, len(v) - 1]]])  # a flap on the rim edge, inside the hole
    fill_clean(v, f)


def test_fin_makes_an_open_chain_reported_not_a_crash():
    v, f = remove_cells(8, 8, [(3, 3), (4, 3)])
    a, c = 3 * 9 + 3, 2 * 9 + 3  # interior edge below the hole's rim vertex a
    v = np.vstack([v, [[0.4, 0.3, 0.2]]])
    f = np.vstack([f, [[c, a, len(v) - 1]]])
    result = fill_clean(v, f)
    assert any(h.status == "failed" and "non-manifold" in h.reason for h in result.holes)


def test_non_manifold_vertex_near_the_hole_does_not_stop_the_fill():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4)])
    # a second sheet touching the first at one vertex two rings away from the hole
    touch = 2 * 11 + 2
    extra = np.array([[0.2, 0.2, 0.0], [0.2, 0.3, 0.5], [0.1, 0.2, 0.5]])
    extra[0] = v[touch]
    v2 = np.vstack([v, extra[1:]])
    f2 = np.vstack([f, [[touch, len(v), len(v) + 1]]])
    result = fill_clean(v2, f2)
    assert any(h.status == "filled" and h.boundary_edges == 6 for h in result.holes)


def test_loose_vertices_near_the_hole_change_nothing():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5)])
    base = fill_clean(v, f)
    loose = np.vstack([v, [[0.45, 0.45, 0.0], [0.5, 0.5, 0.01]]])  # inside the hole, unused
    result = fill_clean(loose, f)
    assert np.array_equal(result.triangles, base.triangles)
    assert np.allclose(result.vertices, base.vertices)


# --------------------------------------------------------------------------- degenerate
def test_outer_borders_lying_on_each_other_at_an_unmerged_seam_say_so():
    # a sheet exported in two pieces, the seam between them running border to border through a
    # hole: the hole is part of both pieces' borders, left open with them; the reports say why
    # (before: two outer borders, nothing more)
    v, f = remove_cells(30, 30, [(i, j) for i in range(10, 14) for j in range(10, 14)])
    column = [j * 31 + 12 for j in range(31)]
    v = np.vstack([v, v[column]])
    twin = dict(zip(column, range(31 * 31, 31 * 31 + 31), strict=True))
    right = v[f].mean(axis=1)[:, 0] > 12 / 30
    f = f.copy()
    f[right] = np.vectorize(lambda i: twin.get(int(i), int(i)))(f[right])
    result = fill_clean(v, f)
    assert [h.status for h in result.holes] == [core.SKIPPED, core.SKIPPED]
    for h in result.holes:
        assert h.reason.startswith(core.REASON_OUTER_BORDER)
        assert core.api.NOTE_BORDER_SEAM.format(count=30 - 4) in h.reason, h.reason  # (the 4 across the hole on no face)
    plain = fill_clean(*remove_cells(30, 30, [(i, j) for i in range(10, 14) for j in range(10, 14)]))
    assert all("unmerged seam" not in h.reason for h in plain.holes)


def test_an_open_sheet_s_outer_border_asked_for_fails_saying_why():
    # (before: only "the patch would cut through the mesh around the hole", as if it were a hole)
    v, f = grid(15, 15, height=lambda x, y: 0.1 * x * y)
    (border,) = core.fill_holes(v, f, options=core.FillOptions(fill_outer_border=True)).holes
    assert border.status == core.FAILED and border.reason.endswith(core.api.NOTE_BORDER_CAP)
    # with a hole in it: the hole is filled, the border fails so
    holed = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5), (5, 5)])
    outer, hole = sorted(core.fill_holes(*holed, options=core.FillOptions(fill_outer_border=True)).holes,
                         key=lambda h: -h.boundary_edges)
    assert hole.status == core.FILLED and outer.status == core.FAILED and outer.reason.endswith(core.api.NOTE_BORDER_CAP)


def test_duplicate_rim_vertex_and_zero_length_rim_edge_are_reported():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5), (5, 5)])
    a, b = 4 * 11 + 4, 4 * 11 + 5  # neighbours on the rim
    v = v.copy()
    v[b] = v[a]
    result = fill_clean(v, f)
    bad = [h for h in interior_holes(result) if h.status != "filled"]
    assert bad and all(("zero-length" in h.reason) or ("coincident" in h.reason) for h in bad)
    # (what to do about it, as the coincident points' reason says)
    zero = [h for h in bad if "zero-length" in h.reason]
    assert zero and all("merging by distance joins them" in h.reason for h in zero)


def test_unwelded_duplicate_vertices_on_the_rim_are_filled_or_reported():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5), (5, 5)])
    a = 4 * 11 + 6
    v = np.vstack([v, v[a]])
    faces = np.flatnonzero((f == a).any(axis=1))
    f = f.copy()
    f[faces[:2]] = np.where(f[faces[:2]] == a, len(v) - 1, f[faces[:2]])
    result = fill_clean(v, f)
    assert all(h.status == "filled" or h.reason for h in result.holes)


def _merged(faces: np.ndarray, welds: np.ndarray) -> np.ndarray:
    remap = np.arange(int(faces.max()) + 1)
    remap[welds[:, 0]] = welds[:, 1]
    return remap[faces]


def test_a_vertex_split_in_two_at_a_pinch_is_listed_for_merging_and_the_merge_closes_the_holes():
    n = 8
    v, f, vertex, copy = pinched_grid(n)
    assert len([lp for lp in core.trace_loops(f) if vertex in lp and copy in lp]) == 1

    result = fill_clean(v, f)

    holes = interior_holes(result)
    assert len(holes) == 2 and all(h.status == "filled" for h in holes)
    assert all(f"split at coincident vertices {vertex} and {copy}" in h.reason for h in holes)
    assert result.welds.tolist() == [[copy, vertex]]
    assert all(h.welds == [[copy, vertex]] for h in holes)
    merged = _merged(np.vstack([f, result.triangles]), result.welds)
    edges = np.vstack([merged[:, [0, 1]], merged[:, [1, 2]], merged[:, [2, 0]]])
    assert len(np.unique(edges, axis=0)) == len(edges), "a directed edge twice: winding or duplicates"
    assert np.all((merged != np.roll(merged, 1, axis=1)).all(axis=1)), "a face with a repeated vertex"
    _, uses = np.unique(np.sort(edges, axis=1), axis=0, return_counts=True)
    assert (uses == 1).sum() == 4 * n, "only the sheet's outer border stays open"
    assert uses.max() == 2


def test_without_weld_pinches_nothing_is_listed_and_the_seam_stays_open():
    n = 8
    v, f, vertex, copy = pinched_grid(n)

    result = fill_clean(v, f, options=core.FillOptions(weld_pinches=False))

    assert all(h.status == "filled" for h in interior_holes(result))
    assert result.welds.shape == (0, 2)
    every = np.vstack([f, result.triangles])
    edges = np.sort(np.vstack([every[:, [0, 1]], every[:, [1, 2]], every[:, [2, 0]]]), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    # each part closes across the pair: one edge to the vertex where the mesh has one to its copy
    assert (uses == 1).sum() == 4 * n + 4


@pytest.mark.parametrize("towards", [-53.13, 30.0, 60.0, 240.0])
def test_a_pinch_whose_two_vertices_lie_apart_is_split_there_and_closed_by_slivers(monkeypatch, towards):
    """The pinched sheet with the copy nudged off its vertex by 2 % of an edge (as a scan's
    processing or an export leaves duplicates), in several directions (degrees in the sheet):
    the loop is split at the pair as at coincident vertices, each part's patch gets the sliver
    that closes its side of the gap (the two share the edge between the pair), so only the
    sheet's border stays open, nothing is listed for merging and no vertex moves. Each sliver
    lies along the faces beside it: of a part's two ways to close the gap, the other folds back
    over the face across its edge (on the curved sheet a test for crossing faces misses that).
    Each report's loop is the border its patch closes."""
    n = 8
    v, f, vertex, copy = pinched_grid(n)
    v[copy] += np.array([np.cos(np.radians(towards)), np.sin(np.radians(towards)), 0.0]) * 0.02 / n

    result = fill_clean(v, f)  # (the fuzz suite's checks: borders, winding, no crossing, nothing moved)

    holes = interior_holes(result)
    assert len(holes) == 2 and all(h.status == "filled" for h in holes)
    assert all(f"split at near-coincident vertices {vertex} and {copy} (2.0% of a rim edge apart" in h.reason
               for h in holes)
    assert all({vertex, copy} <= set(h.loop) and h.boundary_edges == 9 for h in holes)
    assert result.welds.shape == (0, 2)
    every = np.vstack([f, result.triangles])
    edges = np.sort(np.vstack([every[:, [0, 1]], every[:, [1, 2]], every[:, [2, 0]]]), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    assert (uses == 1).sum() == 4 * n and uses.max() == 2
    slivers = [t for t in result.triangles.tolist() if vertex in t and copy in t]
    assert len(slivers) == 2 and all(max(t) < len(v) for t in slivers)
    for t in slivers:
        beside = [g for g in f.tolist() if len(set(g) & set(t)) == 2]
        assert beside and all(_unit_normal(v, t) @ _unit_normal(v, g) > 0.9 for g in beside)
    # without the split the loop is one figure of eight with a neck 2 % of an edge wide
    monkeypatch.setattr(core.pinches, "PINCH_GAP", 0.0)
    whole = fill_clean(v, f)
    assert [h.boundary_edges for h in interior_holes(whole)] == [16]
    assert not any("near-coincident" in h.reason for h in whole.holes)


def _unit_normal(v: np.ndarray, tri: list[int]) -> np.ndarray:
    n = np.cross(v[tri[1]] - v[tri[0]], v[tri[2]] - v[tri[0]])
    return n / np.linalg.norm(n)


def test_a_near_pinch_whose_faces_already_overlap_fails_with_the_reason():
    """The copy pushed 2 % of an edge into the faces of the other vertex: the input overlaps at
    the pinch, and each way to close either part's gap folds back over a face beside it. Both
    parts fail and say so; the mesh gets nothing."""
    n = 8
    v, f, vertex, copy = pinched_grid(n)
    v[copy] += np.array([np.cos(np.radians(135.0)), np.sin(np.radians(135.0)), 0.0]) * 0.02 / n

    result = core.fill_holes(v, f)

    holes = interior_holes(result)
    assert len(holes) == 2 and all(h.status == core.FAILED and "folds back over the face beside it" in h.reason
                                   for h in holes)
    assert len(result.triangles) == 0


def test_near_rim_points_are_found_as_a_pairwise_search_finds_them():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = rng.uniform(size=(300, 3)) * [1.0, 1.0, 0.05]
        p[rng.integers(300, size=40)] = p[rng.integers(300, size=40)] + rng.normal(scale=0.0005, size=(40, 3))
        edge = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
        local = np.minimum(edge, np.roll(edge, 1))
        gap = np.linalg.norm(p[:, None] - p[None], axis=2)
        limit = core.pinches.PINCH_GAP * np.minimum(local[:, None], local[None])
        i, j = np.nonzero((gap < limit) & (gap > 0.0))
        expected = sorted((int(a), int(b)) for a, b in zip(i, j, strict=True) if a < b)
        assert core.pinches.near_pairs(p, edge) == expected
    # a slot: two straight sides across its long axis, each a row of points at one place along it
    side = np.linspace(0.0, 1.0, 200, endpoint=False)
    long = np.linspace(0.0, 30.0, 120, endpoint=False)
    p = np.vstack([np.c_[long, 0 * long], np.c_[30 + 0 * side, side], np.c_[30 - long, 1 + 0 * long],
                   np.c_[0 * side, 1 - side]])
    p = np.c_[p, np.zeros(len(p))]
    p[130] = p[400] + [0.0002, 0.0, 0.0]  # a point of one short side moved next to one of the other
    edge = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    local = np.minimum(edge, np.roll(edge, 1))
    gap = np.linalg.norm(p[:, None] - p[None], axis=2)
    i, j = np.nonzero((gap < core.pinches.PINCH_GAP * np.minimum(local[:, None], local[None])) & (gap > 0.0))
    assert core.pinches.near_pairs(p, edge) == sorted((int(a), int(b)) for a, b in zip(i, j, strict=True) if a < b)
    # a flat rim (every point at one height) with one far point: its two long edges widen the
    # reach of it and its neighbours only
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    p = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    p[100] *= 3.0
    p[300] = p[50] + [0.001, 0.0, 0.0]
    edge = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    assert core.pinches.near_pairs(p, edge) == [(50, 300)]


def test_a_merge_that_would_double_an_edge_or_a_face_is_not_listed():
    from core.pinches import weld_is_clean
    from core.surroundings import Mesh

    none = np.zeros((0, 3), dtype=np.int64)  # no patches

    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0], [1, 1, 0], [0, 0, 0], [-1, 1, 0]], dtype=float)
    apart = Mesh(v, np.array([[0, 1, 2], [3, 2, 4]]))
    assert weld_is_clean(apart, [(0, 3)], none)  # two faces meeting along edge (0, 2)
    same_way = Mesh(v, np.array([[0, 1, 2], [3, 1, 2]]))
    assert not weld_is_clean(same_way, [(0, 3)], none)  # both faces would be (0, 1, 2)
    opposite = Mesh(v, np.array([[0, 1, 2], [3, 2, 1]]))
    assert not weld_is_clean(opposite, [(0, 3)], none)  # Blender's merge would delete one of them
    shared = Mesh(v, np.array([[0, 1, 3]]))
    assert not weld_is_clean(shared, [(0, 3)], none)  # the face would lose a corner
    # three copies at one point, each pair fine alone, all three onto one vertex not
    three = Mesh(v, np.array([[0, 1, 2], [3, 2, 4], [5, 2, 6]]))
    assert weld_is_clean(three, [(0, 3)], none) and weld_is_clean(three, [(0, 5)], none)
    assert not weld_is_clean(three, [(0, 3), (0, 5)], none)  # edge (0, 2) would get three faces


@pytest.mark.parametrize("seed", [247, 719])
def test_a_rim_that_flattens_in_no_frame_is_split_along_a_chord_and_filled(seed):
    # fuzz cases (torus, a hole of 11 / 33 edges) whose rim is a simple polygon in no projection
    # and in no development (case 197's 72-edge hole was one too, until faces hanging into it at
    # a rim vertex, which its patch lay over, failed it: core.api.REASON_HANGING)
    case = generate.make_case(seed)
    options = core.FillOptions(**case.options)

    result = fill_clean(case.vertices, case.triangles, options=options)

    split = [h for h in result.holes if h.fallbacks["chord_split"]]
    assert split and all(h.status == core.FILLED and "split along a chord" in h.reason for h in split)
    assert all(h.triangles > 0 and h.min_angle_deg is not None and "+" in h.frame for h in split)
    unsplit = core.fill_holes(case.vertices, case.triangles,
                              options=replace(options, chord_split=False, circle_frame=False))
    for h in split:
        assert unsplit.holes[h.index].status == core.FAILED
        assert unsplit.holes[h.index].reason == core.hole.REASON_NO_FRAME


@pytest.mark.parametrize(("seed", "reason"), [(164, "REASON_NO_FRAME"), (38, "REASON_CUTS")])
def test_a_hole_nothing_else_fills_is_filled_in_a_circle_frame(seed, reason):
    # fuzz cases on coarse tori (19 and 29 rim edges): no frame shows the rim as a simple polygon
    # and no chord split helps / every patch in every frame would cut through the mesh; laid out
    # on a circle, the rim gets a patch that is clean in 3D. (With one edge length over the
    # hole: graded to the rim, the patch of seed 38 fits in a developed frame already. Seed
    # 164's hole fills in a plane that sees some of the faces round it from behind, without
    # those planes only in the circle.)
    case = generate.make_case(seed)
    options = core.FillOptions(**case.options, sizing="uniform", overhung_planes=False)

    result = fill_clean(case.vertices, case.triangles, options=options)

    circled = [h for h in result.holes if h.fallbacks["circle_frame"]]
    assert circled and all(h.status == core.FILLED and h.frame == "circle" for h in circled)
    assert all(h.new_vertices > 0 and h.min_angle_deg >= core.hole.CIRCLE_MIN_ANGLE_DEG for h in circled)
    without = core.fill_holes(case.vertices, case.triangles, options=replace(options, circle_frame=False))
    for h in circled:
        assert without.holes[h.index].status == core.FAILED
        assert without.holes[h.index].reason.startswith(getattr(core.hole, reason))


def test_a_numerical_failure_in_the_circle_frame_leaves_the_hole_s_own_reason(monkeypatch):
    case = generate.make_case(164)
    options = core.FillOptions(**case.options)
    without = core.fill_holes(case.vertices, case.triangles, options=replace(options, circle_frame=False))
    fill_in_frame = core.hole._fill_in_frame

    def failing(mesh, loop, opts, report, first_new, prior, frame, faces, islands=None):
        if frame.kind == "circle":
            report.fallbacks["merged"] += 99  # (changes the circle attempt would leave behind)
            raise np.linalg.LinAlgError("singular")
        return fill_in_frame(mesh, loop, opts, report, first_new, prior, frame, faces, islands)

    monkeypatch.setattr(core.hole, "_fill_in_frame", failing)
    result = core.fill_holes(case.vertices, case.triangles, options=options)
    for got, expected in zip(result.holes, without.holes, strict=True):
        assert (got.status, got.reason, got.fallbacks) == (expected.status, expected.reason, expected.fallbacks)


def test_a_rim_folded_onto_itself_gets_no_circle_patch(monkeypatch):
    """A noisy 3-edge hole folded flat in 3D (fuzz seed 23, sphere), the border of one face: it
    is skipped as such (its patch would lie on that face). Asked to fill it all the same, the
    circle shows it as a round triangle, but its one possible patch is a sliver with a 0° angle,
    so it is refused."""
    case = generate.make_case(23)
    options = core.FillOptions(**case.options)
    hole = core.fill_holes(case.vertices, case.triangles, options=options).holes[0]
    assert hole.boundary_edges == 3 and hole.status == core.SKIPPED and hole.reason == core.api.REASON_LONE_FACE
    monkeypatch.setattr(core.api, "on_old_faces", lambda mesh, tris: np.zeros(0, dtype=np.int64))
    hole = core.fill_holes(case.vertices, case.triangles, options=options).holes[0]
    assert hole.status == core.FAILED
    assert hole.reason == core.hole.REASON_NO_FRAME and hole.fallbacks["circle_frame"] == 0
    monkeypatch.setattr(core.hole, "CIRCLE_MIN_ANGLE_DEG", -1.0)  # the guard off: the sliver
    sliver = core.fill_holes(case.vertices, case.triangles, options=options).holes[0]
    assert sliver.status == core.FILLED and sliver.fallbacks["circle_frame"] == 1
    assert sliver.min_angle_deg < 0.5


def test_the_border_of_a_loose_triangle_is_not_filled_with_a_second_face_on_it():
    """A triangle that touches the mesh at one vertex only: its three open edges form a loop
    like a small hole's, but the one triangle that closes it would lie on the face itself (an
    edge loop Blender cannot fill: the face exists). The loop is skipped with the reason, also
    when asked for by hand; the real hole beside it is filled."""
    v, f = grid(6, 6)
    c = v[f].mean(axis=1)
    hole = (np.abs(c[:, 0] - 0.5) < 0.2) & (np.abs(c[:, 1] - 0.5) < 0.2)
    f = f[~hole]
    corner = int(np.argmax(v[:, 0] + v[:, 1]))  # the sheet's corner (1, 1)
    v = np.vstack([v, [[1.2, 1.0, 0.0], [1.1, 1.2, 0.0]]])
    loose = [corner, len(v) - 2, len(v) - 1]
    f = np.vstack([f, [loose]])

    result = fill_clean(v, f)

    lone = [h for h in result.holes if set(h.loop) == set(loose)]
    assert len(lone) == 1 and lone[0].status == core.SKIPPED and lone[0].reason == core.api.REASON_LONE_FACE
    assert [h.status for h in interior_holes(result) if h is not lone[0]] == [core.FILLED]
    asked = core.fill_holes(v, f, loops=[lone[0].loop])
    assert asked.holes[0].status == core.SKIPPED and len(asked.triangles) == 0


@pytest.mark.parametrize(("seed", "reason"), [(45, "REASON_STUCK"), (30, "REASON_CUTS")])
def test_a_hole_the_front_or_the_shapes_cannot_close_is_split_along_a_chord_once(seed, reason):
    # fuzz case 45 (the elephant, noisy): a twelve-edge hole where the front gets stuck in every
    # frame; case 30 (the elephant): a 12-edge hole whose every shape cuts through the mesh.
    # (Case 171's 26-edge hole on a noisy torus was one too, until developed holes could start
    # from the thin plate: it fills unsplit now; so was case 238's 28-edge hole on a grid, until
    # a face hanging into it at a rim vertex, which its patch lay over, failed it.)
    case = generate.make_case(seed)
    options = core.FillOptions(**case.options)

    result = fill_clean(case.vertices, case.triangles, options=options)
    unsplit = core.fill_holes(case.vertices, case.triangles,
                              options=replace(options, chord_split=False, circle_frame=False))

    rescued = [h for h in result.holes if unsplit.holes[h.index].reason.startswith(getattr(core.hole, reason))
               and h.status == core.FILLED]
    assert rescued and all(h.fallbacks["chord_split"] == 1 and "split along a chord" in h.reason for h in rescued)


def test_zero_area_face_on_the_rim():
    v, f = remove_cells(10, 10, [(4, 4), (5, 4), (4, 5), (5, 5)])
    a, b = 4 * 11 + 5, 4 * 11 + 4  # the rim half-edge (a, b) runs along the bottom of the hole
    he = set(map(tuple, checks.halfedges(f).tolist()))
    if (a, b) in he:
        a, b = b, a
    v = np.vstack([v, 0.5 * (v[a] + v[b])])
    f = np.vstack([f, [[b, a, len(v) - 1]]])  # collinear apex: zero area, on the rim
    result = fill_clean(v, f)
    assert all(h.status == "filled" or h.reason for h in result.holes)


def test_two_holes_sharing_a_vertex_on_a_sphere():
    v, f = generate.sphere(16, 24)
    # the two triangles of one quad, and the two of the quad diagonally across one vertex
    ring = 5 * 24
    quad = lambda i, j: [ring + i * 24 + j, ring + i * 24 + j + 1]  # noqa: E731
    faces = np.flatnonzero(np.isin(np.arange(len(f)), [2 * (5 * 24 + 3), 2 * (5 * 24 + 3) + 1,
                                                        2 * (6 * 24 + 4), 2 * (6 * 24 + 4) + 1]))
    assert quad(0, 0)
    f2 = np.delete(f, faces, axis=0)
    loops = core.trace_loops(f2)
    assert all(len(np.unique(lp)) == len(lp) for lp in loops)
    result = fill_clean(v, f2)
    assert result.holes and all(h.status == "filled" for h in result.holes)


# --------------------------------------------------------------------------- islands
def _flat_island():
    ring = [(i, j) for i in range(2, 8) for j in range(2, 8) if not (4 <= i <= 5 and 4 <= j <= 5)]
    return remove_cells(10, 10, ring)


def _curved_island():
    # an annular hole in a gently curved sheet: the disk in its middle is a separate piece
    v, f = grid(16, 16, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    return v, remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.25) < 0.1)


def _hole_and_island(result):
    island = [h for h in result.holes if "the border of an island inside hole" in h.reason]
    hole = [h for h in result.holes if "island" in h.reason and h not in island]
    assert len(island) == 1 and len(hole) == 1
    return hole[0], island[0]


@pytest.mark.parametrize("make", [_flat_island, _curved_island])
def test_a_hole_with_an_island_is_filled_as_the_band_that_joins_the_island(make):
    v, f = make()
    assert len(core.trace_loops(f)) == 3  # outer border, the hole's rim, the island's rim
    result = fill_clean(v, f)  # (the checks follow the patch's border round the island too)
    hole, island = _hole_and_island(result)
    assert hole.status == island.status == core.FILLED
    assert hole.islands == [island.index]
    assert f"the patch joins the island inside (its border is loop {island.index})" in hole.reason
    assert f"the border of an island inside hole {hole.index}" in island.reason
    assert island.triangles == 0 and island.min_angle_deg is None  # its figures are the hole's
    # only the sheet's outer border stays open: the island is part of the surface now
    after = core.trace_loops(np.vstack([f, result.triangles]))
    assert [len(lp) for lp in after] == [max(h.boundary_edges for h in result.holes)]
    # every patch vertex lies between the island's border and the rim, seen from above
    new_xy = result.vertices[:, :2]
    assert np.all(core.loops.points_inside(new_xy, v[hole.loop][:, :2]))
    assert not np.any(core.loops.points_inside(new_xy, v[island.loop][:, :2]))
    assert hole.min_angle_deg > 15.0


@pytest.mark.parametrize("make", [_flat_island, _curved_island])
def test_an_island_inside_a_hole_asked_for_alone_is_joined(make):
    # the hole's rim given alone (its one loop selected): the island's border follows it among
    # the reports, and the patch is the one every loop traced gets (before: the patch was laid
    # over the island, and failed for cutting through it)
    v, f = make()
    everything = core.fill_holes(v, f)
    hole_all, _ = _hole_and_island(everything)
    result = fill_clean(v, f, loops=[np.asarray(hole_all.loop)])
    assert len(result.holes) == 2
    hole, island = result.holes
    assert hole.status == island.status == core.FILLED and hole.islands == [1]
    assert sorted(island.loop) == sorted(everything.holes[hole_all.islands[0]].loop)
    assert np.array_equal(result.triangles, everything.triangles) and np.allclose(result.vertices, everything.vertices)
    # not joined when asked not to: the island is not reported (and the patch passes it by, or
    # fails for meeting it)
    apart = core.fill_holes(v, f, loops=[np.asarray(hole_all.loop)], options=core.FillOptions(join_islands=False))
    assert len(apart.holes) == 1 and apart.holes[0].islands == []
    # only the loops allowed are joined (the add-on allows the visible ones)
    kept = core.fill_holes(v, f, loops=[np.asarray(hole_all.loop)], island_loops=[])
    assert len(kept.holes) == 1 and kept.holes[0].status == core.FAILED and len(kept.triangles) == 0
    assert "may not be joined" in kept.holes[0].reason  # (nor a patch laid over it)
    # island loops given backwards are taken round, as loops are
    island_loop = np.asarray(everything.holes[hole_all.islands[0]].loop)
    back = core.fill_holes(v, f, loops=[np.asarray(hole_all.loop)], island_loops=[island_loop[::-1]])
    assert [h.status for h in back.holes] == [core.FILLED, core.FILLED] and back.holes[0].islands == [1]
    # a hole with no island asked for alone gets no more reports
    other = remove_cells(10, 10, [(4, 4), (5, 4)])
    assert len(core.fill_holes(*other, loops=[min(core.trace_loops(other[1]), key=len)]).holes) == 1


def _open_after_welds(v, f, result):
    """The loops the mesh with the patches has once the reports' twin vertices are merged."""
    into = np.arange(len(v) + len(result.vertices))
    for hole in result.holes:
        for merge, keep in hole.welds:
            into[merge] = keep
    return core.trace_loops(into[np.vstack([f, result.triangles])])


def test_an_island_with_an_unmerged_seam_is_joined_and_its_seam_zipped():
    # the seam is zipped as a hole's (the patch meets the island's border without it, and the
    # twins merge), whether the island's loop is traced or found for the rim given alone; before,
    # the slit stayed open and no report said so
    v, f = island_with_a_slit()
    loops = core.trace_loops(f)
    assert sorted(len(lp) for lp in loops) == [30, 48, 80]
    rim = next(lp for lp in loops if len(lp) == 48)
    for kw in ({}, {"loops": [rim]}, {"loops": [rim], "island_loops": [lp for lp in loops if lp is not rim]}):
        result = fill_clean(v, f, **kw)
        island = next(h for h in result.holes if "border of an island" in h.reason)
        assert island.status == core.FILLED and len(island.welds) == 3 and island.boundary_edges == 24
        assert "an unmerged seam of 3 edges runs into the island" + core.api.SEAM_ZIPPED in island.reason
        assert [len(lp) for lp in _open_after_welds(v, f, result)] == [80]  # (the sheet's outer border alone)
    off = core.fill_holes(v, f, loops=[rim], options=core.FillOptions(weld_pinches=False))
    island = off.holes[1]
    assert island.status == core.FILLED and island.welds == [] and "weld_pinches is off" in island.reason


@pytest.mark.parametrize("make", [_flat_island, _curved_island])
def test_an_island_wound_against_the_surface_round_it_is_joined_as_if_turned_over(make):
    # a separate piece: no edge ties its winding to the surface round the hole, so it is judged
    # by how its border runs round it against the hole's rim (before, it was "not flat inside
    # the rim" and the hole failed)
    v, f = make()
    clean = core.fill_holes(v, f)
    island_loop = min(core.trace_loops(f), key=len)
    label = core.loops.vertex_components(f, len(v))
    piece = np.flatnonzero(label[f[:, 0]] == label[island_loop[0]])
    turned = f.copy()
    turned[piece] = turned[piece, ::-1]
    result = fill_clean(v, turned)
    hole, island = _hole_and_island(result)
    assert hole.status == island.status == core.FILLED and hole.islands == [island.index]
    assert np.array_equal(result.turned, piece)
    assert core.api.NOTE_ISLAND_AGAINST in island.reason and "wound against" not in hole.reason
    assert np.array_equal(result.triangles, clean.triangles) and np.allclose(result.vertices, clean.vertices)


@pytest.mark.parametrize("lift", [0.2, -0.25])
def test_a_piece_above_or_below_the_hole_is_not_joined(lift):
    # the same annular hole, its middle piece moved off the surface: no wall is built to it
    v, f = _curved_island()
    piece = np.unique(f[np.hypot(*(v[f].mean(axis=1)[:, :2] - 0.5).T) < 0.15])
    v = v.copy()
    v[piece, 2] += lift
    result = fill_clean(v, f)
    hole, island = _hole_and_island(result)
    assert hole.islands == [] and island.status == core.SKIPPED
    assert "joining it failed: the island lies off the surface round the hole" in hole.reason


def _two_islands():
    # an oblong hole in a gently curved sheet round two disks, each a separate piece
    v, f = grid(24, 12, height=lambda x, y: 0.15 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    near = lambda x, y: np.minimum(np.hypot(x - 0.3, y - 0.5), np.hypot(x - 0.7, y - 0.5))  # noqa: E731
    inside = lambda x, y, z: (near(x, y) > 0.11) & (np.abs(x - 0.5) < 0.38) & (np.abs(y - 0.5) < 0.28)  # noqa: E731
    return v, remove_faces(v, f, inside)


def test_a_hole_with_two_islands_joins_both():
    v, f = _two_islands()
    assert len(core.trace_loops(f)) == 4  # outer border, the hole's rim, two islands' rims
    result = fill_clean(v, f)
    islands = [h for h in result.holes if "the border of an island inside hole" in h.reason]
    (hole,) = [h for h in result.holes if h.islands]
    assert len(islands) == 2 and sorted(hole.islands) == sorted(h.index for h in islands)
    assert hole.status == core.FILLED and all(h.status == core.FILLED for h in islands)
    for h in islands:
        assert f"the patch joins the island inside (its border is loop {h.index})" in hole.reason
    (outer,) = [h for h in result.holes if h.reason == core.REASON_OUTER_BORDER]
    after = core.trace_loops(np.vstack([f, result.triangles]))
    assert [lp.tolist() for lp in after] == [outer.loop]  # only the sheet's border stays open
    new_xy = result.vertices[:, :2]
    assert np.all(core.loops.points_inside(new_xy, v[hole.loop][:, :2]))
    for h in islands:
        assert not np.any(core.loops.points_inside(new_xy, v[h.loop][:, :2]))
    assert hole.min_angle_deg > 15.0


def test_when_no_patch_joins_the_islands_the_hole_fails_rather_than_lie_over_them(monkeypatch):
    real = core.front.bridge

    def no_second_cut(rim, lattice, others=None, cuts=None, taken=None):
        return None if cuts else real(rim, lattice, others, cuts, taken)

    monkeypatch.setattr(core.front, "bridge", no_second_cut)  # the cut to the second island fails
    v, f = _two_islands()
    result = fill_clean(v, f)
    islands = [h for h in result.holes if "the border of an island inside hole" in h.reason]
    (hole,) = [h for h in result.holes if "an island lies inside" in h.reason]
    assert hole.islands == [] and len(islands) == 2 and all(h.status == core.SKIPPED for h in islands)
    # (before: the patch passed the flat islands by, 0.009 edge lengths over them, "filled")
    assert hole.status == core.FAILED and hole.reason.startswith(
        core.api.REASON_ISLAND_UNJOINED.format(loop=islands[0].index)) and len(result.triangles) == 0
    for h in islands:  # each says why the patch that would have joined it failed
        assert (f"an island lies inside (its border is loop {h.index})"
                + " (joining it failed: no clear cut joins the rim to one of the 2 islands inside)") in hole.reason
    assert len(core.trace_loops(np.vstack([f, result.triangles]))) == 4  # the hole and both islands' borders stay open


def test_of_two_islands_the_one_off_the_surface_is_passed_by():
    v, f = _two_islands()
    v = v.copy()
    right = np.unique(f[np.hypot(*(v[f].mean(axis=1)[:, :2] - [0.7, 0.5]).T) <= 0.11])  # the right disk
    v[right, 2] += 0.3  # now a separate part above the hole
    result = fill_clean(v, f)
    islands = [h for h in result.holes if "the border of an island inside hole" in h.reason]
    (hole,) = [h for h in result.holes if h.islands]
    (lifted,) = [h for h in islands if np.isin(h.loop, right).all()]
    (joined,) = [h for h in islands if h is not lifted]
    assert hole.status == core.FILLED and hole.islands == [joined.index] and joined.status == core.FILLED
    assert lifted.status == core.SKIPPED
    assert (f"an island lies inside (its border is loop {lifted.index}); the patch does not join it "
            "(joining it failed: the island lies off the surface round the hole)") in hole.reason
    # the patch passes the lifted disk by: its border stays open, and so does the sheet's
    assert len(core.trace_loops(np.vstack([f, result.triangles]))) == 2


def test_with_join_islands_off_both_reports_name_the_island():
    off = replace(core.FillOptions(), join_islands=False)
    # flat: a patch over the whole hole would lie on the island; it fails, and both reports say why
    result = fill_clean(*_flat_island(), options=off)
    hole, island = _hole_and_island(result)
    assert island.status == core.SKIPPED and island.reason.startswith(core.REASON_OUTER_BORDER)
    assert hole.status == core.FAILED and "cut through" in hole.reason and hole.islands == []
    assert f"an island lies inside (its border is loop {island.index})" in hole.reason
    assert f"the border of an island inside hole {hole.index}" in island.reason
    # curved: the patch passes the island by
    v, f = _curved_island()
    result = fill_clean(v, f, options=off)
    hole, island = _hole_and_island(result)
    assert hole.status == core.FILLED and island.status == core.SKIPPED
    assert f"an island lies inside (its border is loop {island.index}); the patch does not join it" in hole.reason
    assert len(core.trace_loops(np.vstack([f, result.triangles]))) == 2  # the island's border stays


# --------------------------------------------------------------------------- shapes and limits
def test_long_narrow_slot():
    v, f = remove_cells(40, 6, [(i, 3) for i in range(3, 37)])
    result = fill_clean(v, f)
    (hole,) = interior_holes(result)
    assert hole.status == "filled" or hole.reason


def test_nearly_collinear_rim():
    v, f = generate.grid(10, 10)
    v = v.copy()
    # squash one row of vertices almost onto its neighbour row, then remove a strip in between
    row = np.flatnonzero(np.isclose(v[:, 1], 0.5))
    v[row, 1] = 0.4 + 1e-6
    cell = np.concatenate([np.arange(100), np.arange(100)])
    f = f[~np.isin(cell, [4 * 10 + i for i in range(3, 7)])]
    result = fill_clean(v, f)
    (hole,) = interior_holes(result)
    assert hole.status == "filled" or hole.reason


def test_hole_bigger_than_the_limit_is_skipped_with_the_reason():
    v, f = remove_cells(12, 12, [(i, j) for i in range(3, 8) for j in range(3, 8)] + [(10, 10)])
    result = fill_clean(v, f, options=core.FillOptions(max_hole_edges=10))
    big = [h for h in interior_holes(result) if h.boundary_edges == 20]
    small = [h for h in interior_holes(result) if h.boundary_edges == 4]
    assert big[0].status == "skipped" and "limit of 10" in big[0].reason
    assert small[0].status == "filled"


def test_quads_and_ngons_around_the_hole_triangulated_by_the_caller():
    # a quad grid with an octagonal n-gon hole: quads split in two, the n-gon ring fanned
    n = 8
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    inner = np.stack([np.cos(t), np.sin(t), np.zeros(n)], 1)
    mid = 2.0 * inner
    outer = 3.0 * inner
    v = np.vstack([inner, mid, outer])
    i = np.arange(n)
    j = (i + 1) % n
    quads = [np.stack([i, j, n + j, n + i], 1), np.stack([n + i, n + j, 2 * n + j, 2 * n + i], 1)]
    tris = [np.stack([q[:, 0], q[:, 1], q[:, 2]], 1) for q in quads] + [np.stack([q[:, 0], q[:, 2], q[:, 3]], 1) for q in quads]
    f = np.concatenate(tris).astype(np.int64)
    result = fill_clean(v, f)
    hole = [h for h in result.holes if h.boundary_edges == n and h.reason != core.REASON_OUTER_BORDER]
    assert hole and hole[0].status == "filled"


@pytest.mark.parametrize("scale", [1e-4, 1e4])
def test_results_are_scale_invariant(scale):
    v, f = generate.sphere(14, 20)
    f = generate.punch(f, np.random.default_rng(3), 3, 12)
    v, f = generate.compact(v, f)
    base = fill_clean(v, f)
    scaled = fill_clean(v * scale, f)
    assert [h.status for h in scaled.holes] == [h.status for h in base.holes]
    assert np.array_equal(scaled.triangles, base.triangles)
    assert np.allclose(scaled.vertices, base.vertices * scale, rtol=1e-6, atol=1e-6 * scale)


def test_100k_faces_100_holes_one_call_with_progress():
    v, f = generate.sphere(225, 224)
    assert len(f) >= 100_000
    rng = np.random.default_rng(100)
    # 100 holes of 2 to 8 faces around seed faces spread over the sphere
    nbrs = generate.face_neighbours(f)
    centres = v[f].mean(axis=1)
    removed = np.zeros(len(f), dtype=bool)
    blocked = np.zeros(len(f), dtype=bool)
    holes = 0
    for start in rng.permutation(len(f)).tolist():
        if holes == 100:
            break
        if blocked[start] or abs(centres[start, 2]) > 0.95:
            continue
        blob = [start]
        for _ in range(int(rng.integers(1, 8))):
            options = [g for b in blob for g in nbrs[b] if g not in blob]
            blob.append(options[int(rng.integers(len(options)))])
        removed[blob] = True
        near = np.linalg.norm(centres - centres[start], axis=1) < 0.08
        blocked |= near
        holes += 1
    f = f[~removed]
    calls = []
    result = core.fill_holes(v, f, progress=lambda done, total: calls.append((done, total)))
    assert len(result.holes) == 100
    assert calls == [(k, 100) for k in range(1, 101)]
    assert result.filled == 100  # (its time is the benchmark's business, not a test's)
    assert checks.check_patches(v, f, result) == []


def test_regression_elephant_patches_stay_on_the_surface():
    """A 15-edge elephant hole whose ring looks like slivers in its frame got a vertex 58 edge
    lengths out in space (near-infinite cotangent weights); every patch vertex must stay close
    to the closed elephant, the ground truth."""
    data = Path(__file__).resolve().parents[1] / "data"
    v, f = generate.read_obj(data / "elephant-with-holes.obj")
    truth, _ = generate.read_obj(data / "elephant.obj")
    result = core.fill_holes(v, f)
    assert result.filled >= 165
    edge = float(np.linalg.norm(v[f[:, 0]] - v[f[:, 1]], axis=1).mean())
    gaps = [np.linalg.norm(truth - p, axis=1).min() for p in result.vertices]
    assert max(gaps) < 3.0 * edge


def test_a_patch_folding_back_over_the_face_across_its_rim_is_caught_unless_the_surface_creases_so():
    from core.surroundings import Mesh, folds_over_rim

    v = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0]])
    mesh = Mesh(v, np.array([[0, 1, 2]]))
    faces = np.array([0])
    tri = np.array([[1, 0, 3]])  # on the rim edge 0-1, against the old face's winding
    assert not folds_over_rim(mesh, [], faces, np.array([[0.5, -1.0, 0.0]]), tri), "a flat continuation"
    assert not folds_over_rim(mesh, [], faces, np.array([[0.5, -0.5, 0.8]]), tri), "a 60° bend"
    assert folds_over_rim(mesh, [], faces, np.array([[0.5, 0.9, 0.05]]), tri), "folded back onto the face"
    # a surface that already creases this sharply (a knife edge) may be continued so
    v2 = np.vstack([v, [[0.5, 0.9, -0.04]]])
    creased = Mesh(v2, np.array([[0, 1, 2], [1, 0, 3]]))
    back_over_edge_12 = np.array([[0.12, 0.12, 0.03]])
    assert folds_over_rim(mesh, [], faces, back_over_edge_12, np.array([[2, 1, 3]]))
    assert not folds_over_rim(creased, [], np.array([0, 1]), back_over_edge_12, np.array([[2, 1, 4]]))
    # ... unless strict (a patch made in a plane that sees the rim faces from behind)
    assert folds_over_rim(creased, [], np.array([0, 1]), back_over_edge_12, np.array([[2, 1, 4]]), strict=True)


def test_a_patch_lying_over_an_old_face_it_shares_one_corner_with_is_caught():
    # a fan at a rim vertex laid back over the faces round it: no edge shows the fold (before,
    # fuzz cases 243 and 30 got patches 0.05 edge lengths over old faces so)
    from core.surroundings import Mesh, folds_over_rim

    v = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 1, 0], [-1, 0, 0]])
    mesh = Mesh(v, np.array([[0, 1, 2], [0, 2, 3]]))
    over = np.array([[0.8, 0.5, 0.03], [0.2, 0.9, 0.03]])  # new vertices 4 and 5, just above face 0
    assert folds_over_rim(mesh, [], np.array([0, 1]), over, np.array([[3, 4, 5]]))  # (corner 3 of face 1 alone)
    # ... not where it stands off the face, or crosses it steeply
    assert not folds_over_rim(mesh, [], np.array([0, 1]), over + [0, 0, 0.5], np.array([[3, 4, 5]]))
    assert not folds_over_rim(mesh, [], np.array([0, 1]), np.array([[0.8, 0.5, 1.0], [0.2, 0.9, -1.0]]),
                              np.array([[3, 4, 5]]))


def _hanging_face_grid():
    """A gently curved 30 x 30 sheet with a 6 x 6-cell hole, and the hole's face kept that
    touches its rim at one corner alone."""
    v, f = grid(30, 30, size=3.0, height=lambda x, y: 0.05 * np.sin(x) * np.cos(y))
    c = v[f].mean(axis=1)
    hole = (c[:, 0] > 1.0) & (c[:, 0] < 1.6) & (c[:, 1] > 1.0) & (c[:, 1] < 1.6)
    rim = set(np.unique(f[~hole]).tolist())
    hanging = next(k for k in np.flatnonzero(hole) if sum(int(x) in rim for x in f[k]) == 1)
    return v, np.vstack([f[~hole], f[[hanging]]]), f[hanging]


def test_a_hole_with_a_face_hanging_into_it_at_a_rim_vertex_fails_saying_so():
    # (before: the patch was laid over the face, 0.001 above it, and the hole reported filled;
    # where noise made the patch cut through it, every shape was tried and the hole failed
    # seconds later, saying the patch would cut through the mesh)
    v, f, face = _hanging_face_grid()
    result = fill_clean(v, f)
    (hole,) = [h for h in interior_holes(result) if h.boundary_edges == 24]
    pinch = next(int(x) for x in face if x in hole.loop)
    assert hole.status == core.FAILED and hole.reason == core.api.REASON_HANGING.format(vertex=pinch)
    assert len(result.triangles) == 0
    alone = fill_clean(v, f[:-1])  # (the face deleted: the hole fills)
    assert [h.status for h in interior_holes(alone)] == [core.FILLED]


def test_no_patch_folds_flat_onto_an_old_face_at_a_knife_edge():
    """The CGAL shark: one 80-edge hole's rim runs along a fin of near-zero thickness, whose own
    faces meet at 8°. A patch there folded two triangles flat onto the old slivers across the
    rim (normals opposite) while the fold test allowed any fold next to so sharp a crease; now a
    patch may fold at most half as sharply as the surface's sharpest crease, and that hole
    fails with the reason instead. (Planes that see more than a tenth of its rim faces from
    behind, where a patch filled it with two triangles folded onto the fin before the stricter
    fold test, are not tried: its rim has a frame of its own.)"""
    v, f = generate.read_obj(Path(__file__).resolve().parents[1] / "data" / "mech-holes-shark.obj")
    result = fill_clean(v, f)
    assert result.filled >= 3
    allv = np.vstack([v, result.vertices])
    patch, old = result.triangles, f

    def normals(t):
        n = np.cross(allv[t[:, 1]] - allv[t[:, 0]], allv[t[:, 2]] - allv[t[:, 0]])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    # patch and old triangles on one rim edge
    def keys(t):
        e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
        return e[:, 0] * len(allv) + e[:, 1], np.tile(np.arange(len(t)), 3)

    kp, ip = keys(patch)
    ko, io = keys(old)
    order = np.argsort(ko)
    pos = np.clip(np.searchsorted(ko[order], kp), 0, len(ko) - 1)
    on_rim = ko[order][pos] == kp
    dots = np.einsum("ij,ij->i", normals(patch[ip[on_rim]]), normals(old[io[order][pos[on_rim]]]))
    assert on_rim.sum() > 100 and dots.min() > -0.95
    failed = [h for h in result.holes if h.status == core.FAILED]
    assert all(h.reason.startswith(core.hole.REASON_CUTS) for h in failed)


def test_a_jagged_rim_no_other_frame_flattens_is_filled_in_a_plane_that_sees_its_faces_from_behind():
    """A 40-edge hole with a zigzag rim round a strongly curved part of the bunny (an audit's
    cut, tests/core/data): the plane of its vector area shows the rim as a simple polygon but
    36 % of the rim's faces from behind, and developed, the rim crosses itself. It failed "the
    rim does not flatten" (CGAL fills it). Now such planes are its frames (``overhung_planes``),
    after all others and only where no other frame flattens the rim, and a patch made in one may
    fold over no rim face more sharply than ``core.surroundings.FOLD_COSINE`` whatever the
    creases round it."""
    data = Path(__file__).resolve().parents[1]
    v0, f0 = generate.read_obj(data / "data" / "bunny10k_textured.obj")
    cut = np.load(data / "core" / "data" / "bunny10k_jagged_hole.npz")
    keep = np.ones(len(f0), dtype=bool)
    keep[cut["removed"]] = False
    used, f = np.unique(f0[keep], return_inverse=True)
    v, f = v0[used], f.reshape(-1, 3)
    (loop,) = [lp for lp in core.trace_loops(f) if len(lp) == 40]
    result = core.fill_holes(v, f, loops=[loop])
    (hole,) = result.holes
    assert hole.status == core.FILLED, hole.reason
    assert hole.fallbacks["overhung_plane"] >= 1 and hole.fallbacks["chord_split"] >= 1
    assert checks.check_patches(v, f, result) == []
    without = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(overhung_planes=False))
    assert without.holes[0].code == "no_frame"
    allv = np.vstack([v, result.vertices])
    # the patch triangle and the old face on each rim edge: their far corners seen from the edge
    cosines = []
    for a, b in zip(loop, np.roll(loop, -1), strict=True):
        axis = allv[b] - allv[a]
        axis /= np.linalg.norm(axis)
        far = []
        for tris in (f, result.triangles):
            (t,) = [t for t in tris if a in t and b in t]
            d = allv[[x for x in t if x != a and x != b][0]] - allv[a]
            d -= (d @ axis) * axis
            far.append(d / np.linalg.norm(d))
        cosines.append(far[0] @ far[1])
    assert max(cosines) < core.surroundings.FOLD_COSINE
    assert hole.min_angle_deg > 10.0


def test_a_triharmonic_patch_that_cuts_through_the_mesh_gives_way_to_the_thin_plates():
    """On the shark's 80-edge hole the curvature-continuous patch and its height field cut
    through the mesh around. The next shape tried was a height field without spatial fairing
    (12.6 degrees smallest angle with the tri-harmonic one's own weights, 2.6 with the thin
    plate's); the thin plate's own patch comes first now (19.6, as the default makes it)."""
    data = Path(__file__).resolve().parents[1] / "data"
    v, f = generate.read_obj(data / "mech-holes-shark.obj")
    thin = core.fill_holes(v, f)
    curved = core.fill_holes(v, f, options=core.FillOptions(fairing="triharmonic"))
    assert [h.status for h in curved.holes] == [h.status for h in thin.holes]
    for c, t in zip(curved.holes, thin.holes, strict=True):
        if t.status == "filled":
            assert c.min_angle_deg >= t.min_angle_deg - 0.5
    assert checks.check_patches(v, f, curved) == []


def test_fairing_rounds_are_kept_only_where_they_settle_into_triangles_as_good():
    """Three of the shark's holes move more than a rim edge when faired in space, so they are
    faired again (``core.shaping.REFAIR_TRIGGER``). On the 48-edge hole the rounds' patch settles
    into better triangles (share of skewness > 0.5: 0.005 against 0.020) and lies 0.13 rim edges
    RMS from CGAL's patch against 1.10: it is kept. On the 80-edge hole on the flank the rounds'
    shape relaxed into a share of 0.21 against 0.006: the first spatial result is kept there."""
    v, f = generate.read_obj(Path(__file__).resolve().parents[1] / "data" / "mech-holes-shark.obj")
    result = core.fill_holes(v, f)
    filled = [h for h in result.holes if h.status == core.FILLED]
    (h48,) = [h for h in filled if h.boundary_edges == 48]
    flank = [h for h in filled if h.boundary_edges == 80 and "chord" not in h.reason]
    assert h48.fallbacks["fairing_rounds"] >= 1 and h48.skewed_share < 0.01
    assert flank and all(h.fallbacks["fairing_rounds"] == 0 and h.skewed_share < 0.02 for h in flank)
    assert checks.check_patches(v, f, result) == []


@pytest.mark.parametrize("width", [0.05, 0.005, 1e-5])
@pytest.mark.parametrize("curved", [False, True], ids=["flat", "curved"])
def test_a_crack_gets_the_triangles_its_rim_forces_and_no_new_point(width, curved):
    # a crack a twentieth of its edges wide and narrower (an unmerged seam pulled apart, a scan
    # gap): every triangle across it is as thin as the crack. The front was stuck at 0.05 and
    # 0.005 (each left a front angle below 3 deg) and took 1e-5 for a collinear rim
    height = (lambda x, y: 0.3 * np.sin(x / 3.0) + 0.02 * y * y) if curved else None
    v, f = cracked_grid(30, 8, width, height=height)

    result = fill_clean(v, f)

    [crack] = [h for h in result.holes if h.boundary_edges == 44]
    assert crack.status == core.FILLED, crack.reason
    assert crack.new_vertices == 0 and crack.triangles == 42
    forced = np.degrees(np.arctan(width))  # (a cell's side over the crack's width)
    assert 0.9 * forced <= crack.min_angle_deg <= 1.1 * forced


@pytest.mark.parametrize("seam", [1, 2, 5])
def test_an_unmerged_seam_running_out_of_a_hole_is_zipped_and_the_hole_filled(seam):
    # the rim runs out along the seam and back over its twins: before, the hole failed for its
    # coincident rim points; now the seam's twins are welded and the rest filled
    v, f, pairs = seamed_grid(seam)

    result = fill_clean(v, f)

    [hole] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert hole.status == core.FILLED and "unmerged seam of" in hole.reason and core.api.SEAM_ZIPPED in hole.reason
    assert hole.boundary_edges == 8  # (the hole's own rim, the seam zipped)
    assert sorted(map(tuple, hole.welds)) == sorted(pairs)
    # welded, the mesh is closed round the hole: every edge off the outer border has two faces
    merged = np.vstack([f, result.triangles])
    for twin, original in pairs:
        merged[merged == twin] = original
    edges = np.sort(np.concatenate([merged[:, [0, 1]], merged[:, [1, 2]], merged[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(edges, axis=0, return_counts=True)
    open_edges = keys[counts == 1]
    assert len(open_edges) == 48 and np.all(np.isin(open_edges, np.flatnonzero(
        (v[:, 0] % 12 == 0) | (v[:, 1] % 12 == 0))))  # (the grid's outer border alone)


@pytest.mark.parametrize("shift", [0.5, 0.25])
def test_a_crack_whose_ears_would_cross_in_space_is_not_filled_with_them(shift):
    # the curved crack a hundred-thousandth wide, its upper side's points half or a quarter of an
    # edge along from the lower's: the ears stand on edge and, in a developed frame, neighbouring
    # ones cross (38 crossing pairs before this was checked); such a hole fails, as before cracks
    # were filled, and nothing crosses
    height = lambda x, y: 0.3 * np.sin(x / 3.0) + 0.02 * y * y  # noqa: E731
    v, f = cracked_grid(30, 8, 1e-5, height=height)
    twins = np.arange(31 * 9, len(v))
    v[twins, 0] += shift
    v[:, 2] = height(v[:, 0], v[:, 1])

    result = fill_clean(v, f)  # (asserts that no triangle crosses another)

    [crack] = [h for h in result.holes if h.boundary_edges == 44]
    assert crack.status == core.FILLED or "stuck" in crack.reason


@pytest.mark.parametrize("length", [2, 5])
def test_a_loop_that_is_only_an_unmerged_seam_is_zipped_without_a_patch(length):
    # a slit (the mesh cut along a path, both tips shared): before, it failed for its coincident
    # rim points; merging its twins closes it, and nothing else is needed
    v, f, pairs = slit_grid(length)

    result = fill_clean(v, f)

    [slit] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert slit.status == core.FILLED and slit.triangles == 0 and not len(result.triangles)
    assert slit.reason == f"the loop is an unmerged seam (a slit of {length} edges)" + core.api.SEAM_ZIPPED
    assert slit.boundary_edges == 2 * length and len(slit.loop) == 2 * length
    assert sorted(map(tuple, slit.welds)) == sorted(pairs)
    merged = f.copy()
    for twin, original in pairs:
        merged[merged == twin] = original
    assert len(core.boundary_halfedges(merged)) == 4 * 8  # (the grid's outer border alone)
    # without welding there is nothing to do: the slit is left, and says why
    result = fill_clean(v, f, options=core.FillOptions(weld_pinches=False))
    [slit] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert slit.status == core.SKIPPED and not slit.welds and slit.reason.endswith(": left open: weld_pinches is off")


def test_a_branching_slit_is_zipped_whole():
    # a T-shaped cut in a grid (along y = 4 from x = 2 to 6, and down x = 4 to y = 2): three
    # regions meet at the junction, which has two twins; the loop round the cut is nothing but
    # seam, and zipping it from a tip closes it all
    v, f = grid(8, 8, size=8.0)
    c = v[f].mean(axis=1)
    region = np.where(c[:, 1] > 4, 0, np.where(c[:, 0] < 4, 1, 2))  # above; below left; below right
    at = {tuple(p): i for i, p in enumerate(v[:, :2].round().astype(int).tolist())}
    twins = {(3, 4): [1], (5, 4): [2], (4, 4): [1, 2], (4, 3): [2]}  # point -> the regions given a twin
    pairs = []
    for point, regions in twins.items():
        original = at[point]
        for r in regions:
            twin = len(v)
            v = np.vstack([v, v[original]])
            f[(region == r)[:, None] & (f == original)] = twin
            pairs.append((twin, original))

    result = fill_clean(v, f)

    [slit] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert slit.status == core.FILLED and slit.triangles == 0
    assert slit.reason == "the loop is an unmerged seam (a slit of 6 edges)" + core.api.SEAM_ZIPPED
    merged = f.copy()
    for merge, keep in result.welds:
        merged[merged == merge] = keep
    assert len(core.boundary_halfedges(merged)) == 4 * 8 and len(slit.welds) == len(pairs)


def test_a_hole_with_a_cut_out_of_every_corner_is_zipped_and_filled():
    # a one-cell hole whose four corners each have a cut of one edge running out (every rim
    # point is a twin or a tip, so no point to start the zip from is its own): before, the hole
    # failed for its coincident rim points; now every cut is zipped and the cell filled
    v, f = grid(8, 8, size=8.0)
    c = v[f].mean(axis=1)
    f = f[~((np.abs(c[:, 0] - 3.5) < 0.5) & (np.abs(c[:, 1] - 3.5) < 0.5))]
    c = v[f].mean(axis=1)
    at = {tuple(p): i for i, p in enumerate(v[:, :2].round().astype(int).tolist())}
    sides = {(3, 3): c[:, 1] < 3, (4, 3): c[:, 0] > 4, (4, 4): c[:, 1] > 4, (3, 4): c[:, 0] < 3}
    pairs = []
    for corner, side in sides.items():
        original = at[corner]
        twin = len(v)
        v = np.vstack([v, v[original]])
        f[side[:, None] & (f == original)] = twin
        pairs.append((twin, original))

    result = fill_clean(v, f)

    [hole] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert hole.status == core.FILLED and hole.triangles == 2 and core.api.SEAM_ZIPPED in hole.reason
    assert sorted(map(tuple, hole.welds)) == sorted(pairs)
    merged = np.vstack([f, result.triangles])
    for merge, keep in result.welds:
        merged[merged == merge] = keep
    assert len(core.boundary_halfedges(merged)) == 4 * 8


def test_seam_twins_nudged_apart_are_not_welded():
    # twins 1e-9 apart round to one position but are not at one: no weld may join them
    v, f, pairs = seamed_grid(3)
    for twin, _ in pairs:
        v[twin, 0] += 1e-9
    result = fill_clean(v, f)  # (asserts that every weld joins vertices at one position)
    assert not any(tuple(w) in {(a, b) for a, b in pairs} for w in result.welds.tolist())


def test_a_seamed_hole_left_open_reports_its_loop_as_the_mesh_has_it():
    # skipped for size, the hole's report gives the loop with its seam (its rim edges selected
    # in Blender are those the mesh has) and says both counts
    v, f, pairs = seamed_grid(2)

    result = fill_clean(v, f, options=core.FillOptions(max_hole_edges=6))

    [hole] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert hole.status == core.SKIPPED and hole.boundary_edges == 12 and len(hole.loop) == 12
    assert "the hole has 8 rim edges (12 along the mesh's boundary)" in hole.reason and "merging by distance" in hole.reason
    assert not len(result.welds)


def test_a_zipped_seam_whose_twins_are_not_merged_stays_open_and_says_so():
    # weld_pinches off: the hole is filled without the seam, which stays a slit of no width
    v, f, pairs = seamed_grid(2)

    result = fill_clean(v, f, options=core.FillOptions(weld_pinches=False))

    [hole] = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
    assert hole.status == core.FILLED and hole.boundary_edges == 8 and not len(result.welds)
    assert hole.reason.endswith(core.api.SEAM_OPEN + "weld_pinches is off")


def test_a_three_edge_hole_whose_one_triangle_would_fold_says_so():
    # fuzz seed 10070 (a zero-length edge collapsed next to a noisy rim): the only triangle on the
    # hole's three corners lies folded back over the faces beside it (their normals 172-179 deg
    # from its); before, the report said the front was stuck, which tells a user nothing
    case = generate.make_case(10070)
    result = fill_clean(case.vertices, case.triangles, options=core.FillOptions(**case.options))
    assert result.holes[11].boundary_edges == 3 and result.holes[11].status == core.FAILED
    assert result.holes[11].reason == core.hole.REASON_ONE_TRIANGLE
