"""Property tests over random holes: the patch is always a clean disk closing the rim."""

from __future__ import annotations

import numpy as np
import pytest
from checks import assert_disk_closing, assert_embedded_in_plane, points_in_polygon
from holes import circle, comb, franke, ring_mesh, spiral, star
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import core
from core.intersect import intersecting_pairs

SURFACES = {
    "flat": lambda x, y: 0.0 * x,
    "sphere_cap": lambda x, y: np.sqrt(np.maximum(16.0 - x**2 - y**2, 0.0)),
    "saddle": lambda x, y: 0.15 * (x**2 - y**2),
    "franke": lambda x, y: 1.5 * franke(0.5 + 0.12 * x, 0.5 + 0.12 * y),
}


@st.composite
def holes(draw):
    family = draw(st.sampled_from(["convex", "star", "comb", "spiral", "noisy"]))
    seed = draw(st.integers(0, 10_000))
    if family == "convex":
        rim = circle(draw(st.integers(3, 90)), r=1.0)
    elif family == "noisy":
        rim = circle(draw(st.integers(12, 90)), r=1.0, noise=draw(st.floats(0.0, 0.2)), seed=seed)
    elif family == "star":
        rim = star(draw(st.integers(30, 120)), depth=draw(st.floats(0.1, 0.6)), spikes=draw(st.integers(3, 7)))
    elif family == "comb":
        rim = comb(teeth=draw(st.integers(2, 4)), gap=draw(st.floats(0.3, 0.7)), spacing=draw(st.floats(0.12, 0.25))) * 0.5
    else:
        rim = spiral(turns=draw(st.floats(0.6, 1.6)), width=draw(st.floats(0.3, 0.6)), spacing=draw(st.floats(0.1, 0.2))) * 0.5
    rim = rim - rim.mean(axis=0)
    angle = draw(st.floats(0, 2 * np.pi))
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    surface = draw(st.sampled_from(sorted(SURFACES)))
    return family, surface, rim @ rot.T


#: The default, a lattice interior wherever one fits (so that the band code meets every rim
#: family, even small holes), and the thesis's front over the whole hole.
INTERIORS = {
    "default": core.FillOptions(),
    "lattice_everywhere": core.FillOptions(lattice_min_triangles=1),
    "front_only": core.FillOptions(interior="front"),
}


@pytest.mark.parametrize("interior", sorted(INTERIORS))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=holes())
def test_patch_is_an_embedded_disk_closing_the_rim(interior, case):
    family, surface, rim = case
    v, f, loop = ring_mesh(rim, SURFACES[surface])
    # a very noisy rim can fold the ring of faces built around it: no valid input, so no case
    assume(len(intersecting_pairs(v, f, np.arange(len(f)))) == 0)
    result = core.fill_holes(v, f, loops=[loop], options=INTERIORS[interior])
    hole = result.holes[0]
    assert hole.status == core.FILLED, (family, surface, hole.reason)
    tris = result.triangles
    assert_disk_closing(tris, loop)
    allv = np.vstack([v, result.vertices])
    assert_embedded_in_plane(allv[:, :2], tris, v[loop[::-1], :2])
    assert np.all(np.isfinite(result.vertices))
    assert np.all(points_in_polygon(result.vertices[:, :2], v[loop, :2])), "a new vertex left the hole"
    assert core.triangle_angles(allv, tris).min() > 5.0, "degenerate triangle"


@settings(max_examples=15, deadline=None)
@given(holes())
def test_fill_is_deterministic(case):
    _, surface, rim = case
    v, f, loop = ring_mesh(rim, SURFACES[surface])
    a = core.fill_holes(v, f, loops=[loop])
    b = core.fill_holes(v.copy(), f.copy(), loops=[loop.copy()])
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
