"""orientkit's command line: run a job over one or many .blend files, headless.

Blender 4.2+ (the add-on enabled):
    blender -b -c orientkit bake scene.blend shots/*.blend --method SQUAD --output-dir baked/
Blender 3.x (this file run as a script from the installed add-on folder):
    blender -b --python <scripts>/addons/orientkit/cli.py -- bake scene.blend --in-place

Jobs: bake, orthonormalize, convert, clean. Owners are the named objects (--objects), or every
object, and the pose bones of the armatures among them. Each input is written to --output (one
input only), into --output-dir, in place with --in-place, or by default beside the input as
<name>.orientkit.blend; an input is never overwritten unless --in-place is given. Saving goes
through a temporary file renamed over the target, so a failed save leaves no half-written file.
A JSON summary goes to standard output; the exit status is 1 if any file failed.
"""

import argparse
import importlib
import json
import os
import sys

JOBS = ("bake", "orthonormalize", "convert", "clean")


def build_parser():
    parser = argparse.ArgumentParser(prog="orientkit", description=__doc__.split("\n")[0])
    parser.add_argument("job", choices=JOBS)
    parser.add_argument("files", nargs="+", help=".blend files")
    parser.add_argument("--objects", help="comma-separated object names (default: all)")
    parser.add_argument(
        "--method",
        help="bake: SLERP (default), SQUAD, NLERP, EULER, "
        "AXIS_ANGLE, EXPMAP; orthonormalize: NEAREST (default), CROSS",
    )
    parser.add_argument("--step", type=int, default=1, help="bake: frames between samples")
    parser.add_argument("--frame-start", type=int)
    parser.add_argument("--frame-end", type=int)
    parser.add_argument(
        "--no-keep-original",
        action="store_true",
        help="bake: replace the rotation keys in place instead of a new action",
    )
    parser.add_argument("--no-keep-spins", action="store_true")
    parser.add_argument(
        "--tolerance",
        type=float,
        default=0.0,
        help="bake/convert: largest error in degrees; the fewest BEZIER keys "
        "within it (0: dense LINEAR keys)",
    )
    parser.add_argument("--mode", default="QUATERNION", help="convert: target rotation mode")
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--output", help="output .blend (one input file only)")
    out.add_argument("--output-dir", help="folder for the output files")
    out.add_argument("--in-place", action="store_true", help="overwrite each input file")
    return parser


def _package():
    """The add-on package (orientkit, or bl_ext.<repo>.orientkit)."""
    return (
        importlib.import_module(__package__)
        if __package__
        else importlib.import_module("orientkit")
    )


def _owners(bpy, names):
    if names is None:
        objects = list(bpy.data.objects)
    else:
        objects = []
        for name in names:
            obj = bpy.data.objects.get(name)
            if obj is None:
                raise LookupError(f"no object named {name!r}")
            objects.append(obj)
    owners = []
    for obj in objects:
        owners.append(obj)
        if obj.type == "ARMATURE" and obj.pose is not None:
            owners.extend(obj.pose.bones)
    return owners


def _output_path(args, path):
    if args.in_place:
        return path
    if args.output:
        return os.path.abspath(args.output)
    stem = os.path.splitext(os.path.basename(path))[0]
    folder = os.path.abspath(args.output_dir) if args.output_dir else os.path.dirname(path)
    return os.path.join(folder, f"{stem}.orientkit.blend")


def _run_job(ok, actions, args, owners):
    """Plan (may raise ValueError, nothing written), then write; returns the Summary."""
    if args.job == "bake":
        plans, summary = actions.plan_bake(
            ok,
            owners,
            (args.method or "SLERP").upper(),
            args.step,
            args.frame_start,
            args.frame_end,
            not args.no_keep_spins,
            tolerance=args.tolerance,
        )
        return actions.write_plans(plans, summary, not args.no_keep_original)
    if args.job == "orthonormalize":
        method = (args.method or "NEAREST").upper()
        pairs, summary = actions.orthonormalize_owners(ok, owners, method)
        return actions.write_matrices(pairs, summary)
    if args.job == "convert":
        plans, summary = actions.plan_convert_rotation_mode(
            ok, owners, args.mode.upper(), tolerance=args.tolerance
        )
        return actions.write_conversions(plans, args.mode.upper(), summary)
    plans, summary = actions.plan_clean_quaternions(ok, owners)
    return actions.write_plans(plans, summary, keep_original=False)


def process_file(bpy, ok, actions, transaction, args, path):
    """One input: open, run the job, save atomically. Returns its JSON record."""
    path = os.path.abspath(path)
    record = {"file": path, "ok": False}
    target = _output_path(args, path)
    record["output"] = target
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as ex:
        record["error"] = f"cannot open: {str(ex).strip()}"
        return record
    try:
        names = args.objects.split(",") if args.objects else None
        owners = _owners(bpy, names)
        in_place = not (args.job == "bake" and not args.no_keep_original)
        with transaction.Transaction(owners, in_place):
            summary = _run_job(ok, actions, args, owners)
    except (LookupError, ValueError) as ex:
        record["error"] = str(ex)
        return record
    except Exception as ex:  # noqa: BLE001 - rolled back; the file is not saved
        record["error"] = f"writing failed ({ex}); the file was not saved"
        return record
    record["summary"] = summary.as_dict()
    folder = os.path.dirname(target)
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        record["error"] = f"cannot write to {folder}"
        return record
    temporary = os.path.join(folder, f".{os.path.basename(target)}.{os.getpid()}.tmp.blend")
    try:
        bpy.ops.wm.save_as_mainfile(filepath=temporary, copy=True, compress=False)
        os.replace(temporary, target)
    except (RuntimeError, OSError) as ex:
        if os.path.exists(temporary):
            os.remove(temporary)
        record["error"] = f"cannot save: {str(ex).strip()}"
        return record
    record["ok"] = True
    return record


def main(argv):
    """Entry point (argv without the program name); returns the exit status."""
    import bpy

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as ex:
        return int(ex.code or 0)
    if args.output and len(args.files) != 1:
        print("orientkit: --output takes exactly one input file", file=sys.stderr)
        return 2
    package = _package()
    native = importlib.import_module(package.__name__ + ".native")
    actions = importlib.import_module(package.__name__ + ".actions")
    transaction = importlib.import_module(package.__name__ + ".transaction")
    ok, error = native.load()
    if ok is None:
        print(error, file=sys.stderr)
        return 1
    records = [process_file(bpy, ok, actions, transaction, args, path) for path in args.files]
    failed = sum(not record["ok"] for record in records)
    print(json.dumps({"job": args.job, "files": records, "failed": failed}, indent=2))
    return 1 if failed else 0


if __name__ == "__main__":
    # Blender 3.x: `blender -b --python .../orientkit/cli.py -- JOB FILES...`. The add-on folder's
    # parent goes on sys.path so that the package (and its relative imports) load as installed.
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    __package__ = os.path.basename(os.path.dirname(os.path.abspath(__file__)))
    sys.exit(main(argv))
