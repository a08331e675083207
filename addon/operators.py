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
    """Shared execute(): load the native module, choose the owners, plan, write (all or
    nothing), report."""

    in_place = True  # the job edits the assigned actions (see transaction.Transaction)
    # The job reads rotation keys: in Object Mode an armature object without object rotation
    # keys stands for its pose bones with rotation keys (actions.armature_owners).
    armature_bones = False
    keep_unanimated = False  # such an armature without animated bones stays an owner

    def run(self, context, plan, write):
        ok, error = native.load()
        if ok is None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        owners = selected_owners(context)
        if not owners:
            self.report({"WARNING"}, "orientkit: nothing selected")
            return {"CANCELLED"}
        summary = actions.Summary(self.job)
        if self.armature_bones and context.mode != "POSE":
            owners = actions.armature_owners(owners, summary, self.keep_unanimated)
        try:
            planned, summary = plan(ok, owners, summary)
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
        for warning in summary.warnings:
            self.report({"WARNING"}, warning)
        level = {"WARNING"} if summary.skipped else {"INFO"}
        self.report(level, summary.message())
        return {"FINISHED"} if summary.done else {"CANCELLED"}


class ORIENTKIT_OT_bake_rotation(_Job, bpy.types.Operator):
    """Bake slerp/squad orientations between rotation keys onto the rotation channels"""

    bl_idname = "orientkit.bake_rotation"
    bl_label = "Bake Rotation"
    bl_options = {"REGISTER", "UNDO"}
    job = "bake_rotation"
    armature_bones = True

    method: EnumProperty(name="Method", items=METHOD_ITEMS, default="SLERP")
    step: IntProperty(
        name="Step",
        description="Frames between the LINEAR keys of a bake with tolerance 0 (a bake with a "
        "tolerance samples every quarter frame)",
        default=1,
        min=1,
    )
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
        "and the exact motion (the slerp path between its samples) at every time: the fewest "
        "BEZIER keys that stay within it. 0 writes a LINEAR key every step and keeps every "
        "original key; it does not follow the path between the samples",
        default=actions.DEFAULT_TOLERANCE_DEG,
        min=0.0,
        soft_max=1.0,
        precision=3,
    )
    original_keys: EnumProperty(
        name="Original Keys",
        description="Which original key frames stay keys of a bake with a tolerance (with "
        "tolerance 0 every original key is kept)",
        items=(
            (
                "AUTO",
                "Auto",
                "Release the keys of an owner keyed densely (at least one key per frame on "
                "average over its keyed range: motion capture), keep an animator's sparser keys",
            ),
            ("KEEP", "Keep", "Every original key frame stays a key"),
            (
                "RELEASE",
                "Release",
                "Only the range ends and the ends of stepped (Constant) segments stay keys; "
                "the tolerance bounds the angle to the original motion at every time",
            ),
        ),
        default="AUTO",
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

        def plan(ok, owners, summary):
            return actions.plan_bake(
                ok,
                owners,
                self.method,
                self.step,
                start,
                end,
                self.keep_spins,
                self.timing,
                summary,
                tolerance=self.tolerance,
                original_keys=self.original_keys,
            )

        def write(plans, summary, progress):
            actions.write_plans(plans, summary, self.keep_original, progress)

        return self.run(context, plan, write)


class ORIENTKIT_OT_orthonormalize(_Job, bpy.types.Operator):
    """Repair drifted rotation matrices of the selected objects or pose bones"""

    bl_idname = "orientkit.orthonormalize"
    bl_label = "Orthonormalize"
    bl_options = {"REGISTER", "UNDO"}
    job = "orthonormalize"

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
        def plan(ok, owners, summary):
            pairs, summary = actions.orthonormalize_owners(
                ok, owners, self.method, self.keep_scale, summary
            )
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
    job = "clean_quaternions"
    armature_bones = True

    def execute(self, context):
        def write(plans, summary, progress):
            actions.write_plans(plans, summary, keep_original=False, progress=progress)

        return self.run(context, actions.plan_clean_quaternions, write)


class ORIENTKIT_OT_convert_rotation_mode(_Job, bpy.types.Operator):
    """Convert the rotation mode and its keyed animation without changing the motion"""

    bl_idname = "orientkit.convert_rotation_mode"
    bl_label = "Convert Rotation Mode"
    bl_options = {"REGISTER", "UNDO"}
    job = "convert_rotation_mode"
    armature_bones = True
    keep_unanimated = True  # an unkeyed owner only changes mode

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
        def plan(ok, owners, summary):
            return actions.plan_convert_rotation_mode(
                ok, owners, self.mode, summary, tolerance=self.tolerance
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
