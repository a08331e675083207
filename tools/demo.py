"""orientkit demo: the textbook's interpolation example and a drifted matrix, as tables.

Run by `make demo`. Part 1 keys the §2.2.1 aircraft example, fixed x-y-z angles (0, 90, 0) and
(90, 45, 90) degrees — a 45° turn about the global x axis — and prints the halfway orientation
each scheme produces. The textbook calls (90, 22.5, 90) the intuitive halfway orientation; that is
an erratum: (90, 22.5, 90) is a 67.5° x turn from the first key, and the true halfway (a 22.5°
turn) is (90, 67.5, 90), which is what slerp gives. Part 2 rotates a float32 matrix by 10⁶ small
increments and repairs the drift with both orthonormalization methods.
"""

import numpy as np
import orientkit_native as ok

KEYS_DEG = np.array([[0.0, 90.0, 0.0], [90.0, 45.0, 90.0]])


def turn_deg(q_from, q_to):
    """Rotation angle in degrees between two orientations."""
    rel = ok.quat_multiply(q_to, ok.quat_inverse(q_from))
    return np.degrees(ok.axis_angle_from_quat(rel)[1])


def ortho_error(m):
    """Largest entry of |MᵀM − I|."""
    return float(np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max())


def halfway_table():
    times = np.array([0.0, 1.0])
    half = np.array([0.5])
    keys = ok.quat_from_angles(np.radians(KEYS_DEG))
    target = ok.slerp(keys[0], keys[1], 0.5)

    rows = []
    # Direct interpolation of the three fixed angles.
    angles = ok.interpolate_linear(times, np.radians(KEYS_DEG), half)
    rows.append(("fixed angles (direct)", ok.quat_from_angles(angles)[0], 0.0))
    for method in ("slerp", "squad", "nlerp"):
        rows.append((method, ok.interpolate(times, keys, half, method)[0], 0.0))
    axes, key_angles = ok.axis_angle_from_quat(keys)
    axis, angle = ok.interpolate_axis_angle(times, axes, key_angles, half)
    rows.append(("axis-angle (Fig. 2.22)", ok.quat_from_axis_angle(axis, angle)[0], 0.0))
    expmap = ok.interpolate_linear(times, ok.expmap_from_quat(keys), half)
    rows.append(("exponential map", ok.quat_from_expmap(expmap)[0], 0.0))
    matrix = ok.interpolate_linear(times, ok.matrix_from_quat(keys), half)[0]
    # The halfway matrix is not a rotation; its nearest rotation stands in for the table.
    rows.append(
        ("matrix (direct)", ok.quat_from_matrix(ok.orthonormalize(matrix)), ortho_error(matrix))
    )

    print("Halfway between fixed x-y-z (0, 90, 0) and (90, 45, 90) degrees, a 45° x turn")
    print(
        f"{'method':<24}{'fixed xyz angles (deg)':>28}{'turn from key 0':>17}"
        f"{'off true halfway':>18}{'|MᵀM−I|':>10}"
    )
    for name, q, err in rows:
        a = np.degrees(ok.angles_from_quat(q))
        text = f"({a[0]:7.2f}, {a[1]:6.2f}, {a[2]:7.2f})"
        print(
            f"{name:<24}{text:>28}{turn_deg(keys[0], q):>16.2f}°"
            f"{turn_deg(target, q):>17.2f}°{err:>10.3f}"
        )
    wrong = ok.quat_from_angles(np.radians([90.0, 22.5, 90.0]))
    print(
        f"textbook's (90, 22.5, 90) is a {turn_deg(keys[0], wrong):.1f}° turn from key 0 "
        "(erratum); the true halfway is (90, 67.5, 90)."
    )


def drift_table(steps=1_000_000):
    axis = np.array([1.0, 2.0, 3.0]) / np.sqrt(14.0)
    step = 1e-4  # radians per increment
    inc = ok.matrix_from_quat(ok.quat_from_axis_angle(axis, step)).astype(np.float32)
    m = np.eye(3, dtype=np.float32)
    for _ in range(steps):
        m = inc @ m
    m = m.astype(np.float64)
    exact = ok.matrix_from_quat(ok.quat_from_axis_angle(axis, (steps * step) % (2 * np.pi)))

    print()
    print(f"A float32 matrix after {steps:,} incremental rotations of {step} rad")
    print(f"{'matrix':<22}{'|MᵀM−I|':>12}{'det':>14}{'column 0 angle moved':>22}")
    for name, mat in (
        ("drifted", m),
        ("cross (Fig. 2.14)", ok.orthonormalize(m, "cross")),
        ("nearest (polar)", ok.orthonormalize(m, "nearest")),
    ):
        c0 = mat[:, 0] / np.linalg.norm(mat[:, 0])
        moved = np.degrees(np.arccos(np.clip(c0 @ (m[:, 0] / np.linalg.norm(m[:, 0])), -1, 1)))
        print(f"{name:<22}{ortho_error(mat):>12.2e}{np.linalg.det(mat):>14.9f}{moved:>21.2e}°")
    err = turn_deg(ok.quat_from_matrix(exact), ok.quat_from_matrix(ok.orthonormalize(m)))
    print(
        f"nearest rotation vs the exact accumulated rotation: {err:.4f}° apart "
        "(float32 rounding of the increments, which no repair can undo)"
    )


if __name__ == "__main__":
    halfway_table()
    drift_table()
