"""orientkit's operators: thin wrappers that pick the owners from the context, build the job's
options (`jobs`) from their properties, plan and write, and report what the job did. Errors are
reports, never tracebacks. Each job's properties are made from its options' declarations
(`props.operator_properties`).

Where they act: in the 3D viewport (and anywhere but the two animation editors) on the selected
objects, or the selected pose bones in Pose Mode. In the Graph Editor and the Dope Sheet, as
Blender's animation operators do, on the owners of the selected rotation channels
(`channels.editor_selection`); Bake and Slerp Keys there change only the frames from the first
to the last selected key on those channels (where keys are selected), every key outside that
span kept as it was. Clean and Convert act on the whole channels of those owners."""

import contextlib
import dataclasses
import math

import bpy
from bpy.props import BoolProperty

from . import channels, jobs, keys, live, native, props, rebake, slerp_keys, ui
from .fcurves import owner_label
from .summary import count_owners
from .transaction import Transaction


def selected_owners(context):
    """Selected pose bones in Pose Mode, selected objects otherwise."""
    if context.mode == "POSE":
        return list(context.selected_pose_bones or ())
    return list(context.selected_objects or ())


def _poll_message(cls, text):
    if hasattr(cls, "poll_message_set"):
        cls.poll_message_set(text)


def _editor_poll(cls, context):
    """In the Graph Editor and the Dope Sheet: a selected channel (execute() reports when none
    of them is a rotation channel)."""
    if channels.selected_curves(context):
        return True
    _poll_message(cls, "Select the rotation channels to work on")
    return False


def _owner_poll(cls, context):
    """Every job: a selected owner (objects, or pose bones in Pose Mode), in any rotation mode
    (in the animation editors a selected channel, _editor_poll); where there is none, menus and
    F3 grey the operator out with this reason."""
    if channels.in_editor(context):
        return _editor_poll(cls, context)
    if selected_owners(context):
        return True
    _poll_message(cls, "Select objects, or pose bones in Pose Mode")
    return False


def job_owners(context, armature_bones=False, keep_unanimated=False, summary=None):
    """(owners, span, error) of a job started in `context`: in the animation editors the owners
    of the selected rotation channels and the span of their selected keys (or None), elsewhere
    the selected owners (an armature object in Object Mode standing for its pose bones where
    `armature_bones`: keys.armature_owners) and no span; error: the report when the editor's
    selection names no rotation channel, else None."""
    selection = channels.editor_selection(context)
    if selection is not None:
        if not selection.owners:
            return [], None, channels.no_channel_reason(context)
        return selection.owners, selection.span, None
    owners = selected_owners(context)
    if armature_bones and context.mode != "POSE":
        owners = keys.armature_owners(owners, summary, keep_unanimated)
    return owners, None, None


# The most steps the progress bar shows: an update that moves it less than 1/PROGRESS_STEPS of
# its length is not passed on to the window manager (one call per step, not per owner).
PROGRESS_STEPS = 100


@contextlib.contextmanager
def progress(wm, total):
    """The window's progress bar from 0 to `total` (at least 1) while the block runs, ended
    however the block ends; yields update(done). A job's bar runs over its planning (reading,
    sampling, fitting: the first half, done when the plan is made) and its writing (the second
    half, one step per owner written). The bar moves at most PROGRESS_STEPS times, and always
    to `total`."""
    total = max(total, 1)
    stride = total / PROGRESS_STEPS
    shown = [0]

    def update(done):
        if done >= total or done - shown[0] >= stride:
            shown[0] = done
            wm.progress_update(done)

    wm.progress_begin(0, total)
    try:
        yield update
    finally:
        wm.progress_end()


class _Job:
    """The one execute() of every job: load the native module, choose the owners, build the
    options (`options_class`) from the properties of the same names, plan, write (all or
    nothing), report."""

    options_class = None  # the job's options (a jobs dataclass)
    # The job reads rotation keys: in Object Mode an armature object without object rotation
    # keys stands for its pose bones with rotation keys (keys.armature_owners).
    armature_bones = False
    keep_unanimated = False  # such an armature without animated bones stays an owner
    span_keys = False  # the job's plan takes the span of the selected keys (job_owners)
    poll = classmethod(_owner_poll)

    def __init_subclass__(cls, **kwargs):
        """A job's operator has one property per option of its options_class, made from the
        option's declaration (props.operator_properties), beside any of its own."""
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("__annotations__", {})
        cls.__annotations__ = {**props.operator_properties(cls.options_class), **own}

    def option_values(self, context, owners):
        """The job's options by name: the operator's properties of the same names."""
        names = [option.name for option in dataclasses.fields(self.options_class)]
        return {name: getattr(self, name) for name in names}

    def job_options(self, context, owners):
        """The job's options (ValueError if invalid)."""
        return self.options_class(**self.option_values(context, owners))

    def show_plan(self, summary):
        """Show what the plan chose in the operator's properties (the redo panel)."""

    def invoke(self, context, event):
        """Every option the caller did not set from the scene's settings (props.fill_unset)."""
        props.fill_unset(self, _settings(context))
        return self.execute(context)

    def execute(self, context):
        _, error = native.load()
        if error is not None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        summary = self.options_class.summary_class()
        owners, span, error = job_owners(
            context, self.armature_bones, self.keep_unanimated, summary
        )
        if error is not None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        spanned = {"span": span} if self.span_keys and span is not None else {}
        n = len(owners)
        with progress(context.window_manager, 2 * n) as update:
            try:
                options = self.job_options(context, owners)
                planned = options.plan(owners, summary, **spanned)
            except ValueError as ex:
                self.report({"ERROR"}, f"{ex}; nothing was changed")
                return {"CANCELLED"}
            update(n)
            self.show_plan(planned.summary)
            try:
                owner_state = getattr(options, "writes_owners", True)
                with Transaction(owners, in_place=options.in_place, owner_state=owner_state):
                    summary = planned.write(lambda written: update(n + written))
            except Exception as ex:  # noqa: BLE001 - any failure is reported, the scene restored
                self.report({"ERROR"}, f"Writing failed ({ex}); nothing was changed")
                return {"CANCELLED"}
        rebake.remove_replaced_bakes(summary)
        for warning in summary.warnings:
            self.report({"WARNING"}, warning)
        level = {"WARNING"} if summary.skipped else {"INFO"}
        self.report(level, summary.message())
        return {"FINISHED"} if summary.done else {"CANCELLED"}


def _settings(context):
    """The scene's orientkit settings (ui.OrientkitSettings), or None before registration."""
    return getattr(context.scene, "orientkit", None)


class ORIENTKIT_OT_bake_rotation(_Job, bpy.types.Operator):
    """Bake slerp or squad orientations between the rotation keys onto the rotation channels
    of the selected objects or pose bones"""

    bl_idname = "orientkit.bake_rotation"
    bl_label = "Bake Rotation"
    bl_options = {"REGISTER", "UNDO"}
    options_class = jobs.BakeOptions
    armature_bones = True
    span_keys = True

    def option_values(self, context, owners):
        """The options, frame_start and frame_end from the range chosen (jobs.UI_ONLY): None
        for Keys (each owner's own keys). The range's real frames are shown in frame_start and
        frame_end (for Keys by `show_plan`)."""
        scene = context.scene
        start, end = self.frame_start, self.frame_end
        if self.frame_range == "KEYS":
            start = end = None
        elif self.frame_range == "SCENE" or (
            self.frame_range == "PREVIEW" and not scene.use_preview_range
        ):
            start, end = scene.frame_start, scene.frame_end
        elif self.frame_range == "PREVIEW":
            start, end = scene.frame_preview_start, scene.frame_preview_end
        if start is not None:
            self.frame_start, self.frame_end = start, end
        return {**super().option_values(context, owners), "frame_start": start, "frame_end": end}

    def show_plan(self, summary):
        if self.frame_range == "KEYS" and summary.baked_range is not None:
            first, last = summary.baked_range
            self.frame_start, self.frame_end = math.floor(first), math.ceil(last)

    def draw(self, context):
        ui.draw_bake_range(self.layout, self)
        ui.draw_bake_options(self.layout, self)


class ORIENTKIT_OT_orthonormalize(_Job, bpy.types.Operator):
    """Repair drifted rotation matrices of the selected objects or pose bones: their
    transforms, parent inverse matrices and matrix custom properties"""

    bl_idname = "orientkit.orthonormalize"
    bl_label = "Orthonormalize"
    bl_options = {"REGISTER", "UNDO"}
    options_class = jobs.OrthonormalizeOptions


class ORIENTKIT_OT_clean_quaternions(_Job, bpy.types.Operator):
    """Normalize the quaternion keys of the selected objects or pose bones and make their
    signs continuous, so Blender no longer plays the long way round between two keys"""

    bl_idname = "orientkit.clean_quaternions"
    bl_label = "Clean Quaternions"
    bl_options = {"REGISTER", "UNDO"}
    options_class = jobs.CleanOptions
    armature_bones = True


class ORIENTKIT_OT_convert_rotation_mode(_Job, bpy.types.Operator):
    """Convert the rotation mode of the selected objects or pose bones, with their keyed
    animation, without changing the motion"""

    bl_idname = "orientkit.convert_rotation_mode"
    bl_label = "Convert Rotation Mode"
    bl_options = {"REGISTER", "UNDO"}
    options_class = jobs.ConvertOptions
    armature_bones = True
    keep_unanimated = True  # an unkeyed owner only changes mode


class ORIENTKIT_OT_slerp_keys(_Job, bpy.types.Operator):
    """Make the rotation keys of the selected objects or pose bones play slerp, their frames and
    values kept: quaternion keys get Bezier handles (signs made continuous), Euler and
    axis-angle keys the fewest Generated keys within the tolerance (Method Squad or Nlerp:
    every owner fitted so)"""

    bl_idname = "orientkit.slerp_keys"
    bl_label = "Slerp Keys"
    bl_options = {"REGISTER", "UNDO"}
    options_class = jobs.SlerpKeysOptions
    armature_bones = True
    span_keys = True


class ORIENTKIT_OT_slerp_live(bpy.types.Operator):
    """Switch Live slerp keys on or off for the selected objects or pose bones: while
    on, every edit of their keys is refitted so that they keep playing slerp (on: their keys are
    made to play slerp now; off: the curves stay as they are)"""

    bl_idname = "orientkit.slerp_live"
    bl_label = "Live Slerp Keys"
    bl_options = {"REGISTER", "UNDO"}

    enable: BoolProperty(
        name="Live",
        description="On: manage the selection's rotation keys (refit after every edit); "
        "off: stop managing them, the curves kept as they are",
        default=True,
        options=set(props.ONCE),
    )

    poll = classmethod(_owner_poll)  # any rotation mode

    def execute(self, context):
        module, error = native.load()
        if module is None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        summary = slerp_keys.SlerpSummary()
        owners, _, error = job_owners(context, armature_bones=True, summary=summary)
        if error is not None:
            self.report({"ERROR"}, error)
            return {"CANCELLED"}
        if not self.enable:
            stopped = [o for o in owners if live.is_live(o) and live.set_live(o, False)]
            self.report(
                {"INFO"}, f"Live off for {_owner_count(stopped)}; the curves stay as they are"
            )
            return {"FINISHED"} if stopped else {"CANCELLED"}
        fit = slerp_keys.SlerpSummary(skipped=list(summary.skipped))
        tolerance = live.tolerance(context.scene)
        try:
            plans = slerp_keys.plan_slerp_keys(owners, tolerance, fit)
        except ValueError as ex:
            self.report({"ERROR"}, f"{ex}; nothing was changed")
            return {"CANCELLED"}
        fits = live.fits_of_keys(plans)
        try:
            with Transaction(slerp_keys.planned_owners(plans), in_place=True):
                slerp_keys.write_slerp_keys(plans, fit)
        except Exception as ex:  # noqa: BLE001 - any failure is reported, the scene restored
            self.report({"ERROR"}, f"Writing failed ({ex}); nothing was changed")
            return {"CANCELLED"}
        started = [
            o
            for o in slerp_keys.planned_owners(plans)
            if live.set_live(o, True, tolerance if owner_label(o) in fits else None)
        ]
        for warning in fit.warnings:
            self.report({"WARNING"}, warning)
        text = f"Live on for {_owner_count(started)}"
        if fit.skipped:
            text += f"; {len(fit.skipped)} skipped: " + "; ".join(fit.skipped)
        self.report({"WARNING"} if fit.skipped else {"INFO"}, text)
        return {"FINISHED"} if started else {"CANCELLED"}


def _owner_count(owners):
    bones = sum(isinstance(o, bpy.types.PoseBone) for o in owners)
    counts = {"bone": bones, "object": len(owners) - bones}
    return count_owners({k: v for k, v in counts.items() if v}) if owners else "nothing"


classes = (
    ORIENTKIT_OT_bake_rotation,
    ORIENTKIT_OT_orthonormalize,
    ORIENTKIT_OT_clean_quaternions,
    ORIENTKIT_OT_convert_rotation_mode,
    ORIENTKIT_OT_slerp_keys,
    ORIENTKIT_OT_slerp_live,
)
