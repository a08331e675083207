"""Slerp Keys (bpy.ops.orientkit.slerp_keys) in a real Blender: the animator's quaternion keys,
edited in place, play slerp as Blender evaluates them.

Oracle: slerp of the keyed quaternions written out here in closed form (numpy, shortest path),
at times the operator never sees (f + 0.1234567 and random sub-frames), against Blender's own
F-curve evaluation (fcurve.evaluate) and the object's rotation after frame_set with sub-frames.
Blender's float32 keys and handles add about 1e-5 degrees to the bounds of the mathematics
(tests/cpp/slerp_keys_test.cpp: 0.0028 degrees at 90 degrees between keys, 0.075 at 179).
"""

import math

import blender_helpers as helpers
import bpy
import numpy as np
import orientkit_suite as suite
from blender_helpers import OperatorTestCase, captured_reports, qmul, qunit, rotation_fcurves

# (step between keys in degrees, the largest angle to slerp allowed at any time, in degrees).
STEPS = [(90.0, 0.0029), (170.0, 0.0595), (179.0, 0.0755)]
SLACK = 2e-4  # degrees: float32 keys and handles, Blender's float32 evaluation


def turn(q, axis, degrees):
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    half = math.radians(degrees) / 2
    return qmul(q, np.concatenate([[math.cos(half)], math.sin(half) * axis]))


def slerp_oracle(frames, keys, times):
    """Piecewise shortest-path slerp of unit `keys` at `frames`, closed form, at `times`."""
    keys = qunit(keys)
    out = []
    for t in times:
        i = min(max(np.searchsorted(frames, t, side="right") - 1, 0), len(frames) - 2)
        u = (t - frames[i]) / (frames[i + 1] - frames[i])
        q0, q1 = keys[i], keys[i + 1]
        if np.dot(q0, q1) < 0:
            q1 = -q1
        theta = math.acos(min(1.0, float(np.dot(q0, q1))))
        s = math.sin(theta)
        q = (math.sin((1 - u) * theta) * q0 + math.sin(u * theta) * q1) / s if s > 1e-9 else q0
        out.append(q)
    return np.array(out)


def probe_times(frames, rng):
    """Times no code under test samples: f + 0.1234567 and random sub-frames inside the keys."""
    whole = np.arange(frames[0], frames[-1]) + 0.1234567
    random = rng.uniform(frames[0], frames[-1], size=300)
    return np.sort(np.concatenate([whole, random]))


def spin_or_slerp_error(frames, keyed, times, played):
    """Largest angle in degrees from the mathutils quaternions `played` at `times` to the
    constant-speed turn about the slerp axis of each segment of the keys `keyed` at `frames` by
    its shortest angle or a whole turn more either way (Keep Spins' keyed turns), whichever of
    the three is closest on that segment."""
    from mathutils import Quaternion

    segment = np.clip(np.searchsorted(frames, times, side="right") - 1, 0, len(frames) - 2)
    worst = 0.0
    for i in range(len(frames) - 1):
        q0, q1 = keyed[i], keyed[i + 1]
        if q0.dot(q1) < 0.0:
            q1 = -q1
        axis, angle = (q0.inverted() @ q1).to_axis_angle()
        at = np.flatnonzero(segment == i)
        u = (times[at] - frames[i]) / (frames[i + 1] - frames[i])
        best = math.inf
        for phi in (angle, angle - 2 * math.pi, angle + 2 * math.pi):
            angles = [
                (q0 @ Quaternion(axis, float(f) * phi)).rotation_difference(played[j]).angle
                for f, j in zip(u, at, strict=True)
            ]
            error = max(min(a, 2 * math.pi - a) for a in angles)  # q and -q: one rotation
            best = min(best, error)
        worst = max(worst, math.degrees(best))
    return worst


def curve_state(owner):
    """Every key's co, handles, handle types, interpolation and key type, per channel."""
    state = []
    for fcurve in rotation_fcurves(owner):
        state.append(
            [
                (
                    tuple(p.co),
                    tuple(p.handle_left),
                    tuple(p.handle_right),
                    p.handle_left_type,
                    p.handle_right_type,
                    p.interpolation,
                    p.type,
                )
                for p in fcurve.keyframe_points
            ]
        )
    return state


def stepped_keys(start, steps, axes, flip):
    """Unit keys from `start` turning by each of `steps` degrees about `axes`, every key with
    `flip` set stored in the other hemisphere."""
    keys = [qunit(start)]
    for step, axis in zip(steps, axes, strict=True):
        keys.append(turn(keys[-1], axis, step))
    return np.array([-q if f else q for q, f in zip(keys, flip, strict=True)])


class TestSlerpKeys(OperatorTestCase):
    FRAMES = [1.0, 11.0, 31.0, 44.0, 60.0]
    STEP_DEGREES = [90.0, 170.0, 179.0, 90.0]

    def keyed(self, name="Q", interpolation=None, owner=None):
        keys = stepped_keys(
            [0.8, 0.2, -0.4, 0.3],
            self.STEP_DEGREES,
            [[1, 2, -2], [0, 1, 0.3], [1, -1, 0.5], [0.2, 0.1, 1]],
            [False, True, False, True, True],
        )
        if owner is None:
            owner = self.keyed_object(name, "QUATERNION", self.FRAMES, keys, interpolation)
        else:
            helpers.key_rotation(owner, self.FRAMES, keys, interpolation)
        return owner, keys

    def slerp_keys(self, *args, **props):
        return self.run_op(bpy.ops.orientkit.slerp_keys, *args, **props)

    def assert_plays_slerp(self, owner, frames, keys, bounds):
        """Blender's evaluation at probe times is within bounds[i] degrees (+ SLACK) of slerp
        on segment i; returns the largest angle per segment in degrees."""
        times = probe_times(frames, np.random.default_rng(21))
        played = self.evaluated(owner, times)
        angles = np.degrees(helpers.quat_angle(played, slerp_oracle(frames, keys, times)))
        segment = np.clip(np.searchsorted(frames, times, side="right") - 1, 0, len(frames) - 2)
        worst = [float(angles[segment == i].max()) for i in range(len(frames) - 1)]
        for i, bound in enumerate(bounds):
            self.assertLessEqual(worst[i], bound + SLACK, f"segment {i}: {worst}")
        return worst

    def assert_keys_kept(self, owner, frames, keys):
        for c, fcurve in enumerate(rotation_fcurves(owner)):
            stored, values, _ = helpers.fcurve_keys(fcurve)
            np.testing.assert_array_equal(stored, np.float32(frames))
            same = np.abs(np.abs(values) - np.abs(keys[:, c])).max()
            self.assertLessEqual(same, 1e-6)

    def test_a_tolerance_bake_writes_the_animators_keys(self):
        """bake_rotation of keyed quaternion owners by slerp takes Slerp Keys' handles where they
        need fewer keys than its fit: at 0.1 degree, steps up to 179 degrees need none added
        (the fit wrote 7 keys per channel here), and at 0.01 the fewest added keep its bound."""
        cases = ((0.1, 0, [0.0029, 0.0595, 0.0755, 0.0029]), (0.01, 2, [0.01] * 4))
        for tolerance, added, bounds in cases:
            with self.subTest(tolerance=tolerance):
                obj, keys = self.keyed(f"B{tolerance}")
                for other in bpy.context.scene.objects:
                    other.select_set(other is obj)
                result, reports = self.run_op(
                    bpy.ops.orientkit.bake_rotation, tolerance=math.radians(tolerance)
                )
                self.assertEqual(result, {"FINISHED"})
                for fcurve in rotation_fcurves(obj):
                    frames, _, _ = helpers.fcurve_keys(fcurve)
                    self.assertEqual(len(frames), len(self.FRAMES) + added)
                    self.assertTrue(set(self.FRAMES) <= {float(f) for f in frames})
                self.assert_plays_slerp(obj, self.FRAMES, keys, bounds)

    def test_large_steps_play_slerp(self):
        obj, keys = self.keyed()
        times = probe_times(self.FRAMES, np.random.default_rng(3))
        before = self.evaluated(obj, times)
        # Per-channel Bezier as keyed: degrees off slerp (the long way round where signs differ).
        off = helpers.quat_angle(before, slerp_oracle(self.FRAMES, keys, times))
        self.assertGreater(math.degrees(float(off.max())), 5.0)
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports, "INFO", "Made the quaternion keys of 1 object play slerp (4 segments"
        )
        self.assert_report(reports, "INFO", "sign flip")
        bounds = [dict(STEPS).get(step, 0.31) for step in self.STEP_DEGREES]
        worst = self.assert_plays_slerp(obj, self.FRAMES, keys, bounds)
        print(f"\nslerp_keys, largest angle to slerp per segment (degrees): {worst}")
        self.assert_keys_kept(obj, self.FRAMES, keys)
        # The same through the scene: the object's rotation at sub-frames.
        scene = bpy.context.scene
        for t in (5.1234567, 20.75, 37.3, 58.9):
            scene.frame_set(int(t), subframe=t - int(t))
            q = np.array(obj.matrix_basis.to_3x3().normalized().to_quaternion())
            angle = math.degrees(helpers.quat_angle(q, slerp_oracle(self.FRAMES, keys, [t])[0]))
            self.assertLess(angle, 0.31)
        # FREE handles at a third of each segment.
        for fcurve in rotation_fcurves(obj):
            points = fcurve.keyframe_points
            self.assertTrue(all(p.handle_left_type == "FREE" for p in points))
            self.assertTrue(all(p.handle_right_type == "FREE" for p in points))
            for a, b in zip(points[:-1], points[1:], strict=True):
                third = (b.co[0] - a.co[0]) / 3
                self.assertAlmostEqual(a.handle_right[0] - a.co[0], third, places=4)
                self.assertAlmostEqual(b.co[0] - b.handle_left[0], third, places=4)

    def test_second_run_changes_nothing(self):
        obj, _ = self.keyed()
        self.slerp_keys()
        first = curve_state(obj)
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assertEqual(curve_state(obj), first)
        self.assert_no_report(reports, "WARNING")

    def test_linear_and_constant_segments_are_left_as_they_are(self):
        modes = ["BEZIER", "LINEAR", "CONSTANT", "BEZIER", "BEZIER"]
        obj, keys = self.keyed(interpolation=modes)
        times = probe_times(self.FRAMES, np.random.default_rng(5))
        kept = (times >= self.FRAMES[1]) & (times < self.FRAMES[3])
        before = self.evaluated(obj, times[kept])
        handles = [
            [(p.handle_left_type, p.handle_right_type) for p in f.keyframe_points]
            for f in rotation_fcurves(obj)
        ]
        self.slerp_keys()
        after = self.evaluated(obj, times[kept])
        # The same rotations (the linear segment keeps its keys' relative sign, so its path).
        self.assertLess(float(helpers.quat_angle(before, after).max()), 1e-6)
        for f, was in zip(rotation_fcurves(obj), handles, strict=True):
            points = f.keyframe_points
            self.assertEqual(points[1].interpolation, "LINEAR")
            self.assertEqual(points[2].interpolation, "CONSTANT")
            # Key 2 lies between the linear and the constant segment: its handles are not
            # orientkit's and keep their types (Blender's automatic handles, recalculated).
            self.assertEqual((points[2].handle_left_type, points[2].handle_right_type), was[2])
            self.assertEqual(points[1].handle_right_type, was[1][1])
        self.assert_plays_slerp(obj, self.FRAMES[:2], keys[:2], [0.0029])
        self.assert_plays_slerp(obj, self.FRAMES[3:], keys[3:], [0.0029])

    def test_missing_channel_keys_are_keyed(self):
        obj, keys = self.keyed()
        w = rotation_fcurves(obj)[0]
        w.keyframe_points.remove(w.keyframe_points[2])
        playing = w.evaluate(31.0)
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(reports, "INFO", "1 missing channel key keyed")
        frames, values, _ = helpers.fcurve_keys(w)
        np.testing.assert_array_equal(frames, self.FRAMES)
        self.assertAlmostEqual(abs(values[2]), abs(playing), places=6)

    def test_tight_tolerance_adds_generated_keys(self):
        obj, keys = self.keyed()
        result, reports = self.slerp_keys(tolerance=math.radians(0.002))
        self.assertEqual(result, {"FINISHED"})
        kind = suite.addon_module("slerp_keys").GENERATED_TYPE
        self.assertIn(kind, bpy.types.Keyframe.bl_rna.properties["type"].enum_items.keys())
        for fcurve in rotation_fcurves(obj):
            points = list(fcurve.keyframe_points)
            added = [p for p in points if p.type == kind]
            originals = [p for p in points if p.type != kind]
            self.assertEqual([p.co[0] for p in originals], self.FRAMES)
            # 90 degrees (0.0028 off): halved (45: 0.00013); 170 and 179 degrees: halves
            # 0.0022 and 0.0027 off, so thirds.
            self.assertEqual(len(added), 1 + 2 + 2 + 1)
        self.assert_report(reports, "INFO", f"6 {kind.title()} keys added")
        self.assert_plays_slerp(obj, self.FRAMES, keys, [0.002] * 4)
        first = curve_state(obj)
        self.slerp_keys(tolerance=math.radians(0.002))
        self.assertEqual(curve_state(obj), first)

    def test_pose_bones(self):
        rig = suite.new_armature("Rig", ["A", "B"])
        for bone in rig.pose.bones:
            bone.rotation_mode = "QUATERNION"
        _, keys = self.keyed(owner=rig.pose.bones["A"])
        self.keyed(owner=rig.pose.bones["B"])
        untouched = curve_state(rig.pose.bones["B"])
        self.pose_mode(rig, ["A"])
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(reports, "INFO", "Made the quaternion keys of 1 bone play slerp")
        self.assert_plays_slerp(
            rig.pose.bones["A"], self.FRAMES, keys, [0.0029, 0.0595, 0.0755, 0.0029]
        )
        self.assertEqual(curve_state(rig.pose.bones["B"]), untouched)
        if self.fc.SLOTTED_ACTIONS:  # Blender 4.4+: the F-curves are in the slot's channelbag
            anim = rig.animation_data
            self.assertIsNotNone(anim.action_slot)
            bag = self.fc.fcurve_container(rig)
            self.assertIsNot(bag, anim.action)
            self.assertEqual(len(bag.fcurves), 8)

    def test_euler_and_axis_angle_owners_are_fitted(self):
        from mathutils import Euler, Quaternion

        frames = [1.0, 13.0, 30.0, 41.0]
        # Continuous keys (each within half a turn of the one before on every channel), away
        # from gimbal lock: the values a fit keeps as they are.
        euler = np.radians([[0, 80, 0], [90, 45, 90], [10, -60, 170], [-60, 20, 230]])
        cube = self.keyed_object("Cube", "XYZ", frames, euler)
        axis = np.array([[1, 0, 0], [0, 1, 0.2], [0.3, -1, 1], [1, 1, 0]], dtype=float)
        axis /= np.linalg.norm(axis, axis=1)[:, None]
        axis_angle = np.column_stack([[0.3, 2.5, 1.0, 2.0], axis])  # unit axes, angles below pi
        arrow = self.keyed_object("Arrow", "AXIS_ANGLE", frames, axis_angle)
        breakdown = rotation_fcurves(cube)[1].keyframe_points[2]
        breakdown.type = "BREAKDOWN"
        kind = suite.addon_module("slerp_keys").GENERATED_TYPE

        def quats(owner, values):
            if owner.rotation_mode == "AXIS_ANGLE":
                return np.array([tuple(Quaternion(v[1:], v[0])) for v in values])
            return np.array([tuple(Euler(v, "XYZ").to_quaternion()) for v in values])

        for degrees in (0.5, 0.1):
            result, reports = self.slerp_keys(tolerance=math.radians(degrees))
            self.assertEqual(result, {"FINISHED"})
            self.assert_report(reports, "INFO", "Made the rotation keys of 2 objects play slerp")
            for owner, keyed in ((cube, euler), (arrow, axis_angle)):
                times = probe_times(frames, np.random.default_rng(13))
                played = quats(owner, self.evaluated(owner, times))
                oracle = slerp_oracle(frames, quats(owner, keyed), times)
                worst = float(np.degrees(helpers.quat_angle(played, oracle)).max())
                self.assertLessEqual(worst, degrees + SLACK, owner.name)
                for c, fcurve in enumerate(rotation_fcurves(owner)):
                    points = list(fcurve.keyframe_points)
                    mine = [p for p in points if p.type != kind]
                    np.testing.assert_array_equal([p.co[0] for p in mine], np.float32(frames))
                    values = np.array([p.co[1] for p in mine])
                    self.assertLessEqual(float(np.abs(values - keyed[:, c]).max()), 1e-6)
                added = [p for p in rotation_fcurves(owner)[0].keyframe_points if p.type == kind]
                print(
                    f"\nslerp_keys {owner.rotation_mode} at {degrees} degrees: "
                    f"{len(added)} {kind} keys, largest angle to slerp {worst:.4f} degrees"
                )
                self.assertGreater(len(added), 0)
            kept = {p.co[0]: p.type for p in rotation_fcurves(cube)[1].keyframe_points}
            self.assertEqual(kept[30.0], "BREAKDOWN")
            # Each run fits the animator's keys again: the earlier run's keys removed first.
            for owner in (cube, arrow):
                for fcurve in rotation_fcurves(owner):
                    for point in reversed(list(fcurve.keyframe_points)):
                        if point.type == kind:
                            fcurve.keyframe_points.remove(point)

    def test_span_with_left_out_keys_keeps_every_key_outside(self):
        """plan_slerp_keys over a span with left_out keys (Live's GENERATED ones, read as
        absent): every key outside the span, GENERATED ones included, keeps co, handles and
        type; inside it the animator's keys keep frame and value and play slerp."""
        from mathutils import Euler

        frames = [1.0, 13.0, 30.0, 41.0, 60.0]
        euler = np.radians(
            [[0, 80, 0], [90, 45, 90], [10, -60, 170], [-60, 20, 230], [20, 40, 150]]
        )
        cube = self.keyed_object("Cube", "XYZ", frames, euler)
        tolerance = math.radians(0.5)
        self.assertEqual(self.slerp_keys(tolerance=tolerance)[0], {"FINISHED"})
        sk = suite.addon_module("slerp_keys")
        kind = sk.GENERATED_TYPE
        curves = rotation_fcurves(cube)
        point = next(p for p in curves[0].keyframe_points if p.co[0] == 30.0)
        point.co[1] += 0.3
        euler[2, 0] = point.co[1]
        masks = [np.array([p.type == kind for p in c.keyframe_points]) for c in curves]
        before = curve_state(cube)
        outside = [[k for k in keys if not 13.0 <= k[0][0] <= 41.0] for keys in before]
        self.assertIn(kind, [k[-1] for k in outside[0]])
        summary = sk.SlerpSummary()
        label = suite.addon_module("fcurves").owner_label(cube)
        plans = sk.plan_slerp_keys(
            [cube], tolerance, summary, span=(13.0, 41.0), left_out={label: masks}
        )
        sk.write_slerp_keys(plans, summary)
        after = curve_state(cube)
        for c, keys in enumerate(after):
            self.assertEqual([k for k in keys if not 13.0 <= k[0][0] <= 41.0], outside[c])
            mine = [k for k in keys if 13.0 <= k[0][0] <= 41.0 and k[-1] != kind]
            np.testing.assert_array_equal([k[0][0] for k in mine], [13.0, 30.0, 41.0])
            values = np.array([k[0][1] for k in mine])
            self.assertLessEqual(float(np.abs(values - euler[1:4, c]).max()), 1e-6)
        times = probe_times(frames[1:4], np.random.default_rng(5))
        played = [tuple(Euler(v, "XYZ").to_quaternion()) for v in self.evaluated(cube, times)]
        keyed = np.array([tuple(Euler(v, "XYZ").to_quaternion()) for v in euler[1:4]])
        oracle = slerp_oracle(frames[1:4], keyed, times)
        worst = float(np.degrees(helpers.quat_angle(np.array(played), oracle)).max())
        self.assertLessEqual(worst, 0.5 + SLACK)

    def test_euler_spins_keep_their_keyed_values(self):
        """Keys more than half a turn apart on one Euler axis (200 and 300 degrees): the keyed
        turn is what plays (the bake's Keep Spins), not the shorter one the other way round, at
        uniform speed, and every key keeps its value."""
        frames = [1.0, 21.0, 41.0]
        z = np.radians([0.0, 200.0, 500.0])
        euler = np.column_stack([np.zeros(3), np.zeros(3), z])
        cube = self.keyed_object("Spin", "ZXY", frames, euler)
        kind = suite.addon_module("slerp_keys").GENERATED_TYPE
        degrees = 0.1
        result, _ = self.slerp_keys(tolerance=math.radians(degrees))
        self.assertEqual(result, {"FINISHED"})
        times = probe_times(frames, np.random.default_rng(5))
        played = np.array(self.evaluated(cube, times))
        # About one fixed axis, slerp with the keyed turn kept is the angle linear in time.
        oracle = np.interp(times, frames, z)
        self.assertLessEqual(float(np.degrees(np.abs(played[:, 2] - oracle)).max()), degrees)
        self.assertLessEqual(float(np.abs(played[:, :2]).max()), 1e-6)
        for c, fcurve in enumerate(rotation_fcurves(cube)):
            mine = [p for p in fcurve.keyframe_points if p.type != kind]
            values = np.array([p.co[1] for p in mine])
            self.assertLessEqual(float(np.abs(values - euler[:, c]).max()), 1e-6)

    def test_euler_keys_keep_their_angles_or_are_reported(self):
        """Random continuous Euler keys up to 170 degrees apart on each axis (inputs no fit was
        written for): every owner plays slerp within the tolerance at unsampled times and every
        key keeps its frame and rotation (within 1e-6); its angles too (within 1e-6), unless a
        warning names the owner: where the slerp between two keys arrives by other angles for
        the same rotation, no curve plays it and keeps that key's angles. Keys keyed to turn
        more than half a turn play that turn (Keep Spins): the oracle is the turn about the
        slerp axis, by the shortest angle or a whole turn more."""
        from mathutils import Euler

        rng = np.random.default_rng(11)
        owners = []
        for i in range(40):
            steps = rng.uniform(-170.0, 170.0, (6, 3))
            euler = np.cumsum(steps, axis=0)
            euler[:, 1] = np.clip(euler[:, 1], -80.0, 80.0)  # away from gimbal lock
            frames = np.cumsum(rng.uniform(6.0, 30.0, 6)).round()
            values = np.radians(euler)
            owners.append((self.keyed_object(f"E{i:02d}", "XYZ", frames, values), frames, values))
        degrees = 0.5
        result, reports = self.slerp_keys(tolerance=math.radians(degrees))
        self.assertEqual(result, {"FINISHED"})
        warned = " ".join(message for level, message in reports if level == "WARNING")
        kind = suite.addon_module("slerp_keys").GENERATED_TYPE
        same = other = 0
        for owner, frames, values in owners:
            kept = []
            for fcurve in rotation_fcurves(owner):
                mine = [p for p in fcurve.keyframe_points if p.type != kind]
                np.testing.assert_array_equal([p.co[0] for p in mine], np.float32(frames))
                kept.append([p.co[1] for p in mine])
            kept = np.array(kept).T
            keyed = [Euler(v, "XYZ").to_quaternion() for v in values]
            if float(np.abs(kept - values).max()) <= 1e-6:
                same += 1
            else:
                other += 1
                self.assertIn(f"{owner.name}: the slerp from frame ", warned)
                for k, v in zip(keyed, kept, strict=True):
                    turn = k.rotation_difference(Euler(v, "XYZ").to_quaternion()).angle
                    self.assertLessEqual(min(turn, 2 * math.pi - turn), 1e-6, owner.name)
            times = probe_times(frames, np.random.default_rng(3))
            played = [Euler(v, "XYZ").to_quaternion() for v in self.evaluated(owner, times)]
            worst = spin_or_slerp_error(frames, keyed, times, played)
            self.assertLessEqual(worst, degrees + SLACK, owner.name)
        print(f"\nslerp_keys random Euler keys: {same} keep their angles, {other} other angles")
        self.assertGreater(same, 0)
        self.assertGreater(other, 0)

    def test_squad_and_nlerp_fit_every_owner(self):
        """Method Squad or Nlerp: quaternion and Euler keys play orientkit's squad or nlerp
        through them (the native interpolate, tested against closed forms in tests/python)
        within the tolerance at times the fit never samples, every key keeps its frame, value
        and type, and the added keys are GENERATED. Each method is more than ten times the
        tolerance away from slerp here, so the method is what plays."""
        for method in ("SQUAD", "NLERP"):
            with self.subTest(method=method):
                self.check_fitted_method(method)
                suite.fresh_file()

    def check_fitted_method(self, method):
        from mathutils import Euler

        q, keys = self.keyed("Q")
        frames = [1.0, 13.0, 30.0, 41.0, 55.0]
        euler = np.radians(
            [[0, 80, 0], [90, 45, 90], [10, -60, 170], [-60, 20, 230], [-30, 40, 200]]
        )
        cube = self.keyed_object("Cube", "XYZ", frames, euler)
        cube_keys = np.array([tuple(Euler(v, "XYZ").to_quaternion()) for v in euler])
        kind = suite.addon_module("slerp_keys").GENERATED_TYPE
        degrees = 0.1
        result, reports = self.slerp_keys(tolerance=math.radians(degrees), method=method)
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports, "INFO", f"Made the rotation keys of 2 objects play {method.lower()}"
        )
        for owner, key_frames, keyed in ((q, self.FRAMES, keys), (cube, frames, cube_keys)):
            times = probe_times(key_frames, np.random.default_rng(17))
            played = self.evaluated(owner, times)
            if owner.rotation_mode != "QUATERNION":
                played = np.array([tuple(Euler(v, "XYZ").to_quaternion()) for v in played])
            squad = self.ok.interpolate(key_frames, qunit(keyed), times, method=method.lower())
            slerp = slerp_oracle(key_frames, keyed, times)
            worst = float(np.degrees(helpers.quat_angle(played, squad)).max())
            self.assertLessEqual(worst, degrees + SLACK, owner.name)
            apart = float(np.degrees(helpers.quat_angle(squad, slerp)).max())
            self.assertGreater(apart, 10 * degrees, owner.name)
            for c, fcurve in enumerate(rotation_fcurves(owner)):
                mine = [p for p in fcurve.keyframe_points if p.type != kind]
                np.testing.assert_array_equal([p.co[0] for p in mine], np.float32(key_frames))
                values = np.array([p.co[1] for p in mine])
                expected = keyed[:, c] if owner is q else euler[:, c]
                self.assertLessEqual(float(np.abs(np.abs(values) - np.abs(expected)).max()), 1e-6)
            added = len(rotation_fcurves(owner)[0].keyframe_points) - len(key_frames)
            self.assertGreater(added, 0)
            print(
                f"\nslerp_keys {method} {owner.rotation_mode} at {degrees} degrees: {added} {kind} "
                f"keys, largest angle to it {worst:.4f}, it to slerp {apart:.2f} degrees"
            )

    def test_squad_needs_a_tolerance(self):
        q, _ = self.keyed("Q")
        before = curve_state(q)
        result, reports = self.slerp_keys(tolerance=0.0, method="SQUAD")
        self.assertEqual(result, {"CANCELLED"})
        self.assert_report(
            reports, "WARNING", "Q: Squad by rotation mode QUATERNION needs a tolerance above 0"
        )
        self.assertEqual(curve_state(q), before)

    def test_skips_other_modes_and_partial_channels(self):
        self.keyed("Q")
        self.keyed_object("Cube", "XYZ", [1, 10], [[0, 0, 0], [1, 0.5, 0]])
        partial, _ = self.keyed("Partial")
        self.fc.fcurve_collection(partial).remove(rotation_fcurves(partial)[3])
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(
            reports,
            "WARNING",
            "Made the rotation keys of 2 objects play slerp",
            "1 skipped: ",
            "Partial: only W, X, Y of the quaternion channels keyed",
        )

    def test_bad_keys_write_nothing(self):
        obj, _ = self.keyed()
        good, _ = self.keyed("Good")
        for fcurve in rotation_fcurves(obj):
            fcurve.keyframe_points[1].co[1] = 0.0
        before = helpers.scene_snapshot()
        with self.assertRaises(RuntimeError):  # an ERROR report
            with captured_reports() as reports:
                bpy.ops.orientkit.slerp_keys()
        self.assert_report(reports, "ERROR", "Q:", "zero quaternion", "nothing was changed")
        self.assertEqual(helpers.scene_snapshot(), before)
        del good

    def test_poll_and_undo(self):
        bpy.ops.ed.undo_push(message="orientkit test: start")
        self.assertFalse(bpy.ops.orientkit.slerp_keys.poll())
        self.keyed_object("Cube", "XYZ", [1, 10], [[0, 0, 0], [1, 0.5, 0]])
        self.assertTrue(bpy.ops.orientkit.slerp_keys.poll())  # Euler owners are fitted
        self.assertTrue(bpy.ops.orientkit.slerp_live.poll())  # Live: every rotation mode
        obj, _ = self.keyed()
        self.assertTrue(bpy.ops.orientkit.slerp_keys.poll())
        bpy.ops.ed.undo_push(message="orientkit test: keyed")
        before = curve_state(obj)
        with captured_reports():
            self.assertEqual(bpy.ops.orientkit.slerp_keys("EXEC_DEFAULT", True), {"FINISHED"})
        after = curve_state(bpy.data.objects["Q"])
        self.assertNotEqual(after, before)
        self.assertEqual(bpy.ops.ed.undo(), {"FINISHED"})
        self.assertEqual(curve_state(bpy.data.objects["Q"]), before)
        self.assertEqual(bpy.ops.ed.redo(), {"FINISHED"})
        self.assertEqual(curve_state(bpy.data.objects["Q"]), after)

    def test_single_channel_and_linked_actions_are_skipped(self):
        self.keyed("Q")
        single, _ = self.keyed("Single")
        collection = self.fc.fcurve_collection(single)
        for fcurve in rotation_fcurves(single)[1:]:
            collection.remove(fcurve)
        before = curve_state(single)
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        self.assert_report(reports, "WARNING", "Single: only W of the quaternion channels keyed")
        self.assertEqual(curve_state(single), before)
        with suite.saved_library() as library:
            linked = suite.linked_object(library, "Q")
            linked.select_set(True)
            bpy.context.view_layer.objects.active = linked
            held = curve_state(linked)
            result, reports = self.slerp_keys()
            self.assertEqual(curve_state(linked), held)
            self.assertIn(result, ({"FINISHED"}, {"CANCELLED"}))
            self.assertTrue(any("linked" in message for _, message in reports), reports)

    def test_action_shared_by_two_objects(self):
        # Blender 4.4+: a slotted action, both objects on the same slot (the same F-curves).
        first, keys = self.keyed("First")
        second = suite.new_object("Second", "QUATERNION")
        second.animation_data_create()
        self.fc.assign_action(second.animation_data, first.animation_data.action)
        if self.fc.SLOTTED_ACTIONS:
            second.animation_data.action_slot = first.animation_data.action_slot
        second.select_set(True)
        result, reports = self.slerp_keys()
        self.assertEqual(result, {"FINISHED"})
        bounds = [dict(STEPS).get(step, 0.31) for step in self.STEP_DEGREES]
        for owner in (first, second):
            self.assert_plays_slerp(owner, self.FRAMES, keys, bounds)
        self.assert_keys_kept(first, self.FRAMES, keys)
        self.assertEqual(curve_state(first), curve_state(second))
        # One set of F-curves: a second run changes nothing.
        state = curve_state(first)
        self.slerp_keys()
        self.assertEqual(curve_state(first), state)
