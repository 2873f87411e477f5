"""The patch's edge length follows the rim (core.sizing, ``FillOptions.sizing``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from holes import circle, resample, ring_mesh, slot
from meshes import grid, remove_faces

import core
import core.sizing as sizing
from core.sizing import SizeField, rim_sizes, smoothed_along_loop, widths


def graded_circle(n: int = 90, squeeze: float = 0.7) -> np.ndarray:
    """A unit circle whose points crowd at (1, 0) and thin out towards (-1, 0): spacing from
    (1 - squeeze) to (1 + squeeze) times the mean, about six to one with the default."""
    s = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    t = s - squeeze * np.sin(s)
    return np.stack([np.cos(t), np.sin(t)], 1)


def _edge_ratio_near_rim(sizing: str, side: float) -> float:
    """Mean edge of the patch triangles with a corner on the rim where x * side > 0.9, over the
    mean rim edge there."""
    rim = graded_circle()
    v, f, loop = ring_mesh(rim)
    options = replace(core.FillOptions(), sizing=sizing)
    result = core.fill_holes(v, f, loops=[loop], options=options)
    assert result.holes[0].status == core.FILLED
    points = np.vstack([v, result.vertices])
    tris = result.triangles
    on_side = np.flatnonzero(rim[:, 0] * side > 0.9)
    near = np.isin(tris, on_side).any(axis=1)
    edges = np.linalg.norm(points[tris[near]] - points[np.roll(tris[near], -1, axis=1)], axis=2)
    rim_edges = np.linalg.norm(rim[on_side] - rim[(on_side + 1) % len(rim)], axis=1)
    return float(edges.mean() / rim_edges.mean())


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_the_patch_is_as_dense_as_the_rim_next_to_it(side):
    # where the rim is dense the patch is dense, where it is coarse the patch is coarse
    assert 0.9 < _edge_ratio_near_rim("rim", side) < 1.15
    # one length for the whole hole: too coarse at the dense stretch, too fine at the coarse one
    uniform = _edge_ratio_near_rim("uniform", side)
    assert (uniform > 1.3) if side > 0 else (uniform < 0.87)


def test_a_graded_patch_has_good_triangles():
    rim = graded_circle()
    v, f, loop = ring_mesh(rim)
    hole = core.fill_holes(v, f, loops=[loop]).holes[0]
    assert hole.status == core.FILLED
    assert hole.min_angle_deg > 20.0 and hole.skewed_share < 0.05


def test_rim_sizes_are_the_edges_smoothed_along_the_rim_and_keep_their_mean():
    rim = graded_circle()
    edges = np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1)
    sizes = rim_sizes(rim)
    assert sizes.mean() == pytest.approx(edges.mean(), rel=1e-9)
    # dense at (1, 0), coarse at (-1, 0), and smoother than the edges themselves
    assert sizes[0] < 0.6 * edges.mean() and sizes[len(rim) // 2] > 1.4 * edges.mean()
    assert np.abs(np.diff(sizes)).max() < np.abs(np.diff(edges)).max()
    # a uniform rim stays uniform
    circle = graded_circle(squeeze=0.0)
    assert np.ptp(rim_sizes(circle)) < 1e-12


def test_widths_measure_across_the_region():
    # a 4 x 0.3 slot: every point on a long side is 0.3 from the other side
    rim = slot(4.0, 0.3, 0.1)
    w = widths(rim, np.full(len(rim), 0.5))
    inner = (rim[:, 0] > 0.2) & (rim[:, 0] < 3.8)  # (the long sides, away from the ends)
    assert np.allclose(w[inner], 0.3, atol=1e-9)
    # only within each point's reach: farther widths change no length
    assert np.isinf(widths(rim, np.full(len(rim), 0.2))).all()
    # a circle's points see the far side, not their neighbours
    circle = graded_circle(squeeze=0.0)
    assert np.isinf(widths(circle, np.full(len(circle), 2.5))).all()  # (a round region has no narrow part)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 64, 65, 200])
def test_smoothing_through_a_padded_buffer_equals_rolling(n):
    values = np.random.default_rng(n).uniform(0.5, 2.0, n)
    for rounds in (0, 1, 5, 32):
        expected = values.copy()
        for _ in range(rounds):
            expected = 0.25 * np.roll(expected, 1) + 0.5 * expected + 0.25 * np.roll(expected, -1)
        assert np.array_equal(smoothed_along_loop(values, rounds), expected)  # (to the last bit)


def test_widths_pair_by_pair_and_through_the_grid_agree(monkeypatch):
    # a small rim is searched pair by pair, a large one through the grid: the same widths
    rng = np.random.default_rng(3)
    narrow = 0  # (rims with some width found: the comparison is not of all-inf arrays only)
    for _ in range(40):
        n = int(rng.integers(4, sizing.ALL_PAIRS + 1))
        t = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
        rim = np.stack([np.cos(t), np.sin(t)], axis=1) * rng.uniform(0.3, 1.0, n)[:, None]
        space = np.column_stack([rim, rng.normal(0.0, 0.1, n)])
        reach = rng.uniform(0.05, 1.0, n)
        pairwise = widths(rim, reach, space)
        with monkeypatch.context() as m:
            m.setattr(sizing, "ALL_PAIRS", 0)
            assert np.array_equal(widths(rim, reach, space), pairwise)
        narrow += bool(np.isfinite(pairwise).any())
    assert narrow >= 10


def test_widths_of_a_developed_layout_pair_points_near_in_the_plane(monkeypatch):
    # a 4 x 0.01 slot in space laid out round (as a developed or circle frame may lay a rim):
    # points a hundredth apart in space lie across the circle from each other in the plane,
    # where the front works; both searches leave them unpaired, and pair the neighbours of a
    # narrow stretch that the layout keeps narrow
    flat_slot = slot(4.0, 0.01, 0.025)
    space3 = np.column_stack([flat_slot, np.zeros(len(flat_slot))])
    n = len(space3)
    assert n > sizing.ALL_PAIRS
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(space3, axis=0), axis=1))])
    angle = 2.0 * np.pi * arc / (arc[-1] + np.linalg.norm(space3[0] - space3[-1]))
    round_layout = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    reach = np.full(n, 0.05)
    through_grid = widths(round_layout, reach, space3)
    inner = (flat_slot[:, 0] > 0.2) & (flat_slot[:, 0] < 3.8)  # (the long sides)
    assert np.isinf(through_grid[inner]).all()
    monkeypatch.setattr(sizing, "ALL_PAIRS", n)
    assert np.array_equal(widths(round_layout, reach, space3), through_grid)
    # the slot laid out as it is: narrow in the plane too
    assert np.allclose(widths(flat_slot, reach, space3)[inner], 0.01, atol=1e-9)


def test_widths_do_not_look_across_the_mesh_outside_the_hole():
    # two square lobes joined by a corridor; between the lobes' facing sides, above and below
    # the corridor, lies a 0.08 wide strip of mesh: not a narrow part of the hole
    outline = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.45], [1.08, 0.45], [1.08, 0.0], [2.08, 0.0],
                        [2.08, 1.0], [1.08, 1.0], [1.08, 0.55], [1.0, 0.55], [1.0, 1.0], [0.0, 1.0]])
    rim = resample(outline, 0.2)
    facing = (np.abs(rim[:, 0] - 1.0) < 1e-9) | (np.abs(rim[:, 0] - 1.08) < 1e-9)
    away = facing & ((rim[:, 1] < 0.3) | (rim[:, 1] > 0.7))  # the sides facing across the strip
    assert away.sum() >= 4
    w = widths(rim, np.full(len(rim), 0.3))
    assert np.isinf(w[away]).all()  # (the strip's 0.08 lies across the mesh, not the hole)
    # the corridor's ends see each other across it (0.1)
    corridor = facing & (np.abs(np.abs(rim[:, 1] - 0.5) - 0.05) < 1e-9)
    assert np.allclose(w[corridor], 0.1)


def test_a_narrow_channel_caps_the_length_at_its_width():
    # rim edges of 0.5 along a channel 0.3 wide: a step of 0.5 would not fit across it
    rim = slot(4.0, 0.3, 0.5)
    sizes = rim_sizes(rim)
    assert sizes.max() < 0.35  # about the width (the corners, whose far side is farther, a little more)
    edges = np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1)
    assert edges.max() > 0.45
    # an island's border: the hole lies outside it, its own width caps nothing
    assert rim_sizes(rim, inside=False).max() > 0.4


def test_the_field_interpolates_between_border_lengths():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    field = SizeField([square], [np.array([1.0, 1.0, 3.0, 3.0])])
    assert not field.uniform and field.ratio == pytest.approx(3.0)
    assert field.at(0.0, 0.0) == pytest.approx(1.0, rel=1e-6)  # on a border point: its own
    assert field.at(0.5, 0.5) == pytest.approx(2.0)  # the middle: the mean
    assert field.at(0.5, 0.1) < 1.5 < 2.5 < field.at(0.5, 0.9)
    many = field.many(np.array([[0.5, 0.5], [0.5, 0.1]]))
    assert many == pytest.approx([field.at(0.5, 0.5), field.at(0.5, 0.1)])
    flat = SizeField([square], [np.full(4, 2.0)])
    assert flat.uniform and flat.at(0.3, 0.7) == 2.0


def test_the_field_weights_each_border_point_by_the_rim_it_stands_for():
    # a circle crowded on one side: the centre takes the length-weighted mean, not the mean over
    # points (which the crowded side would outvote)
    rim = graded_circle()
    sizes = rim_sizes(rim)
    field = SizeField([rim], [sizes])
    share = np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1)
    weighted = float((sizes * share).sum() / share.sum())
    assert field.at(0.0, 0.0) == pytest.approx(weighted, rel=0.02)
    assert field.at(0.0, 0.0) > 1.1 * sizes.mean()


def test_a_small_island_keeps_its_length_in_a_large_hole():
    rim = graded_circle(1001, squeeze=0.0) * 10.0  # 1,001 points: the field keeps a subsample
    island = graded_circle(6, squeeze=0.0) * 0.5
    field = SizeField([rim, island[::-1]], [np.full(len(rim), 0.063), np.full(6, 0.5)])
    assert field.at(*island[0]) == pytest.approx(0.5, rel=1e-3)


def test_sizing_is_checked():
    with pytest.raises(ValueError, match="sizing"):
        core.FillOptions(sizing="graded")


def _annulus():
    # an annular hole in a gently curved sheet: the disk in its middle is an island
    v, f = grid(24, 24, height=lambda x, y: 0.2 * ((x - 0.5) ** 2 + (y - 0.5) ** 2))
    return v, remove_faces(v, f, lambda x, y, z: np.abs(np.hypot(x - 0.5, y - 0.5) - 0.3) < 0.06)


@pytest.mark.parametrize("case", ["graded", "annulus"])
def test_the_patch_size_estimate_is_close_to_the_patch(case):
    # the limit is read against an estimate made before the patch: within about half of it
    if case == "graded":
        v, f, loop = ring_mesh(graded_circle())
        loops = [loop]
    else:
        v, f = _annulus()
        loops = None
    made = core.fill_holes(v, f, loops=loops)
    (hole,) = [h for h in made.holes if h.triangles]
    assert hole.status == core.FILLED and (case == "graded" or hole.islands)
    roomy = core.fill_holes(v, f, loops=loops, options=core.FillOptions(max_patch_triangles=int(1.5 * hole.triangles)))
    assert roomy.holes[hole.index].status == core.FILLED
    tight = core.fill_holes(v, f, loops=loops, options=core.FillOptions(max_patch_triangles=int(0.6 * hole.triangles)))
    assert tight.holes[hole.index].status == core.FAILED and "more than the limit" in tight.holes[hole.index].reason


@pytest.mark.parametrize("squeeze", [0.0, 0.4, 0.7])
def test_the_patch_size_bound_is_never_below_the_estimate(squeeze):
    # the limit on a patch's triangles is checked against the cheap bound first: it must hold
    from core import hole

    rim = graded_circle(squeeze=squeeze)
    sizes = [rim_sizes(rim)]
    target = float(np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1).mean())
    bound = hole._most_triangles(rim, [], target, sizes)
    estimate = hole._expected_triangles(rim, [], target, sizes)
    assert estimate <= bound
    if squeeze == 0.0:  # (one length everywhere: the bound is the estimate)
        assert bound == pytest.approx(estimate, rel=1e-9)
    assert hole._most_triangles(rim, [], target, [np.zeros(len(rim))]) == np.inf


@pytest.mark.parametrize("fraction", [0.125, 0.1])
def test_an_absolute_length_far_below_the_rims_is_graded_to_from_a_sixth_of_the_rims(fraction):
    # a 48-edge circle (edges ~0.13) asked for edges an eighth or a tenth as long: the lengths
    # start at a sixth of the rim's (a row of triangles cannot span both), deep inside the patch
    # has the length asked for, and about as many triangles as that length asks for
    rim = circle(48)
    v, f, loop = ring_mesh(rim)
    rim_edge = float(np.linalg.norm(rim - np.roll(rim, -1, 0), axis=1).mean())
    target = fraction * rim_edge
    result = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(target_edge_length=target))
    hole = result.holes[0]
    assert hole.status == core.FILLED and hole.min_angle_deg > 20.0
    points = np.vstack([v, result.vertices])
    tris = result.triangles
    edges = np.linalg.norm(points[tris] - points[np.roll(tris, -1, axis=1)], axis=2)
    centre = np.linalg.norm(points[tris].mean(axis=1)[:, :2], axis=1)
    start = rim_edge / core.hole.GRADED_ABSOLUTE_RATIO
    deep = centre < 1.0 - (start - target) / sizing.GRADING - 2.0 * target
    assert deep.any() and 0.7 * target < np.median(edges[deep]) < 1.4 * target
    uniform = np.pi / (0.433 * target * target)  # (the triangles at the target everywhere)
    assert 0.6 * uniform < hole.triangles < uniform


def test_a_shorter_absolute_length_gives_a_large_hole_no_coarser_patch():
    # on each side of the ratio at which the patch starts grading (six times the rim's edges),
    # and far past it; before, 1/6.1 of the rim's edges gave fewer triangles than 1/5.9
    rim = circle(48)
    v, f, loop = ring_mesh(rim)
    rim_edge = float(np.linalg.norm(rim - np.roll(rim, -1, 0), axis=1).mean())
    counts = [core.fill_holes(v, f, loops=[loop], options=core.FillOptions(target_edge_length=rim_edge / ratio))
              .holes[0].triangles for ratio in (4.0, 5.9, 6.1, 8.0)]
    assert counts == sorted(counts) and len(set(counts)) == len(counts), counts


def test_a_patch_coarser_than_the_length_asked_for_says_so():
    # a 12-edge circle at a seventh of its rim edges: the front ends before the lengths get there
    rim = circle(12)
    v, f, loop = ring_mesh(rim)
    rim_edge = float(np.linalg.norm(rim - np.roll(rim, -1, 0), axis=1).mean())
    coarse = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(target_edge_length=rim_edge / 7)).holes[0]
    assert coarse.status == core.FILLED and "times the length asked for on average" in coarse.reason
    fine = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(target_edge_length=rim_edge / 2)).holes[0]
    assert fine.status == core.FILLED and "length asked for" not in fine.reason


def test_an_absolute_length_fills_every_hole_of_a_mesh_with_several():
    # the patches after the first number their new vertices after the earlier patches' (before,
    # the coarser-than-asked test looked them up as if each patch were the first, and raised an
    # IndexError for the second hole's)
    v, f = grid(30, 30, size=3.0)
    f = remove_faces(v, f, lambda x, y, z: (np.abs(x - 0.65) < 0.15) & (np.abs(y - 0.65) < 0.15)
                     | (np.abs(x - 2.0) < 0.2) & (np.abs(y - 2.0) < 0.2)
                     | (np.abs(x - 2.0) < 0.2) & (np.abs(y - 0.7) < 0.2))
    for length in (0.1, 0.05):
        result = core.fill_holes(v, f, options=core.FillOptions(target_edge_length=length))
        holes = [h for h in result.holes if h.reason != core.REASON_OUTER_BORDER]
        assert len(holes) == 3 and all(h.status == core.FILLED and h.new_vertices for h in holes), [
            h.reason for h in holes]
