"""The sparse SPD solvers behind fairing, against numpy's dense solve."""

from __future__ import annotations

import numpy as np
import pytest

from core import fairing


def _grid_patch(nx: int, ny: int, seed: int = 0):
    """A jittered, curved grid patch: points, triangles, and free vertices (all but the outer
    two rings)."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(nx * ny)]) + rng.uniform(-0.2, 0.2, (nx * ny, 3)) * [1, 1, 0]
    pts[:, 2] = np.sin(0.3 * pts[:, 0]) * np.cos(0.2 * pts[:, 1])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    free = np.zeros((ny, nx), dtype=bool)
    free[2:-2, 2:-2] = True
    return pts, tris, free.ravel()


def _grid_system(nx: int, ny: int, order: int, seed: int = 0):
    """The fairing system of a jittered grid patch with its outer two rings fixed."""
    pts, tris, free = _grid_patch(nx, ny, seed)
    rows, cols, vals, rhs = fairing.system(pts, tris, free, order, "cotangent")
    return rows, cols, vals, rhs, pts[free]


def _dense(rows, cols, vals, rhs):
    n = len(rhs)
    a = np.zeros((n, n))
    np.add.at(a, (rows, cols), vals)
    return np.linalg.solve(a, rhs)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_nested_dissection_and_block_tridiagonal_agree_with_the_dense_solve(order: int) -> None:
    rows, cols, vals, rhs, coords = _grid_system(48, 40, order)
    expected = _dense(rows, cols, vals, rhs)
    scale = np.abs(expected).max()
    dissected = fairing.solve_dissected(rows, cols, vals, rhs, coords, leaf=64)
    tridiagonal = fairing.solve_block_tridiagonal(rows, cols, vals, rhs)
    assert np.abs(dissected - expected).max() < 1e-8 * scale
    assert np.abs(tridiagonal - expected).max() < 1e-8 * scale


def _positions(kind: str, coords: np.ndarray) -> np.ndarray:
    """The unknowns' positions as given, all alike (a developed hole's new vertices before its
    membrane is faired), or four in five alike."""
    if kind == "alike":
        return np.zeros_like(coords)
    if kind == "mostly tied":
        out = coords.copy()
        out[np.arange(len(out)) % 5 != 0] = 0.0
        return out
    return coords


@pytest.mark.parametrize("kind", ["positions", "alike", "mostly tied"])
def test_the_separator_tree_covers_every_unknown_once_and_separates_its_halves(kind: str) -> None:
    rows, cols, _, rhs, coords = _grid_system(40, 36, 2)
    nodes = fairing._dissect(rows, cols, _positions(kind, coords), 64)
    owned = np.concatenate([own for own, _ in nodes])
    assert np.array_equal(np.sort(owned), np.arange(len(rhs)))
    assert len(nodes) > 7, "a large system is cut up"
    assert max(len(own) for own, children in nodes if not children) <= 64

    def subtree(k: int) -> np.ndarray:
        own, children = nodes[k]
        return np.concatenate([own] + [subtree(c) for c in children])

    side = np.full(len(rhs), -1)
    for k, (_, children) in enumerate(nodes):
        if len(children) == 2:
            side[:] = -1
            side[subtree(children[0])], side[subtree(children[1])] = 0, 1
            linked = (side[rows] >= 0) & (side[cols] >= 0) & (side[rows] != side[cols])
            assert not linked.any(), f"node {k}: an entry joins its two halves past the separator"


@pytest.mark.parametrize("parts", [1, 2])
def test_unknowns_at_one_position_are_still_dissected_into_small_fronts(parts: int) -> None:
    # by position nothing splits; the steps through the graph do (else: one dense front of all
    # the unknowns, gigabytes on a big developed hole). Two parts share no entry at all.
    rows, cols, vals, rhs, _ = _grid_system(60, 50, 2)
    n = len(rhs)
    rows, cols = np.concatenate([rows + k * n for k in range(parts)]), np.concatenate([cols + k * n for k in range(parts)])
    vals, rhs = np.tile(vals, parts), np.vstack([rhs] * parts)
    plan: dict = {}
    x = fairing.solve_dissected(rows, cols, vals, rhs, np.zeros((len(rhs), 3)), leaf=64, plan=plan)
    expected = _dense(rows, cols, vals, rhs)
    assert np.abs(x - expected).max() < 1e-8 * np.abs(expected).max()
    assert max(step[3] for step in plan["steps"]) < len(rhs) / 5


def test_many_parts_at_one_position_are_dissected_whole_part_by_whole_part() -> None:
    # 1,100 pairs of unknowns, no entry between pairs, all at one position: halving by the steps
    # from one end would peel one pair off per level (a recursion 1,100 deep); whole parts go
    # to each half instead
    pairs = 1100
    a = 2 * np.arange(pairs)
    rows = np.concatenate([a, a + 1, a, a + 1])
    cols = np.concatenate([a, a + 1, a + 1, a])
    vals = np.concatenate([np.full(2 * pairs, 4.0), np.full(2 * pairs, -1.0)])
    rhs = np.random.default_rng(1).random((2 * pairs, 3))
    x = fairing.solve_dissected(rows, cols, vals, rhs, np.zeros((2 * pairs, 3)), leaf=64)
    assert np.abs(x - _dense(rows, cols, vals, rhs)).max() < 1e-12


def test_a_kept_dissection_serves_only_a_system_with_the_same_entries() -> None:
    rows, cols, vals, rhs, coords = _grid_system(48, 40, 2)
    plan: dict = {}
    first = fairing.solve_dissected(rows, cols, vals, rhs, coords, leaf=64, plan=plan)
    assert "steps" in plan
    kept = plan["steps"]
    # the same entries, other values (the spatial solve after the height solve): plan reused
    again = fairing.solve_dissected(rows, cols, 2.0 * vals, rhs, coords, leaf=64, plan=plan)
    assert plan["steps"] is kept
    assert np.abs(again - 0.5 * first).max() < 1e-8 * np.abs(first).max()
    # another system: the plan must not be reused for it
    rows2, cols2, vals2, rhs2, coords2 = _grid_system(44, 42, 2, seed=1)
    other = fairing.solve_dissected(rows2, cols2, vals2, rhs2, coords2, leaf=64, plan=plan)
    expected = _dense(rows2, cols2, vals2, rhs2)
    assert plan["steps"] is not kept
    assert np.abs(other - expected).max() < 1e-8 * np.abs(expected).max()


def _sum_duplicates(rows, cols, vals, n):
    order, starts, r, c = fairing.summation(rows, cols, n)
    return r, c, fairing._summed(vals, order, starts)


def test_repeated_entries_are_summed_as_unique_would() -> None:
    rng = np.random.default_rng(3)
    n = 300
    rows, cols = rng.integers(0, n, 5000), rng.integers(0, n, 5000)
    vals = rng.normal(size=5000)
    r, c, v = _sum_duplicates(rows, cols, vals, n)
    key, inverse = np.unique(rows * n + cols, return_inverse=True)
    assert np.array_equal(r * n + c, key)
    assert np.allclose(v, np.bincount(inverse, weights=vals))
    # a size too large to pack key and position into one integer takes the other way
    big = 2**31
    r2, c2, v2 = _sum_duplicates(rows * 1000, cols, vals, big)
    assert np.array_equal(r2 * big + c2, np.unique(rows * 1000 * big + cols))
    assert np.isclose(v2.sum(), vals.sum())
    # the three ways (radix sorts up to RADIX_MAX, packed keys, a plain sort) put the entries
    # in one order, so the sums do not depend on the matrix's size
    orders = [fairing.summation(rows, cols, size)[0] for size in (n, fairing.RADIX_MAX + 1, big)]
    assert all(np.array_equal(orders[0], other) for other in orders[1:])


@pytest.mark.parametrize("order", [2, 3])
def test_a_second_system_on_the_same_patch_reuses_the_index_work_and_matches_a_fresh_one(order: int) -> None:
    pts, tris, free = _grid_patch(20, 18)
    plan: dict = {}
    first = fairing.system(pts, tris, free, order, "cotangent", plan=plan)
    moved = pts + 0.05 * np.sin(pts[:, [1, 2, 0]] * 7.0)  # other weights, same pattern
    again = fairing.system(moved, tris, free, order, "cotangent", plan=plan)
    fresh = fairing.system(moved, tris, free, order, "cotangent")
    assert again[0] is first[0]  # the pattern was reused ...
    for a, b in zip(again, fresh, strict=True):
        assert np.array_equal(a, b)  # ... and gives exactly what a fresh build does
    other = free.copy()
    other[np.flatnonzero(free)[0]] = False  # another set of free vertices: built anew
    changed = fairing.system(moved, tris, other, order, "cotangent", plan=plan)
    assert changed[0] is not first[0]
    for a, b in zip(changed, fairing.system(moved, tris, other, order, "cotangent"), strict=True):
        assert np.array_equal(a, b)


def test_the_order_three_system_minimises_the_laplacians_dirichlet_energy() -> None:
    """Built edge by edge with dense matrices: ``sum w_ab (L_a - L_b)^2`` over the edges between
    vertices with a complete star, ``L = M^-1 K x``; the free vertices' minimiser must be the
    system's solution. The grid's outer ring has no complete star and takes part in no term."""
    pts, tris, free = _grid_patch(11, 10, seed=4)
    free = free.reshape(10, 11)
    free[2, 2:-2] = False  # three fixed rows at the bottom: two rings of Laplacians round the free part
    free = free.ravel()
    rows, cols, vals, rhs = fairing.system(pts, tris, free, 3, "cotangent")
    i, j, w, mass = fairing.laplacian(pts, tris, "cotangent")
    n = len(pts)
    k = np.zeros((n, n))
    np.add.at(k, (i, j), -w)
    k[np.arange(n), np.arange(n)] = -k.sum(axis=1)
    lap = k / mass[:, None]
    complete = fairing._complete_stars(tris, n)
    assert not complete.reshape(10, 11)[0].any() and complete.reshape(10, 11)[1, 1:-1].all()
    g = np.array([np.sqrt(wab) * (lap[a] - lap[b]) for a, b, wab in zip(i, j, w, strict=True)
                  if a < b and complete[a] and complete[b]])
    expected = np.linalg.solve(g[:, free].T @ g[:, free], -g[:, free].T @ (g[:, ~free] @ pts[~free]))
    assert np.allclose(_dense(rows, cols, vals, rhs), expected, atol=1e-9)
    # the sparse solvers take it as they take the others
    assert np.allclose(fairing.solve_block_tridiagonal(rows, cols, vals, rhs), expected, atol=1e-9)


def test_an_order_three_system_with_no_old_laplacian_to_hold_it_is_the_thin_plates() -> None:
    """A fan whose rim is the border: no old vertex has its whole star, so no fixed Laplacian
    holds the free one's and the order-3 energy would be singular; the thin plate is built."""
    angles = np.linspace(0.0, 2.0 * np.pi, 7)[:-1]
    pts = np.vstack([[0.0, 0.0, 0.3], np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])])
    tris = np.array([[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)])
    free = np.zeros(7, dtype=bool)
    free[0] = True
    for a, b in zip(fairing.system(pts, tris, free, 3, "cotangent"), fairing.system(pts, tris, free, 2, "cotangent"),
                    strict=True):
        assert np.array_equal(a, b)
    assert np.allclose(fairing.fair(pts, tris, free, "triharmonic", "cotangent")[0], [0.0, 0.0, 0.0], atol=1e-12)


def test_each_corner_weighs_the_part_of_its_triangle_nearest_to_it_as_mixed_voronoi_areas_do() -> None:
    """The lumped mass splits each triangle among its corners: a triangle with no obtuse angle
    by the regions nearer to each corner than to the other two (estimated by sampling the
    triangle), an obtuse one half to the obtuse corner and a quarter to each other; the masses
    add up to the area whatever the triangulation."""
    rng = np.random.default_rng(7)
    acute = obtuse = 0
    while acute < 20 or obtuse < 20:
        tri = rng.normal(size=(3, 3))
        cos_min = min(np.dot(u, w) / np.linalg.norm(u) / np.linalg.norm(w)
                      for k in range(3) for u, w in [(tri[(k + 1) % 3] - tri[k], tri[(k + 2) % 3] - tri[k])])
        if abs(cos_min) < 0.05:
            continue  # (too near a right angle for the sampled shares to tell the two rules apart)
        shares = fairing._mixed_shares(tri[None, 0], tri[None, 1], tri[None, 2], np.zeros(1, dtype=bool))[0]
        assert shares.sum() == pytest.approx(1.0, abs=1e-12)
        if cos_min > 0.0:
            acute += 1
            ab = rng.uniform(size=(40_000, 2))
            ab[ab.sum(axis=1) > 1] = 1.0 - ab[ab.sum(axis=1) > 1]  # uniform over the triangle
            pts = tri[0] + ab[:, :1] * (tri[1] - tri[0]) + ab[:, 1:] * (tri[2] - tri[0])
            nearest = np.argmin(np.linalg.norm(pts[:, None] - tri[None], axis=2), axis=1)
            assert np.allclose(shares, np.bincount(nearest, minlength=3) / len(pts), atol=0.012)
        else:
            obtuse += 1
            assert sorted(shares) == [0.25, 0.25, 0.5]
    pts, tris, _ = _grid_patch(9, 7, seed=2)
    *_, mass = fairing.laplacian(pts, tris, "cotangent")
    p = pts[tris]
    area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    assert mass.sum() == pytest.approx(area, rel=1e-12)


def test_a_small_system_is_solved_densely_and_agrees_with_the_level_elimination() -> None:
    rows, cols, vals, rhs, coords = _grid_system(12, 11, 2)
    assert len(rhs) <= fairing.DENSE_MAX_SIZE, "the grid is small enough for the dense path"
    dense = fairing.solve_dense(rows, cols, vals, rhs)
    tridiagonal = fairing.solve_block_tridiagonal(rows, cols, vals, rhs)
    scale = np.abs(tridiagonal).max()
    assert np.abs(dense - tridiagonal).max() < 1e-9 * scale
    assert np.abs(fairing.solve_spd(rows, cols, vals, rhs, coords) - dense).max() == 0.0


def test_row_sums_are_those_of_add_at_in_the_same_order() -> None:
    # many entries per row (the order of the additions shows in the last bits), empty rows, one column
    rng = np.random.default_rng(5)
    rows = rng.integers(0, 300, 20000)
    values = rng.normal(size=(20000, 3)) * 10.0 ** rng.integers(-6, 6, size=(20000, 1))
    for cols in (3, 1):
        expected = np.zeros((400, cols))
        np.add.at(expected, rows, values[:, :cols])
        assert np.array_equal(fairing._row_sums(rows, values[:, :cols], 400), expected)
    assert fairing._row_sums(rows[:0], values[:0], 7).shape == (7, 3)
