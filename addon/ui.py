"""The "Orient" sidebar tab (3D Viewport, Graph Editor, Dope Sheet) and the add-on preferences."""

import bpy
from bpy.props import EnumProperty, IntProperty

from .operators import METHOD_ITEMS, MODE_ITEMS


class OrientkitPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    default_method: EnumProperty(name="Default Method", items=METHOD_ITEMS, default="SLERP")
    default_step: IntProperty(name="Default Step", default=1, min=1)
    convert_mode: EnumProperty(name="Convert To", items=MODE_ITEMS, default="QUATERNION")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "default_method")
        layout.prop(self, "default_step")


def preferences(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon is not None else None


class _OrientPanel:
    bl_region_type = "UI"
    bl_category = "Orient"
    bl_label = "orientkit"

    def draw(self, context):
        prefs = preferences(context)
        layout = self.layout
        col = layout.column(align=True)
        col.label(text="Bake")
        if prefs is not None:
            col.prop(prefs, "default_method", text="")
            col.prop(prefs, "default_step")
            op = col.operator("orientkit.bake_rotation")
            op.method = prefs.default_method
            op.step = prefs.default_step
        else:
            col.operator("orientkit.bake_rotation")
        col = layout.column(align=True)
        col.label(text="Repair")
        col.operator("orientkit.orthonormalize", text="Nearest Rotation").method = "NEAREST"
        col.operator("orientkit.orthonormalize", text="Cross Products").method = "CROSS"
        col.operator("orientkit.clean_quaternions")
        col = layout.column(align=True)
        col.label(text="Convert")
        if prefs is not None:
            col.prop(prefs, "convert_mode", text="")
            col.operator("orientkit.convert_rotation_mode").mode = prefs.convert_mode


class ORIENTKIT_PT_view3d(_OrientPanel, bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_idname = "ORIENTKIT_PT_view3d"


class ORIENTKIT_PT_graph(_OrientPanel, bpy.types.Panel):
    bl_space_type = "GRAPH_EDITOR"
    bl_idname = "ORIENTKIT_PT_graph"


class ORIENTKIT_PT_dopesheet(_OrientPanel, bpy.types.Panel):
    bl_space_type = "DOPESHEET_EDITOR"
    bl_idname = "ORIENTKIT_PT_dopesheet"


classes = (OrientkitPreferences, ORIENTKIT_PT_view3d, ORIENTKIT_PT_graph, ORIENTKIT_PT_dopesheet)
