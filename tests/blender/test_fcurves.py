"""The F-curve I/O layer (addon/fcurves.py, addon/keys.py) in a real Blender: every rotation
mode, objects and pose bones, slotted (4.4+) and legacy actions, new actions, and the skip
checks."""

import tempfile
import unittest
from pathlib import Path

import bpy
import numpy as np
import orientkit_suite as suite

ALL_MODES = ("QUATERNION", "AXIS_ANGLE", "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
FRAMES = np.array([1.0, 4.5, 10.0, 17.0])
# One of each: the test checks that every key keeps its own interpolation.
KEY_INTERPOLATION = ["CONSTANT", "LINEAR", "BEZIER", "LINEAR"]
# A bone name that needs escaping inside a data path.
BONE = 'Arm "upper" \\ L'


def key_values(count, seed):
    """(len(FRAMES), count) values that float32 cannot hold exactly."""
    return np.random.default_rng(seed).uniform(-3.0, 3.0, (len(FRAMES), count)) + 1e-9


def fcurves_of_action(action, slot_identifier=None):
    """All F-curves of `action` (of its slot `slot_identifier` where actions have slots), read
    without the code under test."""
    if not hasattr(action, "slots"):
        return list(action.fcurves)
    slot = next(s for s in action.slots if s.identifier == slot_identifier)
    return [
        fcurve
        for layer in action.layers
        for strip in layer.strips
        if (bag := strip.channelbag(slot)) is not None
        for fcurve in bag.fcurves
    ]


def assigned_fcurves(id_):
    """All F-curves animating `id_` through its action (and slot)."""
    anim_data = id_.animation_data
    slot = getattr(anim_data, "action_slot", None)
    return fcurves_of_action(anim_data.action, slot.identifier if slot is not None else None)


class FCurveTestCase(unittest.TestCase):
    def setUp(self):
        suite.fresh_file()
        self.fc = suite.addon_module("fcurves")
        self.keys = suite.addon_module("keys")

    def owners(self, mode):
        """An object and a pose bone, both in rotation `mode`."""
        obj = suite.new_object("Thing", mode)
        rig = suite.new_armature("Rig", [BONE, "other"])
        bone = rig.pose.bones[BONE]
        bone.rotation_mode = mode
        return obj, bone

    def assert_keys(self, fcurve, values, interpolation):
        keys = self.keys.read_keys(fcurve)
        np.testing.assert_array_equal(keys.frames, FRAMES.astype(np.float32))
        np.testing.assert_array_equal(keys.values, values.astype(np.float32))
        expected = [self.keys.INTERPOLATION[name] for name in interpolation]
        np.testing.assert_array_equal(keys.interpolation, expected)
        self.assertEqual([k.interpolation for k in fcurve.keyframe_points], list(interpolation))
        # What Blender evaluates at a key is the key's value (float32).
        for frame, value in zip(FRAMES, values.astype(np.float32), strict=True):
            self.assertEqual(fcurve.evaluate(frame), value)


class TestChannels(FCurveTestCase):
    def test_interpolation_enum_values(self):
        # foreach_set("interpolation") takes these integers; they are read from RNA and must be
        # the same in every supported Blender.
        for name, value in {"CONSTANT": 0, "LINEAR": 1, "BEZIER": 2}.items():
            self.assertEqual(self.keys.INTERPOLATION[name], value)

    def test_rotation_property_per_mode(self):
        self.assertEqual(self.fc.rotation_property("QUATERNION"), ("rotation_quaternion", 4))
        self.assertEqual(self.fc.rotation_property("AXIS_ANGLE"), ("rotation_axis_angle", 4))
        for mode in ALL_MODES[2:]:
            self.assertEqual(self.fc.rotation_property(mode), ("rotation_euler", 3))
        with self.assertRaises(ValueError):
            self.fc.rotation_property("XYX")

    def test_object_channels(self):
        obj, _ = self.owners("QUATERNION")
        channels = self.fc.rotation_channels(obj)
        self.assertEqual(channels.data_path, "rotation_quaternion")
        self.assertEqual(channels.id, obj)
        self.assertEqual(channels.group, "Object Transforms")
        self.assertEqual(self.fc.rotation_channels(obj, "ZXY").data_path, "rotation_euler")

    def test_pose_bone_channels_escape_the_name(self):
        _, bone = self.owners("AXIS_ANGLE")
        channels = self.fc.rotation_channels(bone)
        self.assertEqual(channels.data_path, bone.path_from_id("rotation_axis_angle"))
        self.assertEqual(
            channels.data_path, 'pose.bones["Arm \\"upper\\" \\\\ L"].rotation_axis_angle'
        )
        self.assertEqual(channels.id, bone.id_data)
        self.assertEqual(channels.group, BONE)
        self.assertEqual(channels.count, 4)

    def test_feature_detection_matches_this_blender(self):
        has_legacy = "fcurves" in bpy.types.Action.bl_rna.properties
        has_slots = "slots" in bpy.types.Action.bl_rna.properties
        self.assertTrue(has_legacy or has_slots)
        if not has_legacy:  # Blender 5.0+
            self.assertTrue(self.fc.SLOTTED_ACTIONS)
        if not has_slots:  # before 4.4
            self.assertFalse(self.fc.SLOTTED_ACTIONS)


class TestWriteRead(FCurveTestCase):
    def test_every_mode_object_and_pose_bone(self):
        for mode in ALL_MODES:
            with self.subTest(mode=mode):
                suite.fresh_file()
                for seed, owner in enumerate(self.owners(mode)):
                    channels = self.fc.rotation_channels(owner)
                    values = key_values(channels.count, seed)
                    written = self.keys.write_channels(channels, FRAMES, values, KEY_INTERPOLATION)
                    found = self.fc.find_fcurves(channels)
                    self.assertEqual(len(found), channels.count)
                    for i, fcurve in enumerate(found):
                        self.assertEqual(fcurve, written[i])
                        self.assertEqual(
                            (fcurve.data_path, fcurve.array_index), (channels.data_path, i)
                        )
                        self.assertEqual(fcurve.group.name, channels.group)
                        self.assert_keys(fcurve, values[:, i], KEY_INTERPOLATION)
                    evaluated = self.keys.evaluate_channels(channels, FRAMES)
                    np.testing.assert_array_equal(evaluated, values.astype(np.float32))

    def test_scene_evaluation_uses_the_written_keys(self):
        # Through the depsgraph, not only fcurve.evaluate: the action (and on 4.4+ the slot)
        # is really assigned to the owner.
        for mode in ("QUATERNION", "AXIS_ANGLE", "YZX"):
            with self.subTest(mode=mode):
                suite.fresh_file()
                scene = bpy.context.scene
                owners = self.owners(mode)
                values = {}
                for seed, owner in enumerate(owners):
                    channels = self.fc.rotation_channels(owner)
                    values[owner] = key_values(channels.count, seed + 7)
                    self.keys.write_channels(channels, FRAMES.round(), values[owner], "LINEAR")
                for row, frame in enumerate(FRAMES.round()):
                    scene.frame_set(int(frame))
                    for owner in owners:
                        prop = self.fc.rotation_channels(owner).prop
                        np.testing.assert_allclose(
                            np.array(getattr(owner, prop)),
                            values[owner][row].astype(np.float32),
                            rtol=0,
                            atol=1e-6,
                        )

    def test_rewrite_replaces_all_keys(self):
        obj, _ = self.owners("XYZ")
        channels = self.fc.rotation_channels(obj)
        self.keys.write_channels(channels, np.arange(1.0, 30.0), np.zeros((29, 3)))
        values = key_values(3, 3)
        self.keys.write_channels(channels, FRAMES, values, KEY_INTERPOLATION)
        for i, fcurve in enumerate(self.fc.find_fcurves(channels)):
            self.assertEqual(len(fcurve.keyframe_points), len(FRAMES))
            self.assert_keys(fcurve, values[:, i], KEY_INTERPOLATION)

    def test_default_handles_are_auto_clamped(self):
        obj, _ = self.owners("XYZ")
        channels = self.fc.rotation_channels(obj)
        fcurve = self.keys.write_channels(channels, FRAMES, key_values(3, 4), "BEZIER")[0]
        for key in fcurve.keyframe_points:
            self.assertEqual((key.handle_left_type, key.handle_right_type), ("AUTO_CLAMPED",) * 2)
            self.assertLess(key.handle_left[0], key.co[0])
            self.assertGreater(key.handle_right[0], key.co[0])

    def test_channel_buffers_with_handles(self):
        # Buffers made while planning carry FREE handles: written as given, evaluated through
        # them (a Bezier segment whose handles sit at the thirds is the cubic Hermite).
        obj, _ = self.owners("QUATERNION")
        channels = self.fc.rotation_channels(obj)
        frames = np.array([1.0, 4.0, 10.0])
        values = key_values(4, 7)[:3]
        slopes = np.linspace(-0.3, 0.4, 12).reshape(3, 4)
        third = np.array([1.0, 2.0, 2.0])[:, None]  # a third of the neighbouring segments
        left = np.stack([frames[:, None] - third + 0 * values, values - slopes * third], axis=2)
        right = np.stack([frames[:, None] + third + 0 * values, values + slopes * third], axis=2)
        buffers = self.keys.channel_buffers(frames, values, "BEZIER", "q", (left, right))
        curves = self.fc.ensure_fcurves(channels)
        for curve, b in zip(curves, buffers, strict=True):
            self.keys.write_keys(curve, buffers=b)
        for i, curve in enumerate(curves):
            for k, key in enumerate(curve.keyframe_points):
                self.assertEqual((key.handle_left_type, key.handle_right_type), ("FREE",) * 2)
                np.testing.assert_allclose(key.handle_left, left[k, i], rtol=0, atol=1e-6)
                np.testing.assert_allclose(key.handle_right, right[k, i], rtol=0, atol=1e-6)
            # Hermite of segment 1 (frames 4 -> 10) at u = 1/2.
            y0, y1, m0, m1 = values[1, i], values[2, i], slopes[1, i] * 6, slopes[2, i] * 6
            want = (y0 + y1) / 2 + (m0 - m1) / 8
            self.assertAlmostEqual(curve.evaluate(7.0), want, delta=1e-5)
        # write_keys with the same handles, one channel at a time, writes the same curve.
        for i, curve in enumerate(curves):
            self.keys.write_keys(curve, frames, values[:, i], "BEZIER", (left[:, i], right[:, i]))
            y0, y1, m0, m1 = values[1, i], values[2, i], slopes[1, i] * 6, slopes[2, i] * 6
            self.assertAlmostEqual(curve.evaluate(7.0), (y0 + y1) / 2 + (m0 - m1) / 8, delta=1e-5)
            with self.assertRaises(ValueError):
                self.keys.write_keys(
                    curve, frames, values[:, i], "BEZIER", (left[:2, i], right[:, i])
                )
            self.assertEqual(len(curve.keyframe_points), len(frames))
        with self.assertRaises(ValueError):
            self.keys.channel_buffers(frames, values, "BEZIER", "q", (left[:2], right))
        bad = left.copy()
        bad[1, 2, 1] = np.nan
        with self.assertRaises(ValueError):
            self.keys.channel_buffers(frames, values, "BEZIER", "q", (bad, right))

    def test_one_interpolation_for_all_keys(self):
        obj, _ = self.owners("QUATERNION")
        channels = self.fc.rotation_channels(obj)
        values = key_values(4, 5)
        fcurves = self.keys.write_channels(channels, FRAMES, values, "CONSTANT")
        self.assert_keys(fcurves[2], values[:, 2], ["CONSTANT"] * len(FRAMES))
        self.assertEqual(fcurves[2].evaluate(9.9), np.float32(values[1, 2]))

    def test_every_interpolation_in_one_byte_buffers(self):
        """Every Keyframe.interpolation identifier of this Blender, written by one foreach_set of
        an INTERPOLATION_DTYPE buffer (Blender 3.4 copies its bytes as they are), is what each
        key holds read through RNA key by key, and read_keys gives its code back."""
        obj, _ = self.owners("XYZ")
        channels = self.fc.rotation_channels(obj)
        names = list(self.keys.INTERPOLATION)
        frames = np.arange(len(names), dtype=float)
        self.assertLessEqual(max(self.keys.INTERPOLATION.values()), 127)
        values = np.zeros((len(names), 3))
        fcurves = self.keys.write_channels(channels, frames, values, names)
        for fcurve in fcurves:
            self.assertEqual([k.interpolation for k in fcurve.keyframe_points], names)
            read = self.keys.read_keys(fcurve)
            self.assertEqual(read.interpolation.dtype, self.keys.INTERPOLATION_DTYPE)
            self.assertEqual(
                read.interpolation.tolist(), [self.keys.INTERPOLATION[n] for n in names]
            )

    def test_bad_input_raises_and_leaves_keys(self):
        obj, _ = self.owners("XYZ")
        channels = self.fc.rotation_channels(obj)
        values = key_values(3, 6)
        self.keys.write_channels(channels, FRAMES, values, KEY_INTERPOLATION)
        fcurve = self.fc.find_fcurves(channels)[0]
        bad = [
            ([1.0, 1.0, 2.0, 3.0], [0.0] * 4, "LINEAR"),  # repeated frame
            ([1.0, 2.0, np.nan, 3.0], [0.0] * 4, "LINEAR"),
            ([1.0, 2.0, 3.0, 4.0], [0.0, np.inf, 0.0, 0.0], "LINEAR"),
            ([1.0, 2.0, 3.0], [0.0] * 4, "LINEAR"),
            ([], [], "LINEAR"),
            ([1.0, 2.0], [0.0, 0.0], "WOBBLY"),
            ([1.0, 2.0], [0.0, 0.0], ["LINEAR"]),
            ([1.0, 2.0], [0.0, 0.0], [1, 99]),
        ]
        for frames, column, interpolation in bad:
            with self.subTest(frames=frames, interpolation=interpolation):
                with self.assertRaises(ValueError):
                    self.keys.write_keys(fcurve, frames, column, interpolation)
                self.assert_keys(fcurve, values[:, 0], KEY_INTERPOLATION)
        # write_channels validates every column before writing any.
        broken = values.copy()
        broken[2, 2] = np.nan
        with self.assertRaises(ValueError):
            self.keys.write_channels(channels, FRAMES + 1.0, broken)
        for i, fcurve in enumerate(self.fc.find_fcurves(channels)):
            self.assert_keys(fcurve, values[:, i], KEY_INTERPOLATION)

    def test_key_frames_is_the_union(self):
        obj, _ = self.owners("XYZ")
        channels = self.fc.rotation_channels(obj)
        fcurves = self.fc.ensure_fcurves(channels)
        self.keys.write_keys(fcurves[0], [1.0, 5.0], [0.0, 1.0])
        self.keys.write_keys(fcurves[2], [3.0, 5.0, 8.0], [0.0, 1.0, 2.0])
        np.testing.assert_array_equal(self.keys.key_frames([*fcurves, None]), [1.0, 3.0, 5.0, 8.0])
        self.assertEqual(len(self.keys.key_frames([None])), 0)

    def test_unkeyed_owner_has_no_fcurves(self):
        obj, bone = self.owners("XYZ")
        for owner in (obj, bone):
            self.assertEqual(self.fc.find_fcurves(self.fc.rotation_channels(owner)), [None] * 3)
        self.assertIsNone(self.fc.assigned_action(obj))

    def test_evaluate_channels_without_fcurves_holds_the_property(self):
        obj, _ = self.owners("QUATERNION")
        obj.rotation_quaternion = (0.5, 0.5, -0.5, 0.5)
        channels = self.fc.rotation_channels(obj)
        fcurves = self.fc.ensure_fcurves(channels)
        self.keys.write_keys(fcurves[1], [1.0, 3.0], [0.25, 0.75])
        collection = self.fc.fcurve_collection(obj)
        for i in (0, 2, 3):
            collection.remove(fcurves[i])
        self.assertEqual(self.fc.find_fcurves(channels), [None, fcurves[1], None, None])
        evaluated = self.keys.evaluate_channels(channels, [1.0, 2.0, 3.0])
        np.testing.assert_allclose(evaluated[:, 1], [0.25, 0.5, 0.75])
        np.testing.assert_array_equal(evaluated[:, [0, 2, 3]], [[0.5, -0.5, 0.5]] * 3)

    def test_remove_fcurves(self):
        obj, bone = self.owners("AXIS_ANGLE")
        for owner in (obj, bone):
            channels = self.fc.rotation_channels(owner)
            self.keys.write_channels(channels, FRAMES, key_values(4, 8))
            self.assertEqual(self.fc.remove_fcurves(channels), 4)
            self.assertEqual(self.fc.find_fcurves(channels), [None] * 4)
            self.assertEqual(self.fc.remove_fcurves(channels), 0)


class TestNativeSampler(FCurveTestCase):
    """sampling.read_curve and sample_curves (the native evaluate_keyed_curves) against
    this Blender's own FCurve.evaluate, at sub-frames, at and next to the keys, and outside
    them: every handle type, handles longer than their segment, overshooting handles, every
    interpolation the sampler takes, and the curves it leaves to Blender."""

    def curve(self, obj, index, keys, handle, seed, interpolation=None):
        """An F-curve of `obj`'s rotation_euler[index] with keys (frame, value) of one handle
        type; FREE ones get random handles reaching up to twice the segment (shortened by the
        evaluation where longer)."""
        rng = np.random.default_rng(seed)
        fcurve = self.fc.ensure_fcurves(self.fc.rotation_channels(obj))[index]
        for frame, value in keys:
            point = fcurve.keyframe_points.insert(frame, value)
            point.handle_left_type = point.handle_right_type = handle
            if interpolation is not None:
                point.interpolation = interpolation
        fcurve.update()
        if handle == "FREE":
            for point in fcurve.keyframe_points:
                x, y = point.co
                point.handle_left = (x - rng.uniform(0.1, 12.0), y + rng.uniform(-3.0, 3.0))
                point.handle_right = (x + rng.uniform(0.1, 12.0), y + rng.uniform(-3.0, 3.0))
        return fcurve

    def times(self, frames):
        """Sub-frames over and beyond the keys, the keys and times 0.00005 and 0.0002 off them."""
        grid = np.arange(frames[0] - 2.0, frames[-1] + 2.0, 0.0371)
        near = np.concatenate([frames + d for d in (0.0, -5e-5, 5e-5, -2e-4, 2e-4)])
        return np.sort(np.concatenate([grid, near]))

    def assert_matches_blender(self, fcurves, native):
        reads = [suite.addon_module("sampling").read_curve(fcurve) for fcurve in fcurves]
        self.assertEqual([read.native for read in reads], [native] * len(fcurves))
        frames = reads[0].keys().frames
        times = self.times(frames)
        sampling = suite.addon_module("sampling")
        got = sampling.sample_curves(
            [[(fcurve, read, None) for fcurve, read in zip(fcurves, reads, strict=True)]], [times]
        )[0]
        for i, fcurve in enumerate(fcurves):
            expected = np.array([fcurve.evaluate(t) for t in times])
            # Blender evaluates in float32: the same float32 numbers, to a few of their ulps.
            error = np.abs(got[:, i] - expected)
            worst = int(np.argmax(error / (1.0 + np.abs(expected))))
            self.assertTrue(
                (error <= 4e-6 * (1.0 + np.abs(expected))).all(),
                f"{fcurve.data_path}[{fcurve.array_index}] at {times[worst]}: "
                f"{got[worst, i]} against Blender's {expected[worst]}",
            )

    def test_every_handle_type_and_interpolation(self):
        keys = [(1.0, 0.5), (4.25, 2.0), (10.0, -1.5), (10.6, 3.0), (22.0, 3.0), (30.0, -0.25)]
        for seed, handle in enumerate(("AUTO_CLAMPED", "AUTO", "VECTOR", "ALIGNED", "FREE")):
            with self.subTest(handle=handle):
                suite.fresh_file()
                obj = suite.new_object("Sampled", "XYZ")
                curves = [
                    self.curve(obj, 0, keys, handle, seed),
                    self.curve(obj, 1, keys[::-1][:1] + keys[1:4], handle, seed + 10, "LINEAR"),
                    self.curve(obj, 2, keys, handle, seed + 20),
                ]
                for point in list(curves[2].keyframe_points)[1::3]:
                    point.interpolation = "CONSTANT"
                self.assert_matches_blender([curves[0], curves[2]], native=True)
                self.assert_matches_blender([curves[1]], native=True)

    def test_one_key(self):
        obj = suite.new_object("Single", "XYZ")
        self.assert_matches_blender([self.curve(obj, 0, [(7.0, 1.25)], "AUTO_CLAMPED", 0)], True)

    def test_curves_left_to_blender(self):
        keys = [(1.0, 0.5), (6.0, 2.0), (13.0, -1.0)]
        obj = suite.new_object("Left", "XYZ")
        eased = self.curve(obj, 0, keys, "AUTO_CLAMPED", 0, "SINE")
        extrapolated = self.curve(obj, 1, keys, "AUTO_CLAMPED", 1)
        extrapolated.extrapolation = "LINEAR"
        modified = self.curve(obj, 2, keys, "AUTO_CLAMPED", 2)
        modified.modifiers.new("NOISE")
        self.assert_matches_blender([eased, extrapolated, modified], native=False)


class TestPoseBonesShareTheArmatureAction(FCurveTestCase):
    def test_two_bones_one_action(self):
        rig = suite.new_armature("Rig", [BONE, "other"])
        values = {}
        for seed, bone in enumerate(rig.pose.bones):
            bone.rotation_mode = "QUATERNION"
            values[bone.name] = key_values(4, seed + 20)
            self.keys.write_channels(self.fc.rotation_channels(bone), FRAMES, values[bone.name])
        action = self.fc.assigned_action(rig)
        self.assertIsNotNone(action)
        self.assertEqual(len(bpy.data.actions), 1)
        self.assertEqual(len(assigned_fcurves(rig)), 8)
        for bone in rig.pose.bones:
            for i, fcurve in enumerate(self.fc.find_fcurves(self.fc.rotation_channels(bone))):
                self.assert_keys(fcurve, values[bone.name][:, i], ["LINEAR"] * len(FRAMES))


class TestActions(FCurveTestCase):
    def keyed_object(self):
        obj = suite.new_object("Thing", "XYZ")
        channels = self.fc.rotation_channels(obj)
        values = key_values(3, 30)
        self.keys.write_channels(channels, FRAMES, values, KEY_INTERPOLATION)
        # A channel the add-on does not write, keyed by Blender itself.
        obj.location = (1.0, 2.0, 3.0)
        obj.keyframe_insert("location", index=0, frame=2.0)
        return obj, channels, values

    def test_first_write_creates_an_action_with_a_slot(self):
        obj = suite.new_object("Thing", "QUATERNION")
        self.keys.write_channels(self.fc.rotation_channels(obj), FRAMES, key_values(4, 31))
        action = obj.animation_data.action
        self.assertIsNotNone(action)
        if self.fc.SLOTTED_ACTIONS:
            slot = obj.animation_data.action_slot
            self.assertIsNotNone(slot)
            self.assertEqual(list(action.slots), [slot])
            self.assertEqual(slot.target_id_type, "OBJECT")
            self.assertEqual(len(assigned_fcurves(obj)), 4)
        else:
            self.assertEqual(len(action.fcurves), 4)

    def test_new_empty_action_keeps_the_old_one(self):
        obj, channels, values = self.keyed_object()
        old = obj.animation_data.action
        self.assertFalse(old.use_fake_user)
        new = self.fc.new_action(obj)
        self.assertEqual(obj.animation_data.action, new)
        self.assertNotEqual(new, old)
        self.assertTrue(old.use_fake_user)
        self.assertGreaterEqual(old.users, 1)
        self.assertEqual(new.name, f"{old.name} (orientkit)")
        self.assertEqual(self.fc.find_fcurves(channels), [None] * 3)
        if self.fc.SLOTTED_ACTIONS:
            slot = obj.animation_data.action_slot
            self.assertIsNotNone(slot)
            self.assertEqual(list(new.slots), [slot])
            self.assertEqual(len(new.layers), 1)
            self.assertEqual(len(new.layers[0].strips), 1)
            self.assertIsNotNone(new.layers[0].strips[0].channelbag(slot))
            # The old action's slot is still in the old action, with its channelbag.
            self.assertEqual(len(old.slots), 1)
        # Writing now goes into the new action, the old keys stay.
        new_values = key_values(3, 32)
        self.keys.write_channels(channels, FRAMES, new_values)
        self.assertEqual(len(assigned_fcurves(obj)), 3)
        old_rotation = [f for f in self._old_fcurves(old, obj) if f.data_path == "rotation_euler"]
        self.assertEqual(len(old_rotation), 3)
        for fcurve in old_rotation:
            self.assert_keys(fcurve, values[:, fcurve.array_index], KEY_INTERPOLATION)

    def _old_fcurves(self, old, obj):
        return fcurves_of_action(old, old.slots[0].identifier if hasattr(old, "slots") else None)

    def test_new_action_copy_keeps_other_channels(self):
        obj, channels, values = self.keyed_object()
        old = obj.animation_data.action
        new = self.fc.new_action(obj, name="Baked", copy=True)
        self.assertEqual(new.name, "Baked")
        self.assertTrue(old.use_fake_user)
        self.assertFalse(new.use_fake_user)
        self.assertEqual(obj.animation_data.action, new)
        paths = sorted((f.data_path, f.array_index) for f in assigned_fcurves(obj))
        self.assertEqual(paths, [("location", 0)] + [("rotation_euler", i) for i in range(3)])
        for i, fcurve in enumerate(self.fc.find_fcurves(channels)):
            self.assert_keys(fcurve, values[:, i], KEY_INTERPOLATION)
        if self.fc.SLOTTED_ACTIONS:
            self.assertEqual(obj.animation_data.action_slot.identifier, old.slots[0].identifier)
            self.assertIn(obj.animation_data.action_slot, list(new.slots))
        # The copy is independent of the original.
        self.keys.write_channels(channels, FRAMES, key_values(3, 33))
        for fcurve in self._old_fcurves(old, obj):
            if fcurve.data_path == "rotation_euler":
                self.assert_keys(fcurve, values[:, fcurve.array_index], KEY_INTERPOLATION)

    def test_new_action_for_unanimated_id(self):
        obj = suite.new_object("Bare", "XYZ")
        action = self.fc.new_action(obj)
        self.assertEqual(action.name, "BareAction (orientkit)")
        self.assertEqual(self.fc.assigned_action(obj), action)
        self.assertEqual(self.fc.find_fcurves(self.fc.rotation_channels(obj)), [None] * 3)

    def test_old_action_survives_save_and_reload(self):
        obj, _, _ = self.keyed_object()
        old_name = obj.animation_data.action.name
        self.fc.new_action(obj)
        with tempfile.TemporaryDirectory() as tmp:
            path = str(Path(tmp) / "kept.blend")
            bpy.ops.wm.save_as_mainfile(filepath=path)
            bpy.ops.wm.open_mainfile(filepath=path)
            self.assertIn(old_name, bpy.data.actions)
            self.assertIn(f"{old_name} (orientkit)", bpy.data.actions)
        suite.fresh_file()

    def test_shared_action_slots_stay_apart(self):
        first = suite.new_object("First", "XYZ")
        second = suite.new_object("Second", "XYZ")
        a = self.fc.rotation_channels(first)
        b = self.fc.rotation_channels(second)
        self.keys.write_channels(a, FRAMES, key_values(3, 40))
        action = first.animation_data.action
        second.animation_data_create().action = action
        if self.fc.SLOTTED_ACTIONS:
            slot = action.slots.new(id_type="OBJECT", name=second.name)
            second.animation_data.action_slot = slot
            self.assertEqual(self.fc.find_fcurves(b), [None] * 3)
            values = key_values(3, 41)
            self.keys.write_channels(b, FRAMES, values)
            for i, fcurve in enumerate(self.fc.find_fcurves(b)):
                self.assert_keys(fcurve, values[:, i], ["LINEAR"] * len(FRAMES))
            first_curves = self.fc.find_fcurves(a)
            self.assertTrue(set(first_curves).isdisjoint(self.fc.find_fcurves(b)))
        else:
            # Without slots a shared action animates both IDs with the same F-curves.
            self.assertEqual(self.fc.find_fcurves(a), self.fc.find_fcurves(b))


class TestSkipReasons(FCurveTestCase):
    def test_clean_owner(self):
        obj, bone = self.owners("XYZ")
        for owner in (obj, bone):
            channels = self.fc.rotation_channels(owner)
            self.assertIsNone(self.fc.skip_reason(channels))
            self.keys.write_channels(channels, FRAMES, key_values(3, 50))
            self.assertIsNone(self.fc.skip_reason(channels))

    def test_locked_fcurve(self):
        obj, bone = self.owners("QUATERNION")
        for owner in (obj, bone):
            channels = self.fc.rotation_channels(owner)
            fcurves = self.keys.write_channels(channels, FRAMES, key_values(4, 51))
            fcurves[2].lock = True
            self.assertEqual(self.fc.locked_fcurves(fcurves), [fcurves[2]])
            self.assertIn("locked", self.fc.skip_reason(channels))
            fcurves[2].lock = False
            fcurves[0].group.lock = True
            self.assertEqual(len(self.fc.locked_fcurves(fcurves)), 4)
            self.assertIn("locked", self.fc.skip_reason(channels))
            fcurves[0].group.lock = False
            self.assertIsNone(self.fc.skip_reason(channels))

    def test_driven_rotation(self):
        obj, bone = self.owners("XYZ")
        for owner in (obj, bone):
            channels = self.fc.rotation_channels(owner)
            owner.driver_add(channels.prop, 1)
            self.assertEqual(self.fc.driven_indices(channels), [1])
            self.assertIn("driven", self.fc.skip_reason(channels))
            # A driver on another property does not block.
            other = self.fc.rotation_channels(owner, "QUATERNION")
            self.assertEqual(self.fc.driven_indices(other), [])

    def test_linked_and_override_data(self):
        obj = suite.new_object("Linked", "XYZ")
        self.keys.write_channels(self.fc.rotation_channels(obj), FRAMES, key_values(3, 52))
        with suite.saved_library() as library:
            linked = suite.linked_object(library, "Linked")
            self.assertIsNotNone(linked.library)
            self.assertTrue(self.fc.is_linked_or_override(linked))
            reason = self.fc.skip_reason(self.fc.rotation_channels(linked))
            self.assertIn("linked", reason)

            override = linked.override_create(remap_local_usages=True)
            self.assertIsNotNone(override.override_library)
            self.assertIsNone(override.library)
            self.assertTrue(self.fc.is_linked_or_override(override))
            self.assertIn("override", self.fc.skip_reason(self.fc.rotation_channels(override)))
            suite.fresh_file()

    def test_local_object_with_linked_action(self):
        obj = suite.new_object("Keyed", "XYZ")
        self.keys.write_channels(self.fc.rotation_channels(obj), FRAMES, key_values(3, 53))
        action_name = obj.animation_data.action.name
        with suite.saved_library("actions.blend") as library:
            (action,) = suite.linked_actions(library, [action_name])
            local = suite.new_object("Keyed", "XYZ")
            local.animation_data_create().action = action
            reason = self.fc.skip_reason(self.fc.rotation_channels(local))
            self.assertIn("action", reason)
            suite.fresh_file()


if __name__ == "__main__":
    unittest.main()
