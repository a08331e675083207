"""slerp_keys: quaternion keys whose per-channel cubic Bezier curves play slerp.

Oracles: the cubic Bezier of each channel written out here from the returned keys and handles
(Bernstein form), normalized, against scipy's Slerp of the keys at random times; the distance
of the normalized curve from the plane span(q0, q1) of its keys (slerp's great circle).
"""

import numpy as np
import orientkit_native as ok
import pytest
from orientkit_oracle import normalize
from scipy.spatial.transform import Rotation, Slerp

DEG = np.pi / 180


def rng(seed):
    return np.random.default_rng(seed)


def wxyz(xyzw):
    return np.roll(xyzw, 1, axis=-1)


def xyzw(q):
    return np.roll(q, -1, axis=-1)


def bezier(result, i, u):
    """The four channels' cubic Bezier of output segment i at the fractions u (S,): the handle
    times are at thirds, checked here, so the fraction of time is the curve parameter."""
    span = result.times[i + 1] - result.times[i]
    np.testing.assert_allclose(result.handle_right[i, :, 0], result.times[i] + span / 3)
    np.testing.assert_allclose(result.handle_left[i + 1, :, 0], result.times[i + 1] - span / 3)
    p0, p3 = result.values[i], result.values[i + 1]
    p1, p2 = result.handle_right[i, :, 1], result.handle_left[i + 1, :, 1]
    u = np.asarray(u)[:, None]
    return (1 - u) ** 3 * p0 + 3 * u * (1 - u) ** 2 * p1 + 3 * u**2 * (1 - u) * p2 + u**3 * p3


def angle_to(a, b):
    """Rotation angle between (S, 4) quaternions of any sign and length."""
    a, b = normalize(a), normalize(b)
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0, -b, b)
    # From the chords: accurate for small angles, where arccos of the dot is not.
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def plane_distance(p, q0, q1):
    """Distance of the unit (S, 4) p from span(q0, q1)."""
    basis, _ = np.linalg.qr(np.stack([q0, q1], axis=1))
    p = normalize(p)
    return np.linalg.norm(p - (p @ basis) @ basis.T, axis=-1)


def random_pair(gen, step_deg):
    q0 = normalize(gen.normal(size=4))
    axis = normalize(gen.normal(size=3))
    turn = Rotation.from_rotvec(axis * step_deg * DEG)
    q1 = wxyz((Rotation.from_quat(xyzw(q0)) * turn).as_quat())
    return q0, q1 * gen.choice([-1.0, 1.0])


@pytest.mark.parametrize(("step", "bound"), [(45, 0.00014), (90, 0.0029), (179, 0.0755)])
def test_bezier_is_on_the_great_circle_within_the_speed_error(step, bound):
    gen = rng(step)
    for _ in range(100):
        q0, q1 = random_pair(gen, gen.uniform(0.5, 1.0) * step)
        times = np.sort(gen.uniform(-20, 20, size=2))
        result = ok.slerp_keys(times, [q0, q1])
        u = gen.uniform(0, 1, size=200)
        p = bezier(result, 0, u)
        assert plane_distance(p, q0, q1).max() < 1e-12
        reference = Slerp(times, Rotation.from_quat(xyzw(np.stack([q0, q1]))))
        want = wxyz(reference(times[0] + u * (times[1] - times[0])).as_quat())
        error = angle_to(p, want)
        assert error.max() <= bound * DEG
        assert error.max() <= result.segment_error[0] * (1 + 1e-7) + 1e-12


def test_keys_keep_their_values_and_frames_up_to_sign():
    gen = rng(1)
    keys = [normalize(gen.normal(size=4))]
    for _ in range(6):
        keys.append(random_pair(gen, gen.uniform(20, 179))[1])
    keys = np.array(keys)
    keys[0] *= 1.3  # a key of another length keeps it too
    times = np.cumsum(gen.uniform(2, 15, size=7))
    # tolerance 0: no key added (at the default 0.5 degree the first segment, whose key changes
    # length, gets one).
    result = ok.slerp_keys(times, keys, tolerance=0.0)
    np.testing.assert_array_equal(result.times, times)
    np.testing.assert_array_equal(result.source, np.arange(7))
    signs = np.where(result.flipped, -1.0, 1.0)[:, None]
    np.testing.assert_array_equal(result.values, keys * signs)
    assert (np.sum(result.values[:-1] * result.values[1:], axis=1) >= 0).all()
    assert result.free_left.all() and result.free_right.all()
    # The outer handles mirror the inner ones.
    np.testing.assert_allclose(
        result.handle_left[0] + result.handle_right[0], 2 * np.c_[[times[0]] * 4, result.values[0]]
    )


def test_flags_and_inserted_keys():
    q0, q1 = random_pair(rng(2), 179)
    q1 = q1 if np.dot(q0, q1) >= 0 else -q1
    q2 = random_pair(rng(3), 170)[1]
    times = [0.0, 10.0, 20.0]
    linear = ok.slerp_keys(times, [q0, q1, q2], slerp=[True, False, False], keep_sign=[0, 1, 0])
    assert list(linear.free_left) == [True, True, False]
    assert list(linear.free_right) == [True, False, False]
    assert not linear.flipped[2]  # the linear segment keeps its keys' relative sign
    assert linear.segment_error[1] == 0.0
    tight = ok.slerp_keys(times, [q0, q1, q2], tolerance=0.01 * DEG, min_spacing=0.01)
    inserted = tight.source < 0
    assert inserted.sum() == 2  # 179 and 170 degrees: one key each halves them within 0.01
    assert (tight.segment_error <= 0.01 * DEG).all()
    for i in range(len(tight.times) - 1):
        u = np.linspace(0, 1, 101)
        want = Slerp(tight.times[i : i + 2], Rotation.from_quat(xyzw(tight.values[i : i + 2])))(
            tight.times[i] + u * (tight.times[i + 1] - tight.times[i])
        )
        assert angle_to(bezier(tight, i, u), wxyz(want.as_quat())).max() <= 0.01 * DEG


@pytest.mark.parametrize(
    ("keys", "times", "argument", "index"),
    [
        ([[1, 0, 0, 0], [np.nan, 0, 0, 1]], [0, 1], "key_quats", 1),
        ([[1, 0, 0, 0], [0, 0, 0, 0]], [0, 1], "key_quats", 1),
        ([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]], [0, 2, 2], "key_times", 2),
        ([[1, 0, 0, 0], [0, 1, 0, 0]], [0, np.inf], "key_times", 1),
    ],
)
def test_bad_keys_name_the_argument_and_index(keys, times, argument, index):
    with pytest.raises(ValueError, match=f"slerp_keys: .* in {argument} at index {index}") as info:
        ok.slerp_keys(times, keys)
    assert info.value.argument == argument and info.value.index == index


def test_bad_flags_and_options():
    with pytest.raises(ValueError, match="slerp must be a boolean array of shape"):
        ok.slerp_keys([0, 1], [[1, 0, 0, 0]] * 2, slerp=[True])
    with pytest.raises(ValueError, match="tolerance"):
        ok.slerp_keys([0, 1], [[1, 0, 0, 0]] * 2, tolerance=-1.0)
    with pytest.raises(ValueError, match="at least one key"):
        ok.slerp_keys(np.zeros(0), np.zeros((0, 4)))
