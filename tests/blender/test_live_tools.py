"""Live slerp keys after edits by Blender's own tools, in a real Blender, headless: the Graph
Editor's operators (a handle dragged with transform.translate, Smooth, Decimate, Clean, Handle
Type, Interpolation Mode, the Euler filter), a key inserted through a keying set, auto-keying
(Clear Rotation everywhere; a rotation with transform.rotate from Blender 4.5 on, which 3.4 and
4.2 cannot run headless), and an edit of the action in NLA tweak mode. Each runs Blender's real
operator on a live owner (a context override of a real area turned into the editor the operator
belongs to), then `view_layer.update()`. The tool's edit ends in one refit (in the update the
operator's own undo push makes, or in view_layer.update()); the owner's curves are then the
refit of the keys the tool left (the curves a fresh slerp_keys run on a copy writes; its BEZIER
segments the closed-form slerp of those keys at times no fit samples on, within test_live's
bound for unit keys and the Live tolerance for keys of other lengths; its LINEAR segments
Blender's line), the keys the tool left keep their frames and values (1e-6, as a handler ahead
of Live's saw them), another live owner stays byte-identical and a second update writes nothing.

Bad input of Euler and axis-angle owners (test_live.TestLiveBadInput has the quaternion cases):
keys of a single channel, a NaN key, a managed action deleted or unlinked, a library-linked
action: a problem naming the owner, nothing written, the other owners still refitted.
"""

import contextlib
import inspect
import math

import blender_helpers as helpers
import bpy
import numpy as np
import orientkit_suite as suite
import test_live_fitted
from blender_helpers import captured_reports, rotation_fcurves
from test_live import BOUND, FRAMES, SLACK, LiveTestCase, set_key, stored_quats, turned_key
from test_slerp_keys import curve_state, probe_times, slerp_oracle

KEY_TOLERANCE = 1e-6


def window_area(kind):
    """(window, area, its WINDOW region) of the open file's first window, one of its areas
    turned into an editor of `kind` (fresh_file restores the layout for the next test)."""
    window = bpy.context.window_manager.windows[0]
    areas = window.screen.areas
    # The Dope Sheet's area becomes the Graph Editor, the Properties' the NLA: the 3D Viewport
    # stays one.
    wanted = {"GRAPH_EDITOR": "DOPESHEET_EDITOR", "NLA_EDITOR": "PROPERTIES", "VIEW_3D": "VIEW_3D"}
    area = next(a for a in areas if a.type in (kind, wanted[kind]))
    area.type = kind
    region = next(r for r in area.regions if r.type == "WINDOW")
    return window, area, region


@contextlib.contextmanager
def editor(kind):
    window, area, region = window_area(kind)
    with bpy.context.temp_override(window=window, area=area, region=region):
        yield area


def select_only(obj):
    for other in bpy.context.view_layer.objects:
        other.select_set(other == obj)
    bpy.context.view_layer.objects.active = obj


def tool_keys(owner):
    """Per channel, the (frame, value) pairs of its keys."""
    return [[tuple(p.co) for p in c.keyframe_points] for c in rotation_fcurves(owner)]


class ToolCase(LiveTestCase):
    def reference(self, owner):
        """The curves a fresh slerp_keys run writes for the object's keys as they are now: run on
        a new object playing a copy of its action that is not live (a new object: a copy of
        one in NLA tweak mode could not be given another action)."""
        anim_data = owner.animation_data
        action = anim_data.action.copy()
        if self.live.PROPERTY in action:
            del action[self.live.PROPERTY]
        copy = suite.new_object("Reference", owner.rotation_mode)
        copy.animation_data_create()
        copy.animation_data.action = action
        if self.fc.SLOTTED_ACTIONS and anim_data.action_slot is not None:
            copy.animation_data.action_slot = action.slots.get(anim_data.action_slot.identifier)
        return self.refit_state(copy, copy, action)

    def assert_refit(self, owner, expected_state):
        """The owner holds `expected_state`; its BEZIER segments play the slerp of its keys at
        times no fit samples on (test_live's bound for unit keys; keys of other lengths, which a
        tool such as Smooth leaves, within the Live tolerance), its LINEAR segments Blender's
        per-channel line between the keys; returns the largest angle to slerp in degrees."""
        self.assertEqual(curve_state(owner), expected_state)
        frames, quats = stored_quats(owner)
        modes = [p.interpolation for p in rotation_fcurves(owner)[0].keyframe_points]
        times = probe_times(frames, np.random.default_rng(7))
        segment = np.clip(np.searchsorted(frames, times, side="right") - 1, 0, len(frames) - 2)
        bezier = np.array([modes[i] == "BEZIER" for i in segment])
        linear = np.array([modes[i] == "LINEAR" for i in segment])
        played = self.evaluated(owner, times)
        oracle = slerp_oracle(frames, quats, times[bezier])
        angles = np.degrees(helpers.quat_angle(played[bezier], oracle))
        unit = float(np.abs(np.linalg.norm(quats, axis=1) - 1.0).max()) < 1e-5
        bound = BOUND if unit else math.degrees(self.live.tolerance())
        worst = float(angles.max())
        self.assertLessEqual(worst, bound + SLACK)
        if linear.any():
            i = segment[linear]
            u = ((times[linear] - frames[i]) / (frames[i + 1] - frames[i]))[:, None]
            line = quats[i] + u * (quats[i + 1] - quats[i])
            np.testing.assert_allclose(played[linear], line, rtol=0, atol=1e-5)
        return worst

    def assert_keys_kept(self, owner, left, signed=True):
        """Every key the tool left (`left`, tool_keys) is a key of the same channel with the
        same frame and value (a quaternion key's value may be negated as a whole: the same
        rotation, sign-aligned by the refit)."""
        now = tool_keys(owner)
        for channel, (was, have) in enumerate(zip(left, now, strict=True)):
            found = dict(have)
            for frame, value in was:
                self.assertIn(frame, found, f"channel {channel}: key at {frame} lost")
                off = abs(found[frame] - value)
                if signed:
                    off = min(off, abs(found[frame] + value))
                self.assertLessEqual(off, KEY_TOLERANCE, f"channel {channel} at {frame}")

    @contextlib.contextmanager
    def first_change(self, owner):
        """Records what the owner's curves hold at the first depsgraph update from here on
        that finds them changed, before Live's handler sees it (a handler ahead of Live's):
        what a tool left, whether the update comes from the operator's own undo push or from
        view_layer.update(). Yields a dict that gets "keys" (tool_keys) and "state"
        (curve_state)."""
        seen = {}
        start = curve_state(owner)

        def spy(scene, depsgraph):
            if not seen:
                state = curve_state(owner)
                if state != start:
                    seen["keys"] = tool_keys(owner)
                    seen["state"] = state

        handlers = bpy.app.handlers.depsgraph_update_post
        handlers.insert(0, spy)
        try:
            yield seen
        finally:
            handlers.remove(spy)

    def tooled(self, run, label, prepare=None):
        """Two live quaternion objects, the first alone selected (and `prepare(obj)`, refitted
        first); `run(obj)` (a tool) then one update: the tool's edit ends in one refit; the
        first then holds the refit of the keys the tool left, the other byte-identical, and a
        second update writes nothing. Returns the first."""
        obj = self.live_object("Q", 0)
        other = self.live_object("Other", 1)
        select_only(obj)
        if prepare is not None:
            prepare(obj)
            self.update()
        untouched = curve_state(other)
        self.assertEqual(self.update(), 0)
        refits = self.live.STATS.refits
        with self.first_change(obj) as left, captured_reports() as reports:
            run(obj)
            bpy.context.view_layer.update()
        self.assertIn("state", left, f"{label}: the tool changed nothing")
        problem = self.live.LAST_PROBLEM[0]
        self.assertEqual(self.live.STATS.refits - refits, 1, (label, reports, problem))
        worst = self.assert_refit(obj, self.reference(obj))
        self.assert_keys_kept(obj, left["keys"])
        self.assertEqual(curve_state(other), untouched, label)
        after = curve_state(obj)
        self.assertEqual(self.update(), 0, label)
        self.assertEqual(curve_state(obj), after, label)
        print(f"\nlive after {label}: largest angle to slerp {worst:.4f} degrees")
        return obj


class TestGraphEditorTools(ToolCase):
    def graph_op(self, name, **props):
        with editor("GRAPH_EDITOR"):
            operator = getattr(bpy.ops.graph, name)
            self.assertTrue(operator.poll(), name)
            self.assertEqual(operator(**props), {"FINISHED"}, name)

    def select_keys(self, obj, select=True):
        for fcurve in rotation_fcurves(obj):
            fcurve.select = True
            for point in fcurve.keyframe_points:
                point.select_control_point = select
                point.select_left_handle = point.select_right_handle = select

    def test_handle_drag(self):
        def run(obj):
            self.select_keys(obj, False)
            for fcurve in rotation_fcurves(obj):
                fcurve.keyframe_points[2].select_right_handle = True
            with editor("GRAPH_EDITOR"):
                result = bpy.ops.transform.translate(value=(3.0, 0.25, 0.0))
            self.assertEqual(result, {"FINISHED"})

        obj = self.tooled(run, "a handle drag")
        frames = stored_quats(obj)[0]
        self.assertEqual(list(frames), FRAMES)

    def test_smooth(self):
        def run(obj):
            self.select_keys(obj)
            self.graph_op("smooth")

        self.tooled(run, "Smooth")

    def test_decimate(self):
        def run(obj):
            self.select_keys(obj)
            counts = [len(f.keyframe_points) for f in rotation_fcurves(obj)]
            self.graph_op("decimate", mode="RATIO", factor=0.5)
            after = [len(f.keyframe_points) for f in rotation_fcurves(obj)]
            self.assertLess(sum(after), sum(counts))

        self.tooled(run, "Decimate")

    def test_clean(self):
        def prepare(obj):
            # Keys 31, 44 and 60 the same rotation: Clean removes the ones in the middle.
            for fcurve in rotation_fcurves(obj):
                points = fcurve.keyframe_points
                for i in (3, 4):
                    points[i].co[1] = points[2].co[1]
                fcurve.update()

        def run(obj):
            self.select_keys(obj)
            counts = [len(f.keyframe_points) for f in rotation_fcurves(obj)]
            self.graph_op("clean", threshold=0.001)
            after = [len(f.keyframe_points) for f in rotation_fcurves(obj)]
            self.assertLess(sum(after), sum(counts))

        self.tooled(run, "Clean", prepare)

    def test_handle_type(self):
        for kind in ("AUTO_CLAMPED", "VECTOR", "ALIGNED"):
            with self.subTest(kind=kind):
                suite.fresh_file()

                def run(obj, kind=kind):
                    self.select_keys(obj)
                    self.graph_op("handle_type", type=kind)

                self.tooled(run, f"Handle Type {kind}")

    def test_interpolation_mode(self):
        def run(obj):
            self.select_keys(obj, False)
            for fcurve in rotation_fcurves(obj):
                fcurve.keyframe_points[1].select_control_point = True
            self.graph_op("interpolation_type", type="LINEAR")
            modes = [p.interpolation for p in rotation_fcurves(obj)[0].keyframe_points]
            self.assertEqual(modes, ["BEZIER", "LINEAR", "BEZIER", "BEZIER", "BEZIER"])

        self.tooled(run, "Interpolation Mode LINEAR")


class TestKeying(ToolCase):
    def test_keying_set(self):
        def run(obj):
            bpy.context.scene.frame_set(37)
            obj.rotation_quaternion = turned_key(obj, 3, [1, 0, 0])
            with editor("VIEW_3D"):
                result = bpy.ops.anim.keyframe_insert_by_name(type="Rotation")
            self.assertEqual(result, {"FINISHED"})
            self.assertIn(37.0, [p.co[0] for p in rotation_fcurves(obj)[0].keyframe_points])

        obj = self.tooled(run, "a key inserted through the Rotation keying set")
        self.assertEqual(list(stored_quats(obj)[0]), [1.0, 11.0, 31.0, 37.0, 44.0, 60.0])

    def auto_keyed(self, operator, label):
        """`operator()` with auto-keying on, at frame 20: a key inserted there."""

        def run(obj):
            settings = bpy.context.scene.tool_settings
            settings.use_keyframe_insert_auto = True
            try:
                bpy.context.scene.frame_set(20)
                with editor("VIEW_3D"):
                    self.assertEqual(operator(), {"FINISHED"})
            finally:
                settings.use_keyframe_insert_auto = False

        obj = self.tooled(run, label)
        self.assertEqual(list(stored_quats(obj)[0]), [1.0, 11.0, 20.0, 31.0, 44.0, 60.0])

    def test_auto_keying_clear_rotation(self):
        self.auto_keyed(bpy.ops.object.rotation_clear, "auto-keying Clear Rotation")

    # transform.rotate headless (no window event) crashes Blender 3.4 and 4.2 (segmentation
    # fault in both, checked by hand); from 4.5 on it runs. Those Blenders auto-key through
    # Clear Rotation above, and tests/ui drives a real rotation in 3.4's window.
    if bpy.app.version >= (4, 5, 0):

        def test_auto_keying_rotate(self):
            def rotate():
                return bpy.ops.transform.rotate(value=0.6, orient_axis="Z")

            self.auto_keyed(rotate, "auto-keying a rotation")


class TestNlaTweakMode(ToolCase):
    def test_edit_in_tweak_mode(self):
        """The live object's action pushed to an NLA strip starting at frame 101, then edited
        in tweak mode (Tab in the NLA): the edit ends in the refit of the action's keys (its own
        time), and leaving tweak mode keeps them."""

        def prepare(obj):
            anim_data = obj.animation_data
            action = anim_data.action
            track = anim_data.nla_tracks.new()
            strip = track.strips.new("keys", 101, action)
            if self.fc.SLOTTED_ACTIONS and hasattr(strip, "action_slot"):
                strip.action_slot = anim_data.action_slot
            anim_data.action = None
            anim_data.nla_tracks.active = track
            track.select = strip.select = True
            bpy.context.view_layer.update()
            with editor("NLA_EDITOR"):
                self.assertEqual(bpy.ops.nla.tweakmode_enter(), {"FINISHED"})
            self.assertTrue(anim_data.use_tweak_mode)
            self.assertEqual(anim_data.action, action)

        def run(obj):
            set_key(obj, 2, turned_key(obj, 2))

        obj = self.tooled(run, "an edit in NLA tweak mode", prepare)
        fitted = curve_state(obj)
        with editor("NLA_EDITOR"):
            self.assertEqual(bpy.ops.nla.tweakmode_exit(), {"FINISHED"})
        self.update()
        action = obj.animation_data.nla_tracks[0].strips[0].action
        self.assertTrue(action.get(self.live.PROPERTY))
        with editor("NLA_EDITOR"):
            self.assertEqual(bpy.ops.nla.tweakmode_enter(), {"FINISHED"})
        self.update()
        self.assertEqual(curve_state(obj), fitted)


class FittedCase(LiveTestCase):
    """test_live_fitted's helpers of Euler and axis-angle owners, without its tests."""

    def setUp(self):
        super().setUp()
        self.kind = self.sk.GENERATED_TYPE

    _helpers = test_live_fitted.LiveFittedCase
    fitted_object = _helpers.fitted_object
    channels = _helpers.channels
    animator_keys = _helpers.animator_keys
    generated = _helpers.generated
    assert_plays_slerp = _helpers.assert_plays_slerp
    key_index = _helpers.key_index


class TestEulerFilter(FittedCase):
    def test_euler_filter(self):
        """The Euler filter on a live XYZ owner rewrites every key of its three channels (the
        same values here, up to float32 rounding, GENERATED keys included): those stay Live's
        (GENERATED), the animator's keep the values the filter left, and the owner plays the
        slerp of them within the tolerance."""
        obj = self.fitted_object("E", "XYZ")
        other = self.fitted_object("Other", "AXIS_ANGLE")
        untouched = curve_state(other)
        frames, keyed, _ = self.animator_keys(obj)
        generated = self.generated(obj)
        self.assertGreater(len(generated), 0)
        select_only(obj)
        refits = self.live.STATS.refits
        with captured_reports() as reports, editor("GRAPH_EDITOR"):
            for fcurve in self.channels(obj):
                fcurve.select = True
                for point in fcurve.keyframe_points:
                    point.select_control_point = True
            self.assertEqual(bpy.ops.graph.euler_filter(), {"FINISHED"})
        self.assert_report(reports, "INFO", "filtered")
        left, left_values, _ = self.animator_keys(obj)
        np.testing.assert_array_equal(left, frames)
        self.assertLessEqual(float(np.abs(left_values - keyed).max()), KEY_TOLERANCE)
        self.update()
        # A fit of keys equal up to rounding: written again, or nothing where it is the same.
        self.assertLessEqual(self.live.STATS.refits - refits, 1)
        self.assertEqual(self.generated(obj), generated)
        worst = self.assert_plays_slerp(obj, left, left_values)
        self.assertEqual(curve_state(other), untouched)
        self.assertEqual(self.update(), 0)
        print(f"\nlive XYZ after the Euler filter: largest angle to slerp {worst:.4f} degrees")


class TestFittedBadInput(FittedCase):
    def edit_good(self, good):
        fcurve = self.channels(good)[1]
        fcurve.keyframe_points[self.key_index(fcurve, 31.0)].co[1] += 0.2
        frames, keyed, _ = self.animator_keys(good)
        self.assertEqual(self.update(), 1, self.live.LAST_PROBLEM[0])
        self.assert_plays_slerp(good, frames, keyed)
        self.assertEqual(self.update(), 0)

    def test_keys_of_a_single_channel(self):
        for mode in ("XYZ", "AXIS_ANGLE"):
            with self.subTest(mode=mode):
                suite.fresh_file()
                single = self.fitted_object("Single", mode)
                good = self.fitted_object("Good", "AXIS_ANGLE" if mode == "XYZ" else "XYZ")
                collection = self.fc.fcurve_collection(single)
                for fcurve in self.channels(single)[1:]:
                    collection.remove(fcurve)
                held = curve_state(single)
                self.edit_good(good)
                self.assertEqual(curve_state(single), held)
                self.assertIn("Single", self.live.LAST_PROBLEM[0])
                self.assertIn("key every channel", self.live.LAST_PROBLEM[0])
                self.edit_good(good)  # the handler keeps running
                self.assertEqual(curve_state(single), held)

    def test_nan_axis(self):
        # NaN: Blender stores it (math.inf it clamps to the largest float, a finite value).
        bad = self.fitted_object("Bad", "AXIS_ANGLE")
        good = self.fitted_object("Good", "XYZ")
        fcurve = self.channels(bad)[2]
        fcurve.keyframe_points[self.key_index(fcurve, 31.0)].co[1] = math.nan
        held = str(curve_state(bad))  # nan != nan: compared as text
        with captured_reports():
            self.edit_good(good)
        self.assertEqual(str(curve_state(bad)), held)
        self.assertIn("Bad", self.live.LAST_PROBLEM[0])
        self.edit_good(good)  # the handler keeps running
        self.assertEqual(str(curve_state(bad)), held)

    def test_deleted_and_unlinked_actions(self):
        gone = self.fitted_object("Gone", "XYZ")
        unlinked = self.fitted_object("Unlinked", "AXIS_ANGLE")
        good = self.fitted_object("Good", "ZXY")
        bpy.data.actions.remove(gone.animation_data.action)
        action = unlinked.animation_data.action
        held = helpers.action_snapshot(action)
        unlinked.animation_data.action = None
        self.edit_good(good)
        self.assertIn(action.name, self.live.LAST_PROBLEM[0])
        self.assertEqual(helpers.action_snapshot(action), held)

    def test_linked_action(self):
        self.fitted_object("Linked", "XYZ")
        with suite.saved_library() as library:
            linked = suite.linked_object(library, "Linked")
            self.assertIsNotNone(linked.animation_data.action.library)
            self.assertTrue(self.live.is_live(linked))
            held = curve_state(linked)
            good = self.fitted_object("Good", "AXIS_ANGLE")
            self.edit_good(good)
            self.assertEqual(curve_state(linked), held)
            self.assertIn("linked", self.live.LAST_PROBLEM[0])


class TestSidebarNote(ToolCase):
    def test_the_live_rows_say_who_owns_the_handles(self):
        """Every editor's Bake panel draws the Live rows, which hold the note (headless Blender
        draws no panel: the draw functions' source is checked; tests/ui reads the real one)."""
        ui = suite.addon_module("ui")
        self.assertIn("handles of live curves belong to orientkit", ui.LIVE_HANDLES_NOTE.lower())
        self.assertIn("LIVE_HANDLES_NOTE", inspect.getsource(ui._live_rows))
        for editor_name in ("view3d", "graph", "dopesheet"):
            panel = getattr(bpy.types, f"ORIENTKIT_PT_{editor_name}_bake")
            self.assertIn("_live_rows(", inspect.getsource(panel.draw))
