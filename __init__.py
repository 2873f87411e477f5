"""EAFM Hole Fill, the Blender extension's entry point (the code lives in ``eafm_addon``)."""

from .eafm_addon import register, unregister

__all__ = ["register", "unregister"]
