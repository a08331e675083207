"""The module's names, structured errors, named results and calls with many owners.

- InputError is a ValueError with .function, .argument, .index (the first offending element as
  passed, flat) and .owner (calls with offsets=); the message is as before.
- METHODS, INTERPOLATION_METHODS, REPRESENTATIONS, ORDERS and ORTHO_METHODS are exactly the names
  the functions accept, in their tables' order; any other name is refused with the list.
- Results are named (BakeResult, FitResult, OrthonormalizeResult, SampleTimes), read-only, not
  tuples.
- offsets=: every owner's rows of a batched call are bit for bit its one-owner call; an error
  names the first bad row over all owners and its owner.
"""

import itertools

import numpy as np
import orientkit_native as ok
import pytest

WIDTH = {"quaternion": 4, "axis_angle": 4, "fixed": 3, "euler": 3}
QUAT = [[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, -0.5, 0.5]]


def raised(f):
    with pytest.raises(ok.InputError) as info:
        f()
    return info.value


def attributes(e):
    return e.function, e.argument, e.index, e.owner


# --- InputError ---------------------------------------------------------------------------


def test_input_error_is_a_value_error_of_the_module():
    assert issubclass(ok.InputError, ValueError)
    assert ok.InputError.__module__ == "orientkit_native"
    e = raised(lambda: ok.quat_normalize([1, 0, 0, 0.0, 0]))
    assert isinstance(e, ValueError)


@pytest.mark.parametrize(
    ("call", "expected", "text"),
    [
        (
            lambda: ok.quat_normalize(np.array([QUAT[0]] * 3 + [[0.0] * 4, [np.nan] * 4])),
            ("quat_normalize", "q", 3, None),
            "quat_normalize: zero quaternion in q at index 3",
        ),
        # N-D batch: the index attribute is flat, the message names it in the leading shape.
        (
            lambda: ok.quat_inverse(
                np.where(np.arange(6)[:, None] == 5, 0.0, 1.0).reshape(2, 3, 1) * np.ones(4)
            ),
            ("quat_inverse", "q", 5, None),
            "quat_inverse: zero quaternion in q at index (1, 2)",
        ),
        (
            lambda: ok.slerp(QUAT * 2, [QUAT[1], QUAT[1], [0, 0, 0, 0], QUAT[1]], 0.5),
            ("slerp", "q1", 2, None),
            "slerp: zero quaternion in q1 at index 2",
        ),
        (
            lambda: ok.interpolate([0.0, 1.0, 1.0, 2.0], QUAT * 2, [0.5]),
            ("interpolate", "key_times", 2, None),
            "interpolate: key times must be strictly increasing in key_times at index 2",
        ),
        (
            lambda: ok.orthonormalize_scaled(np.stack([np.eye(3), np.zeros((3, 3))])),
            ("orthonormalize_scaled", "m", 1, None),
            "orthonormalize_scaled: zero column in m at index 1",
        ),
        (
            lambda: ok.bake_rotation([0.0, 1.0, 2.0], [QUAT[0], QUAT[1], [0, 0, 0, 0]]),
            ("bake_rotation", "key_values", 2, None),
            "bake_rotation: zero quaternion in key_values at index 2",
        ),
        (
            lambda: ok.fit_keys([0.0, 1.0, 2.0], [QUAT[0], [np.inf, 0, 0, 0], QUAT[1]]),
            ("fit_keys", "values", 1, None),
            "fit_keys: non-finite value in values at index 1",
        ),
        (
            lambda: ok.fit_keys([0.0, 1.0], QUAT, required=[1.0, np.nan]),
            ("fit_keys", "required", 1, None),
            "fit_keys: flag is NaN (neither true nor false) in required at index 1",
        ),
        # Arguments that are not arrays: no index.
        (
            lambda: ok.bake_rotation([0.0, 1.0], QUAT, method="cubic"),
            ("bake_rotation", "method", None, None),
            "bake_rotation: invalid method 'cubic' (one of 'slerp', 'squad', 'nlerp', 'euler', "
            "'axis_angle', 'expmap')",
        ),
        (
            lambda: ok.bake_rotation([0.0, 1.0], QUAT, step=0.0),
            ("bake_rotation", "step", None, None),
            "bake_rotation: step must be a positive finite number in step at index 0",
        ),
        (
            lambda: ok.fit_keys([0.0, 1.0], QUAT, tolerance=-1.0),
            ("fit_keys", "tolerance", None, None),
            "fit_keys: tolerance must be a positive finite angle in tolerance at index 0",
        ),
        (
            lambda: ok.convert_rotation(QUAT, "quaternion", "matrix"),
            ("convert_rotation", "target", None, None),
            "convert_rotation: invalid representation 'matrix' (one of 'quaternion', "
            "'axis_angle', 'fixed', 'euler')",
        ),
        (
            lambda: ok.convert_rotation(QUAT, "quaternion", "euler", target_order="xxy"),
            ("convert_rotation", "target_order", None, None),
            "convert_rotation: invalid order 'xxy' (one of xyz xzy yxz yzx zxy zyx xyx xzx yxy "
            "yzy zxz zyz, lower case)",
        ),
        (
            lambda: ok.angles_from_quat(QUAT, "xyz", "intrinsic"),
            ("angles_from_quat", "kind", None, None),
            "angles_from_quat: invalid kind 'intrinsic' (one of 'fixed', 'euler')",
        ),
        (
            lambda: ok.orthonormalize_scaled(np.eye(3), scale_tolerance=-1.0),
            ("orthonormalize_scaled", "scale_tolerance", None, None),
            "orthonormalize_scaled: scale_tolerance must be >= 0 (or inf)",
        ),
        (
            lambda: ok.quat_multiply(np.ones((2, 4)), np.ones((3, 4))),
            ("quat_multiply", None, None, None),
            "quat_multiply: shapes do not broadcast: leading dimensions a (2,), b (3,)",
        ),
        (
            lambda: ok.bake_rotation([0.0, 1.0], [[1.0, 0, 0]] * 2),
            ("bake_rotation", "key_values", None, None),
            "bake_rotation: key_values must have shape (..., 4), got (2, 3)",
        ),
    ],
)
def test_input_error_attributes(call, expected, text):
    e = raised(call)
    assert attributes(e) == expected
    assert str(e) == text


# --- names --------------------------------------------------------------------------------


def accepted(call, names):
    refused = []
    for name in names:
        try:
            call(name)
        except ok.InputError:
            refused.append(name)
    return refused


NAME_CASES = {
    "METHODS": lambda n: ok.bake_rotation([0.0, 1.0], QUAT, method=n),
    "INTERPOLATION_METHODS": lambda n: ok.interpolate([0.0, 1.0], QUAT, [0.5], method=n),
    "REPRESENTATIONS": lambda n: ok.convert_rotation(QUAT, "quaternion", n),
    "ORDERS": lambda n: ok.quat_from_angles([0.1, 0.2, 0.3], order=n),
    "ORTHO_METHODS": lambda n: ok.orthonormalize(np.eye(3), method=n),
}


def test_name_dicts_in_table_order():
    assert list(ok.METHODS) == ["slerp", "squad", "nlerp", "euler", "axis_angle", "expmap"]
    assert list(ok.INTERPOLATION_METHODS) == ["slerp", "squad", "nlerp"]
    assert list(ok.REPRESENTATIONS) == ["quaternion", "axis_angle", "fixed", "euler"]
    assert list(ok.ORTHO_METHODS) == ["nearest", "cross"]
    valid = ["".join(p) for p in itertools.product("xyz", repeat=3) if p[0] != p[1] != p[2]]
    assert sorted(ok.ORDERS) == sorted(valid) and len(valid) == 12
    for name in NAME_CASES:
        for key, description in getattr(ok, name).items():
            assert isinstance(key, str) and key == key.lower()
            assert isinstance(description, str) and len(description) > 10, (name, key)


@pytest.mark.parametrize("name", sorted(NAME_CASES))
def test_name_dicts_are_what_the_functions_accept(name):
    names = getattr(ok, name)
    call = NAME_CASES[name]
    assert accepted(call, names) == []
    # Every other spelling is refused, and the refusal lists every name.
    others = ["", "SLERP", "Nearest", "quat", "xyz ", "zzz", "cubic", "matrix", "XYZ"]
    others += ["".join(p) for p in itertools.product("xyz", repeat=3)]
    others += [n for d in NAME_CASES if d != name for n in getattr(ok, d)]
    for other in sorted(set(others) - set(names)):
        e = raised(lambda o=other: call(o))
        assert e.index is None and e.owner is None
        assert f"'{other}'" in str(e)
        for n in names:
            assert n in str(e), (other, str(e))


def test_bake_accepts_every_representation_and_method():
    for representation, method in itertools.product(ok.REPRESENTATIONS, ok.METHODS):
        keys = ok.convert_rotation(QUAT, "quaternion", representation)
        baked = ok.bake_rotation([0.0, 2.0], keys, representation, method=method)
        assert baked.values.shape == (3, WIDTH[representation])
    for method in ok.ORTHO_METHODS:
        assert ok.orthonormalize_scaled(np.eye(3), method).matrices.shape == (3, 3)


# --- named results ------------------------------------------------------------------------


def test_results_are_named_and_read_only():
    baked = ok.bake_rotation([0.0, 2.0], QUAT, step=0.5)
    fit = ok.fit_keys(baked.times, baked.values)
    repaired = ok.orthonormalize_scaled(np.eye(3) * 2)
    assert type(baked).__name__ == "BakeResult" and type(fit).__name__ == "FitResult"
    assert type(repaired).__name__ == "OrthonormalizeResult"
    np.testing.assert_array_equal(baked.times, [0.0, 0.5, 1.0, 1.5, 2.0])
    assert baked.offsets.dtype == np.int64
    np.testing.assert_array_equal(baked.offsets, [0, 5])
    np.testing.assert_array_equal(fit.offsets, [0, len(fit.times)])
    assert isinstance(fit.max_error, float)
    np.testing.assert_array_equal(repaired.matrices, np.eye(3) * 2)
    assert repaired.columns_reset.dtype == np.int32 and repaired.columns_reset == 0
    for result, field in ((baked, "times"), (fit, "max_error"), (repaired, "matrices")):
        with pytest.raises(AttributeError):
            setattr(result, field, None)
        with pytest.raises(TypeError):
            _, _, _ = result
    assert "BakeResult(times=array(5,) float64" in repr(baked)
    assert ok.bake_sample_times([0.0, 1.0]).shape == (2,)  # an array without offsets


# --- many owners in one call ------------------------------------------------------------------


def owners_keys(rng, representation, n):
    """n owners of 1 to 6 keys each: (times, values, offsets) of them all."""
    counts = rng.integers(1, 7, n)
    times, values = [], []
    for k in counts:
        t = np.cumsum(rng.uniform(0.3, 6.0, k)) + rng.uniform(-5, 5)
        q = rng.normal(size=(k, 4))
        if representation == "axis_angle":
            v = ok.convert_rotation(q, "quaternion", "axis_angle")
            v[:, 0] *= rng.choice([1.0, 3.0], k)  # some keyed turns beyond a half turn
        elif representation in ("fixed", "euler"):
            v = rng.uniform(-4.0, 4.0, (k, 3))
        else:
            v = q
        times.append(t)
        values.append(v)
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return times, values, offsets


def rows(a, offsets, j):
    return a[offsets[j] : offsets[j + 1]]


def assert_same_arrays(got, want):
    got, want = np.asarray(got), np.asarray(want)
    assert got.dtype == want.dtype and got.shape == want.shape
    np.testing.assert_array_equal(got, want)


BATCH_CASES = [
    ("quaternion", "slerp"),
    ("quaternion", "squad"),
    ("quaternion", "nlerp"),
    ("euler", "slerp"),
    ("fixed", "squad"),
    ("euler", "euler"),
    ("axis_angle", "slerp"),
    ("axis_angle", "axis_angle"),
    ("fixed", "expmap"),
]


@pytest.mark.parametrize("options", ["plain", "stepped", "range", "curves"])
@pytest.mark.parametrize(("representation", "method"), BATCH_CASES)
def test_batched_bake_is_each_owners_bake(representation, method, options):
    rng = np.random.default_rng(abs(hash((representation, method, options))) % 2**32)
    n = 7
    times, values, offsets = owners_keys(rng, representation, n)
    step = 0.5
    common = dict(representation=representation, order="zxy", method=method, step=step)
    per_owner = [dict() for _ in range(n)]
    batched = dict(common, offsets=offsets)
    if options == "stepped":
        flags = [rng.random(len(t) - 1) < 0.4 for t in times]
        for j in range(n):
            per_owner[j]["stepped"] = flags[j]
        batched["stepped"] = np.concatenate(flags)
    if options == "range":
        start = np.array([t[0] - rng.uniform(0, 3) for t in times])
        end = np.array([t[-1] + rng.uniform(0, 3) for t in times])
        for j in range(n):
            per_owner[j].update(start=start[j], end=end[j])
        batched.update(start=start, end=end)
    if options == "curves":
        curves = []
        for j in range(n):
            s = ok.bake_sample_times(times[j], step)
            c = np.stack(
                [np.interp(s, times[j], values[j][:, i]) for i in range(values[j].shape[1])], 1
            )
            c += rng.normal(scale=0.05, size=c.shape)
            curves.append(c)
            per_owner[j]["curve_values"] = c
        batched["curve_values"] = np.concatenate(curves)
    result = ok.bake_rotation(np.concatenate(times), np.concatenate(values), **batched)
    assert result.offsets.dtype == np.int64 and result.offsets.shape == (n + 1,)
    assert result.offsets[0] == 0 and result.offsets[-1] == len(result.times)
    for j in range(n):
        one = ok.bake_rotation(times[j], values[j], **common, **per_owner[j])
        assert_same_arrays(rows(result.times, result.offsets, j), one.times)
        assert_same_arrays(rows(result.values, result.offsets, j), one.values)
        assert_same_arrays(rows(result.constant, result.offsets, j), one.constant)
    # The sample times of a batched call are each owner's too.
    sampled = ok.bake_sample_times(
        np.concatenate(times),
        step,
        start=batched.get("start"),
        end=batched.get("end"),
        stepped=batched.get("stepped"),
        offsets=offsets,
    )
    assert type(sampled).__name__ == "SampleTimes"
    assert_same_arrays(sampled.times, result.times)
    assert_same_arrays(sampled.offsets, result.offsets)


@pytest.mark.parametrize(("representation", "method"), BATCH_CASES[::2])
def test_batched_bake_is_bit_identical_on_any_thread_count(representation, method):
    """Every thread count bakes each owner's rows exactly as one thread does, stepped segments
    and per-owner ranges included; the lowest failing owner's error whatever the thread count,
    also where a higher owner's range fails before any owner is baked."""
    rng = np.random.default_rng(abs(hash((representation, method, "threads"))) % 2**32)
    n = 40
    times, values, offsets = owners_keys(rng, representation, n)
    kwargs = dict(
        representation=representation,
        order="yzx",
        method=method,
        step=0.25,
        stepped=np.concatenate([rng.random(len(t) - 1) < 0.3 for t in times]),
        start=np.array([t[0] - rng.uniform(0, 2) for t in times]),
        end=np.array([t[-1] + rng.uniform(0, 2) for t in times]),
        offsets=offsets,
    )
    key_times, key_values = np.concatenate(times), np.concatenate(values)
    one = ok.bake_rotation(key_times, key_values, threads=1, **kwargs)
    for threads in (2, 3, 8, 0):
        got = ok.bake_rotation(key_times, key_values, threads=threads, **kwargs)
        for field in ("times", "values", "constant", "offsets"):
            a, b = getattr(got, field), getattr(one, field)
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), f"{field}, {threads}"
    bad = key_values.copy()
    bad[offsets[10] - 1] = np.nan  # owner 9's last key
    bad[offsets[30]] = np.nan  # owner 30's first key
    late_end = kwargs["end"].copy()
    late_end[20] = kwargs["start"][20] - 1.0  # owner 20's range is empty
    for threads in (1, 2, 8):
        for end in (kwargs["end"], late_end):
            case = dict(kwargs, end=end, threads=threads)
            e = raised(lambda case=case: ok.bake_rotation(key_times, bad, **case))
            assert attributes(e) == ("bake_rotation", "key_values", offsets[10] - 1, 9)
        case = dict(kwargs, end=late_end, threads=threads)
        e = raised(lambda case=case: ok.bake_rotation(key_times, key_values, **case))
        assert attributes(e) == ("bake_rotation", "end", 20, 20)
    e = raised(lambda: ok.bake_rotation(key_times, key_values, threads=-1, **kwargs))
    assert attributes(e)[:2] == ("bake_rotation", "threads")


def test_batched_start_and_end_numbers_apply_to_every_owner():
    rng = np.random.default_rng(4)
    times, values, offsets = owners_keys(rng, "quaternion", 4)
    lo = min(t[0] for t in times) - 1.0
    result = ok.bake_rotation(
        np.concatenate(times), np.concatenate(values), start=lo, offsets=offsets
    )
    for j in range(4):
        one = ok.bake_rotation(times[j], values[j], start=lo)
        assert_same_arrays(rows(result.values, result.offsets, j), one.values)
        assert rows(result.times, result.offsets, j)[0] == lo


@pytest.mark.parametrize("representation", ["quaternion", "euler", "axis_angle"])
def test_batched_fit_is_each_owners_fit(representation):
    rng = np.random.default_rng(8)
    n = 5
    times, values, offsets = owners_keys(rng, representation, n)
    baked = ok.bake_rotation(
        np.concatenate(times), np.concatenate(values), representation, step=0.25, offsets=offsets
    )
    off = baked.offsets
    required = np.zeros(len(baked.times), dtype=bool)
    required[off[:-1]] = required[off[1:] - 1] = True
    required |= rng.random(len(required)) < 0.05
    tol = np.radians(0.05)
    fit = ok.fit_keys(
        baked.times,
        baked.values,
        representation,
        "xyz",
        tol,
        required=required,
        min_spacing=0.01,
        offsets=off,
    )
    assert fit.max_error.dtype == np.float64 and fit.max_error.shape == (n,)
    assert fit.offsets.shape == (n + 1,) and fit.offsets[-1] == len(fit.times)
    for j in range(n):
        one = ok.fit_keys(
            rows(baked.times, off, j),
            rows(baked.values, off, j),
            representation,
            "xyz",
            tol,
            required=rows(required, off, j),
            min_spacing=0.01,
        )
        for field in ("times", "values", "constant", "handle_left", "handle_right"):
            assert_same_arrays(rows(getattr(fit, field), fit.offsets, j), getattr(one, field))
        assert fit.max_error[j] == one.max_error


@pytest.mark.parametrize("tolerance", [0.0, np.radians(0.01)])
def test_batched_slerp_keys_is_each_owners_call(tolerance):
    rng = np.random.default_rng(9)
    n = 6
    times, values, offsets = owners_keys(rng, "quaternion", n)
    k = offsets[-1]
    slerp = rng.random(k) < 0.8
    keep = ~slerp & (rng.random(k) < 0.5)
    common = dict(tolerance=tolerance, min_spacing=0.01)
    result = ok.slerp_keys(
        np.concatenate(times), np.concatenate(values), slerp, keep, **common, offsets=offsets
    )
    assert result.offsets.dtype == np.int64 and result.offsets.shape == (n + 1,)
    assert result.offsets[-1] == len(result.times)
    assert result.flipped.shape == (k,) and result.segment_error.shape == (k - n,)
    for j in range(n):
        a, b = offsets[j], offsets[j + 1]
        one = ok.slerp_keys(times[j], values[j], slerp[a:b], keep[a:b], **common)
        for field in ("times", "values", "source", "slerp", "handle_left", "handle_right"):
            assert_same_arrays(rows(getattr(result, field), result.offsets, j), getattr(one, field))
        for field in ("free_left", "free_right"):
            assert_same_arrays(rows(getattr(result, field), result.offsets, j), getattr(one, field))
        assert_same_arrays(result.flipped[a:b], one.flipped)
        assert_same_arrays(result.segment_error[a - j : b - j - 1], one.segment_error)
    assert_same_arrays(ok.slerp_keys(times[0], values[0]).offsets, np.array([0, len(times[0])]))


def test_batched_slerp_keys_errors_name_the_global_row_and_its_owner():
    times = np.array([0.0, 1.0, 2.0, 10.0, 11.0])
    values = np.tile(QUAT[1], (5, 1))
    values[4] = 0.0
    e = raised(lambda: ok.slerp_keys(times, values, offsets=[0, 3, 5]))
    assert attributes(e) == ("slerp_keys", "key_quats", 4, 1)
    e = raised(lambda: ok.slerp_keys(times, np.tile(QUAT[1], (5, 1)), offsets=[0, 3, 4]))
    assert attributes(e)[:2] == ("slerp_keys", "offsets")


def test_batched_errors_name_the_global_row_and_its_owner():
    times = np.array([0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 13.0, 20.0])
    values = np.tile(QUAT[1], (8, 1))
    offsets = [0, 3, 7, 8]
    bad = values.copy()
    bad[5] = 0.0
    e = raised(lambda: ok.bake_rotation(times, bad, offsets=offsets))
    assert attributes(e) == ("bake_rotation", "key_values", 5, 1)
    assert str(e) == "bake_rotation: zero quaternion in key_values at index 5 (owner 1)"
    # Key times out of order inside owner 2 (its first row is 7); owners may start earlier
    # than the owner before ends.
    late = times.copy()
    late[7] = -5.0
    late_values = np.tile(QUAT[1], (9, 1))
    e = raised(lambda: ok.bake_rotation(np.append(late, -6.0), late_values, offsets=[0, 3, 7, 9]))
    assert attributes(e) == ("bake_rotation", "key_times", 8, 2)
    # stepped rows are counted in the (K - O,) array as passed: owner 1's flags are rows 2..4.
    e = raised(
        lambda: ok.bake_rotation(times, values, stepped=[0, 0, 0, 0.0, np.nan], offsets=offsets)
    )
    assert attributes(e) == ("bake_rotation", "stepped", 4, None)
    e = raised(lambda: ok.bake_rotation(times, values, stepped=[0] * 4, offsets=offsets))
    assert attributes(e) == ("bake_rotation", "stepped", None, None)
    # curve_values rows are the owners' samples concatenated: owner 1's start at row 3.
    s = len(ok.bake_sample_times(times, offsets=offsets).times)
    curves = np.tile(QUAT[0], (s, 1))
    curves[4] = np.nan
    e = raised(lambda: ok.bake_rotation(times, values, curve_values=curves, offsets=offsets))
    assert attributes(e) == ("bake_rotation", "curve_values", 4, 1)
    e = raised(lambda: ok.bake_rotation(times, values, curve_values=curves[:-1], offsets=offsets))
    assert attributes(e)[:2] == ("bake_rotation", "curve_values")
    # Per-owner ranges: the owner's row of start/end; a number argument: the owner alone.
    e = raised(lambda: ok.bake_rotation(times, values, end=[5.0, 5.0, 30.0], offsets=offsets))
    assert attributes(e) == ("bake_rotation", "end", 1, 1)
    e = raised(lambda: ok.bake_rotation(times, values, start=[0, 0, 0, 0], offsets=offsets))
    assert attributes(e) == ("bake_rotation", "start", None, None)
    e = raised(lambda: ok.bake_rotation(times, values, step=-1.0, offsets=offsets))
    assert attributes(e) == ("bake_rotation", "step", None, 0)
    # fit_keys: rows of times/values/flags over all curves.
    t = np.array([0.0, 1.0, 2.0, 0.0, 1.0, 1.0])
    e = raised(lambda: ok.fit_keys(t, np.tile(QUAT[0], (6, 1)), offsets=[0, 3, 6]))
    assert attributes(e) == ("fit_keys", "times", 5, 1)
    assert str(e) == "fit_keys: key times must be strictly increasing in times at index 5 (owner 1)"
    e = raised(lambda: ok.bake_sample_times(times, step=1e-9, offsets=offsets))
    assert attributes(e) == ("bake_sample_times", "step", None, 0)


@pytest.mark.parametrize(
    ("offsets", "index"),
    [
        ([1, 3, 8], 0),  # not starting at 0
        ([0, 3, 3, 8], 2),  # an owner without keys
        ([0, 5, 3, 8], 2),  # decreasing
        ([0, 3, 7], 2),  # not ending at K = 8
        ([0, 3, 9], 2),
        ([0, 8.0], None),  # not integers
        ([[0, 8]], None),  # not one-dimensional
        ([0], None),  # no owner
        ("0 8", None),
    ],
)
def test_offsets_are_checked(offsets, index):
    times = np.arange(8.0)
    for call in (
        lambda: ok.bake_rotation(times, np.tile(QUAT[0], (8, 1)), offsets=offsets),
        lambda: ok.bake_sample_times(times, offsets=offsets),
        lambda: ok.fit_keys(times, np.tile(QUAT[0], (8, 1)), offsets=offsets),
    ):
        e = raised(call)
        assert e.argument == "offsets" and e.index == index and e.owner is None, str(e)
