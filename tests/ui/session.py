"""orientkit in Blender's real interface: runs inside a Blender with a window (tests/ui/run.py
starts it under Xvfb), installs the add-on from its zip as tests/blender/run.py does, then drives
the window as a user: xdotool key presses and clicks, Blender-side timers between them, and
screenshots of the window read back with OCR (tesseract) and compared pixel by pixel.

    blender --factory-startup --python tests/ui/session.py -- --dist build/dist --out build/ui

What it checks (each a number or a text found on the screen, written to <out>/results.json):
F3 search finds every operator by a few letters of its name and runs it; the bake it ran equals
slerp between the keys within the tolerance; the status bar shows the report; the redo panel
shows real frame numbers and re-runs with a changed Tolerance; the next bake does not inherit
that value; the sidebar's Orient tab shows the Bake, Repair and Convert panels and its button
bakes with the scene's settings. Screenshots of the panels go to <out> as small PNGs.

Known about Blender 3.4 here: without a window manager the status bar shows reports only after
`xdotool windowfocus`; it has no `active_panel_category`, so the tab is found on the screen and
clicked; a selection made by a script pushes an undo step, or a redo re-runs on the selection of
the last undo step.

Known about Blender 4.3.2 and 5.2.2 here (docs/blender-chroots.md): their screenshot operator
gives a black image, so the screen is read from the X server (tests/ui/run.py's Xvfb -fbdir) in
every Blender; 4.3.2 draws the F3 search seconds after the letters typed (Session.drawn waits
for it); sid's keymap makes xdotool send Alt with a function key named (Session.keycode).
"""

import argparse
import difflib
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

import bpy
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "blender"))
sys.path.append(str(HERE))  # after tests/blender: its run.py is the `run` imported below

import blender_helpers  # noqa: E402  (tests/blender: action_fcurves)
import orientkit_suite as suite  # noqa: E402
import run as suite_run  # noqa: E402  (tests/blender/run.py: install, check_isolated)
import xscreen  # noqa: E402  (tests/ui/xscreen.py: the X server's image of the screen)

KEY_FRAMES = (1.0, 11.0, 25.0)
KEY_EULERS = ((0.0, 0.0, 0.0), (0.4, 1.1, -0.3), (1.2, -0.2, 0.9))
OCR_SCALE = 3  # Blender's interface text is ~11 px high; tesseract reads it well 3x larger
# Grey levels of the dark theme: every background is at most OCR_BACKGROUND, text (also the
# greyed-out text of a disabled field) at least OCR_TEXT.
OCR_BACKGROUND, OCR_TEXT = 0.3, 0.6
FUNCTION_KEY = re.compile(r"F\d+$")  # xdotool's names of the keys Session.key sends by keycode
OCR_DISABLED = (0.22, 0.3)  # a disabled field: its background and its greyed-out text


def _enlarge(gray, scale):
    """`gray` enlarged `scale` times by linear interpolation along both axes."""
    h, w = gray.shape
    rows = np.linspace(0, h - 1, h * scale)
    cols = np.linspace(0, w - 1, w * scale)
    wide = np.array([np.interp(cols, np.arange(w), row) for row in gray])
    return np.array([np.interp(rows, np.arange(h), col) for col in wide.T]).T


class Session:
    def __init__(self, out, fbdir=None):
        self.out = out
        self.fbdir = fbdir
        self.keycodes = {}
        self.results = []
        self.window = bpy.context.window_manager.windows[0]
        self.tmp = tempfile.mkdtemp(prefix="orientkit-ui-")

    # --- results ---

    def check(self, name, ok, detail=""):
        self.results.append({"check": name, "ok": bool(ok), "detail": str(detail)})
        print(f"UI CHECK {'ok' if ok else 'FAILED'}: {name} {detail}", flush=True)
        return ok

    def write(self):
        (self.out / "results.json").write_text(json.dumps(self.results, indent=1))

    # --- the window ---

    def area(self, kind):
        return next(a for a in self.window.screen.areas if a.type == kind)

    def region(self, area, kind):
        return next(r for r in area.regions if r.type == kind)

    def to_image(self, region, rx, ry):
        """Window image coordinates (top-left origin) of a point of `region` (bottom-left)."""
        return region.x + rx, self.window.height - (region.y + ry)

    def xdo(self, *args):
        subprocess.run(["xdotool", *map(str, args)], check=True, timeout=20)

    def window_id(self):
        found = subprocess.run(
            ["xdotool", "search", "--name", "Blender"],
            capture_output=True,
            text=True,
            timeout=20,
            check=False,
        )
        return found.stdout.split()[-1]

    def move(self, x, y):
        self.xdo("mousemove", int(x), int(y))

    def click(self, x, y):
        self.xdo("mousemove", int(x), int(y), "click", 1)

    def key(self, *keys):
        """Press and release each of `keys` (xdotool's names; function keys by their keycode)."""
        self.xdo(
            "key", "--delay", 60, *(self.keycode(k) if FUNCTION_KEY.match(k) else k for k in keys)
        )

    def keycode(self, keysym):
        """The keycode of the X server's key whose first level is `keysym`, as xdotool takes it.
        By name, xdotool may pick another level of the key and hold the modifier it needs:
        sid's Xvfb (its keymap's function keys are of type CTRL+ALT) gets Alt+F3 for F3, which
        is not Blender's search."""
        if keysym not in self.keycodes:
            keymap = subprocess.run(
                ["xkbcomp", "-xkb", os.environ["DISPLAY"], "-"],
                capture_output=True,
                text=True,
                timeout=20,
                check=True,
            ).stdout
            name = re.search(rf"key <(\w+)> {{[^}}]*?\[\s*{keysym}\s*[,\]]", keymap)
            code = name and re.search(rf"<{name[1]}> = (\d+);", keymap)
            if code is None:
                raise ValueError(f"no key of the X server's keymap has {keysym} at its first level")
            self.keycodes[keysym] = code[1]
        return self.keycodes[keysym]

    def type(self, text):
        self.xdo("type", "--delay", 80, text)

    def viewport_center(self):
        area = self.area("VIEW_3D")
        win = self.region(area, "WINDOW")
        return self.to_image(win, win.width // 2, win.height // 2)

    def override(self):
        area = self.area("VIEW_3D")
        return bpy.context.temp_override(
            window=self.window,
            screen=self.window.screen,
            area=area,
            region=self.region(area, "WINDOW"),
        )

    def area_override(self, area):
        return bpy.context.temp_override(
            window=self.window,
            screen=self.window.screen,
            area=area,
            region=self.region(area, "WINDOW"),
        )

    def until(self, condition, limit=10.0):
        """Wait (yielding to Blender) until `condition()` holds or `limit` seconds passed: an
        event's effect, not a guess of how long Blender takes on a loaded machine."""
        waited = 0.0
        while waited < limit and not condition():
            yield 0.25
            waited += 0.25

    def check_linear_bake(self, name):
        """The bake of tolerance 0: a LINEAR key at every frame of the keyed range 1..25."""
        frames, modes = self.rotation_keys()
        expected = [float(f) for f in range(1, 26)]
        self.check(name, modes == {"LINEAR"} and frames == expected, (len(frames), modes))

    def check_one_bake(self, name):
        """One original and one bake, however many bakes ran."""
        names = sorted(a.name for a in bpy.data.actions)
        self.check(name, names == ["Aircraft keys", "Aircraft keys (orientkit)"], names)

    def keys_are(self, interpolation):
        return lambda: self.rotation_keys()[1] == {interpolation}

    # --- screenshots ---

    def screen(self):
        """The X server's image of the screen now (--fbdir), or None without it."""
        return None if self.fbdir is None else xscreen.read(xscreen.screen_file(self.fbdir))

    def drawn(self, before, box=None, limit=20.0):
        """Wait (yielding to Blender) until the screen inside `box` (x0, y0, x1, y1; default
        all of it) differs from `before` (a screen()) and then stays the same for 0.5 s: Blender
        has drawn what the events sent caused, however long that takes on a loaded machine (4.3's
        F3 search redraws for seconds after each typed letter there). Without --fbdir, 1.2 s."""
        if self.fbdir is None:
            yield 1.2
            return
        x0, y0, x1, y1 = box or (0, 0, before.shape[1], before.shape[0])
        last, same, waited = before[y0:y1, x0:x1], 0, 0.0
        while waited < limit and same < 2:
            yield 0.25
            waited += 0.25
            now = self.screen()[y0:y1, x0:x1]
            moved = not np.array_equal(now, last)
            changed = not np.array_equal(now, before[y0:y1, x0:x1])
            same = 0 if moved or not changed else same + 1
            last = now

    def screenshot(self, name, area=None):
        """The whole window as a (height, width, 3) float array, top row first, also written to
        <out>/<name>.png. With --fbdir, the X server's image of its screen (the window fills it:
        no window manager, checked by "window size"); else Blender's screenshot operator (taken
        from the 3D Viewport, or from `area`)."""
        path = self.out / f"{name}.png"
        if self.fbdir is not None:
            pixels = xscreen.read(xscreen.screen_file(self.fbdir))
            self.save(pixels, path)
            return pixels
        where = self.override() if area is None else self.area_override(area)
        with where:
            bpy.ops.screen.screenshot(filepath=str(path))
        image = bpy.data.images.load(str(path))
        width, height = image.size
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
        return pixels.reshape(height, width, 4)[::-1, :, :3].copy()

    def save(self, pixels, path):
        """Write a (height, width, 3) float array as a PNG."""
        height, width = pixels.shape[:2]
        image = bpy.data.images.new("orientkit-ui", width, height)
        rgba = np.ones((height, width, 4), dtype=np.float32)
        rgba[:, :, :3] = pixels
        image.pixels.foreach_set(rgba[::-1].ravel())
        image.filepath_raw = str(path)
        image.file_format = "PNG"
        image.save()
        bpy.data.images.remove(image)

    def ocr(self, pixels, box=None, rotate=0, levels=None):
        """Words tesseract reads in `pixels` (box: x0, y0, x1, y1 in image coordinates; rotate:
        quarter turns counter-clockwise before reading; levels: the grey levels of background
        and text, default OCR_BACKGROUND and OCR_TEXT) as (text, x, y) of each word's centre in
        image coordinates."""
        x0, y0, x1, y1 = box or (0, 0, pixels.shape[1], pixels.shape[0])
        crop = pixels[y0:y1, x0:x1]
        # Dark theme: the text is the light pixels. Black on white for tesseract, every
        # background (panels, fields, the viewport's grid: all darker) white, the text's
        # anti-aliased edges kept, then enlarged smoothly.
        background, text = levels or (OCR_BACKGROUND, OCR_TEXT)
        # The darkest channel: white text on a coloured (the highlighted) row stays text.
        level = (crop.min(axis=2) - background) / (text - background)
        gray = np.rot90(1.0 - np.clip(level, 0.0, 1.0), rotate)
        big = _enlarge(gray, OCR_SCALE)
        path = Path(self.tmp) / "ocr.png"
        self.save(np.repeat(big[:, :, None], 3, axis=2), path)
        tsv = subprocess.run(
            ["tesseract", str(path), "-", "--psm", "11", "tsv"],
            capture_output=True,
            text=True,
            timeout=60,
            check=True,
        ).stdout
        h, w = gray.shape
        words = []
        for line in tsv.splitlines()[1:]:
            fields = line.split("\t")
            if len(fields) < 12 or not fields[11].strip():
                continue
            left, top, width, height = (int(v) for v in fields[6:10])
            r = (top + height / 2) / OCR_SCALE  # row and column in the rotated crop
            c = (left + width / 2) / OCR_SCALE
            # Back to the crop before the rotation (np.rot90 by k: k counter-clockwise turns),
            # one turn at a time, each with the height of the image it undoes.
            rows = h
            for _ in range(rotate % 4):
                r, c, rows = c, rows - 1 - r, w if rows == h else h
            words.append((fields[11].strip(), x0 + c, y0 + r))
        return words

    @staticmethod
    def shows(text, label):
        """Whether the OCR `text` holds `label`, exactly or as words that read within 85% alike
        (tesseract reads Blender's small text with the odd letter swapped: rn as m)."""
        if label in text:
            return True
        words, n = text.split(), len(label.split())
        return any(
            difflib.SequenceMatcher(None, " ".join(words[i : i + n]), label).ratio() >= 0.85
            for i in range(len(words) - n + 1)
        )

    @staticmethod
    def text(words):
        return " ".join(word for word, _, _ in words)

    @staticmethod
    def find(words, word):
        return next(((x, y) for found, x, y in words if found == word), None)

    # --- scene data ---

    def keyed_scene(self):
        """An object 'Aircraft' with three Euler keys (action 'Aircraft keys'), selected and
        active alone, with an undo step for that selection."""
        for obj in bpy.context.view_layer.objects:
            obj.select_set(False)
        obj = bpy.data.objects.new("Aircraft", None)
        bpy.context.scene.collection.objects.link(obj)
        for frame, euler in zip(KEY_FRAMES, KEY_EULERS, strict=True):
            obj.rotation_euler = euler
            obj.keyframe_insert("rotation_euler", frame=frame)
        obj.animation_data.action.name = "Aircraft keys"
        obj.select_set(True)
        bpy.context.view_layer.objects.active = obj
        with self.override():
            bpy.ops.ed.undo_push(message="Select Aircraft")
        return obj

    def aircraft(self):
        return bpy.data.objects["Aircraft"]

    def rotation_keys(self):
        """(frames, interpolations) of the first rotation F-curve of the bake."""
        action = self.aircraft().animation_data.action
        # Every slot's F-curves in Blender 4.4+ (5.x has no action.fcurves), else action.fcurves.
        curves = [
            c for c in blender_helpers.action_fcurves(action) if c.data_path == "rotation_euler"
        ]
        points = curves[0].keyframe_points
        return [p.co[0] for p in points], {p.interpolation for p in points}

    def bake_error_deg(self):
        """Largest angle (degrees) between the scene's orientation and slerp between the keys,
        at every quarter frame of the keyed range."""
        from mathutils import Euler

        ok = suite.addon_module("native").load()[0]
        keys = np.array([list(Euler(e).to_quaternion()) for e in KEY_EULERS])
        times = np.arange(KEY_FRAMES[0], KEY_FRAMES[-1] + 0.01, 0.25)
        expected = ok.interpolate(np.array(KEY_FRAMES), keys, times)
        scene, obj = bpy.context.scene, self.aircraft()
        worst = 0.0
        for t, q in zip(times, expected, strict=True):
            scene.frame_set(int(math.floor(t)), subframe=float(t - math.floor(t)))
            actual = np.array(list(obj.matrix_world.to_quaternion()))
            worst = max(worst, 2.0 * math.acos(min(1.0, abs(float(actual @ q)))))
        scene.frame_set(1)
        return math.degrees(worst)

    # --- the session ---

    def steps(self):
        """A generator: each yield is the number of seconds to wait before the next step, time
        for Blender to handle the events sent and to redraw."""
        win = self.window
        self.check("window size", (win.width, win.height) == (1280, 800), (win.width, win.height))
        self.xdo("windowfocus", "--sync", self.window_id())
        cx, cy = self.viewport_center()
        self.move(cx, cy)
        self.key("Escape")  # the splash screen of a new user directory
        yield 1.0
        obj = self.keyed_scene()
        yield 0.5
        yield from self.f3_bake(cx, cy, obj)
        yield from self.redo_panel()
        yield from self.f3_finds_the_others(cx, cy)
        yield from self.sidebar(cx, cy)

    def f3_search(self, cx, cy, query, name):
        self.move(cx, cy)
        # The search field opens at the mouse, its results below: that box only.
        box = (int(cx), int(cy) - 16, int(cx) + 520, int(cy) + 112)
        before = self.screen()
        self.key("F3")
        yield from self.drawn(before, box)
        before = self.screen()
        self.type(query)
        yield from self.drawn(before, box)
        shot = self.screenshot(f"f3_{name}")
        words = self.ocr(shot, box)
        self.last_search = (shot, box, words)

    def f3_bake(self, cx, cy, obj):
        yield from self.f3_search(cx, cy, "bake rot", "bake")
        shot, box, words = self.last_search
        found = self.text(words)
        self.check("F3 'bake rot' lists Bake Rotation", self.shows(found, "Bake Rotation"), found)
        x0, y0, x1, y1 = box
        self.save(shot[y0:y1, x0:x1], self.out / "search.png")
        self.xdo("windowfocus", "--sync", self.window_id())
        self.key("Return")
        yield from self.until(lambda: len(bpy.data.actions) == 2)
        self.xdo("windowfocus", "--sync", self.window_id())
        self.move(cx + 5, cy + 5)  # an event: Blender redraws the status bar with the report
        text = ""
        for attempt in range(4):  # the report shows once Blender redraws the status bar
            yield 0.4
            shot = self.screenshot("after_bake")
            status = self.ocr(shot, (0, win_height(self) - 26, 1280, win_height(self)))
            text = self.text(status)
            if "Baked" in text:
                break
            self.xdo("windowfocus", "--sync", self.window_id())
            self.move(cx + 5 * attempt, cy)
        self.check("status bar report", "Baked the rotation of 1 object" in text, text)
        names = sorted(a.name for a in bpy.data.actions)
        self.check(
            "F3 bake wrote 'Aircraft keys (orientkit)'",
            names == ["Aircraft keys", "Aircraft keys (orientkit)"]
            and obj.animation_data.action.name == "Aircraft keys (orientkit)",
            names,
        )
        frames, modes = self.rotation_keys()
        error = self.bake_error_deg()
        self.check("F3 bake: BEZIER keys (tolerance 0.5 degree)", modes == {"BEZIER"}, modes)
        self.check("F3 bake: within 0.5 degree of slerp", error <= 0.5 + 1e-3, f"{error:.4f}")
        self.shot_after_bake = shot

    def redo_panel(self):
        area = self.area("VIEW_3D")
        hud = self.region(area, "HUD")
        self.check("redo panel shown", hud.width > 50 and hud.height > 10, (hud.width, hud.height))
        box = self.hud_box(hud)
        shot = self.screenshot("redo")
        words = self.ocr(shot, box)
        if self.find(words, "Tolerance") is None:  # collapsed: open it by its header
            x, y = self.to_image(hud, 40, hud.height // 2)
            self.click(x, y)
            yield 1.0
            before = self.screen()
            self.move(x + 60, y - 60)
            yield from self.drawn(before)
            hud = self.region(area, "HUD")
            box = self.hud_box(hud)
            shot = self.screenshot("redo")
            words = self.ocr(shot, box)
        text = self.text(words)
        self.check("redo panel: Range Keys", "Range" in text and "Keys" in text, text)
        # Start and End are greyed out (Range Keys shows the keys' frames): fainter text.
        faint = self.ocr(shot, box, levels=OCR_DISABLED)
        self.check(
            "redo panel: Start 1, End 25",
            self.field_value(faint, "Start") == "1" and self.field_value(faint, "End") == "25",
            self.text(faint),
        )
        x0, y0, x1, y1 = box
        self.save(shot[y0:y1, x0:x1], self.out / "redo.png")
        tolerance = self.find(words, "Tolerance")
        self.check("redo panel: Tolerance field found", tolerance is not None, text)
        if tolerance is None:
            return
        # The field right of the label: a click edits its text; all of it replaced by 0.
        self.click(x0 + 0.75 * (x1 - x0), tolerance[1])
        yield 0.5
        self.key("ctrl+a")
        self.type("0")
        self.key("Return")
        yield from self.until(self.keys_are("LINEAR"))
        self.check_linear_bake("redo with Tolerance 0: a LINEAR key every frame")
        self.check_one_bake("redo kept one bake")

    def hud_box(self, hud):
        x0, y1 = self.to_image(hud, 0, 0)
        x1, y0 = self.to_image(hud, hud.width, hud.height)
        return int(x0), int(max(0, y0)), int(x1), int(y1)

    @staticmethod
    def field_value(words, label):
        """The first word right of `label` on its line (the value of a property row)."""
        at = next(((x, y) for w, x, y in words if w == label), None)
        if at is None:
            return None
        right = [(x, w) for w, x, y in words if abs(y - at[1]) < 6 and x > at[0] + 5]
        return min(right)[1] if right else None

    def f3_finds_the_others(self, cx, cy):
        for query, name, label in (
            ("orthonorm", "orthonormalize", "Orthonormalize"),
            ("clean quat", "clean", "Clean Quaternions"),
            ("convert rot", "convert", "Convert Rotation Mode"),
        ):
            yield from self.f3_search(cx, cy, query, name)
            found = self.text(self.last_search[2])
            self.check(f"F3 '{query}' lists {label}", self.shows(found, label), found)
            self.key("Escape")
            yield 0.5
        # The next bake from F3 takes the scene's Tolerance (0.5 degree), not the redo's 0.
        yield from self.f3_search(cx, cy, "bake rot", "bake_again")
        self.key("Return")
        yield from self.until(self.keys_are("BEZIER"))
        frames, modes = self.rotation_keys()
        self.check(
            "the next bake does not inherit the redo's Tolerance 0",
            modes == {"BEZIER"} and len(frames) < 25,
            (len(frames), modes),
        )

    def sidebar(self, cx, cy):
        area = self.area("VIEW_3D")
        self.move(cx, cy)
        before = self.screen()
        self.key("n")
        yield from self.drawn(before)
        before = self.screen()
        self.move(cx - 20, cy)  # redraws the region once it has slid open
        yield from self.drawn(before)
        ui = self.region(area, "UI")
        self.check("sidebar open", ui.width > 100, ui.width)
        x0, y1 = self.to_image(ui, 0, 0)
        x1, y0 = self.to_image(ui, ui.width, ui.height)
        before = self.screenshot("sidebar_before")
        # The category tabs: a strip at the sidebar's right edge, their names written upwards
        # or downwards; read both ways.
        strip = (int(x1) - 28, int(y0), int(x1), int(y1))
        tab = None
        for turns in (1, 3):
            words = self.ocr(before, strip, rotate=turns)
            tab = self.find(words, "Orient")
            if tab is not None:
                break
        self.check("sidebar tab 'Orient' found", tab is not None, (self.text(words), tab))
        if tab is None:
            return
        box = (int(x0), int(y0), int(x1) - 28, int(y1))
        self.click(*tab)
        yield from self.drawn(before, box)
        after = self.screenshot("sidebar")
        changed = float(
            np.abs(
                after[box[1] : box[3], box[0] : box[2]] - before[box[1] : box[3], box[0] : box[2]]
            ).mean()
        )
        self.check("the Orient tab changes the sidebar's pixels", changed > 0.01, f"{changed:.4f}")
        words = self.ocr(after, box)
        text = self.text(words)
        for label in ("Orientkit", "Bake", "Repair", "Convert", "Method", "Range", "Tolerance"):
            self.check(f"sidebar shows '{label}'", self.shows(text, label), text)
        panel = self.panel_rows(after, box)
        self.save(panel, self.out / "sidebar.png")
        # Its Bake Rotation button bakes with the scene's settings: Tolerance 0 there.
        bpy.context.scene.orientkit.tolerance = 0.0
        yield from self.drawn(after, box)
        after = self.screenshot("sidebar_tolerance_0")
        words = self.ocr(after, box)
        button = next(
            (
                (x, y)
                for (w, x, y), nxt in zip(words, words[1:] + [("", 0, 0)], strict=True)
                if w == "Bake" and nxt[0].startswith("Rota")
            ),
            None,
        )
        self.check("sidebar 'Bake Rotation' button found", button is not None, self.text(words))
        if button is None:
            return
        # Hovered first: Blender 5.2 takes a press only on a button the pointer already made
        # active (a move and a press in one batch of events did nothing there).
        self.move(button[0] + 30, button[1])
        yield 0.5
        self.click(button[0] + 30, button[1])
        yield from self.until(self.keys_are("LINEAR"))
        self.check_linear_bake("sidebar bake used the scene's Tolerance 0")
        self.check_one_bake("still one bake after four bakes")

    @staticmethod
    def panel_rows(pixels, box):
        """The sidebar's crop down to its last row of content (the empty region below cut)."""
        x0, y0, x1, y1 = box
        crop = pixels[y0:y1, x0:x1]
        background = np.median(crop[-10:], axis=(0, 1))
        busy = np.flatnonzero(np.abs(crop - background).max(axis=(1, 2)) > 0.05)
        return crop[: (busy[-1] + 8 if len(busy) else len(crop))]


def win_height(session):
    return session.window.height


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="tests/ui/session.py")
    parser.add_argument("--dist", type=lambda p: Path(p).resolve(), required=True)
    parser.add_argument("--out", type=lambda p: Path(p).resolve(), required=True)
    parser.add_argument(
        "--fbdir",
        type=lambda p: Path(p).resolve(),
        help="Xvfb's -fbdir: screenshots are read from the X server's image of the screen",
    )
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def install(args):
    suite_run.check_isolated()
    # As a user does: the extension zip where Blender has extensions (4.2+), else the legacy zip.
    extension_zip, legacy_zip = suite_run.zip_names(args.dist)
    zip_path = extension_zip if suite_run.has_extensions() else legacy_zip
    suite.INSTALLED = suite_run.install(zip_path, args.dist)


def run_steps(session):
    """Run session.steps() from a timer, one step per tick; write the results and end Blender
    when they are done or one fails."""
    steps = session.steps()

    def tick():
        try:
            return next(steps)
        except StopIteration:
            pass
        except Exception:  # noqa: BLE001 - a failed step ends the session with its traceback
            session.check("session ran to the end", False, traceback.format_exc())
        session.write()
        os._exit(0)  # the results are written; Blender's own exit would ask to save

    bpy.app.timers.register(tick, first_interval=3.0)


def main():
    args = parse_args()
    install(args)
    run_steps(Session(args.out, args.fbdir))


# tests/ui/live_session.py imports this module for its Session and helpers.
if __name__ == "__main__":
    try:
        main()
    except Exception:  # noqa: BLE001 - no timer runs: end Blender, which would wait for the user
        traceback.print_exc()
        os._exit(1)
