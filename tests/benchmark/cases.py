"""The benchmark's cases: the thesis's Franke sheets with its three kinds of holes, ground-truth
meshes and surfaces (a sphere, a cylinder), real scans and the scaling series. Every case is built in memory from the files in
tests/data/ and tests/benchmark/data/, deterministically (fixed seeds)."""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import bench_mesh as bm
import measures
import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
TESTDATA = HERE.parent / "data"

# the engine tests' synthetic meshes (tests/core/meshes.py), under a name of their own
_spec = importlib.util.spec_from_file_location("eafm_test_meshes", HERE.parent / "core" / "meshes.py")
assert _spec is not None and _spec.loader is not None
test_meshes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(test_meshes)


# ---------------------------------------------------------------------------- Franke's functions
def franke(k: int) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    def f1(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
                + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
                + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
                - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2))

    def f2(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (np.tanh(9 * y - 9 * x) + 1) / 9

    def f3(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return (1.25 + np.cos(5.4 * y)) / (6 + 6 * (3 * x - 1) ** 2)

    return {1: f1, 2: f2, 3: f3}[k]


@dataclass
class Case:
    name: str
    group: str  # franke | truth-mesh | sphere | scan | scaling
    kind: str  # ordinary | non-convex | near-boundary | mixed | real
    V: np.ndarray
    F: np.ndarray
    loops: list[np.ndarray]  # the holes every method is asked to fill
    border: list[np.ndarray] = field(default_factory=list)  # loops that must stay open
    truth: Callable[[np.ndarray], np.ndarray] | None = None  # distance of points to the true surface
    default_policy: bool = False  # EAFM chooses the loops itself (scans with an outer border)
    note: str = ""

    @property
    def boundary_edges(self) -> int:
        return int(sum(len(lp) for lp in self.loops))


def _delaunay(xy: np.ndarray) -> np.ndarray:
    import matplotlib.tri as mtri

    T = mtri.Triangulation(xy[:, 0], xy[:, 1]).triangles.astype(np.int64)
    p = xy[T]
    area = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0])
    T[area < 0] = T[area < 0][:, [0, 2, 1]]
    return T[np.abs(area) > 1e-14]


def _jittered_grid(n: int, rng: np.random.Generator) -> np.ndarray:
    u = np.linspace(0.0, 1.0, n)
    x, y = np.meshgrid(u, u)
    xy = np.stack([x.ravel(), y.ravel()], axis=1)
    h = 1.0 / (n - 1)
    inner = (xy > 1e-9).all(axis=1) & (xy < 1 - 1e-9).all(axis=1)
    xy[inner] += rng.uniform(-0.3 * h, 0.3 * h, size=(int(inner.sum()), 2))
    return xy


def _densified_scattered(csv: Path, rounds: int, rng: np.random.Generator) -> np.ndarray:
    """A classical scattered node set, densified by adding jittered Delaunay edge midpoints."""
    xy = np.loadtxt(csv, delimiter=",", skiprows=1)[:, :2]
    for _ in range(rounds):
        T = _delaunay(xy)
        e = np.unique(np.sort(bm.halfedges(T), axis=1), axis=0)
        mid = 0.5 * (xy[e[:, 0]] + xy[e[:, 1]])
        length = np.linalg.norm(xy[e[:, 0]] - xy[e[:, 1]], axis=1)
        mid += rng.uniform(-0.1, 0.1, size=mid.shape) * length[:, None]
        xy = np.vstack([xy, mid])
    return xy


def _holes_in_sheet(xy: np.ndarray, fk: int, regions: list[Callable[[np.ndarray], np.ndarray]]) -> tuple:
    f = franke(fk)
    T = _delaunay(xy)
    V = np.column_stack([xy, f(xy[:, 0], xy[:, 1])])
    cen = xy[T].mean(axis=1)
    remove = np.zeros(len(T), dtype=bool)
    for reg in regions:
        remove |= reg(cen)
    V, F = bm.remove_faces_clean(V, T, remove)
    loops, _ = bm.trace_loops(F)
    lengths = [bm.loop_length(V, lp) for lp in loops]
    outer = int(np.argmax(lengths))
    border = [loops[outer]]
    holes = [lp for i, lp in enumerate(loops) if i != outer]

    def truth(p: np.ndarray) -> np.ndarray:
        return np.abs(p[:, 2] - f(p[:, 0], p[:, 1]))

    return V, F, holes, border, truth


def _ellipse(cx: float, cy: float, a: float, b: float, rot: float) -> Callable[[np.ndarray], np.ndarray]:
    c, s = np.cos(rot), np.sin(rot)

    def inside(p: np.ndarray) -> np.ndarray:
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        u, v = c * dx + s * dy, -s * dx + c * dy
        return (u / a) ** 2 + (v / b) ** 2 < 1.0

    return inside


def _star(cx: float, cy: float, r: float, depth: float, spikes: int, rot: float = 0.0) -> Callable:
    def inside(p: np.ndarray) -> np.ndarray:
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        th = np.arctan2(dy, dx) - rot
        return np.hypot(dx, dy) < r * (1 + depth * np.cos(spikes * th))

    return inside


def _comb(x0: float, y0: float, w: float, h: float, teeth: int, tooth_w: float, tooth_h: float) -> Callable:
    """A bar with teeth: a strongly non-convex (comb-like) rim."""

    def inside(p: np.ndarray) -> np.ndarray:
        x, y = p[:, 0], p[:, 1]
        bar = (x > x0) & (x < x0 + w) & (y > y0) & (y < y0 + h)
        pitch = w / teeth
        k = np.floor((x - x0) / pitch)
        local = (x - x0) - k * pitch
        tooth = (k >= 0) & (k < teeth) & (local < tooth_w) & (y >= y0 + h) & (y < y0 + h + tooth_h)
        return bar | tooth

    return inside


def _rect(cx: float, cy: float, length: float, width: float, rot: float) -> Callable:
    c, s = np.cos(rot), np.sin(rot)

    def inside(p: np.ndarray) -> np.ndarray:
        dx, dy = p[:, 0] - cx, p[:, 1] - cy
        u, v = c * dx + s * dy, -s * dx + c * dy
        return (np.abs(u) < length / 2) & (np.abs(v) < width / 2)

    return inside


def franke_cases(quick: bool) -> list[Case]:
    out: list[Case] = []
    funcs = (1, 2, 3)
    samplings = ("grid", "scattered") if not quick else ("grid",)
    for fk in funcs:
        for sampling in samplings:
            rng = np.random.default_rng(100 + fk)
            if sampling == "grid":
                xy = _jittered_grid(61, rng)
            else:
                xy = _densified_scattered(DATA / "toms792_set1_franke100.csv", 3, rng)
            h = float(np.sqrt(1.0 / len(xy)))
            kinds = {
                "ordinary": [_ellipse(0.45, 0.55, 0.2, 0.13, 0.35)],
                "non-convex": [_star(0.32, 0.62, 0.13, 0.55, 5, 0.2), _comb(0.50, 0.15, 0.36, 0.08, 4, 0.04, 0.16)],
                # a narrow slot, and a hole that leaves about two rows of triangles to the border
                "near-boundary": [_rect(0.42, 0.42, 0.55, 2.6 * h, 0.5),
                                  _ellipse(0.62, 1.0 - 2.2 * h - 0.07, 0.18, 0.07, 0.0)],
            }
            for kind, regions in kinds.items():
                V, F, holes, border, truth = _holes_in_sheet(xy, fk, regions)
                out.append(Case(f"F{fk} {sampling} {kind}", "franke", kind, V, F, holes, border, truth,
                                note=f"{len(V)} vertices"))
    return out


# -------------------------------------------------------------------------------------- the sphere
def icosphere(level: int) -> tuple[np.ndarray, np.ndarray]:
    t = (1 + 5**0.5) / 2
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
                  [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=np.float64)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
                  [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
                  [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    for _ in range(level):
        e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
        ue, inv = np.unique(e, axis=0, return_inverse=True)
        inv = inv.ravel()
        mid = V[ue[:, 0]] + V[ue[:, 1]]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        m = len(F)
        a, b, c = F[:, 0], F[:, 1], F[:, 2]
        ab, bc, ca = inv[:m] + len(V), inv[m : 2 * m] + len(V), inv[2 * m :] + len(V)
        V = np.vstack([V, mid])
        F = np.concatenate([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1), np.stack([c, ca, bc], 1),
                            np.stack([ab, bc, ca], 1)])
    return V, F


def sphere_case() -> Case:
    V, F = icosphere(5)
    rng = np.random.default_rng(7)
    # rotate so that the icosahedron's symmetry does not line up with the holes
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V = V @ q.T
    cen = V[F].mean(axis=1)
    cen /= np.linalg.norm(cen, axis=1, keepdims=True)
    cap = cen[:, 2] > np.cos(np.radians(32))  # an ordinary round cap
    # a star-shaped (non-convex) hole around -x
    th = np.arctan2(cen[:, 2], cen[:, 1])
    ang = np.degrees(np.arccos(np.clip(-cen[:, 0], -1, 1)))
    star = ang < 22 * (1 + 0.5 * np.cos(5 * th))
    V, F = bm.remove_faces_clean(V, F, cap | star)
    loops, _ = bm.trace_loops(F)

    def truth(p: np.ndarray) -> np.ndarray:
        return np.abs(np.linalg.norm(p, axis=1) - 1.0)

    return Case("sphere: cap + star", "sphere", "mixed", V, F, loops, [], truth, note=f"{len(V)} vertices")


# ------------------------------------------------------------------------------------ the cylinder
def cylinder_cases() -> list[Case]:
    """Holes in the side of a capped cylinder (a sleeve: an arm, a leg, a pipe), each the faces
    within a distance of a point on the side, so that the hole wraps 120°, 160° and 210° round
    the axis. Truth: the distance from the axis is 1."""
    out = []
    rng = np.random.default_rng(5)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # (no axis of the mesh along a coordinate axis)
    for reach, wrap in ((1.0, 120), (1.3, 160), (1.6, 210)):
        V, F = test_meshes.capped_cylinder(64, 48)
        cen = V[F].mean(axis=1)
        V, F = bm.remove_faces_clean(V, F, np.linalg.norm(cen - [1.0, 0.0, 2.0], axis=1) < reach)
        loops, _ = bm.trace_loops(F)
        V = V @ q.T

        def truth(p: np.ndarray) -> np.ndarray:
            axial = p @ q[:, 2]  # (q maps the old z axis onto q[:, 2])
            return np.abs(np.linalg.norm(p - axial[:, None] * q[:, 2][None, :], axis=1) - 1.0)

        out.append(Case(f"cylinder: {wrap}° hole", "cylinder", "ordinary", V, F, loops, [], truth,
                        note=f"{len(V)} vertices"))
    return out


# ------------------------------------------------------------------------------------ ground truth
def elephant_case() -> Case:
    V, F = bm.read_obj(TESTDATA / "elephant-with-holes.obj")
    Vg, Fg = bm.read_obj(TESTDATA / "elephant.obj")
    loops, pinched = bm.trace_loops(F)

    def truth(p: np.ndarray) -> np.ndarray:
        return measures.point_triangle_distance(p, Vg, Fg)

    # EAFM traces the loops itself, as the add-on and the batch runner do: at the pinched
    # vertices it continues each loop so that the pieces are simple (the benchmark's own tracer
    # does not), which is how a user meets it; the holes are still counted by these loops
    return Case("elephant-with-holes vs elephant", "truth-mesh", "real", V, F, loops, [], truth,
                default_policy=True, note=f"{len(loops)} holes, {pinched} pinched vertices")


# -------------------------------------------------------------------------------------------- scans
def _vertex_parts(F: np.ndarray, n: int) -> np.ndarray:
    """A label per vertex, shared by the vertices of one edge-connected part."""
    parent = np.arange(n)

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    for a, b, c in F.tolist():
        ra, rb, rc = root(a), root(b), root(c)
        parent[rb] = ra
        parent[root(rc)] = ra
    return np.array([root(i) for i in range(n)])

def scan_cases(quick: bool) -> list[Case]:
    specs = [
        ("bunny10k (PyMeshLab sample)", TESTDATA / "bunny10k_textured.obj", False),
        ("shark (CGAL example)", TESTDATA / "mech-holes-shark.obj", False),
        ("terrain (outer border stays open)", TESTDATA / "polygon_mesh.obj", True),
        ("face range scan (outer border stays open)", DATA / "face000.ply", True),
    ]
    if not quick:
        specs.insert(1, ("Stanford bunny bun_zipper", DATA / "bun_zipper.ply", False))
    out = []
    for name, path, has_border in specs:
        V, F = bm.read_mesh(path)
        V, F = bm.compact(V, F)
        loops, pinched = bm.trace_loops(F)
        border: list[np.ndarray] = []
        if has_border:
            # each connected part of a sheet has one outer border, its longest loop: the
            # sheet's own and those of the small islands a range scan leaves (capping an
            # island is no fix of a hole). The loops through pinched vertices are no case holes,
            # but they compete for the longest all the same: else the longest hole of a part
            # whose border is pinched would be taken for its border
            part = _vertex_parts(F, len(V))
            walks = bm.pinched_walks(F, loops)
            candidates = loops + walks
            longest: dict[int, int] = {}
            for k, lp in enumerate(candidates):
                p = int(part[lp[0]])
                if p not in longest or bm.loop_length(V, lp) > bm.loop_length(V, candidates[longest[p]]):
                    longest[p] = k
            border = [candidates[k] for k in sorted(longest.values())]
            loops = [lp for k, lp in enumerate(loops) if k not in longest.values()]
        note = f"{len(V)} vertices, {len(loops)} holes, {len(border)} outer borders left open" + (f", {pinched} pinched rim vertices (their loops left out)" if pinched else "")
        out.append(Case(name, "scan", "real", V, F, loops, border, None, default_policy=has_border, note=note))
    return out


# ------------------------------------------------------------------------------------------ scaling
def scaling_case(edges: int, seed: int = 11) -> Case:
    """The same wobbly hole on Franke's F1, meshed so that its rim has about ``edges`` edges.

    Rim points lie on the curve at the spacing h; outside it a jittered grid of spacing h fills a
    band of 8 h, Delaunay-triangulated; triangles inside the curve are the hole."""
    rng = np.random.default_rng(seed)
    cx, cy, R = 0.5, 0.5, 0.3

    def rho(th: np.ndarray) -> np.ndarray:
        return R * (1 + 0.18 * np.sin(3 * th) + 0.06 * np.cos(7 * th))

    th = np.linspace(0, 2 * np.pi, 20001)[:-1]
    curve = np.column_stack([cx + rho(th) * np.cos(th), cy + rho(th) * np.sin(th)])
    seg = np.linalg.norm(np.diff(np.vstack([curve, curve[:1]]), axis=0), axis=1)
    perim = seg.sum()
    h = perim / edges
    s = np.concatenate([[0], np.cumsum(seg)])[:-1]
    rim_t = np.interp(np.arange(edges) * h, s, th)
    rim = np.column_stack([cx + rho(rim_t) * np.cos(rim_t), cy + rho(rim_t) * np.sin(rim_t)])
    band = 8 * h
    lo = curve.min(axis=0) - band - h
    hi = curve.max(axis=0) + band + h
    gx = np.arange(lo[0], hi[0], h)
    gy = np.arange(lo[1], hi[1], h * np.sqrt(3) / 2)
    X, Y = np.meshgrid(gx, gy)
    X = X + (np.arange(len(gy))[:, None] % 2) * h / 2
    pts = np.column_stack([X.ravel(), Y.ravel()])
    pts += rng.uniform(-0.15 * h, 0.15 * h, size=pts.shape)
    d = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)
    pth = np.arctan2(pts[:, 1] - cy, pts[:, 0] - cx)
    r_curve = rho(pth)
    keep = (d > r_curve + 0.6 * h) & (d < r_curve + band)
    xy = np.vstack([rim, pts[keep]])
    T = _delaunay(xy)
    cen = xy[T].mean(axis=1)
    cd = np.hypot(cen[:, 0] - cx, cen[:, 1] - cy)
    cth = np.arctan2(cen[:, 1] - cy, cen[:, 0] - cx)
    inside = cd < rho(cth)
    # also drop the slivers Delaunay puts across the concave outer band border
    outside = cd > rho(cth) + band - 0.5 * h
    f = franke(1)
    V = np.column_stack([xy, f(xy[:, 0], xy[:, 1])])
    V, F = bm.remove_faces_clean(V, T, inside | outside)
    loops, _ = bm.trace_loops(F)
    lengths = [bm.loop_length(V, lp) for lp in loops]
    # the hole is the loop whose centroid is nearest the centre with the smaller length
    hole = loops[int(np.argmin(lengths))]
    border = [lp for lp in loops if lp is not hole]

    def truth(p: np.ndarray) -> np.ndarray:
        return np.abs(p[:, 2] - f(p[:, 0], p[:, 1]))

    return Case(f"scaling {len(hole)} edges", "scaling", "ordinary", V, F, [hole], border, truth,
                note=f"{len(V)} vertices")


def all_cases(quick: bool, groups: set[str] | None = None) -> list[Case]:
    out: list[Case] = []
    want = groups or {"franke", "sphere", "cylinder", "truth-mesh", "scan", "scaling"}
    if "franke" in want:
        out += franke_cases(quick)
    if "sphere" in want:
        out.append(sphere_case())
    if "cylinder" in want:
        out += cylinder_cases()
    if "truth-mesh" in want:
        out.append(elephant_case())
    if "scan" in want:
        out += scan_cases(quick)
    if "scaling" in want:
        sizes = (20, 50, 100, 200, 500) if quick else (20, 50, 100, 200, 500, 1000, 2000)
        out += [scaling_case(e) for e in sizes]
    return out
