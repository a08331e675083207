"""convert_rotation_mode's tolerance held at every time against the motion Blender played before
the conversion: keyed scenes (an animator's BEZIER keys with large steps between them, fast
random motion, quaternion sign flips, LINEAR capture-like keys at almost every frame) converted
at 0.1° and
0.01°, then the old and new F-curves, each evaluated by Blender, compared at 1500 random
sub-frame times per owner that no code samples on (the conversion checks quarter frames and the
midpoints it inserts, all dyadic fractions of a frame)."""

import math
import os
import re
import unittest

import blender_helpers as base
import bpy
import numpy as np

# What Blender plays may exceed the bound by its own float32 arithmetic, which the bound leaves
# out (native/include/orientkit/fit.hpp): the cubics' evaluation (~1e-5°) and the Bezier
# parameter solved to float32's time spacing (4e-6 frames below frame 64, times up to ~100° a
# frame here: 4e-4°).
FLOAT32_EVAL_DEG = 5e-4
TOLERANCES_DEG = (0.1, 0.01)


def random_times(rng, first, last, n=1500):
    """Times between first and last: f + 0.1234567 at every frame f and random offsets."""
    frames = np.arange(first, last)
    return np.sort(np.concatenate([frames + 0.1234567, rng.uniform(first, last, n - len(frames))]))


def animator_keys(rng, mode, n_keys=9):
    """Key frames with steps of 1 to 9 frames and random values in Blender's layout for `mode`
    (turns of up to 180° between keys; quaternion signs random, so some keys flip)."""
    frames = np.cumsum(np.concatenate([[1.0], rng.integers(1, 10, n_keys - 1)]))
    if mode == "QUATERNION":
        q = rng.normal(size=(n_keys, 4))
        return frames, q / np.linalg.norm(q, axis=1, keepdims=True)
    return frames, rng.uniform(-3.0, 3.0, size=(n_keys, 3))


def capture_keys(rng, n_frames=60):
    """LINEAR keys of a quaternion walk of ~6° a frame with three sign flips, at every frame but
    three (sparse by sampling.dense_keys, as the capture fr2_desk_orb is: the conversion follows
    Blender's playback, which passes near zero norm across a flip and turns fast there)."""
    frames = np.delete(np.arange(1.0, n_frames + 1.0), [9, 26, 40])
    q = np.cumsum(rng.normal(scale=0.05, size=(len(frames), 4)), axis=0) + [1.0, 0.0, 0.0, 0.0]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    for at in (15, 31, 47):
        q[at:] *= -1.0
    return frames, q


class TestConvertBetweenFrames(base.OperatorTestCase):
    def convert_and_measure(self, owners, target, tolerance_deg, rng):
        """Converts the selected owners ({name: (object, mode, first, last)}) to `target`;
        returns per owner (times, angles to the old playback in degrees) and the reports."""
        times = {
            name: random_times(rng, first, last) for name, (_, _, first, last) in owners.items()
        }
        before = {
            name: base.blender_quats(mode, self.evaluated(obj, times[name]))
            for name, (obj, mode, _, _) in owners.items()
        }
        result, reports = self.run_op(
            bpy.ops.orientkit.convert_rotation_mode,
            mode=target,
            tolerance=math.radians(tolerance_deg),
        )
        self.assertEqual(result, {"FINISHED"}, reports)
        angles = {}
        for name, (obj, _, _, _) in owners.items():
            self.assertEqual(obj.rotation_mode, target)
            after = base.blender_quats(target, self.evaluated(obj, times[name]))
            angles[name] = (times[name], np.degrees(base.quat_angle(after, before[name])))
        return angles, reports

    def reported_bound(self, reports):
        """The largest error (degrees) the conversion's report states."""
        found = [re.search(r"largest error ([0-9.e+-]+)°", m) for _, m in reports]
        found = [float(m.group(1)) for m in found if m]
        self.assertTrue(found, reports)
        return max(found)

    def check(self, make_owners, target, flips=None):
        """Every owner within the tolerance of the old playback at the random times; `flips`:
        (start, end) frame intervals where the playback turns faster than keys 0.01 frame apart
        can follow, held to the bound the report states instead."""
        for tolerance in TOLERANCES_DEG:
            with self.subTest(tolerance=tolerance):
                base.suite.fresh_file()
                rng = np.random.default_rng(25)
                owners = make_owners(rng)
                angles, reports = self.convert_and_measure(owners, target, tolerance, rng)
                bound = self.reported_bound(reports)
                worst = worst_flip = 0.0
                for times, angle in angles.values():
                    inside = np.zeros(len(times), dtype=bool)
                    for start, end in flips or ():
                        inside |= (times > start) & (times < end)
                    worst = max(worst, float(angle[~inside].max()))
                    worst_flip = max(worst_flip, float(angle[inside].max(initial=0.0)))
                print(
                    f"test_convert_between: {target} at {tolerance}°: {worst:.6f}° off "
                    f"(across flips {worst_flip:.4f}°, reported {bound:.4g}°)"
                )
                self.assertLessEqual(worst, tolerance + FLOAT32_EVAL_DEG)
                self.assertLessEqual(max(worst, worst_flip), bound + FLOAT32_EVAL_DEG)
                if not flips:
                    self.assertLessEqual(bound, tolerance + FLOAT32_EVAL_DEG)

    def test_quaternion_keys_with_large_steps_and_flips_to_euler(self):
        def owners(rng):
            out = {}
            for j in range(4):
                frames, values = animator_keys(rng, "QUATERNION")
                obj = self.keyed_object(f"Q{j}", "QUATERNION", frames, values)
                out[obj.name] = (obj, "QUATERNION", frames[0], frames[-1])
            return out

        self.check(owners, "XYZ")

    def test_euler_keys_with_fast_random_motion_to_quaternion(self):
        def owners(rng):
            out = {}
            for j, mode in enumerate(("XYZ", "ZXY", "YZX")):
                frames, values = animator_keys(rng, mode)
                obj = self.keyed_object(f"E{j}", mode, frames, values)
                out[obj.name] = (obj, mode, frames[0], frames[-1])
            return out

        self.check(owners, "QUATERNION")

    def test_linear_and_constant_keys_to_axis_angle(self):
        def owners(rng):
            frames, values = animator_keys(rng, "QUATERNION")
            modes = rng.choice(["LINEAR", "BEZIER", "CONSTANT"], size=len(frames))
            obj = self.keyed_object("Mixed", "QUATERNION", frames, values, interpolation=modes)
            return {obj.name: (obj, "QUATERNION", frames[0], frames[-1])}

        self.check(owners, "AXIS_ANGLE")

    def test_capture_keys_with_sign_flips_follow_the_playback(self):
        def owners(rng):
            frames, values = capture_keys(rng)
            linear = ["LINEAR"] * len(frames)
            obj = self.keyed_object("Capture", "QUATERNION", frames, values, interpolation=linear)
            return {obj.name: (obj, "QUATERNION", frames[0], frames[-1])}

        frames = capture_keys(np.random.default_rng(25))[0]
        # Across a flip the channels pass near zero norm: Blender's normalised playback turns
        # about 360° within a few hundredths of a frame there.
        self.check(owners, "XYZ", flips=[(frames[at - 1], frames[at]) for at in (15, 31, 47)])

    def test_the_thread_count_changes_no_key(self):
        """ORIENTKIT_THREADS=1 and 8 write the same keys bit for bit (each owner's native rows are
        computed alone), within the tolerance at the random times; half the owners keyed at
        sub-frames (their samples are the union of the grid and the keys)."""
        written = []
        for threads in ("1", "8"):
            base.suite.fresh_file()
            rng = np.random.default_rng(7)
            owners = {}
            for j in range(6):
                frames, values = animator_keys(rng, "QUATERNION", n_keys=40)
                frames = frames + (0.375 if j % 2 else 0.0)
                obj = self.keyed_object(f"T{j}", "QUATERNION", frames, values)
                owners[obj.name] = (obj, "QUATERNION", frames[0], frames[-1])
            saved = os.environ.get("ORIENTKIT_THREADS")
            os.environ["ORIENTKIT_THREADS"] = threads
            try:
                angles, _ = self.convert_and_measure(owners, "XYZ", 0.1, rng)
            finally:
                if saved is None:
                    del os.environ["ORIENTKIT_THREADS"]
                else:
                    os.environ["ORIENTKIT_THREADS"] = saved
            worst = max(float(angle.max()) for _, angle in angles.values())
            self.assertLessEqual(worst, 0.1 + FLOAT32_EVAL_DEG, threads)
            keys = []
            for obj, _, _, _ in owners.values():
                for fcurve in sorted(
                    base.action_fcurves(obj.animation_data.action), key=lambda f: f.array_index
                ):
                    for prop in ("co", "handle_left", "handle_right"):
                        buffer = np.empty(2 * len(fcurve.keyframe_points), dtype=np.float32)
                        fcurve.keyframe_points.foreach_get(prop, buffer)
                        keys.append((fcurve.data_path, buffer.tobytes()))
            written.append(keys)
        self.assertTrue(written[0])
        self.assertEqual(written[0], written[1])


if __name__ == "__main__":
    unittest.main()
