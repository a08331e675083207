"""fit_keys on baked motion: time per call (median of --repeat runs) and keys per frame.

    PYTHONPATH=build/python .venv/bin/python bench/python/bench_fit.py [--repeat 5]

Rows: the bake of 200 random quaternion keys one frame apart (fast mocap-like turns, 0.2 to
0.6 rad a frame) and of 20 keys 10 frames apart, sampled at quarter frames, in every
representation, fitted at 0.01, 0.1 and 1 degree. Run two builds of the module in turn (each
with its own PYTHONPATH) to compare them: the rows are the same data in every run.
"""

import argparse
import json
import statistics
import time

import numpy as np
import orientkit_native as ok
from scipy.spatial.transform import Rotation


def walk(rng, n, lo, hi):
    axes = rng.standard_normal((n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(axes * rng.uniform(lo, hi, (n, 1)))
    keys = [Rotation.random(random_state=rng)]
    for i in range(1, n):
        keys.append(keys[-1] * steps[i])
    return Rotation.concatenate(keys).as_quat(scalar_first=True)


def cases():
    rng = np.random.default_rng(5)
    for name, n, spacing, lo, hi in (("fast", 200, 1.0, 0.2, 0.6), ("slow", 20, 10.0, 0.2, 1.0)):
        quats = walk(rng, n, lo, hi)
        frames = np.arange(n) * spacing
        for rep in ("quaternion", "axis_angle", "fixed", "euler"):
            keys = ok.convert_rotation(quats, "quaternion", rep, "xyz", "xyz")
            times, values, _ = ok.bake_rotation(frames, keys, rep, "xyz", step=0.25)
            yield f"{name}-{rep}", times, values, rep, np.isin(times, frames)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rows = {}
    for name, times, values, rep, required in cases():
        for tol_deg in (0.01, 0.1, 1.0):
            runs = []
            for _ in range(args.repeat):
                start = time.perf_counter()
                out = ok.fit_keys(times, values, rep, "xyz", np.radians(tol_deg), required=required)
                runs.append(time.perf_counter() - start)
            rows[f"{name}@{tol_deg}"] = {
                "seconds": statistics.median(runs),
                "keys": len(out[0]),
                "max_error_deg": float(np.degrees(out[5])),
            }
    total = sum(r["seconds"] for r in rows.values())
    print(json.dumps({"rows": rows, "total_seconds": total}, indent=1))


if __name__ == "__main__":
    main()
