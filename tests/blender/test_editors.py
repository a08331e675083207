"""The operators in the Graph Editor and the Dope Sheet (addon/channels.py): they act on the
owners of the selected rotation channels, and where keys are selected on those channels only on
the frames from the first to the last selected key; every key outside that span keeps its frame,
value, handles, interpolation and type (compared value for value), and the segments outside it
play as before (compared at frames the job never samples). Also: one F3 entry per job (the menus
draw Bake Rotation once, no textbook method as an entry of its own) and the progress bar over
planning and writing, ended when a job fails.

Headless Blender keeps the startup file's window and screen, so one of its areas is switched to
the editor and the operators run in a context override of it (as tests/realdata does); the
editor's "Only Show Selected" filter is switched off, so its channels are the file's.

Oracles: the slerp of the key quaternions (orientkit_native.interpolate over the keys around a
time) and the documented bounds (the tolerance of Bake and Slerp Keys, 0.5 degrees by default).
"""

import contextlib
import math
from types import SimpleNamespace

import bpy
import numpy as np
import orientkit_suite as suite
from blender_helpers import (
    OperatorTestCase,
    action_snapshot,
    qmul,
    quat_angle,
    rotation_fcurves,
    scene_snapshot,
)

FRAMES = [1.0, 11.0, 21.0, 31.0, 41.0]
TOLERANCE = math.radians(0.5)
# Times no job samples (bakes sample every quarter frame, fits check their own times).
ODD = 0.137


def turning_quats(n, step_deg=50.0):
    """n keys, each a step_deg turn about a tilted axis from the one before (all in one
    hemisphere of q0, no sign flips)."""
    out = [np.array([1.0, 0.0, 0.0, 0.0])]
    axes = np.array([[1.0, 0.3, -0.2], [0.2, 1.0, 0.4], [-0.3, 0.2, 1.0]])
    half = math.radians(step_deg) / 2
    for i in range(1, n):
        axis = axes[i % 3] / np.linalg.norm(axes[i % 3])
        turn = np.concatenate([[math.cos(half)], math.sin(half) * axis])
        q = qmul(turn, out[-1])
        out.append(q if q[0] >= 0 else -q)
    return np.array(out)


def point_state(fcurve):
    """Every key as plain numbers: frame, value, both handles, interpolation, key type. (Not the
    handle types: a job that rewrites a curve writes the handles it keeps as FREE handles at the
    same places, so the curve plays the same.)"""
    return [
        (tuple(p.co), tuple(p.handle_left), tuple(p.handle_right), p.interpolation, p.type)
        for p in fcurve.keyframe_points
    ]


def all_fcurves(obj):
    return [f for f in (suite.addon_module("fcurves").fcurve_collection(obj) or ())]


@contextlib.contextmanager
def editor(area_type):
    """A context override of the startup screen's largest area switched to `area_type`."""
    window = bpy.context.window_manager.windows[0]
    area = max(window.screen.areas, key=lambda a: a.width * a.height)
    area.type = area_type
    space = area.spaces.active
    if area_type == "DOPESHEET_EDITOR":
        space.mode = "DOPESHEET"
    space.dopesheet.show_only_selected = False
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=window, screen=window.screen, area=area, region=region):
        yield


def select_channels(objects, chosen, keys_at=()):
    """Select exactly the F-curves `chosen` (data path, owner object) of `objects`, and on them
    the keys at the frames `keys_at`; every other channel and key is deselected. Every channel
    group is expanded and deselected: the Dope Sheet takes a collapsed group's selection for
    its curves' (Blender's context member selected_editable_fcurves)."""
    for obj in objects:
        for group in suite.addon_module("fcurves").fcurve_container(obj).groups:
            group.select = False
            group.show_expanded = group.show_expanded_graph = True
        for fcurve in all_fcurves(obj):
            fcurve.hide = False
            fcurve.select = (obj.name, fcurve.data_path) in chosen
            for point in fcurve.keyframe_points:
                on = fcurve.select and point.co[0] in keys_at
                point.select_control_point = point.select_left_handle = on
                point.select_right_handle = on


class EditorTestCase(OperatorTestCase):
    def quaternion_object(self, name, quats=None, frames=FRAMES):
        quats = turning_quats(len(frames)) if quats is None else quats
        obj = self.keyed_object(name, "QUATERNION", frames, quats)
        obj.keyframe_insert("location", frame=frames[0], group="Object Transforms")
        return obj

    def played(self, obj, frames):
        q = np.asarray(self.evaluated(obj, np.asarray(frames, dtype=np.float64)))
        return q / np.linalg.norm(q, axis=1, keepdims=True)

    def slerp(self, obj_keys, frames, times):
        """The slerp of the stored key quaternions at `times`."""
        return self.ok.interpolate(np.asarray(frames), obj_keys, np.asarray(times))

    def stored_quats(self, obj):
        curves = rotation_fcurves(obj)
        return np.array([[c.keyframe_points[i].co[1] for c in curves] for i in range(len(FRAMES))])

    def outside_unchanged(self, before, obj, first, last):
        """Every key of `obj`'s rotation curves outside [first, last] is as it was in `before`
        (point_state per curve), in the same order."""
        for old, curve in zip(before, rotation_fcurves(obj), strict=True):
            now = point_state(curve)
            self.assertEqual(
                [p for p in now if not first <= p[0][0] <= last],
                [p for p in old if not first <= p[0][0] <= last],
                curve.data_path,
            )


class TestBakeInEditors(EditorTestCase):
    def check_bake_span(self, area_type, **props):
        chosen = self.quaternion_object("Chosen")
        other = self.quaternion_object("Other")
        keys = self.stored_quats(chosen)
        before = [point_state(c) for c in rotation_fcurves(chosen)]
        # The segments next to the span end in a baked key (its handles are the bake's); the
        # keys outside play as before.
        outside_times = np.array([1.0, 41.0])
        outside_before = self.played(chosen, outside_times)
        other_before = action_snapshot(other.animation_data.action)
        select_channels([chosen, other], {("Chosen", "rotation_quaternion")}, keys_at=(11.0, 31.0))
        with editor(area_type):
            result, reports = self.bake(**props)
        self.assertEqual(result, {"FINISHED"}, reports)
        # The other object (selected in the viewport, its channels not) is untouched.
        self.assertEqual(action_snapshot(other.animation_data.action), other_before)
        self.outside_unchanged(before, chosen, 11.0, 31.0)
        np.testing.assert_allclose(
            self.played(chosen, outside_times), outside_before, rtol=0, atol=1e-6
        )
        # Inside the span: the slerp of the keys, within the tolerance at times never sampled.
        inside = np.arange(11.0, 31.0, 0.71) + ODD
        angles = quat_angle(self.played(chosen, inside), self.slerp(keys, FRAMES, inside))
        self.assertLess(float(angles.max()), TOLERANCE + 1e-4)
        return chosen

    def test_graph_editor_bakes_the_span_of_the_selected_keys(self):
        self.check_bake_span("GRAPH_EDITOR")

    def test_dope_sheet_bakes_the_span_in_place(self):
        chosen = self.check_bake_span("DOPESHEET_EDITOR", keep_original=False)
        self.assertEqual(len(bpy.data.actions), 2)  # no new action: edited in place
        self.assertEqual(chosen.animation_data.action.name, "ChosenAction")

    def test_without_selected_keys_the_whole_channel(self):
        chosen = self.quaternion_object("Chosen")
        keys = self.stored_quats(chosen)
        select_channels([chosen], {("Chosen", "rotation_quaternion")})
        with editor("GRAPH_EDITOR"):
            result, reports = self.bake()
        self.assertEqual(result, {"FINISHED"}, reports)
        times = np.arange(1.0, 41.0, 0.83) + ODD
        angles = quat_angle(self.played(chosen, times), self.slerp(keys, FRAMES, times))
        self.assertLess(float(angles.max()), TOLERANCE + 1e-4)

    def test_only_the_bone_of_the_selected_channels(self):
        rig = suite.new_armature("Rig", ["Arm", "Hand"])
        quats = turning_quats(len(FRAMES))
        for bone in rig.pose.bones:
            bone.rotation_mode = "QUATERNION"
            for frame, q in zip(FRAMES, quats, strict=True):
                bone.rotation_quaternion = q
                bone.keyframe_insert("rotation_quaternion", frame=frame)
        hand_path = 'pose.bones["Hand"].rotation_quaternion'
        arm_before = [point_state(c) for c in rotation_fcurves(rig.pose.bones["Arm"])]
        select_channels([rig], {("Rig", hand_path)})
        with editor("GRAPH_EDITOR"):
            result, reports = self.bake(keep_original=False)
        self.assertEqual(result, {"FINISHED"}, reports)
        self.assert_report(reports, "INFO", "Baked the rotation of 1 bone")
        arm_after = [point_state(c) for c in rotation_fcurves(rig.pose.bones["Arm"])]
        self.assertEqual(arm_after, arm_before)


class TestSlerpKeysInEditors(EditorTestCase):
    def test_only_the_segments_between_the_selected_keys(self):
        chosen = self.quaternion_object("Chosen")
        keys = self.stored_quats(chosen)
        before = [point_state(c) for c in rotation_fcurves(chosen)]
        outside = np.concatenate([np.arange(1.0, 10.8, 0.9), np.arange(31.0, 40.8, 0.9)]) + ODD
        outside_before = self.played(chosen, outside)
        inside = np.arange(11.0, 31.0, 0.71) + ODD
        inside_before = self.played(chosen, inside)
        select_channels([chosen], {("Chosen", "rotation_quaternion")}, keys_at=(11.0, 31.0))
        with editor("DOPESHEET_EDITOR"):
            result, reports = self.run_op(bpy.ops.orientkit.slerp_keys)
        self.assertEqual(result, {"FINISHED"}, reports)
        self.outside_unchanged(before, chosen, 11.0, 31.0)
        np.testing.assert_allclose(self.played(chosen, outside), outside_before, rtol=0, atol=1e-6)
        angles = quat_angle(self.played(chosen, inside), self.slerp(keys, FRAMES, inside))
        self.assertLess(float(angles.max()), TOLERANCE + 1e-4)
        # Before the job the in-betweens were Blender's per-channel Bezier, further off.
        angles_before = quat_angle(inside_before, self.slerp(keys, FRAMES, inside))
        self.assertGreater(float(angles_before.max()), 10 * TOLERANCE)

    def test_euler_owner_fitted_in_the_span_only(self):
        values = [[0.0, 0.0, 0.0], [0.6, -0.3, 0.2], [1.2, 0.4, -0.5], [0.3, 1.0, 0.1], [0, 0, 1]]
        obj = self.keyed_object("Euler", "XYZ", FRAMES, values)
        before = [point_state(c) for c in rotation_fcurves(obj)]
        select_channels([obj], {("Euler", "rotation_euler")}, keys_at=(11.0, 31.0))
        with editor("GRAPH_EDITOR"):
            result, reports = self.run_op(bpy.ops.orientkit.slerp_keys)
        self.assertEqual(result, {"FINISHED"}, reports)
        self.outside_unchanged(before, obj, 11.0, 31.0)


class TestEditorSelection(EditorTestCase):
    def test_no_rotation_channel_selected(self):
        obj = self.quaternion_object("Plane")
        select_channels([obj], {("Plane", "location")})
        before = scene_snapshot()
        for operator in ("bake_rotation", "slerp_keys", "clean_quaternions"):
            with self.subTest(operator=operator), editor("GRAPH_EDITOR"):
                # An ERROR report: a script's call raises it (Blender's RuntimeError).
                with self.assertRaisesRegex(
                    RuntimeError, "Graph Editor: none of the 3 selected channels is a rotation"
                ):
                    getattr(bpy.ops.orientkit, operator)()
        self.assertEqual(scene_snapshot(), before)

    def test_no_channel_selected_greys_out(self):
        obj = self.quaternion_object("Plane")
        select_channels([obj], set())
        before = scene_snapshot()
        with editor("DOPESHEET_EDITOR"):
            for operator in ("bake_rotation", "slerp_keys", "convert_rotation_mode"):
                op = getattr(bpy.ops.orientkit, operator)
                self.assertFalse(op.poll(), operator)
                with self.assertRaisesRegex(RuntimeError, "Select the rotation channels"):
                    op()
        self.assertEqual(scene_snapshot(), before)


class _Layout:
    """Records what a menu's draw function puts in it."""

    def __init__(self):
        self.entries = []

    def separator(self):
        pass

    def operator(self, idname, **kw):
        entry = SimpleNamespace()
        self.entries.append((idname, entry))
        return entry

    def operator_menu_enum(self, idname, prop, **kw):
        self.entries.append((idname, SimpleNamespace(menu_enum=prop)))

    def menu(self, idname, **kw):
        self.entries.append((idname, SimpleNamespace()))


class TestMenusAndProgress(EditorTestCase):
    def test_one_entry_per_job_in_every_menu(self):
        ui = suite.addon_module("ui")
        menus = dict(ui.MENUS)
        for name in ("GRAPH_MT_channel", "DOPESHEET_MT_channel", "GRAPH_MT_key"):
            self.assertIn(name, menus)
            self.assertIn(menus[name], getattr(bpy.types, name)._dyn_ui_initialize())
        for name, draw in ui.MENUS:
            layout = _Layout()
            draw(SimpleNamespace(layout=layout), bpy.context)
            ids = [idname for idname, _ in layout.entries]
            with self.subTest(menu=name):
                self.assertLessEqual(ids.count("orientkit.bake_rotation"), 1)
                self.assertFalse(
                    any(
                        hasattr(entry, "method")
                        for i, entry in layout.entries
                        if i == "orientkit.bake_rotation"
                    )
                )
                self.assertFalse(any(i.startswith("ORIENTKIT_MT") for i in ids), ids)
        for name in ("GRAPH_MT_channel", "DOPESHEET_MT_channel"):
            layout = _Layout()
            menus[name](SimpleNamespace(layout=layout), bpy.context)
            ids = {idname for idname, _ in layout.entries}
            self.assertLessEqual({"orientkit.bake_rotation", "orientkit.slerp_keys"}, ids)
        self.assertFalse(hasattr(bpy.types, "ORIENTKIT_MT_compare"))

    def recorded(self, operator, owners):
        """The progress events of one call: begin, the updates, plan (while planning), end."""
        operators = suite.addon_module("operators")
        events = []
        real = operators.progress

        @contextlib.contextmanager
        def recording(wm, total):
            events.append(("begin", total))
            with real(wm, total) as update:
                try:
                    yield lambda done: (events.append(("update", done)), update(done))
                finally:
                    events.append(("end",))

        options_class = getattr(operators, f"ORIENTKIT_OT_{operator}").options_class
        plan = options_class.plan

        def planning(options, *args, **kw):
            events.append(("plan",))
            return plan(options, *args, **kw)

        operators.progress, options_class.plan = recording, planning
        try:
            result, reports = self.run_op(getattr(bpy.ops.orientkit, operator))
        except RuntimeError as ex:  # an ERROR report
            result, reports = {"CANCELLED"}, [("ERROR", str(ex))]
        finally:
            operators.progress, options_class.plan = real, plan
        return result, reports, events

    def test_progress_covers_planning_and_writing(self):
        for name in ("A", "B", "C"):
            self.quaternion_object(name)
        result, reports, events = self.recorded("bake_rotation", 3)
        self.assertEqual(result, {"FINISHED"}, reports)
        self.assertEqual(events[:2], [("begin", 6), ("plan",)])
        self.assertEqual(events[2], ("update", 3))  # planned: half the bar
        self.assertEqual(events[-2:], [("update", 6), ("end",)])

    def test_progress_moves_the_bar_at_most_its_steps_and_always_to_the_end(self):
        operators = suite.addon_module("operators")

        class Recorder:  # the window manager's progress calls, recorded
            def __init__(self):
                self.calls = []

            def progress_begin(self, low, high):
                self.calls.append(("begin", low, high))

            def progress_update(self, done):
                self.calls.append(("update", done))

            def progress_end(self):
                self.calls.append(("end",))

        for total in (1, 7, 100, 2 * 200, 2 * 5000):
            wm = Recorder()
            with operators.progress(wm, total) as update:
                for done in range(1, total + 1):
                    update(done)
            calls = wm.calls
            shown = [call[1] for call in calls if call[0] == "update"]
            self.assertEqual(calls[0], ("begin", 0, total))
            self.assertEqual(calls[-1], ("end",))
            self.assertLessEqual(len(shown), operators.PROGRESS_STEPS + 1)
            self.assertEqual(shown[-1], total)
            # No step larger than a step of the bar (and one more update).
            steps = np.diff([0, *shown])
            self.assertLessEqual(steps.max(), max(1, -(-total // operators.PROGRESS_STEPS)) + 1)
            self.assertTrue((steps > 0).all())

    def test_progress_ends_when_planning_fails(self):
        zero = [[1, 0, 0, 0], [0, 0, 0, 0], [0, 1, 0, 0]]
        self.keyed_object("Zero", "QUATERNION", [1, 5, 10], zero)
        before = scene_snapshot()
        result, reports, events = self.recorded("bake_rotation", 1)
        self.assertEqual(result, {"CANCELLED"})
        self.assert_report(reports, "ERROR", "zero quaternion", "nothing was changed")
        self.assertEqual(events, [("begin", 2), ("plan",), ("end",)])
        self.assertEqual(repr(scene_snapshot()), repr(before))
