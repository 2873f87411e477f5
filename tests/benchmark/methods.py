"""The hole fillers compared, each behind one function with the same contract.

``fill(method, V, F, loops, default_policy) -> dict`` with

- ``V_out``, ``F_out``: the whole mesh after the fill, as the method returns it;
- ``seconds``: wall time of the hole-filling calls only (mesh conversion excluded);
- ``error``: empty, or why the method did not run;
- ``notes``: method-specific remarks (e.g. CGAL's fairing flag per hole);
- ``welds`` (EAFM only): ``[merge, keep]`` pairs of coincident input vertices the patches join,
  merged by the measures as the add-on and the batch runner merge them.

Each method family runs in its own worker process (see run.py): bpy, PyMeshLab and CGAL bundle
libraries that clash when loaded into one process, a crash or hang of one peer must not stop the
run, and a per-call time limit needs a process that can be killed.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from typing import Any

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: method name -> (family, label for tables)
METHODS: dict[str, tuple[str, str]] = {
    "eafm": ("eafm", "EAFM (all corrections)"),
    "eafm-front": ("eafm", "EAFM, front only (no lattice interior)"),
    "eafm-c2": ("eafm", "EAFM, tri-harmonic fairing (C2)"),
    "afm": ("eafm", "plain AFM"),
    "afm+c1": ("eafm", "AFM + C1 threshold circle"),
    "afm+c2": ("eafm", "AFM + C2 overlap check"),
    "afm+c3": ("eafm", "AFM + C3 boundary guard"),
    "blender": ("blender", "Blender Fill Holes + Triangulate (beauty)"),
    "meshlab": ("meshlab", "PyMeshLab close holes"),
    "meshlab+refine": ("meshlab", "PyMeshLab close holes + refine"),
    "cgal": ("cgal", "CGAL refine + fair (C1)"),
    "cgal-c2": ("cgal", "CGAL refine + fair (C2)"),
}
EAFM_VARIANTS = ("eafm", "eafm-front", "eafm-c2", "afm", "afm+c1", "afm+c2", "afm+c3")


def _rim_edges(loops: list[np.ndarray]) -> set[tuple[int, int]]:
    out: set[tuple[int, int]] = set()
    for lp in loops:
        for a, b in zip(lp.tolist(), np.roll(lp, -1).tolist(), strict=True):
            out.add((min(a, b), max(a, b)))
    return out


# ------------------------------------------------------------------------------------------- EAFM
def _eafm_options(method: str) -> Any:
    import core

    if method == "eafm":
        return core.FillOptions()
    if method == "eafm-front":
        return core.FillOptions(interior="front")
    if method == "eafm-c2":
        return core.FillOptions(fairing="triharmonic")
    # The baseline and the single corrections must be measurable even where they overlap.
    base = core.FillOptions.plain_afm(reject_invalid_patches=False)
    from dataclasses import replace

    if method == "afm":
        return base
    if method == "afm+c1":
        return replace(base, threshold_circle=core.ThresholdCircle(enabled=True))
    if method == "afm+c2":
        return replace(base, overlap_check=core.OverlapCheck(enabled=True))
    if method == "afm+c3":
        return replace(base, boundary_guard=core.BoundaryGuard(enabled=True))
    raise KeyError(method)


def fill_eafm(method: str, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], default_policy: bool) -> dict:
    if REPO not in sys.path:
        sys.path.insert(0, REPO)
    import core

    opts = _eafm_options(method)
    t0 = time.perf_counter()
    res = core.fill_holes(V, F, loops=None if default_policy else [np.asarray(lp) for lp in loops], options=opts)
    seconds = time.perf_counter() - t0
    statuses: dict[str, int] = {}
    corrections: dict[str, int] = {}
    reasons: list[str] = []
    for h in res.holes:
        statuses[h.status] = statuses.get(h.status, 0) + 1
        for k, v in (h.corrections or {}).items():
            corrections[k] = corrections.get(k, 0) + int(v)
        if h.status != "filled" and h.reason and len(reasons) < 5:
            reasons.append(f"{h.status}: {h.reason} ({h.boundary_edges} edges)")
    return {
        "V_out": np.vstack([V, np.asarray(res.vertices, dtype=np.float64).reshape(-1, 3)]),
        "F_out": np.vstack([F, np.asarray(res.triangles, dtype=np.int64).reshape(-1, 3)]),
        "welds": res.welds,  # pinched vertex pairs to merge, as the add-on and the batch runner do
        "seconds": seconds,
        "error": "",
        "notes": {"statuses": statuses, "corrections": corrections, "reasons": reasons},
    }


# ---------------------------------------------------------------------------------------- Blender
def fill_blender(method: str, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], default_policy: bool) -> dict:
    import bmesh
    import bpy

    me = bpy.data.meshes.new("bench")
    me.from_pydata(V.tolist(), [], F.tolist())
    me.update()
    bm = bmesh.new()
    bm.from_mesh(me)
    bpy.data.meshes.remove(me)
    bm.verts.ensure_lookup_table()
    want = _rim_edges(loops)
    edges = [e for e in bm.edges if (min(e.verts[0].index, e.verts[1].index), max(e.verts[0].index, e.verts[1].index)) in want]
    t0 = time.perf_counter()
    ret = bmesh.ops.holes_fill(bm, edges=edges, sides=0)
    bmesh.ops.triangulate(bm, faces=ret["faces"], quad_method="BEAUTY", ngon_method="BEAUTY")
    seconds = time.perf_counter() - t0
    bm.verts.index_update()
    V_out = np.array([v.co[:] for v in bm.verts], dtype=np.float64)
    F_out = np.array([[v.index for v in f.verts] for f in bm.faces], dtype=np.int64)
    bm.free()
    return {"V_out": V_out, "F_out": F_out, "seconds": seconds, "error": "", "notes": {}}


# --------------------------------------------------------------------------------------- PyMeshLab
def fill_meshlab(method: str, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], default_policy: bool) -> dict:
    import pymeshlab

    want = _rim_edges(loops)
    und = np.sort(np.stack([F, np.roll(F, -1, axis=1)], axis=2), axis=2)  # (m, 3, 2)
    n = len(V)
    keys = und[..., 0] * n + und[..., 1]
    wkeys = np.array([a * n + b for a, b in want], dtype=np.int64)
    q = np.isin(keys, wkeys).any(axis=1).astype(np.float64)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=V, face_matrix=F.astype(np.int32), f_scalar_array=q))
    ms.compute_selection_by_condition_per_face(condselect="fq > 0.5")
    L = float(np.mean([np.linalg.norm(V[lp] - V[np.roll(lp, -1)], axis=1).mean() for lp in loops]))
    kwargs: dict[str, Any] = {
        "maxholesize": int(max(len(lp) for lp in loops)) + 1,
        "selected": True,
        "newfaceselected": True,  # the refinement works on the selected new faces
        "selfintersection": True,
        "refinehole": method == "meshlab+refine",
    }
    if method == "meshlab+refine":
        kwargs["refineholeedgelen"] = pymeshlab.PureValue(L)
    t0 = time.perf_counter()
    ms.meshing_close_holes(**kwargs)
    seconds = time.perf_counter() - t0
    m = ms.current_mesh()
    return {
        "V_out": np.asarray(m.vertex_matrix(), dtype=np.float64),
        "F_out": np.asarray(m.face_matrix(), dtype=np.int64),
        "seconds": seconds,
        "error": "",
        "notes": {},
    }


# -------------------------------------------------------------------------------------------- CGAL
def _write_off(path: str, V: np.ndarray, F: np.ndarray) -> None:
    with open(path, "w") as fh:
        fh.write(f"OFF\n{len(V)} {len(F)} 0\n")
        np.savetxt(fh, V, fmt="%.17g")
        np.savetxt(fh, np.hstack([np.full((len(F), 1), 3), F]), fmt="%d")


def polyhedron_arrays(P: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A CGAL polyhedron whose vertices have ids 0..n-1 as arrays: positions ``(n, 3)`` and
    triangles (its facets, fanned)."""
    V = np.zeros((n, 3))
    for v in P.vertices():
        p = v.point()
        V[v.id()] = (p.x(), p.y(), p.z())
    F = []
    for f in P.facets():
        h0 = f.halfedge()
        h = h0
        ids = []
        while True:
            ids.append(h.vertex().id())
            h = h.next()
            if h == h0 or len(ids) > 64:
                break
        for k in range(1, len(ids) - 1):
            F.append([ids[0], ids[k], ids[k + 1]])
    return V, np.asarray(F, dtype=np.int64).reshape(-1, 3)


def fill_cgal(method: str, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], default_policy: bool) -> dict:
    from CGAL import CGAL_Polygon_mesh_processing as pmp
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "in.off")
        _write_off(path, V, F)
        P = Polyhedron_3(path)
    if P.size_of_vertices() != len(V) or P.size_of_facets() != len(F):
        return {"V_out": V, "F_out": F, "seconds": 0.0, "error": "CGAL could not read the mesh (not a valid polyhedral surface)", "notes": {}}
    for i, v in enumerate(P.vertices()):
        v.set_id(i)
    border: dict[tuple[int, int], Any] = {}
    for h in P.halfedges():
        if h.is_border():
            a, b = h.opposite().vertex().id(), h.vertex().id()
            border[(min(a, b), max(a, b))] = h
    continuity = 2 if method == "cgal-c2" else 1
    seconds = 0.0
    fair_ok = 0
    failed = 0
    next_id = len(V)
    for lp in loops:
        a, b = int(lp[0]), int(lp[1])
        h = border.get((min(a, b), max(a, b)))
        if h is None or not h.is_border():
            failed += 1
            continue
        facets: list[Any] = []
        verts: list[Any] = []
        t0 = time.perf_counter()
        pmp.triangulate_refine_and_fair_hole(P, h, facets, verts, 1.41421356237, continuity)  # density √2
        seconds += time.perf_counter() - t0
        # The bindings return None (the fairing flag is not exposed): count the holes patched.
        fair_ok += int(len(facets) > 0)
        for v in verts:
            v.set_id(next_id)
            next_id += 1
    V_out, F_out = polyhedron_arrays(P, next_id)
    return {
        "V_out": V_out,
        "F_out": F_out,
        "seconds": seconds,
        "error": "",
        "notes": {"holes_patched": fair_ok, "not_found": failed},
    }


FILLERS = {"eafm": fill_eafm, "blender": fill_blender, "meshlab": fill_meshlab, "cgal": fill_cgal}


def fill(method: str, V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], default_policy: bool = False) -> dict:
    family = METHODS[method][0]
    return FILLERS[family](method, V, F, loops, default_policy)


def worker_main(conn: Any, family: str) -> None:
    """Loop of a worker process: receive (method, V, F, loops, default_policy), send the result."""
    if family == "blender":
        import bpy  # noqa: F401  (load first: its libraries clash with the others')
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        method, V, F, loops, default_policy = msg
        try:
            out = fill(method, V, F, loops, default_policy)
        except Exception as exc:  # a peer's failure is a measured result, not a crash of the run
            import traceback

            out = {"V_out": V, "F_out": F, "seconds": 0.0, "error": f"{type(exc).__name__}: {exc}",
                   "notes": {"traceback": traceback.format_exc()[-2000:]}}
        conn.send(out)
