"""Cancelling a fill: ``fill_holes(cancel=...)`` stops between holes and inside a big one."""

from __future__ import annotations

import threading
import traceback

import numpy as np
import pytest
from meshes import grid, remove_faces

import core


def _big_hole():
    """One round hole of about 250 rim edges: lattice interior, dissection solver, relaxation."""
    v, f = grid(130, 130)
    return v, remove_faces(v, f, lambda x, y, z: (x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.3**2)


def _two_holes():
    v, f = grid(30, 30)
    return v, remove_faces(v, f, lambda x, y, z: ((x - 0.3) ** 2 + (y - 0.3) ** 2 < 0.1**2)
                           | ((x - 0.7) ** 2 + (y - 0.7) ** 2 < 0.1**2))


def test_a_cancel_that_is_true_at_once_stops_before_the_first_hole():
    v, f = _two_holes()
    asked = []
    done = []
    with pytest.raises(core.Cancelled):
        core.fill_holes(v, f, cancel=lambda: asked.append(1) or True, progress=lambda k, n: done.append(k))
    assert asked == [1]
    assert done == []


def test_cancel_is_asked_inside_the_long_steps_of_one_hole_and_stops_there():
    v, f = _big_hole()
    lattice = core.FillOptions(lattice_min_triangles=200)  # (the lattice's steps too)
    baseline = core.fill_holes(v, f, options=lattice)
    callers: list[str] = []

    def never() -> bool:
        callers.append(traceback.extract_stack()[-3].name)  # (-1: here, -2: checkpoint)
        return False

    watched = core.fill_holes(v, f, cancel=never, options=lattice)
    # a cancel that never fires changes nothing
    np.testing.assert_array_equal(watched.vertices, baseline.vertices)
    np.testing.assert_array_equal(watched.triangles, baseline.triangles)
    (hole,) = [h for h in baseline.holes if h.status == core.FILLED]  # (the sheet's border stays open)
    assert hole.lattice_triangles > 0
    # asked in the front, in the sparse solver, in the relaxation, not only between holes
    assert {"run", "solve_dissected", "relax_tangentially", "_fill_holes"} <= set(callers)
    for stop_at in (2, len(callers) // 2, len(callers)):
        calls = []
        with pytest.raises(core.Cancelled):
            core.fill_holes(v, f, cancel=lambda: calls.append(1) or len(calls) >= stop_at,  # noqa: B023
                            options=lattice)
        assert len(calls) == stop_at
    # the engine holds no state from a cancelled fill
    again = core.fill_holes(v, f, options=lattice)
    np.testing.assert_array_equal(again.vertices, baseline.vertices)


def test_a_fill_in_another_thread_has_its_own_cancel():
    v, f = _big_hole()
    baseline = core.fill_holes(v, f)
    other_running = threading.Event()
    outcome: dict[str, object] = {}

    def cancelled_fill() -> None:
        def cancel() -> bool:
            return other_running.wait(timeout=30.0)  # true once the other fill is under way
        try:
            core.fill_holes(v, f, cancel=cancel)
            outcome["first"] = "finished"
        except core.Cancelled:
            outcome["first"] = "cancelled"

    def other_fill() -> None:
        def cancel() -> bool:
            other_running.set()
            return False
        outcome["second"] = core.fill_holes(v, f, cancel=cancel)

    threads = [threading.Thread(target=cancelled_fill), threading.Thread(target=other_fill)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120.0)
    assert outcome["first"] == "cancelled"
    second = outcome["second"]
    assert isinstance(second, core.FillResult)
    np.testing.assert_array_equal(second.vertices, baseline.vertices)
    np.testing.assert_array_equal(second.triangles, baseline.triangles)
