"""The Fill Holes (EAFM) operator: Edit Mode, every mesh in the mode, one undo step, one report line."""

from __future__ import annotations  # no property annotations in this module's classes

import traceback
from typing import TYPE_CHECKING, Any

import bpy

from . import bridge, props

if TYPE_CHECKING:
    from bpy.stub_internal.rna_enums import OperatorReturnItems
else:
    OperatorReturnItems = str


class MESH_OT_eafm_fill_holes(bpy.types.Operator):
    """Fill the holes touched by the selection (every hole if nothing is selected) with an EAFM patch"""

    bl_idname = "mesh.eafm_fill_holes"
    bl_label = "Fill Holes (EAFM)"
    bl_options = {"REGISTER", "UNDO"}
    __annotations__ = props.operator_properties()

    @classmethod
    def poll(cls, context: bpy.types.Context) -> bool:
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            cls.poll_message_set("Needs an active mesh object")
            return False
        if context.mode != "EDIT_MESH":
            cls.poll_message_set("Works in Edit Mode on a mesh (Tab)")
            return False
        return True

    def execute(self, context: bpy.types.Context) -> set[OperatorReturnItems]:
        settings = props.scene_settings(context)
        # Start from the scene's settings (the sidebar), except for options the caller set; the
        # redo panel then re-runs with every option set.
        props.fill_unset(self, settings)
        try:
            options = props.to_options(self)
        except ValueError as exc:
            self.report({"ERROR"}, f"Fill Holes (EAFM): invalid settings: {exc}")
            return {"CANCELLED"}
        objects = [ob for ob in context.objects_in_mode_unique_data if ob.type == "MESH"]
        if not objects:
            self.report({"ERROR"}, "Fill Holes (EAFM): no mesh object in Edit Mode")
            return {"CANCELLED"}

        runs = self._fill_all(context, objects, options)
        if runs is None:
            return {"CANCELLED"}

        # Remember what was used, so the sidebar shows the last settings.
        for name in props.SETTING_NAMES:
            if getattr(settings, name) != getattr(self, name):
                setattr(settings, name, getattr(self, name))

        results = [run.result for run in runs]
        uses = bridge.correction_uses(results)
        settings.last_threshold_circle_uses = uses["threshold_circle"]
        settings.last_overlap_check_uses = uses["overlap_check"]
        settings.last_boundary_guard_uses = uses["boundary_guard"]
        if not any(r.holes for r in results):
            message = bridge.nothing_to_fill_message(runs)
            settings.last_summary = message
            self.report({"WARNING"}, f"Fill Holes (EAFM): {message}")
            return {"CANCELLED"}
        line = bridge.summarize(results)
        if len(objects) > 1:
            line = f"{len(objects)} objects: {line}"
        settings.last_summary = line
        filled = sum(r.filled for r in results)
        self.report({"INFO"} if filled else {"WARNING"}, f"Fill Holes (EAFM): {line}")
        return {"FINISHED"}

    def _fill_all(
        self, context: bpy.types.Context, objects: list[bpy.types.Object], options: Any
    ) -> list[bridge.FillRun] | None:
        """Fill every object; ``None`` (after an error report) if one of them failed."""
        wm = context.window_manager
        runs: list[bridge.FillRun] = []
        try:  # refuse before filling any, so that no object is left half done
            for ob in objects:
                bridge.check_object(ob)
        except bridge.FillError as exc:
            self.report({"ERROR"}, f"Fill Holes (EAFM): {exc}")
            return None
        if wm is not None:
            wm.progress_begin(0, 1000)
        try:
            for number, ob in enumerate(objects):

                def progress(done: int, total: int, number: int = number) -> None:
                    if wm is not None:
                        share = (number + (done / total if total else 1.0)) / len(objects)
                        wm.progress_update(int(1000 * share))

                runs.append(bridge.run_fill(ob, options, selection_only=True, progress=progress))
        except bridge.FillError as exc:
            self.report({"ERROR"}, f"Fill Holes (EAFM): {exc}")
            return None
        except Exception as exc:  # a bug: keep Blender usable, leave the details in the console
            traceback.print_exc()
            self.report({"ERROR"}, f"Fill Holes (EAFM) failed: {type(exc).__name__}: {exc} (see the console)")
            return None
        finally:
            if wm is not None:
                wm.progress_end()
        return runs

    def draw(self, context: bpy.types.Context) -> None:
        from . import ui

        if self.layout is not None:
            ui.draw_settings(self.layout, self, redo=True)


CLASSES = (MESH_OT_eafm_fill_holes,)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister() -> None:
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
