"""The real-capture workflow in Blender with the native module built under AddressSanitizer.

    LD_PRELOAD=<libasan.so> ASAN_OPTIONS=... <bpy venv>/bin/python tests/realdata/asan_workflow.py \
        --cache DIR --addon-dir DIR --out DIR

--addon-dir holds the legacy zip unpacked (orientkit/) with its compiled module replaced by the
ASan build of the same sources for the same Python (tools/reliability.mk, test-sanitize-blender);
the folder goes on sys.path and the add-on is enabled as `orientkit`.
On test2 (the largest clip) it runs ROUNDS rounds of what an animator does with a capture:
reopen the file, bake with the defaults, reopen and bake again, bake on the baked keys, Blender's
graph.decimate, bake the decimated keys, convert them to quaternions, re-enable the add-on, with
the garbage collector run between them. Background Blender keeps no undo stack (ed.undo's poll
fails there); reopening the file frees and rebuilds every datablock, as a global undo step does.
halt_on_error ends the process at the first ASan report (a use of freed memory, an overflow; leaks
are not counted: Blender itself is not instrumented). Every round must write exactly the keys of
the first round, compared value by value, and a reopened file must hold the imported keys: memory
read after it was freed or before it was written would show there too.
"""

import argparse
import gc
import importlib
import sys
from pathlib import Path

import bpy
import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import blender_export as export  # noqa: E402  (bpy's helpers of the real-capture suite)
import clips  # noqa: E402

ROUNDS = 3
CLIP = "test2"


def keys(obj):
    """Every rotation key of the clip as one float32 array (frame, value) in F-curve order."""
    parts = []
    for owner in export.owners_of(obj):
        for fc in export.rotation_fcurves(owner, export.fcurves_of(obj)).values():
            co = np.empty(2 * len(fc.keyframe_points), dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            parts.append(co)
    return np.concatenate(parts)


def same(name, got, want):
    if got.shape != want.shape or not np.array_equal(got, want):
        size = f"{got.size} values, {want.size} expected"
        raise AssertionError(f"{name}: keys differ ({size})")


def bake(obj):
    export.select_owners(obj)
    result = bpy.ops.orientkit.bake_rotation()
    if result != {"FINISHED"}:
        raise AssertionError(f"bake_rotation returned {result}")
    bpy.ops.object.mode_set(mode="OBJECT")
    return keys(bpy.data.objects[obj.name])


def one_round(blend, object_name, first):
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    obj = bpy.data.objects[object_name]
    imported = keys(obj)
    found = {"baked": bake(obj)}
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    found["reopened"] = keys(bpy.data.objects[object_name])
    found["baked_again"] = bake(bpy.data.objects[object_name])
    found["rebaked"] = bake(bpy.data.objects[object_name])
    gc.collect()
    obj = bpy.data.objects[object_name]
    export.graph("decimate", mode="ERROR", remove_error_margin=np.radians(1.0))(obj)
    found["decimated_baked"] = bake(bpy.data.objects[object_name])
    obj = bpy.data.objects[object_name]
    export.select_owners(obj)
    result = bpy.ops.orientkit.convert_rotation_mode(mode="QUATERNION", tolerance=np.radians(0.1))
    if result != {"FINISHED"}:
        raise AssertionError(f"convert_rotation_mode returned {result}")
    bpy.ops.object.mode_set(mode="OBJECT")
    found["converted"] = keys(obj)
    if first is None:
        same("reopened", found["reopened"], imported)
        same("baked_again", found["baked_again"], found["baked"])
        return {"imported": imported, **found}
    same("imported", imported, first["imported"])
    for name, value in found.items():
        same(name, value, first[name])
    return first


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--addon-dir", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    import addon_utils  # importable once bpy is

    export.suite_run.check_isolated()
    sys.path.insert(0, str(args.addon_dir.resolve()))
    package = "orientkit"
    addon_utils.enable(package, default_set=True, handle_error=export.suite_run._raise)
    native, error = importlib.import_module(f"{package}.native").load()
    if error:
        raise SystemExit(error)
    found = Path(native._core.__file__).resolve()
    if not found.is_relative_to(args.addon_dir.resolve()):
        raise SystemExit(f"asan_workflow.py: the native module came from {found}")
    print(f"asan_workflow.py: Blender {bpy.app.version_string}, {found}", flush=True)
    clip = clips.BY_NAME[CLIP]
    args.out.mkdir(parents=True, exist_ok=True)
    blend = args.out / "import.blend"
    object_name = export.import_clip(clip, args.cache / "files" / clips.local_name(clip), blend)
    first = None
    for n in range(ROUNDS):
        first = one_round(blend, object_name, first)
        addon_utils.disable(package)
        gc.collect()
        addon_utils.enable(package, default_set=True)
        sizes = ", ".join(f"{k} {v.size // 2}" for k, v in first.items())
        print(f"round {n + 1}/{ROUNDS}: keys {sizes}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]))
