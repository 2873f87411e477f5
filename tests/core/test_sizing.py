"""The patch's edge length follows the rim (core.sizing, ``FillOptions.sizing``)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from holes import ring_mesh, slot

import core
from core.sizing import SizeField, rim_sizes, widths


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
    w = widths(rim)
    inner = (rim[:, 0] > 0.2) & (rim[:, 0] < 3.8)  # (the long sides, away from the ends)
    assert np.allclose(w[inner], 0.3, atol=1e-9)
    # a circle's points see the far side, not their neighbours
    assert widths(graded_circle(squeeze=0.0)).min() > 1.0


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
    field = SizeField(square, np.array([1.0, 1.0, 3.0, 3.0]))
    assert not field.uniform and field.ratio == pytest.approx(3.0)
    assert field.at(0.0, 0.0) == pytest.approx(1.0, rel=1e-6)  # on a border point: its own
    assert field.at(0.5, 0.5) == pytest.approx(2.0)  # the middle: the mean
    assert field.at(0.5, 0.1) < 1.5 < 2.5 < field.at(0.5, 0.9)
    many = field.many(np.array([[0.5, 0.5], [0.5, 0.1]]))
    assert many == pytest.approx([field.at(0.5, 0.5), field.at(0.5, 0.1)])
    flat = SizeField(square, np.full(4, 2.0))
    assert flat.uniform and flat.at(0.3, 0.7) == 2.0


def test_sizing_is_checked():
    with pytest.raises(ValueError, match="sizing"):
        core.FillOptions(sizing="graded")
