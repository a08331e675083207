"""Where a user finds orientkit: the "Orient" sidebar tab (3D Viewport, Graph Editor, Dope Sheet)
with its Bake, Repair and Convert panels, entries in Blender's own menus (so F3 finds every
operator, each once), and the links of the add-on preferences.

The sidebar's settings live on the scene (`Scene.orientkit`, an OrientkitSettings): saved with
the file and undoable like any scene data. An operator started from the sidebar, a menu or F3
takes every option the caller did not set from them (the operators' invoke), and no operator
option carries over from one call to the next.
"""

import bpy
from bpy.props import PointerProperty

from . import bake, live, props
from .options import fitted

# The project's pages, shown in the add-on preferences (bl_info and blender_manifest.toml name
# the same ones).
DOC_URL = "https://github.com/orientkit/orientkit#readme"
TRACKER_URL = "https://github.com/orientkit/orientkit/issues"


class OrientkitSettings(bpy.types.PropertyGroup):
    """The sidebar's settings of one scene: the options each job's sidebar holds
    (jobs.sidebar_settings), made from their declarations."""

    __annotations__ = props.settings_properties()


class OrientkitPreferences(bpy.types.AddonPreferences):
    """Links only: every setting is the scene's (OrientkitSettings)."""

    bl_idname = __package__

    def draw(self, context):
        row = self.layout.row()
        row.operator("wm.url_open", text="Documentation", icon="HELP").url = DOC_URL
        row.operator("wm.url_open", text="Report a Bug", icon="URL").url = TRACKER_URL


def _comparison_buttons(layout):
    for identifier, name, _ in bake.COMPARISON_METHODS:
        layout.operator("orientkit.bake_rotation", text=f"Bake {name}").method = identifier


class _Sidebar:
    bl_region_type = "UI"
    bl_category = "Orient"


def _split(layout):
    """`layout` with labels beside their values, as Blender's own property panels."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


def draw_bake_range(layout, holder, custom_only=False):
    """The bake's method, range, tolerance and step of `holder` (the scene's settings or the
    operator: the same names); Start and End shown only for a Custom range where `custom_only`,
    else greyed out for the others."""
    _split(layout)
    layout.prop(holder, "method")
    layout.prop(holder, "frame_range")
    custom = holder.frame_range == "CUSTOM"
    if custom or not custom_only:
        col = layout.column(align=True)
        col.enabled = custom
        col.prop(holder, "frame_start")
        col.prop(holder, "frame_end")
    layout.prop(holder, "tolerance")
    row = layout.row()
    row.enabled = not fitted(holder.tolerance)
    row.prop(holder, "step")


def draw_bake_options(layout, holder):
    """The bake's other options of `holder` (as draw_bake_range's)."""
    _split(layout)
    layout.prop(holder, "timing")
    row = layout.row()
    row.enabled = fitted(holder.tolerance)
    row.prop(holder, "original_keys")
    layout.prop(holder, "keep_original")
    layout.prop(holder, "keep_spins")


class _Main(_Sidebar):
    bl_label = "Orientkit"

    def draw(self, context):
        self.layout.label(text="Selected objects or pose bones")


class _Bake(_Sidebar):
    bl_label = "Bake"

    def draw(self, context):
        layout = self.layout
        draw_bake_range(layout, context.scene.orientkit, custom_only=True)
        layout.operator("orientkit.bake_rotation", icon="ACTION")
        layout.operator("orientkit.slerp_keys", icon="IPO_BEZIER")
        _live_rows(layout, context)


def _active_owner(context):
    if context.mode == "POSE":
        return context.active_pose_bone
    return context.active_object


# Shown under the Live buttons: every tool that edits a live owner's curves (a handle drag,
# Smooth, Handle Type, ...) ends in a refit, which writes the handles again.
LIVE_HANDLES_NOTE = "Handles of live curves belong to orientkit"


def _live_rows(layout, context):
    """Live on/off for the selection, who owns the handles of live curves, the active owner's
    state and the last problem found."""
    row = layout.row(align=True)
    row.operator("orientkit.slerp_live", text="Live On", icon="PLAY").enable = True
    row.operator("orientkit.slerp_live", text="Live Off", icon="PAUSE").enable = False
    layout.label(text=LIVE_HANDLES_NOTE, icon="INFO")
    owner = _active_owner(context)
    if owner is not None and getattr(owner, "rotation_mode", None) is not None:
        state = "on" if live.is_live(owner) else "off"
        layout.label(text=f"Live: {state} ({owner.name})")
    if live.LAST_PROBLEM[0]:
        layout.label(text=live.LAST_PROBLEM[0], icon="ERROR")


class _BakeOptions(_Sidebar):
    bl_label = "Options"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        draw_bake_options(self.layout, context.scene.orientkit)


class _Compare(_Sidebar):
    bl_label = "Compare"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        col = self.layout.column(align=True)
        col.label(text="Textbook methods, for comparison")
        _comparison_buttons(col)


class _Repair(_Sidebar):
    bl_label = "Repair"

    def draw(self, context):
        settings = context.scene.orientkit
        layout = _split(self.layout)
        layout.prop(settings, "scale_tolerance")
        col = layout.column(align=True)
        col.operator("orientkit.orthonormalize", text="Orthonormalize (Nearest)").method = "NEAREST"
        col.operator("orientkit.orthonormalize", text="Orthonormalize (Cross)").method = "CROSS"
        layout.operator("orientkit.clean_quaternions")


class _Convert(_Sidebar):
    bl_label = "Convert"

    def draw(self, context):
        settings = context.scene.orientkit
        layout = _split(self.layout)
        layout.prop(settings, "convert_mode")
        layout.prop(settings, "convert_tolerance")
        layout.operator("orientkit.convert_rotation_mode").mode = settings.convert_mode


# One set of panels per editor: a main panel and its sub-panels (bl_parent_id).
_EDITORS = (("view3d", "VIEW_3D"), ("graph", "GRAPH_EDITOR"), ("dopesheet", "DOPESHEET_EDITOR"))
_PARTS = (("bake", _Bake), ("bake_options", _BakeOptions), ("compare", _Compare))
_PARTS += (("repair", _Repair), ("convert", _Convert))


def _panels():
    panels = []
    for suffix, space in _EDITORS:
        main = f"ORIENTKIT_PT_{suffix}"
        panels.append(
            type(main, (_Main, bpy.types.Panel), {"bl_space_type": space, "bl_idname": main})
        )
        for part, base in _PARTS:
            parent = f"ORIENTKIT_PT_{suffix}_bake" if part == "bake_options" else main
            name = f"ORIENTKIT_PT_{suffix}_{part}"
            attributes = {"bl_space_type": space, "bl_idname": name, "bl_parent_id": parent}
            panels.append(type(name, (base, bpy.types.Panel), attributes))
    return tuple(panels)


# F3 searches Blender's menus: each entry there is one search result. So the menus hold one Bake
# Rotation entry (its Method option, in the redo panel, offers the textbook methods too); the
# one-click textbook bakes are buttons of the sidebar's Compare panel only.


def _animation_entries(self, context):
    layout = self.layout
    layout.separator()
    layout.operator("orientkit.bake_rotation")
    layout.operator("orientkit.slerp_keys")
    layout.operator("orientkit.slerp_live", text="Live Slerp Keys On").enable = True
    layout.operator("orientkit.slerp_live", text="Live Slerp Keys Off").enable = False
    layout.operator("orientkit.clean_quaternions")
    layout.operator_menu_enum("orientkit.convert_rotation_mode", "mode")


def _repair_entries(self, context):
    layout = self.layout
    layout.separator()
    layout.operator(
        "orientkit.orthonormalize", text="Orthonormalize Rotation (Nearest)"
    ).method = "NEAREST"
    layout.operator(
        "orientkit.orthonormalize", text="Orthonormalize Rotation (Cross)"
    ).method = "CROSS"


def _channel_entries(self, context):
    """The jobs on the selected channels (the Graph Editor's and Dope Sheet's Channel menus)."""
    layout = self.layout
    layout.separator()
    layout.operator("orientkit.bake_rotation")
    layout.operator("orientkit.slerp_keys")
    layout.operator("orientkit.clean_quaternions")
    layout.operator_menu_enum("orientkit.convert_rotation_mode", "mode")


# Blender's menus that get orientkit's entries (each exists under these names in 3.4, 4.2, 4.5,
# 5.0 and 5.3: their bl_ui/space_graph.py and space_dopesheet.py): Object ▸ Animation (Pose
# Mode shows the same menu as Pose ▸ Animation), the Graph Editor's and the Dope Sheet's Key
# and Channel menus (there the operators act on the selected channels, channels.py), and
# Object ▸ Apply / Pose ▸ Apply for the repairs.
MENUS = (
    ("VIEW3D_MT_object_animation", _animation_entries),
    ("GRAPH_MT_key", _animation_entries),
    ("DOPESHEET_MT_key", _animation_entries),
    ("GRAPH_MT_channel", _channel_entries),
    ("DOPESHEET_MT_channel", _channel_entries),
    ("VIEW3D_MT_object_apply", _repair_entries),
    ("VIEW3D_MT_pose_apply", _repair_entries),
)

classes = (OrientkitSettings, OrientkitPreferences, *_panels())


def register():
    """After the classes: the scene's settings and the menu entries."""
    bpy.types.Scene.orientkit = PointerProperty(
        type=OrientkitSettings, name="Orientkit", description="The Orient sidebar's settings"
    )
    for menu, draw in MENUS:
        getattr(bpy.types, menu).append(draw)


def unregister():
    """Before the classes."""
    for menu, draw in MENUS:
        getattr(bpy.types, menu).remove(draw)
    del bpy.types.Scene.orientkit
