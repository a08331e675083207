"""Writes the seed corpus of fuzz/fuzz_batch.cpp into fuzz/corpus/: for every entry point an
ordinary valid call, one with the special values (NaN, ±inf, zeros, denormals, 1e300) and,
where the harness builds structures (scaled or related quaternions, rotation, rank-1, singular
and reflected matrices, increasing key times, bake ranges, stepped segments), one of those.

The bytes follow the harness's input layout (see the top of fuzz_batch.cpp): the entry point,
4 option bytes, 2 size bytes, then each array as a mode byte and its values. Every value here is
written as kind 128 (its raw 8 bytes), so the seeds say exactly what they hold.

    python3 fuzz/make_corpus.py        # rewrites fuzz/corpus/
"""

import math
import shutil
import struct
from pathlib import Path

ENTRIES = [
    "quat_multiply",
    "quat_inverse",
    "quat_normalize",
    "quat_rotate",
    "quat_from_matrix",
    "matrix_from_quat",
    "quat_from_angles",
    "angles_from_quat",
    "quat_from_axis_angle",
    "axis_angle_from_quat",
    "quat_from_expmap",
    "expmap_from_quat",
    "slerp",
    "nlerp",
    "quat_make_continuous",
    "interpolate",
    "interpolate_linear",
    "interpolate_axis_angle",
    "orthonormalize",
    "bake_sample_times",
    "bake_rotation",
    "convert_rotation",
    "fit_keys",
]
NAN, INF = math.nan, math.inf
Q = [[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, -0.5, 0.5], [0.0, 0.0, 0.0, 1.0], [0.9, 0.1, 0.3, -0.2]]
Q_SPECIAL = [
    [1e300, 1e300, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0],
    [5e-324, 0.0, 0.0, 0.0],
    [NAN, 1, 0, 0],
]
V = [[0.3, -1.0, 2.0], [0.0, math.pi / 2, 0.0], [1.0, 0.0, 0.0], [-3.0, 0.5, 4 * math.pi]]
V_SPECIAL = [[1e300, 0.0, -1e300], [0.0, 0.0, 0.0], [5e-324, -5e-324, 0.0], [INF, 0.0, 1.0]]
T = [0.0, 1.0, 2.5, 4.0]


def value(x):
    return bytes([128]) + struct.pack("<d", x)


def values(rows):
    flat = [x for r in rows for x in (r if isinstance(r, list) else [r])]
    return b"".join(value(x) for x in flat)


def header(entry, opts=(0, 0, 0, 0), counts=(0, 0)):
    return bytes([ENTRIES.index(entry), *opts, *counts])


def raw(rows, mode=0):
    """An array in mode 0 (raw values)."""
    return bytes([mode]) + values(rows)


def seeds():
    out = {}
    for name in ["quat_inverse", "quat_normalize", "matrix_from_quat", "axis_angle_from_quat"]:
        out[f"{name}-ordinary"] = header(name, counts=(4, 0)) + raw(Q)
        out[f"{name}-special"] = header(name, counts=(4, 0)) + raw(Q_SPECIAL)
    for name in ["expmap_from_quat", "quat_make_continuous"]:
        out[f"{name}-ordinary"] = header(name, counts=(4, 0)) + raw(Q)
        # mode 1: one scale value (1e300) times unit quaternions
        out[f"{name}-scaled"] = header(name, counts=(4, 0)) + bytes([1]) + values([1e300] + Q)
    out["quat_multiply-ordinary"] = header("quat_multiply", counts=(4, 0)) + raw(Q) + raw(Q[::-1])
    out["quat_multiply-special"] = header("quat_multiply", counts=(4, 0)) + raw(Q_SPECIAL) + raw(Q)
    out["quat_rotate-ordinary"] = header("quat_rotate", counts=(4, 0)) + raw(Q) + raw(V)
    out["quat_rotate-special"] = header("quat_rotate", counts=(4, 0)) + raw(Q) + raw(V_SPECIAL)
    for name in ["quat_from_angles", "quat_from_expmap"]:
        out[f"{name}-ordinary"] = header(name, (5, 1, 0, 0), (4, 0)) + raw(V)
        out[f"{name}-special"] = header(name, (0, 0, 0, 0), (4, 0)) + raw(V_SPECIAL)
    out["angles_from_quat-ordinary"] = header("angles_from_quat", (10, 1, 0, 0), (4, 0)) + raw(Q)
    # mode 2: related quaternions, a selector byte before each (1 copy, 2 negate, 4 perturb)
    related = b"".join(bytes([sel]) + values([q]) for sel, q in zip([0, 1, 2, 4], Q, strict=True))
    out["angles_from_quat-related"] = header("angles_from_quat", counts=(4, 0)) + b"\2" + related
    aa = header("quat_from_axis_angle", counts=(4, 0))
    out["quat_from_axis_angle-ordinary"] = aa + raw(V) + raw([0.5, math.pi, -2.0, 1e-9])
    out["quat_from_axis_angle-special"] = aa + raw(V_SPECIAL) + raw([1e300, 0.0, NAN, 5e-324])
    mats = [
        1.0,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        1,
        0.9,
        0.1,
        0,
        -0.1,
        1,
        0,
        0,
        0,
        1.1,
        1,
        2,
        3,
        4,
        5,
        6,
        7,
        8,
        9,
    ]
    for name, opts in [("quat_from_matrix", (0, 0, 0, 0)), ("orthonormalize", (1, 0, 0, 0))]:
        out[f"{name}-ordinary"] = header(name, opts, (3, 0)) + raw(mats)
        # mode 3: rank-1 matrices u v^T (6 values each)
        out[f"{name}-rank1"] = (
            header(name, opts, (2, 0)) + b"\3" + values(V[0] + V[1] + V[2] + V[3])
        )
        # mode 4: reflections (quaternion, column byte, scale)
        refl = b"".join(
            values([q]) + bytes([c]) + value(s) for q, c, s in [(Q[1], 0, 1.0), (Q[3], 2, 1e300)]
        )
        out[f"{name}-reflection"] = header(name, opts, (2, 0)) + b"\4" + refl
    for name, opts in [("slerp", (0, 0, 0, 0)), ("nlerp", (0, 0, 0, 0))]:
        out[f"{name}-ordinary"] = (
            header(name, opts, (4, 0)) + raw(Q) + raw(Q[::-1]) + raw([0, 0.3, 1, 2])
        )
        out[f"{name}-special"] = (
            header(name, (1, 0, 0, 0), (4, 0))
            + raw(Q)
            + raw(Q_SPECIAL)
            + raw([1e300, 0.5, NAN, -1e9])
        )
    for method in range(3):
        out[f"interpolate-{method}"] = (
            header("interpolate", (method, 0, 0, 0), (4, 5))
            + raw(T)
            + raw(Q)
            + raw([-1, 0.5, 1, 3.3, 9])
        )
    # key times mode 3: extreme spacing, one byte per increment (0: 5e-324 ... 5: 1e300)
    out["interpolate-spacing"] = (
        header("interpolate", (1, 0, 0, 0), (4, 3))
        + b"\3"
        + value(0.0)
        + bytes([0, 5, 3])
        + raw(Q)
        + raw([0, 1, 2])
    )
    out["interpolate_linear-ordinary"] = (
        header("interpolate_linear", (2, 0, 0, 0), (4, 3)) + raw(T) + raw(V) + raw([0.5, 2, 5])
    )
    out["interpolate_axis_angle-ordinary"] = (
        header("interpolate_axis_angle", counts=(4, 3))
        + raw(T)
        + raw(V)
        + raw([0, 1, 2, 3])
        + raw([0.5, 2, 5])
    )
    # opt[2] >> 3 = 1: start, end and step as values; bit 1: stepped flags follow
    out["bake_sample_times-range"] = (
        header("bake_sample_times", (0, 0, 8 | 2, 0), (4, 0))
        + raw(T)
        + values([-1.0, 5.0, 0.5])
        + bytes([0, 1, 0])
    )
    out["bake_sample_times-special"] = (
        header("bake_sample_times", (0, 0, 8, 0), (2, 0))
        + raw([0.0, 1.0])
        + values([0.0, 1.0, 5e-324])
    )
    for rep, rows in [(0, Q), (1, [[math.pi, 0, 0, 1]] * 4), (2, V), (3, V)]:
        for method in range(6):
            out[f"bake_rotation-{rep}-{method}"] = (
                header("bake_rotation", (rep, method, 1 | 16, 2), (4, 0))
                + raw(T)
                + raw(rows)
                + bytes([2])
            )
    out["bake_rotation-curves"] = (
        header("bake_rotation", (0, 0, 4, 0), (2, 0))
        + raw([0.0, 2.0])
        + raw(Q[:2])
        + raw(Q[:1] * 3)
    )
    for src in range(4):
        rows = Q if src < 2 else V
        out[f"convert_rotation-{src}"] = header(
            "convert_rotation", (src, 3 - src, 0, 6), (4, 0)
        ) + raw(rows)
    fit_times = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]
    fit_values = [[math.cos(t / 2), 0.0, 0.0, math.sin(t / 2)] for t in fit_times]
    out["fit_keys-ordinary"] = (
        header("fit_keys", (0, 2, 0, 0), (9, 0)) + raw(fit_times) + raw(fit_values)
    )
    # Quaternion channels near 1e300: one orientation up to scale, but beyond what Blender stores
    # (float32): refused naming values and the first row, never an infinite bound.
    out["fit_keys-near1e300"] = (
        header("fit_keys", (0, 2, 0, 0), (9, 0))
        + raw(fit_times)
        + raw([[1e300 * c for c in row] for row in fit_values])
    )
    out["fit_keys-flags"] = (
        header("fit_keys", (2, 1, 7, 0), (9, 0))
        + value(1e-3)
        + raw(fit_times)
        + raw([[t, 0.0, 2 * t] for t in fit_times])
        + bytes([0, 1, 2, 0, 1, 2, 0, 1, 2] * 3)
    )
    return out


def main():
    corpus = Path(__file__).resolve().parent / "corpus"
    shutil.rmtree(corpus, ignore_errors=True)
    corpus.mkdir()
    for name, data in sorted(seeds().items()):
        (corpus / f"{ENTRIES.index(name.split('-')[0]):02d}-{name}").write_bytes(data)
    print(f"{len(seeds())} seeds in {corpus}")


if __name__ == "__main__":
    main()
