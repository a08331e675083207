"""Fault scenarios in a real Blender: modifiers, shared actions, NLA, odd key timing, a single key,
a very long range and a failure injected while writing. Each checks what the user sees (the
report) and that nothing keyed is lost (the scene compared before and after)."""

import tracemalloc
import unittest

import blender_helpers as base
import bpy
import mathutils
import numpy as np
from test_interface import stored_matrix

Z_KEYS = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 120.0]])


class TestModifiers(base.OperatorTestCase):
    def test_noise_modifier_is_skipped(self):
        obj = self.keyed_object("Noisy", "XYZ", [1, 11], Z_KEYS)
        base.rotation_fcurves(obj)[2].modifiers.new("NOISE")
        before = base.scene_snapshot()
        result, reports = self.bake()
        self.assertEqual(result, {"CANCELLED"})
        self.assert_report(reports, "WARNING", "Noisy", "NOISE", "twice")
        self.assertEqual(base.scene_snapshot(), before)

    def test_cycles_modifier_is_kept_and_repeats_the_baked_keys(self):
        obj = self.keyed_object("Cyclic", "XYZ", [1, 11], Z_KEYS)
        for fcurve in base.rotation_fcurves(obj):
            fcurve.modifiers.new("CYCLES")
        result, _ = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        curves = base.rotation_fcurves(obj)
        self.assertEqual([[m.type for m in f.modifiers] for f in curves], [["CYCLES"]] * 3)
        inside = self.evaluated(obj, np.arange(2.0, 11.0))
        # Cycles repeats the keyed range [1, 11] with period 10 frames (the cycle's own ends,
        # frames 11 + 10 k, give the last key).
        later = self.evaluated(obj, np.arange(22.0, 31.0))
        np.testing.assert_allclose(later, inside, rtol=0, atol=base.TOL)
        np.testing.assert_allclose(np.degrees(inside[4, 2]), 60.0, rtol=0, atol=1e-4)


class TestSharedData(base.OperatorTestCase):
    def test_shared_action_keeps_the_other_users_motion(self):
        a = self.keyed_object("A", "XYZ", [1, 11], Z_KEYS)
        b = base.suite.new_object("B", "XYZ")
        b.animation_data_create()
        b.animation_data.action = a.animation_data.action
        slots = getattr(a.animation_data, "action_slot", None)
        if slots is not None:
            b.animation_data.action_slot = a.animation_data.action_slot
        b.select_set(False)
        before_b = self.evaluated(b, np.arange(1.0, 12.0))
        original = a.animation_data.action
        result, _ = self.bake(tolerance=0, method="SLERP", keep_original=True)
        self.assertEqual(result, {"FINISHED"})
        self.assertNotEqual(a.animation_data.action, original)
        self.assertEqual(b.animation_data.action, original)
        np.testing.assert_array_equal(self.evaluated(b, np.arange(1.0, 12.0)), before_b)

    def test_nla_strips_under_the_active_action_are_untouched(self):
        obj = self.keyed_object("Layered", "XYZ", [1, 11], Z_KEYS)
        pushed = obj.animation_data.action
        track = obj.animation_data.nla_tracks.new()
        track.strips.new("base", 1, pushed)
        obj.animation_data.action = None
        base.key_rotation(obj, [1, 21], np.radians([[0.0, 0.0, 0.0], [0.0, 80.0, 0.0]]))
        strip_before = base.action_snapshot(pushed)
        result, _ = self.bake(tolerance=0, keep_original=False)
        self.assertEqual(result, {"FINISHED"})
        self.assertEqual(base.action_snapshot(pushed), strip_before)
        self.assertEqual(track.strips[0].action, pushed)
        np.testing.assert_array_equal(self.baked_frames(obj), np.arange(1.0, 22.0))


class TestNlaTweakMode(base.OperatorTestCase):
    def test_tweak_mode_is_skipped(self):
        obj = self.keyed_object("Tweaked", "XYZ", [1, 11], Z_KEYS)
        anim_data = obj.animation_data
        action = anim_data.action
        track = anim_data.nla_tracks.new()
        strip = track.strips.new("keys", 1, action)
        anim_data.action = None
        anim_data.nla_tracks.active = track
        track.select = strip.select = True
        anim_data.use_tweak_mode = True  # edit the strip's action, as Tab in the NLA does
        self.assertTrue(anim_data.use_tweak_mode)
        self.assertEqual(anim_data.action, action)
        before = base.scene_snapshot()
        result, reports = self.bake()
        self.assertEqual(result, {"CANCELLED"})
        self.assert_report(reports, "WARNING", "Tweaked", "tweak mode")
        self.assertEqual(base.scene_snapshot(), before)
        anim_data.use_tweak_mode = False


class TestKeyTiming(base.OperatorTestCase):
    def test_sub_frame_keys(self):
        frames = [1.0, 2.5, 7.25]
        values = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 30.0], [0.0, 0.0, 90.0]])
        obj = self.keyed_object("Sub", "XYZ", frames, values)
        result, _ = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        np.testing.assert_array_equal(
            self.baked_frames(obj), [1.0, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 7.25]
        )
        np.testing.assert_allclose(self.evaluated(obj, frames), values, rtol=0, atol=base.TOL)
        # Inside the second segment, Z turns at a constant rate: 60° over 4.75 frames.
        z = self.evaluated(obj, [3.0, 5.0])[:, 2]
        np.testing.assert_allclose(
            np.degrees(z), 30.0 + 60.0 * (np.array([0.5, 2.5]) / 4.75), rtol=0, atol=1e-4
        )

    def test_channels_keyed_on_different_frames(self):
        obj = base.suite.new_object("Mixed", "XYZ")
        obj.rotation_euler = (0.0, 0.0, 0.0)
        obj.keyframe_insert("rotation_euler", index=0, frame=1)
        obj.keyframe_insert("rotation_euler", index=2, frame=1)
        obj.rotation_euler = (0.5, 0.0, 1.0)
        obj.keyframe_insert("rotation_euler", index=0, frame=5)
        obj.keyframe_insert("rotation_euler", index=2, frame=9)
        obj.select_set(True)
        expected_keys = self.evaluated(obj, [1.0, 5.0, 9.0])
        result, _ = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        # Every channel gets the union of the key frames, and the orientation there is what
        # Blender evaluated before the bake.
        np.testing.assert_array_equal(self.baked_frames(obj), np.arange(1.0, 10.0))
        self.assert_orientations(
            base.euler_quat("XYZ", self.evaluated(obj, [1.0, 5.0, 9.0])),
            base.euler_quat("XYZ", expected_keys),
        )

    def test_duplicate_key_frames(self):
        obj = self.keyed_object("Twice", "XYZ", [1, 11], Z_KEYS)
        # A second key on frame 11 of the Z channel (imported data can hold such pairs).
        points = base.rotation_fcurves(obj)[2].keyframe_points
        points.add(1)
        points[-1].co = (11.0, np.radians(120.0))
        self.assertEqual(len(points), 3)
        played = self.evaluated(obj, np.arange(1.0, 12.0))
        result, _ = self.bake(tolerance=0, keep_original=False)
        self.assertEqual(result, {"FINISHED"})
        # One key per frame now, and the orientation at the keyed frames is what Blender played.
        np.testing.assert_array_equal(self.baked_frames(obj), np.arange(1.0, 12.0))
        self.assert_orientations(
            base.euler_quat("XYZ", self.evaluated(obj, [1.0, 11.0])),
            base.euler_quat("XYZ", played[[0, 10]]),
        )

    def test_single_key(self):
        value = np.radians([[10.0, 20.0, 30.0]])
        obj = self.keyed_object("Single", "XYZ", [4], value)
        result, _ = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        np.testing.assert_array_equal(self.baked_frames(obj), [4.0])
        np.testing.assert_allclose(
            self.evaluated(obj, [1.0, 4.0, 9.0]), np.repeat(value, 3, 0), rtol=0, atol=base.TOL
        )

    def test_hundred_thousand_frames(self):
        last = 100_001
        obj = self.keyed_object(
            "Long", "QUATERNION", [1, last], [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        )
        tracemalloc.start()
        result, _ = self.bake(tolerance=0)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        self.assertEqual(result, {"FINISHED"})
        frames = self.baked_frames(obj)
        self.assertEqual(len(frames), last)
        # Python-side memory of the bake stays within a few copies of the keys it writes
        # (4 channels x 100 001 keys x 2 float32 = 3.2 MB per copy).
        self.assertLess(peak, 12 * 4 * last * 8)
        probe = np.array([1.0, 25_001.0, 50_001.0, last])
        t = (probe - 1.0) / (last - 1.0)
        expected = np.stack([np.cos(t * np.pi / 2), 0 * t, 0 * t, np.sin(t * np.pi / 2)], axis=1)
        np.testing.assert_allclose(self.evaluated(obj, probe), expected, rtol=0, atol=base.TOL)


class TestFailureWhileWriting(base.OperatorTestCase):
    """An exception injected into the F-curve writes after some curves were written: the
    operator reports an ERROR and the scene is exactly as before."""

    def inject(self, after):
        keys = base.suite.addon_module("keys")
        real = keys.write_keys
        calls = {"n": 0}

        def failing(*args, **kwargs):
            calls["n"] += 1
            if calls["n"] > after:
                raise RuntimeError("injected failure")
            return real(*args, **kwargs)

        keys.write_keys = failing
        self.addCleanup(setattr, keys, "write_keys", real)

    def two_owners(self, mode="XYZ"):
        values = Z_KEYS if mode == "XYZ" else [[1.0, 0, 0, 0], [0.0, 0.0, 0.0, 2.0]]
        self.keyed_object("First", mode, [1, 11], values)
        self.keyed_object("Second", mode, [1, 11], values)

    def check(self, operator, owner_mode="XYZ", **props):
        self.two_owners(owner_mode)
        before = base.scene_snapshot()
        self.inject(after=4)
        with self.assertRaises(RuntimeError):
            with base.captured_reports() as reports:
                operator(**props)
        self.assert_report(reports, "ERROR", "injected failure", "nothing was changed")
        self.assertEqual(base.scene_snapshot(), before)

    def test_bake_in_place(self):
        self.check(bpy.ops.orientkit.bake_rotation, keep_original=False)

    def check_bones(self, keep_original):
        """Two bones of one armature (one ID: a bake keeps its state per ID, not per owner),
        the write failing in the second bone's F-curves."""
        rig = base.suite.new_armature("Rig", ["A", "B"])
        for bone in rig.pose.bones:
            bone.rotation_mode = "QUATERNION"
            base.key_rotation(bone, [1, 11], [[1.0, 0, 0, 0], [0.0, 0.0, 0.0, 1.0]])
        self.pose_mode(rig, ["A", "B"])
        # In place, the edited action is replaced by its untouched copy under its name.
        action = rig.animation_data.action.name
        actions = sorted(a.name for a in bpy.data.actions)
        before = base.scene_snapshot()
        self.inject(after=5)  # the first bone's four F-curves and one of the second's
        with self.assertRaises(RuntimeError):
            with base.captured_reports() as reports:
                bpy.ops.orientkit.bake_rotation(tolerance=0, keep_original=keep_original)
        self.assert_report(reports, "ERROR", "injected failure", "nothing was changed")
        self.assertEqual(rig.animation_data.action.name, action)
        self.assertEqual(sorted(a.name for a in bpy.data.actions), actions)
        self.assertEqual(base.scene_snapshot(), before)
        # The same bake without the failure writes both bones (the check is not vacuous).
        self.doCleanups()
        result, _ = self.bake(tolerance=0, keep_original=keep_original)
        self.assertEqual(result, {"FINISHED"})
        self.assertNotEqual(base.scene_snapshot(), before)

    def test_bake_of_bones_in_place(self):
        self.check_bones(keep_original=False)

    def test_bake_of_bones_into_a_new_action(self):
        self.check_bones(keep_original=True)

    def test_bake_into_new_actions(self):
        self.check(bpy.ops.orientkit.bake_rotation, keep_original=True)

    def test_convert(self):
        self.check(bpy.ops.orientkit.convert_rotation_mode, mode="QUATERNION")

    def test_clean_quaternions(self):
        self.check(bpy.ops.orientkit.clean_quaternions, owner_mode="QUATERNION")

    def test_orthonormalize_puts_the_matrices_back(self):
        # The parent inverse and the matrix property are written before the keys that fail.
        obj = self.keyed_object("Drift", "QUATERNION", [1, 11], [[2.0, 0, 0, 0], [0, 0, 0, 2.0]])
        skew = mathutils.Matrix(
            ((1.0, 0.05, 0.0, 3.0), (0.0, 1.0, 0.0, 0.0), (0, 0, 1, 0), (0, 0, 0, 1))
        )
        obj.matrix_parent_inverse = skew
        obj["rest"] = skew

        def stored(value):
            return stored_matrix(value).tolist()

        before = (base.scene_snapshot(), repr(obj.matrix_parent_inverse), stored(obj["rest"]))
        self.inject(after=1)
        with self.assertRaises(RuntimeError):
            with base.captured_reports():
                bpy.ops.orientkit.orthonormalize(animated=True)
        after = (base.scene_snapshot(), repr(obj.matrix_parent_inverse), stored(obj["rest"]))
        self.assertEqual(after, before)
        # The same call without the failure repairs both (the test above is not vacuous).
        self.doCleanups()
        with base.captured_reports():
            self.assertEqual(bpy.ops.orientkit.orthonormalize(animated=True), {"FINISHED"})
        self.assertNotEqual(repr(obj.matrix_parent_inverse), before[1])
        self.assertNotEqual(stored(obj["rest"]), before[2])


if __name__ == "__main__":
    unittest.main()
