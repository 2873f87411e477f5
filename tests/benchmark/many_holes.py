"""Time per hole as a mesh gets more holes: EAFM only, on a gently curved grid with small holes.

A scan can have thousands of small holes. Each hole's tests look at the faces and the earlier
patches near it, so the time per hole should stay about the same however many holes the mesh has
and however large it is. This script measures that: a grid with small holes (the 6 faces round one
vertex removed) 12 vertices apart, the grid grown with the number of holes, all filled in one
``core.fill_holes`` call (its outer border is left open, as the default policy does).

    .venv-bench/bin/python tests/benchmark/many_holes.py            # 100, 400 and 1,600 holes
    .venv-bench/bin/python tests/benchmark/many_holes.py 100 6400
    .venv-bench/bin/python tests/benchmark/many_holes.py --spacing 200 10   # 10 holes in 2M faces

``--spacing S`` puts the holes S vertices apart instead (a big scan with few holes: then the
time is mostly the engine's one pass over the whole mesh).

Prints one line per mesh: faces, loops (the holes and the outer border), holes filled, seconds,
milliseconds per loop.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import core  # noqa: E402

#: Grid vertices between two hole centres along each axis.
SPACING = 12


def holed_grid(holes: int, spacing: int = SPACING) -> tuple[np.ndarray, np.ndarray]:
    """A square grid, wavy in z, with ``holes`` holes ``spacing`` vertices apart: at each hole
    centre the 6 faces round one vertex are removed, which leaves a 6-edge rim."""
    n = int(np.ceil(np.sqrt(holes))) * spacing + spacing
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    v = np.column_stack([x.ravel(), y.ravel(), 0.1 * np.sin(0.3 * x.ravel()) * np.cos(0.2 * y.ravel())])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    half = spacing // 2
    centres = [i * n + j for i in range(half, n - half, spacing) for j in range(half, n - half, spacing)][:holes]
    return v, f[~np.isin(f, centres).any(axis=1)]


def main(argv: list[str]) -> int:
    spacing = SPACING
    if argv[:1] == ["--spacing"]:
        spacing, argv = int(argv[1]), argv[2:]
    for holes in [int(a) for a in argv] or [100, 400, 1600]:
        v, f = holed_grid(holes, spacing)
        t0 = time.perf_counter()
        result = core.fill_holes(v, f)
        seconds = time.perf_counter() - t0
        filled = sum(h.status == "filled" for h in result.holes)
        print(f"{len(f):>9,} faces  {len(result.holes):>5} loops  {filled:>5} filled  {seconds:7.2f} s  "
              f"{1000.0 * seconds / max(len(result.holes), 1):6.1f} ms per loop", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
