"""The fewest keys, as a reference for fit_keys' greedy: a slow dynamic programme (bench only).

    PYTHONPATH=build/python .venv/bin/python bench/python/bench_fit_minimum.py --cache DIR
        [--out fit-minimum.json]

On short clips (the first FRAMES frames of a few curves of the realdata captures, baked as
bench_fit_clips.py bakes them) and at the tolerances of bench_fit_clips.py: the minimum number of
keys at candidate times (integer frames and the range ends) such that every segment between
consecutive keys is one fit_keys accepts on its own: fit_keys on the samples of that segment
alone, with its ends required, returns those two keys only and a bound within the tolerance. So
the curve class is the shipped fit's (one cubic Hermite segment per key pair, handles at a third,
its bound at every time as the feasibility test), with one difference: a lone segment's
finite-difference fallback slopes are one-sided at its ends where the full fit takes central
ones at keys it chose (its least-squares slopes, used first, are the same: they depend only on
the samples inside the segment).

The programme: best[j] = 1 + min best[i] over the feasible segments i -> j. From each i it tries
every later candidate up to GAP candidates past the last feasible one (feasibility is almost,
not exactly, monotone in j; a segment feasible beyond GAP failures in a row would be missed, so
the result is the exact minimum over segments at most GAP candidates past a failing one). Where
not even the next candidate can be reached, the keys inside that step are those of the fit of the
step alone (sub-frame keys are not searched). The
greedy's key count for the same curve (fit_keys on the whole curve) is reported beside it.
"""

import argparse
import json
import time
from pathlib import Path

import bench_fit_clips
import numpy as np
import orientkit_native as ok

FRAMES = 100
GAP = 8
# (clip, curves taken: every k-th of the clip's curves, at most this many)
CLIPS = (("test3", 9, 2), ("mocapbank", 9, 2), ("test1", 9, 2), ("V102", 1, 1), ("fr2_desk", 1, 1))


def window(times, values, rep, order, start, end):
    """The samples of [start, end] (inclusive) as a lone segment's fit input."""
    rows = slice(start, end + 1)
    req = np.zeros(end - start + 1, dtype=bool)
    req[[0, -1]] = True
    return times[rows], values[rows], rep, order, req


def window_keys(times, values, rep, order, tol, start, end):
    """(keys, bound) of fit_keys on the samples of [start, end] alone, its ends required."""
    t, v, rep, order, req = window(times, values, rep, order, start, end)
    fit = ok.fit_keys(t, v, rep, order, tol, required=req, min_spacing=bench_fit_clips.MIN_SPACING)
    return len(fit.times), fit.max_error


def feasible(times, values, rep, order, tol, start, end):
    keys, bound = window_keys(times, values, rep, order, tol, start, end)
    return keys == 2 and bound <= tol


def minimum_keys(times, values, rep, order, tol):
    """(fewest keys, segment tests) at candidate times: integer frames and the ends."""
    cands = np.flatnonzero(np.abs(times - np.round(times)) < 1e-9)
    cands = np.unique(np.concatenate([[0], cands, [len(times) - 1]]))
    n = len(cands)
    best = np.full(n, np.iinfo(np.int64).max)
    best[0] = 1
    tests = 0
    for i in range(n - 1):
        if best[i] == np.iinfo(np.int64).max:
            continue
        misses = 0
        for j in range(i + 1, n):
            tests += 1
            if feasible(times, values, rep, order, tol, cands[i], cands[j]):
                misses = 0
                best[j] = min(best[j], best[i] + 1)
            elif j == i + 1:
                # Not even the next candidate: keys at check times in between, as many as the
                # fit of that step alone writes (the greedy's choice inside one frame step).
                keys, _ = window_keys(times, values, rep, order, tol, cands[i], cands[j])
                best[j] = min(best[j], best[i] + keys - 1)
                misses += 1
            else:
                misses += 1
                if misses > GAP:
                    break
    return int(best[-1]), tests


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    text = json.dumps(run(args.cache), indent=1)
    if args.out is not None:
        args.out.write_text(text)
    print(text)


def run(cache):
    rows = {}
    for name, every, most in CLIPS:
        curves = bench_fit_clips.clip_curves(bench_fit_clips.clips.BY_NAME[name], cache)
        curves = curves[::every][:most]
        for tol_deg in bench_fit_clips.TOLERANCES_DEG:
            tol = np.radians(tol_deg)
            greedy = minimum = tests = 0
            start = time.perf_counter()
            for frames, values, rep, order in curves:
                keep = frames <= frames[0] + FRAMES
                baked = bench_fit_clips.baked([(frames[keep], values[keep], rep, order)])[0]
                t, v, rep, order, req = baked
                fit = ok.fit_keys(
                    t, v, rep, order, tol, required=req, min_spacing=bench_fit_clips.MIN_SPACING
                )
                greedy += len(fit.times)
                m, k = minimum_keys(t, v, rep, order, tol)
                minimum += m
                tests += k
            rows[f"{name}@{tol_deg}"] = {
                "curves": len(curves),
                "frames": FRAMES,
                "greedy_keys": greedy,
                "minimum_keys": minimum,
                "ratio": greedy / minimum,
                "segment_tests": tests,
                "seconds": time.perf_counter() - start,
            }
            print(f"{name}@{tol_deg}: {rows[f'{name}@{tol_deg}']}", flush=True)
    return {"rows": rows, "gap": GAP}


if __name__ == "__main__":
    main()
