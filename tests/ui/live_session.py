"""Live slerp keys in Blender's real interface: an animator's quaternion keys, with Live on, edited
with the mouse and keyboard as an animator edits them, and after every step the rotation Blender
plays equal to slerp between the keys (tests/ui/run.py --session live_session.py starts it under
Xvfb, as session.py).

    blender --factory-startup --python tests/ui/live_session.py -- --dist build/dist --out DIR

The steps, each followed by its check (written to <out>/results.json):
- Live switched on for an object keyed at frames 1, 21 and 41 (steps of 140 and 130 degrees,
  where Blender's own per-channel curves are far from slerp);
- G in the Graph Editor: the middle keys dragged in time with the mouse (Live may refit while
  the drag is modal; the check is after it ends), confirmed with a click;
- Ctrl+Z, then Ctrl+Shift+Z: the keys back, then moved again;
- R in the 3D Viewport, then I: a key inserted at frame 31 (the active keying set Rotation);
- auto-keying on, R at frame 11: the key auto-keying inserts;
- Ctrl+Z after each of those.
"After every step" means: the keys are where the step put them (frames compared with 1e-4), the
animator's key values are the values Blender keyed (1e-6), and at 200 sub-frame times no fit
samples (f + 0.1234567 and seeded random ones) the orientation Blender evaluates is within
TOLERANCE_DEG of the slerp between the keys (the native module's `interpolate`, itself tested
against scipy).
"""

import math
import os
import sys
import traceback
from pathlib import Path

import bpy
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import session as ui  # noqa: E402  (tests/ui/session.py: the window, xdotool, installing)

KEY_FRAMES = (1.0, 21.0, 41.0)
# Unit quaternions (w, x, y, z): identity, 140 degrees about z, then 130 more about x.
_H1, _H2 = math.radians(140) / 2, math.radians(130) / 2
_Q1 = (math.cos(_H1), 0.0, 0.0, math.sin(_H1))
_Q2 = tuple(
    float(v)
    for v in (
        _Q1[0] * math.cos(_H2) - _Q1[1] * math.sin(_H2),
        _Q1[1] * math.cos(_H2) + _Q1[0] * math.sin(_H2),
        _Q1[2] * math.cos(_H2) + _Q1[3] * math.sin(_H2),
        _Q1[3] * math.cos(_H2) - _Q1[2] * math.sin(_H2),
    )
)
KEY_QUATS = ((1.0, 0.0, 0.0, 0.0), _Q1, _Q2)
TOLERANCE_DEG = 0.5  # Live's default tolerance
VALUE_TOL = 1e-6
FRAME_TOL = 1e-4
# After an edit is seen: time for the depsgraph update (and Live's handler) that follows it.
SETTLE = 0.5


class LiveSession(ui.Session):
    # --- the scene ---

    def live_scene(self):
        """'Walker', an empty with three quaternion keys, selected and active alone, Live on."""
        for obj in bpy.context.view_layer.objects:
            obj.select_set(False)
        obj = bpy.data.objects.new("Walker", None)
        bpy.context.scene.collection.objects.link(obj)
        obj.rotation_mode = "QUATERNION"
        for frame, quat in zip(KEY_FRAMES, KEY_QUATS, strict=True):
            obj.rotation_quaternion = quat
            obj.keyframe_insert("rotation_quaternion", frame=frame)
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        bpy.context.scene.frame_set(1)
        with self.override():
            result = bpy.ops.orientkit.slerp_live(enable=True)
            bpy.ops.ed.undo_push(message="Live on")
        self.check("Live switched on", result == {"FINISHED"}, result)
        return obj

    def walker(self):
        return bpy.data.objects["Walker"]

    def curves(self):
        action = self.walker().animation_data.action
        # Every slot's F-curves in Blender 4.4+ (5.x has no action.fcurves), else action.fcurves.
        found = {
            c.array_index: c
            for c in ui.blender_helpers.action_fcurves(action)
            if c.data_path == "rotation_quaternion"
        }
        return [found[i] for i in range(4)]

    def keys(self):
        """(frames, (n, 4) values) of the keys every channel has, in time order; the keys of a
        channel that the others lack make the frames disagree (None)."""
        per_channel = [
            [(p.co[0], p.co[1]) for p in c.keyframe_points if p.type != "GENERATED"]
            for c in self.curves()
        ]
        frames = [f for f, _ in per_channel[0]]
        for channel in per_channel[1:]:
            if len(channel) != len(frames) or any(
                abs(f - g) > FRAME_TOL for (f, _), g in zip(channel, frames, strict=True)
            ):
                return None, None
        values = np.array([[v for _, v in channel] for channel in per_channel]).T
        return frames, values

    def plays_slerp(self, name, frames_expected):
        """The check after a step (module docstring)."""
        frames, values = self.keys()
        if frames is None:
            return self.check(name, False, "the four channels have keys at different frames")
        where = np.allclose(frames, frames_expected, atol=FRAME_TOL, rtol=0)
        ok = ui.suite.addon_module("native").load()[0]
        rng = np.random.default_rng(20261223)
        times = np.concatenate(
            [
                np.arange(frames[0], frames[-1]) + 0.1234567,
                rng.uniform(frames[0], frames[-1], 200 - int(frames[-1] - frames[0])),
            ]
        )
        times.sort()
        expected = ok.interpolate(np.array(frames), values, times)
        curves = self.curves()
        played = np.array([[c.evaluate(t) for c in curves] for t in times])
        played /= np.linalg.norm(played, axis=1, keepdims=True)
        dots = np.clip(np.abs(np.sum(played * expected, axis=1)), 0.0, 1.0)
        worst = math.degrees(2.0 * float(np.arccos(dots.min())))
        good = where and worst <= TOLERANCE_DEG
        return self.check(
            name, good, f"keys at {[round(f, 4) for f in frames]}, worst {worst:.4f} deg"
        )

    def key_values_kept(self, name, frame, quat):
        """The key at `frame` holds `quat` (or its negation: the same rotation, sign-aligned)."""
        frames, values = self.keys()
        at = [i for i, f in enumerate(frames or []) if abs(f - frame) <= FRAME_TOL]
        if not at:
            return self.check(name, False, f"no key at {frame}")
        q = values[at[0]]
        err = min(np.abs(q - quat).max(), np.abs(q + quat).max())
        return self.check(name, err <= VALUE_TOL, f"{err:.2e}")

    # --- the window ---

    def graph_editor(self):
        """The big area as a Graph Editor showing the Walker's curves, all in view."""
        area = self.area("VIEW_3D")
        area.type = "GRAPH_EDITOR"
        return area

    def back_to_viewport(self):
        area = self.area("GRAPH_EDITOR")
        area.type = "VIEW_3D"

    def select_keys_at(self, frame):
        for curve in self.curves():
            curve.select = True
            for point in curve.keyframe_points:
                chosen = abs(point.co[0] - frame) <= FRAME_TOL
                point.select_control_point = chosen
                point.select_left_handle = point.select_right_handle = False

    def graph_point(self, area, frame, value):
        """Window image coordinates of (frame, value) in the Graph Editor's main region."""
        region = self.region(area, "WINDOW")
        rx, ry = region.view2d.view_to_region(frame, value, clip=False)
        return self.to_image(region, rx, ry)

    def graph_picture(self, area, name):
        """The Graph Editor's area as <out>/<name>.png (the README's picture of Live)."""
        window = self.screenshot(f"{name}_window", area)
        top = self.window.height - (area.y + area.height)
        crop = window[top : top + area.height, area.x : area.x + area.width]
        self.save(crop, self.out / f"{name}.png")

    # --- the session ---

    def steps(self):
        self.xdo("windowfocus", "--sync", self.window_id())
        cx, cy = self.viewport_center()
        self.move(cx, cy)
        self.key("Escape")  # the splash screen of a new user directory
        yield 1.0
        self.live_scene()
        yield 0.5
        self.plays_slerp("Live on: the keys play slerp", KEY_FRAMES)
        yield from self.drag_in_graph_editor()
        yield from self.insert_key_in_viewport()
        yield from self.auto_key()

    def drag_in_graph_editor(self):
        area = self.graph_editor()
        yield 0.5
        with self.area_override(area):
            bpy.ops.graph.view_all()
        self.select_keys_at(21.0)
        yield 0.5
        # From the key at frame 21 on channel w, 8 frames later, in mouse steps.
        x0, y0 = self.graph_point(area, 21.0, self.curves()[0].evaluate(21.0))
        x1, _ = self.graph_point(area, 29.0, 0.0)
        self.move(x0, y0)
        yield 0.3
        self.key("g")
        yield 0.3
        self.key("x")  # the time axis only
        for step in range(1, 9):
            self.move(x0 + (x1 - x0) * step / 8, y0)
            yield 0.15
        # Live may refit during the drag (value-only) or after it: only the keys are checked.
        during = self.keys()[0] or []
        self.check(
            "during the drag: the middle keys follow the mouse",
            len(during) == 3 and 21.0 < during[1] <= 29.5,
            during,
        )
        self.click(x1, y0)
        yield from self.until(lambda: not self.window_busy())
        yield SETTLE
        yield 0.5
        moved = self.keys()[0] or []
        self.check(
            "the drag moved the middle keys later",
            len(moved) == 3 and 23.0 <= moved[1] <= 35.0,
            moved,
        )
        self.plays_slerp("after the drag: the keys play slerp", moved or KEY_FRAMES)
        self.key_values_kept(
            "after the drag: the moved key keeps its value", moved[1], KEY_QUATS[1]
        )
        self.graph_picture(area, "live_graph")
        self.move(*self.graph_point(area, 10.0, 0.0))
        self.key("ctrl+z")
        yield from self.until(lambda: (self.keys()[0] or [0, 0])[1] == 21.0)
        yield SETTLE
        self.plays_slerp("Ctrl+Z after the drag: the keys back, playing slerp", KEY_FRAMES)
        self.key("ctrl+shift+z")
        yield from self.until(lambda: (self.keys()[0] or [0, 0])[1] != 21.0)
        yield SETTLE
        self.plays_slerp("Ctrl+Shift+Z: the keys moved again, playing slerp", moved)
        self.key("ctrl+z")
        yield from self.until(lambda: (self.keys()[0] or [0, 0])[1] == 21.0)
        yield SETTLE
        self.back_to_viewport()
        yield 0.5

    def window_busy(self):
        return bool(getattr(self.window, "modal_operators", []))

    def insert_key_in_viewport(self):
        scene = bpy.context.scene
        with self.override():
            bpy.ops.anim.keying_set_active_set(type="Rotation")
        scene.frame_set(31)
        yield 0.3
        cx, cy = self.viewport_center()
        self.move(cx, cy)
        self.key("r", "z", "4", "0", "Return")
        yield 0.6
        rotated = np.array(self.walker().rotation_quaternion)
        self.key("i")
        yield from self.until(lambda: len(self.keys()[0] or []) == 4)
        yield SETTLE
        frames = self.keys()[0] or []
        self.check("I inserted a key at frame 31", 31.0 in frames, frames)
        self.key_values_kept("the inserted key holds the rotated orientation", 31.0, rotated)
        self.plays_slerp("after I: the keys play slerp", [1.0, 21.0, 31.0, 41.0])
        self.key("ctrl+z")
        yield from self.until(lambda: len(self.keys()[0] or []) == 3)
        yield SETTLE
        self.plays_slerp("Ctrl+Z after I: the inserted key gone, playing slerp", KEY_FRAMES)

    def auto_key(self):
        scene = bpy.context.scene
        scene.tool_settings.use_keyframe_insert_auto = True
        scene.frame_set(11)
        yield 0.3
        cx, cy = self.viewport_center()
        self.move(cx, cy)
        self.key("r", "x", "2", "5", "Return")
        yield from self.until(lambda: len(self.keys()[0] or []) == 4)
        yield SETTLE
        rotated = np.array(self.walker().rotation_quaternion)
        frames = self.keys()[0] or []
        self.key_values_kept("the auto-key holds the rotated orientation", 11.0, rotated)
        self.check("auto-keying inserted a key at frame 11", 11.0 in frames, frames)
        self.plays_slerp("after auto-keying: the keys play slerp", [1.0, 11.0, 21.0, 41.0])
        scene.tool_settings.use_keyframe_insert_auto = False
        self.key("ctrl+z")
        yield from self.until(lambda: len(self.keys()[0] or []) == 3)
        yield SETTLE
        self.plays_slerp("Ctrl+Z after auto-keying: playing slerp again", KEY_FRAMES)


def main():
    args = ui.parse_args()
    ui.install(args)
    ui.run_steps(LiveSession(args.out, args.fbdir))


try:
    main()
except Exception:  # noqa: BLE001 - no timer runs: end Blender, which would wait for the user
    traceback.print_exc()
    os._exit(1)
