"""Hypothesis fuzz of every orientkit_native function against the error contract (DESIGN "Python
API of the native module"): every call returns finite, valid float64 output (unit quaternions,
rotation matrices with det +1, angles in their ranges, increasing times) or raises ValueError
naming the function; never a NaN, never a crash, never a hang.

Inputs: random leading shapes (none, empty, zero-size), dtypes (float32, float64, ints, bools;
object and str arrays must be refused), memory layouts (Fortran order, strides, negative strides,
unaligned and read-only buffers, broadcast views, nested lists), and values: NaN, ±inf,
denormals, 1e300, zeros, zero quaternions, gimbal lock, rank-1 and singular matrices,
reflections. Examples are small and bake ranges are bounded (at most a few thousand samples), so
the file runs in seconds.

No input class is excused. The end of the file checks the values at the edges of the double
range (and the other inputs docs/reliability.md tables) one small input each.
"""

import math
import os

import numpy as np
import orientkit_native as ok
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

# The names each argument accepts, from the module (test_api.py checks them against the parsers).
ORDERS = tuple(ok.ORDERS)
REPRESENTATIONS = tuple(ok.REPRESENTATIONS)
WIDTH = {"quaternion": 4, "axis_angle": 4, "fixed": 3, "euler": 3}
BAKE_METHODS = tuple(ok.METHODS)
MAX = float(np.finfo(float).max)
FLOAT32_MAX = float(np.finfo(np.float32).max)
UNIT_TOL = 1e-9
# Examples per test: the whole file stays well under 30 s; `make fuzz` sets more.
EXAMPLES = int(os.environ.get("ORIENTKIT_FUZZ_EXAMPLES", "60"))

SPECIAL = (
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    math.pi / 2,
    -math.pi / 2,
    math.pi,
    -math.pi,
    2 * math.pi,
    4 * math.pi,
    1e-8,
    1e-16,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1e-300,
    -1e-300,
    1e300,
    -1e300,
    1e154,
    1e-154,
    MAX,
    -MAX,
    math.nan,
    math.inf,
    -math.inf,
)
FINITE_SPECIAL = tuple(x for x in SPECIAL if math.isfinite(x))


def numbers(finite=False):
    return st.one_of(
        st.sampled_from(FINITE_SPECIAL if finite else SPECIAL),
        st.floats(-8.0, 8.0),
        st.floats(allow_nan=not finite, allow_infinity=not finite),
    )


@pytest.fixture(autouse=True)
def quiet_numpy():
    # Inputs and checks overflow on purpose (1e300 squared); numpy's warnings are errors here.
    with np.errstate(all="ignore"):
        yield


lead_shapes = st.lists(st.integers(0, 3), max_size=3).map(tuple)
SCALES = (1.0, 0.5, 3.0, 1e-300, 5e-324, 1e-154, 1e154, 1e300)


def extreme(*arrays):
    """Whether any value is beyond ~1e±150 (where most edge cases of the double range lie)."""
    for a in arrays:
        a = np.abs(np.asarray(a, dtype=float))
        a = a[np.isfinite(a) & (a > 0)]
        if a.size and (a.max() > 1e150 or a.min() < 1e-150):
            return True
    return False


def non_finite(*arrays):
    return any(not np.isfinite(np.asarray(a, dtype=float)).all() for a in arrays)


# --- value structures ---------------------------------------------------------------------


unit_quats = (
    st.tuples(*[st.floats(-1.0, 1.0)] * 4)
    .map(np.array)
    .map(lambda q: q / np.linalg.norm(q) if q @ q > 1e-6 else np.array([1.0, 0.0, 0.0, 0.0]))
)


def gimbal_quat(order_angles):
    """A quaternion at or a few ulps from gimbal lock of a Tait-Bryan order."""
    a, c, ulps = order_angles
    middle = math.pi / 2
    for _ in range(abs(ulps)):
        middle = math.nextafter(middle, math.inf if ulps > 0 else -math.inf)
    return ok.quat_from_angles([a, middle, c], "xyz", "fixed")


quat_rows = st.one_of(
    st.tuples(*[numbers()] * 4).map(np.array),
    st.builds(lambda q, s: q * s, unit_quats, st.sampled_from(SCALES)),
    st.just(np.zeros(4)),
    st.builds(np.array, st.sampled_from([(1, 0, 0, 0), (-1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 0, 1)])),
    st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.integers(-4, 4)).map(gimbal_quat),
)
vec_rows = st.one_of(
    st.tuples(*[numbers()] * 3).map(np.array),
    st.builds(lambda q, s: q[1:] * s, unit_quats, st.sampled_from(SCALES)),
    st.just(np.zeros(3)),
)


def rotation(q):
    """Rotation matrix of a unit [w, x, y, z] quaternion (numpy, independent of the module)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def singular(q, j, a, b):
    m = rotation(q)
    m[:, j] = a * m[:, (j + 1) % 3] + b * m[:, (j + 2) % 3]
    return m


def reflection(q, j, s):
    m = rotation(q) * s
    m[:, j] *= -1.0
    return m


mat_rows = st.one_of(
    st.tuples(*[numbers()] * 9).map(lambda v: np.array(v).reshape(3, 3)),
    st.builds(lambda q, s: rotation(q) * s, unit_quats, st.sampled_from(SCALES)),
    st.builds(
        lambda q, d: rotation(q) + 1e-3 * np.array(d).reshape(3, 3),
        unit_quats,
        st.tuples(*[st.floats(-1, 1)] * 9),
    ),
    st.builds(lambda u, v: np.outer(u, v), vec_rows, vec_rows),  # rank 1
    st.builds(singular, unit_quats, st.integers(0, 2), numbers(True), numbers(True)),
    st.builds(reflection, unit_quats, st.integers(0, 2), st.sampled_from(SCALES)),
    st.just(np.zeros((3, 3))),
)


def stack(data, rows, lead, tail):
    n = math.prod(lead)
    items = [data.draw(rows) for _ in range(n)]
    return np.array(items, dtype=float).reshape(lead + tail)


def partner_shapes(lead):
    """Leading shapes that broadcast with `lead`, and some that may not."""
    ones = st.lists(st.booleans(), min_size=len(lead), max_size=len(lead)).map(
        lambda flags: tuple(1 if f else d for f, d in zip(flags, lead, strict=True))
    )
    suffix = st.integers(0, len(lead)).map(lambda k: lead[k:])
    return st.one_of(st.just(lead), ones, suffix, lead_shapes)


def broadcast(*leads):
    try:
        return np.broadcast_shapes(*leads)
    except ValueError:
        return None


# --- checks -------------------------------------------------------------------------------


def call(name, f):
    """(True, result) or (False, message). Only ValueError naming the function may be raised."""
    try:
        return True, f()
    except ValueError as e:
        assert str(e).startswith(name + ": "), str(e)
        return False, str(e)


def assert_float64(*arrays, shape=None):
    for a in arrays:
        assert isinstance(a, np.ndarray) and a.dtype == np.float64, a
    if shape is not None:
        assert arrays[0].shape == shape, (arrays[0].shape, shape)


def assert_finite(*arrays):
    for a in arrays:
        assert np.isfinite(a).all(), a


def assert_unit(q, tol=UNIT_TOL):
    assert_finite(q)
    err = np.abs(np.linalg.norm(q, axis=-1) - 1.0)
    assert (err <= tol).all(), (q, err.max())


def assert_rotations(m):
    assert_finite(m)
    m = m.reshape(-1, 3, 3)
    err = np.abs(np.einsum("nki,nkj->nij", m, m) - np.eye(3)).max(initial=0.0)
    assert err <= UNIT_TOL, err
    assert (np.abs(np.linalg.det(m) - 1.0) <= UNIT_TOL).all()


def first_bad(bad, lead):
    """The index text of the first True in `bad` (flat, C order) as the module writes it."""
    flat = int(np.flatnonzero(bad.reshape(-1))[0])
    if len(lead) <= 1:
        return str(flat)
    return "(" + ", ".join(str(int(i)) for i in np.unravel_index(flat, lead)) + ")"


def assert_rejects_first(message, bad, lead, argument):
    assert f" in {argument} at index {first_bad(bad, lead)}" in message, message


def flat_index(message, lead):
    """The flat index a ValueError names ("at index 3" or "at index (1, 2)")."""
    text = message.rsplit(" at index ", 1)[1].strip("()")
    idx = tuple(int(i) for i in text.split(", "))
    return int(np.ravel_multi_index(idx, lead)) if len(idx) > 1 else idx[0]


def rows_bad_quat(q):
    """Per element: non-finite or zero (the quaternion arguments' contract)."""
    finite = np.isfinite(q).all(axis=-1)
    zero = (q == 0).all(axis=-1)
    return ~finite | zero


def scaled_rows(q):
    """Each row divided by its largest magnitude (zero rows stay zero): products of such rows
    have the signs of the rows' products, without under- or overflow."""
    s = np.abs(q).max(axis=-1, keepdims=True)
    return q / np.where(s > 0, s, 1.0)


# --- element-wise functions ---------------------------------------------------------------


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_unary_quaternion_functions(data):
    name = data.draw(
        st.sampled_from(
            [
                "quat_inverse",
                "quat_normalize",
                "matrix_from_quat",
                "angles_from_quat",
                "axis_angle_from_quat",
                "expmap_from_quat",
            ]
        )
    )
    lead = data.draw(lead_shapes)
    q = stack(data, quat_rows, lead, (4,))
    order, kind = data.draw(st.sampled_from(ORDERS)), data.draw(st.sampled_from(["fixed", "euler"]))
    f = {
        "angles_from_quat": lambda: ok.angles_from_quat(q, order, kind),
    }.get(name, lambda: getattr(ok, name)(q))
    passed, out = call(name, f)
    bad = rows_bad_quat(q)
    if name == "quat_inverse" and not passed and "beyond the double range" in out:
        # 1/|q| overflows: only for |q| < ~5.6e-309, and before any bad element.
        at = flat_index(out, lead)
        assert np.abs(q).max(axis=-1).reshape(-1)[at] < 1e-307, out
        assert not bad.reshape(-1)[:at].any(), out
        return
    if bad.any():
        assert not passed, "bad quaternion accepted"
        problem = (
            "non-finite" if not np.isfinite(q.reshape(-1, 4)[bad.reshape(-1)][0]).all() else "zero"
        )
        assert problem in out
        assert_rejects_first(out, bad, lead, "q")
        return
    assert passed, out
    if name == "quat_inverse":
        assert_float64(out, shape=lead + (4,))
        assert_finite(out)
    elif name == "quat_normalize":
        assert_unit(out)
        assert out.shape == lead + (4,)
    elif name == "matrix_from_quat":
        assert out.shape == lead + (3, 3)
        assert_rotations(out)
    elif name == "angles_from_quat":
        assert out.shape == lead + (3,)
        assert_finite(out)
        a = out.reshape(-1, 3)
        if order[0] == order[2]:
            assert ((a[:, 1] >= 0) & (a[:, 1] <= math.pi)).all()
        else:
            assert ((a[:, 1] >= -math.pi / 2) & (a[:, 1] <= math.pi / 2)).all()
        assert ((a[:, [0, 2]] > -math.pi) & (a[:, [0, 2]] <= math.pi)).all()
    elif name == "axis_angle_from_quat":
        axis, angle = out
        assert axis.shape == lead + (3,) and angle.shape == lead
        assert_finite(axis, angle)
        assert_unit(axis)
        assert ((angle >= 0) & (angle <= math.pi)).all()
    else:
        assert out.shape == lead + (3,)
        assert_finite(out)
        assert (np.linalg.norm(out, axis=-1) <= math.pi * (1 + 1e-15)).all()


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_vector_functions(data):
    name = data.draw(st.sampled_from(["quat_from_angles", "quat_from_expmap"]))
    lead = data.draw(lead_shapes)
    v = stack(data, vec_rows, lead, (3,))
    order, kind = data.draw(st.sampled_from(ORDERS)), data.draw(st.sampled_from(["fixed", "euler"]))
    f = (lambda: ok.quat_from_angles(v, order, kind)) if name == "quat_from_angles" else None
    passed, out = call(name, f or (lambda: ok.quat_from_expmap(v)))
    bad = ~np.isfinite(v).all(axis=-1)
    if bad.any():
        assert not passed and "non-finite" in out
        assert_rejects_first(out, bad, lead, "angles" if name == "quat_from_angles" else "v")
        return
    assert passed, out
    assert out.shape == lead + (4,)
    assert_unit(out)


def assert_rotated_length(out, v, s):
    """|out| = |v| to 1e-12, compared at the input's scale s (max |v|, 1 for zero vectors),
    plus what rounding each component to a double can change: near the subnormals, half the
    smallest subnormal per component, sqrt(3) of that in the length."""
    got = np.linalg.norm(out / s[..., None], axis=-1)
    want = np.linalg.norm(v / s[..., None], axis=-1)
    rounding = np.sqrt(3.0) * np.finfo(float).smallest_subnormal / 2.0 / s
    assert np.all(np.abs(got - want) <= 1e-12 * want + rounding), (got, want)


def test_rotated_subnormal_vector_keeps_its_length_to_rounding():
    # The rotated components of a vector at the smallest subnormal round to 0 or to it.
    q = np.array([0.0, 0.0, 0.89442719, 0.4472136])
    q /= np.linalg.norm(q)
    v = np.array([0.0, 0.0, 5e-324])
    out = ok.quat_rotate(q, v)
    assert np.all(np.isin(np.abs(out), [0.0, 5e-324]))
    assert_rotated_length(out, v, np.array(5e-324))


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_binary_functions(data):
    name = data.draw(st.sampled_from(["quat_multiply", "quat_rotate", "quat_from_axis_angle"]))
    lead_a = data.draw(lead_shapes)
    lead_b = data.draw(partner_shapes(lead_a))
    if name == "quat_multiply":
        a, b = stack(data, quat_rows, lead_a, (4,)), stack(data, quat_rows, lead_b, (4,))
    elif name == "quat_rotate":
        a, b = stack(data, quat_rows, lead_a, (4,)), stack(data, vec_rows, lead_b, (3,))
    else:
        a, b = stack(data, vec_rows, lead_a, (3,)), stack(data, numbers(), lead_b, ())
    passed, out = call(name, lambda: getattr(ok, name)(a, b))
    lead = broadcast(lead_a, lead_b)
    if lead is None:
        assert not passed and "do not broadcast" in out
        return
    bad_a = ~np.isfinite(a).all(axis=-1)
    if name == "quat_rotate":
        bad_a |= (a == 0).all(axis=-1)
    if name == "quat_from_axis_angle":
        bad_a |= (a == 0).all(axis=-1)
        bad_b = ~np.isfinite(b)
    else:
        bad_b = ~np.isfinite(b).all(axis=-1)
    # Elements count after broadcasting (a zero-size result reads none).
    if np.broadcast_to(bad_a, lead).any() or np.broadcast_to(bad_b, lead).any():
        assert not passed, "bad input accepted"
        return
    if not passed and name != "quat_from_axis_angle":
        # A product or rotated vector beyond the double range is refused.
        assert "beyond the double range" in out and extreme(a, b), out
        return
    assert passed, out
    tail = (3,) if name == "quat_rotate" else (4,)
    assert_float64(out, shape=lead + tail)
    if name == "quat_from_axis_angle":
        assert_unit(out)
    else:
        assert_finite(out)
        if name == "quat_rotate":  # a rotation keeps the length (compared at the input's scale)
            s = np.broadcast_to(np.abs(b).max(axis=-1, keepdims=True, initial=0.0), lead + (1,))
            s = np.where(s > 0, s, 1.0)
            assert_rotated_length(out, np.broadcast_to(b, lead + (3,)), s[..., 0])


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_matrix_functions(data):
    name = data.draw(st.sampled_from(["quat_from_matrix", "nearest", "cross"]))
    lead = data.draw(lead_shapes)
    m = stack(data, mat_rows, lead, (3, 3))
    if name == "quat_from_matrix":
        passed, out = call(name, lambda: ok.quat_from_matrix(m))
    else:
        passed, out = call("orthonormalize", lambda: ok.orthonormalize(m, name))
    nonfinite = ~np.isfinite(m).all(axis=(-2, -1))
    if nonfinite.any():
        # Elements are checked in order: the first non-finite one, or a bad one before it.
        assert not passed
        first = int(np.flatnonzero(nonfinite.reshape(-1))[0])
        at = flat_index(out, lead)
        assert at < first or (at == first and "non-finite" in out), out
        return
    if name == "quat_from_matrix":
        assert passed, out
        assert out.shape == lead + (4,)
        assert_unit(out)
        assert (out[..., 0] >= 0).all()
        return
    if not passed:
        allowed = ("determinant",) if name == "nearest" else ("zero column", "parallel")
        assert any(p in out for p in allowed), out
        return
    assert out.shape == lead + (3, 3)
    assert_rotations(out)


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_slerp_nlerp(data):
    name = data.draw(st.sampled_from(["slerp", "slerp_longest", "nlerp"]))
    lead = data.draw(lead_shapes)
    q0 = stack(data, quat_rows, lead, (4,))
    q1 = stack(data, quat_rows, data.draw(partner_shapes(lead)), (4,))
    t = stack(data, numbers(), data.draw(partner_shapes(lead)), ())
    if name == "nlerp":
        passed, out = call("nlerp", lambda: ok.nlerp(q0, q1, t))
    else:
        passed, out = call("slerp", lambda: ok.slerp(q0, q1, t, name == "slerp"))
    shape = broadcast(q0.shape[:-1], q1.shape[:-1], t.shape)
    if shape is None:
        assert not passed and "do not broadcast" in out
        return
    bad = rows_bad_quat(q0), rows_bad_quat(q1), ~np.isfinite(t)
    if any(np.broadcast_to(b, shape).any() for b in bad):
        assert not passed
        return
    assert passed, out
    assert out.shape == shape + (4,)
    assert_unit(out)


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_quat_make_continuous(data):
    n = data.draw(st.integers(0, 12))
    q = stack(data, quat_rows, (n,), (4,))
    passed, out = call("quat_make_continuous", lambda: ok.quat_make_continuous(q))
    bad = ~np.isfinite(q).all(axis=-1)
    if bad.any():
        assert not passed
        assert_rejects_first(out, bad, (n,), "q")
        return
    assert passed, out
    assert out.shape == (n, 4)
    assert (np.abs(out) == np.abs(q)).all()  # each row is +q or -q
    u = scaled_rows(out)
    assert (np.einsum("ij,ij->i", u[1:], u[:-1]) >= -1e-12).all()


# --- keyed functions ----------------------------------------------------------------------


def key_times_strategy(k):
    """k key times: raw numbers, increasing with random steps, or increasing with extreme ones."""
    steps = st.one_of(st.floats(0.01, 10.0), st.sampled_from([5e-324, 1e-300, 1e-9, 1e9, 1e300]))
    increasing = st.tuples(numbers(True), st.lists(steps, min_size=k, max_size=k)).map(
        lambda s: s[0] + np.concatenate([[0.0], np.cumsum(s[1][: max(k - 1, 0)])])[:k]
    )
    raw = st.lists(numbers(), min_size=k, max_size=k).map(lambda v: np.array(v, dtype=float))
    return st.one_of(increasing, raw)


def samples_strategy(times, s):
    if len(times) and np.isfinite(times).all():
        lo, hi = float(times[0]), float(times[-1])
        inside = st.lists(st.floats(-0.25, 1.25), min_size=s, max_size=s).map(
            lambda f: lo + np.array(f) * (hi - lo)
        )
        at_keys = st.lists(st.sampled_from(list(times)), min_size=s, max_size=s).map(np.array)
        return st.one_of(inside, at_keys, st.lists(numbers(), min_size=s, max_size=s).map(np.array))
    return st.lists(numbers(), min_size=s, max_size=s).map(lambda v: np.array(v, dtype=float))


def bad_key_times(t):
    return len(t) == 0 or not np.isfinite(t).all() or not (np.diff(t) > 0).all()


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_interpolate(data):
    method = data.draw(st.sampled_from(list(ok.INTERPOLATION_METHODS)))
    k, s = data.draw(st.integers(0, 6)), data.draw(st.integers(0, 8))
    times = data.draw(key_times_strategy(k))
    keys = stack(data, quat_rows, (k,), (4,))
    samples = data.draw(samples_strategy(times, s))
    passed, out = call("interpolate", lambda: ok.interpolate(times, keys, samples, method))
    if bad_key_times(times) or rows_bad_quat(keys).any() or not np.isfinite(samples).all():
        assert not passed, "bad keys accepted"
        return
    assert passed, out
    assert out.shape == (s, 4)
    assert_unit(out)
    assert (np.einsum("ij,ij->i", out[1:], out[:-1]) >= -1e-12).all()


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_interpolate_linear_and_axis_angle(data):
    name = data.draw(st.sampled_from(["interpolate_linear", "interpolate_axis_angle"]))
    k, s = data.draw(st.integers(0, 6)), data.draw(st.integers(0, 8))
    times = data.draw(key_times_strategy(k))
    samples = data.draw(samples_strategy(times, s))
    if name == "interpolate_linear":
        tail = data.draw(st.sampled_from([(), (3,), (2, 2), (0,)]))
        values = stack(data, numbers(), (k,) + tail, ())
        passed, out = call(name, lambda: ok.interpolate_linear(times, values, samples))
        bad = not np.isfinite(values).all()
    else:
        axes, angles = stack(data, vec_rows, (k,), (3,)), stack(data, numbers(), (k,), ())
        passed, out = call(name, lambda: ok.interpolate_axis_angle(times, axes, angles, samples))
        bad = non_finite(axes, angles) or (axes == 0).all(axis=-1).any()
    if bad_key_times(times) or bad or not np.isfinite(samples).all():
        assert not passed, "bad keys accepted"
        return
    assert passed, out
    if name == "interpolate_linear":
        assert out.shape == (s,) + tail
        assert_finite(out)
    else:
        axis, angle = out
        assert axis.shape == (s, 3) and angle.shape == (s,)
        assert_unit(axis)
        assert_finite(angle)


def bake_range(data, times):
    """start, end, step: defaults, the key range in a few steps, or special numbers (a range of
    4097 samples up to the limit is not tried here, only to keep the file fast)."""
    start = data.draw(st.one_of(st.none(), numbers()))
    end = data.draw(st.one_of(st.none(), numbers()))
    lo = start if start is not None else (times[0] if len(times) else 0.0)
    hi = end if end is not None else (times[-1] if len(times) else 0.0)
    step = data.draw(
        st.one_of(
            st.sampled_from([1.0, 0.25, 0.0, -1.0, math.nan, math.inf]),
            st.integers(1, 64).map(lambda n: (hi - lo) / n if math.isfinite(hi - lo) else 1.0),
            numbers(),
        )
    )
    assume(bounded(lo, hi, step))
    return start, end, step


MAX_SAMPLES = 10_000_000  # the module's limit on (end - start) / step


def sample_count(lo, hi, step):
    """(end - start) / step as the module counts it, also where end - start overflows."""
    with np.errstate(all="ignore"):
        span = np.float64(hi) - np.float64(lo)
        if np.isfinite(span):
            return float(span / step)
        return float((np.float64(hi) / 2 - np.float64(lo) / 2) / step * 2)


def bounded(lo, hi, step):
    """False for a valid range of 4097 samples up to the limit (slow to bake here)."""
    valid = math.isfinite(lo) and math.isfinite(hi) and hi >= lo and math.isfinite(step)
    if not (valid and step > 0):
        return True
    count = sample_count(lo, hi, step)
    return count <= 4096 or not count < MAX_SAMPLES


def too_many_samples(start, end, step, times):
    lo = start if start is not None else times[0]
    hi = end if end is not None else times[-1]
    return not sample_count(lo, hi, step) < MAX_SAMPLES


def range_ok(start, end, step, times):
    lo = start if start is not None else times[0]
    hi = end if end is not None else times[-1]
    return math.isfinite(step) and step > 0 and math.isfinite(lo) and math.isfinite(hi) and hi >= lo


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_bake_sample_times(data):
    k = data.draw(st.integers(0, 6))
    times = data.draw(key_times_strategy(k))
    start, end, step = bake_range(data, times)
    stepped = data.draw(st.one_of(st.none(), st.lists(st.booleans(), min_size=max(k - 1, 0))))
    passed, out = call(
        "bake_sample_times",
        lambda: ok.bake_sample_times(times, step=step, start=start, end=end, stepped=stepped),
    )
    if bad_key_times(times) or not range_ok(start, end, step, times):
        assert not passed
        return
    if stepped is not None and len(stepped) != k - 1:
        assert not passed and "stepped" in out
        return
    if too_many_samples(start, end, step, times):
        assert (
            not passed and "must be below 10000000 (samples per call) in step at index 0" in out
        ), out
        return
    assert passed, out
    assert_float64(out)
    assert_finite(out)
    assert (np.diff(out) > 0).all()
    lo = start if start is not None else times[0]
    hi = end if end is not None else times[-1]
    assert ((out >= lo) & (out <= hi)).all()


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_bake_rotation(data):
    representation = data.draw(st.sampled_from(REPRESENTATIONS))
    order, method = data.draw(st.sampled_from(ORDERS)), data.draw(st.sampled_from(BAKE_METHODS))
    width = WIDTH[representation]
    k = data.draw(st.integers(0, 5))
    times = data.draw(key_times_strategy(k))
    rows = quat_rows if width == 4 else vec_rows
    values = stack(data, rows, (k,), (width,))
    start, end, step = bake_range(data, times)
    stepped = data.draw(st.one_of(st.none(), st.lists(st.booleans(), min_size=max(k - 1, 0))))
    keep_spins = data.draw(st.booleans())
    wraps = data.draw(st.booleans())
    kwargs = dict(
        step=step, start=start, end=end, stepped=stepped, keep_spins=keep_spins, wraps=wraps
    )
    curves = None
    if data.draw(st.booleans()) and k and bounded(times[0], times[-1], step):
        passed, sample_times = call("bake_sample_times", lambda: ok.bake_sample_times(times, step))
        if passed:
            curves = stack(data, numbers(), (len(sample_times), width), ())
            kwargs = dict(step=step, curve_values=curves, keep_spins=keep_spins, wraps=wraps)
    passed, out = call(
        "bake_rotation",
        lambda: ok.bake_rotation(times, values, representation, order, method, **kwargs),
    )
    bad_values = non_finite(values) or (
        representation == "quaternion" and rows_bad_quat(values).any()
    )
    if (
        bad_key_times(times)
        or bad_values
        or not range_ok(kwargs.get("start"), kwargs.get("end"), step, times)
    ):
        assert not passed, "bad input accepted"
        return
    if kwargs.get("stepped") is not None and len(stepped) != k - 1:
        assert not passed and "stepped" in out
        return
    if too_many_samples(kwargs.get("start"), kwargs.get("end"), step, times):
        assert not passed and "must be below 10000000" in out, out
        return
    angles = values[:, :1] if representation == "axis_angle" else values
    if representation != "quaternion" and (np.abs(angles) > 1e9).any():
        assert not passed and "angle beyond 1e9 rad" in out, out
        return
    if curves is not None and not np.isfinite(curves).all():
        assert not passed and "in curve_values" in out, out
        return
    assert passed, out
    t, v, c = out.times, out.values, out.constant
    np.testing.assert_array_equal(out.offsets, [0, len(t)])
    assert_float64(t, v)
    assert v.shape == (len(t), width) and c.shape == (len(t),) and c.dtype == np.bool_
    assert_finite(t, v)
    assert (np.diff(t) > 0).all()
    if representation == "quaternion":
        assert_unit(v)


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_convert_rotation(data):
    source, target = (
        data.draw(st.sampled_from(REPRESENTATIONS)),
        data.draw(st.sampled_from(REPRESENTATIONS)),
    )
    so, to = data.draw(st.sampled_from(ORDERS)), data.draw(st.sampled_from(ORDERS))
    n = data.draw(st.integers(0, 8))
    rows = quat_rows if WIDTH[source] == 4 else vec_rows
    values = stack(data, rows, (n,), (WIDTH[source],))
    passed, out = call(
        "convert_rotation", lambda: ok.convert_rotation(values, source, target, so, to)
    )
    bad = ~np.isfinite(values).all(axis=-1)
    if source == "quaternion":
        bad |= (values == 0).all(axis=-1)
    if bad.any():
        assert not passed
        assert_rejects_first(out, bad, (n,), "values")
        return
    assert passed, out
    assert_float64(out, shape=(n, WIDTH[target]))
    assert_finite(out)
    if target == "quaternion":
        assert_unit(out)
    if target == "axis_angle":
        assert_unit(out[:, 1:])


@settings(max_examples=EXAMPLES)
@given(st.data())
def test_fit_keys(data):
    representation = data.draw(st.sampled_from(REPRESENTATIONS))
    order = data.draw(st.sampled_from(ORDERS))
    width = WIDTH[representation]
    m = data.draw(st.integers(0, 10))
    times = data.draw(key_times_strategy(m))
    rows = quat_rows if width == 4 else vec_rows
    values = stack(data, rows, (m,), (width,))
    tolerance = data.draw(st.one_of(st.sampled_from([1e-6, 1e-4, 1e-2, 0.3]), numbers()))
    flags = [
        data.draw(st.one_of(st.none(), st.lists(st.booleans(), min_size=m, max_size=m)))
        for _ in range(3)
    ]
    passed, out = call(
        "fit_keys",
        lambda: ok.fit_keys(times, values, representation, order, tolerance, *flags),
    )
    bad_values = non_finite(values) or (
        representation == "quaternion" and rows_bad_quat(values).any()
    )
    if bad_key_times(times) or bad_values or not (math.isfinite(tolerance) and tolerance > 0):
        assert not passed, "bad input accepted"
        return
    if max(np.abs(times).max(initial=0.0), np.abs(values).max(initial=0.0)) > FLOAT32_MAX:
        assert not passed and "beyond float32's range" in out, out  # Blender cannot store it
        return
    assert passed, out
    kt, kv, kc, error = out.times, out.values, out.constant, out.max_error
    left, right = out.handle_left, out.handle_right
    np.testing.assert_array_equal(out.offsets, [0, len(kt)])
    n = len(kt)
    assert (
        kv.shape == (n, width) and kc.shape == (n,) and left.shape == right.shape == (n, width, 2)
    )
    # Keys are sample times or midpoints inserted between them; the bound is finite, at most π
    # (above the tolerance only where a check step cannot be fitted: test_fit.py checks it).
    assert kt[0] == times[0] and kt[-1] == times[-1] and (np.diff(kt) > 0).all()
    assert 0.0 <= error <= math.pi
    assert_finite(left, right)


# --- dtypes, layouts, empty inputs --------------------------------------------------------

QUAT = np.array([[0.5, 0.5, -0.5, 0.5], [0.9, 0.1, 0.3, -0.2], [1.0, 0.0, 0.0, 0.0]])
VEC = np.array([[0.3, -1.0, 2.0], [1.0, 0.0, 0.0], [-0.5, 0.25, 4.0]])
MAT = ok.matrix_from_quat(QUAT) + 0.01
TIMES = np.array([0.0, 1.0, 2.5])
SAMPLES = np.array([-1.0, 0.5, 1.7, 3.0])
ANGLES = np.array([0.1, 2.0, -1.0])

# name, callable, positional array arguments (the ones the fuzz varies)
CALLS = [
    ("quat_multiply", ok.quat_multiply, [QUAT, QUAT[::-1]]),
    ("quat_inverse", ok.quat_inverse, [QUAT]),
    ("quat_normalize", ok.quat_normalize, [QUAT]),
    ("quat_rotate", ok.quat_rotate, [QUAT, VEC]),
    ("quat_from_matrix", ok.quat_from_matrix, [MAT]),
    ("matrix_from_quat", ok.matrix_from_quat, [QUAT]),
    ("quat_from_angles", lambda a: ok.quat_from_angles(a, "zxz", "euler"), [VEC]),
    ("angles_from_quat", lambda q: ok.angles_from_quat(q, "yzx"), [QUAT]),
    ("quat_from_axis_angle", ok.quat_from_axis_angle, [VEC, ANGLES]),
    ("axis_angle_from_quat", ok.axis_angle_from_quat, [QUAT]),
    ("quat_from_expmap", ok.quat_from_expmap, [VEC]),
    ("expmap_from_quat", ok.expmap_from_quat, [QUAT]),
    ("slerp", ok.slerp, [QUAT, QUAT[::-1], ANGLES]),
    ("nlerp", ok.nlerp, [QUAT, QUAT[::-1], ANGLES]),
    ("quat_make_continuous", ok.quat_make_continuous, [QUAT]),
    ("interpolate", lambda t, q, s: ok.interpolate(t, q, s, "squad"), [TIMES, QUAT, SAMPLES]),
    ("interpolate_linear", ok.interpolate_linear, [TIMES, VEC, SAMPLES]),
    ("interpolate_axis_angle", ok.interpolate_axis_angle, [TIMES, VEC, ANGLES, SAMPLES]),
    ("orthonormalize", lambda m: ok.orthonormalize(m, "nearest"), [MAT]),
    ("orthonormalize", lambda m: ok.orthonormalize(m, "cross"), [MAT]),
    ("bake_sample_times", lambda t: ok.bake_sample_times(t, 0.5), [TIMES]),
    ("bake_rotation", lambda t, q: ok.bake_rotation(t, q, method="squad", step=0.5), [TIMES, QUAT]),
    (
        "bake_rotation",
        lambda t, a: ok.bake_rotation(t, a, "euler", "zyx", "euler", 0.5),
        [TIMES, VEC],
    ),
    ("convert_rotation", lambda v: ok.convert_rotation(v, "quaternion", "axis_angle"), [QUAT]),
    ("fit_keys", lambda t, v: ok.fit_keys(t, v, "fixed", "xyz", 1e-3), [TIMES, VEC]),
]
CALL_IDS = [f"{name}{i}" for i, (name, _, _) in enumerate(CALLS)]


def results(out):
    """The arrays of a result: a tuple's items, a result class's fields, or the array itself."""
    if isinstance(out, tuple):
        return [np.asarray(x) for x in out]
    if isinstance(out, np.ndarray):
        return [out]
    return [np.asarray(getattr(out, f)) for f in sorted(dir(out)) if not f.startswith("_")]


def assert_same(a, b):
    for x, y in zip(results(a), results(b), strict=True):
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x, y)


def layout(a, kind):
    """The same values as `a` in another memory layout."""
    if kind == "fortran":
        return np.asfortranarray(a)
    if kind == "strided":
        big = np.zeros((2 * a.shape[0],) + a.shape[1:])
        big[::2] = a
        return big[::2]
    if kind == "reversed":
        return a[::-1].copy()[::-1]
    if kind == "unaligned":
        buf = np.frombuffer(b"\0" + a.tobytes(), dtype=np.uint8)[1:]
        out = buf.view(np.float64).reshape(a.shape)
        assert not out.flags.aligned
        return out
    if kind == "readonly":
        out = a.copy()
        out.flags.writeable = False
        return out
    if kind == "broadcast":
        return np.broadcast_to(a, a.shape)
    return a.tolist()


LAYOUTS = ["fortran", "strided", "reversed", "unaligned", "readonly", "broadcast", "list"]


@pytest.mark.parametrize("kind", LAYOUTS)
@pytest.mark.parametrize(("name", "func", "args"), CALLS, ids=CALL_IDS)
def test_layouts_give_the_same_result(name, func, args, kind):
    expected = func(*args)
    for i in range(len(args)):
        varied = list(args)
        varied[i] = layout(args[i], kind)
        assert_same(func(*varied), expected)


def test_zero_strides_broadcast_rows():
    # A (3, 4) view of one row (stride 0) gives three equal rows.
    q = np.broadcast_to(QUAT[1], (3, 4))
    np.testing.assert_array_equal(ok.quat_normalize(q), np.tile(ok.quat_normalize(QUAT[1]), (3, 1)))


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.int64, np.int32, np.uint8, np.bool_])
@pytest.mark.parametrize(("name", "func", "args"), CALLS, ids=CALL_IDS)
def test_numeric_dtypes_are_converted(name, func, args, dtype):
    # Numbers of any real numeric dtype are taken as float64: the result is that of the values
    # converted first. (Booleans are the numbers 0 and 1, as in numpy.)
    for i in range(len(args)):
        varied = list(args)
        varied[i] = np.asarray(args[i]).astype(dtype)
        passed, out = call(name, lambda v=varied: func(*v))
        converted = list(args)
        converted[i] = varied[i].astype(np.float64)
        ok_expected, expected = call(name, lambda c=converted: func(*c))
        assert passed == ok_expected
        if passed:
            assert_same(out, expected)
        else:
            assert out == expected


NON_NUMERIC = {
    "words": lambda a: np.full(np.shape(a), "abc"),
    "objects": lambda a: np.array([object()] * np.size(a)).reshape(np.shape(a)),
    "none": lambda a: None,
    "ragged": lambda a: [
        list(r)[:-1] if i == 0 else list(r) for i, r in enumerate(np.atleast_2d(a))
    ],
    "letters": lambda a: "abcd",
}


def each_replaced(args, make):
    """The argument lists with one argument at a time replaced by make(argument)."""
    for i in range(len(args)):
        varied = list(args)
        varied[i] = make(args[i])
        yield varied


@pytest.mark.parametrize("kind", list(NON_NUMERIC))
@pytest.mark.parametrize(("name", "func", "args"), CALLS, ids=CALL_IDS)
def test_non_numeric_input_is_refused(name, func, args, kind):
    for varied in each_replaced(args, NON_NUMERIC[kind]):
        with pytest.raises((ValueError, TypeError)) as info:
            func(*varied)
        assert str(info.value).startswith(name + ": "), str(info.value)


@pytest.mark.parametrize("lead", [(0,), (2, 0), (0, 3)])
def test_zero_size_leading_dimensions(lead):
    for name, shape in [
        ("quat_normalize", (4,)),
        ("quat_inverse", (4,)),
        ("matrix_from_quat", (4,)),
        ("angles_from_quat", (4,)),
        ("expmap_from_quat", (4,)),
        ("quat_from_angles", (3,)),
        ("quat_from_expmap", (3,)),
        ("quat_from_matrix", (3, 3)),
        ("orthonormalize", (3, 3)),
    ]:
        out = getattr(ok, name)(np.zeros(lead + shape))
        assert out.dtype == np.float64 and out.size == 0 and out.shape[: len(lead)] == lead
    axis, angle = ok.axis_angle_from_quat(np.zeros(lead + (4,)))
    assert axis.shape == lead + (3,) and angle.shape == lead
    assert ok.quat_multiply(np.zeros(lead + (4,)), QUAT[0]).shape == lead + (4,)
    assert ok.slerp(np.zeros(lead + (4,)), QUAT[0], 0.5).shape == lead + (4,)


def test_empty_sequences():
    assert ok.quat_make_continuous(np.zeros((0, 4))).shape == (0, 4)
    assert ok.interpolate(TIMES, QUAT, np.zeros(0)).shape == (0, 4)
    assert ok.interpolate_linear(TIMES, VEC, np.zeros(0)).shape == (0, 3)
    axis, angle = ok.interpolate_axis_angle(TIMES, VEC, ANGLES, np.zeros(0))
    assert axis.shape == (0, 3) and angle.shape == (0,)
    assert ok.convert_rotation(np.zeros((0, 4)), "quaternion", "euler").shape == (0, 3)
    for name, f in [
        ("interpolate", lambda: ok.interpolate([], np.zeros((0, 4)), [0.5])),
        ("bake_sample_times", lambda: ok.bake_sample_times([])),
        ("bake_rotation", lambda: ok.bake_rotation([], np.zeros((0, 4)))),
        ("fit_keys", lambda: ok.fit_keys([], np.zeros((0, 4)))),
    ]:
        with pytest.raises(ValueError, match=rf"^{name}: .*(at least one|K >= 1|key)"):
            f()


def test_interpolate_tiny_key_spacing():
    # Key times a denormal apart are valid keys: the samples between them are still unit.
    keys = [[1, 0, 0, 0], [0, 1, 0, 0]]
    for method in ("slerp", "nlerp"):
        out = ok.interpolate([0.0, 1e-310], keys, [5e-311] * 9, method)
        assert_unit(out)


# --- values at the edges of the double range -------------------------------------------


def same_rotation(a, b, tol=1e-12):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert np.abs(np.einsum("...i,...i->...", a, b)) == pytest.approx(1.0, abs=tol)


def test_multiply_range():
    # [1,1,1,1]^2 = [-2, 2, 2, 2]; beyond the double range: ValueError, not NaN.
    out = ok.quat_multiply([1e200] * 4, [1e100] * 4)
    np.testing.assert_allclose(out, [-2e300, 2e300, 2e300, 2e300], rtol=1e-15)
    with pytest.raises(
        ValueError, match="quat_multiply: .*beyond the double range .* in a at index 1"
    ):
        ok.quat_multiply([[1, 0, 0, 0], [1e300] * 4], [1e300] * 4)


def test_inverse_range():
    np.testing.assert_allclose(ok.quat_inverse([1e-308, 0, 0, 0]), [1e308, 0, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(
        ok.quat_inverse([1e300] * 4), [0.25e-300, -0.25e-300, -0.25e-300, -0.25e-300], rtol=1e-15
    )
    with pytest.raises(
        ValueError, match=r"quat_inverse: 1/\|q\| is beyond the double range .* in q at index 0"
    ):
        ok.quat_inverse([5e-324, 0.0, 0.0, 0.0])


def test_rotate_near_the_maximum():
    # A half turn about z takes x to -x; a 45° turn of (max, max, 0) would leave the range.
    np.testing.assert_allclose(
        ok.quat_rotate([0, 0, 0, 1], [1e308, 0, 0]), [-1e308, 0, 0], rtol=1e-15, atol=1e293
    )
    quarter = [math.sqrt(0.5), 0, 0, math.sqrt(0.5)]
    np.testing.assert_allclose(
        ok.quat_rotate(quarter, [1.5e308, 0, 0]), [0, 1.5e308, 0], rtol=1e-15, atol=1e293
    )
    eighth = [math.cos(math.pi / 8), 0, 0, math.sin(math.pi / 8)]
    with pytest.raises(ValueError, match="beyond the double range .* in v at index 0"):
        ok.quat_rotate(eighth, [MAX, MAX, 0])


def test_from_matrix_huge_entries():
    from scipy.spatial.transform import Rotation

    r = Rotation.from_rotvec([0.3, -1.2, 2.0])
    want = np.roll(r.as_quat(), 1)  # scipy is scalar-last
    for scale in (1e160, 1e300, MAX / 3):
        same_rotation(ok.quat_from_matrix(scale * r.as_matrix()), want)
    out = ok.quat_from_matrix([[0, 0, 0], [0, 0, 1e160], [0, 0, 0]])  # not a scaled rotation
    assert_unit(out)
    assert out[0] >= 0


def test_expmap_beyond_the_maximum():
    # A rotation about (1, 1, 0); one ulp of |v| is 2^971 rad here, so the angle is arbitrary.
    out = ok.quat_from_expmap([MAX, MAX, 0.0])
    assert_unit(out)
    assert out[1] == out[2] and out[3] == 0


def test_denormal_vector_part():
    v = np.array([-1.6304166312761136e-322, 1e-320, 0.0])
    q = [math.pi / 2, *v]
    scaled = np.ldexp(v, 1070)  # exact: the direction at a normal scale
    axis, angle = ok.axis_angle_from_quat(q)
    np.testing.assert_allclose(axis, scaled / np.linalg.norm(scaled), rtol=0, atol=1e-15)
    # 2 atan2(|v|, w) = 2 |v| / w, a denormal (2 significant digits)
    assert angle == pytest.approx(2 * math.hypot(*v) / (math.pi / 2), rel=1e-2, abs=0)
    e = ok.expmap_from_quat(q)
    assert np.isfinite(e).all() and np.linalg.norm(e) <= 1e-300
    out = ok.convert_rotation(np.array([q]), "quaternion", "axis_angle")
    assert_unit(out[:, 1:])


def test_huge_t():
    # nlerp: ((1 - t) q0 + t q1) / |.| -> (-1, 1, 0, 0) / sqrt 2 for t -> inf.
    out = ok.nlerp([1.0, 0, 0, 0], [0.0, 1, 0, 0], 1e300)
    np.testing.assert_allclose(out, [-math.sqrt(0.5), math.sqrt(0.5), 0, 0], rtol=1e-15)
    q = [1.0, 0.0, 0.0, 0.0]
    for t in (9007199254740996.0, 1e300, -MAX):
        np.testing.assert_array_equal(ok.slerp(q, q, t), q)
        np.testing.assert_array_equal(ok.nlerp(q, q, t), q)
    assert_unit(ok.slerp([0.9, 0.1, 0.3, 0.2], [0.1, 0.9, -0.3, 0.2], [MAX, -MAX, 1e308]))


def test_slerp_nearly_antipodal():
    q0 = np.array([-0.5, -0.5, -0.5, -0.5 * (1 - 4e-13)])
    q0 /= np.linalg.norm(q0)
    q1 = np.array([0.5] * 4)

    def angle(a, b):
        return 2 * math.atan2(np.linalg.norm(a - b), np.linalg.norm(a + b))

    theta = angle(q0, q1)
    for t in (0.0625, 0.5, 0.9):
        out = ok.slerp(q0, q1, t, shortest=False)
        assert_unit(out, 1e-14)
        # On the great circle from q0 to q1: t theta from q0, (1 - t) theta from q1.
        assert angle(q0, out) == pytest.approx(t * theta, abs=1e-12)
        assert angle(out, q1) == pytest.approx((1 - t) * theta, abs=1e-12)


def test_continuous_tiny_and_huge():
    out = ok.quat_make_continuous([[1e-200, 0, 0, 0], [-1e-200, 0, 0, 0]])
    assert out[1, 0] == 1e-200
    # The plain dot 1e600 - 2e600 is NaN; the sign of the true one is negative.
    out = ok.quat_make_continuous([[1e300, 1e300, 0, 0], [1e300, -2e300, 0, 0]])
    np.testing.assert_array_equal(out[1], [-1e300, 2e300, -0.0, -0.0])


def test_key_time_scale_does_not_matter():
    # Only ratios of key times matter: times scaled by a power of two (exact) to denormal spacing
    # or to differences beyond the double maximum give the same samples.
    times = np.array([-1.75, 0.5, 1.5, 1.75])  # 2.25 * 2^1023 overflows
    keys = np.array([[1, 0, 0, 0], [0.6, 0.8, 0, 0], [0, 0.6, 0.8, 0], [0.5, 0.5, 0.5, 0.5]])
    samples = np.array([-1.75, -0.5, 0.5, 0.75, 1.0, 1.5, 1.625, 1.75])
    for method in ("slerp", "squad", "nlerp"):
        ref = ok.interpolate(times, keys, samples, method)
        for scale in (2.0**-1040, 2.0**-1000, 2.0**1023):
            out = ok.interpolate(times * scale, keys, samples * scale, method)
            np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", out, ref)), 1.0, atol=1e-13)
    out = ok.interpolate([-1.7e308, 1.7e308], [[1, 0, 0, 0], [0, 1, 0, 0]], [1e308])
    np.testing.assert_allclose(
        out, ok.interpolate([-1.7, 1.7], [[1, 0, 0, 0], [0, 1, 0, 0]], [1.0]), rtol=1e-15
    )
    np.testing.assert_allclose(
        ok.interpolate_linear([-1.7e308, 1.7e308], [[MAX, -MAX], [MAX, MAX]], [0.0]),
        [[MAX, 0.0]],
        rtol=1e-15,
    )


def test_cross_nearly_parallel():
    # Columns 1e-13 apart: a rotation to rounding, column 0 along c0.
    m = np.array([[1.0, 0.3, 0.0], [2.0, 0.6 + 1e-13, 0.0], [3.0, 0.9, 1.0]])
    out = ok.orthonormalize(m, "cross")
    assert_rotations(out)
    np.testing.assert_allclose(out.T @ out, np.eye(3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[:, 0], m[:, 0] / np.linalg.norm(m[:, 0]), rtol=0, atol=1e-16)
    assert out[:, 0] @ np.cross(m[:, 0], m[:, 1]) == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ValueError, match="parallel"):
        ok.orthonormalize([[1.0, 0.3, 0.0], [2.0, 0.6, 0.0], [3.0, 0.9, 1.0]], "cross")


def test_cross_column_sizes():
    # Only the columns' directions matter: 1e160 beside 1 is the same as 1 beside 1.
    m = np.array([[0.0, 0.0, 0.0], [1.0, 1e160, 0.0], [1.0, 1.0, 1.0]])
    unit = m.copy()
    unit[:, 1] /= 1e160
    out = ok.orthonormalize(m, "cross")
    assert_rotations(out)
    np.testing.assert_allclose(out, ok.orthonormalize(unit, "cross"), rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[:, 0], [0, math.sqrt(0.5), math.sqrt(0.5)], rtol=0, atol=2e-16)


# --- sample counts, bake ranges, fit spacings and argument types ---------------------------


def test_sample_count_limit():
    # More than 10^7 samples per call is refused (also a step of 1e-300, beyond size_t);
    # a 1 048 574-frame range at 4 checks per frame (4.2e6 samples) is not.
    for step in (1e-300, 1e-9, 1e-7):
        with pytest.raises(
            ValueError,
            match=r"step must be below 10000000 \(samples per call\) in step at index 0$",
        ):
            ok.bake_sample_times([0.0, 1.0], step=step)
    with pytest.raises(ValueError, match=r"must be below 10000000"):
        ok.bake_rotation([0.0, 1.0], [[1, 0, 0, 0]] * 2, step=1e-12)
    assert len(ok.bake_sample_times([0.0, 1_048_574.0], step=0.25)) == 4 * 1_048_574 + 1


def test_denormal_step_gives_distinct_samples():
    # A 1e-6 step that underflows to 0 next to the times: equal times still merge.
    t = ok.bake_sample_times([0.0, 1e-323], step=1e-323)
    np.testing.assert_array_equal(t, [0.0, 1e-323])


def test_range_across_the_doubles():
    # Where i * step overflows the samples are still the grid, finite and within the range.
    t = ok.bake_sample_times([0.0, 1.0], start=-MAX, end=-1e-300, step=MAX / 3)
    assert_finite(t)
    assert t[0] == -MAX and t[-1] == -1e-300 and (np.diff(t) > 0).all()
    t = ok.bake_sample_times([0.0], start=-MAX, end=MAX, step=MAX / 2)
    np.testing.assert_array_equal(t, [-MAX, -MAX / 2, 0.0, MAX / 2, MAX])


def test_no_sample_after_end():
    # Where the last grid time rounds past `end` onto a key, `end` stays the last sample.
    end = 0.9999999999999999
    t = ok.bake_sample_times([0.5, 1.0], step=0.5, start=-0.5, end=end)
    np.testing.assert_array_equal(t, [-0.5, 0.0, 0.5, end])


def test_curve_progress_far_from_the_keys():
    # Curves far from the keys hold the progress at a thousand key changes: unit samples.
    keys = [[1, 0, 0, 0], [0, 1, 0, 0]]
    curves = [[1, 0, 0, 0], [1e308, -1e308, 0, 0], [0, 1, 0, 0]]
    baked = ok.bake_rotation([0, 1], keys, step=0.5, curve_values=curves)
    t, v = baked.times, baked.values
    np.testing.assert_array_equal(t, [0.0, 0.5, 1.0])
    assert_unit(v)
    curves[1][0] = math.nan
    with pytest.raises(ValueError, match=r"non-finite value in curve_values at index 1$"):
        ok.bake_rotation([0, 1], keys, step=0.5, curve_values=curves)


@pytest.mark.parametrize(
    ("representation", "keys", "index"),
    [
        ("fixed", [[0.0, 0, 0], [1.7e308, 0, 0]], 1),  # a spin vector beyond the double range
        ("fixed", [[1e32, 1e32, 1e32], [1e32, 1e-304, 0.0]], 0),
        ("euler", [[0.0, 0, 0], [0.0, 0, -1.0000001e9]], 1),
        ("axis_angle", [[0.0, 1, 0, 0], [2e9, 0, 0, 1]], 1),
    ],
)
def test_angle_keys_beyond_the_limit_are_refused(representation, keys, index):
    # Beyond 1e9 rad too few digits of the angle remain to unwrap by whole turns.
    with pytest.raises(
        ValueError, match=rf"angle beyond 1e9 rad .* in key_values at index {index}$"
    ):
        ok.bake_rotation([0.0, 12.5], keys, representation)


def test_angle_keys_at_the_limit():
    # Up to 1e9 rad the bake is that of the keys less whole turns (2 pi N itself is rounded by
    # ~1e-7 rad at this size), and at the keys it keeps their orientations.
    keys = np.array([[1e9, 0.3, -1e9], [1e9 - 40.0, 0.5, -1e9 + 7.0]])
    turns = 2 * np.pi * np.round(keys[0] / (2 * np.pi))
    v = ok.bake_rotation([0.0, 12.0], keys, "fixed", method="axis_angle").values
    small = ok.bake_rotation([0.0, 12.0], keys - turns, "fixed", method="axis_angle").values
    np.testing.assert_allclose(v - turns, small, rtol=0, atol=1e-6)
    for i in (0, -1):
        assert abs(abs(ok.quat_from_angles(keys[i]) @ ok.quat_from_angles(v[i])) - 1) < 1e-12
    # Axis components of any size are axes (1e300 and denormals): unit axes in between.
    aa = [[0.5, 1e300, 0, 0], [2.0, 0, 1e-320, 0]]
    v = ok.bake_rotation([0.0, 1.0], aa, "axis_angle", step=0.25).values
    assert_unit(v[1:-1, 1:])
    got, want = (ok.convert_rotation(x, "axis_angle", "quaternion") for x in (v[[0, -1]], aa))
    np.testing.assert_allclose(np.abs(np.sum(got * want, axis=1)), 1.0, rtol=0, atol=1e-12)


def test_fit_names_its_times_argument():
    # fit_keys' argument is `times` (its samples are not keys).
    with pytest.raises(ValueError, match=r"^fit_keys: .* in times at index 1$"):
        ok.fit_keys([0.0, 0.0], [[1, 0, 0, 0]] * 2)


@pytest.mark.parametrize("exponent", [-120, -100, -50, 0, 50, 100, 120])
def test_fit_handles_at_any_spacing(exponent):
    # Slopes are per span of the samples, so no spacing over- or underflows them. Spacings
    # scaled by powers of two store the same float32 times, scaled: the handles are those of the
    # unscaled fit, scaled (at a tolerance no check step needs inserted samples for).
    scale = 2.0**exponent
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0]) / 4.0
    values = np.array([[0.0, 0, 0], [0.3, 0.1, 0], [0.5, -0.2, 0.1], [0.2, 0, 0], [0.0, 0, 0]])
    want = ok.fit_keys(times, values, "fixed", tolerance=1e-2, candidate=[True] * 5)
    got = ok.fit_keys(times * scale, values, "fixed", tolerance=1e-2, candidate=[True] * 5)
    np.testing.assert_array_equal(got.times, want.times * scale)
    assert got.max_error == want.max_error
    for g, w in (
        (got.handle_left, want.handle_left),
        (got.handle_right, want.handle_right),
    ):
        assert_finite(g)
        np.testing.assert_allclose(g[..., 0], w[..., 0] * scale, rtol=1e-12)
        np.testing.assert_allclose(g[..., 1], w[..., 1], rtol=1e-9, atol=1e-12)


def test_fit_extreme_inputs_give_finite_handles_or_refusals():
    # A slope of 1e310 per unit of time and spacings float32 cannot hold: finite
    # handles and a finite bound of at most π.
    for times in ([0.0, 1e-300, 2e-300], [0.0, 5e-324, 1e38]):
        fit = ok.fit_keys(times, [[0.0, 0, 0], [1e10, 0, 0], [0.0, 0, 0]], "fixed")
        left, right, error = fit.handle_left, fit.handle_right, fit.max_error
        assert_finite(left, right)
        assert 0.0 <= error <= math.pi
    with pytest.raises(ValueError, match=r"beyond float32's range .* in times at index 1$"):
        ok.fit_keys([0.0, 1.5e300], [[1, 0, 0, 0]] * 2)
    with pytest.raises(ValueError, match=r"beyond float32's range .* in values at index 1$"):
        ok.fit_keys([0.0, 1.0], [[1, 0, 0, 0], [MAX, 0, 0, 0]])


def test_fit_refuses_quaternion_channels_near_1e300():
    # Channels near 1e300 are one orientation up to scale, but Blender stores float32: refused
    # at the first row beyond 3.4e38 (the bound would otherwise be infinite); the same rows
    # scaled into float32's range fit, with a finite bound within the tolerance (the samples
    # are one slerp: the fitted curves are straight within float32 storage).
    turn = np.radians(np.arange(5) * 10.0)
    rows = np.stack([np.cos(turn / 2), 0 * turn, 0 * turn, np.sin(turn / 2)], axis=1)
    times = np.arange(5) / 4
    refused = r"^fit_keys: beyond float32's range .* in values at index 0$"
    with pytest.raises(ValueError, match=refused):
        ok.fit_keys(times, rows * 1e300, tolerance=1e-4)
    fit = ok.fit_keys(times, rows * 1e37, tolerance=1e-4)
    kt, kv, error = fit.times, fit.values, fit.max_error
    assert math.isfinite(error) and error <= 1e-4
    got = Rotation.from_quat(kv, scalar_first=True)
    want = Slerp(times, Rotation.from_quat(rows, scalar_first=True))(kt)
    np.testing.assert_allclose((got * want.inv()).magnitude(), 0.0, atol=1e-6)


@pytest.mark.parametrize("name", ["bake_sample_times", "bake_rotation"])
@pytest.mark.parametrize("bad", ["a", b"1", [0.5], object()])
def test_range_bounds_must_be_numbers(name, bad):
    # A TypeError naming the argument.
    f = getattr(ok, name)
    args = ([0.0, 1.0],) if name == "bake_sample_times" else ([0.0, 1.0], [[1, 0, 0, 0]] * 2)
    for arg in ("start", "end"):
        with pytest.raises(TypeError, match=rf"^{name}: {arg} must be a number or None, got "):
            f(*args, **{arg: bad})
    np.testing.assert_array_equal(
        ok.bake_sample_times([0.0, 1.0], start=np.float32(0.5), end=True), [0.5, 1.0]
    )


NOT_NUMBERS = {
    "numeric strings": lambda a: np.asarray(a).astype(str),
    "complex": lambda a: np.asarray(a) + 0j,
    "datetime64": lambda a: np.full(np.shape(a), np.datetime64("2020-01-01")),
    "timedelta64": lambda a: np.full(np.shape(a), np.timedelta64(1, "D")),
    "bytes": lambda a: np.asarray(a).astype(bytes),
}


@pytest.mark.parametrize("kind", list(NOT_NUMBERS))
@pytest.mark.parametrize(("name", "func", "args"), CALLS, ids=CALL_IDS)
def test_values_numpy_would_cast_are_refused(name, func, args, kind):
    # numpy would cast these to float64 (dropping imaginary parts, parsing strings); they are
    # not numbers. Booleans and integers are (test_numeric_dtypes_are_converted).
    for varied in each_replaced(args, NOT_NUMBERS[kind]):
        with pytest.raises(ValueError, match=rf"^{name}: .* must be an array of numbers"):
            func(*varied)


@pytest.mark.parametrize(
    "flags",
    [
        ["a", "b"],
        ["1", "0"],
        [math.nan, 0.0],
        [1j, 0],
        np.array(["2020-01-01"] * 2, "datetime64[D]"),
    ],
)
def test_flags_must_be_booleans(flags):
    # Flags (stepped, fit_keys' required/constant/candidate) are booleans or numbers, not
    # anything numpy casts to bool.
    with pytest.raises(ValueError, match=r"^bake_sample_times: .*stepped"):
        ok.bake_sample_times([0.0, 1.0, 2.0], stepped=flags)
    with pytest.raises(ValueError, match=r"^bake_rotation: .*stepped"):
        ok.bake_rotation([0.0, 1.0, 2.0], [[1, 0, 0, 0]] * 3, stepped=flags)
    for arg in ("required", "constant", "candidate"):
        with pytest.raises(ValueError, match=rf"^fit_keys: .*{arg}"):
            ok.fit_keys([0.0, 1.0], [[1, 0, 0, 0]] * 2, **{arg: flags})


@pytest.mark.parametrize("flags", [[True, False], [1, 0], np.array([3, 0], np.uint8), [1.0, 0.0]])
def test_flags_of_numbers_are_accepted(flags):
    want = ok.bake_sample_times([0.0, 1.0, 2.0], step=0.5, stepped=[True, False])
    np.testing.assert_array_equal(
        ok.bake_sample_times([0.0, 1.0, 2.0], step=0.5, stepped=flags), want
    )
