"""bake_sample_times, bake_rotation, convert_rotation and fit_keys against closed forms, scipy and
the piecewise interpolation they build on."""

import numpy as np
import orientkit_native as ok
import pytest
from scipy.spatial.transform import Rotation, Slerp

ORDERS = "xyz xzy yxz yzx zxy zyx xyx xzx yxy yzy zxz zyz".split()


def rotation_angle(a, b):
    """Rotation angle between (..., 4) quaternions [w, x, y, z], either sign: 4 atan2 of the
    chord lengths, accurate near 0 (arccos of the dot product is not)."""
    a, b = ok.quat_normalize(a), ok.quat_normalize(b)
    b = b * np.sign(np.sum(a * b, axis=-1, keepdims=True) + 0.0)
    b[np.sum(a * b, axis=-1) == 0] *= 1
    return 4 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))


def as_quats(values, representation, order="xyz"):
    return ok.convert_rotation(values, representation, "quaternion", order)


def test_sample_times_grid_keys_and_stepped_segments():
    times = ok.bake_sample_times([0.0, 2.5, 10.0], step=3.0)
    np.testing.assert_array_equal(times, [0.0, 2.5, 3.0, 6.0, 9.0, 10.0])
    held = ok.bake_sample_times([0.0, 2.5, 10.0], step=1.0, stepped=[False, True])
    np.testing.assert_array_equal(held, [0.0, 1.0, 2.0, 2.5, 10.0])
    ranged = ok.bake_sample_times([0.0, 10.0], step=4.0, start=-2.0, end=7.0)
    np.testing.assert_array_equal(ranged, [-2.0, 0.0, 2.0, 6.0, 7.0])


def test_quaternion_slerp_bake_equals_interpolate():
    rng = np.random.default_rng(1)
    keys = rng.normal(size=(5, 4))
    frames = np.array([1.0, 4.0, 9.0, 10.0, 30.0])
    baked = ok.bake_rotation(frames, keys, "quaternion", step=1.0)
    times, values, constant = baked.times, baked.values, baked.constant
    np.testing.assert_array_equal(times, np.arange(1.0, 31.0))
    assert not constant.any()
    expected = ok.interpolate(frames, keys, times)
    assert rotation_angle(values, expected).max() < 1e-12
    # Sign-continuous, starting on the first key's side as keyed.
    assert (np.sum(values[1:] * values[:-1], axis=1) > 0).all()
    assert values[0] @ keys[0] > 0


def test_euler_spin_keeps_keyed_turns():
    keys = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 720.0]])
    spun = ok.bake_rotation([0.0, 10.0], keys, "fixed", "xyz").values
    np.testing.assert_allclose(np.degrees(spun[:, 2]), np.arange(0.0, 721.0, 72.0), atol=1e-9)
    still = ok.bake_rotation([0.0, 10.0], keys, "fixed", "xyz", keep_spins=False).values
    np.testing.assert_allclose(still[:, 2], 0.0, atol=1e-12)
    # Even 180° per sample is unambiguous inside a keyed spin.
    coarse = ok.bake_rotation([0.0, 20.0], keys, "fixed", "xyz", step=5.0).values
    np.testing.assert_allclose(np.degrees(coarse[:, 2]), [0, 180, 360, 540, 720], atol=1e-9)


def test_axis_angle_spin_and_continuity():
    keys = np.array([[0.0, 0.0, 0.0, 1.0], [np.radians(400.0), 0.0, 0.0, 1.0]])
    values = ok.bake_rotation([0.0, 4.0], keys, "axis_angle").values
    np.testing.assert_allclose(np.degrees(values[:, 0]), [0, 100, 200, 300, 400], atol=1e-9)
    np.testing.assert_allclose(values[:, 1:], [[0, 0, 1]] * 5, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
def test_euler_bake_is_slerp_and_continuous(order):
    rng = np.random.default_rng(ORDERS.index(order))
    keys = rng.uniform(-2.5, 2.5, size=(4, 3))
    frames = np.array([0.0, 7.0, 19.0, 30.0])
    # Keys this far apart turn more than half a turn: keep_spins would keep those turns.
    baked = ok.bake_rotation(frames, keys, "fixed", order, step=0.5, keep_spins=False)
    times, values = baked.times, baked.values
    key_quats = ok.quat_from_angles(keys, order)
    assert (
        rotation_angle(
            as_quats(values, "fixed", order), ok.interpolate(frames, key_quats, times)
        ).max()
        < 1e-9
    )
    # Compatible from sample to sample: no angle jumps by half a turn or more (near gimbal lock
    # the outer angles do swing fast, but never by a whole turn).
    assert np.abs(np.diff(values, axis=0)).max() < np.pi
    # The last key keeps its keyed values where they are within half a turn of the path.
    last = values[-1]
    assert rotation_angle(as_quats(last[None], "fixed", order), key_quats[-1:])[0] < 1e-12


def test_textbook_example_bake():
    keys = np.radians([[0.0, 90.0, 0.0], [90.0, 45.0, 90.0]])
    values = ok.bake_rotation([1.0, 21.0], keys, "fixed", "xyz").values
    np.testing.assert_allclose(np.degrees(values[10]), [90.0, 67.5, 90.0], atol=1e-9)
    # The gimbal-locked first key takes its equivalent continuous with the path.
    np.testing.assert_allclose(np.degrees(values[0]), [90.0, 90.0, 90.0], atol=1e-9)
    assert rotation_angle(as_quats(values[:1], "fixed"), ok.quat_from_angles(keys[:1]))[0] < 1e-12
    direct = ok.bake_rotation([1.0, 21.0], keys, "fixed", "xyz", method="euler").values
    np.testing.assert_allclose(np.degrees(direct[10]), [45.0, 67.5, 45.0], atol=1e-9)


def test_stepped_segment_holds():
    keys = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 90.0], [0.0, 0.0, 180.0]])
    baked = ok.bake_rotation([0.0, 4.0, 8.0], keys, "fixed", "xyz", step=2.0, stepped=[True, False])
    times, values, constant = baked.times, baked.values, baked.constant
    np.testing.assert_array_equal(times, [0.0, 4.0, 6.0, 8.0])
    np.testing.assert_array_equal(constant, [True, False, False, False])
    np.testing.assert_allclose(np.degrees(values[:, 2]), [0.0, 90.0, 135.0, 180.0], atol=1e-9)


def test_keys_timing_follows_the_curves():
    keys = np.radians([[0.0, 0.0, 0.0], [0.0, 0.0, 90.0]])
    times = ok.bake_sample_times([0.0, 10.0])
    u = times / 10.0
    eased = u * u * (3 - 2 * u)
    curves = np.zeros((len(times), 3))
    curves[:, 2] = eased * keys[1, 2]
    values = ok.bake_rotation([0.0, 10.0], keys, "fixed", "xyz", curve_values=curves).values
    np.testing.assert_allclose(values[:, 2], curves[:, 2], atol=1e-12)


@pytest.mark.parametrize("target", ["quaternion", "axis_angle", "fixed", "euler"])
def test_convert_rotation_against_scipy(target):
    rng = np.random.default_rng(5)
    # A smooth path: 200 small steps.
    steps = Rotation.from_rotvec(rng.normal(scale=0.05, size=(200, 3)))
    path = [Rotation.identity()]
    for step in steps:
        path.append(step * path[-1])
    quats = np.array([r.as_quat(scalar_first=True) for r in path])
    out = ok.convert_rotation(quats, "quaternion", target, "xyz", "zxy")
    back = ok.convert_rotation(out, target, "quaternion", "zxy", "xyz")
    assert rotation_angle(back, quats).max() < 1e-12
    if target == "quaternion":
        assert (np.sum(out[1:] * out[:-1], axis=1) > 0).all()
    else:
        # No angle jumps by half a turn or more between neighbouring samples.
        angles = out[:, :1] if target == "axis_angle" else out
        assert np.abs(np.diff(angles, axis=0)).max() < np.pi


def hermite(times, key_t, key_v, left, right):
    """Blender's BEZIER curve with handles at thirds: each channel's cubic Bezier."""
    i = np.clip(np.searchsorted(key_t, times, side="right") - 1, 0, len(key_t) - 2)
    u = ((times - key_t[i]) / (key_t[i + 1] - key_t[i]))[:, None]
    p0, p1, p2, p3 = key_v[i], right[i, :, 1], left[i + 1, :, 1], key_v[i + 1]
    return (1 - u) ** 3 * p0 + 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u**2 * p2 + u**3 * p3


@pytest.mark.parametrize("representation", ["quaternion", "axis_angle", "fixed", "euler"])
def test_fit_keys_within_tolerance(representation):
    rng = np.random.default_rng(9)
    frames = np.array([1.0, 11.0, 31.0, 61.0])
    quats = rng.normal(size=(4, 4))
    keys = ok.convert_rotation(quats, "quaternion", representation, "xyz", "yzx")
    baked = ok.bake_rotation(frames, keys, representation, "yzx", step=0.25)
    times, values = baked.times, baked.values
    tol = np.radians(0.01)
    fit = ok.fit_keys(times, values, representation, "yzx", tol, required=np.isin(times, frames))
    kt, kv, kc, left, right, error = (
        fit.times,
        fit.values,
        fit.constant,
        fit.handle_left,
        fit.handle_right,
        fit.max_error,
    )
    assert np.isin(frames, kt).all()
    assert not kc.any()
    assert len(kt) < len(np.arange(1.0, 62.0))
    # Handles sit at a third of each segment in time.
    width = values.shape[1]
    thirds = np.diff(kt)[:, None] / 3 * np.ones(width)
    np.testing.assert_allclose(right[:-1, :, 0], kt[:-1, None] + thirds, atol=1e-12)
    np.testing.assert_allclose(left[1:, :, 0], kt[1:, None] - thirds, atol=1e-12)
    model = hermite(times, kt, kv, left, right)
    played = as_quats(model, representation, "yzx")
    exact = as_quats(values, representation, "yzx")
    measured = rotation_angle(played, exact).max()
    # The bound holds at every time (tests/python/test_fit.py), so at the check times too.
    assert measured <= error <= tol


def test_fit_keys_keeps_stepped_segments():
    times = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    values = ok.quat_from_axis_angle([0, 0, 1], [0.0, 0.0, 0.0, 1.0, 1.2])
    constant = np.array([True, False, False, False, False])
    required = np.array([True, False, False, True, True])
    fit = ok.fit_keys(
        times, values, "quaternion", tolerance=1e-6, required=required, constant=constant
    )
    kt, kc = fit.times, fit.constant
    np.testing.assert_array_equal(kt[:2], [0.0, 3.0])
    assert kc[0] and not kc[1:].any()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, "matrix"), "representation"),
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, method="cubic"), "method"),
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, step=0.0), "step"),
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, start=2, end=1), "start <= end"),
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, stepped=[1, 0]), "stepped"),
        (lambda: ok.bake_rotation([0, 1], [[0, 0, 0, 0]] * 2), "zero quaternion .* index 0"),
        (lambda: ok.bake_rotation([0, 0], [[1, 0, 0, 0]] * 2), "increasing .* index 1"),
        (lambda: ok.bake_rotation([0, 1], [[1, 0, 0]] * 2, "quaternion"), r"\(\.\.\., 4\)"),
        (
            lambda: ok.bake_rotation([0, 1], [[1, 0, 0, 0]] * 2, curve_values=np.zeros((3, 4))),
            "curve_values",
        ),
        (lambda: ok.convert_rotation([[np.nan, 0, 0]], "fixed", "quaternion"), "non-finite"),
        (lambda: ok.fit_keys([0, 1], [[1, 0, 0, 0]] * 2, tolerance=0.0), "tolerance"),
        (lambda: ok.fit_keys([0, 1], [[1, 0, 0, 0]] * 2, required=[True]), "required"),
        (lambda: ok.bake_sample_times([], step=1.0), "K >= 1"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --- keep_spins: an animator's spin or a wrap of dense samples (bake.hpp) ---------------------


def z_keys(degrees):
    """Fixed xyz keys turning about Z only."""
    z = np.radians(np.asarray(degrees, dtype=float))
    return np.stack([0 * z, 0 * z, z], axis=1)


@pytest.mark.parametrize(
    ("frames", "degrees"),
    [
        ([0.0, 48.0], [0.0, 720.0]),  # two keys, 15 degrees a frame
        ([0.0, 12.0, 24.0, 36.0], [0.0, 360.0, 720.0, 1080.0]),  # evenly spaced spins
        ([0.0, 10.0, 34.0, 44.0], [0.0, 0.0, 720.0, 720.0]),  # hold, spin, hold
    ],
)
def test_animator_spins_are_kept(frames, degrees):
    # Closed form: Z is the keyed angle interpolated linearly (a turn about one axis at constant
    # speed), every frame; the keyed spin's end stays exactly as keyed.
    baked = ok.bake_rotation(frames, z_keys(degrees), "fixed", "xyz", step=1.0)
    times, values = baked.times, baked.values
    want = np.interp(times, frames, np.radians(degrees))
    np.testing.assert_allclose(values[:, 2], want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(values[:, :2], 0.0, atol=1e-12)
    at_keys = np.isin(times, frames)
    np.testing.assert_array_equal(values[at_keys, 2], np.radians(degrees))


def smooth_motion(t):
    """A smooth motion turning about 9 degrees a frame about Z plus slower X and Y swings."""
    angles = np.stack([0.4 * np.sin(t / 7), 0.3 * np.cos(t / 5), 0.16 * t + 0.2 * np.sin(t / 3)], 1)
    return Rotation.from_euler("xyz", angles)


@pytest.mark.parametrize(
    "spacing",
    [1.0, 2.0, 0.8],  # every frame, 15 fps in a 30 fps scene, 30 fps capture in a 24 fps scene
)
def test_wrapped_dense_samples_are_not_spins(spacing):
    # Samples of a smooth motion written as Euler angles in [-180, 180): every wrap of Z is a
    # jump of nearly a turn between two samples, not a spin. The bake follows the shortest path,
    # scipy's slerp of the samples, at quarter frames, with no jump at the wrapped keys.
    frames = np.arange(0.0, 120.0, spacing)
    keys = smooth_motion(frames).as_euler("xyz")
    assert (np.abs(np.diff(keys[:, 2])) > np.pi).sum() >= 3  # the data does wrap
    baked = ok.bake_rotation(frames, keys, "fixed", "xyz", step=0.25)
    times, values = baked.times, baked.values
    want = Slerp(frames, smooth_motion(frames))(times)
    got = Rotation.from_euler("xyz", values)
    assert (got * want.inv()).magnitude().max() < 1e-6
    assert np.abs(np.diff(values, axis=0)).max() < np.radians(15)


def test_without_wraps_every_keyed_turn_is_kept():
    # The dense wrapped samples above with wraps=False: every jump of nearly a turn is a keyed
    # turn, so the keys keep their angles as keyed (the shortest way would arrive at them whole
    # turns away), and Z plays the keyed angles interpolated linearly (closed form: a turn about
    # one axis at constant speed).
    frames = np.arange(4.0)
    degrees = [170, 179, -179, -170]
    baked = ok.bake_rotation(frames, z_keys(degrees), "fixed", step=0.25, wraps=False)
    want = np.interp(baked.times, frames, np.radians(degrees))
    np.testing.assert_allclose(baked.values[:, 2], want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(baked.values[:, :2], 0.0, atol=1e-12)


def test_sparse_keys_without_wraps_keep_their_angles():
    # Keys 11 to 20 frames apart whose last segment turns 225 degrees about Z while its
    # neighbour moves less than half of that: with wraps (the default) a wrap, baked the
    # shortest way, so the last key arrives a turn away (365 degrees for the keyed 5);
    # wraps=False plays the keyed turn and every key keeps its angles.
    frames = np.array([1.0, 11.0, 31.0, 44.0, 60.0])
    keys = np.radians([[0, 60, 0], [90, 30, 80], [10, -50, 170], [-60, 20, 230], [5, 5, 5]])
    for wraps, turns in ((True, 1.0), (False, 0.0)):
        baked = ok.bake_rotation(frames, keys, "fixed", "xyz", wraps=wraps)
        at_keys = baked.values[np.searchsorted(baked.times, frames)]
        np.testing.assert_allclose(at_keys[:4], keys[:4], rtol=0, atol=1e-9)
        np.testing.assert_allclose(at_keys[4, 2] - keys[4, 2], 2 * np.pi * turns, atol=1e-9)
        np.testing.assert_allclose(at_keys[4, :2], keys[4, :2], rtol=0, atol=1e-9)
        # Every sample is the rotation of scipy's slerp or of the keyed spin between its keys.
        got = Rotation.from_euler("xyz", baked.values)  # fixed xyz: scipy's extrinsic "xyz"
        seg = np.clip(np.searchsorted(frames, baked.times, side="right") - 1, 0, 3)
        q = Rotation.from_euler("xyz", keys)
        for i in range(4):
            rel = q[i].inv() * q[i + 1]
            axis_angle = rel.as_rotvec()
            angle = np.linalg.norm(axis_angle)
            axis = axis_angle / angle
            u = (baked.times[seg == i] - frames[i]) / (frames[i + 1] - frames[i])
            best = min(
                (got[seg == i].inv() * q[i] * Rotation.from_rotvec(np.outer(u * phi, axis)))
                .magnitude()
                .max()
                for phi in (angle, angle - 2 * np.pi, angle + 2 * np.pi)
            )
            assert best < 1e-6


def test_wrapped_key_is_written_unwrapped():
    # 170, 179, -179 (= 181), -170 (= 190) degrees every frame: the key at -179 is written as 181,
    # the curve never jumps between the sample before a key and the key.
    frames = np.arange(4.0)
    values = ok.bake_rotation(frames, z_keys([170, 179, -179, -170]), "fixed", step=0.5).values
    np.testing.assert_allclose(
        np.degrees(values[:, 2]), [170, 174.5, 179, 180, 181, 185.5, 190], atol=1e-9
    )
