"""The native calls of a fitted conversion (convert_rotation_mode at its defaults, quaternion
walk -> XYZ) outside Blender, per call and per owner, on the shapes of convert_bench.py's
target cases: 10 owners keyed at frames 1, 13, 25 (97 check times each) and 100 owners keyed
every 12 frames over 997 frames.

    PYTHONPATH=build/python python bench/python/bench_short.py [--repeat N] [--out FILE]
        [--dump FILE.npz] [--small] [--clock thread|wall]

The inputs are built the way the add-on builds them (addon/convert.py): each owner's four
quaternion F-curves (BEZIER keys with handles like Blender's auto-clamped ones: a third of the
key interval long, flat at the first and last key and at extremes, along the neighbours'
secant elsewhere), the 1/sampling.SUBFRAMES-frame grid of its key range, then the three calls in
the conversion's order: refine_source_samples (budget: convert.SOURCE_SHARE of the tolerance),
convert_rotation with offsets= and fit_keys with offsets= (the tolerance less the deviation
spent, the key frames required, min_spacing keys.KEY_MERGE_FRAMES). Each call's time is the
median over --repeat runs of the same inputs, in the calling thread's CPU time (--clock thread,
the default: the calls run on it alone for these sizes, owners.hpp's thread_count giving them
one thread below 2048 samples per thread, and other jobs on the machine take less of the
comparison) or wall time (--clock wall; with ORIENTKIT_THREADS=1 the large case runs on one
thread too). --dump writes every output array, to compare two builds' outputs byte for byte.

Speed is read as a ratio between builds run alternately on the same machine, never alone.
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

import numpy as np
import orientkit_native as ok

SUBFRAMES = 4  # addon/sampling.py
MIN_SOURCE_INTERVAL = 1.0 / 4096  # addon/sampling.py
SOURCE_SHARE = 0.25  # addon/convert.py
KEY_MERGE_FRAMES = 0.01  # addon/keys.py
TOLERANCE = math.radians(0.1)  # addon/convert.py DEFAULT_TOLERANCE_DEG
WALK_TURN = 1.5  # bench/blender/convert_bench.py
KEY_STEP = 12
CASES = {"10 x 25 frames": (10, 3), "100 x 997 frames": (100, 84)}  # owners, keys
BEZIER = 2


def walk(rng, n, step):
    """n unit quaternions, a sign-continuous random walk of turns of 0.3 to 1 times `step`
    (tests/blender/blender_helpers.py's random_quats)."""
    q = rng.normal(size=4)
    out = [q / np.linalg.norm(q)]
    for _ in range(n - 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.3, 1.0) * step
        w1, v1 = out[-1][0], out[-1][1:]
        w2, v2 = math.cos(angle / 2), math.sin(angle / 2) * axis
        out.append(np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)]))
    return np.array(out)


def auto_clamped(frames, values):
    """Handles (K, 2) left and right of a curve's BEZIER keys, like Blender's auto-clamped ones
    for evenly spaced keys: a third of the interval long, flat at the first and last key and at
    extremes, else along the secant of the neighbours."""
    k = len(frames)
    slope = np.zeros(k)
    inner = np.arange(1, k - 1)
    d0, d1 = values[inner] - values[inner - 1], values[inner + 1] - values[inner]
    secant = (values[inner + 1] - values[inner - 1]) / (frames[inner + 1] - frames[inner - 1])
    slope[inner] = np.where(d0 * d1 > 0.0, secant, 0.0)
    third = np.diff(frames, prepend=frames[0] - KEY_STEP, append=frames[-1] + KEY_STEP) / 3.0
    left = np.stack([frames - third[:-1], values - slope * third[:-1]], axis=1)
    right = np.stack([frames + third[1:], values + slope * third[1:]], axis=1)
    return left.astype(np.float32), right.astype(np.float32)


def case_inputs(owners, keys, seed=1):
    """The refinement's arguments for `owners` owners of `keys` quaternion keys each."""
    rng = np.random.default_rng(seed)
    frames = 1.0 + KEY_STEP * np.arange(keys, dtype=np.float64)
    co, left, right = [], [], []
    for _ in range(owners):
        q = walk(rng, keys, WALK_TURN).astype(np.float32).astype(np.float64)
        for c in range(4):
            hl, hr = auto_clamped(frames, q[:, c])
            co.append(np.stack([frames, q[:, c]], axis=1).astype(np.float32))
            left.append(hl)
            right.append(hr)
    grid = np.arange(frames[0], frames[-1] + 0.5 / SUBFRAMES, 1.0 / SUBFRAMES)
    return {
        "curves": (
            np.concatenate(co),
            np.concatenate(left),
            np.concatenate(right),
            np.full(owners * 4 * keys, BEZIER, dtype=np.int32),
            np.arange(0, owners * 4 * keys + 1, keys, dtype=np.int64),
        ),
        "frames": np.tile(grid, owners),
        "offsets": np.arange(0, owners * len(grid) + 1, len(grid), dtype=np.int64),
        "held": np.zeros(owners * len(grid), dtype=bool),
        "keys": frames,
    }


def calls(inputs):
    """The three calls of one conversion as closures, each run after the one before (its
    inputs the outputs before it), and their outputs."""
    out = {}

    def refine():
        out["refine"] = ok.refine_source_samples(
            *inputs["curves"],
            inputs["frames"],
            inputs["offsets"],
            "quaternion",
            "xyz",
            inputs["held"],
            budget=SOURCE_SHARE * TOLERANCE,
            min_interval=MIN_SOURCE_INTERVAL,
        )
        r = out["refine"]
        out["offsets"] = r.offsets
        rows = zip(r.offsets[:-1], r.offsets[1:], strict=True)
        out["required"] = np.concatenate([np.isin(r.times[a:e], inputs["keys"]) for a, e in rows])

    def convert():
        out["convert"] = ok.convert_rotation(
            out["refine"].values, "quaternion", "fixed", "xyz", "xyz", offsets=out["offsets"]
        )

    def fit():
        spent = min(SOURCE_SHARE * TOLERANCE, float(out["refine"].deviation.max()))
        out["fit"] = ok.fit_keys(
            out["refine"].times,
            out["convert"],
            "fixed",
            "xyz",
            TOLERANCE - spent,
            required=out["required"],
            constant=np.zeros(len(out["required"]), dtype=bool),
            min_spacing=KEY_MERGE_FRAMES,
            offsets=out["offsets"],
        )

    return {"refine_source_samples": refine, "convert_rotation": convert, "fit_keys": fit}, out


def measure(owners, keys, repeat, clock):
    steps, out = calls(case_inputs(owners, keys))
    seconds = {name: [] for name in steps}
    for _ in range(repeat):
        for name, step in steps.items():
            start = clock()
            step()
            seconds[name].append(clock() - start)
    row = {name: statistics.median(s) * 1e6 for name, s in seconds.items()}  # microseconds
    row["all"] = sum(row.values())
    r = out["refine"]
    sizes = {"samples": int(r.offsets[-1]), "keys": int(out["fit"].offsets[-1])}
    return row, sizes, out


def dump(path, outputs):
    arrays = {}
    for case, out in outputs.items():
        for field in ("times", "offsets", "deviation", "values"):
            arrays[f"{case}/refine/{field}"] = getattr(out["refine"], field)
        arrays[f"{case}/convert"] = out["convert"]
        f = out["fit"]
        for field in ("times", "values", "constant", "handle_left", "handle_right", "max_error"):
            arrays[f"{case}/fit/{field}"] = getattr(f, field)
        arrays[f"{case}/fit/offsets"] = f.offsets
    np.savez(path, **arrays)


def main(argv):
    parser = argparse.ArgumentParser(prog="bench/python/bench_short.py")
    parser.add_argument("--repeat", type=int, default=200)
    parser.add_argument("--out", help="JSON of the rows")
    parser.add_argument("--dump", help="npz of every output")
    parser.add_argument("--small", action="store_true", help="only the 10-owner case")
    parser.add_argument(
        "--clock",
        choices=("thread", "wall"),
        default="thread",
        help="the calling thread's CPU time (default) or wall time",
    )
    args = parser.parse_args(argv)
    print(f"orientkit_native: {ok.__file__}; load average {os.getloadavg()}")
    rows, outputs = {}, {}
    for case, (owners, keys) in CASES.items():
        if args.small and owners > 10:
            continue
        repeat = args.repeat if owners <= 10 else max(3, args.repeat // 20)
        clock = time.thread_time if args.clock == "thread" else time.perf_counter
        row, sizes, outputs[case] = measure(owners, keys, repeat, clock)
        rows[case] = {"us": row, "owners": owners, **sizes}
        per_owner = ", ".join(f"{k} {v:.1f} ({v / owners:.2f}/owner)" for k, v in row.items())
        print(f"{case}: {sizes} us: {per_owner}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"load_average": os.getloadavg(), "rows": rows}, f, indent=1)
    if args.dump:
        dump(args.dump, outputs)


if __name__ == "__main__":
    main(sys.argv[1:])
