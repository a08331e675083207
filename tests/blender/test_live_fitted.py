"""Live for Euler (XYZ, ZXY) and axis-angle owners in a real Blender, headless: after an RNA edit
of a managed owner's keys and `view_layer.update()` the owner plays the slerp of the animator's
keys (closed-form oracle, test_slerp_keys.slerp_oracle) within the scene's Live tolerance at
times no fit samples on; the animator's keys keep frame, value and type (GENERATED keys are
added and removed as needed); owners not edited stay byte-identical; an update without an edit
writes nothing; a GENERATED key the animator edits becomes one of the animator's keys; a refit
that adds or removes keys waits while a modal operator runs; the saved file plays the same in a
Blender without the add-on.
"""

import json
import math
import tempfile
from pathlib import Path

import blender_helpers as helpers
import bpy
import numpy as np
import orientkit_suite as suite
from mathutils import Euler, Quaternion
from test_live import LiveTestCase
from test_slerp_keys import SLACK, curve_state, probe_times, slerp_oracle

FRAMES = [1.0, 11.0, 31.0, 44.0, 60.0]
# Continuous keys (each within half a turn of the one before on every channel), away from
# gimbal lock, with steps large enough that the default tolerance needs GENERATED keys.
EULER = np.radians([[0, 60, 0], [90, 30, 80], [10, -50, 170], [-60, 20, 230], [20, 40, 150]])
_AXES = np.array([[1, 0, 0], [0, 1, 0.2], [0.3, -1, 1], [1, 1, 0], [0.2, 0.4, 1]], dtype=float)
AXIS_ANGLE = np.column_stack(
    [[0.3, 2.5, 1.0, 2.0, 0.6], _AXES / np.linalg.norm(_AXES, axis=1)[:, None]]
)
KEY_TOLERANCE = 1e-6


def quats(mode, values):
    """(n, 4) w-first quaternions of rotation values of `mode`."""
    if mode == "AXIS_ANGLE":
        return np.array([tuple(Quaternion(v[1:], v[0])) for v in values])
    return np.array([tuple(Euler(v, mode).to_quaternion()) for v in values])


class LiveFittedCase(LiveTestCase):
    def setUp(self):
        super().setUp()
        self.kind = self.sk.GENERATED_TYPE
        self.refit_module = suite.addon_module("live_refit")

    def fitted_object(self, name, mode, values=None, on=True):
        if values is None:
            values = AXIS_ANGLE if mode == "AXIS_ANGLE" else EULER
            if mode in ("ZXY", "YXZ"):  # the middle axis X: away from its gimbal lock
                values = EULER[:, [1, 0, 2]]
        obj = self.keyed_object(name, mode, FRAMES, values)
        if on:
            self.switch(obj, True)
        return obj

    def channels(self, owner):
        return helpers.rotation_fcurves(owner)

    def animator_keys(self, owner):
        """(frames (K,), values (K, C), types per channel) of the keys that are not GENERATED;
        every channel must key the same frames."""
        frames, values, types = None, [], []
        for fcurve in self.channels(owner):
            mine = [p for p in fcurve.keyframe_points if p.type != self.kind]
            f = np.array([p.co[0] for p in mine])
            if frames is None:
                frames = f
            np.testing.assert_array_equal(f, frames)
            values.append([p.co[1] for p in mine])
            types.append([p.type for p in mine])
        return frames, np.array(values).T, types

    def generated(self, owner):
        return [p.co[0] for p in self.channels(owner)[0].keyframe_points if p.type == self.kind]

    def assert_plays_slerp(self, owner, frames, keyed):
        """The owner's animator keys are `frames`/`keyed` (within KEY_TOLERANCE) and it plays
        their slerp within the Live tolerance at times no fit samples on; returns the worst
        angle in degrees."""
        have_frames, have_values, _ = self.animator_keys(owner)
        np.testing.assert_array_equal(have_frames, np.float32(frames))
        self.assertLessEqual(float(np.abs(have_values - keyed).max()), KEY_TOLERANCE)
        mode = owner.rotation_mode
        times = probe_times(np.asarray(frames, dtype=float), np.random.default_rng(17))
        played = quats(mode, self.evaluated(owner, times))
        oracle = slerp_oracle(np.asarray(frames, dtype=float), quats(mode, keyed), times)
        worst = float(np.degrees(helpers.quat_angle(played, oracle)).max())
        self.assertLessEqual(worst, math.degrees(self.live.tolerance()) + SLACK, owner.name)
        return worst

    def key_index(self, fcurve, frame):
        return next(i for i, p in enumerate(fcurve.keyframe_points) if p.co[0] == frame)

    def edits(self, mode):
        """Every edit on one live owner of `mode`, a second live owner never touched."""
        obj = self.fitted_object("E", mode)
        other = self.fitted_object("Other", mode, on=True)
        untouched = curve_state(other)
        frames, keyed, _ = self.animator_keys(obj)
        self.assertGreater(len(self.generated(obj)), 0)
        self.assert_plays_slerp(obj, frames, keyed)
        self.assertEqual(self.update(), 0)

        def check(frames, keyed, label):
            self.assertEqual(self.update(), 1, label)
            worst = self.assert_plays_slerp(obj, frames, keyed)
            self.assertEqual(curve_state(other), untouched, label)
            after = curve_state(obj)
            self.assertEqual(self.update(), 0, label)
            self.assertEqual(curve_state(obj), after, label)
            print(
                f"\nlive {mode} {label}: {len(self.generated(obj))} {self.kind} keys, "
                f"largest angle to slerp {worst:.4f} degrees"
            )

        # A key's value.
        keyed = keyed.copy()
        for c, fcurve in enumerate(self.channels(obj)):
            point = fcurve.keyframe_points[self.key_index(fcurve, 31.0)]
            point.co[1] += 0.2
            keyed[2, c] = point.co[1]
        check(frames, keyed, "value changed")
        # A key moved in time (with its handles, as a transform moves it).
        for fcurve in self.channels(obj):
            point = fcurve.keyframe_points[self.key_index(fcurve, 44.0)]
            for name in ("co", "handle_left", "handle_right"):
                getattr(point, name)[0] += 4.0
            fcurve.update()
        frames = np.array([1.0, 11.0, 31.0, 48.0, 60.0])
        check(frames, keyed, "key moved")
        # A key inserted.
        value = self.evaluated(obj, [20.0])[0] + 0.1
        for c, fcurve in enumerate(self.channels(obj)):
            fcurve.keyframe_points.insert(20.0, value[c])
        frames = np.insert(frames, 2, 20.0)
        keyed = np.insert(keyed, 2, np.float32(value), axis=0)
        check(frames, keyed, "key inserted")
        # A key deleted.
        for fcurve in self.channels(obj):
            points = fcurve.keyframe_points
            points.remove(points[self.key_index(fcurve, 11.0)])
        frames = np.delete(frames, 1)
        keyed = np.delete(keyed, 1, axis=0)
        check(frames, keyed, "key deleted")
        # A GENERATED key the animator edits becomes theirs (KEYFRAME), kept by the refit.
        frame = self.generated(obj)[0]
        at = int(np.searchsorted(frames, frame))
        for fcurve in self.channels(obj):
            point = fcurve.keyframe_points[self.key_index(fcurve, frame)]
            point.co[1] += 0.05
        value = [f.keyframe_points[self.key_index(f, frame)].co[1] for f in self.channels(obj)]
        frames = np.insert(frames, at, frame)
        keyed = np.insert(keyed, at, value, axis=0)
        check(frames, keyed, "generated key edited")
        for fcurve in self.channels(obj):
            self.assertEqual(fcurve.keyframe_points[self.key_index(fcurve, frame)].type, "KEYFRAME")
        return obj

    def test_euler_xyz_edits(self):
        self.edits("XYZ")

    def test_euler_zxy_edits(self):
        self.edits("ZXY")

    def test_axis_angle_edits(self):
        self.edits("AXIS_ANGLE")

    def test_windowed_refits_equal_whole_refits(self):
        """Random edits (a value, a spin, a key moved, inserted or deleted, a GENERATED key
        edited or deleted, a handle dragged) anywhere on long random XYZ and ZXY owners, each
        made on two twin owners, one refitted over windows of keys next to the change, the
        other always whole: after every edit both hold the same bits (co, handles, handle
        types, interpolation, key types), and most refits were windowed."""
        module = suite.addon_module("live_window")
        window = module.window
        whole = set()
        module.window = lambda read, tol: None if read.label in whole else window(read, tol)
        try:
            # Uneven keys, and even ones (where whether a turn of more than half a turn is a
            # spin depends on the segments beside it: bake.cpp's is_wrap).
            for mode, seed, spacing in (("XYZ", 21, (3, 31)), ("ZXY", 4, (8, 12))):
                self.random_edits(mode, np.random.default_rng(seed), spacing, 63, whole)
        finally:
            module.window = window

    def test_first_refit_after_switching_on_is_windowed(self):
        """Live's switch writes Live's fit of the keys, so the first edit after it is refitted
        over a window of keys next to it, with the same bits as a whole refit of a twin; a
        refit of every set (what a file load runs) then writes nothing."""
        module = suite.addon_module("live_window")
        window = module.window
        whole = set()
        module.window = lambda read, tol: None if read.label in whole else window(read, tol)
        try:
            rng = np.random.default_rng(5)
            frames = 1.0 + np.arange(16) * 12.0
            values = np.cumsum(rng.uniform(-1.2, 1.2, (len(frames), 3)), axis=0)
            values[:, 1] = rng.uniform(-1.1, 1.1, len(frames))
            obj = self.keyed_object("Window", "XYZ", frames, values)
            twin = self.keyed_object("Whole", "XYZ", frames, values)
            whole.add(suite.addon_module("fcurves").owner_label(twin))
            for owner in (obj, twin):
                self.switch(owner, True)
            self.assertGreater(len(self.generated(obj)), 0)
            windowed = self.live.STATS.windowed
            for owner in (obj, twin):
                curve = self.channels(owner)[0]
                curve.keyframe_points[self.key_index(curve, frames[8])].co[1] += 0.3
            self.assertEqual(self.update(), 2)
            self.assertEqual(self.live.STATS.windowed - windowed, 1)
            self.assertEqual(curve_state(obj), curve_state(twin))
            state = curve_state(obj)
            refits = self.live.STATS.refits
            self.refit_module.refit(force=True)
            self.assertEqual(self.live.STATS.refits, refits)
            self.assertEqual(curve_state(obj), state)
        finally:
            module.window = window

    def random_edits(self, mode, rng, spacing, count, whole):
        steps = rng.integers(*spacing, 44)
        frames = 1.0 + np.concatenate([[0], np.cumsum(steps)]).astype(float)
        values = np.cumsum(rng.uniform(-1.4, 1.4, (len(frames), 3)), axis=0)
        middle = "XYZ".index(mode[1])  # away from its gimbal lock
        values[:, middle] = rng.uniform(-1.1, 1.1, len(frames))
        obj = self.keyed_object(f"Window {mode}", mode, frames, values)
        twin = self.keyed_object(f"Whole {mode}", mode, frames, values)
        whole.add(suite.addon_module("fcurves").owner_label(twin))
        for owner in (obj, twin):
            self.switch(owner, True)
        stats = self.live.STATS
        windowed, edits = stats.windowed, 0
        kinds = ("value", "move", "insert", "delete", "generated", "drop", "handle", "spin")
        for step in range(count):
            kind = kinds[step % len(kinds)]
            points = self.channels(obj)[0].keyframe_points
            mine = [p.co[0] for p in points if p.type != self.kind]
            theirs = [p.co[0] for p in points if p.type == self.kind]
            k = int(rng.integers(0, len(mine)))
            frame = mine[k]
            if kind in ("generated", "drop"):
                if not theirs:
                    continue
                frame = theirs[int(rng.integers(0, len(theirs)))]
            c = int(rng.integers(0, 3))
            # A spin: more than half a turn to or from the key on one channel (the bake's Keep
            # Spins, which looks at the segments beside it).
            change = rng.uniform(-0.5, 0.5) if kind == "value" else rng.choice([-1, 1]) * 4.0
            offset = float(rng.integers(mine[max(k - 1, 0)] + 1, max(mine[k], mine[k - 1] + 2)))
            offset -= frame
            at = float(rng.integers(mine[0], mine[-1]))
            noise = rng.uniform(-0.3, 0.3, 3)
            if kind == "move" and (not 0 < k < len(mine) - 1 or offset == 0.0):
                continue
            if (kind == "insert" and at in mine) or (kind == "delete" and len(mine) < 4):
                continue
            for owner in (obj, twin):
                curves = self.channels(owner)
                if kind in ("value", "spin"):
                    curves[c].keyframe_points[self.key_index(curves[c], frame)].co[1] += change
                elif kind == "move":
                    for curve in curves:
                        point = curve.keyframe_points[self.key_index(curve, frame)]
                        for name in ("co", "handle_left", "handle_right"):
                            getattr(point, name)[0] += offset
                        curve.update()
                elif kind == "insert":
                    value = self.evaluated(owner, [at])[0] + noise
                    for i, curve in enumerate(curves):
                        curve.keyframe_points.insert(at, value[i])
                elif kind in ("delete", "drop"):
                    for curve in curves:
                        curve.keyframe_points.remove(
                            curve.keyframe_points[self.key_index(curve, frame)]
                        )
                elif kind == "generated":
                    for curve in curves:
                        curve.keyframe_points[self.key_index(curve, frame)].co[1] += 0.05
                else:  # a handle dragged
                    point = curves[1].keyframe_points[self.key_index(curves[1], frame)]
                    point.handle_right[1] += 0.3
            label = f"{mode} edit {step}: {kind} at frame {at if kind == 'insert' else frame}"
            # Both twins refitted, or both left as they are (a key no fit keeps: a problem).
            written = self.update()
            self.assertIn(written, (0, 2), label)
            edits += written // 2
            self.assertEqual(curve_state(obj), curve_state(twin), label)
            if not written and kind in ("value", "spin"):  # the edit taken back
                for owner in (obj, twin):
                    curve = self.channels(owner)[c]
                    curve.keyframe_points[self.key_index(curve, frame)].co[1] -= change
                self.assertIn(self.update(), (0, 2), label)
                self.assertEqual(curve_state(obj), curve_state(twin), label)
        print(f"\nlive {mode} random edits: {stats.windowed - windowed} of {edits} refits windowed")
        self.assertGreater(stats.windowed - windowed, edits // 2)

    def test_shift_of_every_key_keeps_generated_keys(self):
        """Every key of every channel moved by 3 frames (co and handles, as a Graph Editor
        G-drag of all keys writes them): the GENERATED keys moved with the animator's are not
        edits of them, so the animator's keys are the same ones 3 frames later."""
        obj = self.fitted_object("E", "XYZ")
        frames, keyed, types = self.animator_keys(obj)
        self.assertGreater(len(self.generated(obj)), 0)
        for fcurve in self.channels(obj):
            helpers.shift_keys(fcurve, 3.0)
        shifted = self.live.STATS.shifted
        self.assertEqual(self.update(), 0)  # the curves hold the shifted fit: nothing written
        self.assertEqual(self.live.STATS.shifted - shifted, 1)
        self.assertEqual(self.animator_keys(obj)[2], types)
        self.assert_plays_slerp(obj, frames + 3.0, keyed)
        self.assertGreater(len(self.generated(obj)), 0)
        self.assertEqual(self.update(), 0)
        # A whole refit of the shifted keys (what a file load runs) is what the curves hold.
        state = curve_state(obj)
        self.refit_module.refit(force=True)
        self.assert_shifted_fit(curve_state(obj), state)

    def test_animator_key_types_kept(self):
        obj = self.fitted_object("E", "XYZ", on=False)
        fcurve = self.channels(obj)[1]
        fcurve.keyframe_points[2].type = "BREAKDOWN"
        self.switch(obj, True)
        for point in fcurve.keyframe_points:
            point.co[1] += 0.0  # an edit that changes nothing: no refit
        self.assertEqual(self.update(), 0)
        points = self.channels(obj)[0].keyframe_points
        points[self.key_index(self.channels(obj)[0], 31.0)].co[1] += 0.1
        self.assertEqual(self.update(), 1)
        kept = {p.co[0]: p.type for p in fcurve.keyframe_points}
        self.assertEqual(kept[31.0], "BREAKDOWN")

    def test_key_no_slerp_keeps_takes_other_angles(self):
        """A key edited to angles that no slerp from the key before reaches (the same rotation
        arrives by other angles, with or without the keyed turn kept): the owner is refitted,
        its keys keep their rotations (within 1e-6) and it plays their slerp, and a second
        update writes nothing (the refit of the refit is itself)."""
        obj = self.fitted_object("E", "XYZ")
        wanted = np.radians((158.0, 57.0, 1.0))
        for c, fcurve in enumerate(self.channels(obj)):
            fcurve.keyframe_points[self.key_index(fcurve, 31.0)].co[1] = wanted[c]
        keyed = EULER.copy()
        keyed[2] = np.float32(wanted)
        self.assertEqual(self.update(), 1)
        frames, have, _ = self.animator_keys(obj)
        np.testing.assert_array_equal(frames, np.float32(FRAMES))
        self.assertGreater(float(np.abs(have - np.float32(keyed)).max()), 1.0)  # other angles
        turns = [
            Euler(a, "XYZ").to_quaternion().rotation_difference(Euler(b, "XYZ").to_quaternion())
            for a, b in zip(have, np.float32(keyed), strict=True)
        ]
        self.assertLessEqual(max(min(t.angle, 2 * math.pi - t.angle) for t in turns), 1e-6)
        self.assert_plays_slerp(obj, frames, have)
        self.assertEqual(self.update(), 0)

    def test_switching_on_reports_keys_given_other_angles(self):
        """Live's switch on keys where the slerp reaches a key by other angles than keyed (one
        key edited to angles far from its neighbours'): the switch writes the fit (the keys
        keep their rotations, the first such key and those after it by other angles) and
        reports the first such key, as Slerp Keys does."""
        values = EULER.copy()
        values[2] = np.radians((158.0, 57.0, 1.0))
        obj = self.fitted_object("E", "XYZ", values, on=False)
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        with helpers.captured_reports() as reports:
            self.assertEqual(bpy.ops.orientkit.slerp_live(enable=True), {"FINISHED"})
        warnings = [m for level, m in reports if level == "WARNING" and "other angles" in m]
        self.assertEqual(len(warnings), 1, reports)
        frames, have, _ = self.animator_keys(obj)
        moved = np.flatnonzero(np.abs(have - np.float32(values)).max(axis=1) > 1.0)
        self.assertGreater(len(moved), 0)
        self.assertIn(f"arrives at the key at frame {frames[moved[0]]:g} ", warnings[0])

    def test_structural_refit_waits_while_modal(self):
        obj = self.fitted_object("E", "XYZ")
        module = self.refit_module
        running = module.modal_running
        module.modal_running = lambda: True
        try:
            counts = [len(f.keyframe_points) for f in self.channels(obj)]
            deferred = self.live.STATS.deferred
            for fcurve in self.channels(obj):
                fcurve.keyframe_points.insert(21.0, fcurve.evaluate(21.0) + 0.4)
            counts = [n + 1 for n in counts]
            self.update()
            # While modal no key is added or removed: the refit waits (or wrote in place).
            self.assertEqual([len(f.keyframe_points) for f in self.channels(obj)], counts)
            waited = self.live.STATS.deferred > deferred
            done = "waited" if waited else "ran in place"
            print(f"\nlive XYZ key inserted while modal: the refit {done}")
        finally:
            module.modal_running = running
        frames, keyed, _ = self.animator_keys(obj)
        self.assertEqual(self.live.refit(), 1 if waited else 0)  # what the retry timer runs
        self.assert_plays_slerp(obj, frames, keyed)
        self.assertEqual(self.update(), 0)

    def test_undo_and_redo_end_in_a_refit(self):
        obj = self.fitted_object("E", "XYZ")
        bpy.ops.ed.undo_push(message="orientkit test: live")
        start = curve_state(obj)
        fcurve = self.channels(obj)[2]
        fcurve.keyframe_points[self.key_index(fcurve, 31.0)].co[1] += 0.3
        self.assertEqual(self.update(), 1)
        fitted = curve_state(obj)
        bpy.ops.ed.undo_push(message="orientkit test: edited")
        for step, state in ((bpy.ops.ed.undo, start), (bpy.ops.ed.redo, fitted)):
            refits = self.live.STATS.refits
            self.assertEqual(step(), {"FINISHED"})
            self.update()
            obj = bpy.data.objects["E"]
            self.assertTrue(self.live.is_live(obj))
            # Both states are fits of their keys: the refit after undo and redo writes nothing.
            self.assertEqual(curve_state(obj), state)
            self.assertEqual(self.live.STATS.refits, refits)
            self.assertEqual(self.update(), 0)
        frames, keyed, _ = self.animator_keys(obj)
        self.assert_plays_slerp(obj, frames, keyed)

    def test_bad_keys_leave_the_others_refitted(self):
        bad = self.fitted_object("Bad", "XYZ")
        good = self.fitted_object("Good", "AXIS_ANGLE")
        for owner in (bad, good):
            fcurve = self.channels(owner)[1]
            fcurve.keyframe_points[self.key_index(fcurve, 31.0)].co[1] += 0.2
        fcurve = self.channels(bad)[0]
        fcurve.keyframe_points[self.key_index(fcurve, 11.0)].co[1] = float("nan")
        held = curve_state(bad)
        with helpers.captured_reports():
            self.assertEqual(self.update(), 1)
        self.assertIn("Bad", self.live.LAST_PROBLEM[0])
        self.assertEqual(str(curve_state(bad)), str(held))  # nan != nan: compared as text
        frames, keyed, _ = self.animator_keys(good)
        self.assert_plays_slerp(good, frames, keyed)
        self.assertEqual(self.update(), 0)

    def test_frame_change_does_not_refit(self):
        obj = self.fitted_object("E", "XYZ")
        before = curve_state(obj)
        refits = self.live.STATS.refits
        for frame in (5, 17, 40):
            bpy.context.scene.frame_set(frame)
        self.assertEqual(self.live.STATS.refits, refits)
        self.assertEqual(curve_state(obj), before)

    def test_saved_and_reopened(self):
        obj = self.fitted_object("E", "XYZ")
        arrow = self.fitted_object("A", "AXIS_ANGLE")
        times = probe_times(np.array(FRAMES), np.random.default_rng(11))
        played = {o.name: self.evaluated(o, times) for o in (obj, arrow)}
        states = {o.name: curve_state(o) for o in (obj, arrow)}
        with tempfile.TemporaryDirectory() as tmp:
            path = str(Path(tmp) / "live.blend")
            bpy.ops.wm.save_mainfile(filepath=path)
            suite.fresh_file()
            refits = self.live.STATS.refits
            bpy.ops.wm.open_mainfile(filepath=path)
            # load_post refitted every managed owner: the same curves, nothing written.
            self.assertEqual(self.live.STATS.refits, refits)
            for name in ("E", "A"):
                self.assertTrue(self.live.is_live(bpy.data.objects[name]))
                self.assertEqual(curve_state(bpy.data.objects[name]), states[name])
            self.assertEqual(self.update(), 0)
            code = (
                "import bpy, json\n"
                f"bpy.ops.wm.open_mainfile(filepath={path!r})\n"
                "print('ADDONS', json.dumps(sorted(bpy.context.preferences.addons.keys())))\n"
                f"times = {json.dumps([float(t) for t in times])}\n"
                "for name, prop, n in (('E', 'rotation_euler', 3), "
                "('A', 'rotation_axis_angle', 4)):\n"
                "    anim = bpy.data.objects[name].animation_data\n"
                "    bag = anim.action\n"
                "    if hasattr(anim, 'action_slot') and anim.action_slot is not None:\n"
                "        bag = next(s.channelbag(anim.action_slot) for l in anim.action.layers"
                " for s in l.strips if s.channelbag(anim.action_slot))\n"
                "    curves = [bag.fcurves.find(prop, index=i) for i in range(n)]\n"
                "    print('SAMPLES', name, json.dumps([[c.evaluate(t) for c in curves]"
                " for t in times]))\n"
            )
            done = suite.fresh_blender(code, user_dir=Path(tmp) / "user")
        self.assertEqual(done.returncode, 0, done.stderr[-2000:])
        samples = {}
        for line in done.stdout.splitlines():
            if line.startswith("ADDONS "):
                self.assertFalse(any("orientkit" in a for a in json.loads(line[7:])))
            elif line.startswith("SAMPLES "):
                _, name, data = line.split(" ", 2)
                samples[name] = np.array(json.loads(data))
        for name, mode in (("E", "XYZ"), ("A", "AXIS_ANGLE")):
            angles = helpers.quat_angle(quats(mode, samples[name]), quats(mode, played[name]))
            self.assertLess(float(np.degrees(angles).max()), 1e-6, name)
