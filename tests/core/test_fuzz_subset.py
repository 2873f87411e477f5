"""A fixed-seed subset of the fuzz suite (tests/fuzz) and every failure the fuzz has found, as
named regression tests. The full run is ``./dev.sh fuzz`` (see tests/fuzz/run.py --help).

Cases whose failure is an open engine bug are marked ``xfail(strict=True)`` with the bug's name:
when the bug is fixed they pass, strict xfail turns that into a failure, and the mark must go.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from checks import fuzz_run

import core

FUZZ = Path(__file__).resolve().parents[1] / "fuzz"


run = fuzz_run()
generate = run.generate

CHORD = ("BUG chord (front/api): the patch connects two rim vertices already joined by an edge of the mesh, "
         "so an edge gets 3-4 faces and a half-edge is used twice")
INTERSECT = ("BUG intersect (api/fairing): the lifted and faired patch passes through old faces next to the rim; "
             "nothing in the engine tests the patch against the mesh in 3D")

#: The regular subset: seeds 1000..1039; the failing ones with the bug they show.
SUBSET = range(1000, 1040)
KNOWN: dict[int, str] = {}


def _param(seed: int):
    marks = [pytest.mark.xfail(strict=True, reason=KNOWN[seed])] if seed in KNOWN else []
    return pytest.param(seed, marks=marks, id=f"seed{seed}")


@pytest.mark.parametrize("seed", [_param(s) for s in SUBSET])
def test_fuzz_subset(seed: int) -> None:
    outcome = run.run_case(seed)
    assert outcome["problems"] == []


# --------------------------------------------------------------------------- regressions
def _chord(problems: list[str]) -> list[str]:
    return [p for p in problems if p.startswith(("winding", "non-manifold"))]


def _intersect(problems: list[str]) -> list[str]:
    return [p for p in problems if "intersecting" in p]


def _replay(name: str) -> list[str]:
    data = np.load(FUZZ / "regressions" / f"{name}.npz")
    problems, _ = run.fill_and_check(data["vertices"], data["triangles"], json.loads(str(data["options"])))
    return problems


def test_regression_seed11_torus_trace_loops_keyerror_at_a_fin() -> None:
    assert _replay("seed11_torus") == []


def test_regression_seed18_sphere_trace_loops_keyerror_at_a_fin() -> None:
    assert _replay("seed18_sphere") == []


def test_regression_seed28_torus_trace_loops_keyerror_at_a_fin() -> None:
    assert _replay("seed28_torus") == []


def test_regression_seed5076_bunny_turned_faces_and_an_island_joined() -> None:
    # a rim face turned over and an island joined: the patch's winding check named its island
    # faces with the name of the vertex-to-faces table it then read (an IndexError)
    assert run.run_case(5076)["problems"] == []


def test_regression_seed9_terrain_open_chain_at_a_fin_was_cut_into_pieces_and_filled() -> None:
    assert run.run_case(9)["problems"] == []


def test_regression_seed22_sphere_traced_loop_visited_a_pinched_vertex_twice() -> None:
    case = generate.make_case(22)
    from core import trace_loops

    assert all(len(np.unique(lp)) == len(lp) for lp in trace_loops(case.triangles))
    assert run.run_case(22)["problems"] == []


def test_regression_seed42_elephant_duplicate_boundary_half_edge_walked_once() -> None:
    assert run.run_case(42)["problems"] == []


def test_regression_seed24_torus_chord_edge_reused() -> None:
    assert _chord(_replay("seed24_torus")) == []


def test_regression_seed51_torus_patch_caps_an_old_triangle() -> None:
    assert _chord(_replay("seed51_torus")) == []


def test_regression_seed85_sphere_chord_edge_reused() -> None:
    assert _chord(_replay("seed85_sphere")) == []


def test_regression_seed123_torus_chord_edge_reused() -> None:
    assert _chord(_replay("seed123_torus")) == []


def test_regression_seed0_grid_patch_intersects_noisy_rim_faces() -> None:
    assert _intersect(_replay("seed0_grid")) == []


def test_regression_seed110_torus_patch_intersects_rim_faces() -> None:
    assert _intersect(_replay("seed110_torus")) == []


def test_regression_seed168_shark_patch_intersects_rim_faces_without_noise() -> None:
    assert _intersect(run.run_case(168)["problems"]) == []


def test_regression_seed36_torus_two_holes_sharing_rim_vertices_do_not_both_add_their_chord() -> None:
    assert _replay("seed36_torus") == []


def test_regression_seed823_grid_huge_circumcircle_listed_every_grid_cell() -> None:
    """A nearly flat candidate triangle at scale 4e3 has a circumcircle millions of cells wide;
    listing its cells drove a fuzz worker out of memory (MemoryError / the OOM killer)."""
    assert _replay("seed823_grid") == []


def test_front_queries_cost_no_more_than_the_occupied_cells() -> None:
    from core.front import Front
    from core.options import FillOptions

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    front = Front(square, 0.25, FillOptions())
    assert front.nodes_in_box(-1e12, -1e12, 1e12, 1e12) == {0, 1, 2, 3}
    assert front.edges_in_box(-1e12, -1e12, 1e12, 1e12) == {0, 1, 2, 3}
    assert front.nodes_in_box(0.9, 0.9, 1e12, 1e12) == {2}
    # a rim edge 1e4 target lengths long is filed in the cells along it, not its bounding box
    sliver = np.array([[0.0, 0.0], [1e4, 1e4], [0.0, 1.0]])
    front = Front(sliver, 1.0, FillOptions())
    assert max(len(cells) for cells in front.edge_cells.values()) < 1e6
    assert 1 in front.edges_in_box(5000.0, 5000.0, 5000.5, 5000.5)


def test_regression_seed150_a_patch_whose_ear_split_cuts_through_is_made_again_without() -> None:
    """The point an ear split puts into a tight rim corner made the faired patch cut through the
    faces around it, and the hole failed where it fills without the split."""
    case = generate.make_case(150)
    options = core.FillOptions(**case.options) if case.options else core.FillOptions()
    with_split = core.fill_holes(case.vertices, case.triangles, options=options)
    without = core.fill_holes(case.vertices, case.triangles, options=replace(options, ear_split_min_angle_deg=0.0))
    statuses = [h.status for h in without.holes]
    assert core.FILLED in statuses
    assert [h.status for h in with_split.holes] == statuses
    # the retried hole reports the attempt it kept, not both
    for kept, plain in zip(with_split.holes, without.holes, strict=True):
        if kept.fallbacks["ear_split"] == 0:
            assert (kept.corrections, kept.fallbacks) == (plain.corrections, plain.fallbacks)


def test_regression_seed54_grid_a_loose_triangle_was_capped_with_a_second_face_on_it() -> None:
    assert run.run_case(54)["problems"] == []


def test_regression_seed972_elephant_a_chord_part_folded_onto_the_rim_past_the_first_parts_crease() -> None:
    # the first part's two triangles met at 14 degrees; the second part took that crease of the
    # grown mesh as the surface's own and folded to 15 degrees onto an old face
    assert run.run_case(972)["problems"] == []


def test_regression_seed12219_torus_a_border_step_across_an_unmerged_seam_ran_along_a_stray_face() -> None:
    # a zero-area face on the rim shares a corner with one twin of a seam running out of the
    # hole; the weld was refused, and the patch's step across the seam ran the stray face's
    # edge the same way (an edge with two faces running it one way): the hole now fails
    assert _replay("seed12219_torus") == []
    data = np.load(FUZZ / "regressions" / "seed12219_torus.npz")
    result = core.fill_holes(data["vertices"], data["triangles"], options=core.FillOptions(**json.loads(str(data["options"]))))
    assert any(h.reason.startswith(core.api.REASON_ALONG_OLD) for h in result.holes)
