"""The advancing front: fills a simple counter-clockwise polygon with triangles, rim inward.

The front is a set of closed loops of *nodes* (a point can stand on two loops after the front
touches itself and splits). Each step takes the node with the smallest interior angle θ:

- θ ≤ 75°: one triangle (prev, v, next) closes the corner (an *ear*);
- 75° < θ ≤ 135°: one new point on the bisector, two triangles;
- θ > 135°: two new points on the trisectors, three triangles.

New points sit at the local step length (the mean of the two front edges at v, drawn towards the
target length there, which may vary over the hole: core.sizing). Before a new point is used, the
baseline merge rule and the three EAFM corrections (core.corrections) may replace it with an
existing active point. Every candidate is tested; a node with no valid move is deferred, and
when a whole pass commits nothing the best valid ear is cut, so the front always terminates. All geometry is on plain floats: this loop runs per triangle.

For a large hole the front may instead start around a ready-made lattice interior
(core.lattice): its loop then runs along the rim, across one cut to the lattice's border and
around it, so the front fills only the band between the two (:func:`advance_front`).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Set
from dataclasses import dataclass, field

import numpy as np

from . import corrections
from .cancel import checkpoint
from .frame import signed_area
from .geometry2d import min_angle, orient, point_in_triangle, segments_touch
from .intersect import intersecting_pairs
from .lattice import Lattice, bridge
from .lattice import build as build_lattice
from .loops import has_opposite, lex_order, vertex_neighbours
from .options import FillOptions
from .quality import triangle_angles
from .report import CORRECTION_COUNTERS, FALLBACK_COUNTERS
from .sizing import SizeField
from .vectors import successors

EAR_MAX_ANGLE = math.radians(75.0)
BISECTOR_MAX_ANGLE = math.radians(135.0)

#: Front steps between two checks whether the caller cancelled the fill (:mod:`core.cancel`).
CHECK_EVERY = 32

#: Smallest front angle a move may leave behind (a loop about to close is exempt: its last
#: points meet).
MIN_FRONT_ANGLE = math.radians(3.0)

#: Step length over the target edge length: with steps at the target, fronts settle at about 0.8
#: of it (measured on round, star-shaped and 500-edge holes); 1.25 brings the mean patch edge to
#: within about 10 % of the target.
STEP_FACTOR = 1.25

#: An ear split is made only if its two triangles keep their angles above this share of
#: ``ear_split_min_angle_deg`` in the plane (a split that only halves a sliver's sliver helps
#: nothing once the patch is lifted).
SPLIT_MIN_SHARE = 2.0 / 3.0

#: Steps the front may take per expected triangle of the band around a lattice interior
#: before it gives up on the band (measured: a band that closes needs fewer than 2).
BAND_STEPS_FACTOR = 4.0

#: When the front alone fills a hole with room for a lattice. The lattice has one spacing and is
#: equilateral in the plane. So a hole whose rim's target lengths (:mod:`core.sizing`) vary by
#: more than ``LATTICE_MAX_SIZE_RATIO`` (graded: a 90-edge circle graded 6:1 got a smallest angle
#: of 34° from the front, 20° with a lattice), or that the plane sees at a slant (the rim longer
#: in space than in the plane by more than ``LATTICE_MAX_SLANT``: the lifted lattice stretches;
#: mean skewness from the front against a lattice, measured: face scan's 227-edge hole, slant
#: 1.22, 0.23 / 0.36; scaling holes, slant 1.52, 0.19 / 0.27; but a sphere cap, slant 1.06, 0.13
#: / 0.08 and a saddle, 1.01, 0.11 / 0.04) is filled by the front alone, unless it asks for
#: at least ``FRONT_ALONE_MAX_TRIANGLES``: there the front alone takes seconds (the 500-edge
#: scaling hole: 2.3 s against 1.1 s). A graded hole's lattice then keeps its margin times the
#: ratio (at most ``GRADED_MARGIN_FACTOR``) from the rim (a 500-edge circle graded 3:1: 1.4 s
#: and smallest angle 33°, against 3.3 s with the front alone).
LATTICE_MAX_SIZE_RATIO = 1.5
LATTICE_MAX_SLANT = 1.15
FRONT_ALONE_MAX_TRIANGLES = 10_000
GRADED_MARGIN_FACTOR = 3.0


#: A hole is a crack when its area is below this share of what the fewest triangles of its rim
#: (its points joined with no new one) would cover as equilateral triangles of its mean edge
#: length: there is no room for new points, and every triangle across it is as thin as the crack
#: forces, so it gets the triangles of its rim alone, best ear first (:meth:`Front.clip_ears`).
#: (A crack a fifth of its edges wide, 0.22 of that area: as small an angle, 11.3°, as the front
#: gave it with 27 new points; a twentieth wide and narrower, the front was stuck: every triangle
#: left a front angle below ``MIN_FRONT_ANGLE``.) A round hole of n >= 6 edges has n / 5.4 of it.
#: A crack has two long sides: at least ``CRACK_MIN_POINTS`` rim points. (A thin part of 5 points
#: that a chord split cut from a fuzz hole on a torus, seed 38, would take a 4° triangle where
#: the front, stuck there, let the hole go on to the circle frame: 14.6°.)
CRACK_SHARE = 0.25
CRACK_MIN_POINTS = 8


def _slant(rim: np.ndarray, rim3d: np.ndarray) -> float:
    """How much longer the rim is in space than in the plane (1: seen square on)."""
    flat = float(np.linalg.norm(successors(rim) - rim, axis=1).sum())
    space = float(np.linalg.norm(successors(rim3d) - rim3d, axis=1).sum())
    return space / flat if flat > 0.0 else 1.0


#: What :meth:`Front._in_box` finds in an empty cell.
_NO_ENTRIES: frozenset[int] = frozenset()

#: Counters of candidates that connect to an existing point on behalf of a correction.
SNAP_COUNTERS = ("threshold_circle", "overlap_check", "boundary_guard_enlarged")

Point2 = tuple[float, float]

#: A fan item between the two front neighbours: an existing node id, or the (x, y) of a new point.
FanItem = int | tuple[float, float]


@dataclass
class FrontOutcome:
    """Points (rim first, in the order given), triangles over them, counters, and an error."""

    points: np.ndarray
    triangles: np.ndarray
    counters: dict[str, int]
    error: str = ""
    lattice_triangles: int = 0
    #: points placed by an ear split (see ``Front._split_ear``): smoothing and relaxation leave
    #: them where they are, or the split's triangles drift back into the sliver it avoided
    pinned: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    #: the patch passed :func:`check_patch` already (smoothing that turns no triangle over keeps
    #: it an embedded disk: the same edges, the same border, all triangles positive)
    certified: bool = False


@dataclass
class Front:
    """The front over ``rim`` (counter-clockwise, ``(n, 2)``). ``forbidden`` holds pairs of rim
    point ids that the mesh already joins by an edge (a face reaching into the hole): the patch
    must not join them again. ``rim_triangle_ok(ids, corners)`` judges in 3D a triangle with at
    least two rim points (ids, -1 for a new point, and its corners in the plane): one that would
    cut through the faces next to the rim is refused, although it looks fine in the plane.
    ``rim3d`` ``(n, 3)``, the rim's points in space, lets an ear split look at a rim corner as it
    really is: a plane that sees the rim at a slant can show a flat corner as a sharp one."""

    rim: np.ndarray
    target: float
    options: FillOptions
    forbidden: set[tuple[int, int]] = field(default_factory=set)
    rim_triangle_ok: Callable[[tuple[int, int, int], tuple[Point2, Point2, Point2]], bool] | None = None
    #: loops inside the rim, each spliced into the front along a cut from rim point r0 to its
    #: border point l0: a lattice interior, or the borders of islands (``(loop, r0, l0)``)
    inner: list[tuple[Lattice, int, int]] = field(default_factory=list)
    rim3d: np.ndarray | None = None
    #: points that are old vertices (the rim's and the islands' that follow them; see
    #: :func:`advance_front`): ``rim_triangle_ok`` judges a triangle with two of them. 0: the rim's.
    fixed: int = 0
    #: target edge length over the hole (:mod:`core.sizing`); None: ``target`` everywhere
    sizes: SizeField | None = None
    px: list[float] = field(default_factory=list)
    py: list[float] = field(default_factory=list)
    #: target edge length at each point
    psize: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.node_point: list[int] = []
        self.nxt: list[int] = []
        self.prv: list[int] = []
        self.loop: list[int] = []
        self.alive: list[bool] = []
        self.stamp: list[int] = []
        self.loop_size: dict[int, int] = {}
        self.next_loop_id = 0
        # the grid's cells: the target's size; between a graded field's shortest and longest
        # lengths (its rows near the rim would look through many cells of the far length's)
        cell = self.target
        if self.sizes is not None and self.sizes.far is not None:
            cell = math.sqrt(self.sizes.shortest * self.sizes.longest)
        self.inv_cell = 1.0 / cell
        self.point_grid: dict[tuple[int, int], set[int]] = {}
        self.node_cell: list[tuple[int, int]] = []
        self.edge_grid: dict[tuple[int, int], set[int]] = {}
        self.edge_cells: dict[int, list[tuple[int, int]]] = {}
        self.triangles: list[tuple[int, int, int]] = []
        self.lattice_triangles = np.zeros((0, 3), dtype=np.int64)  # taken as they are
        self.pinned: list[int] = []
        self.heap: list[tuple[float, int, int]] = []
        self.deferred: set[int] = set()
        self.rim_cache: dict[tuple[int, int, int] | None, bool] = {}
        self.counters = dict.fromkeys(CORRECTION_COUNTERS + FALLBACK_COUNTERS, 0)
        self.snap_min_angle = math.radians(self.options.snap_min_angle_deg)
        self.area_eps = 1e-6 * self.target * self.target
        self.touch_eps = 1e-9 * self.target * self.target
        loop_id = self._new_loop_id()
        n = len(self.rim)
        for x, y in self.rim.tolist():
            self.px.append(float(x))
            self.py.append(float(y))
        self.psize += self._sizes_at(self.rim)
        for i in range(n):
            self._add_node(i, loop_id)
        for i in range(n):
            self.nxt[i] = (i + 1) % n
            self.prv[i] = (i - 1) % n
        self.loop_size[loop_id] = n
        for lattice, r0, l0 in self.inner:
            self._splice_lattice(loop_id, lattice, r0, l0)
        for i in range(len(self.node_point)):
            self._set_edge(i)
        for i in range(len(self.node_point)):
            self._push(i)

    def _splice_lattice(self, loop_id: int, lattice: Lattice, r0: int, l0: int) -> None:
        """Make the band between the rim and a lattice interior the front's one loop: its
        triangles are taken as they are, and the loop runs around the rim from r0, along the cut
        to the lattice border point l0, around the border the other way (the band lies outside
        it) and back along the cut. r0 and l0 stand on the loop twice, like a split's point.
        Several loops are spliced at different rim points, one after the other."""
        base = len(self.px)
        self.px += lattice.points[:, 0].tolist()
        self.py += lattice.points[:, 1].tolist()
        # (only the border's points become front nodes and need their own lengths)
        sizes = np.full(len(lattice.points), self.target)
        if self.sizes is not None:
            sizes[lattice.border] = self.sizes.many(lattice.points[lattice.border])
        self.psize += sizes.tolist()
        self.lattice_triangles = np.vstack([self.lattice_triangles, lattice.triangles.astype(np.int64) + base])
        border = lattice.border
        walk = [base + int(border[(l0 - k) % len(border)]) for k in range(len(border))]
        nodes = [self._add_node(r0, loop_id)]  # r0 again, on the way out along the cut
        nodes += [self._add_node(p, loop_id) for p in walk]
        nodes.append(self._add_node(walk[0], loop_id))  # l0 again, on the way back
        chain = [self.prv[r0]] + nodes + [r0]
        for s, t in zip(chain, chain[1:], strict=False):
            self.nxt[s] = t
            self.prv[t] = s
        self.loop_size[loop_id] += len(nodes)

    # ----------------------------------------------------------------- bookkeeping
    def _new_loop_id(self) -> int:
        self.next_loop_id += 1
        return self.next_loop_id - 1

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return (math.floor(x * self.inv_cell), math.floor(y * self.inv_cell))

    def _sizes_at(self, points: np.ndarray) -> list[float]:
        if self.sizes is None:
            return [self.target] * len(points)
        return self.sizes.many(points).tolist()

    def _add_point(self, x: float, y: float) -> int:
        self.px.append(x)
        self.py.append(y)
        self.psize.append(self.target if self.sizes is None else self.sizes.at(x, y))
        return len(self.px) - 1

    def _add_node(self, point: int, loop_id: int) -> int:
        node = len(self.node_point)
        self.node_point.append(point)
        self.nxt.append(-1)
        self.prv.append(-1)
        self.loop.append(loop_id)
        self.alive.append(True)
        self.stamp.append(0)
        key = self._key(self.px[point], self.py[point])
        self.node_cell.append(key)
        self.point_grid.setdefault(key, set()).add(node)
        return node

    def _kill_node(self, node: int) -> None:
        self.alive[node] = False
        self.point_grid[self.node_cell[node]].discard(node)
        self._drop_edge(node)
        self.deferred.discard(node)

    def _drop_edge(self, node: int) -> None:
        for key in self.edge_cells.pop(node, ()):
            self.edge_grid[key].discard(node)

    def _set_edge(self, node: int) -> None:
        """(Re)file the front edge node -> nxt[node] in the edge grid."""
        a, b = self.node_point[node], self.node_point[self.nxt[node]]
        ax, ay, bx, by = self.px[a], self.py[a], self.px[b], self.py[b]
        inv = self.inv_cell
        span = (abs(math.floor(ax * inv) - math.floor(bx * inv)) + 1) * (abs(math.floor(ay * inv) - math.floor(by * inv)) + 1)
        if span <= 16:
            keys = self._cells(min(ax, bx), min(ay, by), max(ax, bx), max(ay, by))
        else:
            # a long edge (a rim much coarser than the target): only the cells along it, each
            # sample at half a cell with its 3 x 3 neighbourhood, a superset of those it crosses
            steps = int(2.0 * math.hypot(bx - ax, by - ay) * self.inv_cell) + 1
            along = {self._key(ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps) for k in range(steps + 1)}
            keys = sorted({(i + di, j + dj) for i, j in along for di in (-1, 0, 1) for dj in (-1, 0, 1)})
        if self.edge_cells.get(node) == keys:
            return  # (the same cells: an edge whose ends did not move, or moved within them)
        self._drop_edge(node)
        for key in keys:
            self.edge_grid.setdefault(key, set()).add(node)
        self.edge_cells[node] = keys

    def _cells(self, x0: float, y0: float, x1: float, y1: float) -> list[tuple[int, int]]:
        inv = self.inv_cell
        i0, j0 = math.floor(x0 * inv), math.floor(y0 * inv)
        i1, j1 = math.floor(x1 * inv), math.floor(y1 * inv)
        if i0 == i1 and j0 == j1:
            return [(i0, j0)]
        return [(i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)]

    def xy(self, node: int) -> tuple[float, float]:
        p = self.node_point[node]
        return (self.px[p], self.py[p])

    def angle(self, node: int) -> float:
        """Interior angle at ``node`` (on the unfilled side), in [0, 2π)."""
        px, py, point = self.px, self.py, self.node_point
        v, a, b = point[node], point[self.prv[node]], point[self.nxt[node]]
        vx, vy = px[v], py[v]
        e1x, e1y, e2x, e2y = px[b] - vx, py[b] - vy, px[a] - vx, py[a] - vy
        theta = math.atan2(e1x * e2y - e1y * e2x, e1x * e2x + e1y * e2y)
        return theta if theta >= 0.0 else theta + 2.0 * math.pi

    def _push(self, node: int) -> None:
        self.stamp[node] += 1
        heapq.heappush(self.heap, (self.angle(node), node, self.stamp[node]))

    # ----------------------------------------------------------------- spatial queries
    def nodes_near(self, x: float, y: float, radius: float, loop_id: int, exclude: tuple[int, ...]) -> list[int]:
        """Alive nodes of ``loop_id`` within ``radius`` of (x, y), nearest first."""
        found: list[tuple[float, int]] = []
        r2 = radius * radius
        px, py, point, loop = self.px, self.py, self.node_point, self.loop
        for node in self._in_box(self.point_grid, x - radius, y - radius, x + radius, y + radius):
            if loop[node] != loop_id or node in exclude:
                continue
            q = point[node]
            d2 = (px[q] - x) ** 2 + (py[q] - y) ** 2
            if d2 <= r2:
                found.append((d2, node))
        found.sort()
        return [node for _, node in found]

    def edges_in_box(self, x0: float, y0: float, x1: float, y1: float) -> Set[int]:
        return self._in_box(self.edge_grid, x0, y0, x1, y1)

    def nodes_in_box(self, x0: float, y0: float, x1: float, y1: float) -> Set[int]:
        return self._in_box(self.point_grid, x0, y0, x1, y1)

    def _in_box(self, grid: dict[tuple[int, int], set[int]], x0: float, y0: float, x1: float, y1: float) -> Set[int]:
        """Entries of ``grid`` in the cells the box covers. A box wider than the occupied part
        of the grid (the circumcircle of a nearly flat triangle is huge) scans the occupied
        cells instead of listing empty ones. A box inside one cell gets that cell's own set:
        to read, not to keep or change."""
        inv = self.inv_cell
        i0, j0 = math.floor(x0 * inv), math.floor(y0 * inv)
        i1, j1 = math.floor(x1 * inv), math.floor(y1 * inv)
        if i0 == i1 and j0 == j1:
            return grid.get((i0, j0)) or _NO_ENTRIES
        out: set[int] = set()
        if (i1 - i0 + 1) * (j1 - j0 + 1) > len(grid):
            for (i, j), cell in grid.items():
                if cell and i0 <= i <= i1 and j0 <= j <= j1:
                    out |= cell
            return out
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                found = grid.get((i, j))
                if found:
                    out |= found
        return out

    # ----------------------------------------------------------------- candidates
    def step_length(self, node: int) -> float:
        """Distance of new points from ``node``: mostly the target length at its point (the
        hole's size field, :mod:`core.sizing`), a quarter the local front.

        Leaning on the local front edges alone (Zhao's rule) lets the density drift: the front
        shrinks as it moves inward, its edges get shorter and so do the next steps (measured: a
        500-edge hole ended with edges at 0.57 of the rim's). ``STEP_FACTOR`` makes up for the
        shrinking that remains, so the patch's mean edge matches the target.
        """
        vx, vy = self.xy(node)
        ax, ay = self.xy(self.prv[node])
        bx, by = self.xy(self.nxt[node])
        mean = 0.5 * (math.hypot(ax - vx, ay - vy) + math.hypot(bx - vx, by - vy))
        target = STEP_FACTOR * self.psize[self.node_point[node]]
        d = 0.25 * mean + 0.75 * target
        return min(max(d, 0.5 * target), 2.0 * target)

    def ray_point(self, node: int, fraction: float, theta: float, d: float) -> tuple[float, float]:
        """Point at distance d from node, turned ``fraction * theta`` from the edge to nxt."""
        vx, vy = self.xy(node)
        bx, by = self.xy(self.nxt[node])
        base = math.atan2(by - vy, bx - vx) + fraction * theta
        return (vx + d * math.cos(base), vy + d * math.sin(base))

    def fan_coords(self, node: int, items: list[FanItem]) -> tuple[list[tuple[float, float]], list[int]]:
        """Coordinates and point ids (-1 for new points) of [next, *items, prev]."""
        coords = [self.xy(self.nxt[node])]
        ids = [self.node_point[self.nxt[node]]]
        for item in items:
            if isinstance(item, int):
                coords.append(self.xy(item))
                ids.append(self.node_point[item])
            else:
                coords.append(item)
                ids.append(-1)
        coords.append(self.xy(self.prv[node]))
        ids.append(self.node_point[self.prv[node]])
        return coords, ids

    def is_valid(self, node: int, items: list[FanItem], check_front: bool, cusps: bool = False) -> bool:
        """Orientation and area of every fan triangle; with ``check_front`` also that no new
        edge touches a front edge and no active point lies in a new triangle. A fan that only
        the front test rejects is an overlap prevented, counted for correction 2. ``cusps``: the
        fan may leave a front angle below ``MIN_FRONT_ANGLE`` (the last resort's, in a crack)."""
        if not self._well_oriented(node, items, cusps):
            return False
        if not check_front:
            return True
        if self._clear_of_front(node, items):
            return True
        if self.options.overlap_check.enabled:
            self.counters["overlap_check"] += 1
        return False

    def _well_oriented(self, node: int, items: list[FanItem], cusps: bool = False) -> bool:
        v = self.xy(node)
        coords, ids = self.fan_coords(node, items)
        if len(set(i for i in ids if i >= 0)) != sum(1 for i in ids if i >= 0):
            return False  # a point twice in one fan
        if not all(
            orient(v[0], v[1], s[0], s[1], t[0], t[1]) > self.area_eps
            for s, t in zip(coords, coords[1:], strict=False)
        ):
            return False
        if self.rim_triangle_ok is not None:
            vid = self.node_point[node]
            n_rim = self.fixed or len(self.rim)
            for k in range(len(ids) - 1):
                tri = (vid, ids[k], ids[k + 1])
                if sum(0 <= i < n_rim for i in tri) < 2:
                    continue  # only triangles on the rim can reach the faces around it
                corners = (v, coords[k], coords[k + 1])
                key = tri if -1 not in tri else None
                ok = self.rim_cache.get(key) if key else None
                if ok is None:
                    ok = self.rim_triangle_ok(tri, corners)
                    if key:
                        self.rim_cache[key] = ok
                if not ok:
                    return False
        if self.forbidden:
            vid = self.node_point[node]
            new_edges = [(vid, i) for i in ids[1:-1]] + list(zip(ids, ids[1:], strict=False))
            if any((min(p, q), max(p, q)) in self.forbidden for p, q in new_edges):
                return False
        return cusps or self._leaves_no_cusp(node, items, coords)

    def _leaves_no_cusp(self, node: int, items: list[FanItem], coords: list[tuple[float, float]]) -> bool:
        """The front angles the fan leaves at its ends (and at a point it connects to) must stay
        above ``MIN_FRONT_ANGLE``: a cusp in the front can later only be closed by a sliver."""
        a, b = self.prv[node], self.nxt[node]
        checks = [
            (self.xy(self.prv[a]), coords[-1], coords[-2]),  # at a: from its prev to the new next
            (coords[1], coords[0], self.xy(self.nxt[b])),     # at b
        ]
        for item in items:
            if isinstance(item, int):
                q = self.xy(item)
                checks.append((coords[-1], q, self.xy(self.nxt[item])))  # a -> q -> q.next
                checks.append((self.xy(self.prv[item]), q, coords[0]))   # q.prev -> q' -> b
        for prev, at, nxt in checks:
            e1x, e1y = nxt[0] - at[0], nxt[1] - at[1]
            e2x, e2y = prev[0] - at[0], prev[1] - at[1]
            theta = math.atan2(e1x * e2y - e1y * e2x, e1x * e2x + e1y * e2y)
            if theta < 0.0:
                theta += 2.0 * math.pi
            if theta < MIN_FRONT_ANGLE and (e1x or e1y) and (e2x or e2y) and prev != nxt:
                return False
        return True

    def _clear_of_front(self, node: int, items: list[FanItem]) -> bool:
        v = self.xy(node)
        vid = self.node_point[node]
        coords, ids = self.fan_coords(node, items)
        segments = [(v, vid, coords[i], ids[i]) for i in range(1, len(coords) - 1)]
        segments += [(coords[i], ids[i], coords[i + 1], ids[i + 1]) for i in range(len(coords) - 1)]
        px, py, point, nxt, eps = self.px, self.py, self.node_point, self.nxt, self.touch_eps
        for p, pid, q, qid in segments:
            for edge in self._in_box(self.edge_grid, min(p[0], q[0]), min(p[1], q[1]), max(p[0], q[0]), max(p[1], q[1])):
                e0, e1 = point[edge], point[nxt[edge]]
                if e0 == pid or e0 == qid or e1 == pid or e1 == qid:
                    continue
                if segments_touch(p, q, (px[e0], py[e0]), (px[e1], py[e1]), eps):
                    return False
        xs = [c[0] for c in coords] + [v[0]]
        ys = [c[1] for c in coords] + [v[1]]
        fan_ids = set(ids) | {vid}
        for other in self.nodes_in_box(min(xs), min(ys), max(xs), max(ys)):
            if self.node_point[other] in fan_ids:
                continue
            p = self.xy(other)
            for s, t in zip(coords, coords[1:], strict=False):
                if point_in_triangle(p, v, s, t, self.touch_eps):
                    return False
        return True

    def fan_quality(self, node: int, items: list[FanItem]) -> float:
        v = self.xy(node)
        coords, _ = self.fan_coords(node, items)
        return min(min_angle(v, s, t) for s, t in zip(coords, coords[1:], strict=False))

    # ----------------------------------------------------------------- commit
    def commit(self, node: int, items: list[FanItem]) -> None:
        """Add the fan of triangles around ``node`` and rewire the front through ``items``."""
        a, b = self.prv[node], self.nxt[node]
        loop_id = self.loop[node]
        vid = self.node_point[node]
        chain: list[int] = []  # nodes from the next side to the prev side
        for item in items:
            if isinstance(item, int):
                chain.append(item)
            else:
                chain.append(self._add_node(self._add_point(item[0], item[1]), loop_id))
        pts = [self.node_point[b]] + [self.node_point[c] for c in chain] + [self.node_point[a]]
        for s, t in zip(pts, pts[1:], strict=False):
            self.triangles.append((vid, s, t))
        self._kill_node(node)
        existing = [item for item in items if isinstance(item, int)]
        if not existing:
            # a -> chain reversed -> b
            order = [a] + chain[::-1] + [b]
            for s, t in zip(order, order[1:], strict=False):
                self.nxt[s] = t
                self.prv[t] = s
            self.loop_size[loop_id] += len(chain) - 1
            for s in order[:-1]:
                self._set_edge(s)
            if self.loop_size[loop_id] <= 2:
                self._close_loop(a)
            else:
                for s in order:
                    self._push(s)
            return
        q = existing[0]
        self._split(loop_id, a, q, b)

    def _split(self, loop_id: int, a: int, q: int, b: int) -> None:
        """After connecting to the active node q: a -> q -> (old q.next ...) and q' -> b -> ... -> q.prev."""
        q_next, q_prev = self.nxt[q], self.prv[q]
        q2 = self._add_node(self.node_point[q], loop_id)
        self.nxt[a], self.prv[q] = q, a
        self.nxt[q2], self.prv[b] = b, q2
        self.nxt[q_prev], self.prv[q2] = q2, q_prev
        self.nxt[q] = q_next  # unchanged, kept for clarity
        self.prv[q_next] = q
        for s in (a, q, q2, q_prev):
            self._set_edge(s)
        # sizes: walk both loops together until the shorter one ends
        first, second = [q], [q2]
        x, y = self.nxt[q], self.nxt[q2]
        while x != q and y != q2:
            first.append(x)
            second.append(y)
            x, y = self.nxt[x], self.nxt[y]
        if x == q:
            small, small_head = first, q
        else:
            small, small_head = second, q2
        big_head = q2 if small_head == q else q
        total = self.loop_size[loop_id]  # the old loop lost v and gained q2
        new_id = self._new_loop_id()
        for s in small:
            self.loop[s] = new_id
        self.loop_size[new_id] = len(small)
        self.loop_size[loop_id] = total - len(small)
        for head in (small_head, big_head):
            if self.loop_size[self.loop[head]] <= 2:
                self._close_loop(head)
        for s in (a, q, q2, b):
            if self.alive[s]:
                self._push(s)

    def _close_loop(self, node: int) -> None:
        """A loop of two nodes encloses nothing: drop it."""
        loop_id = self.loop[node]
        cur = node
        members = []
        while cur not in members:
            members.append(cur)
            cur = self.nxt[cur]
        for s in members:
            self._kill_node(s)
        self.loop_size.pop(loop_id, None)

    # ----------------------------------------------------------------- moves
    def _try(self, node: int, candidates: list[tuple[list[FanItem], str | None]], check_front: bool) -> bool:
        """Commit the first valid candidate. A correction's snap to an existing point must also
        keep every fan angle above ``snap_min_angle_deg``: a snap exists to avoid bad triangles."""
        # with the boundary guard on, the baseline merge is held to the same angle floor
        snap_counters = SNAP_COUNTERS + (("merged",) if self.options.boundary_guard.enabled else ())
        seen: set[tuple] = set()
        for items, counter in candidates:
            key = tuple(items)
            if key in seen:
                continue
            seen.add(key)
            if counter in snap_counters and self.fan_quality(node, items) < self.snap_min_angle:
                self.counters["rejected_candidates"] += 1
                continue
            if self.is_valid(node, items, check_front):
                if counter:
                    self.counters[counter] += 1
                self.commit(node, items)
                return True
            self.counters["rejected_candidates"] += 1
        return False

    def point_candidates(self, node: int, p: tuple[float, float], d: float) -> list[tuple[list[FanItem], str | None]]:
        """Candidates for one proposed new point p: baseline merge, then the corrections."""
        opts = self.options
        a, b = self.prv[node], self.nxt[node]
        loop_id = self.loop[node]
        radius = opts.threshold_circle.radius_factor * d
        exclude = (node, a, b)
        near = self.nodes_near(p[0], p[1], radius, loop_id, exclude)
        out: list[tuple[list[FanItem], str | None]] = []
        points: list[tuple[float, float]] = []
        if near:
            out += [([q], "merged") for q in near]
        if near and not opts.boundary_guard.enabled:
            pass  # plain AFM merges, whatever the triangles look like
        elif opts.boundary_guard.enabled and corrections.too_close_to_front(self, node, p, d):
            enlarged, points = corrections.boundary_guard(self, node, p, d, radius)
            out += [([q], "boundary_guard_enlarged") for q in enlarged]
            out += [([pb], "boundary_guard_bisection") for pb in points]
            points = []
        else:
            if opts.threshold_circle.enabled:
                ends, defect = corrections.threshold_circle(self, node, p, radius)
                if ends and opts.threshold_circle.only_if_better:
                    # a snap must give better triangles than p's own fan and the sliver p would
                    # later make with the segment, else p is no unconnected point worth avoiding
                    floor = min(self.fan_quality(node, [p]), defect)
                    better = [q for q in ends if self.fan_quality(node, [q]) > floor]
                    self.counters["rejected_candidates"] += len(ends) - len(better)
                    ends = better
                out += [([q], "threshold_circle") for q in ends]
            points = [p]
        final: list[tuple[list[FanItem], str | None]] = []
        if opts.overlap_check.enabled:
            for items, counter in out:
                if counter == "boundary_guard_bisection":
                    pb = items[0]
                    assert not isinstance(pb, int)
                    final += [([q], "overlap_check") for q in corrections.overlap_check(self, node, pb)]
                final.append((items, counter))
            for pt in points:
                final += [([q], "overlap_check") for q in corrections.overlap_check(self, node, pt)]
                final.append(([pt], None))
        else:
            final = out + [([pt], None) for pt in points]
        return final

    def advance(self, node: int) -> bool:
        """One front step at ``node``; False if nothing valid could be done there now."""
        check = self.options.overlap_check.enabled
        if self.loop_size[self.loop[node]] == 4:
            return self._close_quad(node)
        theta = self.angle(node)
        if theta <= EAR_MAX_ANGLE:
            if self._split_ear(node, theta, check):
                return True
            if self._try(node, [([], None)], check):
                return True
            if check:
                return self._try(node, [([q], "overlap_check") for q in corrections.ear_blockers(self, node)], check)
            return False
        d = self.step_length(node)
        if theta > BISECTOR_MAX_ANGLE:
            p1 = self.ray_point(node, 1.0 / 3.0, theta, d)
            p2 = self.ray_point(node, 2.0 / 3.0, theta, d)
            c1 = self.point_candidates(node, p1, d)
            c2 = self.point_candidates(node, p2, d)
            if c1 == [([p1], None)] and c2 == [([p2], None)] and self._try(node, [([p1, p2], None)], check):
                return True
        p = self.ray_point(node, 0.5, theta, d)
        return self._try(node, self.point_candidates(node, p, d), check)

    def _split_ear(self, node: int, theta: float, check: bool) -> bool:
        """A corner below 75° between a short and a long front edge: its ear is a sliver (small
        angle at the far end of the short edge), and no later step can mend it. When half the
        corner is larger than the ear's smallest angle, a point on the corner's bisector, at the
        geometric mean of the two edge lengths from it, makes two better triangles; that split
        is made if valid. Only below ``ear_split_min_angle_deg`` (0: never)."""
        floor = self.options.ear_split_min_angle_deg
        if floor <= 0.0 or self.loop_size[self.loop[node]] <= 3:
            return False
        n_rim = len(self.rim)
        corner = (self.node_point[self.prv[node]], self.node_point[node], self.node_point[self.nxt[node]])
        if not all(k < n_rim for k in corner):
            return False  # only a corner of the rim itself: inside, the front's steps even out
        ear = self.fan_quality(node, [])
        if ear >= math.radians(floor) or 0.5 * theta <= ear:
            return False
        if self.rim3d is not None:
            # the same test on the rim in space, where the ear will be
            angles = triangle_angles(self.rim3d[list(corner)], np.array([[0, 1, 2]]))[0]
            ear3d, theta3d = float(angles.min()), float(angles[1])
            if not np.all(np.isfinite(angles)) or ear3d >= floor or 0.5 * theta3d <= ear3d or theta3d > math.degrees(EAR_MAX_ANGLE):
                return False
        vx, vy = self.xy(node)
        ax, ay = self.xy(self.prv[node])
        bx, by = self.xy(self.nxt[node])
        d = math.sqrt(math.hypot(ax - vx, ay - vy) * math.hypot(bx - vx, by - vy))
        point = self.ray_point(node, 0.5, theta, d)
        split: list[FanItem] = [point]
        if self.fan_quality(node, split) < math.radians(SPLIT_MIN_SHARE * floor):
            return False
        if corrections.too_close_to_front(self, node, point, d) or not self.is_valid(node, split, check):
            return False  # a point that crowds the front would only move the sliver along
        self.counters["ear_split"] += 1
        self.commit(node, split)
        self.pinned.append(len(self.px) - 1)
        return True

    def _close_quad(self, node: int) -> bool:
        """A loop of four: the two triangles on the better valid diagonal."""
        a, b = self.prv[node], self.nxt[node]
        c = self.nxt[b]
        options: list[tuple[float, int, list[FanItem]]] = []
        if self.is_valid(node, [c], True):  # diagonal node-c
            options.append((self.fan_quality(node, [c]), node, [c]))
        if self.is_valid(node, [], True):  # diagonal a-b, then the triangle a, b, c
            options.append((min(self.fan_quality(node, []), min_angle(self.xy(a), self.xy(b), self.xy(c))), node, []))
        if not options:
            return False
        options.sort(key=lambda o: -o[0])
        _, at, items = options[0]
        self.commit(at, items)
        return True

    def cut_best_ear(self) -> bool:
        """Last resort when a whole pass committed nothing: the best valid ear anywhere stuck.
        (Allowing cusps here as well was tried: a fuzz hole on a torus, seed 38, then closed in a
        developed frame with a smallest angle of 4.0° instead of 14.6° in the circle frame.)"""
        pool = {n for n in self.deferred if self.alive[n]}
        loops = {self.loop[n] for n in pool}
        for candidates in (pool, {n for n in range(len(self.alive)) if self.alive[n] and self.loop[n] in loops}):
            best: tuple[float, int] | None = None
            for n in sorted(candidates):
                if self.angle(n) < math.pi and self.is_valid(n, [], True):
                    quality = self.fan_quality(n, [])
                    if best is None or quality > best[0]:
                        best = (quality, n)
            if best is not None:
                self.counters["ear_clip_closure"] += 1
                self.commit(best[1], [])
                return True
        return False

    def run(self, max_steps: int) -> str:
        """Advance until every loop is closed. Returns an error message, or "" on success."""
        steps = 0
        while self.loop_size:
            steps += 1
            if not steps % CHECK_EVERY:
                checkpoint()
            if steps > max_steps:
                return f"the front did not close within {max_steps} steps"
            if not self.heap:
                if not self.deferred:
                    return "the front has no node left to advance"  # pragma: no cover
                if not self.cut_best_ear():
                    return "the front is stuck: no valid triangle can be added"
                self._requeue_deferred()
                continue
            _, node, stamp = heapq.heappop(self.heap)
            if not self.alive[node] or stamp != self.stamp[node]:
                continue
            if self.advance(node):
                self._requeue_deferred()
            else:
                self.counters["deferred"] += 1
                self.deferred.add(node)
        return ""

    def clip_ears(self) -> str:
        """Fill the front's loop with its own points, no new one: the best ear first (the
        largest smallest angle), with cusps allowed (a crack forces them). Cutting an ear changes
        the ears of its two neighbours; an ear refused (a point inside it, a rim triangle the
        judge turns down) is tried again once the heap has run dry, until a whole round cuts none.
        Returns an error message, or "" on success."""
        heap: list[tuple[float, int, int]] = []

        def push(n: int) -> None:
            self.stamp[n] += 1
            if self.angle(n) < math.pi:
                heapq.heappush(heap, (-self.fan_quality(n, []), n, self.stamp[n]))

        for n in range(len(self.alive)):
            if self.alive[n]:
                push(n)
        refused: list[int] = []
        cut = False
        while self.loop_size:
            if not heap:
                if not cut:
                    return "the front is stuck: no valid triangle can be added"
                cut = False
                for n in refused:
                    if self.alive[n]:
                        push(n)
                refused.clear()
                continue
            _, n, stamp = heapq.heappop(heap)
            if not self.alive[n] or stamp != self.stamp[n]:
                continue
            if not self.is_valid(n, [], True, cusps=True):
                refused.append(n)
                continue
            a, b = self.prv[n], self.nxt[n]
            self.commit(n, [])
            cut = True
            for s in (a, b):
                if self.alive[s]:
                    push(s)
        return ""

    def _requeue_deferred(self) -> None:
        for n in sorted(self.deferred):
            if self.alive[n]:
                self._push(n)
        self.deferred.clear()

    def outcome(self, error: str) -> FrontOutcome:
        return FrontOutcome(
            points=np.column_stack([self.px, self.py]).astype(np.float64),
            triangles=np.vstack([self.lattice_triangles,
                                 np.asarray(self.triangles, dtype=np.int64).reshape(-1, 3)]),
            counters=dict(self.counters),
            error=error,
            pinned=np.asarray(self.pinned, dtype=np.int64),
        )


def advance_front(rim: np.ndarray, target: float, options: FillOptions,
                  forbidden: set[tuple[int, int]] | None = None,
                  rim_triangle_ok: Callable[[tuple[int, int, int], tuple[Point2, Point2, Point2]], bool] | None = None,
                  rim3d: np.ndarray | None = None, islands: list[np.ndarray] | None = None,
                  sizes: list[np.ndarray] | None = None, far: float | None = None) -> FrontOutcome:
    """Fill the simple counter-clockwise polygon ``rim`` ``(n, 2)`` at edge length ``target``.

    ``sizes``: the target edge length at each point of the rim and of each island in turn (see
    :mod:`core.sizing`), blended inward; None: ``target`` everywhere. Where those lengths vary
    by more than ``LATTICE_MAX_SIZE_RATIO``, only a large hole gets a lattice, farther from the
    rim. ``far``: the lengths grade from those towards this one (``target`` then; a graded
    :class:`core.sizing.SizeField`), and the front fills the whole hole, with no lattice.

    ``forbidden``: pairs ``(i, j)``, ``i < j``, of rim points the patch must not join by an edge.
    With ``options.interior == "lattice"`` a large hole gets a lattice interior (core.lattice)
    and the front fills the band around it; if that fails, the whole hole is filled by the
    front alone (the report counts ``lattice_fallback``).

    ``islands``: counter-clockwise polygons ``(m, 2)`` inside the rim, apart from each other,
    whose points stay as they are (the borders of pieces of surface inside the hole). The front
    then fills the region between the rim and them, with no lattice, each joined to the rim by
    its own cut; the outcome's points are the rim's, each island's in turn and the new ones.
    """
    rim = np.asarray(rim, dtype=np.float64)
    area = abs(signed_area(rim))
    field_ = None
    if sizes is not None:
        field_ = SizeField([rim, *(islands or [])], sizes, far)
        # steps are counted against the triangles the lengths ask for, not the mean's
        target_count = 1.0 / math.sqrt(float(np.mean(np.concatenate(sizes) ** -2.0)))
        if far is not None:
            target_count = min(target_count, far)
    else:
        target_count = target
    if islands:
        rings = [Lattice(np.asarray(isl, dtype=np.float64), np.zeros((0, 3), dtype=np.int64), np.arange(len(isl)))
                 for isl in islands]
        splices: list[tuple[Lattice, int, int]] = []
        cuts: list[tuple[np.ndarray, np.ndarray]] = []
        for k, ring in enumerate(rings):
            others = [r.points for j, r in enumerate(rings) if j != k]
            cut = bridge(rim, ring, others, cuts, {r0 for _, r0, _ in splices})
            if cut is None:
                return FrontOutcome(points=rim.copy(), triangles=np.zeros((0, 3), dtype=np.int64), counters={},
                                    error="no clear cut joins the rim to the island inside" if len(rings) == 1
                                    else f"no clear cut joins the rim to one of the {len(rings)} islands inside")
            splices.append((ring, cut[0], cut[1]))
            cuts.append((rim[cut[0]], ring.points[cut[1]]))
        n_fixed = len(rim) + sum(len(isl) for isl in islands)
        band = max(area - sum(abs(signed_area(r.points)) for r in rings), 0.0)
        front = Front(rim, float(target), options, forbidden or set(), rim_triangle_ok, splices, rim3d, fixed=n_fixed,
                      sizes=field_)
        max_steps = int(options.max_steps_factor * (band / (0.433 * target_count ** 2) + n_fixed)) + 1000
        return front.outcome(front.run(max_steps))
    rim_edge = float(np.linalg.norm(successors(rim) - rim, axis=1).mean())
    # (not with lengths graded to a far shorter one: a crack of the rim's may have room for those)
    if far is None and len(rim) >= CRACK_MIN_POINTS and area < CRACK_SHARE * (len(rim) - 2) * 0.433 * rim_edge ** 2:
        front = Front(rim, float(target), options, forbidden or set(), rim_triangle_ok, rim3d=rim3d, sizes=field_)
        error = front.clip_ears()
        outcome = front.outcome(error)
        # a crack narrower than its curved sides sag: the ears stand on edge, and in a frame that
        # is no projection (a developed one) neighbouring ones can cross in space; then the
        # front as for any hole (which finds no room either, and the hole fails)
        if not error and (rim3d is None or not len(intersecting_pairs(rim3d, outcome.triangles,
                                                                      np.arange(len(outcome.triangles))))):
            return outcome
    expected = area / (0.433 * target_count ** 2) + len(rim)
    max_steps = int(options.max_steps_factor * expected) + 1000
    inner: tuple[Lattice, int, int] | None = None
    graded = field_ is not None and field_.ratio > LATTICE_MAX_SIZE_RATIO
    slanted = rim3d is not None and _slant(rim, rim3d) > LATTICE_MAX_SLANT
    # (a field graded to ``far`` gets no lattice: its band would have to grade from the rim's
    # lengths to the lattice's in one row, and measured, the front alone closed it better: a
    # 48-edge circle at a tenth of its rim edges, smallest angle 34 deg against 10 to 14 with a
    # lattice kept out of the graded band)
    if options.interior == "lattice" and far is None and (
            not (graded or slanted) or expected >= FRONT_ALONE_MAX_TRIANGLES):
        checkpoint()
        # a graded rim gets a wider band round the lattice, room to grade from its lengths to
        # the lattice's one spacing
        margin = options.lattice_margin * (min(field_.ratio, GRADED_MARGIN_FACTOR) if graded and field_ else 1.0)
        lattice = build_lattice(rim, target, margin, options.lattice_min_triangles)
        checkpoint()
        cut = bridge(rim, lattice) if lattice is not None else None
        if lattice is not None and cut is not None:
            inner = (lattice, cut[0], cut[1])
    if inner is not None:
        front = Front(rim, float(target), options, forbidden or set(), rim_triangle_ok, [inner], rim3d, sizes=field_)
        # the band is narrow: a front that needs many more steps than it has triangles to make
        # is going round in deferrals, and the whole-hole front is the quicker way out
        lat = inner[0]
        lat_area = abs(signed_area(lat.points[lat.border]))
        band = max(area - lat_area, 0.0) / (0.433 * target * target) + len(rim) + len(lat.border)
        error = front.run(int(BAND_STEPS_FACTOR * band) + 1000)
        outcome = front.outcome(error)
        if not error and not check_patch(outcome.points, outcome.triangles, len(rim)):
            outcome.lattice_triangles = len(inner[0].triangles)
            outcome.points = smooth_layout(outcome.points, outcome.triangles, len(rim),
                                           options.lattice_smoothing, outcome.pinned)
            outcome.certified = True
            return outcome
    front = Front(rim, float(target), options, forbidden or set(), rim_triangle_ok, rim3d=rim3d, sizes=field_)
    error = front.run(max_steps)
    outcome = front.outcome(error)
    if inner is not None:
        outcome.counters["lattice_fallback"] += 1
    return outcome


def _doubled_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Twice the signed area of each triangle over 2D ``points`` (positive: counter-clockwise)."""
    a, b, c = points[triangles[:, 0]], points[triangles[:, 1]], points[triangles[:, 2]]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def smooth_layout(points: np.ndarray, triangles: np.ndarray, n_rim: int, rounds: int,
                  pinned: np.ndarray | None = None) -> np.ndarray:
    """Even out the band between a lattice and the rim: each new point moves a little over half
    way to its neighbours' centroid, in the plane, for ``rounds`` rounds. A round that would turn
    a triangle over is not taken (and ends the smoothing). The rim and the ``pinned`` points do
    not move."""
    n = len(points)
    moving = np.zeros(n, dtype=bool)
    moving[n_rim:] = True
    if pinned is not None:
        moving[pinned] = False
    i, j, deg = vertex_neighbours(triangles, n)
    out = points.copy()
    for _ in range(rounds):
        centroid = np.stack([np.bincount(i, weights=out[j, d], minlength=n) for d in range(2)], 1) / deg[:, None]
        new = out.copy()
        new[moving] += 0.6 * (centroid[moving] - out[moving])
        if np.any(_doubled_areas(new, triangles) <= 0.0):
            break
        out = new
    return out


def check_patch(points: np.ndarray, triangles: np.ndarray, n_rim: int, islands: list[int] | None = None) -> str:
    """Certificate that the 2D patch is an embedded disk bounded by the rim; "" if it is.

    All triangles positively oriented, total area equal to the rim polygon's, every interior edge
    shared by exactly two triangles and the border exactly the rim edges: together these rule out
    overlaps (a covering of the polygon by positive triangles with that area has degree one).
    With ``islands`` (the sizes of the counter-clockwise island polygons whose points follow the
    rim's, see :func:`advance_front`) the patch is the region between the rim and them: its area
    is the difference and its border also runs round each island, clockwise.
    """
    if len(triangles) == 0:
        return "no triangles"
    p = points
    t = triangles
    area2 = _doubled_areas(p, t)
    rim = p[:n_rim]
    starts = n_rim + np.cumsum([0] + list(islands or []))
    rings = [np.arange(a, b) for a, b in zip(starts[:-1], starts[1:], strict=True)]
    poly2 = 2.0 * (signed_area(rim) - sum(signed_area(p[ring]) for ring in rings))
    if np.any(area2 <= 0.0):
        return f"{int(np.sum(area2 <= 0.0))} triangles are inverted or degenerate"
    if abs(area2.sum() - poly2) > 1e-7 * abs(poly2):
        return "triangles overlap (their area exceeds the hole's)"
    he = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = len(p)
    key = (he[:, 0] * n + he[:, 1])[lex_order(he[:, 0], he[:, 1], n)]
    if np.any(key[1:] == key[:-1]):
        return "an edge is used twice in one direction"
    border = he[~has_opposite(he[:, 0], he[:, 1], n)]
    rim_edges = np.stack([np.arange(n_rim), (np.arange(n_rim) + 1) % n_rim], axis=1)
    for ring in rings:
        rim_edges = np.vstack([rim_edges, np.stack([successors(ring), ring], axis=1)])
    if len(border) != len(rim_edges) or not np.array_equal(
        np.sort(border[:, 0] * n + border[:, 1]), np.sort(rim_edges[:, 0] * n + rim_edges[:, 1])
    ):
        return "the patch border is not the rim"
    return ""
