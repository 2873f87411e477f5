"""Sidebar tab (Edit Mode), one sub-panel per EAFM correction, and the Mesh > Clean Up menu entry."""

from typing import Any

import bpy

from . import icons, props
from .operators import MESH_OT_eafm_fill_holes

TAB = "EAFM"


def draw_settings(layout: bpy.types.UILayout, settings: Any, *, redo: bool = False) -> None:
    """The options, for the redo panel (``redo``) or the main panel (corrections in sub-panels)."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    col = layout.column()
    col.prop(settings, "edge_length_mode")
    sub = col.column()
    sub.active = settings.edge_length_mode == "ABSOLUTE"
    sub.prop(settings, "target_edge_length")
    col.prop(settings, "edge_length_scale")
    col.prop(settings, "interior")
    col = layout.column()
    col.prop(settings, "fairing")
    sub = col.column()
    sub.active = settings.fairing != "none"
    sub.prop(settings, "fairing_weights")
    col.prop(settings, "flip_edges")
    col = layout.column()
    col.prop(settings, "weld_pinches")
    col.prop(settings, "join_islands")
    col.prop(settings, "max_hole_edges")
    col.prop(settings, "skip_outer_border")
    if not redo:
        return
    for draw_header, draw_body in (
        (VIEW3D_PT_eafm_threshold_circle.header, VIEW3D_PT_eafm_threshold_circle.body),
        (VIEW3D_PT_eafm_overlap_check.header, VIEW3D_PT_eafm_overlap_check.body),
        (VIEW3D_PT_eafm_boundary_guard.header, VIEW3D_PT_eafm_boundary_guard.body),
    ):
        box = layout.box()
        draw_header(box.row(), settings)
        draw_body(box.column(), settings)


class _SidebarPanel(bpy.types.Panel):
    """Base of the tab's panels (not registered itself)."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = TAB
    bl_context = "mesh_edit"

    def _layout(self) -> bpy.types.UILayout:
        if self.layout is None:
            raise RuntimeError("panel drawn without a layout")
        return self.layout


class VIEW3D_PT_eafm_fill_holes(_SidebarPanel):
    bl_label = "Fill Holes (EAFM)"

    def draw(self, context: bpy.types.Context) -> None:
        settings = props.scene_settings(context)
        layout = self._layout()
        layout.operator(MESH_OT_eafm_fill_holes.bl_idname, icon="MESH_GRID")
        layout.label(text="Selected holes, or all if nothing is selected")
        draw_settings(layout, settings)
        if settings.last_summary:
            box = layout.box()
            box.label(text="Last Run", icon="INFO")
            for part in settings.last_summary.split("; "):
                box.label(text=part)


class _CorrectionPanel(_SidebarPanel):
    """Base of the three correction sub-panels: a switch and an icon in the header."""

    bl_parent_id = "VIEW3D_PT_eafm_fill_holes"
    bl_options = {"DEFAULT_CLOSED"}
    switch = ""  # the FillSettings property that turns the correction on
    icon = ""  # the icon's name in icons/

    @classmethod
    def header(cls, layout: bpy.types.UILayout, settings: Any) -> None:
        layout.prop(settings, cls.switch, text="")
        layout.label(text=cls.bl_label, icon_value=icons.icon_id(cls.icon))

    @classmethod
    def body(cls, layout: bpy.types.UILayout, settings: Any) -> None:
        raise NotImplementedError

    def draw_header(self, context: bpy.types.Context) -> None:
        self.header(self._layout(), props.scene_settings(context))

    def draw(self, context: bpy.types.Context) -> None:
        settings = props.scene_settings(context)
        layout = self._layout()
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        col.active = bool(getattr(settings, self.switch))
        self.body(col, settings)
        if settings.last_summary:
            uses = getattr(settings, f"last_{self.switch}_uses")
            layout.label(text=f"Last run: acted {uses} times")


class VIEW3D_PT_eafm_threshold_circle(_CorrectionPanel):
    bl_label = "Threshold Circle"
    switch = "threshold_circle"
    icon = "threshold_circle"

    @classmethod
    def body(cls, layout: bpy.types.UILayout, settings: Any) -> None:
        layout.prop(settings, "threshold_radius_factor")
        layout.prop(settings, "threshold_only_if_better")
        layout.label(text="Keeps new points away from the front")


class VIEW3D_PT_eafm_overlap_check(_CorrectionPanel):
    bl_label = "Overlap Check"
    switch = "overlap_check"
    icon = "overlap_check"

    @classmethod
    def body(cls, layout: bpy.types.UILayout, settings: Any) -> None:
        layout.label(text="Circumcircle search: no overlapping triangles")


class VIEW3D_PT_eafm_boundary_guard(_CorrectionPanel):
    bl_label = "Boundary Guard"
    switch = "boundary_guard"
    icon = "boundary_guard"

    @classmethod
    def body(cls, layout: bpy.types.UILayout, settings: Any) -> None:
        layout.prop(settings, "guard_distance_factor")
        layout.prop(settings, "guard_enlarge_factor")
        layout.prop(settings, "guard_max_bisections")


def draw_clean_up_menu(self: Any, context: bpy.types.Context) -> None:
    self.layout.operator(MESH_OT_eafm_fill_holes.bl_idname, text="Fill Holes (EAFM)")


CLASSES = (VIEW3D_PT_eafm_fill_holes, VIEW3D_PT_eafm_threshold_circle, VIEW3D_PT_eafm_overlap_check, VIEW3D_PT_eafm_boundary_guard)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_edit_mesh_clean.append(draw_clean_up_menu)  # type: ignore[arg-type]


def unregister() -> None:
    bpy.types.VIEW3D_MT_edit_mesh_clean.remove(draw_clean_up_menu)  # type: ignore[arg-type]
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
