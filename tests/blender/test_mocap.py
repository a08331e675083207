"""Motion-capture-like data in a real Blender: the default bake (tolerance
bake.DEFAULT_TOLERANCE_DEG, original_keys AUTO) reduces keys on every frame and keeps an
animator's sparse keys; an armature selected in Object Mode stands for its animated pose bones;
clean_quaternions counts the sign flips it fixes; convert_rotation_mode warns about them.

Oracle of the motion: the slerp of the key orientations (what Blender evaluates at the key
frames, turned into quaternions by blender_helpers' float64 formulas) by orientkit_native's
`interpolate`, checked at sub-frames no fit samples (f + 0.1234567 and f + 7/8; a bake with a
tolerance samples every quarter frame). Bound: the tolerance plus FLOAT32_DEG for Blender's
float32 evaluation arithmetic.
"""

import math
import unittest

import bpy
import numpy as np
import orientkit_suite as suite
from blender_helpers import (
    TOL,
    OperatorTestCase,
    blender_quats,
    fcurve_keys,
    key_rotation,
    quat_angle,
    random_quats,
    rotation_fcurves,
    scene_snapshot,
)

FLOAT32_DEG = 3e-4  # Blender evaluates F-curves in float32 arithmetic
KEY_FRAMES = np.arange(1.0, 122.0)  # a key every frame, as a capture is imported


def dense_motion(frames, period=60.0):
    """Smooth XYZ Euler values (n, 3) of a fast capture: up to 6 degrees per frame per channel
    at period 60."""
    w = 2.0 * np.pi / period
    return np.column_stack(
        [np.sin(w * frames), 0.5 * np.sin(0.75 * w * frames + 1.0), 1.5 * np.cos(0.6 * w * frames)]
    )


def off_grid(frames):
    """Sub-frames inside every frame interval that no bake samples."""
    inner = frames[:-1]
    return np.sort(np.concatenate([inner + 0.1234567, inner + 7.0 / 8.0]))


class MocapTestCase(OperatorTestCase):
    def setUp(self):
        super().setUp()
        self.bake_job = suite.addon_module("bake")
        self.tolerance = self.bake_job.DEFAULT_TOLERANCE_DEG

    def slerp_error_deg(self, owner, key_frames, keyed, times):
        """Largest angle (degrees) at `times` between what Blender plays for the owner and the
        slerp of the keyed orientations."""
        mode = owner.rotation_mode
        expected = self.ok.interpolate(key_frames, blender_quats(mode, keyed), times)
        played = blender_quats(mode, self.evaluated(owner, times))
        return float(np.degrees(quat_angle(played, expected).max()))

    def assert_within_tolerance(self, owner, key_frames, keyed):
        error = self.slerp_error_deg(owner, key_frames, keyed, off_grid(key_frames))
        self.assertLessEqual(error, self.tolerance + FLOAT32_DEG)


class TestDefaults(MocapTestCase):
    def test_one_default_everywhere(self):
        props = bpy.ops.orientkit.bake_rotation.get_rna_type().properties
        default = math.degrees(props["tolerance"].default)  # an angle property: radians
        self.assertAlmostEqual(default, self.bake_job.DEFAULT_TOLERANCE_DEG, 5)
        self.assertEqual(self.bake_job.DEFAULT_TOLERANCE_DEG, 0.5)
        self.assertEqual(props["original_keys"].default, "AUTO")
        self.assertEqual(
            [item.identifier for item in props["original_keys"].enum_items],
            [item[0] for item in suite.addon_module("bake").ORIGINAL_KEYS],
        )
        options = suite.addon_module("jobs").BakeOptions()  # the command line's defaults
        self.assertEqual(options.tolerance, math.radians(self.bake_job.DEFAULT_TOLERANCE_DEG))
        self.assertEqual(options.original_keys, "AUTO")

    def test_dense_keys_are_reduced_within_the_tolerance(self):
        obj = self.keyed_object("Capture", "XYZ", KEY_FRAMES, dense_motion(KEY_FRAMES))
        keyed = self.evaluated(obj, KEY_FRAMES)
        result, reports = self.bake()
        self.assertEqual(result, {"FINISHED"})
        frames = self.baked_frames(obj)
        self.assertLess(len(frames), len(KEY_FRAMES))
        self.assertEqual((frames[0], frames[-1]), (KEY_FRAMES[0], KEY_FRAMES[-1]))
        removed = 3 * int(np.count_nonzero(~np.isin(KEY_FRAMES, frames)))
        self.assertGreater(removed, 0)
        self.assert_report(
            reports,
            "INFO",
            f"Baked the rotation of 1 object ({3 * len(frames)} keys)",
            f"{removed} original keys released",
        )
        self.assert_within_tolerance(obj, KEY_FRAMES, keyed)

    def test_sparse_animator_keys_all_stay(self):
        key_frames = np.array([1.0, 9.0, 20.0, 33.0])
        values = [[0.1, 0.2, 0.3], [0.9, -0.4, 0.7], [0.5, 0.6, -0.4], [-0.2, 0.3, 0.1]]
        obj = self.keyed_object("Blocking", "XYZ", key_frames, values)
        keyed = self.evaluated(obj, key_frames)
        result, reports = self.bake()
        self.assertEqual(result, {"FINISHED"})
        frames = self.baked_frames(obj)
        self.assertTrue(np.isin(key_frames, frames).all(), frames)
        self.assert_report(reports, "INFO", "Baked the rotation of 1 object")
        self.assertNotIn("released", repr(reports))
        for fcurve in rotation_fcurves(obj):
            self.assertEqual(set(fcurve_keys(fcurve)[2]), {"BEZIER"})
        self.assert_within_tolerance(obj, key_frames, keyed)

    def test_keep_release_auto_on_a_constant_speed_turn(self):
        # Z from 0 to 40 degrees at 1 degree per frame, keyed every 10 frames: the exact motion
        # is linear in Z, which one Bezier segment holds exactly.
        key_frames = np.arange(1.0, 42.0, 10.0)
        values = np.column_stack([np.zeros(5), np.zeros(5), np.radians(key_frames - 1.0)])
        times = np.array([3.1234567, 17.875, 29.5, 40.0])
        for choice, expected in (
            ("RELEASE", [1.0, 41.0]),
            ("KEEP", key_frames),
            ("AUTO", key_frames),  # 5 keys over 40 frames: sparse, kept
        ):
            with self.subTest(original_keys=choice):
                suite.fresh_file()
                obj = self.keyed_object("Turn", "XYZ", key_frames, values)
                result, reports = self.bake(original_keys=choice)
                self.assertEqual(result, {"FINISHED"})
                np.testing.assert_array_equal(self.baked_frames(obj), expected)
                removed = 3 * (len(key_frames) - len(expected))
                self.assert_report(
                    reports,
                    "INFO",
                    f"({3 * len(expected)} keys)",
                    *([f"{removed} original keys released"] if removed else []),
                )
                angles = self.evaluated(obj, times)
                np.testing.assert_allclose(angles[:, :2], 0.0, atol=TOL)
                error = np.degrees(np.abs(angles[:, 2] - np.radians(times - 1.0)))
                self.assertLessEqual(float(error.max()), self.tolerance + FLOAT32_DEG)

    def test_dense_keys_keep_the_ends_of_a_stepped_segment(self):
        frames = np.arange(1.0, 41.0)
        modes = ["BEZIER"] * len(frames)
        modes[19] = "CONSTANT"  # frame 20 holds until frame 21
        obj = self.keyed_object("Held", "XYZ", frames, dense_motion(frames, 90.0), modes)
        result, _ = self.bake()
        self.assertEqual(result, {"FINISHED"})
        baked = self.baked_frames(obj)
        self.assertLess(len(baked), len(frames))
        self.assertTrue(np.isin([1.0, 20.0, 21.0, 40.0], baked).all(), baked)
        for fcurve in rotation_fcurves(obj):
            at, _, interpolation = fcurve_keys(fcurve)
            self.assertEqual(interpolation[list(at).index(20.0)], "CONSTANT")
        np.testing.assert_array_equal(
            self.evaluated(obj, [20.0, 20.5, 20.99]), self.evaluated(obj, [20.0] * 3)
        )

    def test_tolerance_zero_keeps_every_key_whatever_original_keys(self):
        obj = self.keyed_object("Linear", "XYZ", KEY_FRAMES[:40], dense_motion(KEY_FRAMES[:40]))
        result, reports = self.bake(tolerance=0, original_keys="RELEASE")
        self.assertEqual(result, {"FINISHED"})
        np.testing.assert_array_equal(self.baked_frames(obj), KEY_FRAMES[:40])
        for fcurve in rotation_fcurves(obj):
            self.assertEqual(set(fcurve_keys(fcurve)[2]), {"LINEAR"})
        self.assert_report(reports, "INFO", "(120 keys)")
        self.assertNotIn("released", repr(reports))

    def test_default_bake_of_opposite_hemisphere_keys(self):
        # test_operators' hemisphere case on defaults: the slerp path at every time, not only
        # at whole frames, with the two keys as the only keys (sparse: kept, nothing else needed
        # where the path is one slerp).
        rng = np.random.default_rng(3)
        quats = random_quats(rng, 2, 1.7)
        quats[1] *= -1.0
        obj = self.keyed_object("Hemi", "QUATERNION", [1, 21], quats)
        keyed = self.evaluated(obj, [1.0, 21.0])
        result, _ = self.bake()
        self.assertEqual(result, {"FINISHED"})
        frames = self.baked_frames(obj)
        self.assertTrue(np.isin([1.0, 21.0], frames).all())
        self.assertLess(len(frames), 21)
        self.assert_within_tolerance(obj, np.array([1.0, 21.0]), keyed)


class TestArmatureInObjectMode(MocapTestCase):
    def rig(self, keyed_object=False):
        """Rig: bone a (QUATERNION) and b (ZXY) keyed, bone c unkeyed; the rig selected in
        Object Mode."""
        rig = suite.new_armature("Rig", ["a", "b", "c"])
        a, b = rig.pose.bones["a"], rig.pose.bones["b"]
        rng = np.random.default_rng(11)
        key_rotation(a, [1, 12, 20], random_quats(rng, 3, 1.2))
        b.rotation_mode = "ZXY"
        key_rotation(b, [1, 5, 20], [[0, 0, 0], [0.7, -0.3, 1.1], [0.2, 0.9, 2.4]])
        if keyed_object:
            key_rotation(rig, [1, 10], [[0, 0, 0], [0.0, 0.0, 1.0]])
        rig.select_set(True)
        self.assertEqual(bpy.context.mode, "OBJECT")
        return rig

    def test_bakes_the_animated_bones(self):
        rig = self.rig()
        a, b = rig.pose.bones["a"], rig.pose.bones["b"]
        keyed_a = self.evaluated(a, [1.0, 12.0, 20.0])
        keyed_b = self.evaluated(b, [1.0, 5.0, 20.0])
        result, reports = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports, "INFO", "Baked the rotation of 2 bones (140 keys)", "Rig: no object"
        )
        self.assert_report(reports, "INFO", "2 pose bones with rotation keys")
        frames = np.arange(1.0, 21.0)
        self.assert_slerp_bake(a, [1.0, 12.0, 20.0], keyed_a, frames)
        np.testing.assert_array_equal(self.baked_frames(b), frames)
        self.assert_orientations(
            blender_quats("ZXY", self.evaluated(b, frames)),
            self.ok.interpolate([1.0, 5.0, 20.0], blender_quats("ZXY", keyed_b), frames),
        )
        self.assertEqual(rotation_fcurves(rig.pose.bones["c"]), [])
        self.assertEqual(rotation_fcurves(rig), [])

    def test_without_animated_bones_says_what_to_do(self):
        suite.new_armature("Rig", ["a"]).select_set(True)
        before = scene_snapshot()
        result, reports = self.bake()
        self.assertEqual(result, {"CANCELLED"})
        self.assert_report(reports, "WARNING", "Rig: no rotation keys; select bones in Pose Mode")
        self.assertEqual(scene_snapshot(), before)

    def test_object_keys_bake_the_object(self):
        rig = self.rig(keyed_object=True)
        bone_keys = fcurve_keys(rotation_fcurves(rig.pose.bones["a"])[0])[:2]
        result, reports = self.bake(tolerance=0)
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(reports, "INFO", "Baked the rotation of 1 object (30 keys)")
        np.testing.assert_array_equal(self.baked_frames(rig), np.arange(1.0, 11.0))
        for before, after in zip(
            bone_keys, fcurve_keys(rotation_fcurves(rig.pose.bones["a"])[0])[:2], strict=True
        ):
            np.testing.assert_array_equal(after, before)

    def test_clean_and_convert_take_the_bones(self):
        rig = self.rig()
        rig.rotation_mode = "QUATERNION"
        for fcurve in rotation_fcurves(rig.pose.bones["a"]):
            # a's middle key into the other hemisphere: two sign flips, before and after it.
            point = fcurve.keyframe_points[1]
            point.co = (point.co[0], -point.co[1])
            fcurve.update()
        result, reports = self.run_op(bpy.ops.orientkit.clean_quaternions)
        self.assertEqual(result, {"FINISHED"})
        # b is ZXY: skipped with its reason; a's middle key flipped back.
        self.assert_report(reports, "WARNING", "of 1 bone", "2 sign flips fixed")
        self.assert_report(reports, "WARNING", "Rig: b: rotation mode is ZXY")
        result, reports = self.run_op(bpy.ops.orientkit.convert_rotation_mode, mode="XYZ")
        self.assertEqual(result, {"FINISHED"})
        # The animated bones changed mode; the unkeyed bone c and the rig itself are no owners.
        modes = [bone.rotation_mode for bone in rig.pose.bones]
        self.assertEqual(modes, ["XYZ", "XYZ", "QUATERNION"])
        self.assertEqual(rig.rotation_mode, "QUATERNION")
        self.assert_report(reports, "INFO", "Converted the rotation of 2 bones to XYZ Euler")


class TestSignFlips(MocapTestCase):
    def flipped(self, name, signs, seed):
        """A quaternion object keyed every 3 frames on a slow path (consecutive keys under 0.3
        rad apart, so every negative dot product is a sign flip), with the given key signs."""
        quats = random_quats(np.random.default_rng(seed), len(signs), 0.3)
        quats *= np.asarray(signs, dtype=np.float64)[:, None]
        frames = 1.0 + 3.0 * np.arange(len(signs))
        return self.keyed_object(name, "QUATERNION", frames, quats), frames

    def test_clean_counts_the_flips_it_fixes(self):
        first, frames = self.flipped("First", [1, -1, -1, 1, -1, 1], seed=1)  # 4 flips
        second, _ = self.flipped("Second", [1, 1, -1], seed=2)  # 1 flip
        before = [self.evaluated(o, frames[:n]) for o, n in ((first, 6), (second, 3))]
        result, reports = self.run_op(bpy.ops.orientkit.clean_quaternions)
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports,
            "INFO",
            "Cleaned the quaternion keys of 2 objects (36 keys): 5 sign flips fixed",
        )
        for obj, keyed in zip((first, second), before, strict=True):
            clean = self.evaluated(obj, frames[: len(keyed)])
            self.assertEqual(suite.addon_module("sampling").sign_flips(clean), 0)
            self.assert_orientations(clean, keyed)
        result, reports = self.run_op(bpy.ops.orientkit.clean_quaternions)
        self.assert_report(reports, "INFO", "0 sign flips fixed")

    def test_convert_warns_and_still_converts(self):
        obj, frames = self.flipped("Flipped", [1, -1, 1, -1], seed=4)  # 3 flips
        whole = np.arange(frames[0], frames[-1] + 1.0)
        played = blender_quats("QUATERNION", self.evaluated(obj, whole))
        result, reports = self.run_op(
            bpy.ops.orientkit.convert_rotation_mode, mode="XYZ", tolerance=0.0
        )
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports, "WARNING", "3 sign flips", "'Flipped'", "long way", "Clean Quaternions"
        )
        self.assertTrue(any(level == "WARNING" and "flip" in m for level, m in reports))
        self.assertEqual(obj.rotation_mode, "XYZ")
        # The motion as Blender played it (the long way round), at every converted frame.
        self.assert_orientations(blender_quats("XYZ", self.evaluated(obj, whole)), played)

    def test_convert_of_clean_keys_has_no_warning(self):
        self.flipped("Clean", [1, 1, 1, 1], seed=4)
        result, reports = self.run_op(bpy.ops.orientkit.convert_rotation_mode, mode="XYZ")
        self.assertEqual(result, {"FINISHED"})
        self.assert_no_report(reports, "WARNING")


if __name__ == "__main__":
    unittest.main()
