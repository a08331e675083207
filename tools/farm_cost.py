"""What one farm task costs on this machine: the pieces of the OpenJD template's task command
(Blender's start, the file's load, its save, the whole task) timed from outside, per shot kind.

    python tools/farm_cost.py --blender blender --cli <scripts>/addons/orientkit/cli.py \
        --work build/farm-cost [--repeat 5]

Run by `make farm-cost` (tools/farm.mk), which installs the add-on first. Shots: `light` is
the farm tests' shot (two keyed objects, 24 frames); `rig` is an armature of 60 quaternion
bones keyed at every frame 1-240 (a capture). The last row is one task in an `openjd run`
session (what a worker adds around the task). Each command runs --repeat times; the table gives
the median wall time and the median CPU time (user + system of the process and its children,
which a busy machine inflates less). A second table times the pieces inside one Blender
process (perf_counter around the load, the save and the CLI's own run), below the noise of
Blender's start. Prints Markdown tables; nothing here is a test.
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


# Inside Blender: the load, the save and the CLI's run on the same file, timed in the process.
INNER = """
import importlib, json, os, sys, time
import bpy
cli_script, path, out, saved, *options = sys.argv[sys.argv.index("--") + 1 :]
t0 = time.perf_counter()
bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
t1 = time.perf_counter()
bpy.ops.wm.save_as_mainfile(filepath=saved, copy=True, compress=False)
t2 = time.perf_counter()
sys.path.insert(0, os.path.dirname(os.path.dirname(cli_script)))
cli = importlib.import_module(os.path.basename(os.path.dirname(cli_script)) + ".cli")
status = cli.main(["bake", path, "--output-dir", out, "--no-isolate", *options])
t3 = time.perf_counter()
print("INNER " + json.dumps({"load": t1 - t0, "save": t2 - t1, "cli": t3 - t2, "status": status}))
"""


def inner(blender, script, cli, path, work, options, repeat):
    """Medians of the in-process times: load, save, and the CLI's bake (its run less one load
    and one save: the CLI loads and saves the file once too)."""
    runs = []
    for _ in range(repeat):
        command = [*blender, "--python", str(script), "--", cli, str(path), str(work / "out")]
        command += [str(work / "saved.blend"), *options]
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        line = [x for x in done.stdout.splitlines() if x.startswith("INNER ")][-1]
        runs.append(json.loads(line[len("INNER ") :]))
    assert all(r["status"] == 0 for r in runs), runs
    load = statistics.median(r["load"] for r in runs)
    save = statistics.median(r["save"] for r in runs)
    bake = statistics.median(r["cli"] - r["load"] - r["save"] for r in runs)
    return load, save, bake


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
    script = work / "inner.py"
    script.write_text(INNER)
    pieces = []
    for kind, path in shots.items():
        for label, options in (("default bake", []), ("--tolerance 0", ["--tolerance", "0"])):
            load, save, bake = inner(blender, script, args.cli, path, work, options, args.repeat)
            pieces.append((f"{kind}, {label}", load, save, bake))
    print(f"load average before: {os.getloadavg()[0]:.2f}; {args.repeat} runs each, medians\n")
    print("| command | file | wall s | CPU s |")
    print("|---|---|---|---|")
    for label, size, wall, cpu in rows:
        print(f"| {label} | {size} | {wall:.2f} | {cpu:.2f} |")
    print("\nInside the Blender process (perf_counter), medians:\n")
    print("| shot, job | load s | save s | bake s (the CLI's run less a load and a save) |")
    print("|---|---|---|---|")
    for label, load, save, bake in pieces:
        print(f"| {label} | {load:.3f} | {save:.3f} | {bake:.3f} |")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
