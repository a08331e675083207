"""Key I/O: read and write the rotation keys of objects and pose bones (their F-curves are found
by `fcurves`), and the planned keys every job writes.

No mathematics here (the native module does that): this module only moves key values between
Blender's F-curves and numpy arrays, in bulk (`foreach_get`/`foreach_set`, never per-key
`keyframe_insert`).

Keys are written with Blender's default handles (AUTO_CLAMPED, what `keyframe_points.add` gives
and `fcurve.update()` recalculates): handle types are not set through `foreach_set` because
Blender 3.4 silently ignores `foreach_set("handle_left_type", ...)` (and `foreach_get` returns
garbage), while `interpolation` works in both.
"""

from dataclasses import dataclass
from itertools import accumulate

import bpy
import numpy as np

from . import fcurves

# Keyframe.interpolation identifiers -> the integers foreach_get/foreach_set use, read from RNA
# (CONSTANT 0, LINEAR 1, BEZIER 2 in both 3.4 and 5.0).
INTERPOLATION = {
    item.identifier: item.value
    for item in bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
}

# Which integers are interpolation codes (a lookup table for checking code arrays).
_VALID_CODE = np.zeros(max(INTERPOLATION.values()) + 1, dtype=bool)
_VALID_CODE[list(INTERPOLATION.values())] = True
_ALL_VALID = bool(_VALID_CODE.all())

# The dtype of every interpolation buffer read or written: Blender stores a key's interpolation
# in one byte, and Blender 3.4 copies a buffer of that type as it is (foreach_set of 1000 keys:
# 5.5 us against 87 us for int32, foreach_get 6.3 against 67 us), where 4.2 and later convert
# any buffer key by key. The codes fit (0 to 12 in 3.4 and 5.x).
INTERPOLATION_DTYPE = np.int8

# Keys closer than this (frames) are merged into one when Blender updates an F-curve
# (BEZT_BINARYSEARCH_THRESH): planned keys keep at least this far apart.
KEY_MERGE_FRAMES = 0.01


@dataclass(frozen=True)
class Keys:
    """All keys of one F-curve, in key order (increasing frames after `fcurve.update()`).

    frames, values: float64 arrays (n,), exactly the stored float32 numbers. interpolation: int
    array (n,) of `INTERPOLATION` values; key i's interpolation applies from key i to key i+1.
    """

    frames: np.ndarray
    values: np.ndarray
    interpolation: np.ndarray


def read_keys(fcurve):
    """Every key of `fcurve` as Keys: one float32 foreach_get per attribute, widened exactly
    (frames and values: one contiguous float64 copy each of a column of the pairs read)."""
    points = fcurve.keyframe_points
    n = len(points)
    co = np.empty(2 * n, dtype=np.float32)
    points.foreach_get("co", co)
    interpolation = np.empty(n, dtype=INTERPOLATION_DTYPE)
    points.foreach_get("interpolation", interpolation)
    return _keys(co[0::2].astype(np.float64), co[1::2].astype(np.float64), interpolation)


_new = object.__new__


def _keys(frames, values, interpolation):
    """Keys(frames, values, interpolation), its frozen fields set without its __init__ (one
    object.__setattr__ per field: a cost per F-curve); the same instance Keys(...) makes."""
    read = _new(Keys)
    fields = read.__dict__
    fields["frames"] = frames
    fields["values"] = values
    fields["interpolation"] = interpolation
    return read


# read_many's buffers hold about this many keys each (an F-curve with more has its own): the
# keys a bake lets go of owner by owner stay that close to one owner's.
READ_CHUNK_KEYS = 4096


def read_many(fcurves):
    """read_keys of each F-curve (None stays None): consecutive F-curves of up to
    READ_CHUNK_KEYS keys together read into one float32 buffer of co and one interpolation
    buffer, widened in one contiguous float64 copy each of frames and values, whose slices are
    their Keys' arrays (read_keys' numbers, no buffers per F-curve)."""
    points = [None if fcurve is None else fcurve.keyframe_points for fcurve in fcurves]
    counts = [0 if p is None else len(p) for p in points]
    reads = []
    first = 0
    while first < len(points):
        last, total = first + 1, counts[first]
        while last < len(points) and total + counts[last] <= READ_CHUNK_KEYS:
            total += counts[last]
            last += 1
        reads += _read_chunk(points[first:last], counts[first:last], total)
        first = last
    return reads


def _read_chunk(points, counts, total):
    co = np.empty(2 * total, dtype=np.float32)
    interpolation = np.empty(total, dtype=INTERPOLATION_DTYPE)
    ends = list(accumulate(counts))
    start = 0
    for p, end in zip(points, ends, strict=True):
        if p is not None:
            p.foreach_get("co", co[2 * start : 2 * end])
            p.foreach_get("interpolation", interpolation[start:end])
        start = end
    frames = co[0::2].astype(np.float64)
    values = co[1::2].astype(np.float64)
    reads = []
    start = 0
    for p, end in zip(points, ends, strict=True):
        rows = slice(start, end)
        reads.append(None if p is None else _keys(frames[rows], values[rows], interpolation[rows]))
        start = end
    return reads


@dataclass(frozen=True)
class CurveKeys:
    """All keys of one F-curve as Blender stores them, for the native sampler
    (orientkit_native.evaluate_keyed_curves): co, handle_left, handle_right float32 (n, 2) of
    (frame, value), interpolation INTERPOLATION_DTYPE (n,). native: the sampler gives what
    fcurve.evaluate gives (no modifiers, constant extrapolation, CONSTANT, LINEAR or BEZIER keys
    only); other curves are evaluated by Blender (sampling.read_curve reads them)."""

    co: np.ndarray
    handle_left: np.ndarray
    handle_right: np.ndarray
    interpolation: np.ndarray
    native: bool

    def keys(self):
        """The same keys as read_keys gives them (float64 frames and values)."""
        co = self.co.astype(np.float64)
        return Keys(co[:, 0], co[:, 1], self.interpolation)


def read_handles(fcurve):
    """(left, right) handle positions of every key, (n, 2) float64 arrays of (frame, value)."""
    points = fcurve.keyframe_points
    n = len(points)
    left = np.empty(2 * n, dtype=np.float64)
    right = np.empty(2 * n, dtype=np.float64)
    points.foreach_get("handle_left", left)
    points.foreach_get("handle_right", right)
    return left.reshape(n, 2), right.reshape(n, 2)


def key_frames(curves):
    """Sorted union (float64 array) of the frames keyed on the given F-curves (None skipped)."""
    frames = [read_keys(fcurve).frames for fcurve in curves if fcurve is not None]
    return np.unique(np.concatenate(frames)) if frames else np.empty(0)


def write_keys(
    fcurve, frames=None, values=None, interpolation="LINEAR", handles=None, buffers=None
):
    """Replace every key of `fcurve` with keys at `frames` holding `values`.

    buffers: instead of frames, values, interpolation and handles, a (co, interpolation) pair
    or (co, interpolation, handle_left, handle_right) tuple made and checked beforehand by
    `key_buffers` or `channel_buffers` (a bake makes them while it plans, so that writing is
    Blender's work only).

    handles: None (Blender's default AUTO_CLAMPED handles, recalculated), or a pair
    (left, right) of (n, 2) arrays of (frame, value): the handles are then written as given with
    FREE handle types, so Blender never recalculates them.

    frames, values: array-likes of shape (n,), n >= 1; frames strictly increasing and finite,
    values finite. Both are stored as float32 (Blender's key storage). interpolation: one
    `Keyframe.interpolation` identifier for all keys ('LINEAR', 'CONSTANT', 'BEZIER', ...), or a
    sequence of n identifiers or `INTERPOLATION` integers, one per key.

    One `keyframe_points.add(n)`, one `foreach_set("co", ...)` and one
    `foreach_set("interpolation", ...)`, then `fcurve.update()` (which recalculates the default
    AUTO_CLAMPED handles). Raises ValueError, leaving the F-curve untouched, on bad input; the
    caller checks `fcurve.lock` (see `skip_reason`).
    """
    if buffers is not None:
        _write_buffers(fcurve, *buffers)
        return
    label = f"{fcurve.data_path}[{fcurve.array_index}]"
    _write_buffers(fcurve, *_key_buffers(frames, values, interpolation, label, handles))


def write_channels(channels, frames, values, interpolation="LINEAR"):
    """Write all rotation channels of an owner: `values` is (n, channels.count), one column per
    array index; frames and interpolation as in `write_keys`. Missing F-curves are created.
    Everything is validated before the first write (ValueError). Returns the F-curves."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] != channels.count:
        raise ValueError(
            f"{channels.data_path}: values must have shape (n, {channels.count}), "
            f"got {values.shape}"
        )
    buffers = [
        _key_buffers(frames, column, interpolation, f"{channels.data_path}[{i}]")
        for i, column in enumerate(values.T)
    ]
    curves = fcurves.ensure_fcurves(channels)
    for fcurve, (co, modes) in zip(curves, buffers, strict=True):
        _write_buffers(fcurve, co, modes)
    return curves


def key_buffers(frames, values, interpolation="LINEAR", label="keys"):
    """The checked foreach_set buffers of keys, for `write_keys(fcurve, buffers=...)`: float32
    (n*2,) "co" and INTERPOLATION_DTYPE (n,) "interpolation". Arguments and errors as in
    `write_keys` (no handles); `label` names the keys in error messages."""
    return _key_buffers(frames, values, interpolation, label)


def channel_buffers(frames, values, interpolation="LINEAR", label="keys", handles=None):
    """`key_buffers` of every channel of an owner at once, for keys at the same frames:
    values (n, C) -> C tuples (co, interpolation), frames and interpolation checked once. The C
    "co" buffers are rows of one float32 (C, n*2) block; the interpolation buffer is shared.

    handles: None, or (left, right), each (n, C, 2) of (frame, value): each tuple then also
    holds the channel's float32 "handle_left" and "handle_right" buffers, written with FREE
    handle types (as `write_keys` does with handles)."""
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = len(frames) if frames.ndim == 1 else 0
    if n == 0 or values.ndim != 2 or len(values) != n:
        raise ValueError(
            f"{label}: frames (n,) and values (n, C) with n >= 1 needed, "
            f"got {frames.shape} and {values.shape}"
        )
    problem = _keys_problem(frames, values)
    if problem is not None:
        raise ValueError(f"{label}: {problem}")
    modes = _interpolation_codes(interpolation, n, label)
    co = _co_rows(frames, values)
    if handles is None:
        return [(row.ravel(), modes) for row in co]
    shape = (n, values.shape[1], 2)
    left, right = (np.asarray(h, dtype=np.float32) for h in handles)
    if left.shape != shape or right.shape != shape:
        raise ValueError(
            f"{label}: handles must be two {shape} arrays, got {left.shape} and {right.shape}"
        )
    if not (np.isfinite(left).all() and np.isfinite(right).all()):
        raise ValueError(f"{label}: handles must be finite")
    # Per channel one contiguous (n*2,) buffer of each side.
    left, right = (np.ascontiguousarray(h.transpose(1, 0, 2)) for h in (left, right))
    return [
        (row.ravel(), modes, hl.ravel(), hr.ravel())
        for row, hl, hr in zip(co, left, right, strict=True)
    ]


def owner_buffers(frames, values, modes, offsets, columns=None, handles=None):
    """`channel_buffers` of many owners' keys at once: owner j's keys are rows
    offsets[j]:offsets[j+1] of frames (N,), values (N, C) and the interpolation codes `modes`
    (N,), valid INTERPOLATION values of any integer dtype. Per owner its C (co, interpolation)
    tuples, the same numbers `channel_buffers` makes of that owner alone (float32, and
    INTERPOLATION_DTYPE), its checks done on all owners at once; None where a check fails, so
    that each owner's own `channel_buffers` raises its error.
    columns: value column k is channel columns[k] (None: channel k), without a copy of values.
    handles: None, or (left, right), each (N, C, 2) of (frame, value) by channel: the tuples
    then also hold the channel's "handle_left" and "handle_right" buffers."""
    if _keys_problem(frames, values, offsets) is not None:
        return None
    modes = np.asarray(modes, dtype=INTERPOLATION_DTYPE)
    # Per channel one contiguous float32 (N * 2,) row of (frame, value) pairs, and of each side
    # of the handles (both sides in one block: one check of all handles), as channel_buffers
    # makes: each owner's buffers are slices of those rows.
    co = _co_rows(frames, values, columns).reshape(values.shape[1], -1)
    sides = ()
    if handles:
        block = np.empty((len(handles), len(co), len(frames), 2), dtype=np.float32)
        for side, h in zip(block, handles, strict=True):
            side[...] = np.asarray(h).transpose(1, 0, 2)
        if not np.isfinite(block).all():
            return None
        sides = [side.reshape(len(co), -1) for side in block]
    bounds = np.asarray(offsets).tolist()
    channels = list(zip(co, *sides, strict=True))  # per channel: its co row, each side's row
    owners = []
    for start, end in zip(bounds[:-1], bounds[1:], strict=True):
        owner_modes = modes[start:end]
        pairs = slice(2 * start, 2 * end)
        if sides:
            owners.append(
                [(c[pairs], owner_modes, left[pairs], right[pairs]) for c, left, right in channels]
            )
        else:
            owners.append([(c[pairs], owner_modes) for (c,) in channels])
    return owners


def _keys_problem(frames, values, offsets=None):
    """What is wrong with keys (float64 frames (n,), values (n, C)), or None; with offsets,
    owner j's frames (rows offsets[j]:offsets[j+1]) increase, whatever the next owner's are."""
    if not (np.isfinite(frames).all() and np.isfinite(values).all()):
        return "frames and values must be finite"
    increasing = frames[1:] > frames[:-1]
    if offsets is not None and len(offsets) > 2:
        increasing[offsets[1:-1] - 1] = True  # the steps from one owner to the next
    if not increasing.all():
        return "frames must strictly increase"
    return None


def _co_rows(frames, values, columns=None):
    """Per channel the float32 (n, 2) (frame, value) pairs of foreach_set("co"): (C, n, 2).
    columns: value column k is channel columns[k] (None: channel k)."""
    co = np.empty((values.shape[1], len(frames), 2), dtype=np.float32)
    co[:, :, 0] = frames
    if columns is None:
        co[:, :, 1] = values.T
    else:
        for k, channel in enumerate(columns):
            co[channel, :, 1] = values[:, k]
    return co


def _key_buffers(frames, values, interpolation, label, handles=None):
    """Validate keys; return the float32 (n*2,) "co" and INTERPOLATION_DTYPE (n,)
    "interpolation" buffers, and with handles ((n, 2) each) the "handle_left" and "handle_right"
    ones."""
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = len(frames) if frames.ndim == 1 else 0
    if n == 0 or values.shape != frames.shape:
        raise ValueError(
            f"{label}: frames and values must have the same shape (n,) with n >= 1, "
            f"got {frames.shape} and {values.shape}"
        )
    if handles is not None:  # one channel: (n, 1, 2) each, as channel_buffers takes them
        handles = tuple(np.asarray(h, dtype=np.float64).reshape(-1, 1, 2) for h in handles)
    return channel_buffers(frames, values[:, None], interpolation, label, handles)[0]


def _interpolation_codes(interpolation, n, label):
    """The INTERPOLATION_DTYPE (n,) "interpolation" buffer of one identifier, or of n
    identifiers or integers (an integer array is checked in one pass, without a Python loop over
    the keys)."""
    if isinstance(interpolation, str):
        if interpolation not in INTERPOLATION:
            raise ValueError(f"{label}: unknown interpolation {interpolation!r}")
        return np.full(n, INTERPOLATION[interpolation], dtype=INTERPOLATION_DTYPE)
    if len(interpolation) != n:
        raise ValueError(f"{label}: interpolation needs {n} entries, got {len(interpolation)}")
    codes = np.asarray(interpolation)
    if codes.dtype.kind in "iu":
        # The codes are 0..12 in 3.4 and 5.0: a range check is enough there.
        ok = codes.min() >= 0 and codes.max() < len(_VALID_CODE)
        ok = ok and (_ALL_VALID or _VALID_CODE[codes].all())
        if not ok:
            inside = (codes >= 0) & (codes < len(_VALID_CODE))
            bad = np.flatnonzero(~inside | ~_VALID_CODE[np.where(inside, codes, 0)])[0]
            raise ValueError(f"{label}: unknown interpolation {interpolation[bad]!r}")
        return codes.astype(INTERPOLATION_DTYPE, copy=False)
    valid = set(INTERPOLATION.values())
    modes = []
    for mode in interpolation:
        value = INTERPOLATION.get(mode) if isinstance(mode, str) else int(mode)
        if value not in valid:
            raise ValueError(f"{label}: unknown interpolation {mode!r}")
        modes.append(value)
    return np.asarray(modes, dtype=INTERPOLATION_DTYPE)


def _write_buffers(fcurve, co, modes, left=None, right=None):
    """modes: valid INTERPOLATION codes (checked by their maker), written as
    INTERPOLATION_DTYPE."""
    points = fcurve.keyframe_points
    points.clear()
    points.add(len(modes))
    points.foreach_set("co", co)
    points.foreach_set("interpolation", np.asarray(modes, dtype=INTERPOLATION_DTYPE))
    if left is not None:
        _set_free_handles(points)
        points.foreach_set("handle_left", left)
        points.foreach_set("handle_right", right)
    fcurve.update()


_HANDLE_FREE = bpy.types.Keyframe.bl_rna.properties["handle_left_type"].enum_items["FREE"].value


# How foreach_set sets handle types, found by the first _set_free_handles call on keys (None
# before): the dtype of the buffer it takes, uint8 first (Blender's own storage of a handle type,
# copied as it is where Blender allows it, about nine times faster than the per-key conversion
# an int32 buffer goes through in 5.x), or False where foreach_set on handle types is silently
# ignored (3.4).
_HANDLE_TYPE_DTYPE = None
# FREE handle types, grown as needed: a call writes a view of its first n.
_FREE_TYPES = {}


def _foreach_free(points, dtype):
    n = len(points)
    free = _FREE_TYPES.get(dtype)
    if free is None or len(free) < n:
        free = _FREE_TYPES[dtype] = np.full(max(n, 64), _HANDLE_FREE, dtype=dtype)
    points.foreach_set("handle_left_type", free[:n])
    points.foreach_set("handle_right_type", free[:n])


def _set_free_handles(points):
    """FREE handle types on every key (of keys just added: none FREE yet): one foreach_set each
    where Blender honours it (5.0); Blender 3.4 silently ignores foreach_set on handle types, so
    there it is set key by key. The first call with keys tries foreach_set with each buffer type
    in turn (_HANDLE_TYPE_DTYPE) and reads one key's types back; later calls take the way it
    found."""
    global _HANDLE_TYPE_DTYPE
    if not len(points):
        return
    if _HANDLE_TYPE_DTYPE is None:
        for dtype in (np.uint8, np.int32):
            try:
                _foreach_free(points, dtype)
            except (TypeError, ValueError, RuntimeError):
                continue  # a buffer type this Blender refuses: the next one
            point = points[0]
            if point.handle_left_type == "FREE" and point.handle_right_type == "FREE":
                _HANDLE_TYPE_DTYPE = dtype
                return
        _HANDLE_TYPE_DTYPE = False
    elif _HANDLE_TYPE_DTYPE is not False:
        _foreach_free(points, _HANDLE_TYPE_DTYPE)
        return
    for point in points:
        point.handle_left_type = "FREE"
        point.handle_right_type = "FREE"


def evaluate_channels(channels, frames):
    """What Blender's F-curves give for the owner's rotation at `frames`: (S, count) float64.

    A channel without an F-curve holds the owner's current property value. Drivers, NLA and
    constraints are not applied (this reads the action only).
    """
    frames = np.asarray(frames, dtype=np.float64).ravel()
    current = np.asarray(getattr(channels.owner, channels.prop), dtype=np.float64)
    result = np.empty((len(frames), channels.count))
    for i, fcurve in enumerate(fcurves.find_fcurves(channels)):
        if fcurve is None:
            result[:, i] = current[i]
        else:
            result[:, i] = [fcurve.evaluate(frame) for frame in frames]
    return result


@dataclass
class Plan:
    """One owner's computed keys, ready to write."""

    owner: object
    channels: fcurves.RotationChannels
    frames: list  # per channel: (n,) frames
    values: list  # per channel: (n,) values
    interpolation: list  # per channel: (n,) identifiers or ints
    handles: list = None  # per channel: (left (n, 2), right (n, 2)) or None (automatic)
    buffers: list = None  # per channel: key_buffers or channel_buffers (then frames... are unused)


def write_plan(plan, curves):
    """Write one owner's planned keys into its F-curves `curves` (one per channel, see
    fcurves.ensure_fcurves); returns how many keys were written."""
    written = 0
    if plan.buffers is not None:
        for curve, buffers in zip(curves, plan.buffers, strict=True):
            write_keys(curve, buffers=buffers)
            written += len(buffers[1])
        return written
    handles = plan.handles or [None] * len(curves)
    for curve, f, v, m, h in zip(
        curves, plan.frames, plan.values, plan.interpolation, handles, strict=True
    ):
        write_keys(curve, f, v, m, h)
        written += len(f)
    return written


def write_plans(plans, summary, progress=None, first_of_id=None):
    """Write planned keys, counting them and the owners in `summary` (with the names of the
    actions written into). first_of_id(id_): called once for each ID of the plans, for all of
    them before any key is written (a bake makes the IDs' new actions there: Blender copies an
    action made between writes of keys at 2 to 3 times the cost of one made beside the others);
    it may return (the ID's action, the container of its F-curves: what
    fcurves.fcurve_container(id_, create=True) returns then), which are then not looked up
    again. progress(n) is called after each owner written."""
    # By ID (Blender's structs hash and compare by the data they wrap): first_of_id's result.
    made_for = {}
    if first_of_id is not None:
        for plan in plans:
            id_ = plan.channels.id
            if id_ not in made_for:
                made_for[id_] = first_of_id(id_)
    actions = set(summary.actions)
    # The F-curve container of the ID of the plans just written: consecutive plans of one ID
    # (the pose bones of an armature) find it once.
    last = container = None
    for n, plan in enumerate(plans):
        id_ = plan.channels.id
        made = made_for.pop(id_, None) if made_for else None
        if made is not None and made[1] is not None:
            action, container = made
            last = id_
        elif id_ != last:
            action = fcurves.assigned_action(id_)
            container = fcurves.fcurve_container(id_, create=True)
            last = id_ if action is not None else None
        else:
            action = None
        if action is not None and (name := action.name) not in actions:
            actions.add(name)
            summary.actions.append(name)
        curves = fcurves.ensure_fcurves(plan.channels, container)
        summary.keys_written += write_plan(plan, curves)
        summary.mark_done(plan.owner)
        if progress is not None:
            progress(n + 1)
    return summary


def has_rotation_keys(owner):
    """True if the owner has at least one F-curve of its current rotation property."""
    return any(c is not None for c in fcurves.find_fcurves(fcurves.rotation_channels(owner)))


def armature_owners(owners, summary, keep_unanimated=False):
    """`owners` with each armature object that has no object-level rotation keys replaced by
    its pose bones that have rotation keys (a note in the summary says so): what a bake of an
    imported capture in Object Mode means. An armature with neither is skipped with a reason,
    or with `keep_unanimated` kept as it is. Other owners stay; no owner appears twice."""
    chosen, seen = [], set()

    def add(owner):
        # Blender's structs hash and compare by the data they wrap: one key per owner.
        if owner not in seen:
            seen.add(owner)
            chosen.append(owner)

    for owner in owners:
        is_rig = isinstance(owner, fcurves.OBJECT) and owner.type == "ARMATURE"
        if not is_rig or owner.pose is None or has_rotation_keys(owner):
            add(owner)
            continue
        bones = [bone for bone in owner.pose.bones if has_rotation_keys(bone)]
        if bones:
            summary.notes.append(
                f"{owner.name}: no object rotation keys, so its {len(bones)} pose bones with "
                "rotation keys instead"
            )
            for bone in bones:
                add(bone)
        elif keep_unanimated:
            add(owner)
        else:
            summary.skipped.append(f"{owner.name}: no rotation keys; select bones in Pose Mode")
    return chosen
