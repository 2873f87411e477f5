"""EAFM Hole Fill, the Blender extension's entry point (the code lives in ``eafm_addon``).

Blender imports this file as a package (``bl_ext.<repository>.eafm_hole_fill``). pytest, run in a
checkout, imports it too, as the package of the tests' folder; in a checkout whose folder name is
no valid package name (``tmp.x1y2``) it gets no package, and then there is nothing to register.
"""

if __package__:
    from .eafm_addon import register, unregister

    __all__ = ["register", "unregister"]
