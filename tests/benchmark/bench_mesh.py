"""Mesh helpers of the benchmark: reading OBJ/PLY, tracing boundary loops, cutting holes.

Deliberately independent of ``core`` so the benchmark measures the engine with its own code.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


# ----------------------------------------------------------------------------------------- reading
def read_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions and triangles of an OBJ (only ``v`` and ``f``; UV/normal indices are ignored, so
    UV seams do not split vertices). Polygons are fan-triangulated."""
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith("v "):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    faces.append([idx[0], idx[k], idx[k + 1]])
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


def read_ply(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Positions and triangles of an ASCII or binary little-endian PLY whose faces are triangles."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header") + len(b"end_header")
    while data[end : end + 1] in (b"\r", b"\n"):
        end += 1
    header = data[:end].decode("ascii", "replace").splitlines()
    fmt = ""
    elements: list[tuple[str, int, list[tuple[str, ...]]]] = []
    for line in header:
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "format":
            fmt = tok[1]
        elif tok[0] == "element":
            elements.append((tok[1], int(tok[2]), []))
        elif tok[0] == "property":
            elements[-1][2].append(tuple(tok[1:]))
    body = data[end:]
    verts = faces = None
    if fmt == "ascii":
        lines = body.decode("ascii").split("\n")
        pos = 0
        for name, count, props in elements:
            rows = lines[pos : pos + count]
            pos += count
            if name == "vertex":
                names = [p[-1] for p in props]
                arr = np.array([r.split() for r in rows], dtype=np.float64)
                verts = arr[:, [names.index("x"), names.index("y"), names.index("z")]]
            elif name == "face":
                tri = np.array([r.split()[:4] for r in rows], dtype=np.int64)
                if np.any(tri[:, 0] != 3):
                    raise ValueError("only triangle faces are supported")
                faces = tri[:, 1:4]
    elif fmt == "binary_little_endian":
        off = 0
        for name, count, props in elements:
            fields = []
            for p in props:
                if p[0] == "list":
                    fields += [(p[-1] + "_n", "<" + _PLY_TYPES[p[1]])]
                    fields += [(p[-1] + f"_{k}", "<" + _PLY_TYPES[p[2]]) for k in range(3)]
                else:
                    fields.append((p[-1], "<" + _PLY_TYPES[p[0]]))
            dt = np.dtype(fields)
            arr = np.frombuffer(body, dtype=dt, count=count, offset=off)
            off += dt.itemsize * count
            if name == "vertex":
                verts = np.stack([arr["x"], arr["y"], arr["z"]], axis=1).astype(np.float64)
            elif name == "face":
                key = [p[-1] for p in props if p[0] == "list"][0]
                if np.any(arr[key + "_n"] != 3):
                    raise ValueError("only triangle faces are supported")
                faces = np.stack([arr[f"{key}_{k}"] for k in range(3)], axis=1).astype(np.int64)
    else:
        raise ValueError(f"unsupported PLY format {fmt!r}")
    assert verts is not None and faces is not None
    return verts, faces


def read_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    return read_ply(path) if str(path).endswith(".ply") else read_obj(path)


# ----------------------------------------------------------------------------------------- topology
def compact(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop degenerate faces (repeated index) and unreferenced vertices."""
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    used = np.unique(F)
    remap = np.full(len(V), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return V[used], remap[F]


def halfedges(F: np.ndarray) -> np.ndarray:
    return np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])


def boundary_halfedges(F: np.ndarray) -> np.ndarray:
    he = halfedges(F)
    n = int(F.max()) + 1
    key = he[:, 0] * n + he[:, 1]
    rev = he[:, 1] * n + he[:, 0]
    return he[~np.isin(key, rev)]


def trace_loops(F: np.ndarray) -> tuple[list[np.ndarray], int]:
    """Simple boundary loops in the direction of the boundary half-edges, and the number of
    boundary vertices passed more than once (pinched); loops through those are left out."""
    bhe = boundary_halfedges(F)
    if len(bhe) == 0:
        return [], 0
    src, counts = np.unique(bhe[:, 0], return_counts=True)
    pinched = set(src[counts > 1].tolist())
    nxt = {int(a): int(b) for a, b in bhe.tolist() if a not in pinched}
    loops: list[np.ndarray] = []
    seen: set[int] = set()
    for start in list(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        cur = nxt[start]
        ok = True
        while cur != start:
            if cur in pinched or cur not in nxt or cur in seen:
                ok = False
                break
            loop.append(cur)
            seen.add(cur)
            cur = nxt[cur]
        if ok and len(loop) >= 3:
            loops.append(np.asarray(loop, dtype=np.int64))
    return loops, len(pinched)


def pinched_walks(F: np.ndarray, loops: list[np.ndarray]) -> list[np.ndarray]:
    """The boundary half-edges no simple loop of ``loops`` covers (those through pinched
    vertices), as simple loops: each closed walk cut where it passes a vertex again. The pieces
    share their pinched vertices."""
    bhe = boundary_halfedges(F)
    covered = {(int(a), int(b)) for lp in loops for a, b in zip(lp.tolist(), np.roll(lp, -1).tolist(), strict=True)}
    out_edges: dict[int, list[int]] = {}
    for a, b in bhe.tolist():
        if (a, b) not in covered:
            out_edges.setdefault(a, []).append(b)
    walks: list[np.ndarray] = []
    for start in sorted(out_edges):
        while out_edges[start]:
            walk, cur = [start], out_edges[start].pop()
            while cur != start and out_edges.get(cur):
                walk.append(cur)
                cur = out_edges[cur].pop()
            walks += _simple_pieces(walk)
    return walks


def _simple_pieces(walk: list[int]) -> list[np.ndarray]:
    """A closed walk cut into simple loops at the vertices it passes more than once."""
    pieces: list[np.ndarray] = []
    stack: list[int] = []
    at: dict[int, int] = {}
    for v in walk + [walk[0]]:
        if v in at:
            k = at[v]
            piece = stack[k:]
            for u in piece:
                del at[u]
            del stack[k:]
            if len(piece) >= 3:
                pieces.append(np.asarray(piece, dtype=np.int64))
        at[v] = len(stack)
        stack.append(v)
    return pieces


def loop_length(V: np.ndarray, loop: np.ndarray) -> float:
    p = V[loop]
    return float(np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1).sum())


def remove_faces_clean(V: np.ndarray, F: np.ndarray, remove: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove faces (boolean mask), then keep removing the faces around pinched boundary vertices
    and faces hanging by one vertex until every boundary loop is simple."""
    keep = ~remove
    for _ in range(50):
        Fk = F[keep]
        bhe = boundary_halfedges(Fk)
        src, counts = np.unique(bhe[:, 0], return_counts=True)
        bad = src[counts > 1]
        if len(bad) == 0:
            break
        keep &= ~np.isin(F, bad).any(axis=1)
    # keep only the largest edge-connected component
    Fk = F[keep]
    comp = _face_components(Fk)
    big = np.bincount(comp).argmax()
    return compact(V, Fk[comp == big])


def _face_components(F: np.ndarray) -> np.ndarray:
    """Label faces by edge-connected component (union-find over shared undirected edges)."""
    m = len(F)
    parent = np.arange(m)

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    he = halfedges(F)
    und = np.sort(he, axis=1)
    n = int(F.max()) + 1
    key = und[:, 0] * n + und[:, 1]
    face = np.tile(np.arange(m), 3)
    order = np.argsort(key, kind="stable")
    ks, fs = key[order], face[order]
    same = np.nonzero(ks[1:] == ks[:-1])[0]
    for i in same.tolist():
        a, b = find(int(fs[i])), find(int(fs[i + 1]))
        if a != b:
            parent[a] = b
    return np.array([find(i) for i in range(m)])


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    he = halfedges(F)
    return float(np.linalg.norm(V[he[:, 0]] - V[he[:, 1]], axis=1).mean())
