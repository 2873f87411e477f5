"""Accuracy against ground truth: holes cut into Franke's test surfaces and into a sphere.

Franke's functions are from Franke (1979) as listed in ACM TOMS Algorithm 792 (Renka & Brown
1999). Each hole is cut into a jittered grid over the unit square lifted onto the surface; the
faired patch is compared with the true surface at its new vertices, in units of the rim's mean
edge length.
"""

from __future__ import annotations

import numpy as np
import pytest
from holes import franke
from meshes import capped_cylinder, grid, remove_faces, uv_sphere

import core

SURFACES = {
    "F1": franke,
    "F2": lambda x, y: (np.tanh(9 * y - 9 * x) + 1) / 9,
    "F3": lambda x, y: (1.25 + np.cos(5.4 * y)) / (6 + 6 * (3 * x - 1) ** 2),
}


def _ellipse(cx: float, cy: float, a: float, b: float):
    return lambda x, y, z: ((x - cx) / a) ** 2 + ((y - cy) / b) ** 2 < 1.0


def _deviation(v: np.ndarray, f: np.ndarray, truth, options: core.FillOptions) -> float:
    """RMS distance of the new vertices from the true surface over the rim's mean edge."""
    result = core.fill_holes(v, f, options=options)
    filled = [h for h in result.holes if h.status == "filled"]
    assert len(filled) == 1 and all(h.status == "skipped" for h in result.holes if h not in filled)
    loop = np.asarray(filled[0].loop)
    edge = float(np.linalg.norm(v[loop] - v[np.roll(loop, 1)], axis=1).mean())
    return float(np.sqrt(np.mean(truth(np.asarray(result.vertices)) ** 2)) / edge)


def _deviations(v: np.ndarray, f: np.ndarray, truth, *fairings: str) -> list[float]:
    """:func:`_deviation` with each of ``fairings`` in turn (the other options by default)."""
    return [_deviation(v, f, truth, core.FillOptions(fairing=mode)) for mode in fairings]


def _sheet_hole(surface):
    """A 40 x 40 jittered grid on the unit square lifted onto ``surface``, with an elliptic hole."""
    v, f = grid(40, 40, height=surface, jitter=0.25, seed=3)
    f = remove_faces(v, f, _ellipse(0.52, 0.47, 0.22, 0.15))
    return v, f, lambda p: p[:, 2] - surface(p[:, 0], p[:, 1])


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_the_faired_patch_lies_close_to_franke_surfaces_and_closer_than_no_fairing(name: str) -> None:
    v, f, truth = _sheet_hole(SURFACES[name])
    faired, membrane, lifted = _deviations(v, f, truth, "biharmonic", "harmonic", "none")
    # measured (RMS over the rim edge): faired 0.30 / 0.21 / 0.05 on F1 / F2 / F3, membrane
    # 0.75 / 0.58 / 0.38, the plain lift 1.41 / 0.70 / 0.13 (the hole spans a third of the
    # square, so the surface's bumps inside it are gone for any filler)
    assert faired < 0.4
    assert faired < 0.6 * lifted
    assert faired < 0.5 * membrane


def test_the_faired_patch_follows_a_sphere_where_a_membrane_flattens() -> None:
    v, f = uv_sphere(40, 80)
    f = remove_faces(v, f, lambda x, y, z: (z > 0.55) & (x > 0.0))
    truth = lambda p: np.linalg.norm(p, axis=1) - 1.0  # noqa: E731
    faired, membrane, lifted = _deviations(v, f, truth, "biharmonic", "harmonic", "none")
    # measured: faired 0.040 rim edges, membrane 1.13, the plain lift 0.34
    assert faired < 0.08
    assert faired < 0.5 * membrane
    assert faired < 0.5 * lifted


def test_triharmonic_fairing_follows_a_quartic_where_biharmonic_cannot() -> None:
    """A bowl of degree four round the hole bends at a rate that changes across it: the thin
    plate, which matches tangents at the rim, cannot follow it; the curvature-continuous energy
    can (the flat tri-Laplacian of r^4 is zero, its bi-Laplacian is not). Measured: 0.040 and
    0.005 rim edges (0.011 without the ring outside the rim's ring in the system: its
    Laplacians are boundary conditions too)."""
    v, f, truth = _sheet_hole(lambda x, y: 2.0 * ((x - 0.52) ** 2 + (y - 0.47) ** 2) ** 2)
    c1, c2 = _deviations(v, f, truth, "biharmonic", "triharmonic")
    assert c2 < 0.01 and c2 < 0.2 * c1


def _cylinder_hole(reach: float):
    """A closed cylinder of radius 1 with the faces within ``reach`` of a point on its side
    removed: the hole wraps further round the cylinder the larger ``reach``."""
    v, f = capped_cylinder()
    f = remove_faces(v, f, lambda x, y, z: (x - 1.0) ** 2 + y**2 + (z - 2.0) ** 2 < reach**2)
    return v, f, lambda p: np.hypot(p[:, 0], p[:, 1]) - 1.0


def test_a_hole_wrapping_round_a_cylinder_is_faired_again_until_it_follows_the_cylinder(monkeypatch) -> None:
    """Seen from the plane of its rim, a hole 160° round a cylinder is a height field whose
    slopes at the rim are steep: the faired height field overshoots by several rim edges, and
    fairing in space with weights from that shape keeps part of the bulge. Fairing again with
    weights from the result mends it. Measured (RMS over the rim edge): 0.040 with the rounds,
    0.77 without (CGAL's C1 fairing 0.27)."""
    v, f, truth = _cylinder_hole(1.3)
    result = core.fill_holes(v, f)
    assert result.holes[0].fallbacks["fairing_rounds"] >= 1
    rounds = _deviation(v, f, truth, core.FillOptions())
    monkeypatch.setattr(core.shaping, "REFAIR_ROUNDS", 0)
    once = _deviation(v, f, truth, core.FillOptions())
    assert rounds < 0.1
    assert once > 5 * rounds


def test_a_small_hole_in_a_cylinder_is_faired_once() -> None:
    """A hole a third of the way round: the first spatial result is already close (0.019 rim
    edges RMS), and a second round would move it away (0.052)."""
    v, f, truth = _cylinder_hole(1.0)
    result = core.fill_holes(v, f)
    assert result.holes[0].fallbacks["fairing_rounds"] == 0
    assert _deviation(v, f, truth, core.FillOptions()) < 0.05


def test_a_large_hole_in_a_noisy_scan_is_not_faired_again_for_a_small_share_of_its_size(monkeypatch) -> None:
    """A 700-edge hole in a wavy, noisy scan: fairing in space moves its new vertices by more
    than a rim edge (RMS) from the faired height field, about 0.005 of the patch's extent. The
    start was a close model of the surface, so no rounds follow (``core.shaping.REFAIR_SHARE``):
    measured 2.6 s for the fill, 4.1 s with the rounds, which were then turned down."""
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 0.002, 200 * 200)

    def height(x, y):
        return 0.3 * np.sin(1.3 * x) * np.cos(1.1 * y) + 0.05 * np.sin(5.0 * x + 2.0 * y) + noise

    h = 4.0 / 459
    v, f = grid(199, 199, size=199 * h, height=height, jitter=0.15)
    centre = 99.5 * h

    def inside(x, y, z):
        a = np.arctan2(y - centre, x - centre)
        return np.hypot(x - centre, y - centre) < 90 * h * (1.0 + 0.1 * np.sin(3 * a + 1.0))

    f = remove_faces(v, f, inside)
    spatial = []
    fair = core.shaping.fair
    monkeypatch.setattr(core.shaping, "fair", lambda *a, **k: spatial.append(1) or fair(*a, **k))
    result = core.fill_holes(v, f)
    hole = [r for r in result.holes if r.status != "skipped"]
    assert len(hole) == 1 and hole[0].status == "filled" and hole[0].boundary_edges > 600
    assert len(spatial) == 1 and hole[0].fallbacks["fairing_rounds"] == 0


def test_a_hole_too_far_round_a_cylinder_for_any_plane_starts_from_the_thin_plate() -> None:
    """210° round the cylinder no plane shows the rim as a simple polygon: the hole is filled
    in a developed frame, with no height field to start from. A membrane sags across it, and
    the spatial fairing's weights keep part of that; the thin plate with uniform weights is a
    rounder start. Measured (RMS over the rim edge): 0.20 from the thin plate, 0.62 from the
    membrane (with the fairing rounds: 1.43 without)."""
    v, f, truth = _cylinder_hole(1.6)
    result = core.fill_holes(v, f)
    assert result.holes[0].frame == "developed"
    assert _deviation(v, f, truth, core.FillOptions()) < 0.3
