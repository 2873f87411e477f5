"""Fast smoke test of the benchmark's own measuring code (no peers, no matplotlib needed)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_mesh as bm  # noqa: E402
import measures  # noqa: E402


def grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    u = np.linspace(0, 1, n)
    x, y = np.meshgrid(u, u)
    V = np.column_stack([x.ravel(), y.ravel(), 0.1 * np.sin(3 * x.ravel()) * np.cos(2 * y.ravel())])
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    F = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return V, F


def test_measures_on_a_hand_filled_hole() -> None:
    V, F = grid(12)
    cen = V[F].mean(axis=1)
    remove = (np.abs(cen[:, 0] - 0.5) < 0.2) & (np.abs(cen[:, 1] - 0.5) < 0.2)
    Vh, Fh = bm.remove_faces_clean(V, F, remove)
    loops, pinched = bm.trace_loops(Fh)
    assert pinched == 0 and len(loops) == 2
    hole = min(loops, key=len)
    border = [lp for lp in loops if lp is not hole]
    # a fan around a new centre vertex closes the hole with the right winding
    centre = Vh[hole].mean(axis=0)
    k = len(Vh)
    fan = np.stack([np.roll(hole, -1), hole, np.full(len(hole), k)], axis=1)
    r = measures.measure(Vh, Fh, [hole], border, np.vstack([Vh, centre]), np.vstack([Fh, fan]), None)
    assert r["closed"] == 1 and r["kept"] == 1.0 and r["border_open"] is True
    assert r["nonmanifold"] == 0 and r["miswound"] == 0 and r["intersecting"] == 0
    assert r["patch_triangles"] == len(hole) and r["new_vertices"] == 1
    assert r["closed_loops"].tolist() == [True] and (r["tri_hole"] == 0).all()
    # the same fan wound the wrong way is counted as mis-wound
    bad = measures.measure(Vh, Fh, [hole], border, np.vstack([Vh, centre]), np.vstack([Fh, fan[:, ::-1]]), None)
    assert bad["miswound"] > 0


def test_intersection_check_finds_a_crossing_triangle() -> None:
    V, F = grid(6)
    P = np.vstack([V, [[0.5, 0.5, -1.0], [0.5, 0.5, 1.0], [0.6, 0.55, 1.0]]])
    T = np.vstack([F, [[len(V), len(V) + 1, len(V) + 2]]])
    assert measures.intersecting_patch_triangles(P, T, np.array([len(T) - 1])) == 1
    assert measures.intersecting_patch_triangles(V, F, np.arange(len(F))) == 0


def test_point_triangle_distance() -> None:
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    F = np.array([[0, 1, 2]])
    X = np.array([[0.2, 0.2, 0.5], [2.0, 0.0, 0.0], [-1.0, -1.0, 0.0]])
    d = measures.point_triangle_distance(X, V, F)
    assert np.allclose(d, [0.5, 1.0, np.sqrt(2)])


def test_patch_triangles_are_told_apart_by_hole() -> None:
    V, F = grid(14)
    cen = V[F].mean(axis=1)
    remove = ((np.abs(cen[:, 0] - 0.3) < 0.12) | (np.abs(cen[:, 0] - 0.7) < 0.12)) & (np.abs(cen[:, 1] - 0.5) < 0.12)
    Vh, Fh = bm.remove_faces_clean(V, F, remove)
    loops, _ = bm.trace_loops(Fh)
    holes = sorted([lp for lp in loops if len(lp) < 20], key=lambda lp: Vh[lp, 0].mean())
    assert len(holes) == 2
    # fill only the right hole, with a fan
    k = len(Vh)
    right = holes[1]
    fan = np.stack([np.roll(right, -1), right, np.full(len(right), k)], axis=1)
    r = measures.measure(Vh, Fh, holes, [], np.vstack([Vh, Vh[right].mean(axis=0)]), np.vstack([Fh, fan]), None)
    assert r["closed_loops"].tolist() == [False, True]
    assert r["tri_hole"].tolist() == [1] * len(right)


def test_a_border_through_a_pinched_vertex_is_cut_into_simple_loops() -> None:
    # two squares of two triangles each that share one corner: the boundary visits it twice
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 1, 0], [2, 2, 0], [1, 2, 0]], dtype=float)
    F = np.array([[0, 1, 2], [0, 2, 3], [2, 4, 5], [2, 5, 6]])
    loops, pinched = bm.trace_loops(F)
    assert loops == [] and pinched == 1
    walks = bm.pinched_walks(F, loops)
    assert sorted(len(w) for w in walks) == [4, 4] and all(len(set(w.tolist())) == len(w) for w in walks)
    assert np.isclose(sum(bm.loop_length(V, w) for w in walks), 8.0)  # (each piece competes on its own)
    edges = {(int(a), int(b)) for w in walks for a, b in zip(w, np.roll(w, -1), strict=True)}
    assert edges == {(int(a), int(b)) for a, b in bm.boundary_halfedges(F)}


def _record(case: str, method: str, skew: list[float], tri_hole: list[int], closed: list[bool]) -> dict:
    sk = np.asarray(skew)
    return {"case": case, "method": method, "group": "scan", "holes": len(closed), "closed": int(sum(closed)),
            "kept": 1.0, "nonmanifold": 0, "miswound": 0, "intersecting": 0, "min_angle": 30.0, "seconds": 0.1,
            "mean_skew": float(sk.mean()), "share_skewed": float((sk > 0.5).mean()), "skew": sk,
            "tri_hole": np.asarray(tri_hole), "closed_loops": np.asarray(closed), "boundary_edges": 10}


def test_quality_is_compared_on_the_holes_both_closed() -> None:
    import report

    records = [
        # better on the common hole 0, though not over all triangles: CGAL's extra fill of
        # hole 1 (well shaped) does not count
        _record("a", "eafm", [0.35, 0.35], [0, 0], [True, False]),
        _record("a", "cgal", [0.4, 0.1, 0.1, 0.1], [0, 1, 1, 1], [True, True]),
        # the same triangles on the common hole, whatever CGAL adds elsewhere
        _record("b", "eafm", [0.4], [0], [True, False]),
        _record("b", "cgal", [0.4, 0.1], [0, 1], [True, True]),
        # no hole closed by both
        _record("c", "eafm", [0.1], [0], [True, False]),
        _record("c", "cgal", [0.9], [1], [False, True]),
    ]
    floors, _ = report.verdicts(records)
    (line,) = [f for f in floors if "patch quality better than CGAL" in f]
    assert line.startswith("PASS") and "on 1/2 cases, the same triangles on 1" in line
    assert "no hole closed by both on c" in line
    # worse on the common hole: the floor fails and names the case
    records[0] = _record("a", "eafm", [0.5, 0.5], [0, 0], [True, False])
    (line,) = [f for f in report.verdicts(records)[0] if "patch quality better than CGAL" in f]
    assert line.startswith("FAIL") and "behind on a (mean skew 0.500 vs 0.400" in line


def test_deviation_floor_names_the_cases_behind_and_the_scaling_table_is_in_surface_units() -> None:
    import report

    records = []
    for case, dev_e, dev_c in (("a", 0.2, 0.3), ("b", 0.5, 0.4)):
        for method, dev in (("eafm", dev_e), ("cgal", dev_c)):
            records.append(_record(case, method, [0.2], [0], [True]) | {"dev_rms": dev})
    (line,) = [f for f in report.verdicts(records)[0] if "deviation from the true surface" in f]
    assert line.startswith("FAIL") and "on 1/2 ground-truth cases: behind on b (0.5000 vs 0.4000)" in line
    # one hole, two densities: RMS over the rim edge times the rim edge, in 10^-3
    scal = [_record("s", m, [0.2], [0], [True]) | {"group": "scaling", "boundary_edges": b, "dev_rms": d, "rim_edge": h}
            for m, b, d, h in (("eafm", 50, 0.6, 0.05), ("eafm", 100, 1.0, 0.025), ("cgal", 50, 0.4, 0.05))]
    text = "\n".join(report._scaling_deviation(scal, ["eafm", "cgal"]))
    assert "| EAFM (all corrections) | 30.0 | 25.0 |" in text
    assert "| CGAL refine + fair (C1) | 20.0 | – |" in text


def _split_first(P: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same surface with its first triangle split in four at its edge midpoints."""
    a, b, c = T[0]
    k = len(P)
    P = np.vstack([P, 0.5 * (P[a] + P[b]), 0.5 * (P[b] + P[c]), 0.5 * (P[c] + P[a])])
    ab, bc, ca = k, k + 1, k + 2
    return P, np.vstack([[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]], T[1:]])


def test_deviation_is_over_the_area_whatever_the_triangulation() -> None:
    # the unit square at z = 0 against the plane z = 1 + x: the distance (1 + x) / sqrt(2) is
    # linear, so the quadrature is exact and the RMS over the area is sqrt(7 / 6)
    def truth(x: np.ndarray) -> np.ndarray:
        return np.abs(1.0 + x[:, 0] - x[:, 2]) / np.sqrt(2.0)

    P = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    T = np.array([[1, 2, 3], [0, 1, 3]])  # the first triangle lies on the far side, x near 1
    rms, largest = measures.deviation(truth, P, T)
    assert abs(rms - np.sqrt(7.0 / 6.0)) < 1e-12 and abs(largest - np.sqrt(2.0)) < 1e-12
    for _ in range(4):  # ever more triangles on the side that lies furthest from the plane
        P, T = _split_first(P, T)
    assert abs(measures.deviation(truth, P, T)[0] - np.sqrt(7.0 / 6.0)) < 1e-12
    # a plain mean over every triangle's points would have moved towards the far side's figure
    points_mean = float(np.sqrt(np.mean(truth(measures.patch_samples(P, T)) ** 2)))
    assert points_mean > np.sqrt(7.0 / 6.0) + 0.1


def test_the_speed_pair_is_timed_in_turn_and_keeps_its_best() -> None:
    import run  # (the runner itself: the workers are stand-ins that report the machine's speed)

    calls: list[str] = []
    # a machine that slows down call by call: timed in turn, both methods meet the same moments
    clock = iter(range(1, 100))

    class Stand:
        def call(self, msg: tuple, timeout: float) -> dict:
            calls.append(msg[0])
            return {"seconds": next(clock) * (2.0 if msg[0] == "eafm" else 1.0)}

    class Case:
        name, V, F, loops, default_policy = "scaling 50 edges", None, None, [], False

    records = [{"case": Case.name, "group": "scaling", "method": m, "error": "", "seconds": s}
               for m, s in (("eafm", 5.0), ("cgal", 0.5), ("blender", 0.1))]
    records.append({"case": "slow hole", "group": "scaling", "method": "eafm", "error": "", "seconds": 1.0})
    workers = {"eafm": Stand(), "cgal": Stand(), "blender": Stand()}
    run.time_alternately(workers, records, [Case], timeout=1.0)
    assert calls == ["eafm", "cgal"] * run.ALTERNATE_ROUNDS  # in turn, the other methods untouched
    eafm, cgal, blender, lone = records
    assert eafm["seconds"] == 2.0 and cgal["seconds"] == 0.5  # the best of all calls, old ones too
    assert blender["seconds"] == 0.1 and lone["seconds"] == 1.0  # (a hole without the pair: as it was)
    # a hole where either method took REPEAT_BELOW seconds or more is not timed again
    calls.clear()
    eafm["seconds"] = run.REPEAT_BELOW
    run.time_alternately(workers, records, [Case], timeout=1.0)
    assert calls == []
