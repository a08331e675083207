"""The bake's reading of an owner's keys (bake_groups.read_bake: its union of key frames and its
key values in the native layout) against sampling's own readers as the oracle."""

import unittest

import blender_helpers as base
import numpy as np

QUATS = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.6, 0.8, 0.0, 0.0]]


class TestBlockRead(base.OperatorTestCase):
    def setUp(self):
        super().setUp()
        self.groups = base.suite.addon_module("bake_groups")
        self.sampling = base.suite.addon_module("sampling")
        self.summary = base.suite.addon_module("bake").BakeSummary()

    def reads(self, owner):
        """(the bake's BakeRead, the oracle's union and key values)."""
        read = self.groups.read_bake(owner, self.summary, None, None)
        curves = read.curves
        oracle_keys = self.sampling.read_all(curves)
        union = self.sampling.union_keys(oracle_keys)
        values = self.sampling.keyed_values(
            read.channels, curves, oracle_keys, union.frames, union.shared
        )
        return read, union, values

    def assert_same(self, read, union, values):
        np.testing.assert_array_equal(read.union.frames, union.frames)
        np.testing.assert_array_equal(read.union.keyed, union.keyed)
        np.testing.assert_array_equal(read.union.constant, union.constant)
        np.testing.assert_array_equal(read.union.interpolation, union.interpolation)
        self.assertEqual(read.union.shared, union.shared)
        mode = read.channels.mode
        np.testing.assert_array_equal(read.keyed, self.sampling.to_native(mode, values))

    def test_rotation_keyed_as_a_whole_is_read_as_the_readers_read_it(self):
        obj = self.keyed_object(
            "Q", "QUATERNION", [1, 7.5, 20], QUATS, ["BEZIER", "CONSTANT", "LINEAR"]
        )
        read, union, values = self.reads(obj)
        self.assert_same(read, union, values)
        np.testing.assert_array_equal(read.union.stepped, [False, True])
        self.assertTrue(read.keyed.flags.c_contiguous)

    def test_euler_keys_are_read_in_the_order_of_the_native_layout(self):
        values = np.radians([[10.0, 20.0, 30.0], [40.0, -50.0, 60.0]])
        obj = self.keyed_object("E", "ZXY", [1, 11], values)
        read, union, expected = self.reads(obj)
        self.assert_same(read, union, expected)
        # ZXY: the native angles are (z, x, y).
        np.testing.assert_allclose(read.keyed[1], values[1][[2, 0, 1]], rtol=0, atol=1e-6)

    def test_channels_keyed_on_different_frames_fall_back_to_the_union(self):
        obj = self.keyed_object("D", "QUATERNION", [1, 11], QUATS[:2])
        curve = base.rotation_fcurves(obj)[2]
        curve.keyframe_points.insert(5.0, 0.25)
        read, union, values = self.reads(obj)
        self.assert_same(read, union, values)
        np.testing.assert_array_equal(read.union.frames, [1.0, 5.0, 11.0])

    def test_a_missing_channel_or_a_modifier_falls_back(self):
        obj = self.keyed_object("M", "QUATERNION", [1, 11], QUATS[:2])
        curves = base.rotation_fcurves(obj)
        curves[0].modifiers.new("CYCLES")
        read, union, values = self.reads(obj)
        self.assert_same(read, union, values)
        curves[0].modifiers.remove(curves[0].modifiers[0])
        base.suite.addon_module("fcurves").fcurve_collection(obj).remove(curves[3])
        read, union, values = self.reads(obj)
        self.assert_same(read, union, values)


if __name__ == "__main__":
    unittest.main()
