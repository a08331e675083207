"""fit_keys on the real captures of tests/realdata, without Blender: keys and time per bone.

    PYTHONPATH=build/python .venv/bin/python bench/python/bench_fit_clips.py --cache DIR
        [--out fit-clips.json] [--baseline other.json] [--clips test3 V102] [--repeat 3]

DIR is the realdata cache (tests/realdata/fetch.py fills it). Each BVH joint's rotation channels
become fixed angles in the reversed channel order (BVH channels are intrinsic: Blender's
rotation mode of the bone), keyed at every frame; each trajectory is one quaternion curve keyed
as tests/realdata keys it. Each curve is baked (slerp, 4 samples per frame, the key times among
them) and fitted as the add-on's bake of dense keys fits it: the range ends required, keys at
least 0.01 frame apart, at 0.1°, 0.5°, 1° and 2°. The bone's rest orientation is left out
(Blender's import keys rest⁻¹·R·rest), so the curves are the file's, not the importer's; the key
counts are of the same kind as docs/realdata.md's but not the same numbers.

Rows: keys (all channels, as Blender counts keyframe points), the largest max_error, and the
median over --repeat runs of the fit time per curve. --baseline keeps another build's rows
beside (run each build with its own PYTHONPATH).

    PYTHONPATH=NEW .venv/bin/python bench/python/bench_fit_clips.py --cache DIR --alternate OLD NEW
        [--rounds 3] [--clips ...] --out compare.json [--markdown]

compares two builds in one run: OLD and NEW are the PYTHONPATHs of their modules; each round
runs every clip once in each build (a process per clip and build, the two builds one after the
other, their order swapped every round), so both builds' times of a clip are taken minutes
apart at most. Per row: each build's median over the rounds and the ratio NEW / OLD; per clip
the median and the largest ratio of its tolerances; the load average at each round's start.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import orientkit_native as ok
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent.parent
sys.path.insert(0, str(ROOT / "tests" / "realdata"))

import analyze  # noqa: E402
import clips  # noqa: E402

TOLERANCES_DEG = (0.1, 0.5, 1.0, 2.0)
MIN_SPACING = 0.01


def bvh_curves(text):
    """[(frames, fixed angles (N, 3) in radians, order)] of a BVH file's joints."""
    curves = []
    for _, intrinsic, degrees in analyze.bvh_channels(text):
        if len(intrinsic) == 3:
            frames = np.arange(1.0, len(degrees) + 1.0)
            # Intrinsic a-b-c is fixed c-b-a with the angles reversed.
            angles = np.radians(degrees[:, ::-1]).copy()
            curves.append((frames, angles, intrinsic.lower()[::-1]))
    return curves


def clip_curves(clip, cache):
    """[(key frames, key values, representation, order)] of one capture."""
    text = (cache / "files" / clips.local_name(clip)).read_text()
    if clip.kind == "bvh":
        return [(f, a, "fixed", order) for f, a, order in bvh_curves(text)]
    frames, quats = clips.trajectory_samples(clip, text)
    quats = Rotation.from_quat(np.asarray(quats)[:, [1, 2, 3, 0]]).as_quat(scalar_first=True)
    return [(np.asarray(frames, dtype=np.float32).astype(np.float64), quats, "quaternion", "xyz")]


# Builds from before the module's result objects (the old build of --alternate) return plain
# tuples: bake_rotation (times, values), fit_keys (times, values, constant, handle_left,
# handle_right, max_error).
def bake_times_values(result):
    return (result.times, result.values) if hasattr(result, "times") else result[:2]


def fit_times_error(result):
    return (result.times, result.max_error) if hasattr(result, "times") else (result[0], result[5])


def baked(curves):
    out = []
    for frames, values, rep, order in curves:
        times, baked_values = bake_times_values(
            ok.bake_rotation(frames, values, rep, order, step=0.25)
        )
        required = np.zeros(len(times), dtype=bool)
        required[[0, -1]] = True
        out.append((np.asarray(times), np.asarray(baked_values), rep, order, required))
    return out


def run(cache, names=None, repeat=3):
    """{clip@tolerance: row} of the captures `names` (default: all)."""
    rows = {}
    for name in names or [c.name for c in clips.CLIPS]:
        curves = baked(clip_curves(clips.BY_NAME[name], cache))
        width = curves[0][1].shape[1]
        for tol in TOLERANCES_DEG:
            runs, keys, bound = [], 0, 0.0
            for r in range(repeat):
                start = time.perf_counter()
                fits = [
                    ok.fit_keys(
                        t, v, rep, order, np.radians(tol), required=req, min_spacing=MIN_SPACING
                    )
                    for t, v, rep, order, req in curves
                ]
                runs.append((time.perf_counter() - start) / len(curves))
                if r == 0:
                    fits = [fit_times_error(f) for f in fits]
                    keys = sum(len(times) for times, _ in fits) * width
                    bound = max(float(np.degrees(error)) for _, error in fits)
            row = {
                "keys": keys,
                "max_error_deg": bound,
                "seconds_per_curve": statistics.median(runs),
                "curves": len(curves),
            }
            rows[f"{name}@{tol:g}"] = row
            print(f"{name}@{tol:g}: {row}", flush=True)
    return rows


def one_build(cache, name, pythonpath, repeat):
    """run() of one clip in a process of its own with the module at `pythonpath`."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rows.json"
        command = [sys.executable, __file__, "--cache", str(cache), "--clips", name]
        command += ["--repeat", str(repeat), "--out", str(out)]
        env = {**os.environ, "PYTHONPATH": pythonpath}
        subprocess.run(command, env=env, check=True, stdout=subprocess.DEVNULL)
        return json.loads(out.read_text())["rows"]


def alternate(cache, names, paths, rounds, repeat):
    """Two builds' rows, alternated as the module docstring says. paths: {"old": PYTHONPATH,
    "new": PYTHONPATH}."""
    times = {label: {} for label in paths}
    last = {}
    loads = []
    for r in range(rounds):
        loads.append(os.getloadavg())
        order = list(paths) if r % 2 == 0 else list(paths)[::-1]
        for name in names:
            for label in order:
                for row, m in one_build(cache, name, paths[label], repeat).items():
                    times[label].setdefault(row, []).append(m["seconds_per_curve"])
                    last[label, row] = m
            print(f"round {r + 1}: {name}", flush=True)
    loads.append(os.getloadavg())
    rows = {}
    for row, new_runs in times["new"].items():
        old, new = statistics.median(times["old"][row]), statistics.median(new_runs)
        rows[row] = {
            "old_seconds_per_curve": old,
            "new_seconds_per_curve": new,
            "ratio": new / old,
            "old_runs": times["old"][row],
            "new_runs": new_runs,
            "old_keys": last["old", row]["keys"],
            "new_keys": last["new", row]["keys"],
            "curves": last["new", row]["curves"],
        }
    return {"rows": rows, "paths": paths, "rounds": rounds, "repeat": repeat, "loads": loads}


def compare_markdown(compare):
    """The comparison's table and summary lines (docs/performance.md)."""
    lines = [
        "| capture @ tolerance ° | curves | old keys | new keys | old ms per curve "
        "| new ms per curve | new / old |",
        "|---|---|---|---|---|---|---|",
    ]
    per_clip = {}
    for row, r in compare["rows"].items():
        per_clip.setdefault(row.split("@")[0], []).append(r["ratio"])
        lines.append(
            f"| {row} | {r['curves']} | {r['old_keys']} | {r['new_keys']} "
            f"| {r['old_seconds_per_curve'] * 1e3:.2f} | {r['new_seconds_per_curve'] * 1e3:.2f} "
            f"| {r['ratio']:.2f}× |"
        )
    lines += ["", "| capture | median new / old | largest new / old |", "|---|---|---|"]
    for clip, ratios in per_clip.items():
        lines.append(f"| {clip} | {statistics.median(ratios):.2f}× | {max(ratios):.2f}× |")
    ratios = [r["ratio"] for r in compare["rows"].values()]
    loads = ", ".join(f"{load[0]:.1f}" for load in compare["loads"])
    lines += [
        "",
        f"All rows: median {statistics.median(ratios):.2f}×, largest {max(ratios):.2f}× "
        f"(target: at most 1.5×); {compare['rounds']} rounds of {compare['repeat']} run(s) "
        f"each; load average (1 min) at each round's start and at the end: {loads}.",
    ]
    return lines


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--clips", nargs="*")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--alternate", nargs=2, metavar=("OLD", "NEW"))
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--markdown", action="store_true", help="print --out's comparison")
    args = parser.parse_args()
    if args.markdown:
        print("\n".join(compare_markdown(json.loads(args.out.read_text()))))
        return
    if args.alternate is not None:
        names = args.clips or [c.name for c in clips.CLIPS]
        paths = dict(zip(("old", "new"), args.alternate, strict=True))
        compare = alternate(args.cache, names, paths, args.rounds, args.repeat)
        args.out.write_text(json.dumps(compare, indent=1))
        print("\n".join(compare_markdown(compare)))
        return
    out = {"rows": run(args.cache, args.clips, args.repeat)}
    if args.baseline is not None:
        out["baseline"] = json.loads(args.baseline.read_text())["rows"]
    if args.out is not None:
        args.out.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
