"""core.vectors.cross stands for np.cross everywhere in the engine: it must give the same bits,
for every shape of operands the engine passes."""

from __future__ import annotations

import numpy as np
import pytest

from core.vectors import cross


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
