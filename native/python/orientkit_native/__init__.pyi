"""Type stubs for orientkit_native, the batch API of orientkit's native core.

Conventions: quaternions are [w, x, y, z]; q and -q (and any non-zero multiple) are the same
rotation. Angles are radians. Column vectors, premultiplied (v' = R v); quat_multiply(b, a)
applies a first. Matrix columns are the local axes; matrices are (..., 3, 3) in numpy's
row/column indexing, m[..., i, j] = row i, column j.

Every function accepts any array-like of real numbers (float64, float32, integers, booleans;
converted to float64) and returns float64 arrays; strings (even "0.5"), complex numbers,
datetimes and objects are refused with ValueError. Leading dimensions broadcast as in numpy.
Bad input raises InputError (a ValueError) naming the function, the argument, what is wrong and
the first offending index, in its message and as attributes; nothing is returned then.

Axis orders: "xyz" "xzy" "yxz" "yzx" "zxy" "zyx" "xyx" "xzx" "yxy" "yzy" "zxz" "zyz".
kind="fixed": R = R_o3(a3) R_o2(a2) R_o1(a1); kind="euler": R = R_o1(a1) R_o2(a2) R_o3(a3);
angles[..., i] belongs to order[i]. Blender's rotation_mode 'XYZ' is order="xyz", kind="fixed".
Output ranges: Tait–Bryan middle angle in [-pi/2, pi/2], proper-Euler middle angle in [0, pi],
first and third in (-pi, pi]; at gimbal lock the third angle is 0. Exponential maps |v| <= pi.
Axis–angle: unit axis, angle in [0, pi]; the identity gives axis (1, 0, 0).
"""

from typing import Literal

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
Offsets = npt.NDArray[np.int64]
Order = Literal["xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz"]
Kind = Literal["fixed", "euler"]

__version__: str

# The names each string argument accepts, name -> one-line description, in a fixed order; the
# native tables are their only source.
METHODS: dict[str, str]
"""bake_rotation(method=): slerp, squad, nlerp, euler, axis_angle, expmap."""
INTERPOLATION_METHODS: dict[str, str]
"""interpolate(method=): slerp, squad, nlerp."""
REPRESENTATIONS: dict[str, str]
"""representation=, source=, target=: quaternion, axis_angle, fixed, euler."""
ORDERS: dict[str, str]
"""order=: the 12 axis orders with no axis repeated next to itself."""
ORTHO_METHODS: dict[str, str]
"""orthonormalize(method=), orthonormalize_scaled(method=): nearest, cross."""

class InputError(ValueError):
    """Bad input to a function of this module. str() is "<function>: <problem>", followed by
    " in <argument> at index <i>" where an element is at fault and, in a call with offsets=,
    " (owner <j>)"."""

    function: str
    """The function the error comes from, e.g. "bake_rotation"."""
    argument: str | None
    """The parameter at fault, e.g. "key_values"; None where no single one is (shapes that do
    not broadcast)."""
    index: int | None
    """The first offending element of `argument` as passed (flat over its leading dimensions;
    in a call with offsets= the row over all owners); None for a number or a name argument."""
    owner: int | None
    """In a call with offsets=: the owner (curve) the error belongs to; else None."""

class BakeResult:
    """bake_rotation's samples; owner j's are rows offsets[j]:offsets[j+1] (read-only fields)."""

    @property
    def times(self) -> Array:
        """(S,) sample times, increasing within each owner."""
    @property
    def values(self) -> Array:
        """(S, C) values in the keys' representation."""
    @property
    def constant(self) -> npt.NDArray[np.bool_]:
        """(S,) True where a sample starts a stepped segment."""
    @property
    def offsets(self) -> Offsets:
        """(O+1,) the owners' first rows and S; [0, S] for one owner."""

class FitResult:
    """fit_keys' keys; curve j's are rows offsets[j]:offsets[j+1] (read-only fields)."""

    @property
    def times(self) -> Array:
        """(N,) key times."""
    @property
    def values(self) -> Array:
        """(N, C) key values."""
    @property
    def constant(self) -> npt.NDArray[np.bool_]:
        """(N,) True where a key starts a stepped segment."""
    @property
    def handle_left(self) -> Array:
        """(N, C, 2) left handles (time, value)."""
    @property
    def handle_right(self) -> Array:
        """(N, C, 2) right handles (time, value)."""
    @property
    def max_error(self) -> float | Array:
        """The bound in radians: a float for one curve, (O,) float64 with offsets=."""
    @property
    def offsets(self) -> Offsets:
        """(O+1,) the curves' first keys and N; [0, N] for one curve."""

class SlerpKeysResult:
    """slerp_keys' keys (read-only fields); N >= K keys, K the input keys."""

    @property
    def times(self) -> Array:
        """(N,) key times: the input keys and the inserted ones, increasing."""
    @property
    def values(self) -> Array:
        """(N, 4) [w, x, y, z] key values: the input keys sign-aligned, the inserted ones on
        slerp (float32 numbers)."""
    @property
    def source(self) -> Offsets:
        """(N,) the input key of each key, -1 for an inserted key."""
    @property
    def slerp(self) -> npt.NDArray[np.bool_]:
        """(N,) True where the segment from the key plays slerp (the last key: False)."""
    @property
    def handle_left(self) -> Array:
        """(N, 4, 2) left handles (time, value) per channel; the key itself where not free."""
    @property
    def handle_right(self) -> Array:
        """(N, 4, 2) right handles (time, value) per channel; the key itself where not free."""
    @property
    def free_left(self) -> npt.NDArray[np.bool_]:
        """(N,) True where handle_left is a FREE handle to write."""
    @property
    def free_right(self) -> npt.NDArray[np.bool_]:
        """(N,) True where handle_right is a FREE handle to write."""
    @property
    def flipped(self) -> npt.NDArray[np.bool_]:
        """(K,) True where an input key's values were negated."""
    @property
    def segment_error(self) -> Array:
        """(K - O,) radians: each input segment's largest rotation angle to slerp, after the
        inserted keys (0 where it does not play slerp); owner j's are rows k0 - j:k1 - j - 1 of
        its input keys k0:k1 (K - 1 for one owner)."""
    @property
    def offsets(self) -> Offsets:
        """(O+1,) the owners' first keys and N; [0, N] for one owner."""

class OrthonormalizeResult:
    """orthonormalize_scaled's repair (read-only fields)."""

    @property
    def matrices(self) -> Array:
        """(..., 3, 3) repaired matrices."""
    @property
    def error_before(self) -> Array:
        """(...) max |X^T X - I| of the rotation part before the repair."""
    @property
    def error_after(self) -> Array:
        """(...) the same after the repair."""
    @property
    def columns_reset(self) -> npt.NDArray[np.int32]:
        """(...) columns whose length became 1 by scale_tolerance; all zero without it."""

class SampleTimes:
    """bake_sample_times with offsets=: owner j's times are rows offsets[j]:offsets[j+1]."""

    @property
    def times(self) -> Array: ...
    @property
    def offsets(self) -> Offsets: ...

def quat_multiply(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product a b of (..., 4) arrays; as rotations, b is applied first."""

def quat_inverse(q: ArrayLike) -> Array:
    """[w, -x, -y, -z] / |q|^2 of (..., 4); zero quaternions raise."""

def quat_normalize(q: ArrayLike) -> Array:
    """q / |q| of (..., 4); zero quaternions raise."""

def quat_rotate(q: ArrayLike, v: ArrayLike) -> Array:
    """q v q^-1: (..., 4) with (..., 3) -> (..., 3)."""

def quat_from_matrix(m: ArrayLike) -> Array:
    """(..., 3, 3) rotation matrices -> (..., 4) unit quaternions with w >= 0 (Shepperd)."""

def matrix_from_quat(q: ArrayLike) -> Array:
    """(..., 4) -> (..., 3, 3); q is normalized first."""

def quat_from_angles(angles: ArrayLike, order: Order = "xyz", kind: Kind = "fixed") -> Array:
    """(..., 3) angles -> (..., 4) unit quaternions."""

def angles_from_quat(q: ArrayLike, order: Order = "xyz", kind: Kind = "fixed") -> Array:
    """(..., 4) -> (..., 3) angles in the stated ranges."""

def quat_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> Array:
    """(..., 3) axes (normalized here; zero raises) and (...) angles -> (..., 4)."""

def axis_angle_from_quat(q: ArrayLike) -> tuple[Array, Array]:
    """(..., 4) -> ((..., 3) unit axes, (...) angles in [0, pi])."""

def quat_from_expmap(v: ArrayLike) -> Array:
    """(..., 3) rotation vectors (any length) -> (..., 4)."""

def expmap_from_quat(q: ArrayLike) -> Array:
    """(..., 4) -> (..., 3) rotation vectors with |v| <= pi."""

def slerp(q0: ArrayLike, q1: ArrayLike, t: ArrayLike, shortest: bool = True) -> Array:
    """Spherical linear interpolation, (..., 4), (..., 4), (...) -> (..., 4) unit."""

def nlerp(q0: ArrayLike, q1: ArrayLike, t: ArrayLike) -> Array:
    """Normalized linear interpolation on the shorter arc -> (..., 4) unit."""

def quat_make_continuous(q: ArrayLike) -> Array:
    """(N, 4) sequence with signs flipped so that consecutive quaternions have dot >= 0."""

def interpolate(
    key_times: ArrayLike,
    key_quats: ArrayLike,
    sample_times: ArrayLike,
    method: Literal["slerp", "squad", "nlerp"] = "slerp",
) -> Array:
    """Piecewise interpolation: (K,), (K, 4), (S,) -> (S, 4) unit, sign-continuous.

    Key times strictly increase; samples outside the keys hold the first/last key. squad passes
    through every key and is C1 at interior keys for any key spacing. Signs are made continuous
    along the output in sample order (so unsorted samples may come back as -q).
    """

def interpolate_linear(
    key_times: ArrayLike, key_values: ArrayLike, sample_times: ArrayLike
) -> Array:
    """Piecewise linear interpolation of (K, ...) values -> (S, ...): the textbook's direct
    interpolation of fixed/Euler angles, exponential maps or matrices (Fig. 2.15)."""

def interpolate_axis_angle(
    key_times: ArrayLike, key_axes: ArrayLike, key_angles: ArrayLike, sample_times: ArrayLike
) -> tuple[Array, Array]:
    """Axis–angle interpolation of textbook Fig. 2.22: (K,), (K, 3), (K,), (S,) ->
    ((S, 3) unit axes, (S,) angles). The axis turns toward the next one about their cross
    product; the angle is linearly interpolated."""

def orthonormalize(m: ArrayLike, method: Literal["nearest", "cross"] = "nearest") -> Array:
    """(..., 3, 3) -> (..., 3, 3) rotations. cross: textbook Fig. 2.14 on the columns (column 0
    keeps its direction); nearest: closest rotation in the Frobenius norm (det must be > 0)."""

def orthonormalize_scaled(
    m: ArrayLike,
    method: Literal["nearest", "cross"] = "nearest",
    keep_scale: bool = True,
    scale_tolerance: float | None = None,
) -> OrthonormalizeResult:
    """(..., 3, 3) scaled matrices (rotation times column scale) -> OrthonormalizeResult
    (matrices (..., 3, 3), error_before (...), error_after (...), columns_reset (...) int32).

    The scale of column j is its length; a negative determinant (a mirror) makes all three
    scale factors negative, as Blender decomposes such a matrix, so the rotation part M / scale
    has det > 0. That part is repaired by orthonormalize(method) and multiplied by the scale
    again (keep_scale) or by the mirror's sign alone (unit scale, mirror kept). The errors are
    max |X^T X - I| of the rotation part before and after. Zero columns raise (for the whole
    batch before any repair problem).

    scale_tolerance (with keep_scale) tells drift from intended scale: a column length within
    it of 1 is drift and becomes exactly 1 (the mirror's sign kept), a larger difference is
    kept; columns_reset counts the columns reset per matrix (all zero without scale_tolerance)."""

Representation = Literal["quaternion", "axis_angle", "fixed", "euler"]

def bake_sample_times(
    key_times: ArrayLike,
    step: float = 1.0,
    start: float | None = None,
    end: float | None = None,
    stepped: ArrayLike | None = None,
    offsets: ArrayLike | None = None,
) -> Array | SampleTimes:
    """The sample times bake_rotation uses: the step grid over [start, end] (default: the key
    range), the end, every key in the range, none strictly inside a stepped segment; increasing
    and within [start, end].

    Limit: (end - start) / step must be below 10_000_000 samples per call (Blender's longest
    frame range at 4 checks per frame is 4.2e6); beyond it ValueError names `step`. start and end
    that are not numbers raise TypeError; stepped (K-1,) flags are booleans or integers (NaN,
    strings refused).

    With offsets= (as bake_rotation takes it): SampleTimes, every owner's times concatenated.
    """

def bake_rotation(
    key_times: ArrayLike,
    key_values: ArrayLike,
    representation: Representation = "quaternion",
    order: Order = "xyz",
    method: Literal["slerp", "squad", "nlerp", "euler", "axis_angle", "expmap"] = "slerp",
    step: float = 1.0,
    start: float | None = None,
    end: float | None = None,
    stepped: ArrayLike | None = None,
    keep_spins: bool = True,
    wraps: bool = True,
    curve_values: ArrayLike | None = None,
    offsets: ArrayLike | None = None,
    threads: int = 0,
) -> BakeResult:
    """Bakes keys (K,), (K, C) into BakeResult(times (S,), values (S, C), constant (S,),
    offsets (O+1,)).

    Values: 'quaternion' [w, x, y, z], 'axis_angle' [angle, x, y, z], 'fixed'/'euler' angles in
    `order`; continuous from sample to sample, keyed values kept at key times. stepped (K-1,)
    segments hold their first key (marked constant). keep_spins keeps keyed turns of more than
    half a turn, except wraps of dense samples; wraps=False keeps every such turn (no wrap), so
    keys keep their angles as keyed. curve_values (S, C): the original curves at
    bake_sample_times (finite); each segment's progress then follows their easing, held within
    1000 key changes either way.

    Limits: the sample count of bake_sample_times; angle keys (fixed/euler angles, the
    axis-angle angle) at most 1e9 rad in magnitude, beyond which a double keeps too few digits
    of the angle within a turn to unwrap it (ValueError naming key_values and the key).

    Many owners in one call: offsets (O+1,) int64, 0 first, increasing by at least 1, K last;
    owner j's keys are rows offsets[j]:offsets[j+1]. All owners share representation, order,
    method, step, keep_spins and wraps; start and end are a number or (O,) (None: each owner's
    own key range), stepped is (K - O,) (each owner's K_j - 1 flags in turn), curve_values the
    owners' bake_sample_times rows in turn. Owner j's samples are rows
    result.offsets[j]:offsets[j+1], exactly its one-owner bake. An error's index is the row over
    all owners, owner its owner. The owners run on `threads` threads (see fit_keys; by default
    at most one per 16384 samples).
    """

def convert_rotation(
    values: ArrayLike,
    source: Representation,
    target: Representation,
    source_order: Order = "xyz",
    target_order: Order = "xyz",
    offsets: ArrayLike | None = None,
    threads: int = 0,
) -> Array:
    """(N, C) values from one representation to another, continuous along the sequence (with
    offsets=, along each owner's rows; the owners on `threads` threads, see fit_keys)."""

def evaluate_keyed_curves(
    co: ArrayLike,
    handle_left: ArrayLike,
    handle_right: ArrayLike,
    interpolation: ArrayLike,
    offsets: ArrayLike,
    times: ArrayLike,
    time_offsets: ArrayLike,
) -> Array:
    """Curve c's keys (rows offsets[c]:offsets[c+1]) evaluated as Blender's FCurve.evaluate at
    its times (rows time_offsets[c]:time_offsets[c+1]); (S,) float64."""

class SourceSamples:
    """refine_source_samples' result: owner j's refined times are rows offsets[j]:offsets[j+1];
    deviation (O,) radians; values (S, C) the channels at the times, exactly what
    evaluate_keyed_curves gives there."""

    @property
    def times(self) -> Array: ...
    @property
    def offsets(self) -> Array: ...
    @property
    def deviation(self) -> Array: ...
    @property
    def values(self) -> Array: ...

def refine_source_samples(
    co: ArrayLike,
    handle_left: ArrayLike,
    handle_right: ArrayLike,
    interpolation: ArrayLike,
    offsets: ArrayLike,
    times: ArrayLike,
    time_offsets: ArrayLike,
    source: Representation,
    order: Order = "xyz",
    held: ArrayLike | None = None,
    *,
    budget: float,
    min_interval: float,
    threads: int = 0,
) -> SourceSamples:
    """Owner j's sample times refined until the rotation its C curves play stays within
    `budget` radians of the slerp of consecutive samples at every time; deviation (O,) bounds
    that angle per owner (the owners on `threads` threads, see fit_keys)."""

def fit_keys(
    times: ArrayLike,
    values: ArrayLike,
    representation: Representation = "quaternion",
    order: Order = "xyz",
    tolerance: float = 0.008726646259971648,
    required: ArrayLike | None = None,
    constant: ArrayLike | None = None,
    candidate: ArrayLike | None = None,
    min_spacing: float = 0.0,
    offsets: ArrayLike | None = None,
    threads: int = 0,
) -> FitResult:
    """The fewest Bezier keys reproducing a densely sampled orientation curve (M,), (M, C)
    within `tolerance` radians at every time (default math.radians(0.5), the add-on's 0.5
    degree): FitResult(times (N,), values (N, C), constant (N,), handle_left (N, C, 2),
    handle_right (N, C, 2), max_error, offsets (O+1,)). Handles are (time, value) at a third of
    each segment (Blender's BEZIER keys with FREE handles). required/constant/candidate:
    (M,) boolean or integer flags (default: first and last / none / integer times). Keys other
    than required ones are at least `min_spacing` apart, and inserted samples never closer
    (Blender merges keys closer than 0.01 frame when an F-curve is updated).

    The reference between two consecutive samples is the shortest slerp of their orientations.
    max_error is an upper bound, over every time in the range (not only the samples), of the
    rotation angle between that reference and the curves as Blender stores them (keys and
    handles rounded to float32; Blender's float32 arithmetic is outside it: ~1e-5 degrees in
    the values, and float32's time spacing at the frame times the angular speed):
    finite, at most pi, within the tolerance unless a sample interval cannot be fitted even at
    1/16384 frame (a path through gimbal lock). Samples are made continuous first (key values
    may be equivalent rows of the input: another Euler branch, whole turns, a quaternion's
    sign), and midpoints may be inserted and keyed where an interval is too fast to fit.

    Limit: times and values at most float32's 3.4e38 in magnitude (what Blender can store);
    ValueError names the argument and the first index beyond it.

    Many curves in one call: offsets (O+1,) as bake_rotation takes it, over the M samples of
    times, values, required, constant and candidate; all curves share tolerance and
    min_spacing. Curve j's keys are rows result.offsets[j]:offsets[j+1], exactly its one-curve
    fit, and max_error is (O,).

    threads: the threads the curves run on (offsets= only); 0: the environment's
    ORIENTKIT_THREADS, else the machine's hardware threads, at most one per 2048 samples and
    per curve. Each curve is fitted alone and the results concatenated in order, so the result
    is the same, bit for bit, for every count.
    """

def slerp_keys(
    key_times: ArrayLike,
    key_quats: ArrayLike,
    slerp: ArrayLike | None = None,
    keep_sign: ArrayLike | None = None,
    tolerance: float = 0.008726646259971648,
    min_spacing: float = 0.0,
    offsets: ArrayLike | None = None,
) -> SlerpKeysResult:
    """Bezier keys whose per-channel curves play slerp between (K,) strictly increasing times
    and (K, 4) [w, x, y, z] keys of any non-zero length (their values are kept, up to sign).

    Keys are sign-aligned in order (each key into the hemisphere of the one before; `flipped`),
    except across segments flagged in keep_sign (K,), which keep their keys' relative sign (a
    linear segment played as keyed). Segments flagged in slerp (K,; default: all; the last flag
    is unused) get handles at a third of the segment in time with the slerp end slopes
    d0 = theta/sin(theta) (u1 - cos(theta) u0) and d1 = theta/sin(theta) (cos(theta) u1 - u0)
    (u the unit keys, cos(theta) = u0.u1; keys of other lengths add the change of length):
    each channel is the cubic Hermite curve, which stays in span(u0, u1), so normalized it is
    exactly on slerp's great circle and only its speed deviates (0.010 degrees at 90 degrees
    between keys, 0.30 at 179). The curve's first left and last right handles mirror their
    keys' other handles. free_left/free_right say which handles to write as FREE handles.

    tolerance > 0 (radians; default math.radians(0.5), the add-on's 0.5 degree; 0 adds no
    key): a slerp segment whose error exceeds it is cut into the fewest
    equal-time pieces within it by inserted keys (source -1; times and values rounded to
    float32, at least min_spacing apart). segment_error (K - 1,) is each input segment's error.
    ValueError (InputError) names the argument and first index: non-finite or zero
    quaternions, times not strictly increasing, no key, flags of another shape.

    Many owners in one call: offsets (O+1,) as fit_keys takes it, over the K rows of key_times,
    key_quats, slerp and keep_sign; all owners share tolerance and min_spacing. Owner j's keys
    are rows result.offsets[j]:offsets[j+1] (source counted in its own keys), exactly its
    one-owner call; an owner's error names its row over all owners and the owner.
    """
