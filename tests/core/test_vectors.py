"""core.vectors stands for np.cross and np.roll everywhere in the engine: it must give the same
bits, for every shape of operands the engine passes."""

from __future__ import annotations

import numpy as np
import pytest

from core.vectors import cross, predecessors, successors


@pytest.mark.parametrize("shapes", [((500, 3), (500, 3)), ((3,), (500, 3)), ((500, 3), (3,)), ((3,), (3,)),
                                    ((4, 7, 3), (7, 3)), ((0, 3), (0, 3))])
def test_cross_is_np_cross_bit_for_bit(shapes: tuple[tuple[int, ...], tuple[int, ...]]) -> None:
    rng = np.random.default_rng(len(shapes[0]) * 10 + len(shapes[1]))
    u = rng.normal(size=shapes[0]) * 10.0 ** rng.integers(-8, 8, size=shapes[0])
    v = rng.normal(size=shapes[1])
    got, expected = cross(u, v), np.cross(u, v)
    assert got.shape == expected.shape
    assert np.array_equal(got, expected)
    assert u.size == 0 or np.any(got != 0.0), "the test lost its point"


@pytest.mark.parametrize("shape", [(7, 3), (7, 2), (7,), (1, 3), (0, 2), (0,)])
def test_a_loops_successors_and_predecessors_are_np_roll_by_one(shape: tuple[int, ...]) -> None:
    a = np.random.default_rng(len(shape)).normal(size=shape)
    assert np.array_equal(successors(a), np.roll(a, -1, axis=0))
    assert np.array_equal(predecessors(a), np.roll(a, 1, axis=0))
    assert np.array_equal(predecessors(successors(a)), a)
    assert shape[0] < 2 or not np.array_equal(successors(a), a), "the test lost its point"
