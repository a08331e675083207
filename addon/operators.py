"""orientkit's operators: thin wrappers that pick the owners from the context, run a job of
`actions` and report what it did. Errors are reports, never tracebacks."""

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty

from . import actions, native
from .transaction import Transaction

METHOD_ITEMS = (
    ("SLERP", "Slerp", "Constant-speed shortest arc between keys"),
    ("SQUAD", "Squad", "Smooth (C1) spline through every key"),
    ("NLERP", "Nlerp", "Normalized linear blend of quaternions (fast, uneven speed)"),
    ("EULER", "Euler", "Direct interpolation of Euler angles (comparison)"),
    ("AXIS_ANGLE", "Axis-Angle", "Textbook axis-angle interpolation (comparison)"),
    ("EXPMAP", "Exponential Map", "Linear interpolation of rotation vectors (comparison)"),
)
MODE_ITEMS = tuple((mode, mode.replace("_", " ").title(), "") for mode in actions.ROTATION_MODES)


def selected_owners(context):
    """Selected pose bones in Pose Mode, selected objects otherwise."""
    if context.mode == "POSE":
        return list(context.selected_pose_bones or ())
    return list(context.selected_objects or ())


class _Job:
    """Shared execute(): load the native module, plan, write (all or nothing), report."""

    in_place = True  # the job edits the assigned actions (see transaction.Transaction)

    def run(self, context, plan, write):
        ok, error = native.load()
        if ok is None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        owners = selected_owners(context)
        if not owners:
            self.report({"WARNING"}, "orientkit: nothing selected")
            return {"CANCELLED"}
        try:
            planned, summary = plan(ok, owners)
        except ValueError as ex:
            self.report({"ERROR"}, f"orientkit: {ex}; nothing was changed")
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, max(len(owners), 1))
        try:
            with Transaction(owners, in_place=self.in_place):
                write(planned, summary, wm.progress_update)
        except Exception as ex:  # noqa: BLE001 - any failure is reported, the scene restored
            self.report({"ERROR"}, f"orientkit: writing failed ({ex}); nothing was changed")
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        level = {"WARNING"} if summary.skipped else {"INFO"}
        self.report(level, summary.message())
        return {"FINISHED"} if summary.done else {"CANCELLED"}


class ORIENTKIT_OT_bake_rotation(_Job, bpy.types.Operator):
    """Bake slerp/squad orientations between rotation keys onto the rotation channels"""

    bl_idname = "orientkit.bake_rotation"
    bl_label = "Bake Rotation"
    bl_options = {"REGISTER", "UNDO"}

    method: EnumProperty(name="Method", items=METHOD_ITEMS, default="SLERP")
    step: IntProperty(name="Step", description="Frames between samples", default=1, min=1)
    frame_start: IntProperty(name="Start", description="First frame (default: first key)")
    frame_end: IntProperty(name="End", description="Last frame (default: last key)")
    keep_original: BoolProperty(
        name="Keep Original",
        description="Bake into a new action and keep the original one (with a fake user)",
        default=True,
    )
    keep_spins: BoolProperty(
        name="Keep Spins",
        description="Keep keyed turns of more than half a turn instead of the shortest path",
        default=True,
    )
    tolerance: FloatProperty(
        name="Tolerance",
        description="Largest angle (degrees) between the written curves, as Blender plays them, "
        "and the exact motion at every frame and sub-frame: the fewest BEZIER keys that stay "
        "within it. 0 writes a LINEAR key every step",
        default=0.0,
        min=0.0,
        soft_max=1.0,
        precision=3,
    )
    timing: EnumProperty(
        name="Timing",
        items=(
            ("UNIFORM", "Uniform", "Constant angular speed within each segment"),
            (
                "KEYS",
                "Keys",
                "Slerp path, paced by the easing of the original curves between the keys",
            ),
        ),
        default="UNIFORM",
    )

    def execute(self, context):
        self.in_place = not self.keep_original
        props = self.properties
        start = self.frame_start if props.is_property_set("frame_start") else None
        end = self.frame_end if props.is_property_set("frame_end") else None

        def plan(ok, owners):
            return actions.plan_bake(
                ok,
                owners,
                self.method,
                self.step,
                start,
                end,
                self.keep_spins,
                self.timing,
                tolerance=self.tolerance,
            )

        def write(plans, summary, progress):
            actions.write_plans(plans, summary, self.keep_original, progress)

        return self.run(context, plan, write)


class ORIENTKIT_OT_orthonormalize(_Job, bpy.types.Operator):
    """Repair drifted rotation matrices of the selected objects or pose bones"""

    bl_idname = "orientkit.orthonormalize"
    bl_label = "Orthonormalize"
    bl_options = {"REGISTER", "UNDO"}

    method: EnumProperty(
        name="Method",
        items=(
            ("NEAREST", "Nearest", "The closest rotation (polar decomposition)"),
            ("CROSS", "Cross", "Textbook cross products: the X axis keeps its direction"),
        ),
        default="NEAREST",
    )
    keep_scale: BoolProperty(
        name="Keep Scale", description="Keep column lengths as the scale", default=True
    )
    animated: BoolProperty(
        name="Animated",
        description="Also repair every keyed frame of the rotation channels (quaternion keys "
        "are normalized; Euler and axis-angle keys are always rotations)",
        default=False,
    )

    def execute(self, context):
        def plan(ok, owners):
            pairs, summary = actions.orthonormalize_owners(ok, owners, self.method, self.keep_scale)
            keys = []
            if self.animated:
                quaternion_owners = [o for o in owners if o.rotation_mode == "QUATERNION"]
                keys, _ = actions.plan_clean_quaternions(
                    ok, quaternion_owners, actions.Summary("keys"), continuous=False
                )
            return (pairs, keys), summary

        def write(planned, summary, progress):
            pairs, keys = planned
            actions.write_matrices(pairs, summary)
            actions.write_plans(keys, summary, keep_original=False)

        return self.run(context, plan, write)


class ORIENTKIT_OT_clean_quaternions(_Job, bpy.types.Operator):
    """Normalize quaternion keys and make their signs continuous"""

    bl_idname = "orientkit.clean_quaternions"
    bl_label = "Clean Quaternions"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        def write(plans, summary, progress):
            actions.write_plans(plans, summary, keep_original=False, progress=progress)

        return self.run(context, actions.plan_clean_quaternions, write)


class ORIENTKIT_OT_convert_rotation_mode(_Job, bpy.types.Operator):
    """Convert the rotation mode and its keyed animation without changing the motion"""

    bl_idname = "orientkit.convert_rotation_mode"
    bl_label = "Convert Rotation Mode"
    bl_options = {"REGISTER", "UNDO"}

    mode: EnumProperty(name="Mode", items=MODE_ITEMS, default="QUATERNION")
    tolerance: FloatProperty(
        name="Tolerance",
        description="0: a LINEAR key every frame; > 0: the fewest BEZIER keys within this many "
        "degrees of the original motion at every frame and sub-frame",
        default=0.0,
        min=0.0,
        soft_max=1.0,
        precision=3,
    )

    def execute(self, context):
        def plan(ok, owners):
            return actions.plan_convert_rotation_mode(
                ok, owners, self.mode, tolerance=self.tolerance
            )

        def write(plans, summary, progress):
            actions.write_conversions(plans, self.mode, summary)

        return self.run(context, plan, write)


classes = (
    ORIENTKIT_OT_bake_rotation,
    ORIENTKIT_OT_orthonormalize,
    ORIENTKIT_OT_clean_quaternions,
    ORIENTKIT_OT_convert_rotation_mode,
)
