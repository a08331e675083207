"""Where the command line writes (see cli.py's docstring): each input's output .blend and, with
--json-dir, each input's own JSON summary. Every output is checked before any file is opened.
"""

import json
import os


def output_path(args, path):
    """Where the input `path` is written (see the command line's docstring)."""
    if args.in_place:
        return path
    if args.output:
        return os.path.abspath(args.output)
    stem = os.path.splitext(os.path.basename(path))[0]
    folder = os.path.abspath(args.output_dir) if args.output_dir else os.path.dirname(path)
    return os.path.join(folder, f"{stem}.orientkit.blend")


def unwritable(target):
    """Why `target` cannot be saved (its folder, or the nearest existing folder above one to be
    created, is not a writable folder), or None."""
    folder = os.path.dirname(target)
    existing = folder
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    # access(2) also refuses writes to a read-only mount and to an immutable folder, for root.
    if not os.path.isdir(existing) or not os.access(existing, os.W_OK | os.X_OK):
        return f"cannot write to {folder}"
    return None


def plan_outputs(args):
    """(input, output, error, retry) per input file, paths absolute. An output that is another
    input (or the input itself, without --in-place), that two inputs share, or whose folder
    cannot be written is an error for those inputs: found before any file is opened, so nothing
    is overwritten by surprise and no bake runs for an output that cannot be saved. Only the
    folder may be writable when the file runs again (retry True); the others are options."""
    inputs = [os.path.realpath(path) for path in args.files]
    targets = [os.path.realpath(output_path(args, path)) for path in inputs]
    plan = []
    for path, target in zip(inputs, targets, strict=True):
        error, retry = None, False
        if not args.in_place and target in inputs:
            error = f"the output {target} is an input file (use --in-place to overwrite inputs)"
        elif targets.count(target) > 1 or inputs.count(path) > 1:
            error = f"several inputs would write the same output {target}"
        else:
            error = unwritable(target)
            retry = error is not None
        plan.append((path, target, error, retry))
    return plan


def file_json(args, path):
    """Where --json-dir puts the summary of the input `path` (its real path, which also names
    its output) alone, or None without it."""
    if not args.json_dir:
        return None
    stem = os.path.splitext(os.path.basename(path))[0]
    return os.path.join(os.path.abspath(args.json_dir), f"{stem}.orientkit.json")


def write_file_json(args, path, record):
    """With --json-dir, the summary of one file (`record` alone), written through a temporary
    file renamed over it: a reader finds the whole summary or none."""
    target = file_json(args, path)
    if target is None:
        return
    os.makedirs(os.path.dirname(target), exist_ok=True)
    summary = {"job": args.job, "files": [record], "failed": int(not record["ok"])}
    temporary = f"{target}.{os.getpid()}.tmp"
    with open(temporary, "w", encoding="utf-8") as out:
        out.write(json.dumps(summary, indent=2) + "\n")
    os.replace(temporary, target)
