"""Where EAFM's and CGAL's deviation from the true surface differ: in the fairing, or in the patch?

Both tools fair a patch with a bi-harmonic (C1) system of cotangent weights, the old vertices
fixed. This script swaps the two halves on the benchmark's ground-truth cases: each tool's fairing
applied to the other's unfaired patch. If the two fairings agree on a patch, any difference in the
benchmark's deviation comes from the patch the system is solved on (its connectivity and where its
vertices start, i.e. the discretisation), not from the fairing.

    .venv-bench/bin/python tests/benchmark/cross_fairing.py                      # all 24 cases
    .venv-bench/bin/python tests/benchmark/cross_fairing.py "F3 scattered ordinary"

Per case, the RMS deviation over the mean rim edge length (the benchmark's measure) of:

- ``eafm``: ``core.fill_holes`` with the defaults;
- ``eafm patch, core fair`` / ``eafm patch, cgal fair``: EAFM's patch with ``fairing="none"``
  (the lifted front, flipped and relaxed), then faired by ``core.fairing.fair`` (bi-harmonic,
  cotangent) or by CGAL's ``fair`` (continuity 1);
- ``cgal patch, core fair`` / ``cgal``: CGAL's ``triangulate_and_refine_hole`` (density √2),
  then faired by ``core.fairing.fair``, or CGAL's ``triangulate_refine_and_fair_hole``.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
for p in (HERE.parents[1], HERE):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import measures  # noqa: E402
from cases import Case, elephant_case, franke_cases, scaling_case, sphere_case  # noqa: E402
from methods import _write_off, polyhedron_arrays  # noqa: E402

import core  # noqa: E402


def _polyhedron(V: np.ndarray, F: np.ndarray):
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "in.off")
        _write_off(path, V, F)
        P = Polyhedron_3(path)
    for i, v in enumerate(P.vertices()):
        v.set_id(i)
    return P


def cgal_patch(V: np.ndarray, F: np.ndarray, loops: list[np.ndarray], fair: bool) -> tuple[np.ndarray, np.ndarray]:
    """CGAL's patches of ``loops``, refined (density √2) and, with ``fair``, faired (C1)."""
    from CGAL import CGAL_Polygon_mesh_processing as pmp

    P = _polyhedron(V, F)
    border = {}
    for h in P.halfedges():
        if h.is_border():
            a, b = h.opposite().vertex().id(), h.vertex().id()
            border[(min(a, b), max(a, b))] = h
    n = len(V)
    for lp in loops:
        a, b = int(lp[0]), int(lp[1])
        facets: list = []
        verts: list = []
        if fair:
            pmp.triangulate_refine_and_fair_hole(P, border[(min(a, b), max(a, b))], facets, verts, 1.41421356237, 1)
        else:
            pmp.triangulate_and_refine_hole(P, border[(min(a, b), max(a, b))], facets, verts, 1.41421356237)
        for v in verts:
            v.set_id(n)
            n += 1
    return polyhedron_arrays(P, n)


def cgal_fair(V: np.ndarray, F: np.ndarray, free: np.ndarray) -> np.ndarray:
    """``V`` with the ``free`` vertices faired by CGAL's ``fair`` (continuity 1)."""
    from CGAL import CGAL_Polygon_mesh_processing as pmp

    P = _polyhedron(V, F)
    vs = list(P.vertices())
    pmp.fair(P, [vs[i] for i in np.flatnonzero(free)], 1)
    return polyhedron_arrays(P, len(V))[0]


def deviation(c: Case, V: np.ndarray, F: np.ndarray) -> float:
    """The benchmark's RMS deviation of the faces of ``F`` that ``c`` does not have, over the mean
    rim edge length."""
    old = measures.face_keys(c.F, len(V))
    new = F[~np.isin(measures.face_keys(F, len(V)), old)]
    rim = float(np.mean(np.concatenate([np.linalg.norm(c.V[lp] - c.V[np.roll(lp, -1)], axis=1) for lp in c.loops])))
    return measures.deviation(c.truth, V, new)[0] / rim


def main(names: list[str]) -> None:
    cases = franke_cases(False) + [sphere_case(), elephant_case()] + [scaling_case(e) for e in (20, 50, 100, 200)]
    columns = ["eafm", "eafm patch, core fair", "eafm patch, cgal fair", "cgal patch, core fair", "cgal"]
    print(f"{'case':34s}" + "".join(f"{k:>24s}" for k in columns))
    for c in cases:
        if names and c.name not in names:
            continue
        loops = [np.asarray(lp) for lp in c.loops]
        row = {}
        r = core.fill_holes(c.V, c.F, loops=loops)
        row["eafm"] = deviation(c, np.vstack([c.V, r.vertices]), np.vstack([c.F, r.triangles]))
        r = core.fill_holes(c.V, c.F, loops=loops, options=core.FillOptions(fairing="none"))
        V, F = np.vstack([c.V, r.vertices]), np.vstack([c.F, r.triangles])
        free = np.arange(len(V)) >= len(c.V)
        row["eafm patch, core fair"] = deviation(c, core.fairing.fair(V, F, free, "biharmonic", "cotangent"), F)
        row["eafm patch, cgal fair"] = deviation(c, cgal_fair(V, F, free), F)
        V, F = cgal_patch(c.V, c.F, loops, fair=False)
        free = np.arange(len(V)) >= len(c.V)
        row["cgal patch, core fair"] = deviation(c, core.fairing.fair(V, F, free, "biharmonic", "cotangent"), F)
        row["cgal"] = deviation(c, *cgal_patch(c.V, c.F, loops, fair=True))
        print(f"{c.name:34s}" + "".join(f"{row[k]:24.4f}" for k in columns), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
