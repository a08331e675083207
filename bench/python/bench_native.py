"""orientkit_native's batch calls against scipy and numpy on the same data, in one process.

    PYTHONPATH=build/python .venv/bin/python bench/python/bench_native.py --out out.json

Rows (each: orientkit and its peer, times as the median of --repeat interleaved runs):
  slerp_uniform   interpolate(..., "slerp") vs scipy Slerp: 1001 keys at frames 0, 1000, ...,
                  10^6 (turns of 0.2 to 1.5 rad), 10^6 samples at every frame
  slerp_random    the same at 10^6 random sorted sample times
  squad_uniform   interpolate(..., "squad") vs scipy RotationSpline (another C¹/C² spline through
                  the keys: a cost comparison, not the same curve)
  from_euler      quat_from_angles(order="xyz", kind="fixed") vs Rotation.from_euler("xyz")
  as_euler        angles_from_quat vs Rotation.as_euler("xyz"), 10^6 quaternions
  from_matrix     quat_from_matrix vs Rotation.from_matrix, 10^6 rotation matrices
  nearest         orthonormalize(m, "nearest") vs numpy.linalg.svd polar U Vᵀ, 10^6 drifted
                  matrices (random rotations plus N(0, 1e-3) on every entry)
  cross           orthonormalize(m, "cross") vs the same SVD polar
Both sides include their conversions to and from arrays ([w, x, y, z] quaternions: scipy's
scalar_first). `max_diff` is the largest difference between the two results: rotation angle
(rad) for orientations, max entry difference for matrices (not for squad, cross: other methods).
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import orientkit_native as ok
import scipy
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

N = 1_000_000


def angle_between(p, q):
    """The largest rotation angle between rows of quaternions p and q (any sign, any length)."""
    p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(np.sum(p * q, axis=-1, keepdims=True) < 0, -q, q)
    return float((4 * np.arcsin(np.minimum(1.0, np.linalg.norm(p - q, axis=-1) / 2))).max())


def random_walk_keys(rng, n):
    """n unit [w, x, y, z] keys, each turned 0.2 to 1.5 rad from the previous one."""
    axes = rng.standard_normal((n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    steps = Rotation.from_rotvec(axes * rng.uniform(0.2, 1.5, (n, 1)))
    keys = [Rotation.random(random_state=rng)]
    for i in range(1, n):
        keys.append(keys[-1] * steps[i])
    return Rotation.concatenate(keys).as_quat(scalar_first=True)


def polar(m):
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def timing(fn, repeat):
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        runs.append(time.perf_counter() - start)
    return out, runs


def compare(name, ours, peer, items, repeat, diff=None, note=""):
    """Interleaved runs of both; median seconds per item and the ratio."""
    ours_runs, peer_runs = [], []
    for _ in range(repeat):
        a, r = timing(ours, 1)
        ours_runs += r
        b, r = timing(peer, 1)
        peer_runs += r
    row = {
        "name": name,
        "items": items,
        "orientkit": statistics.median(ours_runs) / items,
        "peer": statistics.median(peer_runs) / items,
        "orientkit_runs": ours_runs,
        "peer_runs": peer_runs,
        "note": note,
    }
    row["ratio"] = row["peer"] / row["orientkit"]
    row["max_diff"] = None if diff is None else float(diff(a, b))
    print(
        f"{name:14s} orientkit {row['orientkit'] * 1e9:9.1f} ns  peer {row['peer'] * 1e9:9.1f} ns"
        f"  x{row['ratio']:7.1f}  diff {row['max_diff']}",
        flush=True,
    )
    return row


def main():
    parser = argparse.ArgumentParser(prog="bench/python/bench_native.py")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(7)
    rows = []

    key_times = np.arange(0.0, N + 1, 1000.0)
    keys = random_walk_keys(rng, len(key_times))
    uniform = np.arange(0.0, N)
    random_sorted = np.sort(rng.uniform(0.0, N, N))

    def scipy_slerp(s):
        return Slerp(key_times, Rotation.from_quat(keys, scalar_first=True))(s).as_quat(
            scalar_first=True
        )

    for name, samples in (("slerp_uniform", uniform), ("slerp_random", random_sorted)):
        rows.append(
            compare(
                name,
                lambda s=samples: ok.interpolate(key_times, keys, s, "slerp"),
                lambda s=samples: scipy_slerp(s),
                N,
                args.repeat,
                angle_between,
            )
        )
    rows.append(
        compare(
            "squad_uniform",
            lambda: ok.interpolate(key_times, keys, uniform, "squad"),
            lambda: RotationSpline(key_times, Rotation.from_quat(keys, scalar_first=True))(
                uniform
            ).as_quat(scalar_first=True),
            N,
            args.repeat,
            note="RotationSpline is a different spline: cost only",
        )
    )

    quats = Rotation.random(N, random_state=rng).as_quat(scalar_first=True)
    angles = np.column_stack(
        [rng.uniform(-3.1, 3.1, N), rng.uniform(-1.55, 1.55, N), rng.uniform(-3.1, 3.1, N)]
    )
    rows.append(
        compare(
            "from_euler",
            lambda: ok.quat_from_angles(angles, "xyz", "fixed"),
            lambda: Rotation.from_euler("xyz", angles).as_quat(scalar_first=True),
            N,
            args.repeat,
            angle_between,
        )
    )
    rows.append(
        compare(
            "as_euler",
            lambda: ok.angles_from_quat(quats, "xyz", "fixed"),
            lambda: Rotation.from_quat(quats, scalar_first=True).as_euler("xyz"),
            N,
            args.repeat,
            lambda a, b: angle_between(
                ok.quat_from_angles(a, "xyz", "fixed"), ok.quat_from_angles(b, "xyz", "fixed")
            ),
        )
    )
    matrices = Rotation.from_quat(quats, scalar_first=True).as_matrix()
    rows.append(
        compare(
            "from_matrix",
            lambda: ok.quat_from_matrix(matrices),
            lambda: Rotation.from_matrix(matrices).as_quat(scalar_first=True),
            N,
            args.repeat,
            angle_between,
        )
    )
    drifted = matrices + rng.normal(0.0, 1e-3, matrices.shape)
    for method in ("nearest", "cross"):
        rows.append(
            compare(
                method,
                lambda m=method: ok.orthonormalize(drifted, m),
                lambda: polar(drifted),
                N,
                args.repeat,
                (lambda a, b: np.abs(a - b).max()) if method == "nearest" else None,
                note="" if method == "nearest" else "another method (Fig. 2.14): cost only",
            )
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    versions = {"numpy": np.__version__, "scipy": scipy.__version__, "orientkit": ok.__version__}
    args.out.write_text(json.dumps({"rows": rows, **versions}, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
