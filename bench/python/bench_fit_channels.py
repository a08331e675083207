"""Keys per rotation channel on a capture of tests/realdata: decimate against orientkit's bake.

    <bpy 5.0 python> bench/python/bench_fit_channels.py --blend IMPORT.blend --dist DIST
        --margin 0.035 --tolerance 0.1 [--out channels.json]

IMPORT.blend is the import tests/realdata/blender_export.py saves for a BVH clip (its `--out`
directory holds CLIP/import-5.0.blend); DIST holds the add-on zips (build/dist). Run with
Blender's user directories isolated, as tools/realdata.mk runs the export. On a fresh copy of the
import each: graph.decimate(mode='ERROR') at --margin (degrees) and orientkit's bake_rotation at
--tolerance (degrees, every original key released), run as the harness runs them; then the
keyframe points of every bone's rotation channels.

orientkit keys the channels of a bone at the same times; decimate places keys per channel. The
summary states how many keys decimate would write if each bone's channels were keyed at as many
times as its busiest channel: the share of keys that per-channel placement saves decimate, an
estimate of what it could save orientkit's fit on the same motion.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import bpy

ROOT = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(ROOT / "tests" / "realdata"))

import blender_export as export  # noqa: E402


def channel_keys(obj):
    """{bone name: [keyframe points of each rotation channel, in channel order]}."""
    fcurves = export.fcurves_of(obj)
    return {
        owner.name: [
            len(fc.keyframe_points)
            for _, fc in sorted(export.rotation_fcurves(owner, fcurves).items())
        ]
        for owner in export.owners_of(obj)
    }


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--blend", type=Path, required=True)
    parser.add_argument("--dist", type=Path, required=True)
    parser.add_argument("--margin", type=float, required=True)
    parser.add_argument("--tolerance", type=float, required=True)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    export.suite_run.check_isolated()
    extension_zip, _ = export.suite_run.zip_names(args.dist)
    export.suite_run.install(extension_zip, args.dist)
    runs = {
        "decimate": export.graph(
            "decimate", mode="ERROR", remove_error_margin=math.radians(args.margin)
        ),
        "orientkit": export.orientkit(
            "bake_rotation", tolerance_deg=args.tolerance, original_keys="RELEASE"
        ),
    }
    result = {"margin_deg": args.margin, "tolerance_deg": args.tolerance}
    for name, run in runs.items():
        bpy.ops.wm.open_mainfile(filepath=str(args.blend.resolve()))
        obj = next(o for o in bpy.data.objects if o.type == "ARMATURE")
        run(obj)
        if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
            bpy.ops.object.mode_set(mode="OBJECT")
        result[name] = channel_keys(obj)
    decimate = result["decimate"]
    placed = sum(sum(keys) for keys in decimate.values())
    shared = sum(len(keys) * max(keys) for keys in decimate.values() if keys)
    result["summary"] = {
        "decimate_keys": placed,
        "decimate_keys_at_shared_times": shared,
        "saved_by_per_channel_placement": 1.0 - placed / shared,
        "orientkit_keys": sum(sum(keys) for keys in result["orientkit"].values()),
    }
    for bone, keys in decimate.items():
        print(f"{bone:24s} decimate {keys}  orientkit {result['orientkit'][bone]}")
    print(json.dumps(result["summary"]))
    if args.out:
        args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:])
