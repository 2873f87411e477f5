"""The Fill Holes (EAFM) operator: Edit Mode, every mesh in the mode, one undo step, one report line.

Invoked from the user interface, the fill computes in a worker thread (:class:`bridge.FillJob`)
and Esc cancels it; executed (scripts' default, ``EXEC_DEFAULT``) or in background mode it runs
at once.
"""

from __future__ import annotations  # no property annotations in this module's classes

import traceback
from typing import TYPE_CHECKING, Any

import bpy

from . import bridge, props

if TYPE_CHECKING:
    from bpy.stub_internal.rna_enums import OperatorReturnItems
else:
    OperatorReturnItems = str


#: Seconds between two looks at a fill running in the background (progress, Esc, done).
TIMER_STEP = 0.1


class MESH_OT_eafm_fill_holes(bpy.types.Operator):
    """Fill the holes touched by the selection (every hole if nothing is selected) with an EAFM patch; Esc cancels"""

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
        begun = self._begin(context)
        if begun is None:
            return {"CANCELLED"}
        prepared, options = begun
        wm = context.window_manager
        if wm is not None:
            wm.progress_begin(0, 1000)
        try:
            results = []
            for number, item in enumerate(prepared):

                def progress(done: int, total: int, number: int = number) -> None:
                    if wm is not None:
                        share = (number + (done / total if total else 1.0)) / len(prepared)
                        wm.progress_update(int(1000 * share))

                results.append(bridge.compute_fill(item, options, progress))
        except Exception as exc:  # (every object is computed before any is written)
            self._report_error(exc)
            return {"CANCELLED"}
        finally:
            if wm is not None:
                wm.progress_end()
        return self._write(context, list(zip(prepared, results, strict=True)))

    def invoke(self, context: bpy.types.Context, event: bpy.types.Event) -> set[OperatorReturnItems]:
        """Interactive use: the fill runs in a worker thread while Blender stays live; Esc cancels
        it and leaves the mesh as it was. Without a window (background mode) it runs at once."""
        wm = context.window_manager
        if bpy.app.background or context.window is None or wm is None:
            return self.execute(context)
        begun = self._begin(context)
        if begun is None:
            return {"CANCELLED"}
        prepared, options = begun
        if not any(item.loops for item in prepared):
            return self._conclude(context, [item.run for item in prepared])
        self._job = bridge.FillJob(prepared, options).start()
        wm.modal_handler_add(self)
        self._timer = wm.event_timer_add(TIMER_STEP, window=context.window)
        wm.progress_begin(0, 1000)
        self._show_status(context)
        return {"RUNNING_MODAL"}

    def modal(self, context: bpy.types.Context, event: bpy.types.Event) -> set[OperatorReturnItems]:
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
        if event.type != "TIMER" or not job.done:
            if event.type == "TIMER":
                self._show_status(context)
            return {"RUNNING_MODAL"}  # (every other event waits: the mesh must not change meanwhile)
        self._end_modal(context)
        try:
            pairs = job.results()
        except Exception as exc:
            self._report_error(exc)
            return {"CANCELLED"}
        if pairs is None:
            message = "cancelled; the mesh is unchanged"
            props.scene_settings(context).last_summary = message
            self.report({"WARNING"}, f"Fill Holes (EAFM): {message}")
            return {"CANCELLED"}
        return self._write(context, pairs)

    def cancel(self, context: bpy.types.Context) -> None:
        """Blender ends the modal run itself (a file loaded, the window closed): stop the worker
        and tidy up; nothing is written."""
        job = getattr(self, "_job", None)
        if job is not None:
            job.cancel()
            self._end_modal(context)
            job.wait(1.0)

    def _write(self, context: bpy.types.Context,
               pairs: list[tuple[bridge.PreparedFill, Any]]) -> set[OperatorReturnItems]:
        """Write every object's result, then conclude; if a write fails, what was written before
        it stays (and gets its undo step: FINISHED) and the error is reported."""
        runs: list[bridge.FillRun] = []
        try:
            for item, result in pairs:
                runs.append(bridge.apply_fill(item, result))
            self._keep_split_normals([item for item, result in pairs if result is not None])
        except Exception as exc:
            self._report_error(exc)
            if runs:  # say what was written all the same (Ctrl+Z takes it back)
                self._conclude(context, runs)
                names = ", ".join(item.obj.name for item, _ in pairs[:len(runs)])
                self.report({"WARNING"}, f"Fill Holes (EAFM): only {names} filled before the error")
            return {"FINISHED"} if runs else {"CANCELLED"}
        return self._conclude(context, runs)

    @staticmethod
    def _keep_split_normals(items: list[bridge.PreparedFill]) -> None:
        """Custom split normals are set outside Edit Mode only: leave it for a moment, set the
        old corners' normals of the objects that have them back, and return."""
        keep = [(item.obj, before) for item in items if (before := item.split_normals) is not None]
        if not keep or bpy.context.mode != "EDIT_MESH":
            return
        bpy.ops.object.mode_set(mode="OBJECT")
        try:
            for obj, before in keep:
                bridge.keep_split_normals(bridge.mesh_of(obj), before)
        finally:
            bpy.ops.object.mode_set(mode="EDIT")

    def _show_status(self, context: bpy.types.Context) -> None:
        job = self._job
        wm = context.window_manager
        if wm is not None:
            wm.progress_update(int(1000 * job.progress))
        if context.workspace is not None:
            context.workspace.status_text_set(
                f"Fill Holes (EAFM): {job.holes_done} of {job.holes_total} holes done — Esc to cancel"
            )

    def _end_modal(self, context: bpy.types.Context) -> None:
        wm = context.window_manager
        if wm is not None:
            wm.event_timer_remove(self._timer)
            wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def _begin(self, context: bpy.types.Context) -> tuple[list[bridge.PreparedFill], Any] | None:
        """Settings and every object read, or ``None`` after an error report (nothing changed)."""
        settings = props.scene_settings(context)
        # Start from the scene's settings (the sidebar), except for options the caller set; the
        # redo panel then re-runs with every option set.
        props.fill_unset(self, settings)
        try:
            options = props.to_options(self)
        except ValueError as exc:
            self.report({"ERROR"}, f"Fill Holes (EAFM): invalid settings: {exc}")
            return None
        objects = [ob for ob in context.objects_in_mode_unique_data if ob.type == "MESH"]
        if not objects:
            self.report({"ERROR"}, "Fill Holes (EAFM): no mesh object in Edit Mode")
            return None
        try:  # refuse before filling any, so that no object is left half done
            for ob in objects:
                bridge.check_object(ob)
            prepared = [bridge.prepare_fill(ob, selection_only=True) for ob in objects]
            bridge.leave_unselected_objects(prepared)
        except Exception as exc:
            self._report_error(exc)
            return None
        return prepared, options

    def _report_error(self, exc: Exception) -> None:
        if isinstance(exc, bridge.FillError):
            self.report({"ERROR"}, f"Fill Holes (EAFM): {exc}")
        else:  # a bug: keep Blender usable, leave the details in the console
            traceback.print_exception(exc)
            self.report({"ERROR"}, f"Fill Holes (EAFM) failed: {type(exc).__name__}: {exc} (see the console)")

    def _conclude(self, context: bpy.types.Context, runs: list[bridge.FillRun]) -> set[OperatorReturnItems]:
        """Remember the settings, show the correction counts and report one line."""
        settings = props.scene_settings(context)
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
        line = bridge.summarize(results) + bridge.left_alone(runs) + bridge.turned_note(runs)
        if len(runs) > 1:
            line = f"{len(runs)} objects: {line}"
        settings.last_summary = line
        filled = sum(r.filled for r in results)
        self.report({"INFO"} if filled else {"WARNING"}, f"Fill Holes (EAFM): {line}")
        return {"FINISHED"}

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
