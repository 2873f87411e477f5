"""The sorts by vertex ids the engine relies on (core.loops): the same results as the plain numpy
calls they stand for, and the edge tests built on them against counts made one edge at a time."""

from __future__ import annotations

import numpy as np
import pytest

from core.loops import boundary_halfedges, has_opposite, in_sorted, lex_order, nonmanifold_edges, unique_ids


@pytest.mark.parametrize("bound", [1, 300, 1 << 16, (1 << 16) + 1, 10**6])
def test_the_order_by_two_keys_is_that_of_a_stable_sort_of_one(bound: int) -> None:
    rng = np.random.default_rng(bound)
    first, second = rng.integers(0, bound, 20000), rng.integers(0, bound, 20000)
    expected = np.argsort(first * bound + second, kind="stable")
    assert np.array_equal(lex_order(first, second, bound), expected)
    assert np.array_equal(lex_order(first, None, bound), np.argsort(first, kind="stable"))


@pytest.mark.parametrize("n", [5, 40, 70000])
def test_a_half_edge_has_an_opposite_where_isin_finds_one(n: int) -> None:
    # few vertices: many repeated edges, in both directions and in one, and edges a -> a
    rng = np.random.default_rng(n)
    a, b = rng.integers(0, n, 3000), rng.integers(0, n, 3000)
    b[:50] = a[:50]
    expected = np.isin(a * n + b, b * n + a)
    assert np.array_equal(has_opposite(a, b, n), expected)
    assert expected.any() and (n == 5 or not expected.all())
    assert has_opposite(a[:0], b[:0], n).shape == (0,)


@pytest.mark.parametrize("spread", [10, 100000])
def test_unique_ids_are_those_of_np_unique_with_the_inverse_flat(spread: int) -> None:
    # many ids for their range (marked in a mask) and few (sorted), as a (k, 3) array of faces
    rng = np.random.default_rng(spread)
    ids = rng.integers(0, spread, size=(4000, 3))
    unique, inverse = unique_ids(ids)
    expected, expected_inverse = np.unique(ids.ravel(), return_inverse=True)
    assert np.array_equal(unique, expected) and np.array_equal(inverse, expected_inverse)
    assert np.array_equal(unique[inverse].reshape(-1, 3), ids)
    assert unique_ids(ids[:0])[0].shape == (0,)


def test_keys_found_in_a_sorted_list_are_those_isin_finds() -> None:
    rng = np.random.default_rng(5)
    keys, listed = rng.integers(0, 500, 2000), np.unique(rng.integers(0, 500, 300))
    assert np.array_equal(in_sorted(keys, listed), np.isin(keys, listed))
    assert not in_sorted(keys, listed[:0]).any()


def test_edges_used_too_often_or_twice_one_way_and_the_boundary_match_a_count_of_each_edge() -> None:
    # small random triangle sets over few vertices: repeated, opposite and degenerate (a -> a) edges
    from collections import Counter

    rng = np.random.default_rng(6)
    for _ in range(500):
        tris = rng.integers(0, int(rng.integers(3, 10)), size=(int(rng.integers(1, 12)), 3))
        # (the half-edges as boundary_halfedges lists them: every triangle's first, then second, then third)
        half = [(t[i], t[(i + 1) % 3]) for i in range(3) for t in tris.tolist()]
        directed, undirected = Counter(half), Counter((min(a, b), max(a, b)) for a, b in half)
        bad = sorted(e for e, k in undirected.items()
                     if k > 2 or directed[e] > 1 or directed[(e[1], e[0])] > 1)
        assert nonmanifold_edges(tris).tolist() == [list(e) for e in bad]
        border = [list(h) for h in half if (h[1], h[0]) not in directed]
        assert boundary_halfedges(tris).tolist() == border


def _grid_faces(nx: int, ny: int) -> np.ndarray:
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    return np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])


@pytest.mark.parametrize("seed", range(4))
def test_loops_found_without_a_walk_are_those_the_walk_finds(seed: int) -> None:
    # sheets with many faces taken out: plain holes (found by pointer doubling), holes meeting
    # at a vertex, faces turned over and faces doubled (left to the walk), ids shuffled
    from core.loops import _plain_cycles, _walked_loops, trace_loops

    rng = np.random.default_rng(seed)
    plain = walked = 0
    for _ in range(150):
        f = _grid_faces(*rng.integers(2, 16, 2))
        f = f[rng.random(len(f)) > 0.5 * rng.random()]
        if rng.random() < 0.3:
            turn = rng.random(len(f)) < 0.1
            f[turn] = f[turn][:, ::-1]
        if rng.random() < 0.3:
            f = np.vstack([f, f[rng.integers(0, len(f), 2)]])
        f = rng.permutation(int(f.max()) + 1)[f]
        bhe = boundary_halfedges(f)
        cycles, rest = _plain_cycles(bhe)
        plain += len(cycles)
        walked += len(rest) > 0
        expected = sorted(_walked_loops(f, bhe), key=lambda lp: int(lp.min()))  # (every loop walked)
        found = trace_loops(f)
        assert len(found) == len(expected)
        assert all(np.array_equal(a, b) for a, b in zip(found, expected, strict=True))
    assert plain > 100 and walked > 20  # (both ways taken)
