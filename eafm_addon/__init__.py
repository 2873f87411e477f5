"""The Blender side of EAFM Hole Fill: settings, the operator, the bmesh bridge, the UI.

The geometry lives in ``core`` (no Blender imports); this package stays thin.
"""

from . import icons, keymap, operators, props, ui

_MODULES = (icons, props, operators, ui, keymap)


def register() -> None:
    for module in _MODULES:
        module.register()


def unregister() -> None:
    for module in reversed(_MODULES):
        module.unregister()
