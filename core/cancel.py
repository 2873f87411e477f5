"""Stopping a fill from outside, e.g. when the user presses Esc in Blender.

:func:`core.fill_holes` takes ``cancel``, a function without arguments that returns ``True`` once
the caller wants the fill to stop. The engine asks it between holes and at checkpoints inside
the long steps of one hole (every few dozen front steps, every front of the sparse solver,
every relaxation block): measured, at most 0.08 s between two checks on a 500-edge hole and
2.6 s on a 2,000-edge one (one vectorised sort). It then raises :class:`Cancelled` and returns
nothing: the caller's mesh is as it was.

The check lives in a context variable, so a fill running in a worker thread sees its own
``cancel`` and no other's.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar


class Cancelled(Exception):
    """Raised by :func:`core.fill_holes` when its ``cancel`` returned ``True``; nothing was filled."""


_cancel: ContextVar[Callable[[], bool] | None] = ContextVar("eafm_cancel", default=None)


def checkpoint() -> None:
    """Raise :class:`Cancelled` if the fill under way was asked to stop."""
    ask = _cancel.get()
    if ask is not None and ask():
        raise Cancelled("the fill was cancelled")


@contextmanager
def watching(cancel: Callable[[], bool] | None) -> Iterator[None]:
    """Let :func:`checkpoint` ask ``cancel`` while the block runs (``None``: never stop)."""
    token = _cancel.set(cancel)
    try:
        yield
    finally:
        _cancel.reset(token)
