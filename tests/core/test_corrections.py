"""One test per EAFM correction: the situation it exists for, with it off and on."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from holes import circle, comb, resample, ring_mesh, slot, spiral, star

import core
from core.front import STEP_FACTOR, Front, advance_front, check_patch
from core.geometry2d import min_angle, point_segment_distance

RAW = core.FillOptions(fairing="none", relax_iterations=0, flip_edges=False)  # measure the front itself

#: The target edge length for which a corner with front edges of length 1 steps exactly 1.
UNIT_STEP_TARGET = 1.0 / STEP_FACTOR


def _without(**switches) -> core.FillOptions:
    return replace(RAW, **switches)


def _crowded_corner(height: float, near: float, far: float) -> tuple[np.ndarray, np.ndarray, float]:
    """A rim whose vertex v = (0, 0) has a 90° corner with front edges of length 1, and a front
    segment e1-e2 across its bisector at ``height`` steps beyond v's bisector point p: e2
    ``near`` steps to one side of the bisector, e1 ``far`` to the other. Returns the rim, p and
    the step d at v."""
    d = 1.0  # the step at v, with front edges of length 1 and the target UNIT_STEP_TARGET
    p = d * np.array([math.sqrt(0.5), math.sqrt(0.5)])
    centre = p + height * d * p / np.linalg.norm(p)
    along = np.array([math.sqrt(0.5), -math.sqrt(0.5)])
    e1, e2 = centre + far * d * along, centre - near * d * along
    return np.array([[0.0, 0.0], [1.0, 0.0], e1, e2, [0.0, 1.0]]), p, d


def _first_step(rim: np.ndarray, d: float, options: core.FillOptions) -> Front:
    front = Front(rim, UNIT_STEP_TARGET, options)
    assert front.step_length(0) == pytest.approx(d)
    assert front.advance(0)
    return front


def test_threshold_circle_connects_instead_of_leaving_an_unconnected_point():
    # p lands 0.45 L from the front segment e1-e2, whose endpoints both lie outside the threshold
    # circle (radius 0.6 L); the segment runs on 1.5 L past p, so the triangle p would later make
    # with it is a sliver
    rim, p, d = _crowded_corner(0.45, 0.5, 1.5)
    off = _first_step(rim, d, _without(threshold_circle=core.ThresholdCircle(enabled=False)))
    # the defect: a new point near the front segment, connected to neither of its ends, and the
    # sliver it leaves to come
    assert len(off.px) == len(rim) + 1
    new = (off.px[-1], off.py[-1])
    assert point_segment_distance(new, tuple(rim[2]), tuple(rim[3])) < 0.6 * d
    assert all(3 not in t and 2 not in t for t in off.triangles)
    assert math.degrees(min_angle(new, tuple(rim[2]), tuple(rim[3]))) < 20.0

    # on, with every valid snap taken (the default) or only the better ones: the sliver is worse
    for options in (RAW, _without(threshold_circle=core.ThresholdCircle(only_if_better=True))):
        on = _first_step(rim, d, options)
        assert on.counters["threshold_circle"] == 1
        assert len(on.px) == len(rim), "no new point: v connects to the segment's nearest end"
        assert any(3 in t for t in on.triangles)
        assert min(math.degrees(min_angle(*(tuple(rim[i]) for i in t))) for t in on.triangles) > 20.0


def test_threshold_circle_leaves_a_new_point_whose_triangle_to_come_is_well_shaped():
    # a short segment at the same distance: the triangle p would make with it later has
    # angles of 42° and more, and snapping to an end would make a fan with a smaller angle
    rim, p, d = _crowded_corner(0.45, 0.5, 0.5)
    assert math.degrees(min_angle(tuple(p), tuple(rim[2]), tuple(rim[3]))) > 40.0
    better = _first_step(rim, d, _without(threshold_circle=core.ThresholdCircle(only_if_better=True)))
    assert better.counters["threshold_circle"] == 0
    assert len(better.px) == len(rim) + 1, "a new point"
    always = _first_step(rim, d, RAW)
    assert always.counters["threshold_circle"] == 1
    assert len(always.px) == len(rim)
    worst = {name: min(math.degrees(min_angle(*((f.px[i], f.py[i]) for i in t))) for t in f.triangles)
             for name, f in (("better", better), ("always", always))}
    assert worst["better"] > worst["always"]


def _spike_rim() -> np.ndarray:
    """A 25° corner at the origin, and a thin spike of the surrounding mesh hanging from the top
    whose tip reaches into the triangle that cutting that corner would make."""
    a = 0.2 * np.array([math.cos(math.radians(25)), math.sin(math.radians(25))])
    corners = np.array([[0, 0], [0.2, 0], [1.6, 0], [1.6, 1.6], [0.7, 1.6], [0.17, 0.03], [0.6, 1.6],
                        [0, 1.6], [0, 0.6], a])
    return resample(corners, 0.2)


def test_overlap_check_prevents_an_ear_that_covers_part_of_the_front():
    rim = _spike_rim()
    plain = advance_front(rim, 0.2, _without(overlap_check=core.OverlapCheck(enabled=False)))
    # the defect: without the check the front's triangles overlap (their area exceeds the hole's)
    assert "overlap" in check_patch(plain.points, plain.triangles, len(rim))

    eafm = advance_front(rim, 0.2, RAW)
    assert eafm.error == ""
    assert check_patch(eafm.points, eafm.triangles, len(rim)) == ""
    assert eafm.counters["overlap_check"] >= 1


def test_overlap_check_off_is_caught_before_anything_is_returned():
    v, f, loop = ring_mesh(_spike_rim(), offset=0.004)  # thin: the spike is narrow
    result = core.fill_holes(v, f, loops=[loop], options=core.FillOptions.plain_afm())
    assert result.holes[0].status == core.FAILED
    assert len(result.triangles) == 0, "an overlapping patch is never returned"
    eafm = core.fill_holes(v, f, loops=[loop])
    assert eafm.holes[0].status == core.FILLED


RIMS = [circle(n, noise=0.15, seed=n) for n in (24, 40, 60, 80)] + [
    star(60, depth=0.5, spikes=5), star(100, depth=0.3, spikes=7), comb(), comb(gap=0.3),
    spiral(), spiral(width=0.3, spacing=0.2), slot(4.0, 0.5, 0.2),
]


def _skinny_triangles(options: core.FillOptions) -> int:
    # one edge length over each hole, as in the thesis: a patch graded to the rim
    # (sizing="rim", core.sizing) meets the front's narrow places with shorter steps and makes
    # the situation this correction is for less often
    options = replace(options, sizing="uniform")
    skinny = 0
    for rim in RIMS:
        for scale in (1.0, 0.6):
            v, f, loop = ring_mesh(rim)
            result = core.fill_holes(v, f, loops=[loop], options=replace(options, edge_length_scale=scale))
            assert result.holes[0].status == core.FILLED
            angles = core.triangle_angles(np.vstack([v, result.vertices]), result.triangles).min(axis=1)
            skinny += int((angles < 20.0).sum())
    return skinny


def test_boundary_guard_removes_skinny_triangles_near_the_front():
    off_count = _skinny_triangles(_without(boundary_guard=core.BoundaryGuard(enabled=False)))
    on_count = _skinny_triangles(RAW)
    assert off_count > 15, "the situation did not arise: the test lost its point"
    assert on_count * 2 < off_count


def test_boundary_guard_moves_a_point_too_close_to_the_front_to_the_bisection_point():
    # the bisector point p lands 0.2 L from a long front edge with no active point nearby
    d = 1.0
    p = d * np.array([math.sqrt(0.5), math.sqrt(0.5)])
    centre = p + 0.2 * d * p / np.linalg.norm(p)
    along = np.array([math.sqrt(0.5), -math.sqrt(0.5)])
    rim = np.array([[0.0, 0.0], [1.0, 0.0], centre + 1.6 * d * along, centre - 1.6 * d * along, [0.0, 1.0]])
    opts = _without(threshold_circle=core.ThresholdCircle(enabled=False))
    front = Front(rim, UNIT_STEP_TARGET, opts)
    assert front.step_length(0) == pytest.approx(d)
    proposed = front.ray_point(0, 0.5, front.angle(0), d)
    candidates = front.point_candidates(0, proposed, d)
    kinds = [counter for _, counter in candidates]
    assert "boundary_guard_bisection" in kinds and None not in kinds
    bisected = candidates[kinds.index("boundary_guard_bisection")][0][0]
    assert not isinstance(bisected, int)
    assert math.dist(bisected, (0.0, 0.0)) < 0.6 * math.dist(proposed, (0.0, 0.0))

    unguarded = Front(rim, UNIT_STEP_TARGET, _without(threshold_circle=core.ThresholdCircle(enabled=False),
                                         boundary_guard=core.BoundaryGuard(enabled=False)))
    assert unguarded.point_candidates(0, proposed, d) == [([proposed], None)]


def test_all_corrections_off_is_plain_afm():
    plain = core.FillOptions.plain_afm()
    assert not (plain.threshold_circle.enabled or plain.overlap_check.enabled or plain.boundary_guard.enabled)
    assert plain.ear_split_min_angle_deg == 0.0, "no front rule beyond Zhao's either"
    assert not (plain.chord_split or plain.overhung_planes or plain.circle_frame), "nor fallbacks"
    v, f, loop = ring_mesh(circle(40, noise=0.1))
    result = core.fill_holes(v, f, loops=[loop], options=plain)
    assert result.holes[0].status == core.FILLED
    assert sum(result.holes[0].corrections.values()) == 0
