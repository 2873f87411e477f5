"""Seeded generator of holed triangle meshes for the engine's fuzz suite (numpy only).

``make_case(seed)`` builds one case from its seed alone, so a failure is reproduced by its seed:

- a base surface: a UV sphere, a torus, a height-field grid (an open sheet, so its outer border
  must be left alone) or one of the sample scans in tests/data (bunny, shark, elephant, terrain);
- 1 to 5 holes punched as connected blobs of faces (a random walk over face adjacency, 1 to 80
  faces each), so holes touch, merge, pinch at a vertex (bow-ties) or leave islands;
- sometimes messier input on top: a rim vertex moved onto its neighbour (a zero-length rim edge),
  a zero-area face on the rim, a loose triangle near the hole, a non-manifold fin on a rim edge,
  faces at a rim turned over (wound against their neighbours);
- random noise (up to 20% of the mean edge length), scale (1e-4 to 1e4), rotation and offset.

The base meshes are all consistently wound and edge-manifold; the messy extras are the only
source of non-manifold or miswound input, and they are listed in ``Case.notes``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1] / "data"
SCANS = ("bunny10k_textured.obj", "mech-holes-shark.obj", "elephant.obj", "elephant-with-holes.obj", "polygon_mesh.obj")


@dataclass
class Case:
    seed: int
    base: str
    vertices: np.ndarray
    triangles: np.ndarray
    notes: list[str] = field(default_factory=list)
    options: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"seed{self.seed}_{self.base}"


# --------------------------------------------------------------------------- base surfaces
def sphere(n_lat: int, n_lon: int) -> tuple[np.ndarray, np.ndarray]:
    """A closed UV sphere of radius 1, outward-facing (counter-clockwise seen from outside)."""
    lat = np.linspace(0, np.pi, n_lat + 1)[1:-1]
    lon = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    pts = np.stack([np.sin(la) * np.cos(lo), np.sin(la) * np.sin(lo), np.cos(la)], -1).reshape(-1, 3)
    v = np.vstack([pts, [[0, 0, 1], [0, 0, -1]]])
    north, south = len(v) - 2, len(v) - 1
    i, j = np.meshgrid(np.arange(n_lat - 2), np.arange(n_lon), indexing="ij")
    i, j = i.ravel(), j.ravel()
    a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
    c, d = (i + 1) * n_lon + (j + 1) % n_lon, (i + 1) * n_lon + j
    j1 = np.arange(n_lon)
    base = (n_lat - 2) * n_lon
    f = np.concatenate([
        np.stack([a, d, c], 1), np.stack([a, c, b], 1),
        np.stack([np.full(n_lon, north), j1, (j1 + 1) % n_lon], 1),
        np.stack([np.full(n_lon, south), base + (j1 + 1) % n_lon, base + j1], 1),
    ])
    return v, f.astype(np.int64)


def torus(nu: int, nv: int, r_major: float = 1.0, r_minor: float = 0.35) -> tuple[np.ndarray, np.ndarray]:
    """A closed torus around z, outward-facing."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    w = np.linspace(0, 2 * np.pi, nv, endpoint=False)
    uu, ww = np.meshgrid(u, w, indexing="ij")
    rr = r_major + r_minor * np.cos(ww)
    v = np.stack([rr * np.cos(uu), rr * np.sin(uu), r_minor * np.sin(ww)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.ravel(), j.ravel()
    a, b = i * nv + j, ((i + 1) % nu) * nv + j
    c, d = ((i + 1) % nu) * nv + (j + 1) % nv, i * nv + (j + 1) % nv
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return v, f.astype(np.int64)


def grid(nx: int, ny: int, rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
    """An open sheet on [0, 1]^2 (facing +z) with a random smooth height (flat if ``rng`` is None)."""
    xs, ys = np.meshgrid(np.linspace(0, 1, nx + 1), np.linspace(0, 1, ny + 1), indexing="xy")
    x, y = xs.ravel(), ys.ravel()
    z = np.zeros_like(x)
    if rng is not None:
        for _ in range(int(rng.integers(0, 4))):
            cx, cy, s, h = rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.1, 0.5), rng.uniform(-0.3, 0.3)
            z += h * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (s * s))
    v = np.column_stack([x, y, z])
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    f = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return v, f.astype(np.int64)


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions and fan-triangulated faces of a Wavefront OBJ (``v`` and ``f`` lines only)."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            ids = [int(p.split("/")[0]) for p in parts[1:]]
            ids = [i - 1 if i > 0 else len(verts) + i for i in ids]
            faces += [[ids[0], ids[k], ids[k + 1]] for k in range(1, len(ids) - 1)]
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


@cache
def scan(name: str) -> tuple[np.ndarray, np.ndarray]:
    v, f = read_obj(DATA / name)
    v.setflags(write=False)
    f.setflags(write=False)
    return v, f


# --------------------------------------------------------------------------- hole punching
def face_neighbours(f: np.ndarray) -> list[list[int]]:
    """Faces sharing an edge with each face."""
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    und = np.sort(he, axis=1)
    owner = np.tile(np.arange(len(f)), 3)
    n = int(f.max()) + 1
    key = und[:, 0] * n + und[:, 1]
    order = np.argsort(key, kind="stable")
    key, owner = key[order], owner[order]
    nbrs: list[list[int]] = [[] for _ in range(len(f))]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], len(key)]
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        group = owner[s:e].tolist()
        for a in group:
            nbrs[a] += [b for b in group if b != a]
    return nbrs


def punch(f: np.ndarray, rng: np.random.Generator, n_holes: int, max_size: int) -> np.ndarray:
    """Faces with ``n_holes`` connected blobs removed (each grown by random frontier picks)."""
    nbrs = face_neighbours(f)
    removed = np.zeros(len(f), dtype=bool)
    for _ in range(n_holes):
        start = int(rng.integers(len(f)))
        size = int(rng.integers(1, max_size + 1))
        blob = {start}
        frontier = [start]
        while len(blob) < size and frontier:
            k = int(rng.integers(len(frontier)))
            cur = frontier[k]
            options = [g for g in nbrs[cur] if g not in blob]
            if not options:
                frontier.pop(k)
                continue
            g = options[int(rng.integers(len(options)))]
            blob.add(g)
            frontier.append(g)
        removed[list(blob)] = True
    if removed.all():
        removed[int(rng.integers(len(f)))] = False
    return f[~removed]


def boundary_vertices(f: np.ndarray) -> np.ndarray:
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1
    key = he[:, 0] * n + he[:, 1]
    rev = he[:, 1] * n + he[:, 0]
    return np.unique(he[~np.isin(key, rev)])


def make_messy(v: np.ndarray, f: np.ndarray, rng: np.random.Generator, notes: list[str]):
    """One or two kinds of messy input near a rim; returns new (v, f)."""
    rim = boundary_vertices(f)
    if len(rim) == 0:
        return v, f
    kinds = rng.choice(["zero_edge", "zero_area", "loose_triangle", "fin", "duplicate_vertex"],
                       size=int(rng.integers(1, 3)), replace=False)
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = len(v)
    key = he[:, 0] * n + he[:, 1]
    bhe = he[~np.isin(key, he[:, 1] * n + he[:, 0])]
    for kind in kinds.tolist():
        a, b = bhe[int(rng.integers(len(bhe)))].tolist()
        edge = float(np.linalg.norm(v[b] - v[a])) or 1.0
        if kind == "zero_edge":
            v = v.copy()
            v[b] = v[a]
        elif kind == "zero_area":
            # a sliver face glued on the rim edge (a, b) from the hole side, its apex on the edge
            v = np.vstack([v, 0.5 * (v[a] + v[b])])
            f = np.vstack([f, [[b, a, len(v) - 1]]])
        elif kind == "loose_triangle":
            offset = rng.normal(size=3) * edge
            v = np.vstack([v, v[a] + offset, v[a] + offset + [edge, 0, 0], v[a] + offset + [0, edge, 0]])
            f = np.vstack([f, [[len(v) - 3, len(v) - 2, len(v) - 1]]])
        elif kind == "fin":
            # a third face on the edge before the rim edge: a non-manifold edge next to the hole
            inner = he[(he[:, 1] == a) & (he[:, 0] != b)]
            if len(inner) == 0:
                continue
            c = int(inner[0, 0])
            apex = 0.5 * (v[a] + v[c]) + rng.normal(size=3) * edge
            v = np.vstack([v, apex])
            f = np.vstack([f, [[c, a, len(v) - 1]]])
        elif kind == "duplicate_vertex":
            # a rim vertex's faces partly moved to a copy at the same place (a split, unwelded seam)
            faces = np.flatnonzero((f == a).any(axis=1))
            if len(faces) < 2:
                continue
            v = np.vstack([v, v[a]])
            f = f.copy()
            part = faces[: len(faces) // 2]
            f[part] = np.where(f[part] == a, len(v) - 1, f[part])
        notes.append(kind)
    return v, f


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def compact(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop vertices no face uses (most of the time: loose vertices are kept in some cases)."""
    used = np.unique(f)
    remap = np.full(len(v), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


# --------------------------------------------------------------------------- cases
def make_case(seed: int, lengths: bool = False) -> Case:
    """The case of ``seed``; with ``lengths`` (the fuzz run's), one in ten asks for an absolute
    edge length."""
    rng = np.random.default_rng([seed, 20260612])
    kind = rng.choice(["sphere", "torus", "grid", "scan"], p=[0.27, 0.27, 0.26, 0.20])
    notes: list[str] = []
    if kind == "sphere":
        v, f = sphere(int(rng.integers(6, 40)), int(rng.integers(8, 60)))
        base = "sphere"
    elif kind == "torus":
        v, f = torus(int(rng.integers(8, 60)), int(rng.integers(6, 30)), 1.0, float(rng.uniform(0.15, 0.6)))
        base = "torus"
    elif kind == "grid":
        v, f = grid(int(rng.integers(4, 50)), int(rng.integers(4, 50)), rng)
        base = "grid"
    else:
        name = str(rng.choice(SCANS))
        v, f = scan(name)
        base = name.split(".")[0].split("-")[0]
    v = np.array(v, dtype=np.float64)
    f = np.array(f, dtype=np.int64)
    f = punch(f, rng, int(rng.integers(1, 6)), int(rng.choice([3, 12, 40, 80])))
    if rng.random() < 0.8:
        v, f = compact(v, f)
    else:
        notes.append("loose_vertices")
    if rng.random() < 0.25:
        v, f = make_messy(v, f, rng, notes)
    he = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    mean_edge = float(np.linalg.norm(v[he[:, 0]] - v[he[:, 1]], axis=1).mean())
    noise = float(rng.choice([0.0, 0.01, 0.05, 0.2]))
    if noise:
        v = v + rng.normal(size=v.shape) * noise * mean_edge
        notes.append(f"noise={noise}")
    scale = float(10.0 ** rng.uniform(-4, 4))
    v = (v - v.mean(axis=0)) @ random_rotation(rng).T * scale + rng.uniform(-10, 10, 3) * scale
    options: dict = {}
    if rng.random() < 0.3:
        options["fairing"] = str(rng.choice(["none", "harmonic"]))
    if rng.random() < 0.2:
        options["edge_length_scale"] = float(rng.uniform(0.6, 1.6))
    if rng.random() < 0.1:
        options["max_hole_edges"] = int(rng.integers(3, 40))
    if rng.random() < 0.1 and base in ("sphere", "torus", "elephant"):
        # only closed bases: on an open sheet the outer border's patch covers the sheet itself
        options["fill_outer_border"] = True
    if rng.random() < 0.4:
        # lattice interiors in holes of every size, so the band between lattice and rim meets
        # every kind of messy rim (by default only holes with room for 200 lattice triangles)
        options["lattice_min_triangles"] = int(rng.integers(1, 60))
    if rng.random() < 0.15:
        # the fairing most sensitive to messy rings (drawn last: the cases of earlier seeds stay
        # as they were otherwise)
        options["fairing"] = "triharmonic"
    if rng.random() < 0.1:
        # faces at a rim turned over, as a messy scan has them (drawn last too)
        rim = boundary_vertices(f)
        at_rim = np.flatnonzero(np.isin(f, rim).any(axis=1))
        if len(at_rim):
            turned = rng.choice(at_rim, size=min(len(at_rim), int(rng.integers(1, 4))), replace=False)
            f = f.copy()
            f[turned] = f[turned][:, ::-1]
            notes.append(f"turned_faces={len(turned)}")
    if lengths and (alt := np.random.default_rng([seed, 20261218])).random() < 0.1:
        # an absolute edge length, near the mesh's or well longer (from a generator of its own:
        # the cases of the tests' named seeds, made without, stay as they were)
        options["target_edge_length"] = float(mean_edge * scale * alt.uniform(0.7, 3.0))
    return Case(seed=seed, base=base, vertices=v, triangles=f, notes=notes + [f"scale={scale:.3g}"], options=options)


def cases(count: int, seed: int = 0):
    """``count`` cases with consecutive seeds from ``seed``."""
    for k in range(count):
        yield make_case(seed + k)
