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
Blender's start. A third table is the cost per shot of a task of k shots (--chunks, default
1,4,16: the template's ChunkSize), for each shot kind: 16 copies of the shot (names of their
own) as 16/k tasks of the template's command line, one Blender over k files each; per shot is
the task's wall and CPU time divided by k, the median over every task of --repeat rounds, the
chunk sizes alternated within each round so that they share the machine's load. --only-chunks
prints that table alone. Prints Markdown tables; nothing here is a test.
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


SHOTS_PER_ROUND = 16


def chunk_costs(blender, cli, shots, work, sizes, repeat):
    """{(kind, k): (median wall s per shot, median CPU s per shot)}: see the module docstring."""
    copies = {}
    for kind, path in shots.items():
        folder = work / f"copies-{kind}"
        folder.mkdir(exist_ok=True)
        copies[kind] = []
        for n in range(SHOTS_PER_ROUND):
            copy = folder / f"{kind}_{n:02d}.blend"
            copy.write_bytes(path.read_bytes())
            copies[kind].append(str(copy))
    found = {(kind, k): [] for kind in shots for k in sizes}
    for _ in range(repeat):
        for kind, files in copies.items():
            for k in sizes:
                out = work / f"chunks-{kind}-{k}"
                for start in range(0, len(files), k):
                    chunk = files[start : start + k]
                    task = [*blender, "--python", cli, "--", "bake", *chunk]
                    task += ["--output-dir", str(out), "--json-dir", str(out), "--no-isolate"]
                    wall, cpu = timed(task)
                    found[kind, k].append((wall / len(chunk), cpu / len(chunk)))
    return {
        key: (statistics.median(r[0] for r in runs), statistics.median(r[1] for r in runs))
        for key, runs in found.items()
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--blender", default="blender")
    parser.add_argument("--cli", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--chunks", default="1,4,16", help="the chunk sizes k, comma-separated")
    parser.add_argument("--only-chunks", action="store_true", help="the chunk table alone")
    args = parser.parse_args()
    sizes = [int(k) for k in args.chunks.split(",")]
    load_before = os.getloadavg()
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
    if args.only_chunks:
        costs = chunk_costs(blender, args.cli, shots, work, sizes, args.repeat)
        print_chunks(costs, shots, sizes, args.repeat, load_before)
        return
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
        "Launcher": "script",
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
    costs = chunk_costs(blender, args.cli, shots, work, sizes, args.repeat)
    print(f"load average before: {load_before[0]:.2f}; {args.repeat} runs each, medians\n")
    print("| command | file | wall s | CPU s |")
    print("|---|---|---|---|")
    for label, size, wall, cpu in rows:
        print(f"| {label} | {size} | {wall:.2f} | {cpu:.2f} |")
    print("\nInside the Blender process (perf_counter), medians:\n")
    print("| shot, job | load s | save s | bake s (the CLI's run less a load and a save) |")
    print("|---|---|---|---|")
    for label, load, save, bake in pieces:
        print(f"| {label} | {load:.3f} | {save:.3f} | {bake:.3f} |")
    print()
    print_chunks(costs, shots, sizes, args.repeat, load_before)


def print_chunks(costs, shots, sizes, repeat, load_before):
    one, five, fifteen = load_before
    print(f"Cost per shot of a task of k shots: load average at the start {one:.2f} (1 min),")
    print(f"{five:.2f} (5 min), {fifteen:.2f} (15 min); {SHOTS_PER_ROUND} shots per round,")
    print(f"{repeat} rounds, medians over the tasks of every round:\n")
    print("| shot | k | tasks per round | wall s per shot | CPU s per shot | CPU vs k = 1 |")
    print("|---|---|---|---|---|---|")
    for kind in shots:
        base = costs[kind, sizes[0]][1]
        for k in sizes:
            wall, cpu = costs[kind, k]
            tasks = -(-SHOTS_PER_ROUND // k)
            print(f"| {kind} | {k} | {tasks} | {wall:.2f} | {cpu:.2f} | {cpu / base:.2f} |")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
