"""The bake's reading of an owner's keys (bake_groups.read_bake: its union of key frames and its
key values in the native layout) against sampling's own readers as the oracle, and the bake's
passes over many owners at once against each owner alone."""

import math
import unittest

import blender_helpers as base
import bpy
import numpy as np

QUATS = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.6, 0.8, 0.0, 0.0]]


class TestBlockRead(base.OperatorTestCase):
    def setUp(self):
        super().setUp()
        self.groups = base.suite.addon_module("bake_groups")
        self.keys = base.suite.addon_module("keys")
        self.sampling = base.suite.addon_module("sampling")
        self.summary = base.suite.addon_module("bake").BakeSummary()

    def reads(self, owner):
        """(the bake's BakeRead, the oracle's union and key values)."""
        read = self.groups.read_bake(owner, self.summary, None, None)
        curves = read.curves
        oracle_keys = self.keys.read_many(curves)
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


class TestReadBakes(base.OperatorTestCase):
    """bake_groups.read_bakes (the owners of each rotation mode read in one pass) against
    read_bake of each owner alone, on owners of several modes, some whose F-curves key
    different frames, miss a channel or have a modifier."""

    def setUp(self):
        super().setUp()
        self.groups = base.suite.addon_module("bake_groups")
        self.summary = base.suite.addon_module("bake").BakeSummary()

    def owners(self):
        rng = np.random.default_rng(5)
        owners = []
        for i, mode in enumerate(["QUATERNION", "ZXY", "QUATERNION", "XYZ", "QUATERNION", "ZXY"]):
            frames = np.sort(rng.choice(40, size=3 + i, replace=False)).astype(float) + 0.5 * (
                i == 3
            )
            count = 4 if mode == "QUATERNION" else 3
            interpolation = ["BEZIER", "CONSTANT", "LINEAR"] * 3
            obj = self.keyed_object(
                f"R{i}",
                mode,
                frames,
                rng.normal(size=(len(frames), count)),
                interpolation[: len(frames)],
            )
            owners.append(obj)
        curves = base.rotation_fcurves(owners[2])
        curves[1].keyframe_points.insert(2.25, 0.5)  # keys another frame too
        base.rotation_fcurves(owners[4])[0].modifiers.new("CYCLES")
        fcurves = base.suite.addon_module("fcurves")
        fcurves.fcurve_collection(owners[5]).remove(base.rotation_fcurves(owners[5])[1])
        return owners

    def test_same_reads_as_each_owner_alone(self):
        owners = self.owners()
        for frame_start, frame_end in ((None, None), (3, None), (None, 30), (2, 35)):
            found = [self.groups.read_owner(o, self.summary) for o in owners]
            together = self.groups.read_bakes(found, frame_start, frame_end)
            for owner, read in zip(owners, together, strict=True):
                alone = self.groups.read_bake(owner, self.summary, frame_start, frame_end)
                for name in ("frames", "keyed", "constant", "interpolation", "stepped"):
                    got, expected = getattr(read.union, name), getattr(alone.union, name)
                    self.assertEqual(got.dtype, expected.dtype)
                    np.testing.assert_array_equal(got, expected)
                self.assertEqual(read.union.shared, alone.union.shared)
                np.testing.assert_array_equal(read.keyed, alone.keyed)
                self.assertEqual((read.start, read.end), (alone.start, alone.end))
                self.assertEqual(type(read.start), type(alone.start))
        self.assertEqual([r.union.shared for r in together], [True, True, False, True, True, True])

    def test_a_range_ending_before_it_starts_names_the_first_such_owner(self):
        owners = self.owners()
        found = [self.groups.read_owner(o, self.summary) for o in owners]
        with self.assertRaisesRegex(ValueError, "^R0: frame_end .* is before frame_start 60.0"):
            self.groups.read_bakes(found, 60, None)


class TestOwnerSearches(base.OperatorTestCase):
    """sampling's passes over many owners at once (owners_searchsorted, clear_of_keys,
    owners_removed_keys) against numpy and removed_keys on each owner alone, on rows that lie
    within an ulp of each other, on the quarter-frame grid and off it, and not finite."""

    def setUp(self):
        super().setUp()
        self.sampling = base.suite.addon_module("sampling")

    def owners(self, rng, count):
        rows, wanted = [], []
        for _ in range(count):
            base_frame = rng.choice([0.0, -5.0, 1e6, 3e12])
            keys_at = np.unique(
                np.round(rng.uniform(0, 20, rng.integers(1, 8)), rng.integers(0, 4))
            )
            keys_at = keys_at + base_frame
            grid = np.arange(base_frame, base_frame + 20, rng.choice([1.0, 0.25, 0.005]))
            near = rng.choice([0.009, 0.0101, 0.01, 1e-7, 0.02])
            times = np.unique(np.concatenate([grid, keys_at, keys_at + near, keys_at - 0.01]))
            times = np.concatenate([times, np.nextafter(keys_at, np.inf)])
            rows.append(np.unique(times))
            wanted.append(keys_at)
        return rows, wanted

    def test_many_owners_as_each_alone(self):
        sampling = self.sampling
        rng = np.random.default_rng(11)
        for trial in range(300):
            times, keys_at = self.owners(rng, [1, 3, 40][trial % 3])
            if trial % 37 == 5:
                times[0][len(times[0]) // 2] = np.nan
            offsets = sampling.row_offsets([len(t) for t in times])
            key_offsets = sampling.row_offsets([len(k) for k in keys_at])
            all_times, all_keys = np.concatenate(times), np.concatenate(keys_at)
            at = sampling.owners_searchsorted(all_times, offsets, all_keys, key_offsets)
            expected = np.concatenate(
                [np.searchsorted(t, k) for t, k in zip(times, keys_at, strict=True)]
            )
            np.testing.assert_array_equal(at, expected)
            clear = sampling.clear_of_keys(all_times, all_keys, offsets, key_offsets)
            for j, (t, k) in enumerate(zip(times, keys_at, strict=True)):
                gap = np.abs(t[:, None] - k[None, :]).min(axis=1)
                alone = (gap == 0.0) | (gap >= 0.01) | (len(k) < 2)
                np.testing.assert_array_equal(clear[offsets[j] : offsets[j + 1]], alone)
            if trial % 37 == 5:
                continue
            keyed = rng.integers(1, 5, len(all_keys))
            start = np.array([k[0] for k in keys_at]) + rng.uniform(-1, 3, len(keys_at))
            end = start + rng.uniform(0, 15, len(keys_at))
            written = [t[rng.random(len(t)) < 0.7] for t in times]
            removed = sampling.owners_removed_keys(
                all_keys,
                keyed,
                key_offsets,
                np.concatenate(written),
                sampling.row_offsets([len(t) for t in written]),
                start,
                end,
            )
            for j, (k, t) in enumerate(zip(keys_at, written, strict=True)):
                union = sampling.UnionKeys(
                    k, keyed[key_offsets[j] : key_offsets[j + 1]], None, None
                )
                self.assertEqual(removed[j], sampling.removed_keys(union, t, start[j], end[j]))


class TestOwnerBlockRead(base.OperatorTestCase):
    """keys.read_many against each F-curve read on its own (keys.read_keys), and
    sampling.read_curve against the per-attribute foreach_get reads, on curves of other lengths,
    an empty one and a missing one."""

    def setUp(self):
        super().setUp()
        self.keys = base.suite.addon_module("keys")
        self.sampling = base.suite.addon_module("sampling")

    def curves(self):
        """An empty F-curve, None (a channel without one), one of three BEZIER keys and one of
        two LINEAR keys beside a CONSTANT one, at frames of their own."""
        obj = self.keyed_object(
            "B", "QUATERNION", [1, 7.25, 20], QUATS, ["BEZIER", "CONSTANT", "LINEAR"]
        )
        curves = base.rotation_fcurves(obj)
        for point in curves[1].keyframe_points:
            point.interpolation = "LINEAR"
        curves[1].keyframe_points.insert(30.5, -0.75).interpolation = "CONSTANT"
        curves[2].keyframe_points.clear()
        for curve in curves:
            curve.update()
        return [curves[0], None, curves[1], curves[2], curves[3]]

    @staticmethod
    def attribute(curve, name, width, dtype=np.float32):
        points = curve.keyframe_points
        out = np.empty(len(points) * width, dtype=dtype)
        points.foreach_get(name, out)
        return out.reshape(len(points), width) if width > 1 else out

    def assert_read_keys(self, curves):
        """keys.read_many(curves) is keys.read_keys of each F-curve (None stays None): the
        same dtypes and numbers, in contiguous arrays."""
        reads = self.keys.read_many(curves)
        self.assertEqual(len(reads), len(curves))
        for curve, read in zip(curves, reads, strict=True):
            if curve is None:
                self.assertIsNone(read)
                continue
            alone = self.keys.read_keys(curve)
            for name in ("frames", "values", "interpolation"):
                got, expected = getattr(read, name), getattr(alone, name)
                self.assertEqual(got.dtype, expected.dtype)
                np.testing.assert_array_equal(got, expected)
                self.assertTrue(got.flags.c_contiguous)

    def test_read_many_gives_read_keys_of_each_curve(self):
        self.assert_read_keys(self.curves())

    def test_read_many_gives_read_keys_across_its_buffers(self):
        """F-curves whose keys fill several of keys.read_many's shared buffers: one past
        READ_CHUNK_KEYS alone, two together, an empty one, a missing one."""
        chunk = self.keys.READ_CHUNK_KEYS
        names = list(self.keys.INTERPOLATION)
        rng = np.random.default_rng(7)
        curves = []
        for i, count in enumerate((3, chunk + 5, chunk // 2, 0, chunk // 2 + 1, 1)):
            channels = self.fc.rotation_channels(base.suite.new_object(f"R{i}", "XYZ"))
            if count == 0:
                curve = self.keys.write_channels(channels, [1.0], np.zeros((1, 3)))[0]
                curve.keyframe_points.clear()
            else:
                frames = np.cumsum(rng.uniform(0.5, 2.0, count))
                values = rng.uniform(-3.0, 3.0, (count, 3)) + 1e-9
                modes = [names[j % len(names)] for j in range(i, i + count)]
                curve = self.keys.write_channels(channels, frames, values, modes)[1]
            self.assertEqual(len(curve.keyframe_points), count)
            curves.append(curve)
        curves.insert(2, None)
        self.assert_read_keys(curves)

    def test_read_curve_gives_every_attribute_as_blender_stores_it(self):
        for curve in self.curves():
            if curve is None:
                continue
            read = self.sampling.read_curve(curve)
            for side in ("co", "handle_left", "handle_right"):
                np.testing.assert_array_equal(getattr(read, side), self.attribute(curve, side, 2))
            modes = self.attribute(curve, "interpolation", 1, np.int32)
            np.testing.assert_array_equal(read.interpolation, modes)
            self.assertEqual(read.native, len(modes) > 0)
            alone = self.keys.read_keys(curve)
            np.testing.assert_array_equal(read.keys().frames, alone.frames)
            np.testing.assert_array_equal(read.keys().values, alone.values)

    def test_linear_curves_sample_as_blender_evaluates_them(self):
        curve = self.curves()[2]  # LINEAR and CONSTANT keys
        read = self.sampling.read_curve(curve)
        times = np.linspace(0.0, 32.0, 301)
        got = self.sampling.sample_curves([[(curve, read, None)]], [times])[0][:, 0]
        expected = np.array([curve.evaluate(t) for t in times])
        np.testing.assert_allclose(got, expected, rtol=0, atol=4e-6)


class TestOwnerBuffers(base.OperatorTestCase):
    """keys.owner_buffers (every owner's write buffers made at once) against keys.channel_buffers
    of each owner alone: the same numbers and dtypes, with and without handles."""

    def test_same_buffers_as_each_owner_alone(self):
        keys = base.suite.addon_module("keys")
        rng = np.random.default_rng(3)
        counts = [3, 1, 5]
        frames = np.concatenate([np.sort(rng.uniform(0, 50, n)) for n in counts])
        values = rng.normal(size=(len(frames), 4))
        modes = rng.integers(0, 3, len(frames)).astype(np.int32)
        left, right = (rng.normal(size=(len(frames), 4, 2)) for _ in range(2))
        offsets = np.concatenate([[0], np.cumsum(counts)])
        for handles in (None, (left, right)):
            together = keys.owner_buffers(frames, values, modes, offsets, handles=handles)
            for j, owner in enumerate(together):
                rows = slice(offsets[j], offsets[j + 1])
                own = None if handles is None else (left[rows], right[rows])
                alone = keys.channel_buffers(frames[rows], values[rows], modes[rows], "o", own)
                self.assertEqual(len(owner), len(alone))
                for got, expected in zip(owner, alone, strict=True):
                    self.assertEqual(len(got), 2 if handles is None else 4)
                    for a, b in zip(got, expected, strict=True):
                        self.assertEqual(a.dtype, b.dtype)
                        np.testing.assert_array_equal(a, b)
        bad = left.copy()
        bad[4, 2, 1] = np.nan
        self.assertIsNone(keys.owner_buffers(frames, values, modes, offsets, handles=(bad, right)))


class TestKeyedSlerpTogether(base.OperatorTestCase):
    """A fitted slerp bake takes the animator's quaternion keys with slerp handles for all
    owners in one native call (bake_groups.keyed_slerp): every owner gets, bit for bit, the
    keys and handles it gets baked alone, whether its keys were taken (small turns within the
    tolerance) or not (turns of over 90 degrees, a stepped segment, an Euler owner)."""

    TOLERANCE = math.radians(0.01)

    def owners(self):
        rng = np.random.default_rng(11)
        owners = []
        for i, step in enumerate([0.3, 2.6, 0.2, 2.9, 0.4, None, 0.3]):
            frames = np.sort(rng.choice(np.arange(1, 60), size=3 + i % 3, replace=False))
            if step is None:  # an Euler owner
                values = rng.normal(size=(len(frames), 3))
                owners.append(self.keyed_object(f"K{i}", "XYZ", frames, values, select=False))
                continue
            interpolation = ["BEZIER"] * len(frames)
            if i == 6:
                interpolation[1] = "CONSTANT"  # a stepped segment: not slerp keys
            values = base.random_quats(rng, len(frames), step)
            owners.append(
                self.keyed_object(f"K{i}", "QUATERNION", frames, values, interpolation, False)
            )
        return owners

    def written(self, owner):
        """Every attribute the bake writes of each rotation key, as Blender stores it."""
        out = []
        for fcurve in base.rotation_fcurves(owner):
            points = fcurve.keyframe_points
            for name in ("co", "handle_left", "handle_right"):
                buffer = np.empty(2 * len(points), dtype=np.float32)
                points.foreach_get(name, buffer)
                out.append(buffer.tobytes())
            out.append([(p.interpolation, p.handle_left_type, p.handle_right_type) for p in points])
        return out

    def bake_selected(self, owners):
        for obj in bpy.data.objects:
            obj.select_set(obj in owners)
        bpy.context.view_layer.objects.active = owners[0]
        result, _ = self.bake(method="SLERP", tolerance=self.TOLERANCE)
        self.assertEqual(result, {"FINISHED"})

    def test_each_owner_gets_the_keys_it_gets_alone(self):
        owners = self.owners()
        keyed = [len(base.rotation_fcurves(o)[0].keyframe_points) for o in owners]
        self.bake_selected(owners)
        together = [self.written(o) for o in owners]
        baked = [len(base.rotation_fcurves(o)[0].keyframe_points) for o in owners]
        # Some owners' keys were taken as they are, some were not (the check is not vacuous).
        taken = [b == k for b, k in zip(baked, keyed, strict=True)]
        self.assertTrue(taken[0] and taken[2] and taken[4], (keyed, baked))
        self.assertFalse(taken[1], (keyed, baked))
        for j in range(len(owners)):
            base.suite.fresh_file()
            owners = self.owners()
            self.bake_selected([owners[j]])
            self.assertEqual(self.written(owners[j]), together[j], owners[j].name)


if __name__ == "__main__":
    unittest.main()
