"""The lattice interior of large holes (core.lattice) and the band the front fills around it."""

from __future__ import annotations

import numpy as np
import pytest
from checks import assert_disk_closing, assert_embedded_in_plane
from holes import circle, ring_mesh, spiral, star

import core
from core import front, lattice


def _segment_distances(points: np.ndarray, rim: np.ndarray) -> np.ndarray:
    a, d = rim, np.roll(rim, -1, axis=0) - rim
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * d[None]).sum(axis=2) / (d * d).sum(axis=1)[None], 0.0, 1.0)
    return np.linalg.norm(rel - t[:, :, None] * d[None], axis=2).min(axis=1)


@pytest.mark.parametrize("rim", [circle(150), star(160, depth=0.35, spikes=5)], ids=["circle", "star"])
def test_the_lattice_is_one_disk_of_good_triangles_clear_of_the_rim(rim: np.ndarray) -> None:
    spacing = float(np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1).mean())
    lat = lattice.build(rim, spacing, 1.0, 50)
    assert lat is not None
    assert _segment_distances(lat.points, rim).min() >= spacing * (1.0 - 1e-9)
    p, t = lat.points, lat.triangles
    area2 = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    assert np.all(area2 > 0.0), "every lattice triangle counter-clockwise"
    assert np.allclose(np.abs(area2), spacing**2 * np.sqrt(3.0) / 2.0), "equilateral at the spacing"
    edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    assert len(np.unique(t)) - len(edges) + len(t) == 1, "Euler characteristic of a disk"
    assert len(lat.border) == len(np.unique(lat.border))
    # the border walks around the lattice counter-clockwise
    b = p[lat.border]
    assert np.sum(b[:, 0] * np.roll(b[:, 1], -1) - np.roll(b[:, 0], -1) * b[:, 1]) > 0.0


def test_small_and_narrow_holes_get_no_lattice() -> None:
    small = circle(12)
    assert lattice.build(small, float(np.linalg.norm(small[1] - small[0])), 1.0, 200) is None
    channel = spiral(turns=1.5, width=0.5, spacing=0.12)
    assert lattice.build(channel, 0.12, 1.0, 1) is None, "a lattice a few triangles wide is refused"


def test_a_large_hole_gets_a_lattice_and_better_triangles_than_the_front_alone() -> None:
    v, f, loop = ring_mesh(circle(150), lambda x, y: 0.1 * (x**2 - y**2))
    with_lattice = core.fill_holes(v, f, loops=[loop])
    front_only = core.fill_holes(v, f, loops=[loop], options=core.FillOptions(interior="front"))
    hole, plain = with_lattice.holes[0], front_only.holes[0]
    assert hole.status == plain.status == core.FILLED
    assert plain.lattice_triangles == 0
    assert hole.lattice_triangles > 0.7 * hole.triangles, "the front made only the band"
    assert hole.fallbacks["lattice_fallback"] == 0
    assert_disk_closing(with_lattice.triangles, loop)
    allv = np.vstack([v, with_lattice.vertices])
    assert_embedded_in_plane(allv[:, :2], with_lattice.triangles, v[loop[::-1], :2])
    assert hole.mean_skewness < 0.75 * plain.mean_skewness
    assert hole.min_angle_deg > 20.0


def test_a_lattice_patch_comes_certified_and_its_certificate_holds_after_smoothing() -> None:
    # the engine skips its own overlap check for a certified patch: the certificate must hold for
    # the smoothed layout the outcome carries, on a round hole and on a star
    def mean_edge(rim: np.ndarray) -> float:
        return float(np.mean(np.linalg.norm(np.roll(rim, -1, axis=0) - rim, axis=1)))

    for rim in (circle(150), star(160, depth=0.35)):
        outcome = front.advance_front(rim, mean_edge(rim), core.FillOptions())
        assert outcome.certified and outcome.lattice_triangles > 0
        assert front.check_patch(outcome.points, outcome.triangles, len(rim)) == ""
    rim = circle(150)
    plain = front.advance_front(rim, mean_edge(rim), core.FillOptions(interior="front"))
    assert not plain.certified and plain.lattice_triangles == 0, "only the lattice path checks its patch"


def test_a_band_the_front_cannot_fill_falls_back_to_the_front_over_the_whole_hole(monkeypatch) -> None:
    run = front.Front.run

    def fail_in_the_band(self: front.Front, max_steps: int) -> str:
        return "the band is stuck (forced by the test)" if self.inner else run(self, max_steps)

    monkeypatch.setattr(front.Front, "run", fail_in_the_band)
    v, f, loop = ring_mesh(circle(150))
    result = core.fill_holes(v, f, loops=[loop])
    hole = result.holes[0]
    assert hole.status == core.FILLED
    assert hole.lattice_triangles == 0 and hole.fallbacks["lattice_fallback"] == 1
    assert_disk_closing(result.triangles, loop)


def test_options_reject_a_margin_that_would_let_the_lattice_reach_the_rim() -> None:
    with pytest.raises(ValueError, match="lattice_margin"):
        core.FillOptions(lattice_margin=0.5)
    with pytest.raises(ValueError, match="interior"):
        core.FillOptions(interior="grid")


def test_no_lattice_when_none_survives_even_with_no_minimum() -> None:
    # found in review: lattice_min_triangles=0 and a thin rim crashed on an empty lattice
    thin = np.array([[0.0, 0.0], [1.0, 0.0], [21.0, 20.0], [20.0, 20.0]])
    assert lattice.build(thin, 1.0, 1.7, 0) is None
    outcome = front.advance_front(thin, 1.0, core.FillOptions(lattice_min_triangles=0))
    assert outcome.error == "" and outcome.lattice_triangles == 0


def test_a_hole_seen_at_a_slant_is_filled_by_the_front_alone(monkeypatch) -> None:
    # a rim on a steep wave: the lattice, equilateral in the plane, would stretch when lifted
    v, f, loop = ring_mesh(circle(150), lambda x, y: 0.8 * np.sin(3.0 * x))
    hole = core.fill_holes(v, f, loops=[loop]).holes[0]
    monkeypatch.setattr(front, "LATTICE_MAX_SLANT", float("inf"))
    forced = core.fill_holes(v, f, loops=[loop]).holes[0]
    assert hole.status == forced.status == core.FILLED
    assert hole.lattice_triangles == 0 and forced.lattice_triangles > 0
    assert hole.mean_skewness < 0.8 * forced.mean_skewness and hole.skewed_share < forced.skewed_share
    # a gentle saddle, seen square on, keeps its lattice (test above)
