"""Interpolation of orientkit_native: slerp, nlerp, piecewise slerp/squad/nlerp, the textbook's
comparison schemes (direct linear interpolation, axis–angle interpolation of Fig. 2.22).

Oracles: scipy.spatial.transform.Slerp (shortest-path piecewise slerp), the closed forms of
slerp/nlerp, and numerical angular velocities for squad's C1 continuity.
"""

import numpy as np
import orientkit_native as ok
import pytest
from hypothesis import given
from hypothesis import strategies as st
from orientkit_oracle import (
    IDENTITY,
    angle_between,
    conj,
    hamilton,
    normalize,
    quat_dist,
    random_quats,
    random_scaled_quats,
    rot,
    unit_interval,
    unit_quats,
    wxyz,
)
from scipy.spatial.transform import Rotation, Slerp

METHODS = tuple(ok.INTERPOLATION_METHODS)
N = 1000
TOL = 1e-12


def rng(seed):
    return np.random.default_rng(seed)


def slerp_ref(q0, q1, t):
    """Closed-form slerp along the great circle through q0 and q1 as given (no sign flip)."""
    q0 = normalize(q0)
    q1 = normalize(q1)
    t = np.asarray(t, dtype=float)[..., None]
    omega = np.arccos(np.clip(np.sum(q0 * q1, axis=-1, keepdims=True), -1, 1))
    return (np.sin((1 - t) * omega) * q0 + np.sin(t * omega) * q1) / np.sin(omega)


def shorter(q0, q1):
    """q1 with the sign that puts it on q0's side."""
    q0 = normalize(q0)
    q1 = normalize(q1)
    return np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)


def unfolded_angle(q0, q):
    """Rotation angle in [0, 2 pi] from q0 to q, keeping the sign of w: a path that goes the
    long way round travels more than pi."""
    rel = hamilton(conj(normalize(q0)), normalize(q))
    return 2 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), rel[..., 0])


def assert_unit(q, tol=TOL):
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=tol)


# ---------------------------------------------------------------------------------------------
# slerp


def test_slerp_matches_scipy_slerp():
    r = rng(1)
    q0 = random_scaled_quats(r, N)  # keys need not be unit
    q1 = random_scaled_quats(r, N)
    t = r.uniform(0, 1, N)
    out = ok.slerp(q0, q1, t)
    assert out.shape == (N, 4) and out.dtype == np.float64
    assert_unit(out)
    for i in range(0, N, 5):
        expected = wxyz(Slerp([0.0, 1.0], rot(np.stack([q0[i], q1[i]])))([t[i]]))
        assert quat_dist(out[i], expected) < TOL
    # Shortest path: the closed form toward the q1 on q0's side, sign included.
    np.testing.assert_allclose(out, slerp_ref(q0, shorter(q0, q1), t), rtol=0, atol=TOL)
    assert np.all(np.sum(out * q0, axis=-1) >= 0)


def test_slerp_end_points_and_constant_speed():
    r = rng(2)
    q0 = random_quats(r, N)
    q1 = random_quats(r, N)
    np.testing.assert_allclose(ok.slerp(q0, q1, 0.0), q0, rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.slerp(q0, q1, 1.0), shorter(q0, q1), rtol=0, atol=TOL)
    total = angle_between(q0, q1)
    for t in (0.1, 0.25, 0.5, 0.9):
        out = ok.slerp(q0, q1, t)
        np.testing.assert_allclose(angle_between(q0, out), t * total, rtol=0, atol=TOL)
        np.testing.assert_allclose(angle_between(out, q1), (1 - t) * total, rtol=0, atol=TOL)


@given(unit_quats, unit_quats, unit_interval)
def test_slerp_hypothesis(q0, q1, t):
    out = ok.slerp(q0, q1, t)
    assert_unit(out)
    if abs(np.dot(q0, q1)) > 1e-9:
        expected = wxyz(Slerp([0.0, 1.0], rot(np.stack([q0, q1])))([t]))
        assert quat_dist(out, expected) < TOL
    else:
        # Keys a half turn apart (q0 . q1 = 0): both directions are equally short.
        options = [slerp_ref(q0, q1, t), slerp_ref(q0, -q1, t)]
        assert min(quat_dist(out, o) for o in options) < TOL
    # Constant angular speed: the angle travelled is t times the angle between the keys.
    assert abs(angle_between(q0, out) - t * angle_between(q0, q1)) < TOL


def test_slerp_long_way():
    r = rng(3)
    q0 = random_quats(r, N)
    q1 = random_quats(r, N)
    q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) > 0, -q1, q1)  # q0 . q1 < 0
    omega = np.arccos(np.sum(q0 * q1, axis=-1))
    keep = np.sin(omega) > 1e-3  # closed form well conditioned
    q0, q1, omega = q0[keep], q1[keep], omega[keep]
    t = r.uniform(0, 1, len(q0))
    out = ok.slerp(q0, q1, t, shortest=False)
    assert_unit(out)
    np.testing.assert_allclose(out, slerp_ref(q0, q1, t), rtol=0, atol=TOL)
    # The rotation angle travelled is 2 t omega; the whole path (t = 1) exceeds pi, i.e. it
    # goes the long way, while the shortest path travels 2 (pi - omega) < pi.
    np.testing.assert_allclose(unfolded_angle(q0, out), 2 * t * omega, rtol=0, atol=TOL)
    end = ok.slerp(q0, q1, np.ones(len(q0)), shortest=False)
    assert np.all(unfolded_angle(q0, end) > np.pi)
    np.testing.assert_allclose(
        unfolded_angle(q0, ok.slerp(q0, q1, 1.0)), 2 * (np.pi - omega), rtol=0, atol=TOL
    )
    # When the keys are already on the same side, shortest=False changes nothing.
    np.testing.assert_allclose(
        ok.slerp(q0, -q1, t, shortest=False), ok.slerp(q0, -q1, t), rtol=0, atol=TOL
    )


def test_slerp_identical_and_antipodal_keys():
    q = random_quats(rng(4), 20)
    t = np.linspace(0, 1, 20)
    for q1 in (q, -q, 3 * q, -0.5 * q):
        np.testing.assert_allclose(ok.slerp(q, q1, t), q, rtol=0, atol=TOL)  # stays put
        np.testing.assert_allclose(ok.nlerp(q, q1, t), q, rtol=0, atol=TOL)
    # shortest=False from q to -q: a full turn, no unique great circle; the result stays
    # finite and unit, with q . out = cos(t pi) on any great circle through q and -q.
    out = ok.slerp(q, -q, t, shortest=False)
    assert np.all(np.isfinite(out))
    assert_unit(out)
    np.testing.assert_allclose(np.sum(q * out, axis=-1), np.cos(t * np.pi), rtol=0, atol=TOL)


def test_slerp_broadcasting():
    r = rng(5)
    q0 = random_quats(r, 5).reshape(5, 1, 4)
    q1 = random_quats(r, 3).reshape(1, 3, 4)
    t = r.uniform(0, 1, 3)
    for f in (ok.slerp, ok.nlerp):
        out = f(q0, q1, t)
        assert out.shape == (5, 3, 4)
        full = f(
            np.broadcast_to(q0, (5, 3, 4)).reshape(-1, 4),
            np.broadcast_to(q1, (5, 3, 4)).reshape(-1, 4),
            np.broadcast_to(t, (5, 3)).reshape(-1),
        )
        np.testing.assert_array_equal(out.reshape(-1, 4), full)
    # Many t for one pair; scalar t.
    assert ok.slerp(q0[0, 0], q1[0, 0], np.linspace(0, 1, 7)).shape == (7, 4)
    assert ok.slerp(q0[0, 0], q1[0, 0], 0.5).shape == (4,)


def test_slerp_and_nlerp_are_scale_invariant():
    # Any non-zero multiple of q is the same rotation.
    r = rng(6)
    q0 = random_quats(r, N)
    q1 = random_quats(r, N)
    t = r.uniform(0, 1, N)
    s0 = 10.0 ** r.uniform(-3, 3, (N, 1))
    s1 = 10.0 ** r.uniform(-3, 3, (N, 1))
    for f in (ok.slerp, ok.nlerp):
        np.testing.assert_allclose(f(q0 * s0, q1 * s1, t), f(q0, q1, t), rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# nlerp


def test_nlerp_is_normalised_lerp_on_shorter_arc():
    r = rng(7)
    q0 = random_quats(r, N)
    q1 = random_quats(r, N)
    t = r.uniform(0, 1, N)
    out = ok.nlerp(q0, q1, t)
    assert out.shape == (N, 4) and out.dtype == np.float64
    assert_unit(out)
    q1s = shorter(q0, q1)
    np.testing.assert_allclose(out, normalize((1 - t[:, None]) * q0 + t[:, None] * q1s), atol=TOL)
    # On the shorter arc between the keys: the two partial angles add up to the key angle,
    # which is at most pi.
    np.testing.assert_allclose(
        angle_between(q0, out) + angle_between(out, q1), angle_between(q0, q1), atol=TOL
    )
    assert np.all(np.sum(out * q0, axis=-1) >= 0)
    np.testing.assert_allclose(ok.nlerp(q0, q1, 0.0), q0, rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.nlerp(q0, q1, 1.0), q1s, rtol=0, atol=TOL)


@given(unit_quats, unit_quats, unit_interval)
def test_nlerp_hypothesis(q0, q1, t):
    out = ok.nlerp(q0, q1, t)
    q1s = shorter(q0, q1)
    lerp = (1 - t) * q0 + t * q1s
    if np.linalg.norm(lerp) > 1e-3:  # normalization well conditioned
        np.testing.assert_allclose(out, normalize(lerp), rtol=0, atol=TOL)
    assert_unit(out)


# ---------------------------------------------------------------------------------------------
# quat_make_continuous


def test_quat_make_continuous():
    r = rng(8)
    # A smooth path with random sign flips and scales.
    path = ok.slerp(random_quats(r, 1)[0], random_quats(r, 1)[0], np.linspace(0, 1, 200))
    q = path * r.choice([-1.0, 1.0], (200, 1)) * r.uniform(0.5, 2, (200, 1))
    out = ok.quat_make_continuous(q)
    expected = q.copy()
    for i in range(1, len(q)):
        if np.dot(expected[i - 1], expected[i]) < 0:
            expected[i] = -expected[i]
    np.testing.assert_array_equal(out, expected)
    assert np.all(np.sum(out[1:] * out[:-1], axis=-1) >= 0)
    assert np.max(quat_dist(out, q)) < TOL  # same rotations


# ---------------------------------------------------------------------------------------------
# interpolate(): piecewise slerp / squad / nlerp


def smooth_keys(seed, k=6, max_step=1.5):
    """k keys with steps of at most max_step radians, random signs and non-unit magnitudes,
    at non-uniform increasing times."""
    r = rng(seed)
    steps = normalize(r.standard_normal((k, 3))) * r.uniform(0.2, max_step, (k, 1))
    keys = [random_quats(r, 1)[0]]
    for s in steps[1:]:
        keys.append(hamilton(wxyz(Rotation.from_rotvec(s)), keys[-1]))
    keys = np.array(keys) * r.choice([-1.0, 1.0], (k, 1)) * r.uniform(0.5, 2, (k, 1))
    times = np.concatenate([[-0.7], -0.7 + np.cumsum(r.uniform(0.2, 2.0, k - 1))])
    return times, keys


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_passes_through_keys_and_holds_ends(method):
    times, keys = smooth_keys(10)
    out = ok.interpolate(times, keys, times, method)
    assert out.shape == (len(times), 4) and out.dtype == np.float64
    assert_unit(out)
    assert np.max(quat_dist(out, keys)) < TOL
    # Sign-continuous at the keys: the keys made continuous, up to one overall sign.
    cont = ok.quat_make_continuous(normalize(keys))
    sign = np.sign(np.dot(out[0], cont[0]))
    np.testing.assert_allclose(out, sign * cont, rtol=0, atol=TOL)
    # Constant extrapolation: the first/last key outside the key range, continuous with inside.
    before = ok.interpolate(times, keys, [times[0] - 100, times[0] - 1e-9, times[0]], method)
    after = ok.interpolate(times, keys, [times[-1], times[-1] + 1e-9, times[-1] + 100], method)
    np.testing.assert_allclose(before, np.tile(out[0], (3, 1)), rtol=0, atol=TOL)
    np.testing.assert_allclose(after, np.tile(out[-1], (3, 1)), rtol=0, atol=TOL)


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_sign_continuous_and_unit(method):
    times, keys = smooth_keys(11, k=8, max_step=2.8)  # some steps close to a half turn
    s = np.linspace(times[0] - 1, times[-1] + 1, 5001)
    out = ok.interpolate(times, keys, s, method)
    assert out.shape == (len(s), 4)
    assert_unit(out)
    # Dense samples of a continuous curve: neighbours are close on the 3-sphere.
    dots = np.sum(out[1:] * out[:-1], axis=-1)
    assert np.all(dots > 0.99)


def test_interpolate_slerp_matches_scipy_slerp():
    times, keys = smooth_keys(12, k=7, max_step=2.5)
    s = np.sort(rng(13).uniform(times[0], times[-1], N))
    out = ok.interpolate(times, keys, s, "slerp")
    expected = wxyz(Slerp(times, rot(keys))(s))
    assert np.max(quat_dist(out, expected)) < TOL


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_many_keys_random_samples(method):
    # 60 keys, samples in random order and exactly on interior keys: each sample is found in
    # its own segment, whatever the previous sample was.
    times, keys = smooth_keys(23, k=60, max_step=1.0)
    r = rng(24)
    s = np.concatenate([r.uniform(times[0] - 1, times[-1] + 1, 500), times[::3]])
    r.shuffle(s)
    out = ok.interpolate(times, keys, s, method)
    one_by_one = np.array([ok.interpolate(times, keys, [x], method)[0] for x in s])
    # The same rotations; the sign of each output may differ, as the output sequence is made
    # sign-continuous in sample order.
    assert np.max(quat_dist(out, one_by_one)) < 1e-15
    if method == "slerp":
        inside = (s >= times[0]) & (s <= times[-1])
        expected = wxyz(Slerp(times, rot(keys))(s[inside]))
        assert np.max(quat_dist(out[inside], expected)) < TOL


def test_interpolate_slerp_constant_speed_per_segment():
    times, keys = smooth_keys(14)
    unit = normalize(keys)
    for i in range(len(times) - 1):
        u = np.linspace(0, 1, 11)
        out = ok.interpolate(times, keys, times[i] + u * (times[i + 1] - times[i]), "slerp")
        total = angle_between(unit[i], unit[i + 1])
        np.testing.assert_allclose(angle_between(unit[i], out), u * total, rtol=0, atol=TOL)
        # And it is the two-key slerp of the segment.
        assert np.max(quat_dist(out, ok.slerp(unit[i], unit[i + 1], u))) < TOL


def test_interpolate_nlerp_per_segment():
    times, keys = smooth_keys(15)
    unit = normalize(keys)
    for i in range(len(times) - 1):
        u = np.linspace(0, 1, 11)
        out = ok.interpolate(times, keys, times[i] + u * (times[i + 1] - times[i]), "nlerp")
        q1 = shorter(unit[i], unit[i + 1])
        expected = normalize((1 - u[:, None]) * unit[i] + u[:, None] * q1)
        assert np.max(quat_dist(out, expected)) < TOL


def test_interpolate_default_method_is_slerp():
    times, keys = smooth_keys(16)
    s = np.linspace(times[0], times[-1], 50)
    np.testing.assert_array_equal(
        ok.interpolate(times, keys, s), ok.interpolate(times, keys, s, "slerp")
    )


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_unsorted_samples(method):
    times, keys = smooth_keys(17)
    s = np.linspace(times[0] - 1, times[-1] + 1, 301)
    perm = rng(18).permutation(len(s))
    sorted_out = ok.interpolate(times, keys, s, method)
    shuffled = ok.interpolate(times, keys, s[perm], method)
    # Same rotations per sample, whatever the order; the (S, 4) output is sign-continuous as a
    # sequence, so signs follow the sample order.
    assert np.max(quat_dist(shuffled, sorted_out[perm])) < 1e-15
    assert np.all(np.sum(shuffled[1:] * shuffled[:-1], axis=-1) >= 0)


def body_rotvec(q_ref, q):
    """Rotation vector of q_ref^-1 q (the rotation from q_ref to q in q_ref's local frame)."""
    return (rot(q_ref).inv() * rot(q)).as_rotvec()


def one_sided_velocities(times, keys, method, h):
    """Angular velocity (local frame) just left and right of each interior key, by one-sided
    second-order differences of f(s) = log(q(t_k)^-1 q(t_k + s)), f(0) = 0."""
    left, right = [], []
    for tk in times[1:-1]:
        s = tk + np.array([-2 * h, -h, 0.0, h, 2 * h])
        q = ok.interpolate(times, keys, s, method)
        f = body_rotvec(np.tile(q[2], (5, 1)), q)
        right.append((4 * f[3] - f[4]) / (2 * h))
        left.append((f[0] - 4 * f[1]) / (2 * h))
    return np.array(left), np.array(right)


def test_squad_is_c1_at_interior_keys_with_non_uniform_times():
    times = np.array([0.0, 0.3, 1.5, 1.9, 4.0, 4.2])
    _, keys = smooth_keys(19, k=len(times))
    h = 1e-5
    left, right = one_sided_velocities(times, keys, "squad", h)
    speed = np.linalg.norm(right, axis=-1)
    assert np.all(speed > 0.05)  # a real motion at each key
    # Truncation O(h^2 f''') ~ 1e-8 and rounding ~ eps / h ~ 1e-11: a bound of 1e-6 relative to
    # the angular speed is far below any velocity jump.
    jump = np.linalg.norm(left - right, axis=-1)
    assert np.all(jump < 1e-6 * (1 + speed)), jump / speed
    # The same measurement does see the corners of piecewise slerp (a test with power).
    left_s, right_s = one_sided_velocities(times, keys, "slerp", h)
    assert np.all(np.linalg.norm(left_s - right_s, axis=-1) > 1e-2)


@pytest.mark.parametrize("seed", range(5))
def test_squad_c1_random_spacing(seed):
    r = rng(100 + seed)
    k = 7
    times = np.cumsum(r.uniform(0.05, 3.0, k))
    _, keys = smooth_keys(200 + seed, k=k, max_step=1.2)
    left, right = one_sided_velocities(times, keys, "squad", 1e-5)
    speed = np.maximum(np.linalg.norm(left, axis=-1), np.linalg.norm(right, axis=-1))
    assert np.all(np.linalg.norm(left - right, axis=-1) < 1e-6 * (1 + speed))


def test_squad_two_keys_stays_on_the_great_circle():
    r = rng(20)
    for _ in range(20):
        q0, q1 = random_quats(r, 2)
        times = np.sort(r.uniform(-5, 5, 2))
        s = np.linspace(times[0], times[1], 41)[1:-1]
        out = ok.interpolate(times, np.stack([q0, q1]), s, "squad")
        # Every sample is a rotation about the key axis from q0: the axis of q0^-1 q(t).
        key_axis = normalize(hamilton(conj(q0), shorter(q0, q1))[1:])
        rel = hamilton(conj(q0), out)
        rel *= np.sign(rel[:, :1])
        axis = normalize(rel[:, 1:])
        np.testing.assert_allclose(axis, np.tile(key_axis, (len(s), 1)), rtol=0, atol=1e-10)
        # With the end tangents a0 = q0 and b1 = q1 both inner slerps of Shoemake's squad are
        # slerp(q0, q1, t), so the 2-key squad is exactly slerp (no easing).
        u = (s - times[0]) / (times[1] - times[0])
        assert np.max(quat_dist(out, ok.slerp(q0, q1, u))) < TOL


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_one_key(method):
    q = np.array([0.3, -0.2, 0.9, 0.1])
    out = ok.interpolate([2.0], [q], [-10.0, 2.0, 2.5, 100.0], method)
    assert out.shape == (4, 4)
    assert np.max(quat_dist(out, q)) < TOL
    assert_unit(out)


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_identical_and_antipodal_keys(method):
    q = normalize(np.array([0.3, -0.2, 0.9, 0.1]))
    s = np.linspace(-1, 4, 101)
    for keys in ([q, q, q, q], [q, -q, q, -q], [2 * q, -0.5 * q, q, -q]):
        out = ok.interpolate([0.0, 1.0, 1.5, 3.0], keys, s, method)
        assert np.all(np.isfinite(out))
        assert_unit(out)
        assert np.max(quat_dist(out, q)) < TOL
        assert np.all(np.sum(out[1:] * out[:-1], axis=-1) > 0)  # no sign flips


@pytest.mark.parametrize("method", METHODS)
def test_interpolate_half_turn_step(method):
    # Two keys exactly a half turn apart (q0 . q1 = 0): still finite, unit, through the keys.
    q0 = IDENTITY
    q1 = np.array([0.0, 0.0, 1.0, 0.0])
    s = np.linspace(0, 1, 21)
    out = ok.interpolate([0.0, 1.0], [q0, q1], s, method)
    assert np.all(np.isfinite(out))
    assert_unit(out)
    assert quat_dist(out[0], q0) < TOL and quat_dist(out[-1], q1) < TOL
    if method != "nlerp":
        np.testing.assert_allclose(angle_between(q0, out), s * np.pi, rtol=0, atol=TOL)


@given(st.lists(unit_quats, min_size=2, max_size=6), st.data())
def test_interpolate_hypothesis(keys, data):
    k = len(keys)
    gaps = data.draw(st.lists(st.floats(0.01, 10.0), min_size=k - 1, max_size=k - 1))
    times = np.concatenate([[0.0], np.cumsum(gaps)])
    method = data.draw(st.sampled_from(METHODS))
    s = np.concatenate([times, np.linspace(-1, times[-1] + 1, 50)])
    out = ok.interpolate(times, np.array(keys), s, method)
    assert np.all(np.isfinite(out))
    assert_unit(out)
    assert np.max(quat_dist(out[:k], np.array(keys))) < TOL


# ---------------------------------------------------------------------------------------------
# interpolate_linear: the textbook's direct interpolation of components


@pytest.mark.parametrize("value_shape", [(), (3,), (3, 3), (2, 4)])
def test_interpolate_linear_closed_form(value_shape):
    r = rng(21)
    times = np.array([-1.0, 0.0, 0.5, 2.0, 2.25])
    values = r.standard_normal((len(times),) + value_shape)
    s = np.linspace(-3, 4, 57)
    out = ok.interpolate_linear(times, values, s)
    assert out.shape == (len(s),) + value_shape and out.dtype == np.float64
    flat = values.reshape(len(times), -1)
    expected = np.stack([np.interp(s, times, flat[:, j]) for j in range(flat.shape[1])], axis=-1)
    np.testing.assert_allclose(out.reshape(len(s), -1), expected, rtol=0, atol=TOL)


def test_interpolate_linear_one_key():
    out = ok.interpolate_linear([1.0], [[1.0, 2.0, 3.0]], [0.0, 1.0, 5.0])
    np.testing.assert_array_equal(out, np.tile([1.0, 2.0, 3.0], (3, 1)))


# ---------------------------------------------------------------------------------------------
# interpolate_axis_angle: textbook Fig. 2.22


def vector_slerp(a0, a1, u):
    a0 = normalize(a0)
    a1 = normalize(a1)
    phi = np.arctan2(np.linalg.norm(np.cross(a0, a1)), np.dot(a0, a1))
    u = np.asarray(u)[:, None]
    return (np.sin((1 - u) * phi) * a0 + np.sin(u * phi) * a1) / np.sin(phi)


def test_axis_angle_same_axis_interpolates_angle_linearly():
    axis = np.array([1.0, -2.0, 0.5])
    times = np.array([0.0, 1.0, 3.0])
    angles = np.array([0.2, 2.5, -1.0])
    s = np.linspace(-1, 4, 41)
    axes, out = ok.interpolate_axis_angle(times, [axis, 3 * axis, 0.1 * axis], angles, s)
    assert axes.shape == (len(s), 3) and out.shape == (len(s),)
    np.testing.assert_allclose(axes, np.tile(normalize(axis), (len(s), 1)), rtol=0, atol=TOL)
    np.testing.assert_allclose(out, np.interp(s, times, angles), rtol=0, atol=TOL)


def test_axis_angle_perpendicular_axes_bisector():
    x = np.array([2.0, 0.0, 0.0])
    y = np.array([0.0, 0.5, 0.0])
    axes, angles = ok.interpolate_axis_angle([0.0, 1.0], [x, y], [0.4, 1.2], [0.5])
    np.testing.assert_allclose(axes[0], normalize([1.0, 1.0, 0.0]), rtol=0, atol=TOL)
    np.testing.assert_allclose(angles[0], 0.8, rtol=0, atol=TOL)
    # The whole quarter circle: axis at u is (cos(u pi/2), sin(u pi/2), 0).
    u = np.linspace(0, 1, 21)
    axes, _ = ok.interpolate_axis_angle([0.0, 1.0], [x, y], [0.4, 1.2], u)
    expected = np.stack([np.cos(u * np.pi / 2), np.sin(u * np.pi / 2), 0 * u], axis=-1)
    np.testing.assert_allclose(axes, expected, rtol=0, atol=TOL)


def test_axis_angle_general_closed_form():
    r = rng(22)
    times = np.array([0.0, 0.4, 1.9, 2.0])
    key_axes = r.standard_normal((4, 3)) * r.uniform(0.1, 10, (4, 1))
    key_angles = r.uniform(-np.pi, np.pi, 4)
    s = np.linspace(-0.5, 2.5, 121)
    axes, angles = ok.interpolate_axis_angle(times, key_axes, key_angles, s)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, rtol=0, atol=TOL)
    np.testing.assert_allclose(angles, np.interp(s, times, key_angles), rtol=0, atol=TOL)
    for i, si in enumerate(s):
        if si <= times[0]:
            expected = normalize(key_axes[0])
        elif si >= times[-1]:
            expected = normalize(key_axes[-1])
        else:
            j = np.searchsorted(times, si, side="right") - 1
            u = (si - times[j]) / (times[j + 1] - times[j])
            expected = vector_slerp(key_axes[j], key_axes[j + 1], [u])[0]
        np.testing.assert_allclose(axes[i], expected, rtol=0, atol=TOL)


def test_axis_angle_antiparallel_axes():
    a0 = np.array([0.0, 0.0, 1.0])
    u = np.linspace(0, 1, 11)
    axes, _ = ok.interpolate_axis_angle([0.0, 1.0], [a0, -a0], [1.0, 1.0], u)
    assert np.all(np.isfinite(axes))
    np.testing.assert_allclose(np.linalg.norm(axes, axis=-1), 1.0, rtol=0, atol=TOL)
    # Turning by u * pi in some plane containing a0: the angle from a0 is u pi.
    from_a0 = np.arctan2(np.linalg.norm(np.cross(axes, a0), axis=-1), axes @ a0)
    np.testing.assert_allclose(from_a0, u * np.pi, rtol=0, atol=TOL)
    np.testing.assert_allclose(axes[-1], -a0, rtol=0, atol=TOL)
