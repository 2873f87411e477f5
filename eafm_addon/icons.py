"""The sidebar's custom icons (``icons/*.png``, drawn by tests/tools/make_icons.py), as a preview collection."""

from pathlib import Path
from typing import Any

import bpy
import bpy.utils.previews

ICON_DIR = Path(__file__).resolve().parents[1] / "icons"  # the extension root's icons/
NAMES = ("threshold_circle", "overlap_check", "boundary_guard")

_previews: Any = None


def icon_id(name: str) -> int:
    """Icon id for ``layout.label(icon_value=...)``; 0 (no icon) if not loaded."""
    if _previews is None or name not in _previews:
        return 0
    return int(_previews[name].icon_id)


def register() -> None:
    global _previews
    _previews = bpy.utils.previews.new()
    for name in NAMES:
        _previews.load(name, str(ICON_DIR / f"{name}.png"), "IMAGE")


def unregister() -> None:
    global _previews
    if _previews is not None:
        bpy.utils.previews.remove(_previews)
        _previews = None
