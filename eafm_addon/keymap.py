"""Ctrl+Alt+F in Edit Mode runs Fill Holes (EAFM) (free in Blender's default Mesh keymap)."""

from typing import Any

import bpy

_items: list[tuple[Any, Any]] = []


def register() -> None:
    wm = bpy.context.window_manager
    kc = wm.keyconfigs.addon if wm else None
    if kc:  # None in some background sessions
        km = kc.keymaps.new(name="Mesh", space_type="EMPTY")
        kmi = km.keymap_items.new("mesh.eafm_fill_holes", "F", "PRESS", ctrl=True, alt=True)
        _items.append((km, kmi))


def unregister() -> None:
    for km, kmi in _items:
        km.keymap_items.remove(kmi)
    _items.clear()
