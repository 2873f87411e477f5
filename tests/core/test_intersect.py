"""The triangle–triangle test (core.intersect): the quick one-side rejection settles pairs the
same way as the full test, and the full test finds the crossings it is meant to."""

from __future__ import annotations

import numpy as np
import pytest

import core.intersect as intersect
from core.intersect import pair_hits


def _full(ta: np.ndarray, tb: np.ndarray, points: np.ndarray) -> np.ndarray:
    same = ta[:, :, None] == tb[:, None, :]
    pa, pb = points[ta], points[tb]
    size = np.maximum((np.maximum(pa.max(1), pb.max(1)) - np.minimum(pa.min(1), pb.min(1))).max(1), 1e-300)
    return intersect._full_pair_hits(same, pa, pb, size, 1e-7, 1e-4)


def _slivers(rng: np.random.Generator, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles whose corners lie on a line at generic coordinates (a normal of rounding noise,
    not zero), each with an edge through a well-shaped triangle."""
    points, ta, tb = [], [], []
    for i in range(k):
        a, b = rng.normal(size=3), rng.normal(size=3)
        line = [a + t * (b - a) for t in (0.0, rng.uniform(0.2, 0.8), 1.0)]
        # a triangle that the segment a-b pierces, around its middle
        mid, d = 0.5 * (a + b), (b - a) / np.linalg.norm(b - a)
        u = np.cross(d, rng.normal(size=3))
        u /= np.linalg.norm(u)
        v = np.cross(d, u)
        pierced = [mid + 2.0 * u, mid - u + 1.7 * v, mid - u - 1.7 * v]
        points += line + pierced
        ta.append([6 * i, 6 * i + 1, 6 * i + 2])
        tb.append([6 * i + 3, 6 * i + 4, 6 * i + 5])
    return np.array(points), np.array(ta), np.array(tb)


@pytest.mark.parametrize("layout", ["general", "nearly flat", "flat layers", "on a lattice", "slivers"])
def test_the_one_side_rejection_changes_no_answer(layout):
    rng = np.random.default_rng(len(layout))
    k = 4000
    if layout == "slivers":
        points, ta, tb = _slivers(rng, k)
        quick, full = pair_hits(ta, tb, points), _full(ta, tb, points)
        assert full.all() and np.array_equal(quick, full)
        return
    points = rng.normal(size=(60, 3))
    if layout == "nearly flat":
        points[:, 2] *= 1e-5  # (within the coplanar tolerance: the overlap test decides)
    elif layout == "flat layers":
        points[:, 2] = np.round(points[:, 2])
    elif layout == "on a lattice":
        points = np.round(points * 2.0) / 2.0  # coincident and aligned corners
    ta = np.array([rng.choice(60, 3, replace=False) for _ in range(k)])
    tb = np.array([rng.choice(60, 3, replace=False) for _ in range(k)])
    one = rng.random(k) < 0.4  # pairs sharing a corner, an edge
    tb[one, 0] = ta[one, 1]
    two = one & (rng.random(k) < 0.5)
    tb[two, 1] = ta[two, 2]
    keep = np.array([len(set(b.tolist())) == 3 for b in tb])
    ta, tb = ta[keep], tb[keep]
    quick, full = pair_hits(ta, tb, points), _full(ta, tb, points)
    assert np.array_equal(quick, full)
    assert 0.05 < full.mean() < 0.95  # (both answers occur)
    if layout != "nearly flat":  # (there the coplanar test has to decide nearly every pair)
        same = ta[:, :, None] == tb[:, None, :]
        pa, pb = points[ta], points[tb]
        margin = 2e-4 * np.ptp(np.concatenate([pa, pb], axis=1), axis=1).max(axis=1)
        settled = intersect._one_side(pa, pb, same.any(axis=1), margin) | intersect._one_side(pb, pa, same.any(axis=2), margin)
        assert settled.mean() > 0.5  # (the quick test does take most pairs)


def test_crossings_and_touchings():
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0],  # a triangle in z = 0
                  [0.2, 0.2, -1], [0.2, 0.2, 1], [0.3, 0.25, 1],  # one that pierces it
                  [0.2, 0.2, 0.5], [0.3, 0.25, 1], [0.25, 0.3, 1],  # one above it
                  [-1, -1, 1], [-1, -1, -1], [1, 1, 1], [1, 1, -1]])  # with corner 0: through its plane, away from it
    tb = np.array([[3, 4, 5], [6, 7, 8], [0, 9, 10], [0, 1, 11], [0, 11, 12]])
    ta = np.array([[0, 1, 2]] * 5)
    # pierced; clear above; a corner touching; an edge shared, folded up; through the inside from the corner
    assert pair_hits(ta, tb, p).tolist() == [True, False, False, False, True]


def test_boxes_compared_at_once_or_through_the_grid_give_the_same_pairs(monkeypatch):
    rng = np.random.default_rng(7)
    points = rng.uniform(0.0, 4.0, size=(400, 3))
    centres = rng.integers(0, 400, 300)
    tris = np.array([[c, *rng.choice(400, 2, replace=False)] for c in centres])
    # small triangles: each corner near its first one
    points_small = points.copy()
    for t in tris:
        points_small[t[1:]] = points[t[0]] + rng.normal(0.0, 0.3, (2, 3))
    query = np.arange(60)
    monkeypatch.setattr(intersect, "DIRECT_PAIRS", 10**9)
    at_once = intersect.intersecting_pairs(points_small, tris, query)
    monkeypatch.setattr(intersect, "DIRECT_PAIRS", 0)
    through_grid = intersect.intersecting_pairs(points_small, tris, query)
    assert len(at_once) > 5 and np.array_equal(at_once, through_grid)


def test_faces_in_a_box_are_those_the_whole_mesh_test_finds():
    # the faces filed in cells against a test of every face, on a mesh with a few far wider
    # faces and one with a NaN corner; boxes small and large, partly or wholly outside the mesh
    from core.surroundings import Mesh

    rng = np.random.default_rng(11)
    centres = rng.uniform(0.0, 10.0, size=(4000, 1, 3))
    v_small = (centres + rng.normal(0.0, 0.05, size=(4000, 3, 3))).reshape(-1, 3)  # small faces
    f = np.arange(len(v_small)).reshape(-1, 3)
    # two faces across the whole mesh (far wider than the rest) and one with a NaN corner
    k = len(v_small)
    v_small = np.vstack([v_small, [[0.0, 0.0, 0.0], [10.0, 10.0, 10.0], [0.0, 10.0, 5.0], [np.nan, 1.0, 1.0]]])
    f = np.vstack([f, [[k, k + 1, k + 2], [k + 2, k + 1, k], [k + 3, 0, 1]]])
    mesh = Mesh(v_small, f)
    f_lo, f_hi = mesh.face_boxes()
    sizes = [0.0, 0.05, 0.5, 2.0, 30.0]
    for k in range(100):
        lo = rng.uniform(-3.0, 12.0, 3)
        hi = lo + rng.uniform(0.0, sizes[k % len(sizes)], 3)
        with np.errstate(invalid="ignore"):
            expected = np.flatnonzero(np.all((f_lo <= hi) & (f_hi >= lo), axis=1))
        assert np.array_equal(mesh.faces_in_box(lo, hi), expected)
    assert len(mesh._cells[5]) == 3  # (the wide faces and the NaN one were set apart)
    # a box that touches a face only at the face's high corner finds it
    assert 7 in mesh.faces_in_box(f_hi[7], f_hi[7] + 1.0)


def test_the_patches_made_so_far_answer_as_their_plain_list_does():
    # the kept positions and boxes against stacking the patches, as each hole's tests did
    from core.surroundings import Mesh, Patches, earlier_triangles, position_lookup

    rng = np.random.default_rng(5)
    v = rng.uniform(0.0, 10.0, size=(300, 3))
    mesh = Mesh(v, np.arange(300).reshape(-1, 3))
    patches = Patches(mesh)
    plain: list[tuple[np.ndarray, np.ndarray]] = []
    first_new = len(v)
    reached = 0
    for k in range(40):
        pos = rng.uniform(0.0, 10.0, size=(k % 4, 3))  # (some patches have no new vertex)
        ids = np.concatenate([rng.choice(300, 3, replace=False), first_new + np.arange(len(pos))])
        tris = np.stack([ids, np.roll(ids, 1), np.roll(ids, 2)], axis=1)
        patches.append((pos, tris))
        plain.append((pos, tris))
        first_new += len(pos)
        new = rng.uniform(0.0, 10.0, size=(2, 3))
        probe = np.arange(first_new + 2)
        assert np.array_equal(position_lookup(mesh, patches, new)(probe), position_lookup(mesh, plain, new)(probe))
        lo = rng.uniform(0.0, 10.0, 3)
        hi = lo + rng.uniform(0.0, 3.0, 3)
        near = earlier_triangles(patches, lo, hi)
        every = earlier_triangles(plain, lo, hi)
        corners = position_lookup(mesh, plain, new)(every)
        meets = np.all((corners.min(axis=1) <= hi) & (corners.max(axis=1) >= lo), axis=1)
        # every triangle that reaches the box is among those of the patches kept as near
        assert {tuple(t) for t in every[meets].tolist()} <= {tuple(t) for t in near.tolist()}
        assert len(near) <= len(every)
        reached += int(meets.any())
    assert reached > 10, "the boxes reach some patches"


def test_a_patch_with_a_needle_is_not_vouched_for_by_facing_up():
    # a patch whose triangles all face up along a planar frame's normal cannot cross itself, in
    # exact arithmetic; a needle's normal is too uncertain for that (a crack's chord-split part
    # of needles to 179.1 deg, all facing up, had two folded onto each other), so its patch is
    # tested against itself
    from core.quality import triangle_angles
    from core.shaping import NEEDLE_DEG, faces_up

    up = np.array([0.0, 0.0, 1.0])
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.8, 0.0], [0.5, 0.004, 0.0]])
    assert faces_up(points, np.array([[0, 1, 2]]), up)
    needle = np.array([[0, 1, 3]])
    assert triangle_angles(points, needle).max() > NEEDLE_DEG
    assert not faces_up(points, needle, up)
