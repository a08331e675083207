"""Conversions of orientkit_native against scipy.spatial.transform.Rotation and closed forms.

scipy's quaternions are scalar-last [x, y, z, w]; ours are [w, x, y, z]. Rotations are compared
up to the sign of the quaternion (q and -q are the same rotation). scipy spells fixed
(extrinsic) sequences in lower case ('xyz') and Euler (intrinsic) sequences in upper case ('XYZ').
"""

import warnings

import numpy as np
import orientkit_native as ok
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from orientkit_oracle import (
    EPS,
    IDENTITY,
    KINDS,
    ORDERS,
    angles3,
    axis_quat,
    conj,
    hamilton,
    nonzero_vectors3,
    normalize,
    quat_dist,
    quat_from_angles_ref,
    random_quats,
    random_scaled_quats,
    rot,
    scipy_seq,
    unit_quats,
    vectors3,
    wrap_diff,
    wxyz,
)
from scipy.spatial.transform import Rotation

N = 1000
# Double-precision results: a handful of roundings of O(1) quantities.
TOL = 1e-12


def rng(seed):
    return np.random.default_rng(seed)


def scipy_euler(q, order, kind):
    """scipy's angles; scipy warns at gimbal lock, which the callers handle themselves."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rot(q).as_euler(scipy_seq(order, kind))


def lock_distance(middle, order):
    """Distance of the middle angle from gimbal lock (±pi/2 Tait–Bryan, 0 or pi proper)."""
    middle = np.asarray(middle)
    if order[0] == order[2]:
        return np.minimum(np.abs(middle), np.abs(np.pi - middle))
    return np.abs(np.pi / 2 - np.abs(middle))


def assert_angle_ranges(a, order):
    a = np.asarray(a)
    for i in (0, 2):
        assert np.all(a[..., i] > -np.pi), a[..., i].min()
        assert np.all(a[..., i] <= np.pi), a[..., i].max()
    if order[0] == order[2]:
        assert np.all((a[..., 1] >= 0) & (a[..., 1] <= np.pi))
    else:
        assert np.all((a[..., 1] >= -np.pi / 2) & (a[..., 1] <= np.pi / 2))


def assert_unit(q, tol=TOL):
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, rtol=0, atol=tol)


# ---------------------------------------------------------------------------------------------
# Quaternion <-> matrix


def test_matrix_from_quat_matches_scipy():
    q = random_scaled_quats(rng(1), N)  # non-unit, both signs: normalized first
    m = ok.matrix_from_quat(q)
    assert m.shape == (N, 3, 3) and m.dtype == np.float64
    np.testing.assert_allclose(m, rot(q).as_matrix(), rtol=0, atol=TOL)


@given(unit_quats, st.floats(1e-3, 1e3), st.sampled_from([-1.0, 1.0]))
def test_matrix_from_quat_hypothesis(q, scale, sign):
    m = ok.matrix_from_quat(q * scale * sign)
    np.testing.assert_allclose(m, rot(q).as_matrix()[0], rtol=0, atol=TOL)
    np.testing.assert_allclose(np.linalg.det(m), 1.0, rtol=0, atol=TOL)


def test_matrix_columns_are_rotated_axes():
    # Matrix columns are the local axes: column j = R e_j = quat_rotate(q, e_j).
    q = random_quats(rng(2), N)
    m = ok.matrix_from_quat(q)
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        np.testing.assert_allclose(m[..., :, j], ok.quat_rotate(q, e), rtol=0, atol=TOL)


def test_quat_from_matrix_matches_scipy():
    q_ref = random_quats(rng(3), N)
    m = rot(q_ref).as_matrix()
    q = ok.quat_from_matrix(m)
    assert q.shape == (N, 4) and q.dtype == np.float64
    assert_unit(q)
    assert np.all(q[:, 0] >= 0)  # stub: w >= 0
    assert np.max(quat_dist(q, wxyz(Rotation.from_matrix(m)))) < TOL
    assert np.max(quat_dist(q, q_ref)) < TOL
    np.testing.assert_allclose(ok.matrix_from_quat(q), m, rtol=0, atol=TOL)


@given(unit_quats)
def test_quat_from_matrix_hypothesis(q):
    m = rot(q).as_matrix()[0]
    p = ok.quat_from_matrix(m)
    assert p[0] >= 0
    assert quat_dist(p, q) < TOL


HALF_TURN_AXES = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (1, 1, 1), (1, -2, 3), (0, -1, 1)]


@pytest.mark.parametrize("axis", HALF_TURN_AXES)
@pytest.mark.parametrize("angle", [0.0, 1e-8, 1.0, np.pi - 1e-6, np.pi - 1e-12, np.pi])
def test_quat_from_matrix_hard_angles(axis, angle):
    # Near and at 180 degrees the trace is -1 and a trace-only formula breaks down.
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    m = Rotation.from_rotvec(u * angle).as_matrix()
    q = ok.quat_from_matrix(m)
    expected = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * u])
    assert quat_dist(q, expected) < TOL
    assert q[0] >= 0
    np.testing.assert_allclose(ok.matrix_from_quat(q), m, rtol=0, atol=TOL)


def test_quat_from_matrix_exact_half_turns():
    # Exact integer matrices of 180-degree turns about the coordinate axes.
    for i, d in enumerate([(1, -1, -1), (-1, 1, -1), (-1, -1, 1)]):
        expected = np.zeros(4)
        expected[1 + i] = 1.0
        assert quat_dist(ok.quat_from_matrix(np.diag(np.array(d, float))), expected) < TOL
    np.testing.assert_array_equal(ok.quat_from_matrix(np.eye(3)), IDENTITY)


# ---------------------------------------------------------------------------------------------
# Quaternion <-> fixed / Euler angles, all 12 orders


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
def test_quat_from_angles_matches_scipy(order, kind):
    a = rng(4).uniform(-2 * np.pi, 2 * np.pi, (N, 3))
    q = ok.quat_from_angles(a, order, kind)
    assert q.shape == (N, 4) and q.dtype == np.float64
    assert_unit(q)
    assert np.max(quat_dist(q, wxyz(Rotation.from_euler(scipy_seq(order, kind), a)))) < TOL
    # The convention in closed form: fixed R3 R2 R1, Euler R1 R2 R3.
    assert np.max(quat_dist(q, quat_from_angles_ref(a, order, kind))) < TOL


@pytest.mark.parametrize("order", ORDERS)
def test_euler_is_fixed_in_reverse_order(order):
    # Seed Eq. 2.23: Euler o1-o2-o3 (a1, a2, a3) equals fixed o3-o2-o1 (a3, a2, a1).
    a = rng(5).uniform(-np.pi, np.pi, (N, 3))
    q_euler = ok.quat_from_angles(a, order, "euler")
    q_fixed = ok.quat_from_angles(a[:, ::-1], order[::-1], "fixed")
    assert np.max(quat_dist(q_euler, q_fixed)) < TOL


def test_angle_defaults_are_fixed_xyz():
    a = rng(6).uniform(-np.pi, np.pi, (50, 3))
    np.testing.assert_array_equal(ok.quat_from_angles(a), ok.quat_from_angles(a, "xyz", "fixed"))
    q = random_quats(rng(7), 50)
    np.testing.assert_array_equal(ok.angles_from_quat(q), ok.angles_from_quat(q, "xyz", "fixed"))
    # Blender's 'XYZ' is R = Rz Ry Rx.
    expected = hamilton(
        axis_quat("z", a[:, 2]), hamilton(axis_quat("y", a[:, 1]), axis_quat("x", a[:, 0]))
    )
    assert np.max(quat_dist(ok.quat_from_angles(a), expected)) < TOL


def check_angles_from_quat(q, order, kind):
    """Ranges, the reconstructed rotation (always) and scipy's angles (away from gimbal lock)."""
    a = ok.angles_from_quat(q, order, kind)
    assert a.shape == np.shape(q)[:-1] + (3,) and a.dtype == np.float64
    assert_angle_ranges(a, order)
    # The rotation is reproduced, by our inverse and by scipy's.
    assert np.max(quat_dist(ok.quat_from_angles(a, order, kind), q)) < TOL
    assert (
        np.max(quat_dist(wxyz(Rotation.from_euler(scipy_seq(order, kind), a.reshape(-1, 3))), q))
        < TOL
    )
    ref = scipy_euler(q, order, kind).reshape(a.shape)
    # The outer angles are conditioned like 1/(distance from lock): compare only 1e-3 away,
    # where the bound 1e-9 leaves a wide margin over eps / 1e-3 ~ 2e-13.
    far = lock_distance(ref[..., 1], order) > 1e-3
    assert np.max(np.abs(a[..., 1] - ref[..., 1]), initial=0.0) < TOL
    assert np.max(wrap_diff(a[far][:, [0, 2]], ref[far][:, [0, 2]]), initial=0.0) < 1e-9
    return a


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
def test_angles_from_quat_batch(order, kind):
    q = random_scaled_quats(rng(8), N)  # any non-zero multiple is the same rotation
    check_angles_from_quat(q, order, kind)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=60)  # 24 parametrizations; the batches above cover bulk.
@given(q=unit_quats)
def test_angles_from_quat_hypothesis(order, kind, q):
    check_angles_from_quat(q, order, kind)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
@settings(max_examples=60)
@given(a=angles3)
def test_angles_round_trip_hypothesis(order, kind, a):
    q = ok.quat_from_angles(a, order, kind)
    b = ok.angles_from_quat(q, order, kind)
    assert_angle_ranges(b, order)
    assert quat_dist(ok.quat_from_angles(b, order, kind), q) < TOL


# Middle angles from far to within rounding of gimbal lock (below 1e-6 only the middle angle and
# the rotation are checked: the outer angles are then ill-conditioned).
TB_MIDDLES = [
    *[0.0, 1e-8, -1e-8, 0.5, -1.2],
    *[np.pi / 2 - d for d in (1e-3, 1e-6, 1e-9, 1e-12, 1e-14)],
    *[-(np.pi / 2 - d) for d in (1e-6, 1e-12)],
]
PE_MIDDLES = [
    *[1e-14, 1e-12, 1e-8, 1e-6, 0.5, np.pi / 2, 2.5],
    *[np.pi - d for d in (1e-6, 1e-8, 1e-12, 1e-14)],
]
OUTERS = [
    (0.0, 0.0),
    (1e-8, -1e-8),
    (np.pi - 1e-7, -np.pi + 1e-7),
    (-np.pi + 1e-7, np.pi - 1e-7),
    (np.pi, np.pi),
    (np.pi, 0.3),
    (-2.0, np.pi - 1e-6),
]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
def test_angles_hard_fixtures(order, kind):
    middles = PE_MIDDLES if order[0] == order[2] else TB_MIDDLES
    a = np.array([(o1, m, o3) for m in middles for o1, o3 in OUTERS])
    q = ok.quat_from_angles(a, order, kind)
    b = check_angles_from_quat(q, order, kind)
    # Away from lock the input angles (all inside the output ranges) come back; the outer
    # angles lose digits like eps / distance, so the bound is 1e-12 + 64 eps / distance.
    delta = lock_distance(a[:, 1], order)
    np.testing.assert_allclose(b[:, 1], a[:, 1], rtol=0, atol=TOL)
    far = delta >= 1e-6
    tol = 1e-12 + 64 * EPS / delta[far]
    for i in (0, 2):
        assert np.all(wrap_diff(b[far, i], a[far, i]) < tol)
    # (An input of exactly pi may come back as pi or, within the rounding bound above, as
    # -pi + tiny; check_angles_from_quat has asserted the range (-pi, pi].)


def test_angles_identity_and_tiny():
    for order in ORDERS:
        for kind in KINDS:
            a = ok.angles_from_quat(IDENTITY, order, kind)
            if order[0] == order[2]:
                # Proper Euler angles of the identity are a gimbal lock (middle 0).
                assert abs(a[1]) < TOL and abs(a[2]) < TOL and wrap_diff(a[0], 0) < TOL
            else:
                np.testing.assert_allclose(a, 0.0, rtol=0, atol=TOL)
    tiny = np.array([1e-8, -2e-8, 3e-8])
    b = ok.angles_from_quat(ok.quat_from_angles(tiny, "zyx", "euler"), "zyx", "euler")
    # The middle angle comes out of a difference of O(1) terms: absolute accuracy of a few eps.
    np.testing.assert_allclose(b, tiny, rtol=0, atol=1e-14)


def lock_middles(order):
    return [0.0, np.pi] if order[0] == order[2] else [np.pi / 2, -np.pi / 2]


LOCK_OUTERS = [(0.0, 0.0), (0.3, -1.1), (np.pi, np.pi), (-2.5, 2.9), (1e-8, 0.0), (0.0, 1.0)]


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("order", ORDERS)
def test_gimbal_lock(order, kind):
    a = np.array([(o1, m, o3) for m in lock_middles(order) for o1, o3 in LOCK_OUTERS])
    # Build the locked rotations independently of the module (numpy closed form and scipy).
    for q in (
        quat_from_angles_ref(a, order, kind),
        wxyz(Rotation.from_euler(scipy_seq(order, kind), a)),
    ):
        b = ok.angles_from_quat(q, order, kind)
        assert_angle_ranges(b, order)
        # Contract: at gimbal lock the third angle is 0 and the middle angle is the lock angle.
        np.testing.assert_allclose(b[:, 2], 0.0, rtol=0, atol=TOL)
        np.testing.assert_allclose(b[:, 1], a[:, 1], rtol=0, atol=TOL)
        # The rotation is reproduced, by our inverse and by scipy's.
        assert np.max(quat_dist(ok.quat_from_angles(b, order, kind), q)) < TOL
        assert np.max(quat_dist(quat_from_angles_ref(b, order, kind), q)) < TOL
        # With the third angle fixed at 0 the first one is unique: scipy makes the same choice.
        ref = scipy_euler(q, order, kind)
        assert np.max(wrap_diff(b[:, 0], ref[:, 0])) < TOL


# ---------------------------------------------------------------------------------------------
# Axis–angle


def test_quat_from_axis_angle_matches_scipy():
    r = rng(9)
    axis = r.standard_normal((N, 3)) * 10.0 ** r.uniform(-3, 3, (N, 1))  # normalized here
    angle = r.uniform(-3 * np.pi, 3 * np.pi, N)
    q = ok.quat_from_axis_angle(axis, angle)
    assert q.shape == (N, 4) and q.dtype == np.float64
    assert_unit(q)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    expected = wxyz(Rotation.from_rotvec(unit * angle[:, None]))
    assert np.max(quat_dist(q, expected)) < TOL


@given(nonzero_vectors3, st.floats(-10.0, 10.0))
def test_quat_from_axis_angle_hypothesis(axis, angle):
    q = ok.quat_from_axis_angle(axis, angle)
    expected = wxyz(Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle))
    assert quat_dist(q, expected) < TOL


def check_axis_angle(q):
    axis, angle = ok.axis_angle_from_quat(q)
    shape = np.shape(q)[:-1]
    assert axis.shape == shape + (3,) and np.shape(angle) == shape
    assert axis.dtype == np.float64 and np.asarray(angle).dtype == np.float64
    assert_unit(axis)
    assert np.all((angle >= 0) & (angle <= np.pi))
    assert np.max(quat_dist(ok.quat_from_axis_angle(axis, angle), q)) < TOL
    # scipy's rotation vector is axis * angle except at pi, where +-axis are both valid.
    rv = rot(q).as_rotvec().reshape(shape + (3,))
    ours = axis * np.asarray(angle)[..., None]
    inside = np.asarray(angle) < np.pi - 1e-6
    np.testing.assert_allclose(ours[inside], rv[inside], rtol=0, atol=TOL)
    return axis, angle


def test_axis_angle_from_quat_batch():
    check_axis_angle(random_scaled_quats(rng(10), N))


@given(unit_quats.filter(lambda q: np.linalg.norm(q[1:]) > 0))
def test_axis_angle_from_quat_hypothesis(q):
    check_axis_angle(q)


@pytest.mark.parametrize("q", [IDENTITY, -IDENTITY, 3.5 * IDENTITY])
def test_axis_angle_of_identity(q):
    axis, angle = ok.axis_angle_from_quat(q)
    np.testing.assert_array_equal(axis, [1.0, 0.0, 0.0])
    assert angle == 0.0


@pytest.mark.parametrize("axis", HALF_TURN_AXES)
@pytest.mark.parametrize("angle", [1e-8, 1e-3, np.pi - 1e-6, np.pi - 1e-12, np.pi])
def test_axis_angle_hard_angles(axis, angle):
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    q = ok.quat_from_axis_angle(axis, angle)
    got_axis, got_angle = check_axis_angle(q)
    # Small angles keep their relative precision; near pi the angle is absolute-accurate.
    assert abs(got_angle - angle) <= 1e-12 * angle
    assert np.linalg.norm(np.abs(got_axis @ u) - 1) < TOL
    if angle < np.pi - 1e-6:
        np.testing.assert_allclose(got_axis, u, rtol=0, atol=TOL)
    # Exactly w = 0: a half turn.
    _, half = ok.axis_angle_from_quat(np.concatenate([[0.0], u]))
    assert abs(half - np.pi) < TOL


def test_quat_from_axis_angle_negative_angle_is_negated_axis():
    # Seed Eq. 2.30: rotating by -theta about -axis is the same rotation.
    r = rng(11)
    axis = r.standard_normal((N, 3))
    angle = r.uniform(-np.pi, np.pi, N)
    p = ok.quat_from_axis_angle(axis, angle)
    q = ok.quat_from_axis_angle(-axis, -angle)
    assert np.max(quat_dist(p, q)) < TOL


# ---------------------------------------------------------------------------------------------
# Exponential map


def test_quat_from_expmap_matches_scipy():
    r = rng(12)
    v = normalize(r.standard_normal((N, 3))) * r.uniform(0, 3 * np.pi, (N, 1))  # any length
    q = ok.quat_from_expmap(v)
    assert q.shape == (N, 4) and q.dtype == np.float64
    assert_unit(q)
    assert np.max(quat_dist(q, wxyz(Rotation.from_rotvec(v)))) < TOL


def test_expmap_from_quat_matches_scipy():
    q = random_scaled_quats(rng(13), N)
    v = ok.expmap_from_quat(q)
    assert v.shape == (N, 3) and v.dtype == np.float64
    norm = np.linalg.norm(v, axis=-1)
    # |v| <= pi, up to the rounding of the final scaling (4 ulp).
    assert np.all(norm <= np.pi * (1 + 4 * EPS))
    assert np.max(quat_dist(ok.quat_from_expmap(v), q)) < TOL
    rv = rot(q).as_rotvec()
    inside = norm < np.pi - 1e-6  # at pi both +-v are valid
    np.testing.assert_allclose(v[inside], rv[inside], rtol=0, atol=TOL)


@given(vectors3)
def test_expmap_round_trip_hypothesis(v):
    q = ok.quat_from_expmap(v)
    assert quat_dist(q, wxyz(Rotation.from_rotvec(v))) < TOL
    w = ok.expmap_from_quat(q)
    assert np.linalg.norm(w) <= np.pi * (1 + 4 * EPS)
    assert quat_dist(ok.quat_from_expmap(w), q) < TOL
    # Rotation vectors of length below pi come back unchanged.
    if np.linalg.norm(v) < np.pi - 1e-6:
        np.testing.assert_allclose(w, v, rtol=0, atol=TOL)


def test_expmap_zero_and_tiny():
    np.testing.assert_array_equal(ok.quat_from_expmap(np.zeros(3)), IDENTITY)
    np.testing.assert_array_equal(ok.expmap_from_quat(IDENTITY), np.zeros(3))
    np.testing.assert_array_equal(ok.expmap_from_quat(-IDENTITY), np.zeros(3))
    u = normalize(np.array([0.3, -0.5, 0.8]))
    for length in [1e-100, 1e-12, 1e-8, 1e-4, 0.01, 0.02]:
        v = u * length
        q = ok.quat_from_expmap(v)
        # Vector part sin(|v|/2) v/|v|, relative precision kept for tiny vectors.
        np.testing.assert_allclose(q[1:], np.sin(length / 2) * u, rtol=1e-12, atol=0)
        np.testing.assert_allclose(q[0], np.cos(length / 2), rtol=1e-15, atol=0)
        np.testing.assert_allclose(ok.expmap_from_quat(q), v, rtol=1e-12, atol=0)


@pytest.mark.parametrize("axis", HALF_TURN_AXES)
@pytest.mark.parametrize("length", [np.pi - 1e-6, np.pi, np.pi + 1e-6, 2 * np.pi, 2 * np.pi + 0.5])
def test_expmap_near_and_beyond_pi(axis, length):
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    q = ok.quat_from_expmap(u * length)
    assert quat_dist(q, wxyz(Rotation.from_rotvec(u * length))) < TOL
    w = ok.expmap_from_quat(q)
    assert np.linalg.norm(w) <= np.pi * (1 + 4 * EPS)
    assert quat_dist(ok.quat_from_expmap(w), q) < TOL
    # The shortest rotation vector: length 2 pi - |v| (mod 2 pi), i.e. the angle of q.
    expected = abs(np.remainder(length + np.pi, 2 * np.pi) - np.pi)
    assert abs(np.linalg.norm(w) - expected) < TOL


# ---------------------------------------------------------------------------------------------
# Rotating vectors, products, inverses, normalization


def test_quat_rotate_matches_scipy_apply():
    r = rng(14)
    q = random_scaled_quats(r, N)  # the magnitude of q divides out (seed Eq. 2.31)
    v = r.standard_normal((N, 3)) * 5
    out = ok.quat_rotate(q, v)
    assert out.shape == (N, 3) and out.dtype == np.float64
    np.testing.assert_allclose(out, rot(q).apply(v), rtol=0, atol=TOL * np.max(np.abs(v)))


@given(unit_quats, vectors3)
def test_quat_rotate_hypothesis(q, v):
    expected = rot(q).apply(v)[0]
    np.testing.assert_allclose(ok.quat_rotate(q, v), expected, rtol=0, atol=1e-12 * 10)
    # Rotation preserves length.
    np.testing.assert_allclose(np.linalg.norm(ok.quat_rotate(q, v)), np.linalg.norm(v), atol=TOL)


def test_quat_multiply_matches_scipy_composition():
    r = rng(15)
    a = random_quats(r, N)
    b = random_quats(r, N)
    ab = ok.quat_multiply(b, a)  # applies a first
    assert ab.shape == (N, 4) and ab.dtype == np.float64
    assert np.max(quat_dist(ab, wxyz(rot(b) * rot(a)))) < TOL
    v = r.standard_normal((N, 3))
    np.testing.assert_allclose(
        ok.quat_rotate(ab, v),
        ok.quat_rotate(b, ok.quat_rotate(a, v)),
        rtol=0,
        atol=TOL * np.max(np.abs(v)),
    )


def test_quat_multiply_is_hamilton_product():
    # Exactly Eq. 2.24 on non-unit quaternions (not only up to sign or scale).
    r = rng(16)
    a = r.standard_normal((N, 4)) * 3
    b = r.standard_normal((N, 4)) * 3
    np.testing.assert_allclose(ok.quat_multiply(a, b), hamilton(a, b), rtol=0, atol=1e-12 * 10)


def test_quat_multiply_basis_table():
    one, i, j, k = np.eye(4)
    cases = [
        (i, j, k),
        (j, k, i),
        (k, i, j),
        (j, i, -k),
        (i, i, -one),
        (j, j, -one),
        (k, k, -one),
        (one, k, k),
    ]
    for a, b, expected in cases:
        np.testing.assert_array_equal(ok.quat_multiply(a, b), expected)


@given(unit_quats, unit_quats)
def test_quat_multiply_hypothesis(a, b):
    assert quat_dist(ok.quat_multiply(b, a), wxyz(rot(b) * rot(a))) < TOL


def test_quat_inverse_of_non_unit():
    q = random_scaled_quats(rng(17), N)
    inv = ok.quat_inverse(q)
    assert inv.shape == (N, 4) and inv.dtype == np.float64
    # Seed Eq. 2.27: [w, -x, -y, -z] / |q|^2.
    expected = conj(q) / np.sum(q * q, axis=-1, keepdims=True)
    np.testing.assert_allclose(inv, expected, rtol=1e-12, atol=0)
    for product in (ok.quat_multiply(q, inv), ok.quat_multiply(inv, q), hamilton(q, inv)):
        np.testing.assert_allclose(product, np.tile(IDENTITY, (N, 1)), rtol=0, atol=TOL)


@given(unit_quats, st.floats(1e-3, 1e3))
def test_quat_inverse_hypothesis(q, scale):
    p = q * scale
    np.testing.assert_allclose(ok.quat_multiply(p, ok.quat_inverse(p)), IDENTITY, atol=TOL)
    np.testing.assert_allclose(ok.quat_inverse(p), conj(p) / scale**2, rtol=1e-12, atol=1e-300)


def test_quat_normalize():
    q = random_quats(rng(18), N) * 10.0 ** rng(19).uniform(-100, 100, (N, 1))
    u = ok.quat_normalize(q)
    assert_unit(u, 1e-15 * 4)
    # q / |q|: same direction and sign.
    np.testing.assert_allclose(u, q / np.linalg.norm(q, axis=-1, keepdims=True), rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.quat_normalize(-q), -u, rtol=0, atol=0)


# ---------------------------------------------------------------------------------------------
# Array handling: broadcasting, dtypes, strides, shapes


def test_broadcast_quat_multiply():
    r = rng(20)
    a = random_quats(r, 5).reshape(5, 1, 4)
    b = random_quats(r, 3).reshape(1, 3, 4)
    out = ok.quat_multiply(a, b)
    assert out.shape == (5, 3, 4)
    np.testing.assert_allclose(out, hamilton(a, b), rtol=0, atol=TOL)


def test_broadcast_quat_rotate():
    r = rng(21)
    q = random_quats(r, 5).reshape(5, 1, 4)
    v = r.standard_normal((1, 3, 3))
    out = ok.quat_rotate(q, v)
    assert out.shape == (5, 3, 3)
    for i in range(5):
        for j in range(3):
            np.testing.assert_allclose(out[i, j], rot(q[i, 0]).apply(v[0, j])[0], atol=TOL * 10)
    # A single rotation applied to many vectors.
    out = ok.quat_rotate(q[0, 0], r.standard_normal((7, 2, 3)))
    assert out.shape == (7, 2, 3)


def test_broadcast_axis_angle():
    r = rng(22)
    axis = r.standard_normal((5, 1, 3))
    angle = r.uniform(-np.pi, np.pi, 3)
    q = ok.quat_from_axis_angle(axis, angle)
    assert q.shape == (5, 3, 4)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    expected = wxyz(Rotation.from_rotvec((unit * angle[None, :, None]).reshape(-1, 3)))
    assert np.max(quat_dist(q.reshape(-1, 4), expected)) < TOL
    # Scalar angle with one axis.
    q1 = ok.quat_from_axis_angle([0.0, 0.0, 2.0], 0.5)
    assert q1.shape == (4,)
    np.testing.assert_allclose(q1, [np.cos(0.25), 0, 0, np.sin(0.25)], rtol=0, atol=TOL)


@pytest.mark.parametrize("leading", [(), (7,), (2, 3), (2, 1, 5)])
def test_unary_shapes(leading):
    r = rng(23)
    q = random_quats(r, int(np.prod(leading, dtype=int))).reshape(leading + (4,))
    assert ok.quat_inverse(q).shape == leading + (4,)
    assert ok.quat_normalize(q).shape == leading + (4,)
    assert ok.matrix_from_quat(q).shape == leading + (3, 3)
    assert ok.quat_from_matrix(ok.matrix_from_quat(q)).shape == leading + (4,)
    assert ok.angles_from_quat(q, "zxz", "euler").shape == leading + (3,)
    assert ok.quat_from_angles(ok.angles_from_quat(q)).shape == leading + (4,)
    axis, angle = ok.axis_angle_from_quat(q)
    assert axis.shape == leading + (3,) and np.shape(angle) == leading
    assert ok.expmap_from_quat(q).shape == leading + (3,)
    assert ok.quat_from_expmap(ok.expmap_from_quat(q)).shape == leading + (4,)
    assert ok.orthonormalize(ok.matrix_from_quat(q)).shape == leading + (3, 3)
    # Values do not depend on the batch layout.
    flat = q.reshape(-1, 4)
    np.testing.assert_array_equal(
        ok.matrix_from_quat(q).reshape(-1, 3, 3), ok.matrix_from_quat(flat)
    )
    np.testing.assert_array_equal(ok.angles_from_quat(q).reshape(-1, 3), ok.angles_from_quat(flat))


def test_empty_batches():
    assert ok.quat_normalize(np.zeros((0, 4))).shape == (0, 4)
    assert ok.matrix_from_quat(np.zeros((0, 4))).shape == (0, 3, 3)
    assert ok.quat_multiply(np.zeros((0, 4)), IDENTITY).shape == (0, 4)
    assert ok.angles_from_quat(np.zeros((2, 0, 4))).shape == (2, 0, 3)


def test_array_likes():
    # Python lists and integers are accepted as array-likes.
    np.testing.assert_array_equal(
        ok.quat_multiply([0, 1, 0, 0], [0, 0, 1, 0]), [0.0, 0.0, 0.0, 1.0]
    )
    np.testing.assert_allclose(ok.quat_from_angles([0, 0, 1]), axis_quat("z", 1.0), atol=TOL)


def _quats(r, shape):
    return random_scaled_quats(r, int(np.prod(shape))).reshape(shape + (4,))


# (name, function, input factory); each factory returns a tuple of float64 arrays.
CASES = [
    ("quat_multiply", ok.quat_multiply, lambda r: (_quats(r, (6,)), _quats(r, (6,)))),
    ("quat_inverse", ok.quat_inverse, lambda r: (_quats(r, (6,)),)),
    ("quat_normalize", ok.quat_normalize, lambda r: (_quats(r, (6,)),)),
    ("quat_rotate", ok.quat_rotate, lambda r: (_quats(r, (6,)), r.standard_normal((6, 3)))),
    ("quat_from_matrix", ok.quat_from_matrix, lambda r: (rot(_quats(r, (6,))).as_matrix(),)),
    ("matrix_from_quat", ok.matrix_from_quat, lambda r: (_quats(r, (6,)),)),
    (
        "quat_from_angles",
        lambda a: ok.quat_from_angles(a, "yxy", "euler"),
        lambda r: (r.uniform(-4, 4, (6, 3)),),
    ),
    (
        "angles_from_quat",
        lambda q: ok.angles_from_quat(q, "zyx", "fixed"),
        lambda r: (_quats(r, (6,)),),
    ),
    (
        "quat_from_axis_angle",
        ok.quat_from_axis_angle,
        lambda r: (r.standard_normal((6, 3)), r.uniform(-4, 4, 6)),
    ),
    ("axis_angle_from_quat", ok.axis_angle_from_quat, lambda r: (_quats(r, (6,)),)),
    ("quat_from_expmap", ok.quat_from_expmap, lambda r: (r.standard_normal((6, 3)),)),
    ("expmap_from_quat", ok.expmap_from_quat, lambda r: (_quats(r, (6,)),)),
    (
        "slerp",
        ok.slerp,
        lambda r: (_quats(r, (6,)), _quats(r, (6,)), r.uniform(0, 1, 6)),
    ),
    ("nlerp", ok.nlerp, lambda r: (_quats(r, (6,)), _quats(r, (6,)), r.uniform(0, 1, 6))),
    ("quat_make_continuous", ok.quat_make_continuous, lambda r: (_quats(r, (6,)),)),
    (
        "orthonormalize_nearest",
        lambda m: ok.orthonormalize(m, "nearest"),
        lambda r: (np.eye(3) + 0.2 * r.standard_normal((6, 3, 3)),),
    ),
    (
        "orthonormalize_cross",
        lambda m: ok.orthonormalize(m, "cross"),
        lambda r: (r.standard_normal((6, 3, 3)),),
    ),
    (
        "interpolate",
        lambda t, q, s: ok.interpolate(t, q, s, "squad"),
        lambda r: (np.cumsum(r.uniform(0.5, 1, 6)), _quats(r, (6,)), r.uniform(0, 6, 6)),
    ),
    (
        "interpolate_linear",
        ok.interpolate_linear,
        lambda r: (np.cumsum(r.uniform(0.5, 1, 6)), r.standard_normal((6, 3)), r.uniform(0, 6, 6)),
    ),
    (
        "interpolate_axis_angle",
        ok.interpolate_axis_angle,
        lambda r: (
            np.cumsum(r.uniform(0.5, 1, 6)),
            r.standard_normal((6, 3)),
            r.uniform(-3, 3, 6),
            r.uniform(0, 6, 6),
        ),
    ),
]
CASE_IDS = [c[0] for c in CASES]


def _as_tuple(out):
    return out if isinstance(out, tuple) else (out,)


@pytest.mark.parametrize(("name", "func", "make"), CASES, ids=CASE_IDS)
def test_float32_input_gives_float64_output(name, func, make):
    args64 = tuple(a.astype(np.float32).astype(np.float64) for a in make(rng(24)))
    args32 = tuple(a.astype(np.float32) for a in args64)
    expected = _as_tuple(func(*args64))
    got = _as_tuple(func(*args32))
    for e, g in zip(expected, got, strict=True):
        assert np.asarray(g).dtype == np.float64
        # The float32 values are converted exactly, so the results are identical.
        np.testing.assert_array_equal(g, e)


def _strided(a, how):
    """A non-contiguous array equal to a."""
    if how == "step":  # every other element of a twice as long batch
        big = np.zeros((2 * a.shape[0],) + a.shape[1:])
        big[::2] = a
        return big[::2]
    if how == "reversed":
        return a[::-1].copy()[::-1]
    if how == "fortran":
        return np.asfortranarray(a)
    if how == "inner":  # stride inside the last axis
        big = np.zeros(a.shape + (2,))
        big[..., 0] = a
        return big[..., 0]
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["step", "reversed", "fortran", "inner"])
@pytest.mark.parametrize(("name", "func", "make"), CASES, ids=CASE_IDS)
def test_non_contiguous_input(name, func, make, how):
    args = make(rng(25))
    views = tuple(_strided(a, how) for a in args)
    if how != "fortran":
        assert not all(v.flags.c_contiguous for v in views if v.ndim > 1)
    for a, v in zip(args, views, strict=True):
        np.testing.assert_array_equal(a, v)
    expected = _as_tuple(func(*args))
    got = _as_tuple(func(*views))
    for e, g in zip(expected, got, strict=True):
        np.testing.assert_array_equal(g, e)


@pytest.mark.parametrize(("name", "func", "make"), CASES, ids=CASE_IDS)
def test_inputs_not_modified(name, func, make):
    args = make(rng(26))
    copies = tuple(a.copy() for a in args)
    for a in args:
        a.setflags(write=False)  # read-only arrays are accepted
    func(*args)
    for a, c in zip(args, copies, strict=True):
        np.testing.assert_array_equal(a, c)


def test_no_nan_out_on_extreme_but_valid_input():
    # Non-zero multiples of any size are the same rotation (DESIGN "Conventions").
    q = np.array([[1e-200, 1e-200, 0, 0], [1e200, 0, -1e200, 0], [5e-324, 0, 0, 0]])
    expected = normalize(np.array([[1.0, 1, 0, 0], [1, 0, -1, 0], [1, 0, 0, 0]]))
    np.testing.assert_allclose(ok.quat_normalize(q), expected, rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.matrix_from_quat(q), rot(expected).as_matrix(), atol=TOL)
    assert np.all(np.isfinite(ok.angles_from_quat(q, "xzx", "euler")))
    np.testing.assert_allclose(ok.expmap_from_quat(q), rot(expected).as_rotvec(), atol=TOL)
    axis, angle = ok.axis_angle_from_quat(q)
    np.testing.assert_allclose(axis * angle[:, None], rot(expected).as_rotvec(), atol=TOL)
    v = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(ok.quat_rotate(q, v), rot(expected).apply(v), atol=TOL * 3)


@pytest.mark.parametrize("s", [1e-150, 5.6e-159, 1e-160, 1.8e-162])
def test_axis_angle_of_tiny_rotation_has_unit_axis(s):
    # A rotation by 2s about z. For s below ~1e-154 the squared length of the vector part is
    # subnormal, so |v| must not be taken as sqrt(v . v) (found by hypothesis: the axis came
    # out with length 1 + 1.5e-8 for s = 5.6e-159).
    q = np.array([1.0, 0.0, 0.0, s])
    axis, angle = ok.axis_angle_from_quat(q)
    np.testing.assert_allclose(axis, [0.0, 0.0, 1.0], rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(angle, 2 * s, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ok.expmap_from_quat(q), [0.0, 0.0, 2 * s], rtol=1e-12, atol=0)


@pytest.mark.parametrize("length", [1e3, 1e100, 1e154, 1e155, 1e200, 1e300])
def test_quat_from_expmap_long_vectors(length):
    # Any length is a valid rotation vector ("(..., 3) rotation vectors (any length)") and no
    # finite input gives NaN. Along x, |v| is exact, so the closed form is exact too.
    q = ok.quat_from_expmap([length, 0.0, 0.0])
    assert np.all(np.isfinite(q))
    expected = np.array([np.cos(length / 2), np.sin(length / 2), 0.0, 0.0])
    assert quat_dist(q, expected) < TOL
    q = ok.quat_from_expmap(np.array([0.36, -0.48, 0.8]) * length)
    assert np.all(np.isfinite(q))
    assert_unit(q)
