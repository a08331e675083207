"""The batched calls of a conversion (refine_source_samples, convert_rotation, fit_keys) give, bit
for bit, the outputs recorded from the build before their speed-ups: the SHA-256 of every output
array, on inputs made of exactly rounded arithmetic only (integers, dyadic fractions, division
and square roots), so that the inputs are the same bits wherever numpy runs.

The outputs go through the C library's sin, cos, atan2, asin, acos, hypot, exp and log, which
differ in their last bits between C libraries: the digests are those of glibc 2.36 on x86-64
(Debian 12), and the test runs only there.
"""

import hashlib
import platform

import numpy as np
import orientkit_native as ok
import pytest

RECORDED_ON = ("glibc", "2.36")

# Recorded from the build of the calls before their speed-ups (one digest per call kind).
DIGESTS = {
    "refine_source_samples": "94500e4f78556ef081a33b78a470ec7375c58474dc4f3ba8ac5d1d67e9915a74",
    "convert_rotation": "b94f41377f7344d0c660030c46a2cca25aa4496859217f06805cf51039839a0d",
    "fit_keys": "f2873f8d079c1eab272f1cafc9c5497733524722a1e63c21531452fdd26c542a",
}

pytestmark = pytest.mark.skipif(
    platform.machine() != "x86_64" or platform.libc_ver() != RECORDED_ON,
    reason="digests recorded with glibc 2.36's libm on x86-64",
)

REPS = [
    ("quaternion", "xyz"),
    ("axis_angle", "xyz"),
    ("fixed", "xyz"),
    ("fixed", "zxy"),
    ("euler", "zyx"),
    ("fixed", "xyx"),
    ("euler", "yzy"),
]


def unit_rows(rng, n, spread):
    """n unit quaternions near each other (a walk of integer steps, normalised): exactly
    rounded arithmetic only."""
    steps = rng.integers(-spread, spread + 1, size=(n, 4)).astype(np.float64)
    walk = np.cumsum(steps, axis=0) + np.array([4096.0, 0.0, 0.0, 0.0])
    return walk / np.sqrt(np.sum(walk * walk, axis=1))[:, None]


def curves(rng, owners, keys, channels):
    """BEZIER F-curves of `keys` keys 12 frames apart per channel: dyadic values and handles a
    third of the interval (4 frames) away, with slopes of a few 1/64 per frame."""
    frames = 1.0 + 12.0 * np.arange(keys)
    co, left, right = [], [], []
    for _ in range(owners * channels):
        values = rng.integers(-64, 65, size=keys) / 64.0
        slopes = rng.integers(-8, 9, size=keys) / 256.0
        co.append(np.stack([frames, values], 1))
        left.append(np.stack([frames - 4.0, values - 4.0 * slopes], 1))
        right.append(np.stack([frames + 4.0, values + 4.0 * slopes], 1))
    arrays = [np.concatenate(a).astype(np.float32) for a in (co, left, right)]
    modes = np.full(owners * channels * keys, 2, dtype=np.int32)
    modes[rng.random(len(modes)) < 0.1] = 1
    offsets = np.arange(0, owners * channels * keys + 1, keys, dtype=np.int64)
    grid = np.arange(frames[0], frames[-1] + 0.125, 0.25)
    times = np.tile(grid, owners)
    time_offsets = np.arange(0, owners * len(grid) + 1, len(grid), dtype=np.int64)
    return (*arrays, modes, offsets), times, time_offsets


def digest(arrays):
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def refine_outputs():
    rng = np.random.default_rng(7)
    out = []
    for source, order in [("quaternion", "xyz"), ("fixed", "xyz"), ("euler", "zyx")]:
        channels = 4 if source == "quaternion" else 3
        for owners, keys in [(1, 2), (10, 3), (3, 7)]:
            keyed, times, offsets = curves(rng, owners, keys, channels)
            if source == "quaternion":  # w near 2: a played quaternion is never zero
                for j in range(owners):
                    for a in keyed[:3]:
                        a[j * 4 * keys : j * 4 * keys + keys, 1] += 2.0
            held = rng.random(len(times)) < 0.05
            for budget in (1e-4, 1e-3, 1e-2):
                r = ok.refine_source_samples(
                    *keyed,
                    times,
                    offsets,
                    source,
                    order,
                    held,
                    budget=budget,
                    min_interval=1.0 / 4096,
                )
                out += [r.times, r.offsets, r.deviation, r.values]
    return out


def convert_outputs():
    rng = np.random.default_rng(8)
    out = []
    counts = [2, 97, 150, 5]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    quats = np.concatenate([unit_rows(rng, c, 300) for c in counts])
    for src, so in REPS:
        values = ok.convert_rotation(quats, "quaternion", src, "xyz", so, offsets=offsets)
        out.append(values)
        for dst, do in REPS:
            out.append(ok.convert_rotation(values, src, dst, so, do, offsets=offsets))
        out.append(ok.convert_rotation(values, src, "fixed", so, "xyz"))
    return out


def fit_outputs():
    rng = np.random.default_rng(9)
    out = []
    counts = [97, 3, 200, 41]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    times = np.concatenate([1.0 + 0.25 * np.arange(c) for c in counts])
    for spread in (30, 300):
        quats = np.concatenate([unit_rows(rng, c, spread) for c in counts])
        for rep, order in REPS:
            values = ok.convert_rotation(quats, "quaternion", rep, "xyz", order, offsets=offsets)
            for tolerance in (1e-4, 1e-3, 1e-2):
                required = (times == np.round(times)) & (rng.random(len(times)) < 0.2)
                constant = required & (rng.random(len(times)) < 0.1)
                r = ok.fit_keys(
                    times,
                    values,
                    rep,
                    order,
                    tolerance,
                    required=required,
                    constant=constant,
                    min_spacing=0.01,
                    offsets=offsets,
                )
                out += [r.times, r.values, r.constant, r.handle_left, r.handle_right]
                out += [r.max_error, r.offsets]
            one = ok.fit_keys(times[:97], values[:97], rep, order, 1e-3)
            out += [one.times, one.values, one.handle_left, one.handle_right]
            out.append(np.array([one.max_error]))
    return out


@pytest.mark.parametrize(
    "call, outputs",
    [
        ("refine_source_samples", refine_outputs),
        ("convert_rotation", convert_outputs),
        ("fit_keys", fit_outputs),
    ],
)
def test_outputs_are_the_recorded_bits(call, outputs):
    assert digest(outputs()) == DIGESTS[call]
