"""Independent reference mathematics for the orientkit_native tests.

Nothing here calls orientkit_native: these are plain numpy formulas and scipy's
`Rotation`, used as oracles.

Conventions under test: quaternions are [w, x, y, z]; scipy's are [x, y, z, w] (scalar last).
q and -q are the same rotation, so rotations are compared up to sign.
"""

import numpy as np
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

ORDERS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")
TAIT_BRYAN = ORDERS[:6]
PROPER_EULER = ORDERS[6:]
KINDS = ("fixed", "euler")
AXIS = {"x": 0, "y": 1, "z": 2}
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
EPS = np.finfo(float).eps


def scipy_seq(order, kind):
    """scipy spells extrinsic (fixed) sequences lower case and intrinsic (Euler) upper case."""
    return order if kind == "fixed" else order.upper()


def rot(q):
    """scipy Rotation of [w, x, y, z] quaternions (any leading shape, flattened)."""
    q = np.asarray(q, dtype=float).reshape(-1, 4)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]])


def wxyz(r):
    """[w, x, y, z] quaternions of a scipy Rotation."""
    return r.as_quat()[..., [3, 0, 1, 2]]


def normalize(q):
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def hamilton(a, b):
    """Hamilton product a b (seed Eq. 2.24), broadcasting over leading dimensions."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    s1, v1 = a[..., 0], a[..., 1:]
    s2, v2 = b[..., 0], b[..., 1:]
    s = s1 * s2 - np.sum(v1 * v2, axis=-1)
    v = s1[..., None] * v2 + s2[..., None] * v1 + np.cross(v1, v2)
    return np.concatenate([s[..., None], v], axis=-1)


def conj(q):
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def axis_quat(axis, angle):
    """Unit quaternion of a rotation by `angle` about coordinate axis 'x', 'y' or 'z'."""
    angle = np.asarray(angle, dtype=float)
    q = np.zeros(angle.shape + (4,))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + AXIS[axis]] = np.sin(angle / 2)
    return q


def quat_from_angles_ref(angles, order, kind):
    """The convention in closed form: fixed R = R3 R2 R1, Euler R = R1 R2 R3."""
    angles = np.asarray(angles, dtype=float)
    q1, q2, q3 = (axis_quat(order[i], angles[..., i]) for i in range(3))
    if kind == "fixed":
        return hamilton(q3, hamilton(q2, q1))
    return hamilton(q1, hamilton(q2, q3))


def quat_dist(p, q):
    """Distance between the rotations of p and q as unit quaternions, up to sign."""
    p = normalize(p)
    q = normalize(q)
    return np.minimum(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))


def rotation_angle(q):
    """Rotation angle in [0, pi] of quaternion q (any non-zero magnitude)."""
    q = np.asarray(q, dtype=float)
    return 2 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def angle_between(p, q):
    """Angle in [0, pi] of the rotation taking p to q."""
    return rotation_angle(hamilton(conj(normalize(p)), normalize(q)))


def wrap_diff(a, b):
    """|a - b| modulo 2 pi, in [0, pi]."""
    d = np.remainder(np.asarray(a) - np.asarray(b), 2 * np.pi)
    return np.minimum(d, 2 * np.pi - d)


def random_quats(rng, n):
    """n unit quaternions, uniform on the rotation group (normalised gaussian 4-vectors)."""
    return normalize(rng.standard_normal((n, 4)))


def random_scaled_quats(rng, n):
    """Non-unit quaternions of random rotations: random magnitudes in [1e-3, 1e3] and signs."""
    scale = 10.0 ** rng.uniform(-3, 3, (n, 1)) * rng.choice([-1.0, 1.0], (n, 1))
    return random_quats(rng, n) * scale


def orth_error(m):
    """max |M^T M - I| over a batch of 3x3 matrices."""
    m = np.asarray(m)
    return np.max(np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)))


# Hypothesis strategies: unit quaternions from normalised 4-vectors of floats (hypothesis also
# tries the exact axis-aligned quaternions such as [0, 1, 0, 0], which are special cases for
# several conversions), angles and vectors.
_component = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
unit_quats = (
    st.tuples(_component, _component, _component, _component)
    .map(np.array)
    .filter(lambda v: np.linalg.norm(v) > 1e-3)
    .map(normalize)
)
angles3 = st.tuples(*[st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)] * 3).map(np.array)
vectors3 = st.tuples(*[st.floats(-10.0, 10.0, allow_nan=False)] * 3).map(np.array)
nonzero_vectors3 = vectors3.filter(lambda v: np.linalg.norm(v) > 1e-3)
unit_interval = st.floats(0.0, 1.0, allow_nan=False)
