"""One UV per rim vertex for the patch, continuous across UV seams that run into the hole.

A hole's rim can cross UV seams: walking along the rim, the faces on one stretch belong to one
UV island and the next stretch to another. Interpolating such raw values folds the patch's UVs
over the texture. Instead, every stretch (a "chain" of rim vertices in one island) is brought into
the frame of the longest chain by the similarity (rotation, scale, optional mirror, shift) that
maps one island onto the other across the seam edge itself: the seam edge has the same two
vertices in both islands. The patch then gets continuous UVs with a seam only along the rim.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: UVs closer than this are the same (UVs are float32 in Blender).
SAME_UV = 1e-6


def _similarity(p: np.ndarray, q: np.ndarray, mirror: bool) -> np.ndarray:
    """3x3 matrix of the similarity taking points ``p[0], p[1]`` to ``q[0], q[1]`` (2D)."""
    m = np.eye(3)
    if mirror:
        m[1, 1] = -1.0
    pm = (m[:2, :2] @ p.T).T
    zp = complex(*(pm[1] - pm[0]))
    zq = complex(*(q[1] - q[0]))
    # (a collapsed UV edge on either side, e.g. of a face added after unwrapping, says nothing of
    # rotation or scale: a shift alone, which also keeps the map invertible)
    a = zq / zp if abs(zp) > 1e-12 and abs(zq) > 1e-12 else 1.0 + 0j
    rot = np.array([[a.real, -a.imag], [a.imag, a.real]])
    out = np.eye(3)
    out[:2, :2] = rot @ m[:2, :2]
    out[:2, 2] = q[0] - out[:2, :2] @ p[0]
    return out


def _apply(t: np.ndarray, uv: np.ndarray) -> np.ndarray:
    return t[:2, :2] @ uv + t[:2, 2]


def _face_uv_sign(face: Any, layer: Any) -> float:
    uv = np.array([tuple(lp[layer].uv) for lp in face.loops])
    x, y = uv[:, 0], uv[:, 1]
    return float(np.sign(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _crossing(corner_in: Any, face_out: Any, layer: Any) -> np.ndarray | None:
    """Map from the UV frame of ``corner_in``'s face to that of ``face_out``, around the corner's vertex.

    Walks the fan of faces around the vertex, from the rim face of the incoming rim edge to the
    rim face of the outgoing one; each interior edge whose UVs differ on its two sides is a seam,
    and the two faces' UVs of that edge's two vertices define the step's similarity.
    ``None`` if the fan cannot be walked (non-manifold).
    """
    total = np.eye(3)
    lp = corner_in
    for _ in range(256):
        if lp.face == face_out:
            return total
        radial = lp.link_loop_radial_next  # the other face's corner at the far end of lp.edge
        if radial == lp or radial.link_loop_radial_next != lp:
            return None
        nxt = radial.link_loop_next  # the other face's corner at our vertex
        p = np.array([tuple(lp[layer].uv), tuple(lp.link_loop_next[layer].uv)])
        q = np.array([tuple(nxt[layer].uv), tuple(radial[layer].uv)])
        if np.abs(p - q).max() > SAME_UV:
            mirror = _face_uv_sign(lp.face, layer) != _face_uv_sign(nxt.face, layer)
            total = _similarity(p, q, mirror) @ total
        lp = nxt
    return None


def rim_uvs(corners_out: list[Any], corners_in: list[Any], layer: Any) -> np.ndarray:
    """``(L, 2)`` UVs for the rim vertices of one hole, continuous along the rim.

    ``corners_out[i]`` is the rim face's corner at rim vertex ``i`` on the rim edge leaving it,
    ``corners_in[i]`` the corner on the rim edge arriving at it.
    """
    raw = np.array([tuple(c[layer].uv) for c in corners_out], dtype=np.float64)
    raw_in = np.array([tuple(c[layer].uv) for c in corners_in], dtype=np.float64)
    breaks = np.flatnonzero(np.abs(raw - raw_in).max(axis=1) > SAME_UV)
    if len(breaks) == 0:
        return raw
    count = len(raw)
    # chain[i]: which stretch between seam crossings position i belongs to.
    chain = np.searchsorted(breaks, np.arange(count), side="right") - 1
    chain[chain < 0] = len(breaks) - 1  # positions before the first break close the last chain
    sizes = np.bincount(chain, minlength=len(breaks))
    main = int(np.argmax(sizes))
    to_main: dict[int, np.ndarray] = {main: np.eye(3)}
    for step in range(1, len(breaks)):
        c = (main + step) % len(breaks)
        start = int(breaks[c])  # the chain's first position is a seam crossing
        cross = _crossing(corners_in[start], corners_out[start].face, layer)
        prev = to_main[(c - 1) % len(breaks)]
        if cross is None:  # fall back to a shift that joins the chain to the previous one
            cross = np.eye(3)
            cross[:2, 2] = raw[start] - raw_in[start]
        to_main[c] = prev @ np.linalg.inv(cross)
        end = int(breaks[(c + 1) % len(breaks)])
        if (c + 1) % len(breaks) == main and end != start:
            # The chain ends next to the main chain as well: the similarity that joins it to its
            # neighbours at both seam vertices exactly (the seam edge only decides on a mirror).
            mirror = bool(np.linalg.det(to_main[c][:2, :2]) < 0)
            p = np.array([raw[start], raw_in[end]])
            q = np.array([_apply(prev, raw_in[start]), raw[end]])
            if np.abs(p[1] - p[0]).max() > SAME_UV:
                to_main[c] = _similarity(p, q, mirror)
    out = raw.copy()
    for i in range(count):
        out[i] = _apply(to_main[int(chain[i])], raw[i])
    return out
