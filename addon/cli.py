"""orientkit's command line: run a job over one or many .blend files, headless.

Blender 4.2+ (the add-on enabled):
    blender -b -c orientkit bake scene.blend shots/*.blend --method SQUAD --output-dir baked/
Blender 3.x (this file run as a script from the installed add-on folder):
    blender -b --python-exit-code 1 --python <scripts>/addons/orientkit/cli.py -- bake ...
Any Blender, standard output holding only the JSON summary (this file run by a Python without
bpy, which runs Blender itself; --blender or $ORIENTKIT_BLENDER names it, default `blender`):
    python3 <scripts>/addons/orientkit/cli.py [--blender PATH] bake ... | python3 -m json.tool

Jobs: bake, orthonormalize, convert, clean. Owners are the named objects (--objects), or every
object, and the pose bones of the armatures among them (--bones: `all`, the default, or
comma-separated names; a name no armature has is an error). Keyframe jobs (bake, convert, clean)
take only the pose bones with rotation keys, and an armature object itself only when it has
object rotation keys; orthonormalize takes every pose bone and the armature object.

Each input is written to --output (one input only), into --output-dir (created if missing), in
place with --in-place, or by default beside the input as <name>.orientkit.blend. An input is
never overwritten unless --in-place is given, no two inputs write one output, and an output in a
folder that cannot be written fails: such inputs fail before any file is opened.

Each file is processed by a Blender process of its own (the same Blender, run again on this
script), so a file that crashes Blender's reader fails alone and the batch goes on
(--no-isolate processes them all in this process, faster). Saving goes through a temporary file
renamed over the target, so a failed save leaves no half-written file. The JSON summary is the
last thing on standard output (and goes to --json FILE, in a folder created if missing; the
file is removed first, so a run that stops early leaves none rather than an earlier one): while
the files are processed, everything Blender prints goes to standard error. Blender itself may
print lines on standard output before any script runs (3.x its version line; 5.x a colour
management line when $OCIO is set): the summary is what follows them, from its first line `{`
on. The launcher above (its standard output) and --json FILE give the summary alone.
With --json-dir DIR, each file's own summary (the same format, that file's record alone) is
written to DIR/<name>.orientkit.json as soon as the file is done (each removed when the run
starts): a render farm's task over several files keeps every finished file's result even when a
later file stops Blender.

Exit status, which a render farm reads to decide whether to run a task again:
    0  every file written.
    1  a file failed where running again may succeed (retry): Blender stopped while processing
       it (a crash or a kill look alike from outside), its output could not be saved or its
       folder written, the native module did not load, the launcher found no such Blender.
       Any status other than 0, 2 and 3 (a Blender that crashed before the summary) means the
       same.
    2  bad options (usage): do not retry, the same command fails the same way.
    3  every failed file failed for its input (do not retry): it cannot be opened as a .blend
       file, it has no object or bone the options name, or its data or the options are invalid
       for the job; the same file fails the same way.
Each failed record in the summary says which with "retry": true or false.
"""

import argparse
import contextlib
import ctypes
import importlib
import importlib.util
import json
import os
import subprocess
import sys
import tempfile


def build_parser(job_classes=None):
    """The command line of the jobs' options classes `job_classes` (default: jobs.OPTIONS): the
    owners and outputs, then one flag per job option (options.add_flags: `--frame-start` for
    frame_start; booleans also as `--no-...`)."""
    job_classes = job_classes or _module("jobs").OPTIONS
    parser = argparse.ArgumentParser(prog="orientkit", description=__doc__.split("\n")[0])
    parser.add_argument("job", choices=[options.command for options in job_classes])
    parser.add_argument("files", nargs="+", help=".blend files")
    parser.add_argument("--objects", help="comma-separated object names (default: all)")
    parser.add_argument(
        "--bones",
        default="all",
        help="the pose bones of the armatures among the objects: all (default; keyframe jobs "
        "take the bones with rotation keys) or comma-separated bone names",
    )
    _module("options").add_flags(parser, job_classes, checked_by_job=_CHECKED_BY_JOB)
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--output", help="output .blend (one input file only)")
    out.add_argument("--output-dir", help="folder for the output files")
    out.add_argument("--in-place", action="store_true", help="overwrite each input file")
    parser.add_argument("--json", help="also write the JSON summary to this file")
    parser.add_argument(
        "--json-dir",
        help="also write each file's own JSON summary (of that file alone) to "
        "JSON_DIR/<name>.orientkit.json as soon as the file is done",
    )
    # The launcher's copy of the summary (see `launch`), beside any --json of the user.
    parser.add_argument("--launcher-json", help=argparse.SUPPRESS)
    parser.add_argument(
        "--no-isolate",
        action="store_true",
        help="process every file in this Blender process instead of one process per file",
    )
    return parser


# Options whose values the job checks (an invalid one fails each file with status 3), not the
# flag: their valid values depend on the job.
_CHECKED_BY_JOB = ("method", "mode")


def job_options(jobs, args):
    """The job's options (a jobs dataclass) from the parsed arguments; ValueError if invalid."""
    return _module("options").from_flags(jobs.BY_COMMAND[args.job], vars(args))


def _owners(bpy, keys, args):
    """The job's owners in the open file (see the module docstring); LookupError names an
    object or bone that is not there."""
    if not args.objects:
        objects = list(bpy.data.objects)
    else:
        objects = []
        for name in args.objects.split(","):
            obj = bpy.data.objects.get(name)
            if obj is None:
                raise LookupError(f"no object named {name!r}")
            objects.append(obj)
    keyframes = args.job != "orthonormalize"
    rigs = [obj for obj in objects if obj.type == "ARMATURE" and obj.pose is not None]
    names = None if args.bones.lower() == "all" else args.bones.split(",")
    if names is not None:
        known = {bone.name for rig in rigs for bone in rig.pose.bones}
        missing = [name for name in names if name not in known]
        if missing:
            where = ", ".join(rig.name for rig in rigs) or "no armature among the objects"
            raise LookupError(f"no pose bone named {missing[0]!r} (armatures: {where})")
    owners = []
    for obj in objects:
        if obj.type != "ARMATURE" or obj.pose is None:
            owners.append(obj)
            continue
        if not keyframes or keys.has_rotation_keys(obj):
            owners.append(obj)
        for bone in obj.pose.bones:
            if names is None:
                if not keyframes or keys.has_rotation_keys(bone):
                    owners.append(bone)
            elif bone.name in names:
                owners.append(bone)
    return owners


def process_file(bpy, args, path, target):
    """One input: open, plan and write the job (jobs), save atomically to `target`. Returns its
    JSON record. The native module is loaded already (`_load_error`)."""
    record = {"file": path, "ok": False, "output": target}
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
    except RuntimeError as ex:
        record["error"] = f"cannot open: {str(ex).strip()}"
        record["retry"] = False
        return record
    try:
        options = job_options(_module("jobs"), args)
        owners = _owners(bpy, _module("keys"), args)
        owner_state = getattr(options, "writes_owners", True)
        with _module("transaction").Transaction(owners, options.in_place, owner_state):
            summary = options.plan(owners).write()
        _module("rebake").remove_replaced_bakes(summary)
    except (LookupError, ValueError) as ex:
        record["error"] = str(ex)
        record["retry"] = False
        return record
    except Exception as ex:  # noqa: BLE001 - rolled back; the file is not saved
        record["error"] = f"writing failed ({ex}); the file was not saved"
        record["retry"] = True
        return record
    record["summary"] = summary.as_dict()
    folder = os.path.dirname(target)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        pass
    if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
        record["error"] = f"cannot write to {folder}"
        record["retry"] = True
        return record
    temporary = os.path.join(folder, f".{os.path.basename(target)}.{os.getpid()}.tmp.blend")
    try:
        bpy.ops.wm.save_as_mainfile(filepath=temporary, copy=True, compress=False)
        os.replace(temporary, target)
    except (RuntimeError, OSError) as ex:
        if os.path.exists(temporary):
            os.remove(temporary)
        record["error"] = f"cannot save: {str(ex).strip()}"
        record["retry"] = True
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
        "retry": True,
    }


def _module(name):
    """One of the add-on's modules, by name ("jobs"), in its package (orientkit, or
    bl_ext.<repo>.orientkit): this file also runs as a script, named `orientkit` then."""
    return importlib.import_module(f"{__package__ or 'orientkit'}.{name}")


def _load_error():
    """None once the native module is loaded, else the message saying why it is not."""
    return _module("native").load()[1]


def _worker(spec_path):
    """Child side of `_isolated`: one file, its record written to the spec's record path."""
    import bpy

    with open(spec_path, encoding="utf-8") as src:
        spec = json.load(src)
    args = argparse.Namespace(**spec["args"])
    error = _load_error()
    if error is not None:
        record = {
            "file": spec["file"],
            "ok": False,
            "output": spec["output"],
            "error": error,
            "retry": True,
        }
    else:
        record = process_file(bpy, args, spec["file"], spec["output"])
    with open(spec["record"], "w", encoding="utf-8") as out:
        json.dump(record, out)
    return 0 if record["ok"] else 1


def main(argv):
    """Entry point (argv without the program name); returns the exit status."""
    import bpy

    if len(argv) == 2 and argv[0] == "--worker":
        return _worker(argv[1])
    outputs = _module("outputs")
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as ex:
        return int(ex.code or 0)
    for path in [args.json] + [outputs.file_json(args, os.path.realpath(p)) for p in args.files]:
        if path:
            with contextlib.suppress(FileNotFoundError):
                os.remove(path)
    if args.output and len(args.files) != 1:
        print("orientkit: --output takes exactly one input file", file=sys.stderr)
        return 2
    error = _load_error()
    if error is not None:
        print(error, file=sys.stderr)
        return 1
    records = []
    with _stdout_to_stderr() as stdout:
        for path, target, problem, retry in outputs.plan_outputs(args):
            if problem is not None:
                records.append(
                    {"file": path, "ok": False, "output": target, "error": problem, "retry": retry}
                )
            elif args.no_isolate:
                records.append(process_file(bpy, args, path, target))
            else:
                records.append(_isolated(args, path, target))
            outputs.write_file_json(args, path, records[-1])
            state = "ok" if records[-1]["ok"] else "FAILED: " + records[-1]["error"]
            print(f"orientkit: {path}: {state}", file=sys.stderr)
        failed = sum(not record["ok"] for record in records)
        summary = json.dumps({"job": args.job, "files": records, "failed": failed}, indent=2)
        for path in (args.json, args.launcher_json):
            if path:
                os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
                with open(path, "w", encoding="utf-8") as out:
                    out.write(summary + "\n")
        os.write(stdout, (summary + "\n").encode())
    return exit_status(records)


def exit_status(records):
    """The exit status of a run with these records (see the module docstring): 0, 1 (retry) if
    any failed file may succeed when run again, else 3 (do not retry)."""
    failures = [record for record in records if not record["ok"]]
    if not failures:
        return 0
    return 1 if any(record.get("retry", True) for record in failures) else 3


def _c_runtime():
    """The C library whose stdio buffers hold Blender's own printf output, or None.

    POSIX: the process's C library, the handle of `dlopen(NULL)` (`ctypes.CDLL(None)`).
    Windows has no such handle (`ctypes.CDLL(None)` raises TypeError there): Blender and CPython
    are both built with MSVC against the one shared Universal CRT, ucrtbase.dll, so its
    `fflush(NULL)` flushes Blender's streams too. (msvcrt.dll is another, older CRT with
    buffers of its own that Blender never fills: flushing it would flush nothing of Blender's.)
    None where the library cannot be loaded: then only Python's own buffers are flushed."""
    try:
        library = ctypes.CDLL("ucrtbase" if sys.platform == "win32" else None)
        library.fflush.argtypes = [ctypes.c_void_p]
        return library
    except (OSError, AttributeError):
        return None


_LIBC = _c_runtime()


def _flush_all():
    """Write out whatever Python and the C runtime (_LIBC) hold in their buffers for standard
    output and error, so that nothing printed before a redirection lands after it."""
    sys.stdout.flush()
    sys.stderr.flush()
    if _LIBC is not None:
        _LIBC.fflush(None)  # Blender's own printf output


@contextlib.contextmanager
def _stdout_to_stderr():
    """Inside, whatever Python or Blender print to standard output goes to standard error;
    yields a file descriptor of the real standard output, for the JSON summary alone."""
    _flush_all()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield saved
    finally:
        _flush_all()
        os.dup2(saved, 1)
        os.close(saved)


def launch(argv):
    """Without bpy: run this script in Blender on `argv` and print only the JSON summary on
    standard output (Blender's own output goes to standard error); returns Blender's exit
    status. Blender: `--blender PATH` first in argv, else $ORIENTKIT_BLENDER, else `blender`."""
    blender = os.environ.get("ORIENTKIT_BLENDER", "blender")
    if len(argv) >= 2 and argv[0] == "--blender":
        blender, argv = argv[1], argv[2:]
    with tempfile.TemporaryDirectory(prefix="orientkit-cli-") as folder:
        summary_path = os.path.join(folder, "summary.json")
        command = [blender, "-b", "--factory-startup", "--python-exit-code", "1"]
        command += ["--python", os.path.abspath(__file__), "--", *argv]
        command += ["--launcher-json", summary_path]
        sys.stdout.flush()
        try:
            done = subprocess.run(command, stdout=sys.stderr.fileno(), check=False)
        except OSError as ex:
            # This worker has no such Blender; another may: retry.
            print(f"orientkit: cannot run Blender ({blender}): {ex}", file=sys.stderr)
            return 1
        if os.path.exists(summary_path):
            with open(summary_path, encoding="utf-8") as src:
                sys.stdout.write(src.read())
        return done.returncode


if __name__ == "__main__":
    # Blender 3.x: `blender -b --python .../orientkit/cli.py -- JOB FILES...`. The add-on folder's
    # parent goes on sys.path so that the package (and its relative imports) load as installed.
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    # Inside Blender the script's arguments follow "--"; as a plain Python script (Blender as a
    # module) they follow the script's name.
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:]
    if importlib.util.find_spec("bpy") is None:
        sys.exit(launch(argv))
    __package__ = os.path.basename(os.path.dirname(os.path.abspath(__file__)))
    sys.exit(main(argv))
