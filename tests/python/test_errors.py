"""Bad input raises ValueError naming the function, the argument, the problem and the first
offending index (DESIGN "Python API of the native module").

Observed message format, matched below:
    "<function>: <problem> in <argument> at index <i>"      (1-D batch: a number)
    "<function>: <problem> in <argument> at index (i, j)"   (N-D batch: the index in that
                                                            argument's own leading shape)
"""

import re

import numpy as np
import orientkit_native as ok
import pytest

B = 6  # batch size; bad elements are put at index 3 (the first) and 5
FIRST, SECOND = 3, 5


def quats():
    return np.tile([0.5, 0.5, -0.5, 0.5], (B, 1))


def vecs():
    return np.tile([0.3, -1.0, 2.0], (B, 1))


def scalars():
    return np.linspace(0.1, 0.9, B)


def mats():
    return np.tile(np.eye(3) + 0.1 * np.arange(9).reshape(3, 3) / 9, (B, 1, 1))


def times():
    return np.arange(B, dtype=float) * 0.5


# (function name, callable, {argument name: factory}) with arguments in call order.
FUNCTIONS = [
    ("quat_multiply", ok.quat_multiply, {"a": quats, "b": quats}),
    ("quat_inverse", ok.quat_inverse, {"q": quats}),
    ("quat_normalize", ok.quat_normalize, {"q": quats}),
    ("quat_rotate", ok.quat_rotate, {"q": quats, "v": vecs}),
    ("quat_from_matrix", ok.quat_from_matrix, {"m": mats}),
    ("matrix_from_quat", ok.matrix_from_quat, {"q": quats}),
    ("quat_from_angles", lambda a: ok.quat_from_angles(a, "zxz", "euler"), {"angles": vecs}),
    ("angles_from_quat", lambda q: ok.angles_from_quat(q, "yzx", "fixed"), {"q": quats}),
    ("quat_from_axis_angle", ok.quat_from_axis_angle, {"axis": vecs, "angle": scalars}),
    ("axis_angle_from_quat", ok.axis_angle_from_quat, {"q": quats}),
    ("quat_from_expmap", ok.quat_from_expmap, {"v": vecs}),
    ("expmap_from_quat", ok.expmap_from_quat, {"q": quats}),
    ("slerp", ok.slerp, {"q0": quats, "q1": quats, "t": scalars}),
    (
        "slerp",
        lambda a, b, t: ok.slerp(a, b, t, shortest=False),
        {"q0": quats, "q1": quats, "t": scalars},
    ),
    ("nlerp", ok.nlerp, {"q0": quats, "q1": quats, "t": scalars}),
    ("quat_make_continuous", ok.quat_make_continuous, {"q": quats}),
    ("orthonormalize", lambda m: ok.orthonormalize(m, "nearest"), {"m": mats}),
    ("orthonormalize", lambda m: ok.orthonormalize(m, "cross"), {"m": mats}),
    ("orthonormalize_scaled", lambda m: ok.orthonormalize_scaled(m, "nearest"), {"m": mats}),
    (
        "orthonormalize_scaled",
        lambda m: ok.orthonormalize_scaled(m, "cross", keep_scale=False),
        {"m": mats},
    ),
    *[
        (
            "interpolate",
            (lambda kt, kq, s, method=method: ok.interpolate(kt, kq, s, method)),
            {"key_times": times, "key_quats": quats, "sample_times": scalars},
        )
        for method in ("slerp", "squad", "nlerp")
    ],
    (
        "interpolate_linear",
        ok.interpolate_linear,
        {"key_times": times, "key_values": vecs, "sample_times": scalars},
    ),
    (
        "interpolate_axis_angle",
        ok.interpolate_axis_angle,
        {"key_times": times, "key_axes": vecs, "key_angles": scalars, "sample_times": scalars},
    ),
]

ARG_CASES = [
    pytest.param(name, func, factories, arg, id=f"{name}{i}-{arg}")
    for i, (name, func, factories) in enumerate(FUNCTIONS)
    for arg in factories
]


def make_args(factories):
    return {arg: make() for arg, make in factories.items()}


def call(func, args):
    return func(*args.values())


def message(name, problem, arg, index):
    return rf"^{name}: .*{re.escape(problem)}.* in {arg} at index {index}$"


def test_valid_arguments_pass():
    # Sanity for the tables: the untouched arguments are valid for every function.
    for _, func, factories in FUNCTIONS:
        call(func, make_args(factories))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize(("name", "func", "factories", "arg"), ARG_CASES)
def test_non_finite_anywhere(name, func, factories, arg, bad):
    args = make_args(factories)
    a = args[arg]
    flat = a.reshape(B, -1)
    flat[FIRST, -1] = bad  # last component of element 3 ...
    flat[SECOND, 0] = bad  # ... and first component of element 5: the first one is named
    with pytest.raises(ValueError, match=message(name, "non-finite", arg, FIRST)):
        call(func, args)


@pytest.mark.parametrize(("name", "func", "factories", "arg"), ARG_CASES)
def test_non_finite_in_every_component(name, func, factories, arg):
    width = make_args(factories)[arg].reshape(B, -1).shape[1]
    for k in range(width):
        args = make_args(factories)
        args[arg].reshape(B, -1)[FIRST, k] = np.nan
        with pytest.raises(ValueError, match=message(name, "non-finite", arg, FIRST)):
            call(func, args)


def test_non_finite_nd_index():
    q = np.tile([1.0, 0.0, 0.0, 0.0], (2, 3, 1))
    q[1, 0, 2] = np.nan
    q[1, 2, 0] = np.nan
    with pytest.raises(
        ValueError, match=r"^matrix_from_quat: non-finite.* in q at index \(1, 0\)$"
    ):
        ok.matrix_from_quat(q)
    # With broadcasting, the index is in the offending argument's own shape.
    a = np.tile([1.0, 0.0, 0.0, 0.0], (2, 1, 1))
    b = np.tile([1.0, 0.0, 0.0, 0.0], (1, 3, 1))
    b[0, 2, 1] = np.inf
    with pytest.raises(ValueError, match=r"^quat_multiply: non-finite.* in b at index \(0, 2\)$"):
        ok.quat_multiply(a, b)


# Quaternion arguments that must be non-zero (a zero quaternion is no rotation).
QUAT_ARGS = [
    ("quat_inverse", ok.quat_inverse, {"q": quats}, "q"),
    ("quat_normalize", ok.quat_normalize, {"q": quats}, "q"),
    ("quat_rotate", ok.quat_rotate, {"q": quats, "v": vecs}, "q"),
    ("matrix_from_quat", ok.matrix_from_quat, {"q": quats}, "q"),
    ("angles_from_quat", lambda q: ok.angles_from_quat(q, "xyx", "euler"), {"q": quats}, "q"),
    ("axis_angle_from_quat", ok.axis_angle_from_quat, {"q": quats}, "q"),
    ("expmap_from_quat", ok.expmap_from_quat, {"q": quats}, "q"),
    ("slerp", ok.slerp, {"q0": quats, "q1": quats, "t": scalars}, "q0"),
    ("slerp", ok.slerp, {"q0": quats, "q1": quats, "t": scalars}, "q1"),
    ("nlerp", ok.nlerp, {"q0": quats, "q1": quats, "t": scalars}, "q0"),
    ("nlerp", ok.nlerp, {"q0": quats, "q1": quats, "t": scalars}, "q1"),
    *[
        (
            "interpolate",
            (lambda kt, kq, s, method=method: ok.interpolate(kt, kq, s, method)),
            {"key_times": times, "key_quats": quats, "sample_times": scalars},
            "key_quats",
        )
        for method in ("slerp", "squad", "nlerp")
    ],
]


@pytest.mark.parametrize(
    ("name", "func", "factories", "arg"),
    [pytest.param(*c, id=f"{c[0]}{i}-{c[3]}") for i, c in enumerate(QUAT_ARGS)],
)
def test_zero_quaternion(name, func, factories, arg):
    args = make_args(factories)
    args[arg][FIRST] = 0.0
    args[arg][SECOND] = 0.0
    with pytest.raises(ValueError, match=message(name, "zero quaternion", arg, FIRST)):
        call(func, args)


def test_zero_quaternion_nd_index():
    q = np.tile([0.0, 1.0, 0.0, 0.0], (2, 3, 1))
    q[1, 0] = 0.0
    with pytest.raises(
        ValueError, match=r"^quat_normalize: zero quaternion in q at index \(1, 0\)$"
    ):
        ok.quat_normalize(q)


def test_zero_axis():
    axis = vecs()
    axis[FIRST] = 0.0
    axis[SECOND] = 0.0
    with pytest.raises(
        ValueError, match=message("quat_from_axis_angle", "zero axis", "axis", FIRST)
    ):
        ok.quat_from_axis_angle(axis, scalars())
    with pytest.raises(
        ValueError, match=message("interpolate_axis_angle", "zero axis", "key_axes", FIRST)
    ):
        ok.interpolate_axis_angle(times(), axis, scalars(), scalars())


@pytest.mark.parametrize("column", [0, 1])
def test_cross_zero_column(column):
    m = mats()
    m[FIRST, :, column] = 0.0
    m[SECOND, :, column] = 0.0
    with pytest.raises(ValueError, match=message("orthonormalize", "zero column", "m", FIRST)):
        ok.orthonormalize(m, "cross")


@pytest.mark.parametrize("factor", [2.0, -1.0, 1e-3])
def test_cross_parallel_columns(factor):
    m = mats()
    m[FIRST, :, 1] = factor * m[FIRST, :, 0]
    m[SECOND, :, 1] = m[SECOND, :, 0]
    with pytest.raises(ValueError, match=message("orthonormalize", "parallel", "m", FIRST)):
        ok.orthonormalize(m, "cross")


@pytest.mark.parametrize(
    "bad",
    [
        np.diag([1.0, 1.0, -1.0]),  # a reflection
        -np.eye(3),  # det -1
        np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]),  # singular, rank 2
        np.diag([1.0, 1.0, 0.0]),  # singular
        np.zeros((3, 3)),
    ],
    ids=["reflection", "minus-identity", "rank2", "flat", "zero"],
)
def test_nearest_determinant_not_positive(bad):
    m = mats()
    m[FIRST] = bad
    m[SECOND] = -np.eye(3)
    with pytest.raises(ValueError, match=message("orthonormalize", "determinant", "m", FIRST)):
        ok.orthonormalize(m, "nearest")
    with pytest.raises(ValueError, match="determinant"):
        ok.orthonormalize(bad)  # the default method is nearest


@pytest.mark.parametrize("method", ["nearest", "cross"])
@pytest.mark.parametrize("column", [0, 1, 2])
def test_scaled_zero_column(column, method):
    m = mats()
    m[FIRST, :, column] = 0.0
    m[SECOND, :, column] = 0.0
    with pytest.raises(
        ValueError, match=message("orthonormalize_scaled", "zero column", "m", FIRST)
    ):
        ok.orthonormalize_scaled(m, method)


def test_scaled_zero_column_comes_before_repair_problems():
    # A matrix the repair rejects (parallel columns) before one with a zero column: the zero
    # column is named, whatever its index.
    m = mats()
    m[1, :, 1] = 2.0 * m[1, :, 0]
    m[SECOND, :, 2] = 0.0
    with pytest.raises(
        ValueError, match=message("orthonormalize_scaled", "zero column", "m", SECOND)
    ):
        ok.orthonormalize_scaled(m, "cross")
    m[SECOND, :, 2] = 1.0
    with pytest.raises(ValueError, match=message("orthonormalize_scaled", "parallel", "m", 1)):
        ok.orthonormalize_scaled(m, "cross")


def test_scaled_column_length_overflow():
    m = mats()
    m[FIRST, :, 0] = 1.5e308  # every entry finite, the length (2.6e308) is not
    with pytest.raises(
        ValueError, match=message("orthonormalize_scaled", "column length overflows", "m", FIRST)
    ):
        ok.orthonormalize_scaled(m)


def test_scaled_nearest_singular():
    m = mats()
    m[FIRST] = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]  # rank 2, no zero column
    with pytest.raises(
        ValueError, match=message("orthonormalize_scaled", "determinant", "m", FIRST)
    ):
        ok.orthonormalize_scaled(m, "nearest")


@pytest.mark.parametrize(
    "order",
    # "XYZ": upper case means intrinsic to scipy; the API only takes the 12 lower-case names.
    ["xxy", "xyy", "zzz", "abc", "xy", "xyzx", "", "XYZ", "xyw"],
)
def test_invalid_order(order):
    with pytest.raises(ValueError, match=rf"^quat_from_angles: invalid order '{order}'"):
        ok.quat_from_angles(vecs(), order, "fixed")
    with pytest.raises(ValueError, match=rf"^angles_from_quat: invalid order '{order}'"):
        ok.angles_from_quat(quats(), order, "euler")


@pytest.mark.parametrize("kind", ["intrinsic", "extrinsic", "Fixed", "", "eulers"])
def test_invalid_kind(kind):
    with pytest.raises(ValueError, match=rf"^quat_from_angles: invalid kind '{kind}'"):
        ok.quat_from_angles(vecs(), "xyz", kind)
    with pytest.raises(ValueError, match=rf"^angles_from_quat: invalid kind '{kind}'"):
        ok.angles_from_quat(quats(), "xyz", kind)


# Every name argument (an order, a kind, a method, a representation), as (function, argument,
# a valid value of it there, call taking that argument's value).
NAME_ARGUMENTS = [
    ("quat_from_angles", "order", "xyz", lambda v: ok.quat_from_angles(vecs(), order=v)),
    ("quat_from_angles", "kind", "fixed", lambda v: ok.quat_from_angles(vecs(), kind=v)),
    ("angles_from_quat", "order", "xyz", lambda v: ok.angles_from_quat(quats(), order=v)),
    ("angles_from_quat", "kind", "fixed", lambda v: ok.angles_from_quat(quats(), kind=v)),
    (
        "interpolate",
        "method",
        "slerp",
        lambda v: ok.interpolate(times(), quats(), scalars(), method=v),
    ),
    ("orthonormalize", "method", "nearest", lambda v: ok.orthonormalize(mats(), method=v)),
    (
        "orthonormalize_scaled",
        "method",
        "nearest",
        lambda v: ok.orthonormalize_scaled(mats(), method=v),
    ),
    *(
        (
            "bake_rotation",
            arg,
            valid,
            lambda v, a=arg: ok.bake_rotation(times(), quats(), **{a: v}),
        )
        for arg, valid in (("representation", "quaternion"), ("order", "xyz"), ("method", "slerp"))
    ),
    *(
        (
            "convert_rotation",
            arg,
            valid,
            lambda v, a=arg: ok.convert_rotation(
                quats(), **{"source": "quaternion", "target": "euler", a: v}
            ),
        )
        for arg, valid in (
            ("source", "quaternion"),
            ("target", "euler"),
            ("source_order", "xyz"),
            ("target_order", "zyx"),
        )
    ),
    *(
        (
            "refine_source_samples",
            arg,
            valid,
            # One owner: three curves of one key each, sampled at time 0.
            lambda v, a=arg: ok.refine_source_samples(
                [[0.0, 0.5]] * 3,
                [[-1.0, 0.5]] * 3,
                [[1.0, 0.5]] * 3,
                [1] * 3,
                [0, 1, 2, 3],
                [0.0],
                [0, 1],
                **{"source": "euler", a: v},
                budget=0.01,
                min_interval=0.01,
            ),
        )
        for arg, valid in (("source", "euler"), ("order", "xyz"))
    ),
    *(
        ("fit_keys", arg, valid, lambda v, a=arg: ok.fit_keys(times(), quats(), **{a: v}))
        for arg, valid in (("representation", "quaternion"), ("order", "xyz"))
    ),
]
NAME_IDS = [f"{n}-{a}" for n, a, _, _ in NAME_ARGUMENTS]


@pytest.mark.parametrize(("name", "arg", "_valid", "call"), NAME_ARGUMENTS, ids=NAME_IDS)
@pytest.mark.parametrize("bad", [b"xyz", b"quaternion", None, 1, ["x", "y", "z"]])
def test_name_arguments_must_be_str(name, arg, _valid, call, bad):
    # The names are str (DESIGN's API table): bytes are refused as any other type is, with a
    # TypeError naming the function, the argument and the type given.
    with pytest.raises(
        TypeError, match=rf"^{name}: {arg} must be a str, got {type(bad).__name__}$"
    ):
        call(bad)


@pytest.mark.parametrize(("name", "arg", "valid", "call"), NAME_ARGUMENTS, ids=NAME_IDS)
def test_name_arguments_take_str_and_its_subclasses(name, arg, valid, call):
    np.testing.assert_equal(fields(call(np.str_(valid))), fields(call(valid)))


def fields(result):
    """An array, or a named result's public fields."""
    if isinstance(result, np.ndarray):
        return result
    return {f: getattr(result, f) for f in dir(result) if not f.startswith("_")}


KEYED = [
    ("interpolate", lambda kt, n: ok.interpolate(kt, quats()[:n], [0.5], "slerp")),
    ("interpolate", lambda kt, n: ok.interpolate(kt, quats()[:n], [0.5], "squad")),
    ("interpolate", lambda kt, n: ok.interpolate(kt, quats()[:n], [0.5], "nlerp")),
    ("interpolate_linear", lambda kt, n: ok.interpolate_linear(kt, vecs()[:n], [0.5])),
    (
        "interpolate_axis_angle",
        lambda kt, n: ok.interpolate_axis_angle(kt, vecs()[:n], scalars()[:n], [0.5]),
    ),
]
KEYED_IDS = [f"{name}{i}" for i, (name, _) in enumerate(KEYED)]


@pytest.mark.parametrize(
    ("key_times", "index"),
    [
        ([0.0, 1.0, 2.0, 2.0, 3.0, 4.0], 3),  # repeated
        ([0.0, 1.0, 2.0, 1.5, 3.0, 4.0], 3),  # decreasing
        ([0.0, -1.0, 2.0, 3.0, 4.0, 5.0], 1),
        ([5.0, 4.0, 3.0, 2.0, 1.0, 0.0], 1),
        ([0.0, 1.0, 2.0, 3.0, 4.0, 4.0], 5),
    ],
)
@pytest.mark.parametrize(("name", "func"), KEYED, ids=KEYED_IDS)
def test_key_times_not_increasing(name, func, key_times, index):
    with pytest.raises(ValueError, match=message(name, "strictly increasing", "key_times", index)):
        func(np.array(key_times), B)


@pytest.mark.parametrize(("name", "func"), KEYED, ids=KEYED_IDS)
def test_zero_keys(name, func):
    with pytest.raises(ValueError, match=rf"^{name}: at least one key"):
        func(np.zeros(0), 0)


@pytest.mark.parametrize(("name", "func"), KEYED, ids=KEYED_IDS)
def test_key_count_mismatch(name, func):
    with pytest.raises(ValueError, match=rf"^{name}: key_\w+ must have {B - 1} keys to match"):
        func(times()[: B - 1], B)
    with pytest.raises(ValueError, match=rf"^{name}: key_\w+ must have {B} keys to match"):
        func(times(), B - 1)


def test_key_axis_angle_count_mismatch():
    with pytest.raises(ValueError, match=r"^interpolate_axis_angle: key_angles must have 6 keys"):
        ok.interpolate_axis_angle(times(), vecs(), scalars()[:5], [0.5])
    with pytest.raises(ValueError, match=r"^interpolate_axis_angle: key_axes must have 6 keys"):
        ok.interpolate_axis_angle(times(), vecs()[:5], scalars(), [0.5])


def test_times_must_be_one_dimensional():
    with pytest.raises(ValueError, match=r"^interpolate: key_times must have shape \(K,\)"):
        ok.interpolate(times().reshape(2, 3), quats(), [0.5])
    with pytest.raises(ValueError, match=r"^interpolate: sample_times must have shape \(S,\)"):
        ok.interpolate(times(), quats(), [[0.5, 0.7]])
    with pytest.raises(ValueError, match=r"^interpolate_linear: sample_times must have shape"):
        ok.interpolate_linear(times(), vecs(), np.zeros((2, 2)))


# Last dimension wrong: (function name, callable, argument, bad value, valid other arguments).
WRONG_LAST = [
    ("quat_multiply", ok.quat_multiply, "a", (np.ones((B, 3)), quats())),
    ("quat_multiply", ok.quat_multiply, "b", (quats(), np.ones((B, 5)))),
    ("quat_inverse", ok.quat_inverse, "q", (np.ones((B, 3)),)),
    ("quat_normalize", ok.quat_normalize, "q", (np.ones(3),)),
    ("quat_rotate", ok.quat_rotate, "q", (np.ones((B, 3)), vecs())),
    ("quat_rotate", ok.quat_rotate, "v", (quats(), np.ones((B, 4)))),
    ("quat_from_matrix", ok.quat_from_matrix, "m", (np.ones((B, 3, 4)),)),
    ("quat_from_matrix", ok.quat_from_matrix, "m", (np.ones((B, 9)),)),
    ("quat_from_matrix", ok.quat_from_matrix, "m", (np.ones(3),)),
    ("matrix_from_quat", ok.matrix_from_quat, "q", (np.ones((B, 9)),)),
    ("quat_from_angles", ok.quat_from_angles, "angles", (np.ones((B, 2)),)),
    ("angles_from_quat", ok.angles_from_quat, "q", (np.ones((B, 3)),)),
    ("quat_from_axis_angle", ok.quat_from_axis_angle, "axis", (np.ones((B, 4)), scalars())),
    ("axis_angle_from_quat", ok.axis_angle_from_quat, "q", (np.ones((B, 2)),)),
    ("quat_from_expmap", ok.quat_from_expmap, "v", (np.ones((B, 4)),)),
    ("expmap_from_quat", ok.expmap_from_quat, "q", (np.ones((B, 3)),)),
    ("slerp", ok.slerp, "q0", (np.ones((B, 3)), quats(), scalars())),
    ("slerp", ok.slerp, "q1", (quats(), np.ones((B, 3)), scalars())),
    ("nlerp", ok.nlerp, "q1", (quats(), np.ones((B, 5)), scalars())),
    ("quat_make_continuous", ok.quat_make_continuous, "q", (np.ones((B, 3)),)),
    ("quat_make_continuous", ok.quat_make_continuous, "q", (np.ones((2, 3, 4)),)),
    ("orthonormalize", ok.orthonormalize, "m", (np.ones((B, 3)),)),
    ("orthonormalize", ok.orthonormalize, "m", (np.ones((B, 4, 4)),)),
    ("orthonormalize_scaled", ok.orthonormalize_scaled, "m", (np.ones((B, 4, 4)),)),
    ("interpolate", ok.interpolate, "key_quats", (times(), np.ones((B, 3)), scalars())),
    (
        "interpolate_axis_angle",
        ok.interpolate_axis_angle,
        "key_axes",
        (times(), np.ones((B, 2)), scalars(), scalars()),
    ),
]


@pytest.mark.parametrize(
    ("name", "func", "arg", "args"),
    WRONG_LAST,
    ids=[f"{c[0]}{i}-{c[2]}" for i, c in enumerate(WRONG_LAST)],
)
def test_wrong_last_dimension(name, func, arg, args):
    with pytest.raises(ValueError, match=rf"^{name}: {arg} must have shape \(.*\), got \("):
        func(*args)


NOT_BROADCASTABLE = [
    ("quat_multiply", ok.quat_multiply, (quats()[:2], quats()[:3])),
    ("quat_multiply", ok.quat_multiply, (quats().reshape(2, 3, 4), quats()[:2])),
    ("quat_rotate", ok.quat_rotate, (quats()[:2], vecs()[:3])),
    ("quat_from_axis_angle", ok.quat_from_axis_angle, (vecs(), scalars()[:5])),
    ("slerp", ok.slerp, (quats(), quats(), scalars()[:5])),
    ("slerp", ok.slerp, (quats()[:2], quats()[:3], 0.5)),
    ("nlerp", ok.nlerp, (quats(), quats()[:4], scalars())),
]


@pytest.mark.parametrize(
    ("name", "func", "args"),
    NOT_BROADCASTABLE,
    ids=[f"{c[0]}{i}" for i, c in enumerate(NOT_BROADCASTABLE)],
)
def test_leading_dimensions_do_not_broadcast(name, func, args):
    with pytest.raises(ValueError, match=rf"^{name}: shapes do not broadcast"):
        func(*args)


@pytest.mark.parametrize("method", ["cubic", "SLERP", "", "linear"])
def test_unknown_interpolation_method(method):
    with pytest.raises(ValueError, match=rf"^interpolate: invalid method '{method}'"):
        ok.interpolate(times(), quats(), scalars(), method)


@pytest.mark.parametrize("method", ["svd", "Nearest", "", "gram-schmidt"])
def test_unknown_orthonormalize_method(method):
    with pytest.raises(ValueError, match=rf"^orthonormalize: invalid method '{method}'"):
        ok.orthonormalize(mats(), method)


@pytest.mark.parametrize("method", ["svd", "Nearest", ""])
def test_unknown_orthonormalize_scaled_method(method):
    with pytest.raises(ValueError, match=rf"^orthonormalize_scaled: invalid method '{method}'"):
        ok.orthonormalize_scaled(mats(), method)


def test_valid_input_just_before_a_bad_element_is_not_blamed():
    # Element 0..2 fine, 3 bad: the index is exactly 3 for each kind of problem.
    q = quats()
    q[3] = 0
    with pytest.raises(ValueError, match=r"index 3$"):
        ok.quat_inverse(q)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (40, 1))
    q[37] = np.nan
    with pytest.raises(ValueError, match=r"at index 37$"):
        ok.quat_normalize(q)
