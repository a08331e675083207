"""orientkit's command line: run a job over one or many .blend files, headless.

Blender 4.2+ (the add-on enabled):
    blender -b -c orientkit bake scene.blend shots/*.blend --method SQUAD --output-dir baked/
Blender 3.x (this file run as a script from the installed add-on folder):
    blender -b --python-exit-code 1 --python <scripts>/addons/orientkit/cli.py -- bake ...

Jobs: bake, orthonormalize, convert, clean. Owners are the named objects (--objects), or every
object, and the pose bones of the armatures among them. Each input is written to --output (one
input only), into --output-dir (created if missing), in place with --in-place, or by default
beside the input as <name>.orientkit.blend. An input is never overwritten unless --in-place is
given, and no two inputs write one output: such inputs fail before any file is touched.

Each file is processed by a Blender process of its own (the same Blender, run again on this
script), so a file that crashes Blender's reader fails alone and the batch goes on
(--no-isolate processes them all in this process, faster). Saving goes through a temporary file
renamed over the target, so a failed save leaves no half-written file. A JSON summary goes to
standard output (and to --json FILE); the exit status is 1 if any file failed, 2 for bad options.
"""

import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile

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
    parser.add_argument("--json", help="also write the JSON summary to this file")
    parser.add_argument(
        "--no-isolate",
        action="store_true",
        help="process every file in this Blender process instead of one process per file",
    )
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


def plan_outputs(args):
    """(input, output, error) per input file, all absolute. An output that is another input (or
    the input itself, without --in-place) or that two inputs share is an error for those inputs:
    found before any file is opened, so nothing is overwritten by surprise."""
    inputs = [os.path.realpath(path) for path in args.files]
    targets = [os.path.realpath(_output_path(args, path)) for path in inputs]
    plan = []
    for path, target in zip(inputs, targets, strict=True):
        error = None
        if not args.in_place and target in inputs:
            error = f"the output {target} is an input file (use --in-place to overwrite inputs)"
        elif targets.count(target) > 1 or inputs.count(path) > 1:
            error = f"several inputs would write the same output {target}"
        plan.append((path, target, error))
    return plan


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


def process_file(bpy, ok, actions, transaction, args, path, target):
    """One input: open, run the job, save atomically to `target`. Returns its JSON record."""
    record = {"file": path, "ok": False, "output": target}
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
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        pass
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


def _worker_command(spec_path):
    """The command that runs this script on one file in a new process of this Blender."""
    script = os.path.abspath(__file__)
    import bpy

    if bpy.app.binary_path:
        return [
            bpy.app.binary_path,
            "-b",
            "--factory-startup",
            "--python-exit-code",
            "1",
            "--python",
            script,
            "--",
            "--worker",
            spec_path,
        ]
    return [sys.executable, script, "--worker", spec_path]  # Blender as a Python module


def _isolated(args, path, target):
    """Process one file in a child process; a crash there becomes this file's error."""
    with tempfile.TemporaryDirectory(prefix="orientkit-cli-") as folder:
        spec = os.path.join(folder, "spec.json")
        record_path = os.path.join(folder, "record.json")
        with open(spec, "w", encoding="utf-8") as out:
            json.dump(
                {"args": vars(args), "file": path, "output": target, "record": record_path}, out
            )
        done = subprocess.run(
            _worker_command(spec),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            check=False,
        )
        if os.path.exists(record_path):
            with open(record_path, encoding="utf-8") as src:
                return json.load(src)
    tail = done.stderr.decode(errors="replace").strip().splitlines()[-3:]
    return {
        "file": path,
        "ok": False,
        "output": target,
        "error": f"Blender stopped while processing the file (exit status {done.returncode})"
        + (f": {' / '.join(tail)}" if tail else ""),
    }


def _load(package):
    native = importlib.import_module(package + ".native")
    actions = importlib.import_module(package + ".actions")
    transaction = importlib.import_module(package + ".transaction")
    ok, error = native.load()
    return ok, error, actions, transaction


def _worker(spec_path):
    """Child side of `_isolated`: one file, its record written to the spec's record path."""
    import bpy

    with open(spec_path, encoding="utf-8") as src:
        spec = json.load(src)
    args = argparse.Namespace(**spec["args"])
    ok, error, actions, transaction = _load(_package().__name__)
    if ok is None:
        record = {"file": spec["file"], "ok": False, "output": spec["output"], "error": error}
    else:
        record = process_file(bpy, ok, actions, transaction, args, spec["file"], spec["output"])
    with open(spec["record"], "w", encoding="utf-8") as out:
        json.dump(record, out)
    return 0 if record["ok"] else 1


def main(argv):
    """Entry point (argv without the program name); returns the exit status."""
    import bpy

    if len(argv) == 2 and argv[0] == "--worker":
        return _worker(argv[1])
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as ex:
        return int(ex.code or 0)
    if args.output and len(args.files) != 1:
        print("orientkit: --output takes exactly one input file", file=sys.stderr)
        return 2
    ok, error, actions, transaction = _load(_package().__name__)
    if ok is None:
        print(error, file=sys.stderr)
        return 1
    records = []
    for path, target, problem in plan_outputs(args):
        if problem is not None:
            records.append({"file": path, "ok": False, "output": target, "error": problem})
        elif args.no_isolate:
            records.append(process_file(bpy, ok, actions, transaction, args, path, target))
        else:
            records.append(_isolated(args, path, target))
        state = "ok" if records[-1]["ok"] else "FAILED: " + records[-1]["error"]
        print(f"orientkit: {path}: {state}", file=sys.stderr)
    failed = sum(not record["ok"] for record in records)
    summary = json.dumps({"job": args.job, "files": records, "failed": failed}, indent=2)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            out.write(summary + "\n")
    print(summary)
    return 1 if failed else 0


if __name__ == "__main__":
    # Blender 3.x: `blender -b --python .../orientkit/cli.py -- JOB FILES...`. The add-on folder's
    # parent goes on sys.path so that the package (and its relative imports) load as installed.
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    # Inside Blender the script's arguments follow "--"; as a plain Python script (Blender as a
    # module) they follow the script's name.
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    __package__ = os.path.basename(os.path.dirname(os.path.abspath(__file__)))
    sys.exit(main(argv))
