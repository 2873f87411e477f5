"""Draw the three correction icons of the sidebar into icons/ (32x32 RGBA PNGs).

    python tests/tools/make_icons.py

numpy and zlib only: each icon is a few anti-aliased strokes and discs from distance fields.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

SIZE = 32
OUT = Path(__file__).resolve().parents[2] / "icons"
GREY = (0.90, 0.90, 0.90)
ACCENT = (0.33, 0.70, 1.00)
WARN = (1.00, 0.55, 0.25)

yy, xx = np.mgrid[0:SIZE, 0:SIZE] + 0.5


def segment_distance(p: tuple[float, float], q: tuple[float, float]) -> np.ndarray:
    px, py = p
    dx, dy = q[0] - px, q[1] - py
    t = np.clip(((xx - px) * dx + (yy - py) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
    return np.hypot(xx - px - t * dx, yy - py - t * dy)


def coverage(distance: np.ndarray, half_width: float) -> np.ndarray:
    return np.clip(half_width + 0.5 - distance, 0.0, 1.0)


class Canvas:
    def __init__(self) -> None:
        self.rgba = np.zeros((SIZE, SIZE, 4))

    def paint(self, alpha: np.ndarray, colour: tuple[float, float, float]) -> None:
        a = alpha[..., None]
        self.rgba[..., :3] = self.rgba[..., :3] * (1 - a) + np.array(colour) * a
        self.rgba[..., 3] = np.maximum(self.rgba[..., 3], alpha)

    def polyline(self, points: list[tuple[float, float]], colour: tuple[float, float, float],
                 width: float = 1.0, closed: bool = False) -> None:
        pairs = list(zip(points, points[1:] + points[:1] if closed else points[1:], strict=False))
        d = np.min([segment_distance(p, q) for p, q in pairs], axis=0)
        self.paint(coverage(d, width), colour)

    def ring(self, centre: tuple[float, float], radius: float, colour: tuple[float, float, float],
             width: float = 0.8, dashes: int = 0) -> None:
        d = np.abs(np.hypot(xx - centre[0], yy - centre[1]) - radius)
        alpha = coverage(d, width)
        if dashes:
            angle = np.arctan2(yy - centre[1], xx - centre[0])
            alpha *= (np.sin(angle * dashes) > -0.2)
        self.paint(alpha, colour)

    def disc(self, centre: tuple[float, float], radius: float, colour: tuple[float, float, float]) -> None:
        self.paint(coverage(np.hypot(xx - centre[0], yy - centre[1]), radius), colour)

    def png(self) -> bytes:
        pixels = np.round(np.clip(self.rgba, 0, 1) * 255).astype(np.uint8)
        raw = b"".join(b"\x00" + row.tobytes() for row in pixels)

        def chunk(kind: bytes, data: bytes) -> bytes:
            return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

        header = struct.pack(">IIBBBBB", SIZE, SIZE, 8, 6, 0, 0, 0)
        return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")


def threshold_circle() -> Canvas:
    """A front (polyline), a proposed point and its dashed threshold circle cutting the front."""
    c = Canvas()
    c.polyline([(2, 26), (10, 22), (18, 24), (30, 19)], GREY, 1.1)
    c.ring((17, 13), 9.0, ACCENT, 0.8, dashes=8)
    c.disc((17, 13), 2.4, ACCENT)
    c.disc((18, 24), 2.0, GREY)
    return c


def overlap_check() -> Canvas:
    """Two triangles that would overlap, and the circumcircle searched for front points."""
    c = Canvas()
    c.ring((16, 16), 12.5, ACCENT, 0.8)
    c.polyline([(6, 23), (26, 23), (16, 5)], GREY, 1.0, closed=True)
    c.polyline([(10, 14), (24, 12), (18, 27)], WARN, 0.9, closed=True)
    c.disc((16, 5), 1.8, GREY)
    return c


def boundary_guard() -> Canvas:
    """A front edge, a point too close to it pulled back to its bisection point."""
    c = Canvas()
    c.polyline([(3, 27), (29, 27)], GREY, 1.2)
    c.polyline([(6, 6), (26, 6)], GREY, 1.2)
    c.polyline([(6, 6), (16, 24), (26, 6)], WARN, 0.7, closed=True)
    c.polyline([(6, 6), (16, 15), (26, 6)], ACCENT, 1.0)
    c.disc((16, 15), 2.4, ACCENT)
    c.disc((16, 24), 1.6, WARN)
    return c


ICONS = {"threshold_circle": threshold_circle, "overlap_check": overlap_check, "boundary_guard": boundary_guard}


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, draw in ICONS.items():
        (OUT / f"{name}.png").write_bytes(draw().png())
        print(OUT / f"{name}.png")


if __name__ == "__main__":
    main()
