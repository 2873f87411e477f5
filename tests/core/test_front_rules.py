"""Rules of the front beyond the thesis's three corrections."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from checks import assert_disk_closing
from holes import circle, ring_mesh

import core
from core.quality import triangle_angles


def _spiked_rim() -> np.ndarray:
    """A round rim with one sharp corner (44°) between a short edge and a long one."""
    rim = circle(24)
    rim[0] *= 1.6
    rim[1] = rim[0] + 0.1 * (rim[1] - rim[0]) / np.linalg.norm(rim[1] - rim[0])
    return rim


def _angles_at_corner(options: core.FillOptions) -> tuple[core.HoleReport, float]:
    v, f, loop = ring_mesh(_spiked_rim())
    result = core.fill_holes(v, f, loops=[loop], options=options)
    assert_disk_closing(result.triangles, loop)
    at_corner = result.triangles[(result.triangles == 0).any(axis=1)]
    return result.holes[0], float(triangle_angles(np.vstack([v, result.vertices]), at_corner).min())


def test_a_sharp_corner_between_uneven_edges_is_split_instead_of_closed_by_a_sliver() -> None:
    off, corner_off = _angles_at_corner(core.FillOptions(ear_split_min_angle_deg=0.0))
    on, corner_on = _angles_at_corner(core.FillOptions())
    assert off.fallbacks["ear_split"] == 0
    assert corner_off < 8.0, "the situation did not arise: the test lost its point"
    assert on.fallbacks["ear_split"] == 1
    assert corner_on > 11.0
    assert on.min_angle_deg > off.min_angle_deg + 2.0


def test_the_ear_split_option_is_checked() -> None:
    with pytest.raises(ValueError, match="ear_split_min_angle_deg"):
        core.FillOptions(ear_split_min_angle_deg=-1.0)


@pytest.mark.parametrize("points", [12, 60])
def test_planes_that_see_the_rim_faces_from_behind_are_frames_only_where_nothing_else_is(points) -> None:
    # a flat round rim (no developed frame: its normals are unknown) whose faces round it face
    # down in 4 of 10 places: the only plane that shows it as a polygon sees them from behind
    rim = np.column_stack([circle(points), np.zeros(points)])
    up = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    faces = np.stack([up[[0, 2, 1]] if k < 4 else up for k in range(10)]) + 2.0
    no_normals = np.zeros((points, 3))
    frames = list(core.frame.hole_frames(rim, np.array([0.0, 0.0, 1.0]), no_normals, faces))
    if points > core.frame.OVERHUNG_MAX_EDGES:
        assert frames == []
    else:
        assert [(f.kind, f.overhung) for f in frames] == [("vector_area", True)]
    assert list(core.frame.hole_frames(rim, np.array([0.0, 0.0, 1.0]), no_normals, faces, overhung=False)) == []
    # with every face up the same plane is an ordinary frame, and no overhung one comes after it
    upright = list(core.frame.hole_frames(rim, np.array([0.0, 0.0, 1.0]), no_normals, np.stack([up] * 10)))
    assert [(f.kind, f.overhung) for f in upright] == [("vector_area", False)]


def test_frames_are_made_only_as_far_as_they_are_asked_for() -> None:
    # a flat round rim: its first frame (the vector area's plane) is the one a fill uses
    rim = np.column_stack([circle(16), np.zeros(16)])
    calls = []

    def normals() -> np.ndarray:
        calls.append(1)
        return np.tile([0.0, 0.0, 1.0], (len(rim), 1))

    frames = core.frame.hole_frames(rim, np.array([0.0, 0.0, 1.0]), normals)
    assert frames and frames[0].kind == "vector_area"
    assert calls == []  # the rim normals are for a developed frame, which nobody asked for yet
    kinds = [f.kind for f in frames]  # asking for all of them makes the rest
    assert kinds[0] == "vector_area" and kinds[-1] == "developed" and calls == [1]
    assert len(frames) == len(kinds) and frames[-1].kind == "developed"
    # the same frames as made all at once (a fresh sequence, read in one go)
    again = list(core.frame.hole_frames(rim, np.array([0.0, 0.0, 1.0]), normals))
    assert [f.kind for f in again] == kinds
    assert all(np.array_equal(a.uv, b.uv) for a, b in zip(again, frames, strict=True))


def test_a_plane_that_folds_a_steep_stretch_into_a_sharp_corner_is_tried_last(monkeypatch):
    # a 50-edge hole on Franke's F1 (tests/core/data, made by the benchmark's scaling case): the
    # plane of the rim faces' normals shows a 5° corner where the rim turns by 107° or more in
    # space; an ear over that "corner" is a 6° sliver in space
    data = np.load(Path(__file__).parent / "data" / "franke_f1_50_edges.npz")
    v, f, loop = data["vertices"], data["triangles"], data["loop"]
    hole = core.fill_holes(v, f, loops=[loop]).holes[0]
    assert hole.status == core.FILLED and hole.min_angle_deg > 20.0
    # the front's own triangles (edge flips in space may later remove the sliver, depending on
    # how the fairing placed the vertices around it)
    as_laid = core.FillOptions(flip_edges=False)
    assert core.fill_holes(v, f, loops=[loop], options=as_laid).holes[0].min_angle_deg > 15.0
    monkeypatch.setattr(core.frame, "SQUASHED_2D", 0.0)  # every plane in its first order
    folded = core.fill_holes(v, f, loops=[loop], options=as_laid).holes[0]
    assert folded.min_angle_deg < 10.0
