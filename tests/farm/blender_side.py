"""The Blender side of the farm tests, run by Debian's Blender:

    blender -b --factory-startup --python-exit-code 1 --python blender_side.py -- setup \
        --zip build/dist/orientkit-<v>-legacy.zip --shots DIR --count N
    blender -b --factory-startup --python-exit-code 1 --python blender_side.py -- dump \
        --json OUT FILE...
    blender -b --factory-startup --python-exit-code 1 --python blender_side.py -- shots \
        --shots DIR --count N
    blender -b --factory-startup --python-exit-code 1 --python blender_side.py -- rig \
        --out FILE --bones B --frames F
    blender -b --factory-startup --python-exit-code 1 --python blender_side.py -- options \
        --json OUT

setup installs the legacy zip into the user's add-ons (bpy.ops.preferences.addon_install, as a
user installs it; BLENDER_USER_SCRIPTS says where) and prints the installed cli.py's path on a
line "cli.py: PATH" (with --extension: the extension zip into the user repository, enabled and
the preferences saved, and "cli.py: extension"); then saves N shots DIR/shot_NN.blend, each with
a quaternion object keyed in both hemispheres, an XYZ Euler object and an unkeyed one, as an
animator keys them (keyframe_insert). dump writes, per file, each object's rotation mode and its
rotation F-curves (data path, index, then (frame, value, interpolation) per key) to OUT as JSON.
shots saves the shots alone (no install). rig saves a heavy shot for tools/farm_cost.py: an
armature of B quaternion pose bones keyed at every frame 1-F (a capture's density) with a smooth
motion. options writes the installed add-on's command-line jobs and their option declarations
(addon/jobs.py) to OUT as JSON: {"operations": [...], "options": {name: {"commands", "kind",
"default", "choices"}}}.
"""

import argparse
import importlib
import json
import os
import sys

import addon_utils
import bpy
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "blender"))
from orientkit_suite import new_armature, new_object  # noqa: E402  (the Blender suite's helpers)

QUAT_FRAMES = (1, 7, 15, 24)
EULER_FRAMES = (1, 10, 24)


def script_args():
    return sys.argv[sys.argv.index("--") + 1 :]


def random_quats(rng, count):
    """Unit [w, x, y, z] quaternions, every other one negated: neighbours in opposite
    hemispheres, which per-channel interpolation would swing the long way round."""
    quats = rng.normal(size=(count, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    quats[1::2] *= -1.0
    return quats


def key(obj, prop, frames, values):
    for frame, value in zip(frames, values, strict=True):
        setattr(obj, prop, [float(v) for v in value])
        obj.keyframe_insert(prop, frame=float(frame), group="Object Transforms")


def make_shot(path, seed):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    rng = np.random.default_rng(seed)
    key(new_object("Quat", "QUATERNION"), "rotation_quaternion", QUAT_FRAMES, random_quats(rng, 4))
    # Turns of less than half a turn between keys: no keyed spin (those are bake's own tests).
    euler = rng.uniform(-0.5, 0.5, size=(len(EULER_FRAMES), 3))
    key(new_object("Euler", "XYZ"), "rotation_euler", EULER_FRAMES, euler)
    new_object("Bare", "XYZ").rotation_euler = (0.3, 0.2, 0.1)
    bpy.ops.wm.save_as_mainfile(filepath=path, copy=True)


def shots(args):
    os.makedirs(args.shots, exist_ok=True)
    for n in range(args.count):
        make_shot(os.path.join(os.path.abspath(args.shots), f"shot_{n:02d}.blend"), 100 + n)


def setup(args):
    if args.extension:
        # As a user installs an extension: into the user repository, enabled, the preferences
        # saved (what `blender -c orientkit` reads to find the command).
        result = bpy.ops.extensions.package_install_files(
            filepath=os.path.abspath(args.zip), repo="user_default", enable_on_install=True
        )
        if result != {"FINISHED"} or "bl_ext.user_default.orientkit" not in sys.modules:
            sys.exit(f"installing the extension {args.zip} returned {result}")
        bpy.ops.wm.save_userpref()
        shots(args)
        print("cli.py: extension")
        return
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
    addon_utils.modules_refresh()
    found = [m for m in addon_utils.modules() if m.__name__ == "orientkit"]
    if len(found) != 1:
        sys.exit(f"orientkit is not among the installed add-ons after installing {args.zip}")
    shots(args)
    print("cli.py:", os.path.join(os.path.dirname(found[0].__file__), "cli.py"))


def rotation_fcurves(action):
    return [fc for fc in action.fcurves if fc.data_path.startswith("rotation_")]


def dump(args):
    files = {}
    for path in args.files:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
        objects = {}
        for obj in bpy.data.objects:
            action = obj.animation_data.action if obj.animation_data else None
            curves = []
            if action is not None:
                for fc in sorted(rotation_fcurves(action), key=lambda c: c.array_index):
                    keys = [[k.co[0], k.co[1], k.interpolation] for k in fc.keyframe_points]
                    curves.append({"path": fc.data_path, "index": fc.array_index, "keys": keys})
            objects[obj.name] = {"mode": obj.rotation_mode, "fcurves": curves}
        files[path] = objects
    with open(args.json, "w", encoding="utf-8") as out:
        json.dump(files, out, indent=1)


def rig(args):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = new_armature("Rig", [f"bone_{i:03d}" for i in range(args.bones)])
    obj.animation_data_create()
    action = bpy.data.actions.new("Capture")
    obj.animation_data.action = action
    frames = np.arange(1, args.frames + 1, dtype=np.float64)
    rng = np.random.default_rng(args.bones)
    for bone in obj.pose.bones:
        bone.rotation_mode = "QUATERNION"
        # Four smooth channels (a few slow sinusoids each), normalized: a capture-like motion.
        phase, speed = rng.uniform(0, 6.3, size=(4, 3)), rng.uniform(0.01, 0.08, size=(4, 3))
        quats = np.sin(frames[:, None, None] * speed + phase).sum(axis=2) + [2.0, 0, 0, 0]
        quats /= np.linalg.norm(quats, axis=1, keepdims=True)
        path = f'pose.bones["{bone.name}"].rotation_quaternion'
        for index in range(4):
            fc = action.fcurves.new(path, index=index, action_group=bone.name)
            fc.keyframe_points.add(len(frames))
            co = np.column_stack([frames, quats[:, index]]).ravel()
            fc.keyframe_points.foreach_set("co", co.astype(np.float32))
            fc.update()
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.out), copy=True)


def options(args):
    enabled = [n for n in bpy.context.preferences.addons.keys() if n.endswith(".orientkit")]
    if enabled:  # the extension, enabled in the saved preferences
        package = enabled[0]
    else:
        addon_utils.modules_refresh()
        if addon_utils.enable("orientkit", default_set=False) is None:
            sys.exit("orientkit is not installed (run setup first)")
        package = "orientkit"
    jobs = importlib.import_module(f"{package}.jobs")
    declared = importlib.import_module(f"{package}.options")

    found = {}
    for options_class in jobs.OPTIONS:
        for field in declared.option_fields(options_class):
            decl = declared.declaration(field)
            entry = found.setdefault(field.name, {"commands": []})
            entry["commands"].append(options_class.command)
            entry["kind"] = declared.kind(field).__name__
            entry["default"] = declared.default(field)
            choices = [item[0] for item in decl.choices or ()]
            entry["choices"] = sorted(set(entry.get("choices", [])) | set(choices))
    operations = [options_class.command for options_class in jobs.OPTIONS]
    with open(args.json, "w", encoding="utf-8") as out:
        json.dump({"operations": operations, "options": found}, out, indent=1)


def main():
    parser = argparse.ArgumentParser(prog="blender_side.py")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("setup")
    p.add_argument("--zip", required=True)
    p.add_argument("--extension", action="store_true", help="the zip is the 4.2+ extension")
    p.add_argument("--shots", required=True)
    p.add_argument("--count", type=int, default=3)
    p = sub.add_parser("shots")
    p.add_argument("--shots", required=True)
    p.add_argument("--count", type=int, default=3)
    p = sub.add_parser("rig")
    p.add_argument("--out", required=True)
    p.add_argument("--bones", type=int, default=60)
    p.add_argument("--frames", type=int, default=240)
    p = sub.add_parser("options")
    p.add_argument("--json", required=True)
    p = sub.add_parser("dump")
    p.add_argument("--json", required=True)
    p.add_argument("files", nargs="+")
    args = parser.parse_args(script_args())
    commands = {"setup": setup, "shots": shots, "dump": dump, "rig": rig, "options": options}
    commands[args.command](args)


main()
