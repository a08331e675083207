"""orthonormalize(): textbook Fig. 2.14 on the columns ("cross") and the closest rotation in the
Frobenius norm ("nearest"), against a numpy transcription of the figure and the SVD polar factor;
orthonormalize_scaled(): the same repair of a scaled (and possibly mirrored) matrix's rotation
part, against scipy's decomposition of the columns.
"""

import numpy as np
import orientkit_native as ok
import pytest
from orientkit_oracle import EPS, normalize, orth_error, random_quats, rot
from scipy.spatial.transform import Rotation

N = 1000
TOL = 1e-12
METHODS = tuple(ok.ORTHO_METHODS)


def rng(seed):
    return np.random.default_rng(seed)


def cross_ref(m):
    """Fig. 2.14 on the columns: x = c0/|c0|, z = normalize(x cross c1), y = z cross x."""
    c0, c1 = m[..., :, 0], m[..., :, 1]
    x = normalize(c0)
    z = normalize(np.cross(x, c1))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def polar_ref(m):
    """Orthogonal polar factor U V^T of M = U S V^T."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def random_rotations(seed, n):
    return rot(random_quats(rng(seed), n)).as_matrix()


def column_sine(m):
    """sin of the angle between columns 0 and 1."""
    c0, c1 = m[..., :, 0], m[..., :, 1]
    return np.linalg.norm(np.cross(c0, c1), axis=-1) / (
        np.linalg.norm(c0, axis=-1) * np.linalg.norm(c1, axis=-1)
    )


def assert_rotations(r, tol=TOL):
    assert orth_error(r) < tol
    np.testing.assert_allclose(np.linalg.det(r), 1.0, rtol=0, atol=tol)


# ---------------------------------------------------------------------------------------------
# cross (Fig. 2.14)


def test_cross_is_fig_2_14_on_columns():
    m = rng(1).standard_normal((N, 3, 3)) * 10.0 ** rng(2).uniform(-3, 3, (N, 1, 1))
    m = m[column_sine(m) > 1e-2]  # the construction loses digits like eps / sine
    out = ok.orthonormalize(m, "cross")
    assert out.shape == m.shape and out.dtype == np.float64
    np.testing.assert_allclose(out, cross_ref(m), rtol=0, atol=TOL)
    assert_rotations(out)


def test_cross_keeps_column_0_direction_exactly():
    m = rng(3).standard_normal((N, 3, 3))
    m = m[column_sine(m) > 1e-2]
    out = ok.orthonormalize(m, "cross")
    c0 = m[:, :, 0]
    # Column 0 is c0 / |c0| to rounding (a few eps), no rotation away from it.
    np.testing.assert_allclose(out[:, :, 0], normalize(c0), rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(np.cross(out[:, :, 0], normalize(c0)), 0.0, rtol=0, atol=4 * EPS)
    # Column 1 stays in the plane of c0 and c1, on c1's side; column 2 is along c0 x c1.
    c1 = m[:, :, 1]
    assert np.all(np.sum(out[:, :, 1] * c1, axis=-1) > 0)
    np.testing.assert_allclose(np.sum(out[:, :, 1] * np.cross(c0, c1), axis=-1), 0, atol=1e-12)
    np.testing.assert_allclose(out[:, :, 2], normalize(np.cross(c0, c1)), rtol=0, atol=TOL)


def test_cross_ignores_column_2():
    m = rng(4).standard_normal((100, 3, 3))
    other = m.copy()
    other[:, :, 2] = rng(5).standard_normal((100, 3)) * 1e3
    other[:10, :, 2] = 0.0  # even a zero third column
    np.testing.assert_array_equal(ok.orthonormalize(m, "cross"), ok.orthonormalize(other, "cross"))


def test_cross_nearly_parallel_columns():
    # 1e-6 rad between c0 and c1 is still well defined, but x cross c1 cancels: its direction
    # (and so z . x, the orthonormality of Fig. 2.14's result) is accurate to about
    # eps / 1e-6 ~ 2e-10, hence the bound 1e-9.
    x = np.array([1.0, 2.0, 3.0])
    perp = normalize(np.cross(x, [0.0, 0.0, 1.0]))
    m = np.stack([x, x + 1e-6 * np.linalg.norm(x) * perp, [0.0, 0.0, 0.0]], axis=-1)
    out = ok.orthonormalize(m, "cross")
    assert_rotations(out, tol=1e-9)
    np.testing.assert_allclose(out, cross_ref(m), rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# nearest (polar decomposition)


def test_nearest_is_the_svd_polar_factor():
    r = rng(6)
    m = np.concatenate(
        [
            np.eye(3) + 0.3 * r.standard_normal((N, 3, 3)),
            r.standard_normal((N, 3, 3)) * 10.0 ** r.uniform(-3, 3, (N, 1, 1)),
        ]
    )
    keep = (np.linalg.det(m) > 0) & (np.linalg.cond(m) < 1e3)
    m = m[keep]
    out = ok.orthonormalize(m, "nearest")
    assert out.shape == m.shape and out.dtype == np.float64
    # Sensitivity of the polar factor is about 1 / sigma_min: the bound 1e-12 holds for
    # condition numbers below 1e3 with a wide margin (eps * 1e3 ~ 2e-13).
    np.testing.assert_allclose(out, polar_ref(m), rtol=0, atol=TOL)
    assert_rotations(out)


def test_nearest_of_rotation_times_spd_is_the_rotation():
    # Polar decomposition in closed form: M = R S with S symmetric positive definite has
    # orthogonal factor R (independent of the SVD oracle).
    r = rng(7)
    rots = random_rotations(8, N)
    a = r.standard_normal((N, 3, 3))
    spd = a @ np.swapaxes(a, -1, -2) + 0.5 * np.eye(3)
    m = rots @ spd
    keep = np.linalg.cond(spd) < 1e3
    out = ok.orthonormalize(m[keep], "nearest")
    np.testing.assert_allclose(out, rots[keep], rtol=0, atol=TOL)


def test_nearest_is_frobenius_closest():
    m = np.eye(3) + 0.5 * rng(9).standard_normal((200, 3, 3))
    m = m[np.linalg.det(m) > 0]
    out = ok.orthonormalize(m, "nearest")
    best = np.linalg.norm(m - out, axis=(-2, -1))
    for r in random_rotations(10, 50):
        assert np.all(best <= np.linalg.norm(m - r, axis=(-2, -1)) + 1e-12)


def test_nearest_of_diagonal_matrices():
    np.testing.assert_allclose(ok.orthonormalize(np.diag([1.0, 2.0, 3.0])), np.eye(3), atol=TOL)
    half_turn = np.diag([-1.0, -1.0, 1.0])
    np.testing.assert_allclose(ok.orthonormalize(half_turn * 7.0), half_turn, atol=TOL)
    # Shear: [[1, s], [0, 1]] has the polar factor of a plane rotation by -atan(s / 2).
    s = 0.8
    m = np.array([[1.0, s, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    phi = np.arctan(s / 2)
    expected = np.array(
        [[np.cos(phi), np.sin(phi), 0.0], [-np.sin(phi), np.cos(phi), 0.0], [0.0, 0.0, 1.0]]
    )
    np.testing.assert_allclose(ok.orthonormalize(m), expected, rtol=0, atol=TOL)


def test_default_method_is_nearest():
    m = np.eye(3) + 0.2 * rng(11).standard_normal((50, 3, 3))
    np.testing.assert_array_equal(ok.orthonormalize(m), ok.orthonormalize(m, "nearest"))


# ---------------------------------------------------------------------------------------------
# Both methods


@pytest.mark.parametrize("method", METHODS)
def test_idempotent_on_rotations(method):
    r = random_rotations(12, N)
    once = ok.orthonormalize(r, method)
    np.testing.assert_allclose(once, r, rtol=0, atol=TOL)
    np.testing.assert_allclose(ok.orthonormalize(once, method), once, rtol=0, atol=TOL)


@pytest.mark.parametrize("method", METHODS)
def test_scale_invariant(method):
    m = np.eye(3) + 0.3 * rng(13).standard_normal((200, 3, 3))
    m = m[np.linalg.det(m) > 0.1]
    scale = 10.0 ** rng(14).uniform(-3, 3, (len(m), 1, 1))
    np.testing.assert_allclose(
        ok.orthonormalize(m * scale, method), ok.orthonormalize(m, method), rtol=0, atol=TOL
    )


@pytest.mark.parametrize("scale", [1e-200, 1e-160, 1e160, 1e200])
@pytest.mark.parametrize("method", METHODS)
def test_extreme_scales(method, scale):
    # Both methods are scale invariant, and a scaled rotation is a valid input at any finite,
    # non-zero scale; |c| must not be computed as sqrt(c . c), which under/overflows here.
    m = np.eye(3) + 0.3 * rng(19).standard_normal((8, 3, 3))
    m[np.linalg.det(m) < 0] *= -1
    ref = polar_ref(m) if method == "nearest" else cross_ref(m)
    out = ok.orthonormalize(m * scale, method)
    np.testing.assert_allclose(out, ref, rtol=0, atol=TOL)
    assert_rotations(out)


def drift_float32(seed, n_mats=64, steps=20000):
    """n_mats rotations, each the float32 product of `steps` identical small float32 turns
    (n_mats * steps > 10^6 incremental float32 rotations), and the exact float64 rotation."""
    r = rng(seed)
    axes = normalize(r.standard_normal((n_mats, 3)))
    angles = r.uniform(0.001, 0.01, n_mats)
    step = rot_about(axes, angles).astype(np.float32)
    m = np.broadcast_to(np.eye(3, dtype=np.float32), (n_mats, 3, 3)).copy()
    for _ in range(steps):
        m = step @ m
    return m, rot_about(axes, angles * steps)


def rot_about(axes, angles):
    return Rotation.from_rotvec(axes * angles[:, None]).as_matrix()


@pytest.mark.parametrize("method", METHODS)
def test_repairs_float32_drift(method):
    drifted, exact = drift_float32(15)
    assert drifted.dtype == np.float32
    assert orth_error(drifted.astype(np.float64)) > 1e-6  # the drift is real
    out = ok.orthonormalize(drifted, method)
    assert out.dtype == np.float64
    assert_rotations(out)
    # The repair stays close to the intended rotation: for nearest, optimality gives
    # |out - drifted| <= |exact - drifted|, so |out - exact| <= 2 |drifted - exact|.
    err_in = np.linalg.norm(drifted - exact, axis=(-2, -1))
    err_out = np.linalg.norm(out - exact, axis=(-2, -1))
    if method == "nearest":
        assert np.all(err_out <= 2 * err_in + 1e-12)
        np.testing.assert_allclose(out, polar_ref(drifted.astype(np.float64)), atol=TOL)
    else:
        np.testing.assert_allclose(out, cross_ref(drifted.astype(np.float64)), atol=TOL)


@pytest.mark.parametrize("method", METHODS)
def test_repairs_random_perturbation(method):
    rots = random_rotations(16, N)
    noise = 1e-3 * rng(17).standard_normal((N, 3, 3))
    out = ok.orthonormalize(rots + noise, method)
    assert_rotations(out)
    err_in = np.linalg.norm(noise, axis=(-2, -1))
    err_out = np.linalg.norm(out - rots, axis=(-2, -1))
    if method == "nearest":
        assert np.all(err_out <= 2 * err_in + 1e-12)
    else:
        # Column 0 keeps its direction, so the error is at most a few times the noise.
        assert np.all(err_out <= 10 * err_in)


@pytest.mark.parametrize("method", METHODS)
def test_batches_and_broadcasting(method):
    m = np.eye(3) + 0.3 * rng(18).standard_normal((2, 5, 3, 3))
    m[np.linalg.det(m) < 0] *= -1  # det(-M) = -det(M) for 3x3
    out = ok.orthonormalize(m, method)
    assert out.shape == (2, 5, 3, 3)
    flat = ok.orthonormalize(m.reshape(-1, 3, 3), method)
    np.testing.assert_array_equal(out.reshape(-1, 3, 3), flat)
    for i in range(2):
        for j in range(5):
            np.testing.assert_array_equal(ok.orthonormalize(m[i, j], method), out[i, j])
    assert ok.orthonormalize(m[0, 0], method).shape == (3, 3)
    ref = polar_ref(m) if method == "nearest" else cross_ref(m)
    np.testing.assert_allclose(out, ref, rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# orthonormalize_scaled: rotation part times column scale


def scaled_matrices(seed, n=N):
    """Drifted rotations times per-column scales in [0.01, 100], a third of them mirrored
    (all three scale factors negative, as Blender decomposes a mirrored basis): (matrices,
    signed scales)."""
    r = rng(seed)
    rots = random_rotations(seed + 1, n)
    scale = 10.0 ** r.uniform(-2, 2, (n, 3))
    mirrored = np.arange(n) % 3 == 0
    scale[mirrored] *= -1.0
    drift = 1e-3 * r.standard_normal((n, 3, 3))
    return (rots + drift) * scale[:, None, :], scale


def orth_errors(m):
    """max |M^T M - I| of each matrix of a batch."""
    return np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max(axis=(-2, -1))


def scaled_ref(m, method, keep_scale):
    """The oracle in numpy: column lengths, the mirror from the determinant's sign, the repair
    of the rotation part by the SVD polar factor or Fig. 2.14, the rotation part's error and
    the signed column scale."""
    scale = np.linalg.norm(m, axis=-2) * np.sign(np.linalg.det(m))[..., None]
    part = m / scale[..., None, :]
    fixed = polar_ref(part) if method == "nearest" else cross_ref(part)
    factor = scale if keep_scale else np.sign(scale)
    return fixed * factor[..., None, :], orth_errors(part), scale


@pytest.mark.parametrize("keep_scale", [True, False])
@pytest.mark.parametrize("method", METHODS)
def test_scaled_matches_the_oracle(method, keep_scale):
    m, made = scaled_matrices(20)
    repaired = ok.orthonormalize_scaled(m, method, keep_scale=keep_scale)
    out, before, after = repaired.matrices, repaired.error_before, repaired.error_after
    assert out.shape == m.shape and before.shape == after.shape == (len(m),)
    ref, ref_before, scale = scaled_ref(m, method, keep_scale)
    np.testing.assert_array_equal(np.sign(scale), np.sign(made))
    np.testing.assert_allclose(out, ref, rtol=0, atol=TOL * 100)  # columns up to 100 long
    np.testing.assert_allclose(before, ref_before, rtol=1e-9, atol=EPS)
    # error_after is the error of the rotation part returned (out without its scale).
    factor = scale if keep_scale else np.sign(scale)
    np.testing.assert_allclose(after, orth_errors(out / factor[:, None, :]), rtol=0, atol=8 * EPS)
    assert np.all(before > 1e-5) and np.all(after < 1e-14)
    # The output's columns: lengths |scale| (or 1), mirrored exactly where the input is.
    lengths = np.linalg.norm(out, axis=-2)
    np.testing.assert_allclose(lengths, np.abs(scale) if keep_scale else 1.0, rtol=1e-12)
    np.testing.assert_array_equal(np.linalg.det(out) < 0, scale[:, 0] < 0)


@pytest.mark.parametrize("method", METHODS)
def test_scaled_rotation_part_is_scipys_rotation(method):
    # Exact (undrifted) rotation times scale: the rotation part comes back as scipy's rotation,
    # the mirrored ones included (their scale is negative, their rotation proper).
    rots = random_rotations(21, N)
    scale = 10.0 ** rng(22).uniform(-2, 2, (N, 3)) * np.where(np.arange(N) % 2, -1.0, 1.0)[:, None]
    repaired = ok.orthonormalize_scaled(rots * scale[:, None, :], method, keep_scale=False)
    out, after = repaired.matrices, repaired.error_after
    expected = Rotation.from_matrix(rots).as_matrix() * np.sign(scale)[:, :1, None]
    np.testing.assert_allclose(out, expected, rtol=0, atol=TOL)
    assert np.all(after < 1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_scaled_of_unit_scale_is_orthonormalize(method):
    m = np.eye(3) + 0.05 * rng(23).standard_normal((200, 3, 3))
    m /= np.linalg.norm(m, axis=-2)[:, None, :]
    out = ok.orthonormalize_scaled(m, method).matrices
    unit = ok.orthonormalize_scaled(m, method, keep_scale=False).matrices
    np.testing.assert_allclose(out, ok.orthonormalize(m, method), rtol=0, atol=4 * EPS)
    np.testing.assert_allclose(unit, ok.orthonormalize(m, method), rtol=0, atol=4 * EPS)


def test_scaled_batches_and_defaults():
    m, _ = scaled_matrices(24, 10)
    m = m.reshape(2, 5, 3, 3)
    repaired = ok.orthonormalize_scaled(m)  # nearest, keep_scale
    out, before, after = repaired.matrices, repaired.error_before, repaired.error_after
    assert out.shape == (2, 5, 3, 3) and before.shape == after.shape == (2, 5)
    flat = ok.orthonormalize_scaled(m.reshape(-1, 3, 3), "nearest", keep_scale=True)
    np.testing.assert_array_equal(out.reshape(-1, 3, 3), flat.matrices)
    np.testing.assert_array_equal(before.ravel(), flat.error_before)
    single = ok.orthonormalize_scaled(m[1, 2])
    assert single.matrices.shape == (3, 3) and single.error_before.shape == ()
    np.testing.assert_array_equal(single.matrices, out[1, 2])
    f32 = ok.orthonormalize_scaled(m.astype(np.float32)).matrices
    assert f32.dtype == np.float64


@pytest.mark.parametrize("scale", [1e-200, 1e200])
def test_scaled_extreme_scales(scale):
    # Column lengths are not sqrt(c . c), which would under/overflow here.
    m, _ = scaled_matrices(25, 50)
    out = ok.orthonormalize_scaled(m * scale, "nearest").matrices
    ref, _, _ = scaled_ref(m, "nearest", True)
    np.testing.assert_allclose(out / scale, ref, rtol=0, atol=TOL * 100)


@pytest.mark.parametrize("method", METHODS)
def test_scale_tolerance_resets_drift_and_keeps_intended_scale(method):
    # Column lengths 1 + d with |d| <= 1e-3 are drift (reset to exactly 1, the mirror's sign
    # kept); 0.5, 2 and 1.01 are intended scale (kept); exactly 1 is neither reset nor counted.
    # Quarter turns: their columns are exact unit vectors, so a length of exactly 1 stays 1.
    rots = np.array(
        [
            [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
            np.eye(3),
            [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
            [[0, 0, 1], [0, 1, 0], [-1, 0, 0]],
        ],
        dtype=np.float64,
    )
    scale = np.array(
        [[1.0004, 0.9993, 1.0], [2.0, 1.0002, 0.5], [1.01, 1.0, 1.0], [-1.0008, -1.0, -0.9995]]
    )
    repaired = ok.orthonormalize_scaled(rots * scale[:, None, :], method, scale_tolerance=1e-3)
    out, before, after, reset = (
        repaired.matrices,
        repaired.error_before,
        repaired.error_after,
        repaired.columns_reset,
    )
    assert reset.dtype == np.int32 and reset.shape == (4,)
    np.testing.assert_array_equal(reset, [2, 1, 0, 2])
    expected = np.array([[1, 1, 1], [2.0, 1, 0.5], [1.01, 1, 1], [1, 1, 1]])
    np.testing.assert_allclose(np.linalg.norm(out, axis=-2), expected, rtol=1e-12)
    np.testing.assert_array_equal(np.linalg.det(out) < 0, [False, False, False, True])
    # The rotation itself is the input's (undrifted) rotation, mirrored where the input is.
    sign = np.sign(scale[:, :1, None])
    np.testing.assert_allclose(out / expected[:, None, :], rots * sign, rtol=0, atol=TOL)
    assert np.all(after < 1e-14) and np.all(before < 1e-14)
    # Without scale_tolerance the same call keeps every length and resets no column.
    kept = ok.orthonormalize_scaled(rots * scale[:, None, :], method)
    np.testing.assert_allclose(np.linalg.norm(kept.matrices, axis=-2), np.abs(scale), rtol=1e-12)
    assert kept.columns_reset.dtype == np.int32
    np.testing.assert_array_equal(kept.columns_reset, [0, 0, 0, 0])
    # An infinite tolerance counts every length off 1 (of the quarter turns: exactly).
    off = ok.orthonormalize_scaled(
        rots * scale[:, None, :], method, scale_tolerance=np.inf
    ).columns_reset
    np.testing.assert_array_equal(off, [2, 3, 1, 2])
    with pytest.raises(ValueError, match="scale_tolerance"):
        ok.orthonormalize_scaled(rots, method, scale_tolerance=-1.0)
