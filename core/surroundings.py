"""The mesh around the holes, and the tests in 3D a patch must pass before it is kept.

:class:`Mesh` holds the input mesh with the adjacency and the spatial index the per-hole steps
ask of it; :class:`Patches` the patches made so far in one call. The tests: whether a patch cuts
through the old faces or an earlier patch (:func:`cuts_through`), whether it folds back over the
old face across a rim edge (:func:`folds_over_rim`), which rim vertices an edge joins already
(:func:`rim_chords`), and, for the front while it runs, whether a triangle on the rim stays clear
of the faces around it (:func:`rim_triangle_judge`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .cancel import checkpoint
from .frame import Frame
from .intersect import intersecting_pairs, pair_hits
from .loops import (
    edge_census,
    edge_neighbours,
    faces_at,
    ranges,
    unique_ids,
    vertex_faces,
)
from .vectors import cross


class Mesh:
    """The input mesh with the adjacency the per-hole steps need."""

    def __init__(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        self.v = vertices
        self.t = triangles
        self.finite = bool(np.isfinite(vertices).all())  # (else a hole's surroundings are checked)
        #: per face: whether it is a patch made in this call (in a mesh grown by them, see core.hole._grown)
        self.patched = np.zeros(len(triangles), dtype=bool)
        n = len(vertices)
        checkpoint()  # (each step below takes up to half a second on 2M faces)
        self.vf_ptr, self.vf_faces = vertex_faces(triangles, n)
        checkpoint()
        if len(triangles):
            with np.errstate(invalid="ignore", over="ignore"):
                # (three gathers of the corners, not one (m, 3, 3): half the time on big meshes)
                p0 = vertices[triangles[:, 0]]
                self.face_area_vec = 0.5 * cross(vertices[triangles[:, 1]] - p0, vertices[triangles[:, 2]] - p0)
        else:
            self.face_area_vec = np.zeros((0, 3))
        #: the boundary half-edges ``(h, 2)``, and as a set of pairs
        checkpoint()
        self.boundary_halfedges, bad = edge_census(triangles)
        checkpoint()
        self.boundary = {(int(a), int(b)) for a, b in self.boundary_halfedges.tolist()}
        self.nonmanifold_vertices = set(bad.ravel().tolist())
        # of those, the ends of edges with just two faces that run it the same way (a face
        # wound against its neighbour, no fin): a different fix for the user
        self.miswound_vertices: set[int] = set()
        if len(bad):
            he = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
            m = int(he.max()) + 1
            directed, d_counts = np.unique(he[:, 0] * m + he[:, 1], return_counts=True)
            und = np.sort(he, axis=1)
            undirected, u_counts = np.unique(und[:, 0] * m + und[:, 1], return_counts=True)
            twice = directed[d_counts == 2]
            a, b = twice // m, twice % m
            pair = np.minimum(a, b) * m + np.maximum(a, b)
            only_two = u_counts[np.searchsorted(undirected, pair)] == 2
            self.miswound_vertices = set(a[only_two].tolist()) | set(b[only_two].tolist())

    _boxes: tuple[np.ndarray, np.ndarray] | None = None

    def face_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """Each face's bounding box ``(lo, hi)``, ``(m, 3)`` each (computed once: each hole's
        intersection test looks only at the faces whose box meets the patch's)."""
        if self._boxes is None:
            with np.errstate(invalid="ignore"):
                # (per corner, not over an (m, 3, 3) gather: a fifth of the time on 2M faces)
                a, b, c = self.v[self.t[:, 0]], self.v[self.t[:, 1]], self.v[self.t[:, 2]]
                self._boxes = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)
        return self._boxes

    _cells: tuple[np.ndarray, np.ndarray, np.ndarray, float, np.ndarray, np.ndarray, float] | None = None

    def faces_in_box(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The faces whose boxes meet the box ``[lo, hi]``, in order. The faces are filed once
        in cubic cells as wide as the widest ordinary face (by the cell of their boxes' low
        corner; the few far wider ones and those with a NaN corner apart), so that a query
        looks at the faces in the cells round the box: not at every face of the mesh, nor at
        the strip of them beside the box along x that an earlier sweep took, which grew with
        the mesh (see :class:`Patches` for what both cost on a scan with many holes)."""
        f_lo, f_hi = self.face_boxes()
        if self._cells is None:
            # (column by column: numpy reduces (m, 3) arrays along either axis several times
            # slower, and with every face filed, as usual, there is nothing to gather)
            with np.errstate(invalid="ignore"):
                d = f_hi - f_lo
                extent = np.maximum(np.maximum(d[:, 0], d[:, 1]), d[:, 2])
            finite = np.isfinite(extent)
            size = 4.0 * float(np.percentile(extent[finite], 99.9)) if finite.any() else 0.0
            filed = np.flatnonzero(finite & (extent <= size))
            wide = np.flatnonzero(~(finite & (extent <= size)))  # (and NaN boxes: tested every time)
            lo_filed, hi_filed = (f_lo, f_hi) if len(filed) == len(f_lo) else (f_lo[filed], f_hi[filed])
            origin = np.array([lo_filed[:, k].min() for k in range(3)]) if len(filed) else np.zeros(3)
            span = np.array([hi_filed[:, k].max() for k in range(3)]) - origin if len(filed) else np.ones(3)
            # (cells no smaller than 2^-20 of the mesh's size along each axis: their keys fit)
            size = max(size, float(span.max()) * 2.0 ** -20, 1e-300)
            cell = np.floor((lo_filed - origin) / size).astype(np.int64)
            dims = np.array([cell[:, k].max() for k in range(3)]) + 2 if len(filed) else np.ones(3, dtype=np.int64)
            key = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
            order = np.argsort(key, kind="stable")
            # how far below a box the low corner of a filed face that meets it can lie (a
            # little more, so that rounding cannot put it in a cell below those looked at)
            reach = (1.0 + 1e-6) * float(extent[filed].max()) + 1e-300 if len(filed) else 0.0
            self._cells = filed[order], key[order], origin, size, dims, wide, reach
        faces, keys, origin, size, dims, wide, reach = self._cells
        # the cells of the faces' low corners from ``reach`` below the box to its top (a box
        # over more cells than there are faces scans them all)
        with np.errstate(invalid="ignore"):
            c0 = np.nan_to_num(np.clip(np.floor((lo - reach - origin) / size), -1, dims)).astype(np.int64)
            c1 = np.nan_to_num(np.clip(np.floor((hi - origin) / size), -1, dims)).astype(np.int64)
        c0, c1 = np.maximum(c0, 0), np.minimum(c1, dims - 1)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            window = faces
        elif np.any(c1 < c0):
            window = faces[:0]
        elif (c1[0] - c0[0] + 1) * (c1[1] - c0[1] + 1) > len(faces):
            window = faces
        else:
            i, j = np.meshgrid(np.arange(c0[0], c1[0] + 1), np.arange(c0[1], c1[1] + 1), indexing="ij")
            row = ((i * dims[1] + j) * dims[2]).ravel()
            starts = np.searchsorted(keys, row + c0[2], side="left")
            ends = np.searchsorted(keys, row + c1[2], side="right")
            window = faces[ranges(starts, ends)]
        candidates = np.concatenate([window, wide])
        meets = np.all((f_lo[candidates] <= hi) & (f_hi[candidates] >= lo), axis=1)
        return np.sort(candidates[meets])

    def faces_of(self, vertex_ids: np.ndarray) -> np.ndarray:
        return faces_at(self.vf_ptr, self.vf_faces, vertex_ids)


class Patches(list):
    """The patches made so far in one call, ``(new positions, triangles in global ids)`` each,
    in order (a list, as the per-hole steps take it; grown by ``append`` only). It also keeps
    what those steps ask of the patches before a hole, so that asking costs about the same
    however many holes were filled: every new vertex's position in one array (grown by
    doubling, not stacked again per hole) and each patch's bounding box. (Stacking them per hole, with the strip search of
    :meth:`Mesh.faces_in_box` before its cells, made ``tests/benchmark/many_holes.py`` take
    57 ms a hole on a grid with 6,400 small holes against 15 ms with 400; now 18.5 ms.)"""

    def __init__(self, mesh: Mesh) -> None:
        super().__init__()
        self._mesh = mesh
        self._buffer = np.zeros((0, 3))
        self._count = 0
        self._boxes = np.zeros((0, 2, 3))  # (each patch's low and high corner, grown by doubling)

    def append(self, patch: tuple[np.ndarray, np.ndarray]) -> None:
        pos, tris = patch
        super().append(patch)
        self._buffer = _room(self._buffer, self._count + len(pos))
        self._buffer[self._count:self._count + len(pos)] = pos
        self._count += len(pos)
        corners = position_lookup(self._mesh, self, np.zeros((0, 3)))(np.unique(tris))
        self._boxes = _room(self._boxes, len(self))
        self._boxes[len(self) - 1] = ((corners.min(axis=0), corners.max(axis=0)) if len(corners)
                                      else (np.full(3, np.inf), np.full(3, -np.inf)))

    def new_positions(self) -> np.ndarray:
        """The new vertices of every patch, in order (their global ids follow the mesh's)."""
        return self._buffer[:self._count]

    def near(self, lo: np.ndarray, hi: np.ndarray) -> list[int]:
        """The patches whose bounding boxes meet the box ``[lo, hi]``, in order."""
        boxes = self._boxes[:len(self)]
        return np.flatnonzero(np.all((boxes[:, 0] <= hi) & (boxes[:, 1] >= lo), axis=1)).tolist()


def _room(array: np.ndarray, rows: int) -> np.ndarray:
    """``array`` with room for at least ``rows`` rows (the same array if it has it, else a copy
    twice as long; the rows after those it had are zero)."""
    if rows <= len(array):
        return array
    grown = np.zeros((max(rows, 2 * len(array), 64), *array.shape[1:]))
    grown[:len(array)] = array
    return grown


def earlier_triangles(prior: list[tuple[np.ndarray, np.ndarray]], lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The triangles of the earlier patches that may reach the box ``[lo, hi]``: those of the
    patches whose boxes meet it, if ``prior`` keeps their boxes (:class:`Patches`), else all."""
    chosen = [prior[k] for k in prior.near(lo, hi)] if isinstance(prior, Patches) else prior
    return np.vstack([t for _, t in chosen]) if chosen else np.zeros((0, 3), dtype=np.int64)


def position_lookup(mesh: Mesh, prior: list[tuple[np.ndarray, np.ndarray]],
               new_positions: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Where the vertices with global ids are: the old ones, then the earlier patches' new ones
    and this patch's, in that order (ids array in, positions with one more axis of 3 out)."""
    n_old = len(mesh.v)
    if isinstance(prior, Patches):
        earlier = prior.new_positions()
    else:
        earlier = np.vstack([p for p, _ in prior]) if prior else np.zeros((0, 3))
    n_earlier = n_old + len(earlier)

    def at(ids: np.ndarray) -> np.ndarray:
        out = np.empty(ids.shape + (3,))
        old = ids < n_old
        out[old] = mesh.v[ids[old]]
        last = ids >= n_earlier
        between = ~old & ~last
        out[between] = earlier[ids[between] - n_old]
        out[last] = new_positions[ids[last] - n_earlier]
        return out
    return at


def on_old_faces(mesh: Mesh, tris: np.ndarray) -> np.ndarray:
    """The triangles of ``tris`` (global ids) whose three corners are those of an old face."""
    old = np.flatnonzero((tris < len(mesh.v)).all(axis=1))
    if len(old) == 0:
        return old
    near = np.sort(mesh.t[mesh.faces_of(np.unique(tris[old]))], axis=1)
    corners = np.sort(tris[old], axis=1)
    n = len(mesh.v)
    if n < 1 << 21:  # one integer per corner set
        def key(t: np.ndarray) -> np.ndarray:
            return (t[:, 0] * n + t[:, 1]) * n + t[:, 2]
        return old[np.isin(key(corners), key(near))]
    # one label per corner set, over the old faces near them and the triangles
    label = np.unique(np.vstack([near, corners]), axis=0, return_inverse=True)[1].ravel()
    return old[np.isin(label[len(near):], label[:len(near)])]


def along_old_faces(mesh: Mesh, tris: np.ndarray) -> bool:
    """Whether a triangle of ``tris`` (global ids) runs an edge between two old vertices the way
    an old face runs it: the edge would then have two faces running it one way (or three
    faces). A patch runs its rim edges against the rim's faces; a border step across a seam that
    was zipped but not merged can land on an edge a stray face already has."""
    n = len(mesh.v)
    he = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    he = he[(he < n).all(axis=1)]
    if len(he) == 0:
        return False
    near = mesh.t[mesh.faces_of(np.unique(he))]
    old = np.concatenate([near[:, [0, 1]], near[:, [1, 2]], near[:, [2, 0]]])
    return bool(np.isin(he[:, 0] * n + he[:, 1], old[:, 0] * n + old[:, 1]).any())


def rim_chords(mesh: Mesh, front_ids: np.ndarray, faces: np.ndarray,
                prior: list[tuple[np.ndarray, np.ndarray]], n_rim: int | None = None,
                island_sizes: list[int] | None = None) -> set[tuple[int, int]]:
    """Pairs of front positions (i < j) whose rim vertices an edge already joins — an old edge
    other than the rim's own, or an edge of a patch made before (two holes sharing vertices) —
    so the patch must not add it a second time. With ``n_rim``, the ids after the first
    ``n_rim`` are islands' loops of ``island_sizes`` (each along its half-edges), whose own
    edges are no chords either."""
    position = {int(vid): k for k, vid in enumerate(front_ids.tolist())}
    n = len(front_ids) if n_rim is None else n_rim
    # the next position along its own loop, for each position
    after = [(k + 1) % n for k in range(n)]
    start = n
    for size in island_sizes or ([len(front_ids) - n] if len(front_ids) > n else []):
        after += [start + (q + 1) % size for q in range(size)]
        start += size
    chords: set[tuple[int, int]] = set()
    triangles = [mesh.t[faces]]
    if prior:  # (the earlier patches that reach the rim, in one test)
        rim = mesh.v[front_ids]
        earlier = earlier_triangles(prior, rim.min(axis=0), rim.max(axis=0))
        triangles.append(earlier[np.isin(earlier, front_ids).sum(axis=1) >= 2])
    for tri in np.vstack(triangles).tolist():
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            i, j = position.get(a), position.get(b)
            if i is None or j is None:
                continue
            # the rim's own edge (a -> b, a boundary half-edge, runs j -> i along the front);
            # a split loop's closing step across unwelded twins is no such edge
            if (a, b) in mesh.boundary and (after[j] == i if j < n else after[i] == j):
                continue
            chords.add((min(i, j), max(i, j)))
    return chords


#: Seen along the frame's normal, a rim corner's faces lie outside the rim and a candidate triangle
#: inside it by at least this angle (radians) for :func:`outside_corners` to settle their pair.
WEDGE_MARGIN = 1e-6
#: ... and each of those faces turns less than about 87° from the frame's plane.
UP_COSINE = 0.05


def _beside(k: int, j: int, n: int) -> bool:
    """Whether rim point ``j`` is corner ``k`` 's neighbour along a rim of ``n`` points."""
    return 0 <= j < n and (j - k) % n in (1, n - 1)


def outside_corners(mesh: Mesh, rim_ids: np.ndarray, frame: Frame,
                    corners: np.ndarray) -> dict[int, tuple[float, float, float, float, float]]:
    """Of the rim ``corners`` (positions in ``rim_ids``, the rim in the order of the planar
    frame's polygon), those whose faces cannot be in the way of a triangle inside the rim, with
    what the front's judge needs to know that a triangle is inside: the corner in the frame, the
    direction to the next rim point and the rim's interior angle there, ``(x, y, dx, dy, angle)``.

    Such a corner's faces all face along the frame's normal and, seen along it, lie in the rim's
    exterior angle at the corner. A triangle whose other corners lie in the interior angle
    (strictly, but for the rim's neighbours there) then covers a part of the plane apart from
    theirs, and two triangles that each rise over their part of the plane meet only over the
    parts' common border: the corner, and a rim edge both have."""
    n = len(rim_ids)
    uv = frame.uv
    out: dict[int, tuple[float, float, float, float, float]] = {}
    if n < 3 or len(corners) == 0:
        return out
    two_pi = 2.0 * math.pi
    nxt, prv = uv[(corners + 1) % n] - uv[corners], uv[(corners - 1) % n] - uv[corners]
    interior = np.arctan2(nxt[:, 0] * prv[:, 1] - nxt[:, 1] * prv[:, 0], (nxt * prv).sum(axis=1)) % two_pi
    ptr, faces = mesh.vf_ptr, mesh.vf_faces
    vids = rim_ids[corners]
    count = ptr[vids + 1] - ptr[vids]
    f = faces[ranges(ptr[vids], ptr[vids + 1])]
    at = np.repeat(np.arange(len(corners)), count)
    area = mesh.face_area_vec[f]
    up = area @ frame.normal > UP_COSINE * np.linalg.norm(area, axis=1)
    # each face from the corner on, in its winding order (counter-clockwise seen from above)
    tri = mesh.t[f]
    first = np.argmax(tri == vids[at][:, None], axis=1)
    a = tri[np.arange(len(f)), (first + 1) % 3]
    b = tri[np.arange(len(f)), (first + 2) % 3]
    base = mesh.v[vids[at]]

    def outside(w: np.ndarray) -> np.ndarray:
        """The turn from the direction to the previous rim point, counter-clockwise, to
        ``w`` 's direction, as a share of the exterior angle (0 and 1 on the rim's sides)."""
        d = (mesh.v[w] - base) @ frame.axes.T
        p = prv[at]
        turn = np.arctan2(p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0], (p * d).sum(axis=1)) % two_pi
        # the rim's own neighbours lie on the sides exactly
        turn = np.where(w == rim_ids[(corners[at] - 1) % n], 0.0, turn)
        turn = np.where(w == rim_ids[(corners[at] + 1) % n], two_pi - interior[at], turn)
        return turn / (two_pi - interior[at])

    # (a face turns counter-clockwise from a to b by less than half a turn: it lies in the
    # exterior angle if a comes first there and b does not pass its end)
    ta, tb = outside(a), outside(b)
    fine = up & (ta <= tb) & (tb <= 1.0)
    clear = np.ones(len(corners), dtype=bool)
    np.logical_and.at(clear, at, fine)
    clear &= count > 0
    for k in np.flatnonzero(clear).tolist():
        c = int(corners[k])
        out[c] = (float(uv[c, 0]), float(uv[c, 1]), float(nxt[k, 0]), float(nxt[k, 1]), float(interior[k]))
    return out


def rim_triangle_judge(mesh: Mesh, front_ids: np.ndarray, frame: Frame,
                       lift: Callable[[np.ndarray], np.ndarray] | None):
    """For the front: whether a triangle with two or three rim corners stays clear of the old
    faces around those corners, in 3D. Rim points are where they are; a new point is placed by
    ``lift`` (frame points ``(k, 2)`` to 3D: the least-squares quadric the patch will be lifted
    onto). A developed frame has no map to 3D before fairing (``lift`` ``None``), so there only
    rim-only triangles are judged."""
    quadric = lift
    n_rim = len(front_ids)
    n_main = len(frame.uv)  # (the rim's own points; the islands' follow)
    # Only a rim corner whose faces turn far from the frame's plane (a fold, an overhang) can
    # have a face in the way; elsewhere the 2D tests suffice and the 3D test is skipped. Of
    # those steep corners of the rim, the ones whose faces still lie outside it seen along the
    # normal (``wedges``, see outside_corners) settle a triangle inside the rim's angle there.
    risky = np.ones(n_rim, dtype=bool)
    wedges: dict[int, tuple[float, float, float, float, float]] = {}
    if frame.planar:
        starts, ends = mesh.vf_ptr[front_ids], mesh.vf_ptr[front_ids + 1]
        normals = mesh.face_area_vec[mesh.vf_faces[ranges(starts, ends)]]
        steep = normals @ frame.normal < 0.5 * np.linalg.norm(normals, axis=1)
        risky = np.bincount(np.repeat(np.arange(n_rim), ends - starts), weights=steep, minlength=n_rim) > 0
        wedges = outside_corners(mesh, front_ids[:n_main], frame, np.flatnonzero(risky[:n_main]))

    # the old faces around the rim, their corners and boxes, once for every candidate
    rim_faces = mesh.faces_of(front_ids)
    used, inverse = np.unique(mesh.t[rim_faces], return_inverse=True)
    local_old = mesh.v[used]
    face_local = inverse.reshape(-1, 3)
    face_corners = local_old[face_local]
    face_lo, face_hi = face_corners.min(axis=1), face_corners.max(axis=1)
    at_used = np.minimum(np.searchsorted(used, front_ids), max(len(used) - 1, 0))
    # each rim corner's own faces, as rows of rim_faces, and those of each set of two or three
    # corners the front asks about (made as they are asked for: the front tries one rim edge
    # with many new points)
    rows_of: dict[int, np.ndarray] = {}
    rows_of_set: dict[tuple[int, ...], np.ndarray] = {}

    def rows_at(k: int) -> np.ndarray:
        if k not in rows_of:
            rows_of[k] = np.searchsorted(rim_faces, mesh.faces_of(front_ids[k:k + 1]))
        return rows_of[k]

    def rows_at_all(known: list[int]) -> np.ndarray:
        if len(known) == 1:
            return rows_at(known[0])
        key = tuple(sorted(known))
        if key not in rows_of_set:
            rows_of_set[key] = np.unique(np.concatenate([rows_at(k) for k in key]))
        return rows_of_set[key]

    def clear_at(k: int, ids: tuple[int, int, int], corners: tuple[tuple[float, float], ...]) -> bool:
        """Whether no face at rim corner ``k`` can be in the triangle's way: the corner is not
        steep, or it is one of ``wedges`` and the triangle's other corners (but for the rim's
        neighbours there) lie in the rim's interior angle at it, away from its sides."""
        if not risky[k]:
            return True
        if k not in wedges:
            return False
        x, y, nx, ny, angle = wedges[k]
        for j, (px, py) in zip(ids, corners, strict=True):
            if j == k or _beside(k, j, n_main):
                continue
            dx, dy = px - x, py - y
            turn = math.atan2(nx * dy - ny * dx, nx * dx + ny * dy) % (2.0 * math.pi)
            if not WEDGE_MARGIN < turn < angle - WEDGE_MARGIN:
                return False
        return True

    def ok(ids: tuple[int, int, int], corners: tuple[tuple[float, float], ...]) -> bool:
        on_rim = [0 <= i < n_rim for i in ids]
        known = [i for i, r in zip(ids, on_rim, strict=True) if r]
        if all(clear_at(k, ids, corners) for k in known):
            return True
        if len(known) < 3 and quadric is None:
            return True
        rows = rows_at_all(known)
        if len(rows) == 0:
            return True
        # the candidate's corners: a rim corner is the old vertex the faces share (one on none
        # of them keeps a copy), a new one a point on the quadric
        extra: list[np.ndarray] = []
        ids_local = np.empty(3, dtype=np.int64)
        for k, (i, r, c) in enumerate(zip(ids, on_rim, corners, strict=True)):
            if r and len(used) and used[at_used[i]] == front_ids[i]:
                ids_local[k] = at_used[i]
                continue
            ids_local[k] = len(used) + len(extra)
            extra.append(mesh.v[front_ids[i]] if r else quadric(np.asarray([c]))[0])  # type: ignore[misc]
        local = np.vstack([local_old, *extra]) if extra else local_old
        lo, hi = local[ids_local].min(axis=0), local[ids_local].max(axis=0)
        near = np.all((face_lo[rows] <= hi) & (face_hi[rows] >= lo), axis=1)
        if not near.any():
            return True
        hit = pair_hits(np.repeat(ids_local[None], int(near.sum()), axis=0), face_local[rows[near]], local)
        return not hit.any()
    return ok


def cuts_through(mesh: Mesh, prior: list[tuple[np.ndarray, np.ndarray]], new_positions: np.ndarray,
                  tris: np.ndarray, itself: bool) -> bool:
    """Whether the patch ``tris`` (global ids) crosses an old face or an earlier patch, or, with
    ``itself``, one of its own triangles. (A patch over a planar frame whose triangles all still
    face up along the frame's normal projects one-to-one onto the rim polygon, so it cannot
    cross itself: see :func:`core.shaping.faces_up`.)"""
    at = position_lookup(mesh, prior, new_positions)
    patch = at(tris)
    lo, hi = patch.min(axis=(0, 1)), patch.max(axis=(0, 1))
    pad = 1e-9 * float(np.abs(hi - lo).max() + 1.0)
    nearby = mesh.t[mesh.faces_in_box(lo - pad, hi + pad)]
    if prior:
        earlier = earlier_triangles(prior, lo - pad, hi + pad)
        corners = at(earlier)
        close = np.all((corners.min(axis=1) <= hi + pad) & (corners.max(axis=1) >= lo - pad), axis=1)
        nearby = np.vstack([nearby, earlier[close]])
    if len(nearby) == 0 and not itself:
        return False
    # the triangles over just the points they use (not a copy of the whole mesh per hole)
    used, inverse = unique_ids(np.vstack([tris, nearby]))
    everything = inverse.reshape(-1, 3)
    pairs = intersecting_pairs(at(used), everything, np.arange(len(tris)),
                               candidates=None if itself else np.arange(len(tris), len(everything)))
    return len(pairs) > 0


def edge_folds(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """For triangle pairs ``a[i]``, ``b[i]`` (vertex ids, sharing an edge): the cosine between
    the directions from the shared edge to their far corners, 1 for two triangles folded flat
    onto each other, -1 for a flat continuation."""
    on_edge_a = (a[:, :, None] == b[:, None, :]).any(axis=2)
    on_edge_b = (b[:, :, None] == a[:, None, :]).any(axis=2)
    ok = (on_edge_a.sum(axis=1) == 2) & (on_edge_b.sum(axis=1) == 2)
    a, b, on_edge_a, on_edge_b = a[ok], b[ok], on_edge_a[ok], on_edge_b[ok]
    ends = points[a[on_edge_a].reshape(-1, 2)]
    axis = ends[:, 1] - ends[:, 0]
    axis /= np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-300)
    ua = points[a[~on_edge_a]] - ends[:, 0]
    ub = points[b[~on_edge_b]] - ends[:, 0]
    ua -= (ua * axis).sum(axis=1, keepdims=True) * axis
    ub -= (ub * axis).sum(axis=1, keepdims=True) * axis
    length = np.maximum(np.linalg.norm(ua, axis=1) * np.linalg.norm(ub, axis=1), 1e-300)
    return (ua * ub).sum(axis=1) / length


#: Two triangles on one edge are folded onto each other when the directions from the edge to
#: their far corners have a cosine above this (a dihedral angle below ~18°).
FOLD_COSINE = 0.95


def folds_over_rim(mesh: Mesh, prior: list[tuple[np.ndarray, np.ndarray]], faces: np.ndarray,
                    new_positions: np.ndarray, tris: np.ndarray, strict: bool = False) -> bool:
    """Whether a patch triangle folds back over the old face across a rim edge more sharply
    than ~18° and than half the sharpest crease of the surface around the rim (as dihedral
    angles): a fold that is no continuation of the surface, though it cuts through nothing. (At
    a knife edge whose own faces meet at 8°, a patch may fold to 4°, not flat onto them.) With
    ``strict`` the creases allow nothing: for a patch made in a plane that sees the rim faces
    from behind (:attr:`core.frame.Frame.overhung`), where folding onto them is what to fear."""
    if len(faces) == 0 or len(tris) == 0:
        return False
    old = mesh.t[faces]
    # the old faces and the patch over just the points they use
    used, inverse = unique_ids(np.concatenate([old.ravel(), tris.ravel()]))
    points = position_lookup(mesh, prior, new_positions)(used)
    old, tris = inverse[:old.size].reshape(-1, 3), inverse[old.size:].reshape(-1, 3)
    e_old = np.concatenate([old[:, [0, 1]], old[:, [1, 2]], old[:, [2, 0]]])
    e_new = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    n = len(points)
    k_old = np.sort(e_old, axis=1) @ np.array([n, 1])
    k_new = np.sort(e_new, axis=1) @ np.array([n, 1])
    owner_old, owner_new = np.tile(np.arange(len(old)), 3), np.tile(np.arange(len(tris)), 3)
    # creases of the old surface: pairs of old faces on one edge (input faces both: a crease
    # an earlier patch made, a part's beside a chord, is no licence to fold as sharply)
    pa, pb = edge_neighbours(old)
    given = ~mesh.patched[faces]
    both = given[pa] & given[pb]
    pa, pb = pa[both], pb[both]
    sharpest = float(edge_folds(points, old[pa], old[pb]).max()) if len(pa) and not strict else -1.0
    # the patch against the old faces across the rim
    order = np.argsort(k_old, kind="stable")
    pos = np.searchsorted(k_old[order], k_new)
    pos = np.minimum(pos, len(order) - 1)
    hit = k_old[order][pos] == k_new
    if sharpest <= FOLD_COSINE and _lies_over(points, old, tris):  # (a knife edge's faces lie on each other themselves)
        return True
    if not hit.any():
        return False
    folds = edge_folds(points, tris[owner_new[hit]], old[owner_old[order][pos[hit]]])
    # as angles: the patch may fold as sharply as half the sharpest crease of the old surface
    # (a cosine margin would let nothing through next to a crease of a few degrees)
    allowed = math.cos(0.5 * math.acos(min(max(sharpest, -1.0), 1.0)))
    return bool(len(folds)) and float(folds.max()) > max(FOLD_COSINE, allowed)


#: A patch triangle and an old face that share one corner lie on each other where the centre
#: of one lies inside the other (seen along its normal), within this share of the old faces'
#: mean edge of its plane, the two facing along or against each other (cosine beyond
#: ``LAYER_COSINE``): a fold at a rim vertex, which no edge shows (measured on fuzz cases: a
#: patch 0.05 edges over a face hanging into its hole at one corner, or fanned back over the
#: faces round a rim vertex at a crease).
LAYER_GAP = 0.1
LAYER_COSINE = 0.9


def _lies_over(points: np.ndarray, old: np.ndarray, tris: np.ndarray) -> bool:
    """Whether a triangle of ``tris`` and one of ``old`` (corners in ``points``) with one corner
    in common lie on each other (:data:`LAYER_GAP`)."""
    n = len(points)
    ptr, at = vertex_faces(old, n)
    corner = tris.ravel()
    count = ptr[corner + 1] - ptr[corner]
    k = np.repeat(np.arange(len(tris)), 3)
    k = np.repeat(k, count)
    j = at[ranges(ptr[corner], ptr[corner + 1])]
    if not len(j):
        return False
    shared = (tris[k][:, :, None] == old[j][:, None, :]).any(axis=2).sum(axis=1)
    k, j = k[shared == 1], j[shared == 1]
    if not len(k):
        return False
    edge = float(np.linalg.norm(points[old[:, 0]] - points[old[:, 1]], axis=1).mean())
    for upper, lower in ((tris[k], old[j]), (old[j], tris[k])):
        a, b, c = points[upper[:, 0]], points[upper[:, 1]], points[upper[:, 2]]
        normal = cross(b - a, c - a)
        length = np.linalg.norm(normal, axis=1)
        ok = length > 0.0
        normal = normal / np.where(ok, length, 1.0)[:, None]
        other = cross(points[lower[:, 1]] - points[lower[:, 0]], points[lower[:, 2]] - points[lower[:, 0]])
        other_length = np.linalg.norm(other, axis=1)
        facing = np.abs(np.einsum("ij,ij->i", normal, other)) > LAYER_COSINE * np.maximum(other_length, 1e-300)
        rel = points[lower].mean(axis=1) - a
        height = np.einsum("ij,ij->i", rel, normal)
        flat = rel - height[:, None] * normal
        e1, e2 = b - a, c - a
        d11, d12, d22 = (np.einsum("ij,ij->i", x, y) for x, y in ((e1, e1), (e1, e2), (e2, e2)))
        r1, r2 = np.einsum("ij,ij->i", flat, e1), np.einsum("ij,ij->i", flat, e2)
        det = d11 * d22 - d12 * d12
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            s1 = (d22 * r1 - d12 * r2) / det
            s2 = (d11 * r2 - d12 * r1) / det
            inside = (s1 > 0.05) & (s2 > 0.05) & (s1 + s2 < 0.95)
        if np.any(ok & facing & inside & (np.abs(height) < LAYER_GAP * edge)):
            return True
    return False
