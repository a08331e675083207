"""The textbook section's worked examples (seed §2.2, Figs. 2.15–2.19), as tests.

Angles in the textbook are degrees; the API takes radians. Fixed x-y-z angles (a, b, c) mean
R = Rz(c) Ry(b) Rx(a) (DESIGN "Conventions").

Two identities derived here are used throughout (R_n(t) is a turn by t about axis n):
  Ry(90) Rx(a) = Rz(-a) Ry(90)   because Ry(90) takes the x axis to -z, and
  Rz(90) Ry(b) Rz(-90) = R_-x(b) = Rx(-b)   because Rz(90) takes the y axis to -x.
"""

import numpy as np
import orientkit_native as ok
import pytest
from orientkit_oracle import IDENTITY, angle_between, axis_quat, conj, hamilton, quat_dist, rot

DEG = np.pi / 180
TOL = 1e-12


def fixed_xyz(*degrees):
    return ok.quat_from_angles(np.array(degrees) * DEG, "xyz", "fixed")


def about_x(degrees):
    return axis_quat("x", degrees * DEG)


def about_z(degrees):
    return axis_quat("z", degrees * DEG)


# ---------------------------------------------------------------------------------------------
# Fig. 2.15: direct interpolation of rotation matrices


RY_POS = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
RY_NEG = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def test_fig_2_15_matrices_are_the_y_rotations():
    for sign, m in ((1, RY_POS), (-1, RY_NEG)):
        q = ok.quat_from_axis_angle([0.0, 1.0, 0.0], sign * np.pi / 2)
        np.testing.assert_allclose(ok.matrix_from_quat(q), m, rtol=0, atol=1e-15)


def test_fig_2_15_halfway_matrix_is_not_a_rotation():
    half = ok.interpolate_linear([0.0, 1.0], [RY_POS, RY_NEG], [0.5])[0]
    # (1 + -1) / 2 is exactly 0: the figure's matrix, with determinant 0.
    np.testing.assert_array_equal(half, [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    assert np.linalg.det(half) == 0.0
    # In between, M(u) = [[0, 0, 1-2u], [0, 1, 0], [2u-1, 0, 0]] with det (1 - 2u)^2 < 1.
    u = np.linspace(0, 1, 11)
    m = ok.interpolate_linear([0.0, 1.0], [RY_POS, RY_NEG], u)
    np.testing.assert_allclose(np.linalg.det(m), (1 - 2 * u) ** 2, rtol=0, atol=1e-15)
    # Not even repairable: the singular matrix is refused by both orthonormalization methods.
    with pytest.raises(ValueError, match="determinant"):
        ok.orthonormalize(half, "nearest")
    with pytest.raises(ValueError, match="zero column"):
        ok.orthonormalize(half, "cross")


def test_fig_2_15_quaternion_halfway_is_the_identity():
    # The same two keys interpolated as quaternions stay rotations; halfway is no turn at all.
    q = ok.quat_from_matrix(np.stack([RY_POS, RY_NEG]))
    m = ok.matrix_from_quat(ok.slerp(q[0], q[1], np.linspace(0, 1, 11)))
    np.testing.assert_allclose(np.linalg.det(m), 1.0, rtol=0, atol=TOL)
    np.testing.assert_allclose(m[5], np.eye(3), rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# Figs. 2.17–2.18: gimbal lock at fixed x-y-z (0, 90, 0)


@pytest.mark.parametrize("d", [1e-6, 1e-3, 1.0, 10.0])
def test_gimbal_lock_first_and_third_angle_both_turn_about_global_z(d):
    key = fixed_xyz(0, 90, 0)
    # Third angle: Rz(d) Ry(90) is the key followed by a turn about global z.
    assert quat_dist(fixed_xyz(0, 90, d), hamilton(about_z(d), key)) < TOL
    # First angle: Ry(90) Rx(d) = Rz(-d) Ry(90), also a turn about global z (by -d).
    assert quat_dist(fixed_xyz(d, 90, 0), hamilton(about_z(-d), key)) < TOL
    # Hence (d, 90, 0) and (0, 90, -d) are the same orientation ...
    assert quat_dist(fixed_xyz(d, 90, 0), fixed_xyz(0, 90, -d)) < TOL
    # ... and (a, 90, c) depends on c - a only.
    assert quat_dist(fixed_xyz(d + 30, 90, 50), fixed_xyz(30, 90, 50 - d)) < TOL
    axis, angle = ok.axis_angle_from_quat(hamilton(fixed_xyz(d, 90, 0), conj(key)))
    # The relative rotation comes from quaternions with O(eps) errors: its axis is accurate to
    # about eps / angle, its angle to a few eps.
    np.testing.assert_allclose(np.abs(axis), [0.0, 0.0, 1.0], rtol=0, atol=TOL + 1e-15 / (d * DEG))
    np.testing.assert_allclose(angle, d * DEG, rtol=0, atol=1e-14)


@pytest.mark.parametrize("eps", [1e-6, 1e-3, 1.0, 10.0])
def test_gimbal_lock_incremental_x_turn_needs_90_90_90(eps):
    # Seed: a small turn about global x from (0, 90, 0) is (90, 90 + eps, 90). Derivation:
    # Rz(90) Ry(90 + e) Rx(90) = Rz(90) Ry(e) Rz(-90) Ry(90) = Rx(-e) Ry(90): a turn by -e about
    # x (so +e about x is (90, 90 - e, 90)), far in angle space from (0, 90, 0).
    key = fixed_xyz(0, 90, 0)
    assert quat_dist(fixed_xyz(90, 90, 90), key) < TOL
    assert quat_dist(fixed_xyz(90, 90 + eps, 90), hamilton(about_x(-eps), key)) < TOL
    assert quat_dist(fixed_xyz(90, 90 - eps, 90), hamilton(about_x(eps), key)) < TOL


def test_gimbal_lock_angles_of_the_key():
    # At the lock the decomposition puts the whole z turn in the first angle (third angle 0):
    # Rz(c) Ry(90) = (-c, 90, 0).
    a = ok.angles_from_quat(fixed_xyz(0, 90, 0), "xyz", "fixed")
    np.testing.assert_allclose(a, [0.0, np.pi / 2, 0.0], rtol=0, atol=TOL)
    for c in (10.0, -75.0, 120.0):
        a = ok.angles_from_quat(hamilton(about_z(c), fixed_xyz(0, 90, 0)), "xyz", "fixed")
        np.testing.assert_allclose(a, [-c * DEG, np.pi / 2, 0.0], rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# §2.2.1 / Fig. 2.19: interpolating (0, 90, 0) -> (90, 45, 90), with the seed erratum


K1 = np.array([0.0, 90.0, 0.0])
K2 = np.array([90.0, 45.0, 90.0])


def test_keys_differ_by_a_45_degree_x_turn():
    # Rz(90) Ry(45) Rx(90) = Rz(90) Ry(-45) Rz(-90) Ry(90) = Rx(45) Ry(90).
    q1, q2 = fixed_xyz(*K1), fixed_xyz(*K2)
    assert quat_dist(q2, hamilton(about_x(45), q1)) < TOL
    axis, angle = ok.axis_angle_from_quat(hamilton(q2, conj(q1)))
    np.testing.assert_allclose(axis, [1.0, 0.0, 0.0], rtol=0, atol=TOL)
    np.testing.assert_allclose(angle, 45 * DEG, rtol=0, atol=TOL)


def test_direct_angle_interpolation_halfway_is_45_67_5_45():
    half = ok.interpolate_linear([0.0, 1.0], [K1 * DEG, K2 * DEG], [0.5])[0]
    np.testing.assert_allclose(half / DEG, [45.0, 67.5, 45.0], rtol=0, atol=1e-12)


def test_direct_angle_interpolation_swings_out_of_the_yz_plane():
    # The key orientations carry the local x axis into the global y-z plane (R e_x = -z at K1),
    # and a turn about global x keeps it there. Directly interpolated angles do not: for fixed
    # x-y-z, R e_x = (cos b cos c, cos b sin c, -sin b), whose x component at (45, 67.5, 45) is
    # cos 67.5 cos 45 = 0.2706.
    u = np.linspace(0, 1, 9)
    direct = ok.interpolate_linear([0.0, 1.0], [K1 * DEG, K2 * DEG], u)
    nose = ok.quat_rotate(ok.quat_from_angles(direct, "xyz", "fixed"), [1.0, 0.0, 0.0])
    b, c = direct[:, 1], direct[:, 2]
    np.testing.assert_allclose(nose[:, 0], np.cos(b) * np.cos(c), rtol=0, atol=TOL)
    np.testing.assert_allclose(nose[4, 0], np.cos(67.5 * DEG) * np.cos(45 * DEG), atol=TOL)
    assert nose[4, 0] > 0.27
    s = ok.slerp(fixed_xyz(*K1), fixed_xyz(*K2), u)
    np.testing.assert_allclose(ok.quat_rotate(s, [1.0, 0.0, 0.0])[:, 0], 0.0, rtol=0, atol=TOL)


def test_direct_halfway_is_a_turn_about_a_tilted_axis():
    # (45, 67.5, 45) = Rz(45) Ry(-22.5) Rz(-45) Ry(90): 22.5 degrees from K1, but about
    # Rz(45) (-y) = (1, -1, 0)/sqrt(2) instead of x; 2 acos(cos^2 t + sin^2 t / sqrt 2),
    # t = 11.25 degrees, away from the true halfway.
    q1 = fixed_xyz(*K1)
    direct = fixed_xyz(45, 67.5, 45)
    axis, angle = ok.axis_angle_from_quat(hamilton(direct, conj(q1)))
    np.testing.assert_allclose(axis, [2**-0.5, -(2**-0.5), 0.0], rtol=0, atol=TOL)
    np.testing.assert_allclose(angle, 22.5 * DEG, rtol=0, atol=TOL)
    t = 11.25 * DEG
    expected = 2 * np.arccos(np.cos(t) ** 2 + np.sin(t) ** 2 / np.sqrt(2))
    true_half = hamilton(about_x(22.5), q1)
    np.testing.assert_allclose(angle_between(direct, true_half), expected, rtol=1e-12)
    assert angle_between(direct, true_half) > 17 * DEG  # about 17.13 degrees
    # scipy agrees on the composition.
    rel = rot(direct) * rot(true_half).inv()
    np.testing.assert_allclose(rel.magnitude(), expected, rtol=1e-12)


@pytest.mark.parametrize("method", ["slerp", "squad", "nlerp"])
def test_slerp_halfway_is_90_67_5_90(method):
    # The true halfway is a 22.5 degree x turn from K1, i.e. (90, 90 - 22.5, 90) = (90, 67.5,
    # 90) by the identity above (seed erratum: the seed's (90, 22.5, 90) is wrong).
    q1, q2 = fixed_xyz(*K1), fixed_xyz(*K2)
    if method == "slerp":
        half = ok.slerp(q1, q2, 0.5)
        assert quat_dist(half, ok.interpolate([0.0, 1.0], [q1, q2], [0.5])[0]) < TOL
    else:
        # Two keys: every method follows the same great circle, and by symmetry is halfway at
        # u = 0.5 (nlerp and slerp agree at the midpoint).
        half = ok.interpolate([0.0, 1.0], [q1, q2], [0.5], method)[0]
    assert quat_dist(half, hamilton(about_x(22.5), q1)) < TOL
    a = ok.angles_from_quat(half, "xyz", "fixed")
    np.testing.assert_allclose(a, np.array([90.0, 67.5, 90.0]) * DEG, rtol=0, atol=TOL)
    np.testing.assert_allclose(angle_between(q1, half), 22.5 * DEG, rtol=0, atol=TOL)
    np.testing.assert_allclose(angle_between(half, q2), 22.5 * DEG, rtol=0, atol=TOL)


def test_seed_figure_90_22_5_90_is_a_67_5_degree_turn():
    # Seed erratum: (90, 22.5, 90) = Rx(90 - 22.5) Ry(90), a 67.5 degree x turn from K1 — past
    # the second key (45 degrees) by 22.5 degrees, not halfway to it.
    q1, q2 = fixed_xyz(*K1), fixed_xyz(*K2)
    book = fixed_xyz(90, 22.5, 90)
    assert quat_dist(book, hamilton(about_x(67.5), q1)) < TOL
    np.testing.assert_allclose(angle_between(q1, book), 67.5 * DEG, rtol=0, atol=TOL)
    np.testing.assert_allclose(angle_between(q2, book), 22.5 * DEG, rtol=0, atol=TOL)


def test_slerp_path_in_fixed_angles():
    # Along the slerp path (a u * 45 degree x turn) the fixed angles are (90, 90 - 45 u, 90);
    # at u = 0 the key itself is a gimbal lock and comes back as (0, 90, 0).
    q1, q2 = fixed_xyz(*K1), fixed_xyz(*K2)
    u = np.linspace(0.125, 1, 8)
    a = ok.angles_from_quat(ok.slerp(q1, q2, u), "xyz", "fixed")
    expected = np.stack([90 + 0 * u, 90 - 45 * u, 90 + 0 * u], axis=-1) * DEG
    np.testing.assert_allclose(a, expected, rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.angles_from_quat(q1), K1 * DEG, rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# §2.2.4: quaternion algebra identities stated in the seed


def test_seed_quaternion_identities():
    r = np.random.default_rng(1)
    q = r.standard_normal((100, 4)) * 3
    v = r.standard_normal((100, 3))
    # Eq. 2.26: [1, 0] is the multiplicative identity.
    np.testing.assert_allclose(ok.quat_multiply(q, IDENTITY), q, rtol=0, atol=0)
    np.testing.assert_allclose(ok.quat_multiply(IDENTITY, q), q, rtol=0, atol=0)
    # Eq. 2.25: [0, v1][0, v2] = [0, v1 x v2] when v1 . v2 = 0.
    v1 = v
    v2 = np.cross(v, r.standard_normal((100, 3)))
    prod = ok.quat_multiply(np.pad(v1, ((0, 0), (1, 0))), np.pad(v2, ((0, 0), (1, 0))))
    np.testing.assert_allclose(prod[:, 0], 0.0, rtol=0, atol=1e-12 * 10)
    np.testing.assert_allclose(prod[:, 1:], np.cross(v1, v2), rtol=0, atol=1e-12 * 10)
    # Associative, not commutative.
    a, b, c = q[:30], q[30:60], q[60:90]
    np.testing.assert_allclose(
        ok.quat_multiply(ok.quat_multiply(a, b), c),
        ok.quat_multiply(a, ok.quat_multiply(b, c)),
        rtol=0,
        atol=1e-12 * 100,
    )
    assert np.all(np.abs(ok.quat_multiply(a, b) - ok.quat_multiply(b, a)).max(axis=-1) > 1e-3)
    # Eq. 2.33: rotating by q and then by q^-1 gives back v.
    w = ok.quat_rotate(ok.quat_inverse(q), ok.quat_rotate(q, v))
    np.testing.assert_allclose(w, v, rtol=0, atol=1e-12 * 10)
    # Eq. 2.30: -q is the same rotation.
    np.testing.assert_allclose(ok.quat_rotate(-q, v), ok.quat_rotate(q, v), rtol=0, atol=1e-14)
