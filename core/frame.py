"""A 2D frame per hole: where the advancing front runs.

The front needs the rim as a simple counter-clockwise polygon. Three projections are tried in
turn, the first that gives one wins: the plane normal to the rim's vector area, the plane normal
to the rim faces' mean normal, and the rim's least-squares plane. A rim that none of them shows
as a simple polygon (a hole around a strongly curved or folded part) is *developed* instead: its
edges are laid out in the plane with their 3D lengths and with the turning angles measured in each
rim vertex's own tangent plane, which keeps the polygon simple for caps, saddles and sleeves.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from .vectors import cross, predecessors, successors

#: Share of the rim's faces that may appear flipped in a plane that is still used as the hole's
#: frame: a few come from noise or creases, many mean the surface folds over the plane.
FLIPPED_FACE_SHARE = 0.1

#: With ``FillOptions.overhung_planes``, where no other frame shows the rim as a simple polygon,
#: the planes that see more than ``FLIPPED_FACE_SHARE`` of the rim faces from behind are tried,
#: fewest seen so first, for rims of up to this many edges. The cap bounds the cost: each failed
#: try is a whole fill and fairing, and the parts of a chord split try them too (without a cap
#: a fuzz case's 80-edge hole along a fin took 24 s to fail).
OVERHUNG_MAX_EDGES = 48


@dataclass(frozen=True)
class Frame:
    """Rim polygon in 2D and how it was obtained.

    ``kind`` is ``"vector_area"``, ``"face_normals"``, ``"best_fit"``, ``"principal"``, ``"axis"``,
    ``"developed"`` or ``"circle"`` (:func:`circle_frame`).
    For the planar kinds ``origin``, ``axes`` (rows u, v) and ``normal`` map the plane back to
    3D; a developed or circle frame has no such map (the patch is lifted by fairing alone).
    ``overhung``: a plane that sees more than ``FLIPPED_FACE_SHARE`` of the rim faces from
    behind (:func:`hole_frames`).
    """

    kind: str
    uv: np.ndarray
    origin: np.ndarray
    axes: np.ndarray
    normal: np.ndarray
    overhung: bool = False

    @property
    def planar(self) -> bool:
        return self.kind not in ("developed", "circle")


def signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, successors(y)) - np.dot(successors(x), y))


def is_simple_polygon(poly: np.ndarray, chunk: int = 512) -> bool:
    """True if no two non-adjacent edges of the closed polygon touch or cross."""
    n = len(poly)
    if n < 3:
        return False
    a = poly
    b = successors(poly)
    scale = float(np.ptp(poly, axis=0).max()) or 1.0
    eps = 1e-12 * scale * scale
    idx = np.arange(n)
    for start in range(0, n, chunk):
        i = idx[start:start + chunk, None]
        j = idx[None, :]
        adjacent = (i == j) | ((i + 1) % n == j) | ((j + 1) % n == i)
        pa, pb = a[start:start + chunk, None, :], b[start:start + chunk, None, :]
        qa, qb = a[None, :, :], b[None, :, :]
        # bounding boxes first: most pairs are far apart
        overlap = (
            (np.minimum(pa[..., 0], pb[..., 0]) <= np.maximum(qa[..., 0], qb[..., 0]))
            & (np.minimum(qa[..., 0], qb[..., 0]) <= np.maximum(pa[..., 0], pb[..., 0]))
            & (np.minimum(pa[..., 1], pb[..., 1]) <= np.maximum(qa[..., 1], qb[..., 1]))
            & (np.minimum(qa[..., 1], qb[..., 1]) <= np.maximum(pa[..., 1], pb[..., 1]))
            & ~adjacent
        )
        if not overlap.any():
            continue
        ii, jj = np.nonzero(overlap)
        p1, p2 = a[start + ii], b[start + ii]
        q1, q2 = a[jj], b[jj]

        def orient(o: np.ndarray, s: np.ndarray, t: np.ndarray) -> np.ndarray:
            return (s[:, 0] - o[:, 0]) * (t[:, 1] - o[:, 1]) - (s[:, 1] - o[:, 1]) * (t[:, 0] - o[:, 0])

        d1, d2 = orient(p1, p2, q1), orient(p1, p2, q2)
        d3, d4 = orient(q1, q2, p1), orient(q1, q2, p2)
        crossing = (d1 * d2 <= eps * eps) & (d3 * d4 <= eps * eps)
        if crossing.any():
            return False
    return True


def plane_basis(normal: np.ndarray) -> np.ndarray:
    """Rows u, v: an orthonormal basis of the plane normal to ``normal``, ``u`` the normal
    crossed with the x axis (the y axis where the normal is within 26° of x). Written out in
    floats, the same operations as :func:`core.vectors.cross` (the same bits) at a tenth of
    its cost on one vector: a hole's chord splits make frames for thousands of parts (a fuzz
    case: 10,437 planes, 0.9 s so)."""
    n = normal / np.linalg.norm(normal)
    x, y, z = n.tolist()
    if abs(x) < 0.9:  # n x (1, 0, 0)
        u = np.array([y * 0.0 - z * 0.0, z * 1.0 - x * 0.0, x * 0.0 - y * 1.0])
    else:  # n x (0, 1, 0)
        u = np.array([y * 0.0 - z * 1.0, z * 0.0 - x * 0.0, x * 1.0 - y * 0.0])
    u /= np.linalg.norm(u)
    a, b, c = u.tolist()
    return np.array([[a, b, c], [y * c - z * b, z * a - x * c, x * b - y * a]])


def loop_vector_area(points: np.ndarray) -> np.ndarray:
    c = points.mean(axis=0)
    return 0.5 * cross(points - c, successors(points) - c).sum(axis=0)


def develop_polygon(points: np.ndarray, vertex_normals: np.ndarray) -> np.ndarray:
    """Lay the closed 3D polyline ``points`` out in the plane.

    Edge lengths are kept; the turning angle at each vertex is measured in the plane normal to
    ``vertex_normals[i]``, the shortfall from 2π is spread along the rim, and the small closing
    gap is spread along the polygon.
    """
    e_in = points - predecessors(points)
    e_out = successors(points) - points
    nrm = vertex_normals / np.maximum(np.linalg.norm(vertex_normals, axis=1, keepdims=True), 1e-300)
    a = e_in - (e_in * nrm).sum(axis=1, keepdims=True) * nrm
    b = e_out - (e_out * nrm).sum(axis=1, keepdims=True) * nrm
    turn = np.arctan2((cross(a, b) * nrm).sum(axis=1), (a * b).sum(axis=1))
    # The turning falls short of 2π by the curvature inside the hole (Gauss–Bonnet). Spread the
    # shortfall along the rim in proportion to arc length, as if that curvature sat evenly
    # under it; scaling the measured angles instead was seen to fold rims around creases.
    length = np.linalg.norm(e_out, axis=1)
    arc = 0.5 * (length + predecessors(length))
    turn = turn + (2.0 * np.pi - turn.sum()) * arc / arc.sum()
    heading = np.concatenate([[0.0], np.cumsum(turn[1:])])
    steps = np.stack([np.cos(heading), np.sin(heading)], axis=1) * length[:, None]
    gap = steps.sum(axis=0)
    weights = length / length.sum()
    steps -= weights[:, None] * gap[None, :]
    return np.concatenate([[np.zeros(2)], np.cumsum(steps, axis=0)[:-1]])


#: A rim whose smallest extent across its least-squares plane is below this share of its largest
#: is flat: if it crosses itself in that plane, it crosses itself in space, and no frame helps.
FLAT_PLANARITY = 1e-3


def flat_and_crossing(points: np.ndarray) -> bool:
    """Whether the closed polyline ``points`` is flat and crosses itself in its plane."""
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    if sv[0] <= 0.0 or sv[2] / sv[0] >= FLAT_PLANARITY:
        return False
    return not is_simple_polygon(centred @ vt[:2].T)


def circle_frame(points: np.ndarray) -> Frame:
    """The last resort for a rim no other frame shows as a simple polygon: the closed 3D
    polyline ``points`` laid out counter-clockwise on a circle of its own length, each edge an
    arc of its own length. A convex polygon, so simple whatever the rim's shape; like a developed
    frame it has no map back to 3D (the patch is lifted by fairing alone)."""
    length = np.linalg.norm(successors(points) - points, axis=1)
    total = float(length.sum())
    angle = 2.0 * np.pi * np.concatenate([[0.0], np.cumsum(length)[:-1]]) / total
    uv = total / (2.0 * np.pi) * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return Frame("circle", uv, points.mean(axis=0), np.zeros((2, 3)), np.zeros(3))


class Frames:
    """A sequence of frames made only as far as they are asked for: most holes fill in their
    first frame, and testing every candidate plane up front took a fifth of the fill time of
    the elephant's 106 small holes in the profiler (about a tenth outside it)."""

    def __init__(self, made: Iterator[Frame]) -> None:
        self._made = made
        self._frames: list[Frame] = []
        self._done = False

    def _make(self, count: int) -> None:
        while not self._done and len(self._frames) < count:
            try:
                self._frames.append(next(self._made))
            except StopIteration:
                self._done = True

    def __iter__(self) -> Iterator[Frame]:
        k = 0
        while True:
            self._make(k + 1)
            if k >= len(self._frames):
                return
            yield self._frames[k]
            k += 1

    def __getitem__(self, k: int) -> Frame:
        if k < 0:
            self._make(1 << 30)
        else:
            self._make(k + 1)
        return self._frames[k]

    def __len__(self) -> int:
        self._make(1 << 30)
        return len(self._frames)

    def __bool__(self) -> bool:
        self._make(1)
        return bool(self._frames)


#: A plane that shows a rim corner sharper than ``SQUASHED_2D`` where the rim in space turns by
#: less (its corner wider than ``SQUASHED_3D``) sees the rim edge-on there: a steep stretch
#: folded flat, where the front's ear over that "corner" is a sliver in space (a 50-edge hole on
#: Franke's F1: a 5° corner in the plane of the rim faces' normal, 107° or more in space, made a
#: 6° triangle). Such planes are tried after the others.
SQUASHED_2D = math.radians(15.0)
SQUASHED_3D = math.radians(60.0)


def _corner_angles(points: np.ndarray) -> np.ndarray:
    """The angle (0 to pi, unsigned) between the two rim edges at each point of a closed loop,
    in 2D or 3D."""
    a = predecessors(points) - points
    b = successors(points) - points
    cos = (a * b).sum(axis=1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def hole_frames(points: np.ndarray, face_normal: np.ndarray, vertex_normals: np.ndarray | Callable[[], np.ndarray],
                rim_faces: np.ndarray | None = None, overhung: bool = True) -> Frames:
    """The frames for a hole whose front (the rim taken against its half-edges) is ``points``,
    best first: the engine tries the next when a patch made in one fails. They are made as they
    are asked for (:class:`Frames`).

    ``face_normal`` is the area-weighted mean normal of the rim faces (zero if unknown),
    ``vertex_normals`` the rim vertices' normals (or a function that gives them), used only to
    develop a rim. ``rim_faces`` ``(f, 3, 3)`` are the corner positions of the old faces around
    the rim: a plane in which more than a tenth of them appear flipped does not see the
    surroundings as a height field (a hole around a hemisphere, say) and is passed over, unless
    no other frame shows a rim of up to ``OVERHUNG_MAX_EDGES`` edges as a simple polygon and
    ``overhung`` is on (``FillOptions.overhung_planes``): such planes come last then, marked
    ``overhung``, the fewest faces seen from behind first (a jagged rim round a strongly curved
    part; a patch made in one is held to the strict fold test,
    :func:`core.surroundings.folds_over_rim`). Planes
    within a degree of an earlier one are left out. Empty when no frame (that may be used) shows
    the rim as a simple polygon.
    """
    return Frames(_make_frames(points, face_normal, vertex_normals, rim_faces, overhung))


def _make_frames(points: np.ndarray, face_normal: np.ndarray, vertex_normals: np.ndarray | Callable[[], np.ndarray],
                 rim_faces: np.ndarray | None, overhung_too: bool) -> Iterator[Frame]:
    frames: list[Frame] = []
    origin = points.mean(axis=0)
    planarity = 0.0
    candidates: list[tuple[str, np.ndarray]] = []
    va = loop_vector_area(points)
    if np.linalg.norm(va) > 0.0:
        candidates.append(("vector_area", va))
    if np.linalg.norm(face_normal) > 0.0:
        candidates.append(("face_normals", face_normal))
    centred = points - origin
    try:
        _, sv, vt = np.linalg.svd(centred, full_matrices=False)
        planarity = float(sv[2] / sv[0]) if sv[0] > 0 else 0.0
        ref = va if np.linalg.norm(va) > 0 else face_normal
        # the least-squares plane first; then, for rims winding over a bump (a hole on a
        # slope of a height field), the other principal planes and the coordinate planes
        for kind, axis in (("best_fit", vt[2]), ("principal", vt[1]), ("principal", vt[0]),
                           ("axis", np.array([0.0, 0.0, 1.0])), ("axis", np.array([0.0, 1.0, 0.0])),
                           ("axis", np.array([1.0, 0.0, 0.0]))):
            if abs(float(np.dot(axis, ref))) > 1e-12:
                candidates.append((kind, axis if np.dot(axis, ref) > 0 else -axis))
    except np.linalg.LinAlgError:  # pragma: no cover - SVD of finite data converges
        pass
    flat_but_crossing = False
    collect = overhung_too and len(points) <= OVERHUNG_MAX_EDGES  # (else such planes are passed over)
    corners3d = _corner_angles(points)
    squashed: list[Frame] = []
    seen_from_behind: list[tuple[float, Frame]] = []  # (the share of the rim faces so, the plane)

    def repeats(normal: np.ndarray) -> bool:  # (within a degree of a frame made already)
        return any(f.normal @ normal > math.cos(math.radians(1.0)) for f in frames)

    for kind, normal in candidates:
        normal = normal / np.linalg.norm(normal)
        axes = plane_basis(normal)
        uv = centred @ axes.T
        if kind == "best_fit" and planarity < FLAT_PLANARITY and not is_simple_polygon(uv):
            flat_but_crossing = True  # a flat rim that crosses itself: no frame can fix that
        behind = 0.0  # the share of the rim faces seen from behind
        if rim_faces is not None and len(rim_faces):
            e1, e2 = rim_faces[:, 1] - rim_faces[:, 0], rim_faces[:, 2] - rim_faces[:, 0]
            behind = float(np.mean(cross(e1, e2) @ normal <= 0.0))
        if behind > FLIPPED_FACE_SHARE:
            if collect and signed_area(uv) > 0.0:  # (whether it is simple is asked if it is needed)
                seen_from_behind.append((behind, Frame(kind, uv, origin, axes, normal, overhung=True)))
            continue
        if repeats(normal):
            continue
        if signed_area(uv) > 0.0 and is_simple_polygon(uv):
            frame = Frame(kind, uv, origin, axes, normal)
            if np.any((_corner_angles(uv) < SQUASHED_2D) & (corners3d > SQUASHED_3D)):
                squashed.append(frame)  # tried after the planes that see the rim as it is
                continue
            frames.append(frame)
            yield frame
    for frame in squashed:
        frames.append(frame)
        yield frame
    if callable(vertex_normals):
        vertex_normals = vertex_normals()
    has_normals = np.all(np.isfinite(vertex_normals)) and np.all(np.linalg.norm(vertex_normals, axis=1) > 0.0)
    if len(points) >= 3 and has_normals and not flat_but_crossing:
        uv = develop_polygon(points, vertex_normals)
        uv -= uv.mean(axis=0)
        if signed_area(uv) > 0.0 and is_simple_polygon(uv):
            frames.append(Frame("developed", uv, origin, np.zeros((2, 3)), np.zeros(3)))
            yield frames[-1]
    if not frames:
        for _, frame in sorted(seen_from_behind, key=lambda o: o[0]):  # (stable: ties keep the order)
            if not repeats(frame.normal) and is_simple_polygon(frame.uv):
                frames.append(frame)
                yield frame
