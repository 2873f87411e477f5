"""Fairing: move the patch's new vertices so the patch follows the surrounding surface.

The free vertices minimise a Laplacian energy with every old vertex fixed:

- harmonic (k = 1): ``K_FF x_F = -K_FB x_B`` — a membrane, which flattens;
- bi-harmonic (k = 2): the rows of ``K M⁻¹ K`` at the free vertices. They reach the rim and the
  ring of old vertices outside it, so those two rings act as boundary conditions and the patch
  meets the surface with matching tangents;
- tri-harmonic (k = 3): the Dirichlet energy of the Laplacian ``L = M⁻¹ K x``, summed over the
  edges between vertices whose star the system holds; the Laplacians of the rim and of the ring
  outside it take part, so three rings of old vertices fix it and the patch meets the surface
  with matching curvature.

``K`` is the symmetric Laplacian (cotangent weights clamped at zero, or uniform weights) and
``M`` the lumped mass (the mixed Voronoi areas around the vertex, or its degree). The systems
are symmetric positive definite. numpy has no sparse solver (and Blender ships no scipy), so they
are solved directly. Systems of a few hundred unknowns as one dense matrix. Medium ones: the
unknowns are ordered by breadth-first levels over the system's own graph, which makes the matrix
block tridiagonal, and the blocks are eliminated in turn (cost about the number of levels times
the cube of a level's size, which grows as n^2). Large ones: nested dissection by the unknowns'
positions and multifrontal elimination (cost about n^1.5; 1.7 s instead of 3.2 s at 75,000
unknowns, measured).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .cancel import checkpoint
from .loops import RADIX_MAX, boundary_halfedges, lex_order, ranges, vertex_neighbours
from .vectors import cross

#: The order of the Laplacian energy each fairing mode minimises.
FAIRING_ORDER = {"harmonic": 1, "biharmonic": 2, "triharmonic": 3}

#: Largest cotangent weight (that of 3°): slivers must not make the systems ill-conditioned.
COT_MAX = 1.0 / np.tan(np.radians(3.0))


def laplacian(points: np.ndarray, triangles: np.ndarray, weights: str, up: np.ndarray | None = None,
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Off-diagonal entries (rows, cols, values) of ``-K`` (positive weights) and the mass per vertex.

    Returns ``(i, j, w, mass)``: undirected edges listed in both directions with weight ``w > 0``;
    the diagonal of K is the row sum of w. With ``up`` given (a flat layout), a face that appears
    turned over as seen along it (a folded face of a messy rim) is weighted as an equilateral
    triangle of median size: its own cotangents are meaningless and were measured to throw the
    faired patch far off the surface.
    """
    t = triangles
    n = len(points)
    if weights == "cotangent":
        p0, p1, p2 = points[t[:, 0]], points[t[:, 1]], points[t[:, 2]]
        normal_vec = cross(p1 - p0, p2 - p0)
        doubled = np.linalg.norm(normal_vec, axis=1)
        folded = (normal_vec @ up <= 0.0) if up is not None else np.zeros(len(t), dtype=bool)
        if folded.any() and (~folded).any():
            doubled[folded] = float(np.median(doubled[~folded]))
        # degenerate faces (folded rings in real scans) must not blow the weights up
        doubled = np.maximum(doubled, 1e-6 * float(np.median(doubled)) + 1e-300)
        dots = corner_dots(p0, p1, p2)
        # the cotangent of the angle at each corner, which lies opposite the edge between the other two
        cots = [d / doubled for d in dots]
        for c in cots:
            c[folded] = 1.0 / np.sqrt(3.0)
            # a sliver (a face seen edge-on in a flat layout) would weigh its edges almost
            # infinitely and make the system ill-conditioned: at most the cotangent of 3°
            np.minimum(c, COT_MAX, out=c)
        w_edges = np.concatenate([0.5 * cots[0], 0.5 * cots[1], 0.5 * cots[2]])
        ei = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
        ej = np.concatenate([t[:, 2], t[:, 0], t[:, 1]])
        w_edges = np.maximum(w_edges, 0.0)
        area = 0.5 * doubled
        mass = np.bincount(t.ravel(), weights=(area[:, None] * _mixed_shares(p0, p1, p2, folded, dots)).ravel(), minlength=n)
    else:
        ei = np.concatenate([t[:, 0], t[:, 1], t[:, 2]])
        ej = np.concatenate([t[:, 1], t[:, 2], t[:, 0]])
        w_edges = np.ones(len(ei))
        mass = np.zeros(n, dtype=np.float64)
    order, starts, i, j = summation(np.minimum(ei, ej), np.maximum(ei, ej), n)
    w = _summed(w_edges, order, starts)
    if weights != "cotangent":
        w = np.ones_like(w)
    # a small floor keeps the graph connected where clamping zeroed a weight
    positive = w[w > 0]
    floor = 1e-3 * (positive.mean() if positive.size else 1.0)
    w = np.maximum(w, floor)
    if weights != "cotangent":
        mass = np.bincount(np.concatenate([i, j]), minlength=n).astype(np.float64)
    mass = np.maximum(mass, 1e-6 * float(mass.mean()) + 1e-300)
    return np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([w, w]), mass


def corner_dots(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> list[np.ndarray]:
    """At each corner k of the triangles (p0, p1, p2), the dot product of its two edges (its
    angle's cosine times their lengths): the cotangent weights and the mixed areas both use it."""
    corners = (p0, p1, p2)
    return [np.einsum("ij,ij->i", corners[(k + 1) % 3] - corners[k], corners[(k + 2) % 3] - corners[k])
            for k in range(3)]


def _mixed_shares(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, folded: np.ndarray,
                  dot: list[np.ndarray] | None = None) -> np.ndarray:
    """Each corner's share ``(m, 3)`` of its triangle's area in the lumped mass: the mixed
    Voronoi areas of Meyer et al. (2003), the operator CGAL's fairing uses too. A triangle with
    no obtuse angle gives each corner the part of it nearer to that corner than to the other two
    (``(|ab|^2 cot c + |ac|^2 cot b) / 8`` at a); an obtuse one gives half to the obtuse corner
    and a quarter to each other. Folded faces (weighted as equilateral) and degenerate ones
    split in thirds. Measured against thirds on the benchmark's 23 ground-truth holes up to 200
    edges: the deviation's geometric mean ratio to CGAL's C1 0.784 -> 0.781, and lower on
    the elephant and the 1,000- and 2,000-edge holes."""
    dot = corner_dots(p0, p1, p2) if dot is None else dot
    sq = [np.einsum("ij,ij->i", e, e) for e in (p2 - p1, p0 - p2, p1 - p0)]  # sq[k]: the edge opposite k
    cross_sq = sq[1] * sq[2] - dot[0] ** 2  # |(p1 - p0) x (p2 - p0)|^2, four times the area squared
    shares = np.full((len(p0), 3), 1.0 / 3.0)
    obtuse = np.stack([d < 0.0 for d in dot], axis=1)
    sharp = ~obtuse.any(axis=1) & ~folded & (cross_sq > 1e-12 * np.maximum(sq[1] * sq[2], 1e-300))
    for k in range(3):
        # |ab|^2 cot c / (8 area) = |ab|^2 dot_c / (4 cross^2), with ab the edge opposite c
        b, c = (k + 1) % 3, (k + 2) % 3
        shares[sharp, k] = (sq[c][sharp] * dot[c][sharp] + sq[b][sharp] * dot[b][sharp]) / (4.0 * cross_sq[sharp])
    blunt = obtuse.any(axis=1) & ~folded
    shares[blunt] = np.where(obtuse[blunt], 0.5, 0.25)
    return shares


def summation(rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """How the COO entries at ``(rows, cols)`` of an ``n x n`` matrix sum up, sorted by row then
    column: ``(order, starts, r, c)`` such that ``np.add.reduceat(vals[order], starts)`` are the
    summed values at ``(r, c)``. Up to ``RADIX_MAX`` rows :func:`core.loops.lex_order` sorts
    them by radix; beyond, each entry's key and position are packed into one integer for one
    plain sort (both several times faster than ``np.unique`` with its inverse)."""
    n = int(n)
    key = rows.astype(np.int64) * n + cols
    shift = int(len(key)).bit_length()
    if n <= RADIX_MAX or len(key) == 0 or (n * n).bit_length() + shift > 62:
        # (beyond RADIX_MAX only where key and position are too large to pack: the slow way)
        order = lex_order(rows, cols, n)
        sorted_key = key[order]
    else:
        packed = np.sort((key << shift) | np.arange(len(key), dtype=np.int64))
        sorted_key = packed >> shift
        order = packed & ((1 << shift) - 1)
    starts = np.flatnonzero(np.concatenate([[True], sorted_key[1:] != sorted_key[:-1]])) if len(key) else order
    uniq = sorted_key[starts]
    return order, starts, uniq // n, uniq % n


def _row_sums(rows: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """``out[rows[k]] += values[k]`` into ``(n, d)`` zeros: ``np.add.at``, the same sums in the
    same order, by one bincount per column (several times faster)."""
    return np.stack([np.bincount(rows, weights=values[:, d], minlength=n) for d in range(values.shape[1])], axis=1)


def _summed(vals: np.ndarray, order: np.ndarray | None, starts: np.ndarray) -> np.ndarray:
    """The sums of :func:`summation`; ``order`` ``None``: ``vals`` are in that order already."""
    if not len(starts):
        return np.zeros(0)
    return np.add.reduceat(vals if order is None else vals[order], starts)


def _row_pairs(rows: np.ndarray, cols: np.ndarray, n_rows: int, n_cols: int) -> dict:
    """The products a Gram matrix ``G^T G`` sums, for the entries ``(rows, cols)`` of ``G``
    (sorted by row): each entry with itself and the later entries of its row, as positions
    ``left``, ``right`` into the entries, in the order that sums them per pair of columns
    (``starts``), and the matrix's pattern ``(rows, cols)`` — the pairs on and above the
    diagonal, then the mirror of those off it (``off``; values go ``[upper, upper[off]]``)."""
    counts = np.bincount(rows, minlength=n_rows)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rep = first[rows] + counts[rows] - np.arange(len(rows))  # (the entry itself and those after it)
    left = np.repeat(np.arange(len(rows)), rep)
    right = left + np.arange(len(left)) - np.repeat(np.cumsum(rep) - rep, rep)
    checkpoint()
    lo, hi = np.minimum(cols[left], cols[right]), np.maximum(cols[left], cols[right])
    order, starts, a_rows, a_cols = summation(lo, hi, n_cols)
    off = a_rows != a_cols
    small = np.int32 if len(rows) < 2**31 else np.int64
    return {"left": left[order].astype(small), "right": right[order].astype(small), "starts": starts,
            "rows": np.concatenate([a_rows, a_cols[off]]), "cols": np.concatenate([a_cols, a_rows[off]]), "off": off}


def _cached_pattern(plan: dict | None, key: str, n: int, triangles: np.ndarray, free: np.ndarray,
                    build: Callable[[], dict]) -> dict:
    """The index work kept in ``plan`` under ``key`` if it was made for the same triangles and
    free vertices, else ``build()`` (kept for the next system)."""
    cached = plan.get(key) if plan is not None else None
    if cached is not None and cached[0] == n and np.array_equal(cached[1], triangles) and np.array_equal(cached[2], free):
        return cached[3]
    pattern = build()
    if plan is not None:
        plan[key] = (n, triangles.copy(), free.copy(), pattern)  # (copies: callers may reuse theirs)
    return pattern


def _bilaplacian_pattern(i: np.ndarray, j: np.ndarray, free: np.ndarray, n: int) -> dict:
    """The index work of the order-2 system for the Laplacian's edge list ``(i, j)``: it depends
    on the mesh and the free vertices only, so a second system on the same patch reuses it.

    ``K`` has the diagonal and the edges; row ``r`` of ``K`` that touches a free vertex adds
    ``K_ra K_rb / M_r`` to entry ``(a, b)`` of the system for every two free columns ``a, b`` of
    that row. Those products are listed here already in the order that sums them."""
    k_rows = np.concatenate([np.arange(n), i])
    k_cols = np.concatenate([np.arange(n), j])
    k_order, k_starts, r, cols = summation(k_rows, k_cols, n)
    row_of = r
    checkpoint()
    is_free = free[cols]
    touches = np.zeros(n, dtype=bool)  # rows that touch a free vertex
    touches[row_of[is_free]] = True
    fixed = np.flatnonzero(~is_free & touches[row_of])
    sel = np.flatnonzero(is_free & touches[row_of])
    free_idx = np.flatnonzero(free)
    local = -np.ones(n, dtype=np.int64)
    local[free_idx] = np.arange(len(free_idx))
    fr, fcol = row_of[sel], local[cols[sel]]
    # a pair of free unknowns shows up once for every row the two share: summed, the solver
    # gets about a third of the entries
    pairs = _row_pairs(fr, fcol, n, len(free_idx))
    checkpoint()
    small = np.int32 if max(len(sel), n) < 2**31 else np.int64
    return {"k": (k_order, k_starts, row_of, cols), "fixed": fixed, "sel": sel, "fr": fr, "fcol": fcol,
            "row": fr[pairs["left"]].astype(small), "n_free": len(free_idx), **pairs}


def system(points: np.ndarray, triangles: np.ndarray, free: np.ndarray, order: int, weights: str,
           values: np.ndarray | None = None, up: np.ndarray | None = None, plan: dict | None = None):
    """Sparse SPD system ``(rows, cols, vals)`` over the free vertices and its right-hand side.

    The weights come from ``points`` (3D); the fixed values are ``values`` (default: the points).
    ``plan`` (a dict, empty at first) keeps the order-2 system's index work for the next system
    on the same triangles and free vertices (:func:`_bilaplacian_pattern`).
    """
    n = len(points)
    values = points if values is None else values
    i, j, w, mass = laplacian(points, triangles, weights, up)
    diag = np.bincount(i, weights=w, minlength=n)
    k_vals = np.concatenate([diag, -w])  # K = diag - W (rows i, cols j)
    if order == 1:
        k_rows = np.concatenate([np.arange(n), i])
        k_cols = np.concatenate([np.arange(n), j])
        free_idx = np.flatnonzero(free)
        local = -np.ones(n, dtype=np.int64)
        local[free_idx] = np.arange(len(free_idx))
        keep = free[k_rows]
        r, c, v = k_rows[keep], k_cols[keep], k_vals[keep]
        fc = free[c]
        rhs = _row_sums(local[r[~fc]], -v[~fc, None] * values[c[~fc]], len(free_idx))
        return local[r[fc]], local[c[fc]], v[fc], rhs
    if order == 3:
        if _anchored(triangles, free, i, j, n):
            return _triharmonic_system(triangles, free, i, j, w, k_vals, mass, values, plan)
        order = 2  # (no old Laplacian to hold the free ones: the energy would be singular)
    # order 2: A = K_{:,F}^T M^-1 K_{:,F}, b = -K_{:,F}^T M^-1 K_{:,B} x_B, summed over rows r of K
    checkpoint()
    pattern = _cached_pattern(plan, "pattern", n, triangles, free, lambda: _bilaplacian_pattern(i, j, free, n))
    k_order, k_starts, row_of, cols = pattern["k"]
    vals = _summed(k_vals, k_order, k_starts)
    # Kx_B per row (fixed part)
    fb = pattern["fixed"]
    fixed_part = _row_sums(row_of[fb], vals[fb, None] * values[cols[fb]], n)
    fr, fcol = pattern["fr"], pattern["fcol"]
    fval = vals[pattern["sel"]]
    inv_mass = 1.0 / mass
    upper = _summed(fval[pattern["left"]] * fval[pattern["right"]] * inv_mass[pattern["row"]],
                    None, pattern["starts"])
    a_vals = np.concatenate([upper, upper[pattern["off"]]])
    rhs = _row_sums(fcol, -(fval * inv_mass[fr])[:, None] * fixed_part[fr], pattern["n_free"])
    return pattern["rows"], pattern["cols"], a_vals, rhs


def _complete_stars(triangles: np.ndarray, n: int) -> np.ndarray:
    """Whether each vertex lies on no border edge of ``triangles`` (its star is all there)."""
    complete = np.ones(n, dtype=bool)
    complete[boundary_halfedges(triangles).ravel()] = False
    return complete


def _anchored(triangles: np.ndarray, free: np.ndarray, i: np.ndarray, j: np.ndarray, n: int) -> bool:
    """Whether some old vertex next to a free one has its whole star in ``triangles``: its
    Laplacian is then fixed and holds the order-3 energy's minimiser. Without one (every rim
    vertex on another border, or an earlier patch not in the triangles) a Laplacian constant over
    the free vertices costs nothing and the system is singular."""
    beside = np.zeros(n, dtype=bool)
    beside[j[free[i]]] = True
    return bool(np.any(beside & ~free & _complete_stars(triangles, n)))


def _triharmonic_pattern(triangles: np.ndarray, free: np.ndarray, i: np.ndarray, j: np.ndarray, n: int) -> dict:
    """The index work of :func:`_triharmonic_system`, which depends on the mesh and the free
    vertices only (a second system on the same patch reuses it)."""
    k_rows = np.concatenate([np.arange(n), i])
    k_cols = np.concatenate([np.arange(n), j])
    k_order, k_starts, kr, kc = summation(k_rows, k_cols, n)
    indptr = np.searchsorted(kr, np.arange(n + 1))
    complete = _complete_stars(triangles, n)
    # edges once (a < b), both ends with a Laplacian, and at least one Laplacian that involves a
    # free vertex (the others add a constant to the energy)
    touches = np.zeros(n, dtype=bool)
    touches[kr[free[kc]]] = True
    once = np.flatnonzero((i < j) & complete[i] & complete[j] & (touches[i] | touches[j]))
    n_rows = len(once)
    checkpoint()
    # row e of G takes row a of K (scaled by +sqrt(w) / m_a) and row b (by -sqrt(w) / m_b)
    g_row, g_at, g_end = [], [], []
    for side, v in enumerate((i[once], j[once])):
        lens = indptr[v + 1] - indptr[v]
        g_row.append(np.repeat(np.arange(n_rows), lens))
        g_at.append(ranges(indptr[v], indptr[v + 1]))
        g_end.append(np.full(int(lens.sum()), side, dtype=np.int8))
    at, end, entry_row = np.concatenate(g_at), np.concatenate(g_end), np.concatenate(g_row)
    g_order, g_starts, gr, gc = summation(entry_row, kc[at], max(n_rows, n))
    checkpoint()
    free_idx = np.flatnonzero(free)
    local = -np.ones(n, dtype=np.int64)
    local[free_idx] = np.arange(len(free_idx))
    is_free = free[gc]
    fr, fcol = gr[is_free], local[gc[is_free]]
    return {"k": (k_order, k_starts), "once": once, "at": at, "end": end, "entry_row": entry_row,
            "g": (g_order, g_starts, gr, gc), "is_free": is_free, "fr": fr, "fcol": fcol,
            "pairs": _row_pairs(fr, fcol, n_rows, len(free_idx)), "n_rows": n_rows, "n_free": len(free_idx)}


def _triharmonic_system(triangles: np.ndarray, free: np.ndarray, i: np.ndarray, j: np.ndarray,
                        w: np.ndarray, k_vals: np.ndarray, mass: np.ndarray, values: np.ndarray,
                        plan: dict | None):
    """The order-3 system: the free vertices minimise ``sum w_ab (L_a - L_b)^2`` over the edges
    between vertices with a complete star, where ``L = M^-1 K x`` is the Laplacian at a vertex —
    the Dirichlet energy of the Laplacian (curvature-continuous with the surrounding surface).

    Written as ``|G x|^2`` with one row of ``G`` per such edge, ``G_e = sqrt(w_ab) (L_a - L_b)``,
    the system is ``G_F^T G_F x_F = -G_F^T G_B x_B``. A vertex whose star the triangles do not
    hold (the edge of the local mesh, a border of the surface) has no Laplacian and takes part
    in no row, so ``triangles`` must hold the stars of the rim and of the ring round it."""
    n = len(mass)
    pattern = _cached_pattern(plan, "pattern3", n, triangles, free, lambda: _triharmonic_pattern(triangles, free, i, j, n))
    kv = _summed(k_vals, *pattern["k"])
    once, at, end = pattern["once"], pattern["at"], pattern["end"]
    root = np.sqrt(w[once])
    scale = np.stack([root / mass[i[once]], -root / mass[j[once]]])  # (2, rows)
    g_order, g_starts, gr, gc = pattern["g"]
    gv = _summed(kv[at] * scale[end, pattern["entry_row"]], g_order, g_starts)
    checkpoint()
    is_free = pattern["is_free"]
    fixed_part = _row_sums(gr[~is_free], gv[~is_free, None] * values[gc[~is_free]], pattern["n_rows"])
    fr, fcol, fval = pattern["fr"], pattern["fcol"], gv[is_free]
    rhs = _row_sums(fcol, -fval[:, None] * fixed_part[fr], pattern["n_free"])
    pairs = pattern["pairs"]
    upper = _summed(fval[pairs["left"]] * fval[pairs["right"]], None, pairs["starts"])
    return pairs["rows"], pairs["cols"], np.concatenate([upper, upper[pairs["off"]]]), rhs


def _adjacency(rows: np.ndarray, cols: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The matrix graph as adjacency lists: ``nbr[indptr[i]:indptr[i + 1]]`` are the unknowns
    joined to unknown i by an off-diagonal entry."""
    off = rows != cols
    order = lex_order(rows[off], None, n)
    return np.searchsorted(rows[off][order], np.arange(n + 1)), cols[off][order]


def _bfs_levels(rows: np.ndarray, cols: np.ndarray, n: int) -> np.ndarray:
    """Breadth-first level of every unknown over the matrix graph, from a far-out start.

    Components are numbered one after the other. Neighbours in the graph differ by at most one
    level, so the matrix in level order is block tridiagonal.
    """
    indptr, c = _adjacency(rows, cols, n)

    def sweep(start: int, level: np.ndarray, base: int) -> tuple[int, int]:
        level[start] = base
        frontier = np.array([start])
        depth, last = base, start
        while True:
            nb = np.unique(c[ranges(indptr[frontier], indptr[frontier + 1])])
            nb = nb[level[nb] < 0]
            if nb.size == 0:
                return depth, last
            depth += 1
            level[nb] = depth
            frontier = nb
            last = int(nb[0])

    level = -np.ones(n, dtype=np.int64)
    base = 0
    while True:
        todo = np.flatnonzero(level < 0)
        if todo.size == 0:
            return level
        probe = level.copy()
        _, far = sweep(int(todo[0]), probe, base)  # a far-out vertex: one end of a long path
        depth, _ = sweep(far, level, base)
        base = depth + 1


#: Unknowns below which a system is solved by block-tridiagonal elimination in one piece, and
#: the size of the nested dissection's leaves above it (measured on the bi-harmonic systems of
#: 500-, 1,000- and 2,000-edge holes: leaves of 96 to 128 unknowns are the fastest, 256 take
#: 10-25 % longer, 1,024 three times as long).
DISSECTION_MIN_SIZE = 4000
LEAF_SIZE = 128

#: Unknowns up to which a system is solved as one dense matrix: below this the dense solve is
#: the quicker (measured on the fairing systems of the 20- to 200-edge scaling holes and the
#: elephant's: 1-19 unknowns 0.03 ms against 0.2-0.9 ms by levels, 169 unknowns 0.8 ms against
#: 3.3 ms, 684 unknowns 22 ms against 10 ms).
DENSE_MAX_SIZE = 300


def solve_spd(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, rhs: np.ndarray,
              coords: np.ndarray | None = None, plan: dict | None = None) -> np.ndarray:
    """Solve the sparse SPD system (COO, duplicates summed): up to ``DENSE_MAX_SIZE`` unknowns
    as one dense matrix; below ``DISSECTION_MIN_SIZE`` (or without the unknowns' positions
    ``coords``) by block-tridiagonal elimination; from there on by nested dissection, whose cost
    grows about as n^1.5 instead of n^2.

    ``plan``, an empty dict at first, keeps the dissection and the symbolic part of the
    elimination for the next system with the same entries (the engine solves twice on one patch:
    for the height, then in space).
    """
    checkpoint()
    n = len(rhs)
    if n <= DENSE_MAX_SIZE:
        return solve_dense(rows, cols, vals, rhs)
    if coords is not None and n >= DISSECTION_MIN_SIZE:
        return solve_dissected(rows, cols, vals, rhs, coords, plan=plan)
    return solve_block_tridiagonal(rows, cols, vals, rhs)


def solve_dense(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the sparse system (COO, duplicates summed) as one dense matrix."""
    n = len(rhs)
    if n == 0:
        return rhs.copy()
    a = np.bincount(rows * n + cols, weights=vals, minlength=n * n).reshape(n, n)
    return np.linalg.solve(a, rhs)


def _dissect(rows: np.ndarray, cols: np.ndarray, coords: np.ndarray, leaf: int) -> list[tuple[np.ndarray, list[int]]]:
    """The separator tree, in post-order: (own unknowns, children's positions in the list).

    A part larger than ``leaf`` is halved at the median of its widest direction (``coords``
    are the unknowns' positions); the unknowns of the first half with a neighbour in the second
    are the separator. No edge joins the rest of the first half to the second, so the two are
    eliminated independently and the separator last. Where the positions do not halve a part
    (all alike, as a patch's new vertices are before a developed hole's membrane is faired, or
    most of them tied) it is halved at the median of the steps from one of its far ends through
    the graph (:func:`_levels_within`) instead; else it would be one dense front of all its
    unknowns (a 16,672-unknown membrane took 2.2 GB and a minute so).
    """
    n = len(coords)
    indptr, nbr = _adjacency(rows, cols, n)
    side = np.zeros(n, dtype=np.int8)  # 0: elsewhere, 1: first half, 2: second half
    nodes: list[tuple[np.ndarray, list[int]]] = []

    def halves(t: np.ndarray) -> np.ndarray:
        m = np.median(t)
        first = t < m
        return first if first.any() else t <= m

    def split(verts: np.ndarray) -> int:
        if len(verts) > leaf:
            checkpoint()
            x = coords[verts] - coords[verts].mean(axis=0)
            axis = np.linalg.eigh(x.T @ x)[1][:, -1]
            first = halves(x @ axis)
            if not SPLIT_SHARE <= np.count_nonzero(first) / len(verts) <= 1.0 - SPLIT_SHARE:
                first = halves(_levels_within(verts, indptr, nbr, n))
            if first.any() and not first.all():
                side[verts] = np.where(first, 1, 2)
                a = verts[first]
                starts, ends = indptr[a], indptr[a + 1]
                src = np.repeat(np.arange(len(a)), ends - starts)
                touches = np.zeros(len(a), dtype=bool)
                touches[src[side[nbr[ranges(starts, ends)]] == 2]] = True
                side[verts] = 0
                if not touches.all():
                    children = [split(part) for part in (a[~touches], verts[~first]) if len(part)]
                    nodes.append((a[touches], children))
                    return len(nodes) - 1
        nodes.append((verts, []))
        return len(nodes) - 1

    split(np.arange(n))
    return nodes


#: A part's halves by position are taken if each holds at least this share of its unknowns
#: (distinct positions split at the median give a half each); else the steps through the graph
#: halve it (:func:`_dissect`).
SPLIT_SHARE = 0.25


def _levels_within(verts: np.ndarray, indptr: np.ndarray, nbr: np.ndarray, n: int) -> np.ndarray:
    """:func:`_bfs_levels` of the part ``verts`` alone (the entries between them; adjacency
    ``indptr``, ``nbr``): steps from one of its far ends, its pieces that share no entry one
    after the other, so that a median halves it across, or into whole pieces."""
    local = np.full(n, -1, dtype=np.int64)
    local[verts] = np.arange(len(verts))
    starts, ends = indptr[verts], indptr[verts + 1]
    src = np.repeat(np.arange(len(verts)), ends - starts)
    dst = local[nbr[ranges(starts, ends)]]
    inside = dst >= 0
    return _bfs_levels(src[inside], dst[inside], len(verts))


def _symbolic(rows: np.ndarray, cols: np.ndarray, nodes: list[tuple[np.ndarray, list[int]]], n: int) -> list[tuple]:
    """What the elimination over ``nodes`` needs that depends on the entries' positions only, per
    node: its own unknowns, its children, its border (the unknowns outside its subtree that it
    touches, all on ancestors' separators), the front's size, the matrix entries that go to it
    (the entries whose first-eliminated unknown it owns) with their flat places in the dense
    front, and where each child's border sits in it."""
    owner = np.empty(n, dtype=np.int64)
    for k, (own, _) in enumerate(nodes):
        owner[own] = k
    # the subtree of each node as a contiguous run of the unknowns in elimination order
    elim = np.concatenate([own for own, _ in nodes])
    first = np.empty(len(nodes), dtype=np.int64)
    end = np.empty(len(nodes), dtype=np.int64)
    done = 0
    for k, (own, children) in enumerate(nodes):
        first[k] = first[children[0]] if children else done
        done += len(own)
        end[k] = done
    rank = np.empty(n, dtype=np.int64)
    rank[elim] = np.arange(n)
    entry_node = np.minimum(owner[rows], owner[cols])
    by_node = lex_order(entry_node, None, len(nodes))
    entry_bounds = np.searchsorted(entry_node[by_node], np.arange(len(nodes) + 1))
    indptr, nbr = _adjacency(rows, cols, n)
    pos = np.empty(n, dtype=np.int64)
    borders: list[np.ndarray] = []
    steps = []
    for k, (own, children) in enumerate(nodes):
        checkpoint()
        touched = np.concatenate([nbr[ranges(indptr[own], indptr[own + 1])]] + [borders[c] for c in children])
        r = rank[touched]
        border = np.unique(touched[(r < first[k]) | (r >= end[k])])
        front = np.concatenate([own, border])
        size = len(front)
        pos[front] = np.arange(size)
        idx = by_node[entry_bounds[k]:entry_bounds[k + 1]]
        steps.append((own, children, border, size, idx, pos[rows[idx]] * size + pos[cols[idx]],
                      [pos[borders[c]] for c in children]))
        borders.append(border)
    return steps


def solve_dissected(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, rhs: np.ndarray,
                    coords: np.ndarray, leaf: int = LEAF_SIZE, plan: dict | None = None) -> np.ndarray:
    """Solve the sparse SPD system by multifrontal elimination over a nested dissection.

    Each node of the separator tree eliminates its own unknowns from a dense front that also
    holds its border, and hands the Schur complement on the border to its parent. ``plan``
    keeps the dissection and the symbolic part (:func:`_symbolic`) for a system with the same
    entries.
    """
    n, dim = rhs.shape
    if (plan and plan.get("leaf") == leaf and (plan["rows"] is rows or np.array_equal(plan["rows"], rows))
            and (plan["cols"] is cols or np.array_equal(plan["cols"], cols))):
        steps = plan["steps"]  # the same entries: the same separators separate
    else:
        checkpoint()
        steps = _symbolic(rows, cols, _dissect(rows, cols, coords, leaf), n)
        checkpoint()
        if plan is not None:
            plan.update(rows=rows, cols=cols, leaf=leaf, steps=steps)
    updates: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    factors: list[tuple[np.ndarray, np.ndarray]] = []
    for k, (own, children, _, size, idx, flat, child_pos) in enumerate(steps):
        checkpoint()
        n_own = len(own)
        # (float even with no entries: a node whose halves share no edge owns none)
        f_flat = np.bincount(flat, weights=vals[idx], minlength=size * size).astype(np.float64, copy=False)
        f = f_flat.reshape(size, size)
        g = np.zeros((size, dim))
        g[:n_own] = rhs[own]
        for c, p in zip(children, child_pos, strict=True):
            u_c, g_c = updates.pop(c)
            # extend-add through flat places: about twice as fast as f[np.ix_(p, p)] += u_c
            f_flat[(p[:, None] * size + p).ravel()] += u_c.ravel()
            g[p] += g_c
        sol = np.linalg.solve(f[:n_own, :n_own], np.hstack([f[:n_own, n_own:], g[:n_own]]))
        x_ob, z = sol[:, :size - n_own], sol[:, size - n_own:]
        f_bo = f[n_own:, :n_own]
        updates[k] = (f[n_own:, n_own:] - f_bo @ x_ob, g[n_own:] - f_bo @ z)
        factors.append((x_ob, z))
    x = np.zeros((n, dim))
    for k in range(len(steps) - 1, -1, -1):
        x_ob, z = factors[k]
        own, border = steps[k][0], steps[k][2]
        x[own] = z - x_ob @ x[border] if len(border) else z
    return x


def solve_block_tridiagonal(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve the sparse SPD system (COO, duplicates summed) by block-tridiagonal elimination."""
    n = len(rhs)
    if n == 0:
        return rhs.copy()
    level = _bfs_levels(rows, cols, n)
    n_levels = int(level.max()) + 1
    order = np.argsort(level, kind="stable")
    counts = np.bincount(level, minlength=n_levels)
    starts = np.concatenate([[0], np.cumsum(counts)])
    pos = np.empty(n, dtype=np.int64)
    pos[order] = np.arange(n) - starts[level[order]]
    lr, lc = level[rows], level[cols]
    # entries of the diagonal blocks and of the blocks below them, grouped by their row's level
    keep = (lr == lc) | (lr == lc + 1)
    rows, cols, vals, lr, lc = rows[keep], cols[keep], vals[keep], lr[keep], lc[keep]
    by_level = np.argsort(lr, kind="stable")
    bounds = np.searchsorted(lr[by_level], np.arange(n_levels + 1))
    diag_blocks: list[np.ndarray] = []
    low_blocks: list[np.ndarray] = [np.zeros((0, 0))]  # low_blocks[k] = A[level k, level k-1]
    for k in range(n_levels):
        idx = by_level[bounds[k]:bounds[k + 1]]
        size = int(counts[k])
        prev = int(counts[k - 1]) if k else 0
        same = lc[idx] == k
        d_idx, b_idx = idx[same], idx[~same]
        d = np.bincount(pos[rows[d_idx]] * size + pos[cols[d_idx]], weights=vals[d_idx], minlength=size * size)
        diag_blocks.append(d.reshape(size, size))
        if k:
            b = np.bincount(pos[rows[b_idx]] * prev + pos[cols[b_idx]], weights=vals[b_idx], minlength=size * prev)
            low_blocks.append(b.reshape(size, prev))
    r = [rhs[order[starts[k]:starts[k + 1]]] for k in range(n_levels)]
    # forward: S_k = D_k - B_k S_{k-1}^-1 B_k^T; one solve per level gives both
    # X_{k+1} = S_k^-1 B_{k+1}^T and z_k = S_k^-1 y_k, so back substitution needs no inverse.
    dim = rhs.shape[1]
    couplings: list[np.ndarray] = []
    z: list[np.ndarray] = []
    s = diag_blocks[0]
    y = r[0]
    for k in range(n_levels):
        if k + 1 < n_levels:
            bt = low_blocks[k + 1].T
            sol = np.linalg.solve(s, np.hstack([bt, y]))
            couplings.append(sol[:, : bt.shape[1]])
            z.append(sol[:, bt.shape[1]:])
            s = diag_blocks[k + 1] - low_blocks[k + 1] @ couplings[k]
            y = r[k + 1] - low_blocks[k + 1] @ z[k]
        else:
            z.append(np.linalg.solve(s, y))
    out = [np.empty((0, dim))] * n_levels
    out[-1] = z[-1]
    for k in range(n_levels - 2, -1, -1):
        out[k] = z[k] - couplings[k] @ out[k + 1]
    x = np.empty_like(rhs)
    x[order] = np.concatenate(out)
    return x


def fair(points: np.ndarray, triangles: np.ndarray, free: np.ndarray, mode: str, weights: str,
         plan: dict | None = None) -> np.ndarray:
    """New positions ``(n, 3)``: ``points`` with the ``free`` vertices faired.

    Cotangent weights are taken from ``points`` as given (the lifted patch), which is what makes
    the faired patch follow the surface closely; re-solving with weights from the faired or
    relaxed result was measured to drift further from the true surface.

    ``triangles`` must hold the patch and every old face around its rim (the rim's full star),
    so that the Laplacian at the rim vertices is complete; for ``"triharmonic"`` also the stars
    of the ring outside the rim, whose Laplacians take part too. ``plan``: see :func:`system` and
    :func:`solve_spd`.
    """
    if mode == "none" or not free.any():
        return points.copy()
    order = FAIRING_ORDER[mode]
    out = points.copy()
    rows, cols, vals, rhs = system(out, triangles, free, order, weights, plan=plan)
    out[free] = solve_spd(rows, cols, vals, rhs, points[free], plan)
    return out


def fair_height(frame_points: np.ndarray, triangles: np.ndarray, free: np.ndarray, mode: str,
                weights: str, plan: dict | None = None) -> np.ndarray:
    """Faired heights ``(n,)`` over a planar frame: ``frame_points`` holds (u, v, h) per vertex.

    Only the height h along the frame's normal is solved for; the vertices keep the positions
    the front gave them in the plane, so fairing cannot spoil the triangles' shapes. The weights
    come from the (u, v) layout, where the front's triangles are well shaped. ``plan``: see
    :func:`system` and :func:`solve_spd`.
    """
    h = frame_points[:, 2].copy()
    if mode == "none" or not free.any():
        return h
    flat = frame_points.copy()
    flat[:, 2] = 0.0
    order = FAIRING_ORDER[mode]
    rows, cols, vals, rhs = system(flat, triangles, free, order, weights, values=h[:, None],
                                   up=np.array([0.0, 0.0, 1.0]), plan=plan)
    h[free] = solve_spd(rows, cols, vals, rhs, frame_points[free], plan)[:, 0]
    return h


#: Rounds of tangential relaxation between two updates of the vertex normals.
NORMAL_ROUNDS = 4


def relax_tangentially(points: np.ndarray, triangles: np.ndarray, free: np.ndarray,
                       iterations: int = 10, step: float = 0.5) -> np.ndarray:
    """Even out the free vertices over the surface: each moves towards its neighbours' centroid
    within its tangent plane, so triangle shapes improve while the surface stays put. (The
    moves are small and tangential, so the normals are renewed only every few rounds.)"""
    n = len(points)
    i, j, deg = vertex_neighbours(triangles, n)
    # coordinates as rows (3, n): gathering one coordinate of the neighbours reads it in one
    # run (a fifth less time on a 500-edge hole's patch); the three coordinates' sums are one
    # bincount over the rows laid end to end (each vertex's sums in the same order as three
    # bincounts would add them: the same bits, in a third of the calls a small hole pays for)
    out = np.ascontiguousarray(points.T)
    rows = np.arange(3)[:, None] * n
    gather, scatter = (j + rows).ravel(), (i + rows).ravel()
    corners = (triangles.ravel() + rows).ravel()
    moving = np.flatnonzero(free)
    for k in range(iterations):
        centroid = np.bincount(scatter, weights=out.ravel()[gather], minlength=3 * n).reshape(3, n) / deg
        move = centroid - out
        if k % NORMAL_ROUNDS == 0:
            checkpoint()
            # vertex normals (area-weighted, as rows): each corner adds its face's normal
            p = out.T[triangles]
            face_normals = cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            summed = np.bincount(corners, weights=np.repeat(face_normals, 3, axis=0).T.ravel(),
                                 minlength=3 * n).reshape(3, n)
            nrm = summed / np.maximum(np.sqrt((summed * summed).sum(axis=0)), 1e-300)
        move -= (move * nrm).sum(axis=0) * nrm
        out[:, moving] += step * move[:, moving]
    return out.T.copy()
