"""The front's judge of triangles on the rim (core.surroundings.rim_triangle_judge): the corners it
settles without the triangle test (outside_corners) are settled as that test would settle them."""

from __future__ import annotations

import numpy as np

import core.surroundings as surroundings
from core import FillOptions
from core.hole import _frames
from core.loops import trace_loops
from core.surroundings import Mesh, on_old_faces, outside_corners, rim_triangle_judge

from .meshes import grid, remove_faces


def _steep_hole(overhang: bool):
    """A hole across a ridge whose sides rise at 68° (every rim corner's faces turn too far from
    the rim's plane for the judge to skip them), with one old vertex beside the rim moved over
    the hole if ``overhang``. Returns the mesh, the rim as the front sees it, its frame and the moved
    vertex's rim corner (or -1)."""
    v, f = grid(12, 12, size=12.0, height=lambda x, y: 2.5 * np.abs(x - 6.0), jitter=0.2, seed=3)
    f = remove_faces(v, f, lambda x, y, z: (x - 6.0) ** 2 / 9.0 + (y - 6.0) ** 2 / 6.0 < 1.0)
    loop = next(lp for lp in trace_loops(f) if len(lp) < 40)
    front_ids = loop[::-1]
    corner = -1
    if overhang:
        # a vertex beside rim corner 0, not on the rim, pulled over the hole and up
        rim = set(loop.tolist())
        ring = sorted({int(w) for t in f if front_ids[0] in t for w in t} - rim)
        centre = v[front_ids].mean(axis=0)
        v = v.copy()
        v[ring[0]] = v[front_ids[0]] + 0.4 * (centre - v[front_ids[0]]) + np.array([0.0, 0.0, 1.5])
        corner = 0
    mesh = Mesh(v, f)
    frame = next(iter(_frames(mesh, loop, FillOptions())[0]))
    assert frame.planar
    return mesh, front_ids, frame, corner


def _candidates(frame, rng: np.random.Generator, count: int):
    """Triangles on a rim edge with a third point near it, in the hole and out of it."""
    uv = frame.uv
    n = len(uv)
    out = []
    for _ in range(count):
        k = int(rng.integers(n))
        a, b = uv[k], uv[(k + 1) % n]
        mid, edge = 0.5 * (a + b), b - a
        inward = np.array([-edge[1], edge[0]])  # (the rim runs counter-clockwise)
        p = mid + rng.uniform(-0.8, 0.8) * edge + rng.uniform(-1.2, 1.5) * inward
        # (the front asks with -1 for a point it has not made yet)
        out.append(((k, (k + 1) % n, n + 1 if len(out) % 2 else -1), (tuple(a), tuple(b), tuple(p))))
    return out


def test_corners_the_judge_settles_alone_get_the_answer_of_the_triangle_test(monkeypatch):
    rng = np.random.default_rng(0)
    for overhang in (False, True):
        mesh, front_ids, frame, corner = _steep_hole(overhang)

        def lift(uv, frame=frame):
            # tall new points, so that some candidates pass through the old faces
            h = 4.0 * np.sin(uv[:, 0]) * np.cos(0.7 * uv[:, 1])
            return frame.origin + uv @ frame.axes + h[:, None] * frame.normal[None, :]

        clear = outside_corners(mesh, front_ids, frame, np.arange(len(front_ids)))
        if overhang:
            assert corner not in clear, "a corner with a face over the hole"
            assert len(clear) >= len(front_ids) - 3
        else:
            assert len(clear) == len(front_ids), "a plane: every corner's faces lie outside the rim"
        judge = rim_triangle_judge(mesh, front_ids, frame, lift)
        with monkeypatch.context() as m:
            m.setattr(surroundings, "outside_corners", lambda *args: {})
            full = rim_triangle_judge(mesh, front_ids, frame, lift)
        candidates = _candidates(frame, rng, 400)
        answers = [judge(ids, corners) for ids, corners in candidates]
        assert answers == [full(ids, corners) for ids, corners in candidates]
        assert 0 < sum(answers) < len(answers), "both answers occur"


def test_triangles_on_the_corners_of_an_old_face_are_found_whatever_their_order():
    v, f = grid(6, 6)
    mesh = Mesh(v, f)
    rng = np.random.default_rng(2)
    old = f[rng.choice(len(f), 40, replace=False)]
    tris = np.vstack([
        old[:, rng.permutation(3)],                  # old faces' corners, any order
        rng.integers(0, len(v), size=(60, 3)),       # mostly no face
        np.column_stack([old[:5, :2], [len(v)] * 5]),  # a new vertex: never an old face
    ])
    faces = {tuple(sorted(t)) for t in f.tolist()}
    expected = [k for k, t in enumerate(tris.tolist()) if tuple(sorted(t)) in faces]
    assert on_old_faces(mesh, tris).tolist() == expected
    assert len(expected) >= 40


def test_coincident_rim_points_are_named_by_their_first_vertex():
    # the first repeat in the order of the points' coordinates, at its first place on the rim
    from core.api import _rim_problem

    rng = np.random.default_rng(4)
    for _ in range(200):
        rim = rng.integers(0, 3, size=(12, 3)).astype(float)
        rim[:, 2] += np.arange(12) % 2 * 0.5  # (no zero-length edge, some repeats)
        rim = rim[np.r_[True, np.any(rim[1:] != rim[:-1], axis=1)]]
        if len(rim) < 4 or np.all(rim[0] == rim[-1]):
            continue
        loop = np.arange(len(rim))
        mesh = Mesh(rim, np.zeros((0, 3), dtype=np.int64))
        _, first, counts = np.unique(rim, axis=0, return_index=True, return_counts=True)
        message = _rim_problem(mesh, loop)
        if np.any(counts > 1):
            assert message.startswith(f"coincident rim points (vertex {int(first[counts > 1][0])} lies on another rim vertex")
        else:
            assert message == ""


def test_a_loop_meets_a_plane_all_along_at_an_edge_or_not():
    # (the add-on's test of a loop against a Mirror modifier's planes)
    from core.loops import plane_contact

    x0 = (np.zeros(3), np.array([1.0, 0.0, 0.0]), 1e-6)
    y0 = (np.zeros(3), np.array([0.0, 1.0, 0.0]), 1e-6)
    seam = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])
    opening = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])  # (one edge on x = 0)
    touching = np.array([[0.0, 0.5, 0.0], [1.0, 1.0, 0.0], [1.0, 2.0, 0.0]])  # (one point on it)
    assert plane_contact(seam, [y0, x0]) == "all"
    assert plane_contact(opening, [x0]) == "edge" and plane_contact(opening, [y0]) == ""
    assert plane_contact(touching, [x0]) == ""
