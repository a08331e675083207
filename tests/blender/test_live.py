"""Live slerp keys (bpy.ops.orientkit.slerp_live and the add-on's depsgraph handler) in a real
Blender, headless: an RNA edit of a managed owner's keys followed by `view_layer.update()` gives
the refit of the new keys (the same curves a fresh slerp_keys run on a copy writes, and within
the bounds of test_slerp_keys.py of a closed-form slerp at sub-frames); owners not edited stay
byte-identical; an update without an edit writes nothing; the switch survives save and load;
the saved file plays the same in a Blender without the add-on; bad input leaves the handler
running for the other owners.
"""

import json
import math
import tempfile
from pathlib import Path

import blender_helpers as helpers
import bpy
import numpy as np
import orientkit_suite as suite
from blender_helpers import OperatorTestCase, captured_reports, rotation_fcurves
from test_slerp_keys import curve_state, probe_times, slerp_oracle, stepped_keys, turn

FRAMES = [1.0, 11.0, 31.0, 44.0, 60.0]
STEPS = [90.0, 150.0, 120.0, 90.0]
BOUND = 0.0772  # degrees: the largest angle to slerp for steps up to 179 degrees
EDIT_DEGREES = 20.0  # edits turn a key by this much: every step stays below 179 degrees
SLACK = 2e-4


def keys(seed=0):
    rng = np.random.default_rng(seed)
    axes = rng.normal(size=(4, 3))
    return stepped_keys(rng.normal(size=4), STEPS, axes, [False, True, False, True, True])


def set_key(owner, index, q):
    """Key `index` of each of the owner's four channels set to `q` through RNA (co)."""
    for c, fcurve in enumerate(rotation_fcurves(owner)):
        fcurve.keyframe_points[index].co[1] = q[c]


def turned_key(owner, index, axis=(0.3, -1.0, 0.2)):
    """Key `index` turned by EDIT_DEGREES about `axis`."""
    return turn(stored_quats(owner)[1][index], axis, EDIT_DEGREES)


def stored_quats(owner):
    """(frames, (K, 4) keyed quaternions) as the four channels hold them now."""
    curves = rotation_fcurves(owner)
    frames = helpers.fcurve_keys(curves[0])[0]
    values = np.column_stack([helpers.fcurve_keys(c)[1] for c in curves])
    return frames, values


class LiveTestCase(OperatorTestCase):
    def setUp(self):
        super().setUp()
        self.live = suite.addon_module("live")
        self.sk = suite.addon_module("slerp_keys")

    def live_object(self, name, seed=0, on=True):
        obj = self.keyed_object(name, "QUATERNION", FRAMES, keys(seed))
        if on:
            self.switch(obj, True)
        return obj

    def switch(self, owner, on):
        for o in bpy.context.selected_objects:
            o.select_set(False)
        bpy.context.view_layer.objects.active = owner.id_data
        owner.id_data.select_set(True)
        with captured_reports() as reports:
            result = bpy.ops.orientkit.slerp_live(enable=on)
        self.assertEqual(result, {"FINISHED"}, reports)
        bpy.context.view_layer.update()
        return reports

    def update(self):
        """view_layer.update(); returns the number of refits the handler wrote."""
        before = self.live.STATS.refits
        bpy.context.view_layer.update()
        return self.live.STATS.refits - before

    def reference(self, owner):
        """The curves a fresh slerp_keys run writes for the owner's keys as they are now: run on
        a copy of the object and its action that is not live."""
        obj = owner.id_data
        copy = obj.copy()
        bpy.context.scene.collection.objects.link(copy)
        action = obj.animation_data.action.copy()
        if self.live.PROPERTY in action:
            del action[self.live.PROPERTY]
        self.fc.assign_action(copy.animation_data, action)
        target = copy if owner is obj else copy.pose.bones[owner.name]
        return self.refit_state(target, copy, action)

    def refit_state(self, target, copy, action):
        """Slerp Keys' curves for `target` (an owner of the object `copy`, which plays `action`,
        a copy that is not live); `copy` and `action` are removed afterwards."""
        fit = self.sk.SlerpSummary()
        plans = self.sk.plan_slerp_keys([target], self.live.tolerance(), fit, quaternion_only=True)
        self.sk.write_slerp_keys(plans, fit)
        state = curve_state(target)
        bpy.data.objects.remove(copy)
        bpy.data.actions.remove(action)
        return state

    def assert_refit(self, owner, expected_state):
        self.assertEqual(curve_state(owner), expected_state)
        return self.assert_plays_keys_slerp(owner)

    def assert_shifted_fit(self, actual, expected):
        """curve_state `actual` is `expected` but for key and handle times within one float32
        step (what a time shift of every key leaves against a refit of the shifted keys)."""
        self.assertEqual(len(actual), len(expected))
        for have, want in zip(actual, expected, strict=True):
            self.assertEqual(len(have), len(want))
            for key, wanted in zip(have, want, strict=True):
                self.assertEqual(key[3:], wanted[3:])  # handle types, interpolation, key type
                for point, wanted_point in zip(key[:3], wanted[:3], strict=True):
                    self.assertEqual(point[1], wanted_point[1])
                    step = np.spacing(np.float32(max(abs(point[0]), abs(wanted_point[0]))))
                    self.assertLessEqual(abs(point[0] - wanted_point[0]), step)

    def assert_plays_keys_slerp(self, owner):
        """The owner plays the slerp of its keys within BOUND at times no fit samples on;
        returns the largest angle in degrees."""
        frames, quats = stored_quats(owner)
        times = probe_times(frames, np.random.default_rng(7))
        played = self.evaluated(owner, times)
        angles = np.degrees(helpers.quat_angle(played, slerp_oracle(frames, quats, times)))
        worst = float(angles.max())
        self.assertLessEqual(worst, BOUND + SLACK)
        return worst


class TestLiveHandler(LiveTestCase):
    def edited(self, edit):
        """Two live objects; `edit(obj)` on the first, then one update: the first is the refit
        of its new keys, the other byte-identical, a second update writes nothing."""
        obj = self.live_object("Q", 0)
        other = self.live_object("Other", 1)
        untouched = curve_state(other)
        self.assertEqual(self.update(), 0)
        edit(obj)
        expected = self.reference(obj)
        self.assertEqual(self.update(), 1)
        worst = self.assert_refit(obj, expected)
        self.assertEqual(curve_state(other), untouched)
        after = curve_state(obj)
        self.assertEqual(self.update(), 0)
        self.assertEqual(curve_state(obj), after)
        print(f"\nlive refit, largest angle to slerp: {worst:.4f} degrees")
        return obj

    def test_value_change(self):
        def edit(obj):
            set_key(obj, 2, turned_key(obj, 2))

        self.edited(edit)

    def test_key_moved_in_time(self):
        def edit(obj):
            for fcurve in rotation_fcurves(obj):
                fcurve.keyframe_points[2].co[0] = 24.0
                fcurve.update()

        obj = self.edited(edit)
        self.assertEqual(list(stored_quats(obj)[0]), [1.0, 11.0, 24.0, 44.0, 60.0])

    def test_key_inserted(self):
        def edit(obj):
            obj.rotation_quaternion = turned_key(obj, 2, [1, 0, 0])
            obj.keyframe_insert("rotation_quaternion", frame=37.0, group="Object Transforms")

        obj = self.edited(edit)
        self.assertEqual(len(stored_quats(obj)[0]), 6)
        for fcurve in rotation_fcurves(obj):
            self.assertTrue(all(p.handle_left_type == "FREE" for p in fcurve.keyframe_points))

    def test_key_deleted(self):
        def edit(obj):
            for fcurve in rotation_fcurves(obj):
                fcurve.keyframe_points.remove(fcurve.keyframe_points[3])

        obj = self.edited(edit)
        self.assertEqual(list(stored_quats(obj)[0]), [1.0, 11.0, 31.0, 60.0])

    def test_frame_change_does_not_refit(self):
        obj = self.live_object("Q")
        before = curve_state(obj)
        calls, refits = self.live.STATS.calls, self.live.STATS.refits
        for frame in (5, 17, 40):
            bpy.context.scene.frame_set(frame)
        self.assertEqual(self.live.STATS.refits, refits)
        self.assertEqual(self.live.STATS.calls, calls)
        self.assertEqual(curve_state(obj), before)

    def test_pose_bones(self):
        rig = suite.new_armature("Rig", ["A", "B"])
        for i, bone in enumerate(rig.pose.bones):
            bone.rotation_mode = "QUATERNION"
            helpers.key_rotation(bone, FRAMES, keys(i))
        self.pose_mode(rig, ["A", "B"])
        with captured_reports() as reports:
            self.assertEqual(bpy.ops.orientkit.slerp_live(enable=True), {"FINISHED"})
        self.assert_report(reports, "INFO", "Live on for 2 bones")
        a, b = rig.pose.bones["A"], rig.pose.bones["B"]
        self.assertTrue(self.live.is_live(a) and self.live.is_live(b))
        self.assertEqual(self.update(), 0)
        untouched = curve_state(b)
        set_key(a, 1, -turned_key(a, 1))
        expected = self.reference(a)
        self.assertEqual(self.update(), 1)
        self.assert_refit(a, expected)
        self.assertEqual(curve_state(b), untouched)
        self.assertEqual(self.update(), 0)

    def test_bones_edited_together(self):
        """Edits of several bones of one action in one update (the sets compared and written
        together): the same key turned on two bones, then every key of every bone moved by 3
        frames; each edited bone is the refit of its new keys, the bone not edited
        byte-identical."""
        names = ["A", "B", "C"]
        rig = suite.new_armature("Rig", names)
        for i, bone in enumerate(rig.pose.bones):
            bone.rotation_mode = "QUATERNION"
            helpers.key_rotation(bone, FRAMES, keys(i))
        self.pose_mode(rig, names)
        self.assertEqual(bpy.ops.orientkit.slerp_live(enable=True), {"FINISHED"})
        self.assertEqual(self.update(), 0)
        a, b, c = (rig.pose.bones[name] for name in names)
        untouched = curve_state(c)
        for bone in (a, b):
            set_key(bone, 2, turned_key(bone, 2))
        expected = [self.reference(bone) for bone in (a, b)]
        self.assertEqual(self.update(), 2)
        for bone, state in zip((a, b), expected, strict=True):
            self.assert_refit(bone, state)
        self.assertEqual(curve_state(c), untouched)
        self.assertEqual(self.update(), 0)
        # Every key of every bone moved by 3 frames: the curves hold the shifted fit, so
        # nothing is written, and they are a refit of the shifted keys.
        for bone in (a, b, c):
            for fcurve in rotation_fcurves(bone):
                helpers.shift_keys(fcurve, 3.0)
        expected = [self.reference(bone) for bone in (a, b, c)]
        shifted = self.live.STATS.shifted
        self.assertEqual(self.update(), 0)
        self.assertEqual(self.live.STATS.shifted - shifted, 3)
        for bone, state in zip((a, b, c), expected, strict=True):
            self.assert_shifted_fit(curve_state(bone), state)
            self.assert_plays_keys_slerp(bone)
        self.assertEqual(self.update(), 0)
        # The same shift with one value changed is an edit: refitted.
        for bone in (a, b, c):
            for fcurve in rotation_fcurves(bone):
                helpers.shift_keys(fcurve, 3.0)
        set_key(b, 3, turned_key(b, 3))
        expected = self.reference(b)
        self.assertEqual(self.update(), 1)
        self.assert_refit(b, expected)

    def test_slotted_action_shared_by_two_objects(self):
        first = self.live_object("First")
        second = suite.new_object("Second", "QUATERNION")
        second.animation_data_create()
        self.fc.assign_action(second.animation_data, first.animation_data.action)
        if self.fc.SLOTTED_ACTIONS:  # the same slot: the same F-curves
            second.animation_data.action_slot = first.animation_data.action_slot
        self.assertTrue(self.live.is_live(second))
        set_key(first, 1, turned_key(first, 1))
        expected = self.reference(first)
        self.assertEqual(self.update(), 1)  # one set of curves, refitted once
        self.assert_refit(second, expected)

    def test_structural_refit_waits_for_a_modal_operator(self):
        obj = self.live_object("Q")
        w = rotation_fcurves(obj)[0]
        running = [True]
        refit = suite.addon_module("live_refit")  # the module whose refit asks
        original = refit.modal_running
        refit.modal_running = lambda: running[0]
        try:
            # A value edit refits during the drag.
            set_key(obj, 1, turned_key(obj, 1))
            expected = self.reference(obj)
            self.assertEqual(self.update(), 1)
            self.assert_refit(obj, expected)
            # A key on W only needs keys on the others: that waits.
            w.keyframe_points.insert(20.0, w.evaluate(20.0))
            held = curve_state(obj)
            deferred = self.live.STATS.deferred
            self.assertEqual(self.update(), 0)
            self.assertEqual(self.live.STATS.deferred, deferred + 1)
            self.assertEqual(curve_state(obj), held)
            running[0] = False
            expected = self.reference(obj)
            self.assertEqual(self.live.refit(), 1)  # what the retry timer does
            self.assert_refit(obj, expected)
            self.assertEqual(len(stored_quats(obj)[0]), 6)
        finally:
            refit.modal_running = original


class TestLiveSwitch(LiveTestCase):
    def test_handlers_registered_once_and_persistent(self):
        for handlers, handler in self.live._HANDLERS:
            self.assertEqual([h for h in handlers if h is handler], [handler])
            names = [getattr(h, "__module__", "") + "." + h.__name__ for h in handlers]
            self.assertEqual(names.count(handler.__module__ + "." + handler.__name__), 1)
            self.assertTrue(hasattr(handler, "_bpy_persistent"))  # @persistent

    def test_enable_refits_every_managed_owner(self):
        obj = self.live_object("Q")
        self.live.unregister()
        try:
            set_key(obj, 2, turned_key(obj, 2))
            expected = self.reference(obj)
            self.assertEqual(self.update(), 0)  # no handler: nothing refitted
        finally:
            self.live.register()
        self.assert_refit(obj, expected)
        self.assertEqual(self.update(), 0)

    def test_on_fits_and_off_stops_managing(self):
        self.assertFalse(bpy.ops.orientkit.slerp_live.poll())
        obj = self.live_object("Q", on=False)
        self.assertTrue(bpy.ops.orientkit.slerp_live.poll())
        expected = self.reference(obj)
        reports = self.switch(obj, True)
        self.assert_report(reports, "INFO", "Live on for 1 object")
        self.assertTrue(self.live.is_live(obj))
        self.assertEqual(curve_state(obj), expected)
        action = obj.animation_data.action
        self.assertIn("rotation_quaternion", action[self.live.PROPERTY])
        reports = self.switch(obj, False)
        self.assert_report(reports, "INFO", "Live off for 1 object")
        self.assertFalse(self.live.is_live(obj))
        self.assertNotIn(self.live.PROPERTY, action)
        set_key(obj, 1, turned_key(obj, 1))
        edited = curve_state(obj)
        self.assertEqual(self.update(), 0)
        self.assertEqual(curve_state(obj), edited)

    def test_undo_restores_the_switch(self):
        bpy.ops.ed.undo_push(message="orientkit test: start")
        self.live_object("Q", on=False)
        bpy.ops.ed.undo_push(message="orientkit test: keyed")
        with captured_reports():
            self.assertEqual(bpy.ops.orientkit.slerp_live("EXEC_DEFAULT", True), {"FINISHED"})
        self.assertTrue(self.live.is_live(bpy.data.objects["Q"]))
        self.assertEqual(bpy.ops.ed.undo(), {"FINISHED"})
        self.assertFalse(self.live.is_live(bpy.data.objects["Q"]))
        self.assertEqual(bpy.ops.ed.redo(), {"FINISHED"})
        self.assertTrue(self.live.is_live(bpy.data.objects["Q"]))

    def test_undo_and_redo_end_in_a_refit(self):
        obj = self.live_object("Q")
        bpy.ops.ed.undo_push(message="orientkit test: live")
        start = curve_state(obj)
        set_key(obj, 2, turned_key(obj, 2))
        self.assertEqual(self.update(), 1)
        fitted = curve_state(obj)
        bpy.ops.ed.undo_push(message="orientkit test: edited")
        self.assertEqual(bpy.ops.ed.undo(), {"FINISHED"})
        self.update()
        obj = bpy.data.objects["Q"]
        self.assertTrue(self.live.is_live(obj))
        self.assertEqual(curve_state(obj), start)
        self.assertEqual(self.update(), 0)
        self.assertEqual(bpy.ops.ed.redo(), {"FINISHED"})
        self.update()
        self.assertEqual(curve_state(bpy.data.objects["Q"]), fitted)
        self.assertEqual(self.update(), 0)

    def test_saved_and_reopened(self):
        obj = self.live_object("Q")
        self.live_object("Off", 1, on=False)
        times = probe_times(FRAMES, np.random.default_rng(11))
        played = self.evaluated(obj, times)
        with tempfile.TemporaryDirectory() as tmp:
            path = str(Path(tmp) / "live.blend")
            bpy.ops.wm.save_mainfile(filepath=path)
            suite.fresh_file()
            refits = self.live.STATS.refits
            bpy.ops.wm.open_mainfile(filepath=path)
            obj = bpy.data.objects["Q"]
            self.assertTrue(self.live.is_live(obj))
            self.assertFalse(self.live.is_live(bpy.data.objects["Off"]))
            # load_post refitted it: the same curves (idempotent), so nothing was written.
            self.assertEqual(self.live.STATS.refits, refits)
            np.testing.assert_array_equal(self.evaluated(obj, times), played)
            self.assertEqual(self.update(), 0)
            # A Blender without the add-on (an empty user directory) plays the same rotations.
            code = (
                "import bpy, json\n"
                f"bpy.ops.wm.open_mainfile(filepath={path!r})\n"
                "obj = bpy.data.objects['Q']\n"
                "anim = obj.animation_data\n"
                "print('ADDONS', json.dumps(sorted(bpy.context.preferences.addons.keys())))\n"
                "print('SWITCH', json.dumps(anim.action.get('orientkit_live')))\n"
                "curves = []\n"
                "for i in range(4):\n"
                "    bag = anim.action\n"
                "    if hasattr(anim, 'action_slot') and anim.action_slot is not None:\n"
                "        bag = next(s.channelbag(anim.action_slot) for l in anim.action.layers"
                " for s in l.strips if s.channelbag(anim.action_slot))\n"
                "    curves.append(bag.fcurves.find('rotation_quaternion', index=i))\n"
                f"times = {json.dumps([float(t) for t in times])}\n"
                "print('SAMPLES', json.dumps([[c.evaluate(t) for c in curves] for t in times]))\n"
            )
            done = suite.fresh_blender(code, user_dir=Path(tmp) / "user")
        self.assertEqual(done.returncode, 0, done.stderr[-2000:])
        lines = {
            ln.split(" ", 1)[0]: ln.split(" ", 1)[1]
            for ln in done.stdout.splitlines()
            if ln.startswith(("ADDONS ", "SWITCH ", "SAMPLES "))
        }
        self.assertFalse(any("orientkit" in a for a in json.loads(lines["ADDONS"])))
        # The switch is in the file, plain data any Blender reads.
        self.assertTrue(json.loads(lines["SWITCH"]).endswith("\trotation_quaternion"))
        elsewhere = np.array(json.loads(lines["SAMPLES"]))
        angles = helpers.quat_angle(elsewhere, played)
        self.assertLess(float(np.degrees(angles).max()), 1e-6)


class TestLiveBadInput(LiveTestCase):
    def edit_good(self, good):
        set_key(good, 1, turned_key(good, 1))
        expected = self.reference(good)
        self.assertEqual(self.update(), 1)
        self.assert_refit(good, expected)

    def test_zero_key_is_left_alone(self):
        bad = self.live_object("Bad")
        good = self.live_object("Good", 1)
        for fcurve in rotation_fcurves(bad):
            fcurve.keyframe_points[1].co[1] = 0.0
        held = curve_state(bad)
        skipped = self.live.STATS.skipped
        self.edit_good(good)
        self.assertEqual(curve_state(bad), held)
        self.assertGreater(self.live.STATS.skipped, skipped)
        self.assertIn("Bad", self.live.LAST_PROBLEM[0])
        self.assertIn("zero quaternion", self.live.LAST_PROBLEM[0])
        # Non-finite values too.
        rotation_fcurves(bad)[2].keyframe_points[3].co[1] = math.inf
        held = curve_state(bad)
        self.edit_good(good)
        self.assertEqual(curve_state(bad), held)

    def test_deleted_and_unlinked_actions(self):
        gone = self.live_object("Gone")
        unlinked = self.live_object("Unlinked", 2)
        good = self.live_object("Good", 1)
        bpy.data.actions.remove(gone.animation_data.action)
        action = unlinked.animation_data.action
        unlinked.animation_data.action = None
        self.edit_good(good)
        self.assertIn(action.name, self.live.LAST_PROBLEM[0])

    def test_action_pushed_down_to_the_nla(self):
        """A live action that only an NLA strip plays (pushed down) is no problem: nothing is
        reported or written for it while other owners are refitted, and it plays as before."""
        pushed = self.live_object("Pushed")
        good = self.live_object("Good", 1)
        data = pushed.animation_data
        action = data.action
        track = data.nla_tracks.new()
        track.strips.new(action.name, int(FRAMES[0]), action)
        data.action = None

        def state():
            return [
                (tuple(p.co), tuple(p.handle_left), tuple(p.handle_right))
                for fcurve in helpers.action_fcurves(action)
                for p in fcurve.keyframe_points
            ]

        held = state()
        skipped = self.live.STATS.skipped
        self.edit_good(good)
        self.assertNotIn(action.name, self.live.LAST_PROBLEM[0])
        self.assertEqual(self.live.STATS.skipped, skipped)
        self.assertEqual(state(), held)
        self.assertGreater(len(held), 0)

    def test_linked_action(self):
        self.live_object("Linked")
        with suite.saved_library() as library:
            linked = suite.linked_object(library, "Linked")
            self.assertIsNotNone(linked.animation_data.action.library)
            self.assertTrue(self.live.is_live(linked))
            held = curve_state(linked)
            good = self.live_object("Good", 1)
            self.edit_good(good)
            self.assertEqual(curve_state(linked), held)
            self.assertIn("linked", self.live.LAST_PROBLEM[0])

    def test_keys_of_a_single_channel(self):
        single = self.live_object("Single")
        good = self.live_object("Good", 1)
        collection = self.fc.fcurve_collection(single)
        for fcurve in rotation_fcurves(single)[1:]:
            collection.remove(fcurve)
        held = curve_state(single)
        self.edit_good(good)
        self.assertEqual(curve_state(single), held)
        self.assertIn("Single", self.live.LAST_PROBLEM[0])
        self.assertIn("only W of the quaternion channels keyed", self.live.LAST_PROBLEM[0])
        # The handler keeps running: the good owner's next edit is refitted too.
        self.edit_good(good)
        self.assertEqual(curve_state(single), held)

    def test_an_untouched_action_is_not_read(self):
        obj = self.live_object("Q")
        other = self.keyed_object("Plain", "QUATERNION", FRAMES, keys(3))
        before = curve_state(obj)
        calls = self.live.STATS.calls
        rotation_fcurves(other)[0].keyframe_points[1].co[1] += 0.01
        self.assertEqual(self.update(), 0)
        self.assertEqual(self.live.STATS.calls, calls)  # no managed action updated
        self.assertEqual(curve_state(obj), before)


class TestLiveTolerance(LiveTestCase):
    def test_the_scenes_tolerance_is_used(self):
        obj = self.live_object("Q")
        kind = self.sk.GENERATED_TYPE
        self.assertFalse(any(p.type == kind for p in rotation_fcurves(obj)[0].keyframe_points))
        bpy.context.scene.orientkit.tolerance = math.radians(0.005)
        self.assertAlmostEqual(self.live.tolerance(), math.radians(0.005))
        set_key(obj, 1, turned_key(obj, 1))
        expected = self.reference(obj)  # slerp_keys at the scene's tolerance
        self.assertEqual(self.update(), 1)
        self.assertEqual(curve_state(obj), expected)
        self.assertTrue(any(p.type == kind for p in rotation_fcurves(obj)[0].keyframe_points))
