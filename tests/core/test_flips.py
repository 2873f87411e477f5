"""Edge flips on the faired patch (core.flips): better triangles in 3D, the rim untouched."""

from __future__ import annotations

import numpy as np
from checks import assert_disk_closing, patch_of
from holes import circle, ring_mesh

import core
from core.flips import MIN_GAIN, flip_edges
from core.quality import equiangle_skewness, triangle_angles

# a flat quad split along its long diagonal: two slivers; the short diagonal gives two good triangles
QUAD = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 1.0, 0.0], [2.0, -1.0, 0.0]])
LONG_DIAGONAL = np.array([[0, 1, 2], [1, 0, 3]])


def _edges(tris: np.ndarray) -> set[tuple[int, int]]:
    return {(min(a, b), max(a, b)) for t in tris.tolist() for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}


def test_a_sliver_pair_is_flipped_to_the_short_diagonal_keeping_border_and_winding() -> None:
    tris, count = flip_edges(QUAD, LONG_DIAGONAL, fixed=0)
    assert count == 1
    assert (2, 3) in _edges(tris) and (0, 1) not in _edges(tris)
    assert triangle_angles(QUAD, tris).min() > triangle_angles(QUAD, LONG_DIAGONAL).min() + 20.0
    normals = np.cross(QUAD[tris[:, 1]] - QUAD[tris[:, 0]], QUAD[tris[:, 2]] - QUAD[tris[:, 0]])
    assert np.all(normals[:, 2] > 0.0), "both new triangles face the way the old ones did"
    border = {(a, b) for t in tris.tolist() for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    assert border >= {(1, 2), (2, 0), (0, 3), (3, 1)}, "the quad's border half-edges are unchanged"


def test_no_flip_makes_an_edge_the_mesh_already_has_between_rim_vertices() -> None:
    tris, count = flip_edges(QUAD, LONG_DIAGONAL, fixed=4, taken={(2, 3)})
    assert count == 0
    assert np.array_equal(tris, LONG_DIAGONAL)
    # the same pair among new vertices (not all below ``fixed``) is no rim chord: it may be made
    _, count = flip_edges(QUAD, LONG_DIAGONAL, fixed=3, taken={(2, 3)})
    assert count == 1


def test_no_flip_across_a_crease() -> None:
    # the other diagonal gives better-shaped triangles, but they would meet at a sharper angle
    bent = np.array([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.5, 1.8, 1.3], [0.6, -1.8, 1.3]])
    other = np.array([[0, 3, 2], [1, 2, 3]])
    skew_now = equiangle_skewness(triangle_angles(bent, LONG_DIAGONAL)).max()
    assert equiangle_skewness(triangle_angles(bent, other)).max() < skew_now - MIN_GAIN, "the test lost its point"
    tris, count = flip_edges(bent, LONG_DIAGONAL, fixed=0)
    assert count == 0 and np.array_equal(tris, LONG_DIAGONAL)


def test_over_a_planar_frame_no_flip_turns_a_triangle_away_from_the_plane_normal() -> None:
    # both old triangles face up (+z); the flip is better shaped in 3D but one new triangle would
    # face down, and the patch would no longer be a height field over the frame
    steep = np.array([[0.1, 1.8, -0.5], [-0.1, 0.0, 0.6], [1.0, -0.6, -0.7], [-0.3, -0.4, -0.1]])
    up = np.array([0.0, 0.0, 1.0])
    assert flip_edges(steep, LONG_DIAGONAL, fixed=0)[1] == 1, "the test lost its point"
    tris, count = flip_edges(steep, LONG_DIAGONAL, fixed=0, up=up)
    assert count == 0 and np.array_equal(tris, LONG_DIAGONAL)


def test_flips_mend_the_stretched_triangles_of_a_steep_saddle() -> None:
    v, f, loop = ring_mesh(circle(120), lambda x, y: 1.2 * (x**2 - y**2))
    on = core.fill_holes(v, f, loops=[loop])
    off = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(flip_edges=False))
    h_on, h_off = on.holes[0], off.holes[0]
    assert h_on.status == h_off.status == core.FILLED
    assert h_off.fallbacks["edge_flips"] == 0
    assert h_on.fallbacks["edge_flips"] > 50
    assert h_off.skewed_share > 0.1, "the situation did not arise: the test lost its point"
    assert h_on.skewed_share < 0.3 * h_off.skewed_share
    assert h_on.min_angle_deg > h_off.min_angle_deg + 5.0
    assert h_on.mean_skewness < h_off.mean_skewness
    assert_disk_closing(patch_of(on, 0), loop)
    again = core.fill_holes(v, f, loops=[loop])
    assert np.array_equal(again.triangles, on.triangles) and np.array_equal(again.vertices, on.vertices)


def test_a_patch_with_no_new_vertex_is_flipped_once_and_not_relaxed(monkeypatch) -> None:
    calls = {"relax": 0, "flip": 0}
    relax, flip = core.shaping.relax_tangentially, core.shaping.flip_edges

    def counting_relax(*args, **kwargs):
        calls["relax"] += 1
        return relax(*args, **kwargs)

    def counting_flip(*args, **kwargs):
        calls["flip"] += 1
        return flip(*args, **kwargs)

    monkeypatch.setattr(core.shaping, "relax_tangentially", counting_relax)
    monkeypatch.setattr(core.shaping, "flip_edges", counting_flip)
    for n, new_vertices in ((5, False), (40, True)):
        calls.update(relax=0, flip=0)
        v, f, loop = ring_mesh(circle(n))
        result = core.fill_holes(v, f, loops=[loop])
        assert result.holes[0].status == core.FILLED
        assert (len(result.vertices) > 0) == new_vertices
        if new_vertices:  # two blocks of relaxation, each followed by flips
            assert calls["relax"] >= 2 and calls["flip"] >= 3
        else:  # nothing can move: one pass of flips (again only after a pass that flipped an edge)
            assert calls["relax"] == 0 and calls["flip"] == 1
