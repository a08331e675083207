"""evaluate_keyed_curves and convert_rotation(offsets=) through the Python API: the array
conversions and errors of the binding, against closed forms (linear and thirds-handle Bezier
segments) and the one-owner calls. (Blender's own evaluation is the oracle in tests/blender.)"""

import numpy as np
import orientkit_native as ok
import pytest
from scipy.spatial.transform import Rotation, Slerp


def bezier_thirds(t0, t1, y):
    """One Bezier segment with its time handles at the thirds: co, handles, interpolation."""
    d = t1 - t0
    co = np.array([[t0, y[0]], [t1, y[3]]], dtype=np.float32)
    left = np.array([[t0 - d / 3, y[0]], [t1 - d / 3, y[2]]], dtype=np.float32)
    right = np.array([[t0 + d / 3, y[1]], [t1 + d / 3, y[3]]], dtype=np.float32)
    return co, left, right, np.array([2, 2], dtype=np.int32)


def test_bezier_thirds_and_linear_against_closed_forms():
    y = [0.5, 2.0, -1.0, 1.5]
    co, left, right, modes = bezier_thirds(2.0, 8.0, y)
    linear = np.array([[0.0, 1.0], [4.0, 3.0]], dtype=np.float32)
    times = np.linspace(2.0, 8.0, 31)
    lin_times = np.array([-1.0, 1.0, 3.0, 9.0])
    out = ok.evaluate_keyed_curves(
        np.concatenate([co, linear]),
        np.concatenate([left, linear]),
        np.concatenate([right, linear]),
        np.concatenate([modes, [1, 1]]),
        [0, 2, 4],
        np.concatenate([times, lin_times]),
        [0, len(times), len(times) + 4],
    )
    u = (times - 2.0) / 6.0
    w = 1.0 - u
    expected = w**3 * y[0] + 3 * w * w * u * y[1] + 3 * w * u * u * y[2] + u**3 * y[3]
    assert out.dtype == np.float64 and out.shape == (35,)
    np.testing.assert_allclose(out[:31], expected, atol=1e-5)
    np.testing.assert_allclose(out[31:], [1.0, 1.5, 2.5, 3.0], atol=1e-6)


def test_evaluate_errors_name_the_argument_and_index():
    co, left, right, modes = bezier_thirds(0.0, 1.0, [0, 0, 0, 0])
    with pytest.raises(ok.InputError) as info:
        ok.evaluate_keyed_curves(co, left, right, np.array([2, 5]), [0, 2], [0.5], [0, 1])
    assert (info.value.argument, info.value.index) == ("interpolation", 1)
    with pytest.raises(ok.InputError) as info:
        ok.evaluate_keyed_curves(co, left, right, modes, [0, 2], [np.nan], [0, 1])
    assert (info.value.argument, info.value.index) == ("times", 0)
    with pytest.raises(ok.InputError, match="time_offsets"):
        ok.evaluate_keyed_curves(co, left, right, modes, [0, 1, 2], [0.5], [0, 1])
    with pytest.raises(ok.InputError, match="same K"):
        ok.evaluate_keyed_curves(co, left[:1], right, modes, [0, 2], [0.5], [0, 1])


def test_convert_rotation_offsets_is_each_owner_alone():
    q = Rotation.random(12, random_state=4).as_quat()[:, [3, 0, 1, 2]]
    offsets = np.array([0, 5, 6, 12])
    together = ok.convert_rotation(q, "quaternion", "fixed", "xyz", "zxy", offsets=offsets)
    for start, end in zip(offsets[:-1], offsets[1:], strict=True):
        alone = ok.convert_rotation(q[start:end], "quaternion", "fixed", "xyz", "zxy")
        np.testing.assert_array_equal(together[start:end], alone)
    q[7] = 0.0
    with pytest.raises(ok.InputError) as info:
        ok.convert_rotation(q, "quaternion", "fixed", offsets=offsets)
    assert (info.value.argument, info.value.index, info.value.owner) == ("values", 7, 2)


def euler_scene(seed):
    """Two owners of three fixed-xyz angle curves each, Bezier keys with general handles at
    frames 1, 4, 9, 12 (turns up to ~170° between keys), times every quarter frame."""
    rng = np.random.default_rng(seed)
    frames = np.array([1.0, 4.0, 9.0, 12.0])
    co, left, right = [], [], []
    for _ in range(6):
        values = rng.uniform(-2.5, 2.5, len(frames))
        lt = rng.uniform(0.2, 0.9, len(frames))
        rt = rng.uniform(0.2, 0.9, len(frames))
        co.append(np.column_stack([frames, values]))
        left.append(np.column_stack([frames - lt, values - rng.normal(size=len(frames)) * lt]))
        right.append(np.column_stack([frames + rt, values + rng.normal(size=len(frames)) * rt]))
    arrays = [np.concatenate(a).astype(np.float32) for a in (co, left, right)]
    modes = np.full(6 * len(frames), 2, dtype=np.int32)
    offsets = np.arange(0, 6 * len(frames) + 1, len(frames))
    times = np.arange(1.0, 12.125, 0.25)
    return arrays, modes, offsets, times


def test_refine_source_samples_bounds_the_playback_against_scipy_slerp():
    (co, left, right), modes, offsets, times = euler_scene(3)
    budget = np.radians(0.01)
    out = ok.refine_source_samples(
        co,
        left,
        right,
        modes,
        offsets,
        np.concatenate([times, times]),
        [0, len(times), 2 * len(times)],
        "fixed",
        "xyz",
        budget=budget,
        min_interval=1.0 / 4096,
    )
    assert out.offsets.dtype == np.int64 and out.deviation.shape == (2,)
    assert (out.deviation <= budget).all()
    rng = np.random.default_rng(0)
    for j in range(2):
        refined = out.times[out.offsets[j] : out.offsets[j + 1]]
        assert np.isin(times, refined).all() and (np.diff(refined) > 0).all()
        probe = np.sort(rng.uniform(refined[0], refined[-1], 4000))

        def played(t, j=j):
            angles = np.column_stack(
                [
                    ok.evaluate_keyed_curves(
                        co[offsets[c] : offsets[c + 1]],
                        left[offsets[c] : offsets[c + 1]],
                        right[offsets[c] : offsets[c + 1]],
                        modes[offsets[c] : offsets[c + 1]],
                        [0, offsets[c + 1] - offsets[c]],
                        t,
                        [0, len(t)],
                    )
                    for c in range(3 * j, 3 * j + 3)
                ]
            )
            return Rotation.from_euler("xyz", angles)

        reference = Slerp(refined, played(refined))(probe)
        seen = (played(probe) * reference.inv()).magnitude().max()
        assert seen <= out.deviation[j] + 1e-12
        assert seen >= out.deviation[j] / 20  # the bound is not idle


def test_refine_source_samples_errors_name_what_and_where():
    (co, left, right), modes, offsets, times = euler_scene(1)
    both = np.concatenate([times, times])
    with pytest.raises(ok.InputError) as info:
        ok.refine_source_samples(
            co,
            left,
            right,
            modes,
            offsets,
            both,
            [0, len(both)],
            "fixed",
            budget=1e-3,
            min_interval=0.01,
        )
    assert info.value.argument == "offsets" and "refine_source_samples" in str(info.value)
    bad = both.copy()
    bad[len(times) + 2] = bad[len(times) + 1]
    with pytest.raises(ok.InputError) as info:
        ok.refine_source_samples(
            co,
            left,
            right,
            modes,
            offsets,
            bad,
            [0, len(times), len(bad)],
            "fixed",
            budget=1e-3,
            min_interval=0.01,
        )
    assert (info.value.argument, info.value.index, info.value.owner) == (
        "times",
        len(times) + 2,
        1,
    )
    with pytest.raises(ok.InputError) as info:
        ok.refine_source_samples(
            co,
            left,
            right,
            modes,
            offsets,
            both,
            [0, len(times), len(both)],
            "fixed",
            budget=0.0,
            min_interval=0.01,
        )
    assert info.value.argument == "budget"
    with pytest.raises(ok.InputError, match="held"):
        ok.refine_source_samples(
            co,
            left,
            right,
            modes,
            offsets,
            both,
            [0, len(times), len(both)],
            "fixed",
            held=[1, 0],
            budget=1e-3,
            min_interval=0.01,
        )


def random_batch(seed, owners):
    """`owners` owners of random keyed quaternion curves (4 channels, 3 to 8 Bezier keys with
    general handles each) and check times every quarter frame over each owner's keys."""
    rng = np.random.default_rng(seed)
    co, left, right, times, time_counts, curve_counts = [], [], [], [], [], []
    for _ in range(owners):
        n = int(rng.integers(3, 9))
        frames = np.cumsum(rng.uniform(2.0, 12.0, n))
        for _ in range(4):
            values = rng.uniform(-1.0, 1.0, n)
            lt, rt = rng.uniform(0.2, 0.9, n), rng.uniform(0.2, 0.9, n)
            co.append(np.column_stack([frames, values]))
            left.append(np.column_stack([frames - lt, values - rng.normal(size=n) * lt]))
            right.append(np.column_stack([frames + rt, values + rng.normal(size=n) * rt]))
            curve_counts.append(n)
        t = np.arange(frames[0], frames[-1] + 0.125, 0.25)
        times.append(t)
        time_counts.append(len(t))
    arrays = [np.concatenate(a).astype(np.float32) for a in (co, left, right)]
    modes = np.full(len(arrays[0]), 2, dtype=np.int32)
    curve_offsets = np.concatenate([[0], np.cumsum(curve_counts)])
    time_offsets = np.concatenate([[0], np.cumsum(time_counts)])
    return arrays, modes, curve_offsets, np.concatenate(times), time_offsets


def played_quats(co, left, right, modes, curve_offsets, refined):
    """The 4 curves of each owner (curves 4j..4j+3) at its refined times, as (S, 4) rows."""
    per_owner = [
        refined.times[refined.offsets[j] : refined.offsets[j + 1]]
        for j in range(len(refined.offsets) - 1)
    ]
    times = np.concatenate([t for t in per_owner for _ in range(4)])
    counts = [len(t) for t in per_owner for _ in range(4)]
    values = ok.evaluate_keyed_curves(
        co, left, right, modes, curve_offsets, times, np.concatenate([[0], np.cumsum(counts)])
    )
    rows, at = [], 0
    for t in per_owner:
        rows.append(values[at : at + 4 * len(t)].reshape(4, len(t)).T)
        at += 4 * len(t)
    return np.concatenate(rows)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_calls_are_bit_identical_on_any_thread_count(seed):
    """refine_source_samples, convert_rotation and fit_keys over many owners: every thread count
    gives exactly the one-thread result (owner j's rows computed alone, concatenated in order);
    the lowest failing owner's error whatever the thread count; a negative count refused."""
    (co, left, right), modes, curve_offsets, times, time_offsets = random_batch(seed, 37)
    results = {}
    for threads in (1, 2, 3, 8, 0):
        refined = ok.refine_source_samples(
            co,
            left,
            right,
            modes,
            curve_offsets,
            times,
            time_offsets,
            "quaternion",
            budget=np.radians(0.02),
            min_interval=1.0 / 4096,
            threads=threads,
        )
        quats = played_quats(co, left, right, modes, curve_offsets, refined)
        # The refinement's values are evaluate_keyed_curves' at its times, bit for bit.
        assert refined.values.tobytes() == quats.tobytes()
        euler = ok.convert_rotation(
            quats, "quaternion", "fixed", "xyz", "zyx", offsets=refined.offsets, threads=threads
        )
        fit = ok.fit_keys(
            refined.times,
            euler,
            "fixed",
            "zyx",
            np.radians(0.05),
            min_spacing=0.01,
            offsets=refined.offsets,
            threads=threads,
        )
        results[threads] = (refined, euler, fit)
    one = results[1]
    for threads, (refined, euler, fit) in results.items():
        for a, b in (
            (refined.times, one[0].times),
            (refined.offsets, one[0].offsets),
            (refined.deviation, one[0].deviation),
            (euler, one[1]),
        ):
            assert a.tobytes() == b.tobytes(), f"{threads} threads"
        for field in ("times", "values", "constant", "handle_left", "handle_right", "max_error"):
            a, b = np.asarray(getattr(fit, field)), np.asarray(getattr(one[2], field))
            assert a.tobytes() == b.tobytes(), f"{field}, {threads} threads"
    q = played_quats(co, left, right, modes, curve_offsets, one[0])
    q[[one[0].offsets[5] + 3, one[0].offsets[20] + 1]] = 0.0  # owners 5 and 20: zero quaternions
    for threads in (1, 2, 8):
        with pytest.raises(ok.InputError) as info:
            ok.convert_rotation(q, "quaternion", "fixed", offsets=one[0].offsets, threads=threads)
        assert (info.value.owner, info.value.index) == (5, one[0].offsets[5] + 3)
    with pytest.raises(ok.InputError) as info:
        ok.fit_keys(one[0].times, one[1], "fixed", offsets=one[0].offsets, threads=-1)
    assert info.value.argument == "threads"
