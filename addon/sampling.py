"""What the jobs that resample keys (bake, convert, clean) share: an owner's keys read once on
the union of their frames, Blender's channel values in the native module's layout, the sample
times kept clear of the keys, and the fit of the fewest BEZIER keys.
"""

from dataclasses import dataclass

import numpy as np

from . import fcurves, keys
from .native import orientkit_native

SUBFRAMES = 4  # check times per frame of a bake or conversion with a tolerance
# The shortest interval refine_samples halves the check times down to (frames; exact in float32
# below frame 4096).
MIN_SOURCE_INTERVAL = 1.0 / 4096


def sign_flips(quats):
    """How many consecutive quaternions (rows of an (n, 4) array) have a negative dot product:
    the pairs Blender's per-channel curves play the long way round, and quat_make_continuous
    fixes."""
    quats = np.asarray(quats, dtype=np.float64)
    return int(np.count_nonzero(np.einsum("ij,ij->i", quats[:-1], quats[1:]) < 0.0))


def dense_keys(frames):
    """True for keys (sorted union key frames) at least one per frame on average over their
    range, (n - 1) >= last - first: motion capture (also 30 fps data in a 24 fps scene), not an
    animator's blocking."""
    return len(frames) - 1 >= frames[-1] - frames[0]


def required_keys(union, original_keys):
    """The union key frames a bake with a tolerance keeps as keys, for `original_keys` (see
    bake.ORIGINAL_KEYS): every key frame (KEEP), or only the first and last key frames and both
    ends of every stepped segment (RELEASE). The bake range's ends are added by the caller."""
    frames = union.frames
    if original_keys == "AUTO":
        original_keys = "RELEASE" if dense_keys(frames) else "KEEP"
    if original_keys == "KEEP":
        return frames
    stepped = np.flatnonzero(union.stepped)
    return np.unique(np.concatenate([frames[[0, -1]], frames[stepped], frames[stepped + 1]]))


def removed_keys(union, times, start, end):
    """Original keys (of every F-curve read) at frames where the written channels hold no key:
    the union key frames inside [start, end] that are not among the written `times` (the keys
    outside the range are kept), each counted once per F-curve keying it."""
    frames = union.frames
    kept = at_times(frames, times) | (frames < start) | (frames > end)
    return int(union.keyed[~kept].sum())


def owners_removed_keys(frames, keyed, key_offsets, times, offsets, start, end):
    """removed_keys of many owners at once: owner j's union key frames are rows
    key_offsets[j]:key_offsets[j+1] of `frames` with `keyed` F-curves keying each, its written
    times (sorted) rows offsets[j]:offsets[j+1] of `times`, its range start[j], end[j].
    Returns the (O,) int64 counts."""
    owner_of = owner_rows(key_offsets)
    inside = (frames >= start[owner_of]) & (frames <= end[owner_of])
    at = owners_searchsorted(times, offsets, frames, key_offsets) + offsets[:-1][owner_of]
    written = at < offsets[1:][owner_of]
    written[written] = times[at[written]] == frames[written]
    removed = row_offsets(np.where(inside & ~written, keyed, 0))
    return np.diff(removed[key_offsets])


# Up to this many owners owners_searchsorted searches each owner's rows on its own: a search
# costs less than the one pass's fixed cost (its moved copy of the rows and its checks) there.
_SEARCH_OWNERS = 32


def owners_searchsorted(sorted_rows, offsets, wanted, wanted_offsets):
    """np.searchsorted (side left) of many owners at once: owner j's `wanted` rows
    wanted_offsets[j]:wanted_offsets[j+1] searched in its sorted rows offsets[j]:offsets[j+1]
    of `sorted_rows`; returns each wanted row's index within its owner's rows (int64).

    Beyond _SEARCH_OWNERS owners one search over all owners, each owner's rows moved past the
    previous owner's by a multiple of the span of all rows; the rounding of that move can only
    merge rows equal to within an ulp of the moved values, and every index it could make wrong
    is checked against the rows themselves: an owner with one searched again on its own."""
    owners = len(offsets) - 1
    if owners == 1 or not len(wanted):
        return np.searchsorted(sorted_rows, wanted).astype(np.int64)
    if owners <= _SEARCH_OWNERS:
        at = np.empty(len(wanted), dtype=np.int64)
        rows, wanted_rows = offsets.tolist(), wanted_offsets.tolist()
        for j in range(owners):
            start, end = wanted_rows[j], wanted_rows[j + 1]
            if start < end:
                at[start:end] = np.searchsorted(
                    sorted_rows[rows[j] : rows[j + 1]], wanted[start:end]
                )
        return at
    counts = np.diff(offsets)
    owner_of = owner_rows(wanted_offsets)
    first = offsets[:-1][owner_of]
    count = counts[owner_of]
    low, high = wanted.min(), wanted.max()
    if len(sorted_rows):  # sorted: each owner's least and greatest rows are its first and last
        some = counts > 0
        low = min(low, sorted_rows[offsets[:-1][some]].min())
        high = max(high, sorted_rows[offsets[1:][some] - 1].max())
    shift = np.arange(owners) * (high - low + 1.0) - low
    at = np.searchsorted(sorted_rows + shift[owner_rows(offsets)], wanted + shift[owner_of])
    # The index is right where the row before it is below the wanted time and the row at it is
    # not, both the owner's own.
    last = max(len(sorted_rows) - 1, 0)
    local = at - first
    right = (local >= 0) & (local <= count)
    if len(sorted_rows):
        right &= (local == 0) | (sorted_rows[np.minimum(np.maximum(at - 1, 0), last)] < wanted)
        right &= (local == count) | (wanted <= sorted_rows[np.minimum(at, last)])
    if not right.all():  # rows the move merged (or not finite): those owners on their own
        for j in np.unique(owner_of[~right]).tolist():
            rows = slice(wanted_offsets[j], wanted_offsets[j + 1])
            local[rows] = np.searchsorted(sorted_rows[offsets[j] : offsets[j + 1]], wanted[rows])
    return local.astype(np.int64, copy=False)


def representation(mode):
    """The native representation and axis order of a Blender rotation_mode, and the columns
    that take Blender's by-axis Euler storage (x, y, z) to the order's sequence."""
    if mode == "QUATERNION":
        return "quaternion", "xyz", None
    if mode == "AXIS_ANGLE":
        return "axis_angle", "xyz", None
    order = mode.lower()
    return "fixed", order, ["xyz".index(axis) for axis in order]


def to_native(mode, values):
    """Blender channel values (n, C) of `mode` to the native representation's layout."""
    columns = representation(mode)[2]
    return values if columns is None else values[:, columns]


def from_native(mode, values):
    """The inverse of `to_native`."""
    columns = representation(mode)[2]
    if columns is None:
        return values
    out = np.empty_like(values)
    out[:, columns] = values
    return out


def readable(owner, summary, states=None):
    """(the owner's rotation channels, its F-curves, per F-curve whether it has modifiers: only
    Cycles ones), or None (and a skip reason) when the owner cannot be read or written.
    states: a dict of fcurves.IdState by ID (Blender's structs hash and compare by the data
    they wrap), filled as IDs are read, shared by the owners of one plan (which reads every
    owner before writing any)."""
    channels = fcurves.rotation_channels(owner)
    id_ = channels.id
    if states is None:
        state = fcurves.IdState(id_)
    else:
        state = states.get(id_)
        if state is None:
            state = states[id_] = fcurves.IdState(id_)
    curves = fcurves.find_fcurves(channels, state.collection)
    reason = fcurves.skip_reason(channels, curves, state)
    if reason is not None:
        summary.skipped.append(reason)
        return None
    if all(curve is None for curve in curves):
        summary.skipped.append(f"{fcurves.owner_label(owner)}: no rotation keys")
        return None
    # Blender evaluates keys through their modifiers. Cycles only repeats the keyed range, which
    # the bake rewrites, so it stays; any other modifier (Noise, Generator, ...) would be baked
    # into the keys and then applied again.
    stacks = [() if curve is None else curve.modifiers for curve in curves]
    modified = [bool(len(stack)) for stack in stacks]
    modifiers = ()
    if True in modified:
        modifiers = sorted({m.type for stack in stacks for m in stack} - {"CYCLES"})
    if modifiers:
        summary.skipped.append(
            f"{fcurves.owner_label(owner)}: {channels.prop} has F-curve modifiers "
            f"({', '.join(modifiers)}) that a bake would apply twice; apply or remove them first"
        )
        return None
    return channels, curves, modified


# The interpolation codes the native sampler evaluates as Blender does (its 0, 1, 2).
_NATIVE_CODES = tuple(keys.INTERPOLATION[name] for name in ("CONSTANT", "LINEAR", "BEZIER"))
_NATIVE_SAMPLER = _NATIVE_CODES == (0, 1, 2)


def read_curve(fcurve):
    """keys.CurveKeys of `fcurve`: four foreach_get calls, float32 as Blender stores the keys
    (the handles of every F-curve: a BEZIER check per F-curve costs about what it would save)."""
    points = fcurve.keyframe_points
    n = len(points)
    co = np.empty((n, 2), dtype=np.float32)
    left = np.empty((n, 2), dtype=np.float32)
    right = np.empty((n, 2), dtype=np.float32)
    interpolation = np.empty(n, dtype=keys.INTERPOLATION_DTYPE)
    points.foreach_get("co", co.ravel())
    points.foreach_get("handle_left", left.ravel())
    points.foreach_get("handle_right", right.ravel())
    points.foreach_get("interpolation", interpolation)
    native = (
        _NATIVE_SAMPLER
        and n > 0
        and fcurve.extrapolation == "CONSTANT"
        and not len(fcurve.modifiers)
        and bool(((interpolation >= 0) & (interpolation <= 2)).all())
    )
    return keys.CurveKeys(co, left, right, interpolation, native)


def sample_curves(owners_curves, owners_frames):
    """What Blender's F-curves give at each owner's frames, for many owners at once: owner j's
    channels (`owners_curves[j]`, per channel a triple (FCurve-or-None, its keys.CurveKeys, the
    value a channel without an F-curve holds)) at `owners_frames[j]`; returns per owner an
    (S_j, C) float64 array. The curves CurveKeys.native marks are sampled in one native call
    (orientkit_native.evaluate_keyed_curves: Blender's own evaluation, to float32 rounding), the
    others by fcurve.evaluate, one call per frame."""
    results = [
        np.empty((len(f), len(c))) for c, f in zip(owners_curves, owners_frames, strict=True)
    ]
    native = []  # (owner, channel, CurveKeys)
    for j, (channels, frames) in enumerate(zip(owners_curves, owners_frames, strict=True)):
        for i, (fcurve, read, held) in enumerate(channels):
            if fcurve is None:
                results[j][:, i] = held
            elif read.native:
                native.append((j, i, read))
            else:
                results[j][:, i] = [fcurve.evaluate(frame) for frame in frames]
    if not native:
        return results
    reads = [read for _, _, read in native]
    offsets = row_offsets([len(owners_frames[j]) for j, _, _ in native])
    values = orientkit_native.evaluate_keyed_curves(
        *_packed(reads),
        np.concatenate([owners_frames[j] for j, _, _ in native]),
        offsets,
    )
    for (j, i, _), start, end in zip(native, offsets[:-1], offsets[1:], strict=True):
        results[j][:, i] = values[start:end]
    return results


def _packed(reads):
    """CurveKeys `reads` as the native keyed-curve calls take them: co, handle_left,
    handle_right, interpolation (one array each, the curves' rows one after another) and the
    offsets of each curve's rows."""
    return (
        np.concatenate([r.co for r in reads]),
        np.concatenate([r.handle_left for r in reads]),
        np.concatenate([r.handle_right for r in reads]),
        np.concatenate([r.interpolation for r in reads]),
        row_offsets([len(r.interpolation) for r in reads]),
    )


def refine_samples(mode, owners_curves, owners_frames, owners_held, budget):
    """The check times of many owners of one rotation mode refined until the rotation their
    F-curves play stays within `budget` radians of the slerp of consecutive check times at
    every time (orientkit_native.refine_source_samples, one call): owners_curves[j] as
    sample_curves takes them (every curve CurveKeys.native), owners_frames[j] its sorted check
    times (every key frame among them), owners_held[j] its flags of the samples that start a
    held segment (not refined). Returns per owner the refined times, the bound of the angle
    between the motion Blender plays and the slerp of those times (radians), and the channels'
    values at those times in the native layout (to_native of what sample_curves gives there,
    the same numbers: no second evaluation)."""
    columns = representation(mode)[2] or range(len(owners_curves[0]))
    curves = []
    for channels, frames in zip(owners_curves, owners_frames, strict=True):
        for i in columns:
            fcurve, read, held = channels[i]
            if read is None:  # no F-curve: the value it holds, one CONSTANT key
                co = np.array([[frames[0], held]], dtype=np.float32)
                read = keys.CurveKeys(co, co, co, np.zeros(1, dtype=np.int32), True)
            curves.append(read)
    rep, order, _ = representation(mode)
    result = orientkit_native.refine_source_samples(
        *_packed(curves),
        np.concatenate(owners_frames),
        row_offsets([len(frames) for frames in owners_frames]),
        rep,
        order,
        np.concatenate(owners_held),
        budget=budget,
        min_interval=MIN_SOURCE_INTERVAL,
    )
    off = result.offsets
    times = [result.times[off[j] : off[j + 1]] for j in range(len(owners_frames))]
    values = [result.values[off[j] : off[j + 1]] for j in range(len(owners_frames))]
    return times, result.deviation, values


def owner_error(ex, reads):
    """A native error of a batched call over `reads` (objects with an `owner`) as the user
    reads it: the owner it names (`ex.owner`) leads the message."""
    owner = getattr(ex, "owner", None)
    if owner is None or not 0 <= owner < len(reads):
        return str(ex)
    return f"{fcurves.owner_label(reads[owner].owner)}: {ex}"


def keyed_values(channels, curves, all_keys, frames, shared=False, modified=None):
    """evaluate_channels at the union key frames, without evaluating the F-curves of channels
    keyed at every one of them: there Blender gives the keys' own values (CONSTANT, LINEAR and
    BEZIER keys, in 3.4 and 5.0). Channels with modifiers are evaluated. shared: every F-curve
    read keys exactly `frames` (`UnionKeys.shared`), so their frames need no comparison.
    modified: per F-curve whether it has modifiers (readable's), if read already."""
    if modified is None:
        modified = [curve is not None and bool(len(curve.modifiers)) for curve in curves]
    direct = [
        read is not None and not mod and (shared or np.array_equal(read.frames, frames))
        for mod, read in zip(modified, all_keys, strict=True)
    ]
    if not all(direct):
        values = keys.evaluate_channels(channels, frames)
    else:
        values = np.empty((len(frames), channels.count))
    for i, read in enumerate(all_keys):
        if direct[i]:
            values[:, i] = read.values
    return values


@dataclass
class UnionKeys:
    """The keys of an owner's rotation F-curves on the sorted union of their key frames."""

    frames: np.ndarray  # (m,) the union key frames
    keyed: np.ndarray  # (m,) how many F-curves key each frame
    constant: np.ndarray  # (m,) how many of those keys are CONSTANT
    interpolation: np.ndarray  # (m,) keys.INTERPOLATION_DTYPE: of the first F-curve keying it
    shared: bool = False  # every F-curve read keys exactly `frames`

    @property
    def stepped(self):
        """(m - 1,) segments (between consecutive union key frames) that every channel keyed
        at their first frame holds with CONSTANT interpolation."""
        return ((self.keyed > 0) & (self.keyed == self.constant))[:-1]


def union_keys(all_keys):
    """UnionKeys of the curves' `keys.read_many` (None skipped): every F-curve's keys are read once,
    for the union frames, the stepped segments and the union interpolation alike."""
    present = [read for read in all_keys if read is not None]
    code = keys.INTERPOLATION["CONSTANT"]
    first = present[0].frames if present else np.empty(0)
    same = (
        bool(present)
        and all(len(k.frames) == len(first) for k in present)
        and (np.array([k.frames for k in present]) == first).all()
        and (first[1:] > first[:-1]).all()
    )
    if same:
        # Every F-curve keys the same frames (what keying the rotation as a whole gives).
        modes = np.array([k.interpolation for k in present])
        constant = (modes == code).sum(axis=0, dtype=int)
        keyed = np.full(len(first), len(present), dtype=int)
        return UnionKeys(first, keyed, constant, present[0].interpolation, shared=True)
    frames = np.unique(np.concatenate([k.frames for k in present])) if present else first
    keyed = np.zeros(len(frames), dtype=int)
    constant = np.zeros(len(frames), dtype=int)
    interpolation = np.full(len(frames), -1, dtype=keys.INTERPOLATION_DTYPE)
    for read in present:
        at = np.searchsorted(frames, read.frames)
        keyed[at] += 1
        constant[at] += read.interpolation == code
        unset = interpolation[at] < 0
        interpolation[at[unset]] = read.interpolation[unset]
    return UnionKeys(frames, keyed, constant, interpolation)


def at_times(times, wanted):
    """Flags of the sorted `times` equal to one of `wanted` (np.isin without its sort: a
    binary search of each wanted time)."""
    flags = np.zeros(len(times), dtype=bool)
    at = np.searchsorted(times, wanted)
    inside = at < len(times)
    at, wanted = at[inside], np.asarray(wanted)[inside]
    flags[at[times[at] == wanted]] = True
    return flags


def clear_of_keys(times, keys_at, offsets=None, key_offsets=None):
    """Flags of the sorted sample `times` to write or fit: the key frames `keys_at` themselves
    and the times at least keys.KEY_MERGE_FRAMES from every key frame (Blender would merge a key
    closer than that with the key frame's own; such a sample lies on the motion between the key
    and the next sample anyway).

    Many owners in one pass: owner j's times are rows offsets[j]:offsets[j+1] of `times`, its
    key frames rows key_offsets[j]:key_offsets[j+1] of `keys_at` (default: one owner). Where
    every time and key frame is on the quarter-frame grid (a bake's samples of keys on frames
    or quarter frames) all of them are clear; else only the times within twice that
    distance of a key frame are compared with the key frames (found by a search of the key
    frames among the times: as many rows as keys), where every time and key frame is finite
    and below 2**40 frames (a float64 ulp there is far below the margin)."""
    if offsets is None:
        offsets, key_offsets = row_offsets([len(times)]), row_offsets([len(keys_at)])
    flags = np.ones(len(times), dtype=bool)
    if len(times) and len(keys_at) and _on_quarter_frames(keys_at) and _on_quarter_frames(times):
        return flags  # two quarter frames are equal or a quarter frame apart
    rows = None  # every row compared
    if len(times) and len(keys_at):
        largest = max(np.abs(times).max(), np.abs(keys_at).max())
        if largest < 2.0**40:  # False for NaN and inf
            near = 2.0 * keys.KEY_MERGE_FRAMES
            lo = owners_searchsorted(times, offsets, keys_at - near, key_offsets)
            hi = owners_searchsorted(times, offsets, keys_at + near, key_offsets)
            lengths = hi - lo
            total = int(lengths.sum())
            first = lo + offsets[:-1][owner_rows(key_offsets)]
            rows = np.arange(total) + np.repeat(first - (np.cumsum(lengths) - lengths), lengths)
            rows = np.unique(rows)
    if rows is None:
        at_rows, row_offsets_ = times, offsets
    else:
        at_rows, row_offsets_ = times[rows], np.searchsorted(rows, offsets)
    if not len(at_rows):
        return flags
    owner_of = owner_rows(row_offsets_)
    at = owners_searchsorted(keys_at, key_offsets, at_rows, row_offsets_)
    m = np.diff(key_offsets)[owner_of]
    at = np.minimum(np.maximum(at, 1), np.maximum(m - 1, 1)) + key_offsets[:-1][owner_of]
    at = np.minimum(at, len(keys_at) - 1)  # owners of one key: any valid row, flagged below
    gap = np.minimum(np.abs(at_rows - keys_at[at - 1]), np.abs(at_rows - keys_at[at]))
    clear = (gap == 0.0) | (gap >= keys.KEY_MERGE_FRAMES) | (m < 2)
    if rows is None:
        return clear
    flags[rows] = clear
    return flags


def _on_quarter_frames(values):
    """Every value is a multiple of a quarter frame, below 2**40 frames in magnitude (finite):
    the difference of two such values is exact, 0 or at least a quarter frame, which is more
    than keys.KEY_MERGE_FRAMES."""
    if not (-(2.0**40) < values.min() and values.max() < 2.0**40):
        return False
    scaled = values * 4.0
    return bool((np.floor(scaled) == scaled).all())


def owner_rows(offsets):
    """(N,) int64: the owner of each row, owner j's rows offsets[j]:offsets[j+1] (what
    np.repeat(np.arange(O), np.diff(offsets)) gives, without its copy per row)."""
    rows = int(offsets[-1])
    return np.cumsum(np.bincount(offsets[1:-1], minlength=rows + 1)[:rows])


def row_offsets(counts):
    """(O+1,) int64 row offsets of owners with `counts` rows each (the native `offsets=`)."""
    offsets = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets


def fit(times, values, rep, order, tolerance, required, constant, offsets=None):
    """orientkit_native.fit_keys of densely sampled curves: the fewest BEZIER keys within
    `tolerance` (radians), no two closer than keys.KEY_MERGE_FRAMES unless both are required
    (the samples come `clear_of_keys`, so required keys are that far apart too); offsets as
    fit_keys takes them. Returns the FitResult and its keys' interpolation codes."""
    result = orientkit_native.fit_keys(
        times,
        values,
        rep,
        order,
        tolerance,
        required=required,
        constant=constant,
        min_spacing=keys.KEY_MERGE_FRAMES,
        offsets=offsets,
    )
    codes = np.where(result.constant, keys.INTERPOLATION["CONSTANT"], keys.INTERPOLATION["BEZIER"])
    return result, codes
