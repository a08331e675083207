"""What one farm task costs on this machine: the pieces of the OpenJD template's task command
(Blender's start, the file's load, its save, the whole task) timed from outside, per shot kind.

    python tools/farm_cost.py --blender blender --cli <scripts>/addons/orientkit/cli.py \
        --work build/farm-cost [--repeat 5]

Run by `make farm-cost` (tools/farm.mk), which installs the add-on first. Shots: `light` is
the farm tests' shot (two keyed objects, 24 frames); `rig` is an armature of 60 quaternion
bones keyed at every frame 1-240 (a capture). The last row is one task in an `openjd run`
session (what a worker adds around the task). Each command runs --repeat times; the table gives
the median wall time and the median CPU time (user + system of the process and its children,
which a busy machine inflates less). Prints a Markdown table; nothing here is a test.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SIDE = ROOT / "tests" / "farm" / "blender_side.py"
TEMPLATE = ROOT / "farm" / "openjd" / "orientkit-batch.yaml"
OPENJD = Path(sys.executable).with_name("openjd")


def timed(command):
    """(wall seconds, CPU seconds) of one run of command, which must succeed."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"failed ({done.returncode}): {command}\n{done.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def median_of(command, repeat):
    runs = [timed(command) for _ in range(repeat)]
    return statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--blender", default="blender")
    parser.add_argument("--cli", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    work = Path(args.work).resolve()
    work.mkdir(parents=True, exist_ok=True)
    blender = [args.blender, "-b", "--factory-startup", "--python-exit-code", "1"]
    side = [*blender, "--python", str(SIDE), "--"]
    shots = {"light": work / "light.blend", "rig": work / "rig.blend"}
    subprocess.run([*side, "rig", "--out", str(shots["rig"])], check=True, capture_output=True)
    light_src = work / "light-src"
    subprocess.run(
        [*side, "shots", "--shots", str(light_src), "--count", "1"], check=True, capture_output=True
    )
    os.replace(light_src / "shot_00.blend", shots["light"])
    rows = []
    start_only = median_of([*blender, "--python-expr", "pass"], args.repeat)
    rows.append(("Blender start and quit (no file)", "-", *start_only))
    for kind, path in shots.items():
        size = f"{path.stat().st_size / 1e6:.2f} MB"
        load = median_of([*blender, str(path), "--python-expr", "pass"], args.repeat)
        save_expr = (
            "import bpy; bpy.ops.wm.save_as_mainfile("
            f"filepath={str(work / 'saved.blend')!r}, copy=True, compress=False)"
        )
        save = median_of([*blender, str(path), "--python-expr", save_expr], args.repeat)
        rows.append((f"{kind}: start, load", size, *load))
        rows.append((f"{kind}: start, load, save", size, *save))
        for label, options in (("default bake", []), ("bake --tolerance 0", ["--tolerance", "0"])):
            task = [*blender, "--python", args.cli, "--", "bake", str(path)]
            task += ["--output-dir", str(work / "out"), "--json", str(work / "out" / "r.json")]
            task += ["--no-isolate", *options]
            rows.append((f"{kind}: the task, {label}", size, *median_of(task, args.repeat)))
    params = {
        "Files": [str(shots["light"])],
        "OutputDir": str(work / "out"),
        "CliScript": args.cli,
        "BlenderExecutable": args.blender,
    }
    session = [str(OPENJD), "run", str(TEMPLATE), "--step", "Process", "-p", json.dumps(params)]
    rows.append(("light: `openjd run` of its one task", "-", *median_of(session, args.repeat)))
    print(f"load average before: {os.getloadavg()[0]:.2f}; {args.repeat} runs each, medians\n")
    print("| command | file | wall s | CPU s |")
    print("|---|---|---|---|")
    for label, size, wall, cpu in rows:
        print(f"| {label} | {size} | {wall:.2f} | {cpu:.2f} |")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
