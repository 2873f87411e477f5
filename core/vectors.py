"""Small array helpers every step uses: the row-wise cross product, a closed loop's neighbours.

``np.cross`` moves axes and checks shapes on every call: on the few-row arrays of a small hole
it costs several times the arithmetic (a 100-hole grid of 6-edge holes made 2,199 calls taking
0.13 s). ``cross`` does the same multiplications and subtractions, so the results are the same
bits (and writing them into one array is also faster on large ones: 0.3 against 2.3 ms for
40,000 rows). ``np.roll`` likewise costs about five times a concatenation on a short loop (the
same grid: 4,708 calls); ``successors`` and ``predecessors`` are those concatenations.
"""

from __future__ import annotations

import numpy as np


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``np.cross(u, v)`` over the last axis of length 3 (broadcast like ``np.cross``)."""
    u = np.asarray(u, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    np.subtract(u1 * v2, u2 * v1, out=out[..., 0])
    np.subtract(u2 * v0, u0 * v2, out=out[..., 1])
    np.subtract(u0 * v1, u1 * v0, out=out[..., 2])
    return out


def successors(a: np.ndarray) -> np.ndarray:
    """Each entry's next one along a closed loop (rows of ``a``): ``np.roll(a, -1, axis=0)``."""
    return np.concatenate([a[1:], a[:1]])


def predecessors(a: np.ndarray) -> np.ndarray:
    """Each entry's previous one along a closed loop: ``np.roll(a, 1, axis=0)``."""
    return np.concatenate([a[-1:], a[:-1]])
