"""The bake's passes (bake.plan_bake runs them): each owner's keys read (`read_bake`, the only RNA
work before writing), each group of owners of one representation and axis order sampled
(`bake_group`) and fitted (`fit_group`, or `slerp_handles` for the animator's quaternion keys)
together in one native call per batch of about BATCH_SAMPLES samples (`batches`), then each
owner's write plan built (`bake_plan`).
"""

import math
from dataclasses import dataclass

import numpy as np

from . import fcurves, keys, sampling
from .native import orientkit_native

# The samples one native bake call computes at most, about (float64 samples, then the checks and
# the write buffers made of them): the owners of a group are baked in batches of this many
# samples, so that a bake's Python memory holds its write buffers plus one batch's samples
# however many owners it bakes. Each owner is baked on its own, so the batches give the keys of
# one call over all owners.
BATCH_SAMPLES = 1 << 13


def batches(group, step):
    """The owners of `group` in consecutive batches of about BATCH_SAMPLES samples (at least
    one owner each): an owner samples its range every `step` frames plus its key frames."""
    block = _block_of(group)
    if block is not None:
        a, b = group[0].index, group[-1].index + 1
        counts = (block.end[a:b] - block.start[a:b]) / step + np.diff(block.offsets[a : b + 1])
        counts = counts.tolist()
    else:
        counts = [(read.end - read.start) / step + len(read.union.frames) for read in group]
    batch, samples = [], 0.0
    for read, count in zip(group, counts, strict=True):
        if batch and samples + count > BATCH_SAMPLES:
            yield batch
            batch, samples = [], 0.0
        batch.append(read)
        samples += count
    if batch:
        yield batch


@dataclass(slots=True)
class KeyBlock:
    """The keys of the owners of one representation and axis order as one bake reads them, one
    owner's rows after another (their BakeReads' union and keyed values are views of these)."""

    frames: np.ndarray  # (N,) every owner's union key frames
    offsets: np.ndarray  # (O+1,) int64: owner j's rows offsets[j]:offsets[j+1]
    counts: np.ndarray  # (N,) how many F-curves key each frame (UnionKeys.keyed)
    constant: np.ndarray  # (N,) how many of those keys are CONSTANT
    interpolation: np.ndarray  # (N,) UnionKeys.interpolation
    keyed: np.ndarray  # (N, C) the values at the union key frames, native layout
    stepped: np.ndarray  # (N - O,) every owner's UnionKeys.stepped
    start: np.ndarray  # (O,) the range baked
    end: np.ndarray  # (O,)
    shared: list  # per owner UnionKeys.shared
    bounds: list  # offsets as Python ints

    def rows(self, j):
        return slice(self.bounds[j], self.bounds[j + 1])

    def segments(self, a, b):
        """The rows of `stepped` of owners a to b - 1 (each owner one segment fewer than keys)."""
        return slice(self.bounds[a] - a, self.bounds[b] - b)

    def union(self, j):
        """Owner j's UnionKeys: views of its rows."""
        rows = self.rows(j)
        return sampling.UnionKeys(
            self.frames[rows],
            self.counts[rows],
            self.constant[rows],
            self.interpolation[rows],
            self.shared[j],
        )


@dataclass(slots=True)
class BakeRead:
    """One owner's keys as a bake reads them, then (filled by the native pass) its samples and,
    with a tolerance, its fitted keys, in the native representation's layout. Its union and
    keyed values are views of its KeyBlock's rows, made where they are asked for."""

    owner: object
    channels: fcurves.RotationChannels
    curves: list
    all_keys: list  # per F-curve: read_keys or None (without the keys `left_out` masks)
    start: float
    end: float
    rep: str
    order: str
    masked: bool = False  # `left_out` masked keys out of all_keys
    block: KeyBlock = None  # the keys of the owners read with it (`read_bakes`)
    index: int = 0  # the owner's rows in `block`
    times: np.ndarray = None  # the bake's samples (then its fitted keys)
    values: np.ndarray = None
    constant: np.ndarray = None
    modes: np.ndarray = None  # interpolation codes of the keys
    handles: tuple = None  # (left, right) of fitted keys, or None
    error: float = 0.0  # radians: the fitted keys' bound
    buffers: list = None  # the write buffers, where `group_buffers` made them
    slerp: object = None  # keyed_slerp's _OwnerSlerp where it did not take the owner
    removed: int = 0  # with buffers: the original keys they remove (sampling.removed_keys)
    _union: sampling.UnionKeys = None
    _keyed: np.ndarray = None

    @property
    def union(self):
        """The sampling.UnionKeys of the owner's F-curves."""
        if self._union is None:
            self._union = self.block.union(self.index)
        return self._union

    @property
    def stepped(self):
        """The owner's UnionKeys.stepped: a view of its KeyBlock's rows where it has one."""
        if self.block is None:
            return self.union.stepped
        return self.block.stepped[self.block.segments(self.index, self.index + 1)]

    @property
    def keyed(self):
        """(m, C) the values at the union key frames, native layout."""
        if self._keyed is None:
            self._keyed = self.block.keyed[self.block.rows(self.index)]
        return self._keyed


def read_owner(owner, summary, states=None, left_out=None):
    """The RNA work of reading one owner for a bake: (owner, channels, curves, all_keys,
    modified, masked), or None (and a skip reason); the keys that `left_out` (see plan_bake)
    masks for the owner are not read. read_bakes makes the owners' BakeReads of them."""
    return read_owners([owner], summary, states, left_out)[0]


def read_owners(owners, summary, states=None, left_out=None):
    """read_owner of each owner, in order, with the keys of every owner's F-curves read in one
    keys.read_many; the skip reasons in the owners' order."""
    found = []
    for owner in owners:
        item = sampling.readable(owner, summary, states)
        masks = None
        if item is not None and left_out:
            masks = left_out.get(fcurves.owner_label(owner))
            if masks is not None and not any(m is not None and m.any() for m in masks):
                masks = None
        # An owner whose every key is left out has none to read.
        if masks is not None and all(
            curve is None or not len(curve.keyframe_points) or (mask is not None and mask.all())
            for curve, mask in zip(item[1], masks, strict=True)
        ):
            summary.skipped.append(f"{fcurves.owner_label(owner)}: no rotation keys")
            item = None
        found.append(None if item is None else (owner, *item, masks))
    read = iter(keys.read_many([c for item in found if item is not None for c in item[2]]))
    for j, item in enumerate(found):
        if item is None:
            continue
        owner, channels, curves, modified, masks = item
        all_keys = [next(read) for _ in curves]
        if masks is not None:
            all_keys = [
                k
                if k is None or mask is None or not mask.any()
                else keys.Keys(k.frames[~mask], k.values[~mask], k.interpolation[~mask])
                for k, mask in zip(all_keys, masks, strict=True)
            ]
        found[j] = owner, channels, curves, all_keys, modified, masks is not None
    return found


def read_bake(owner, summary, frame_start, frame_end, states=None, left_out=None):
    """A BakeRead of the owner (RNA work only), or None (and a skip reason); the keys that
    `left_out` (see plan_bake) masks for the owner are not read."""
    found = read_owner(owner, summary, states, left_out)
    return None if found is None else read_bakes([found], frame_start, frame_end)[0]


def read_bakes(found, frame_start, frame_end):
    """The BakeReads of owners `read_owner` read (in their order), made in one pass over the
    owners of each representation and axis order (a KeyBlock each): their union key frames,
    stepped segments, values at the key frames (native layout) and ranges. Raises ValueError
    for the first owner whose range ends before it starts."""
    groups = {}
    for j, item in enumerate(found):
        groups.setdefault(item[1].mode, []).append(j)
    reads = [None] * len(found)
    bad = False
    for mode, members in groups.items():
        made = _read_block(mode, [found[j] for j in members], frame_start, frame_end)
        block = made[0].block
        if block is None:
            bad = bad or any(read.end < read.start for read in made)
        else:
            bad = bad or bool((block.end < block.start).any())
        for j, read in zip(members, made, strict=True):
            reads[j] = read
    if bad:
        for read in reads:
            if read.end < read.start:
                label = fcurves.owner_label(read.owner)
                raise ValueError(
                    f"{label}: frame_end {read.end} is before frame_start {read.start}"
                )
    return reads


def _shared_owners(found):
    """Which owners of `found` have an F-curve read for each channel, none with modifiers,
    all of them keys at as many frames (at least one): candidates for UnionKeys.shared, whose
    keys' own values are their values at the union key frames (sampling.keyed_values)."""
    chosen = []
    for item in found:
        try:
            lengths = [len(k.frames) for k in item[3]]
        except AttributeError:  # a channel without an F-curve
            chosen.append(False)
            continue
        chosen.append(lengths[0] > 0 and lengths.count(lengths[0]) == len(lengths))
        if chosen[-1] and any(item[4]):
            chosen[-1] = False
    return chosen


def _read_block(mode, found, frame_start, frame_end):
    """The KeyBlock and BakeReads of owners of one rotation mode: one vectorised pass over the
    owners whose F-curves all key the same frames (the common case), UnionKeys.shared, and
    sampling.union_keys and keyed_values of each of the others."""
    rep, order, columns = sampling.representation(mode)
    count = found[0][1].count
    chosen = _shared_owners(found)
    code = keys.INTERPOLATION["CONSTANT"]
    shared = None
    while any(chosen):
        members = [item[3] for item, ok in zip(found, chosen, strict=True) if ok]
        lengths = [len(k[0].frames) for k in members]
        offsets = sampling.row_offsets(lengths)
        frames = [np.concatenate([k[c].frames for k in members]) for c in range(count)]
        same = np.ones(len(frames[0]), dtype=bool)
        same[1:] = frames[0][1:] > frames[0][:-1]
        same[offsets[:-1]] = True  # each owner's first row: no previous row of its own
        for other in frames[1:]:
            same &= other == frames[0]
        if same.all():
            shared = members, offsets, frames[0]
            break
        # Owners whose F-curves key different frames (or not increasing): the union of each.
        wrong = set((np.searchsorted(offsets, np.flatnonzero(~same), side="right") - 1).tolist())
        position = 0
        for j, ok in enumerate(chosen):
            if ok:
                chosen[j] = position not in wrong
                position += 1
    if shared is not None:
        members, offsets, frames = shared
        modes = [np.concatenate([k[c].interpolation for k in members]) for c in range(count)]
        constant = np.zeros(len(frames), dtype=int)
        for m in modes:
            constant += m == code
        keyed = np.empty((len(frames), count))
        for k, c in enumerate(range(count) if columns is None else columns):
            keyed[:, k] = np.concatenate([keys_[c].values for keys_ in members])
        shared = frames, offsets, np.full(len(frames), count, dtype=int), constant, modes[0], keyed
    if all(chosen):
        frames, offsets, keyed_count, constant, interpolation, keyed = shared
        same = chosen
    else:
        frames, offsets, keyed_count, constant, interpolation, keyed, same = _mixed_block(
            found, chosen, shared, mode, frame_start, frame_end
        )
    lengths = np.diff(offsets)
    stepped = (keyed_count > 0) & (keyed_count == constant)
    last = np.zeros(len(frames), dtype=bool)
    last[offsets[1:][lengths > 0] - 1] = True
    stepped = stepped[~last]
    if frame_start is None:
        start = frames[offsets[:-1]]
        starts = list(start)  # numpy scalars, as the owner's own frames give them
    else:
        starts = [float(frame_start)] * len(found)
        start = np.array(starts)
    if frame_end is None:
        end = frames[offsets[1:] - 1]
        ends = list(end)
    else:
        ends = [float(frame_end)] * len(found)
        end = np.array(ends)
    block = KeyBlock(
        frames,
        offsets,
        keyed_count,
        constant,
        interpolation,
        keyed,
        stepped,
        start,
        end,
        same,
        offsets.tolist(),
    )
    reads = [
        BakeRead(
            owner, channels, curves, all_keys, starts[j], ends[j], rep, order, masked, block, j
        )
        for j, (owner, channels, curves, all_keys, _, masked) in enumerate(found)
    ]
    if not lengths.all():
        # An owner without keys (its bake fails): every owner its own arrays.
        for read in reads:
            read._union, read._keyed = read.union, read.keyed
            read.block = None
    return reads


def _mixed_block(found, chosen, shared, mode, frame_start, frame_end):
    """The block's arrays where some owners are not shared: each of those read as
    sampling.union_keys and keyed_values read it, the others' rows taken from `shared`; and
    per owner its UnionKeys.shared."""
    parts, same = [], []
    position = 0
    for item, ok in zip(found, chosen, strict=True):
        if ok:
            frames, offsets, keyed_count, constant, interpolation, keyed = shared
            rows = slice(offsets[position], offsets[position + 1])
            position += 1
            parts.append(
                (frames[rows], keyed_count[rows], constant[rows], interpolation[rows], keyed[rows])
            )
            same.append(True)
            continue
        _, channels, curves, all_keys, modified, _ = item
        union = sampling.union_keys(all_keys)
        values = sampling.keyed_values(
            channels, curves, all_keys, union.frames, union.shared, modified
        )
        if not len(union.frames) and (frame_start is None or frame_end is None):
            raise IndexError(f"{fcurves.owner_label(item[0])}: no keys to bake")
        parts.append(
            (
                union.frames,
                union.keyed,
                union.constant,
                union.interpolation,
                sampling.to_native(mode, values),
            )
        )
        same.append(union.shared)
    frames, keyed_count, constant, interpolation, keyed = (
        np.concatenate([part[i] for part in parts]) for i in range(5)
    )
    offsets = sampling.row_offsets([len(part[0]) for part in parts])
    keyed = np.ascontiguousarray(keyed)
    return frames, offsets, keyed_count, constant, interpolation, keyed, same


def _block_of(group):
    """The KeyBlock whose consecutive owners `group` is, or None."""
    block = group[0].block
    if block is None or group[-1].block is not block:
        return None
    if group[-1].index - group[0].index != len(group) - 1:
        return None
    return block


def _group_keys(group):
    """(key_times, stepped, keyed, start, end, key offsets, counts: UnionKeys.keyed) of the
    owners of `group`, one
    owner's rows after another: views of their KeyBlock where they are consecutive owners of
    one, else concatenated."""
    block = _block_of(group)
    if block is not None:
        a, b = group[0].index, group[-1].index + 1
        first, last = block.offsets[a], block.offsets[b]
        return (
            block.frames[first:last],
            block.stepped[block.segments(a, b)],
            block.keyed[first:last],
            block.start[a:b],
            block.end[a:b],
            block.offsets[a : b + 1] - first,
            block.counts[first:last],
        )
    return (
        np.concatenate([read.union.frames for read in group]),
        np.concatenate([read.union.stepped for read in group]),
        np.concatenate([read.keyed for read in group]),
        np.array([read.start for read in group]),
        np.array([read.end for read in group]),
        sampling.row_offsets([len(read.union.frames) for read in group]),
        np.concatenate([read.union.keyed for read in group]),
    )


def bake_group(group, method, step, keep_spins, timing, wraps):
    """The bake samples of every owner of `group` (one representation and order) into their
    BakeRead, in one native call. With timing KEYS the original curves are evaluated where
    the bake samples them: their easing sets the pace. wraps: as bake.plan_bake's."""
    key_times, stepped, keyed, start, end, offsets, _ = _group_keys(group)
    try:
        curve_values = None
        if timing == "KEYS":
            at = orientkit_native.bake_sample_times(
                key_times, step, start, end, stepped, offsets=offsets
            )
            curve_values = np.concatenate(
                [
                    sampling.to_native(
                        read.channels.mode,
                        keys.evaluate_channels(
                            read.channels, at.times[at.offsets[j] : at.offsets[j + 1]]
                        ),
                    )
                    for j, read in enumerate(group)
                ]
            )
        result = orientkit_native.bake_rotation(
            key_times,
            keyed,
            representation=group[0].rep,
            order=group[0].order,
            method=method,
            step=step,
            start=start,
            end=end,
            stepped=stepped,
            keep_spins=keep_spins,
            wraps=wraps,
            curve_values=curve_values,
            offsets=offsets,
        )
    except ValueError as ex:
        raise ValueError(sampling.owner_error(ex, group)) from None
    return result


def keep_samples(group, result):
    """The samples of the batched bake `result` each owner of `group` keeps: the CONSTANT ones,
    the range ends and those sampling.clear_of_keys of the owner's union key frames, in one
    pass over all owners' samples. Returns the group's kept (times, values, constant, offsets),
    the owners' rows one after another (the native result itself where every sample is kept);
    `own_samples` gives each owner its rows."""
    times, offsets = result.times, result.offsets
    key_times, _, _, start, end, key_offsets, _ = _group_keys(group)
    keep = sampling.clear_of_keys(times, key_times, offsets, key_offsets)
    keep |= result.constant
    counts = np.diff(offsets)
    if counts.all():
        # The native samples of an owner lie in its range, sorted: only its first can be its
        # start and only its last its end.
        first, last = offsets[:-1], offsets[1:] - 1
        keep[first] |= times[first] == start
        keep[last] |= times[last] == end
    else:
        owner_of = sampling.owner_rows(offsets)
        keep |= (times == start[owner_of]) | (times == end[owner_of])
    values, constant = result.values, result.constant
    if keep.all():  # no copies: the owners' rows are views of the native result
        kept = offsets
    else:
        kept = sampling.row_offsets(keep)[offsets]
        times, values, constant = times[keep], values[keep], constant[keep]
    return times, values, constant, kept


def own_samples(group, times, values, constant, offsets):
    """Each owner of `group` its rows of the group's samples (as keep_samples returns them):
    views, into its BakeRead."""
    bounds = offsets.tolist()
    for j, read in enumerate(group):
        rows = slice(bounds[j], bounds[j + 1])
        read.times, read.values, read.constant = times[rows], values[rows], constant[rows]


def fit_group(group, original_keys, tolerance, times, values, constant, offsets):
    """The fewest BEZIER keys within `tolerance` (radians) of every owner's samples, into its
    BakeRead, in one native call (sampling.fit) on the group's kept samples (times, values,
    constant, offsets, as `keep_samples` returns them: the owners' rows one after another, no
    copy made); returns the largest error in degrees. The original key frames `original_keys`
    keeps and the range ends stay keys."""
    own_samples(group, times, values, constant, offsets)
    required = [
        sampling.at_times(
            read.times,
            np.concatenate(
                [sampling.required_keys(read.union, original_keys), [read.start, read.end]]
            ),
        )
        for read in group
    ]
    try:
        fit, codes = sampling.fit(
            times,
            values,
            group[0].rep,
            group[0].order,
            tolerance,
            np.concatenate(required),
            constant,
            offsets=offsets,
        )
    except ValueError as ex:
        raise ValueError(sampling.owner_error(ex, group)) from None
    _take_keys(
        group,
        fit.times,
        fit.values,
        codes,
        fit.offsets,
        (fit.handle_left, fit.handle_right),
        np.atleast_1d(fit.max_error),
    )
    return float(np.degrees(np.max(fit.max_error)))


def _take_keys(group, times, values, modes, offsets, handles, errors, every_key=False):
    """The baked keys of the owners of `group`, into their BakeReads: owner j's rows
    offsets[j]:offsets[j+1] of times, values, the interpolation codes `modes` and the handles
    (left, right), its bound errors[j] (radians); then their write buffers in one pass
    (_fitted_buffers, which `every_key` is passed to)."""
    bounds = np.asarray(offsets).tolist()
    left, right = handles
    for j, read in enumerate(group):
        rows = slice(bounds[j], bounds[j + 1])
        read.times, read.values, read.modes = times[rows], values[rows], modes[rows]
        read.handles = (left[rows], right[rows])
        read.error = float(errors[j])
    _fitted_buffers(group, times, values, modes, offsets, handles, every_key)


def _fitted_buffers(group, times, values, modes, offsets, handles, every_key=False):
    """The write buffers (`read.buffers`, and the original keys they remove) of every owner of
    `group` with no original key outside its range, made of its fitted keys in one pass over the
    group's (times, values, interpolation codes `modes`, handles (left, right), in the native
    layout; owner j's rows offsets[j]:offsets[j+1]): the float32 numbers bake_plan's
    keys.channel_buffers makes of each owner alone (keys.owner_buffers). Where a check fails no
    owner gets them, so that bake_plan's channel_buffers call raises its error. every_key: the
    keys are at every union key frame, all inside the range (slerp keys), so they remove none."""
    mode = group[0].channels.mode
    columns = sampling.representation(mode)[2]
    sides = tuple(sampling.from_native(mode, h) for h in handles)
    buffers = keys.owner_buffers(times, values, modes, offsets, columns, sides)
    for read, owner_buffers in zip(group, buffers or [None] * len(group), strict=True):
        frames = read.union.frames
        inside = read.start <= frames[0] and frames[-1] <= read.end  # no key outside the range
        read.buffers = owner_buffers if inside else None
        if read.buffers is not None and not every_key:
            read.removed = sampling.removed_keys(read.union, read.times, read.start, read.end)


# What Blender's float32 storage of keys and handles may add to slerp_keys' error (radians; the
# fit's bound includes it, slerp_keys' does not): a slerp-keys bake stays this far inside the
# tolerance.
_STORAGE_SLACK = math.radians(2e-4)


def keyed_slerp(reads, original_keys, tolerance):
    """The quaternion owners of `reads` baked by slerp at uniform speed over their own key
    range (no stepped segment) whose every key frame stays a key (`original_keys`): where an
    owner's keys with Slerp Keys' geodesic handles alone stay within `tolerance`, no key
    inserted, they are its baked keys (the fewest a fit that keeps every key frame can write),
    put into its BakeRead without sampling or fitting. One native slerp_keys call for all of
    them (each owner's keys exactly its one-owner call's) and one pass making the write buffers
    of the owners taken. Returns (the reads not taken, in order; the largest error of those
    taken, radians, 0.0 where none was)."""
    chosen = [
        read
        for read in reads
        if read.rep == "quaternion"
        and _over_keys(read)
        and len(sampling.required_keys(read.union, original_keys)) == len(read.union.frames)
    ]
    if not chosen:
        return list(reads), 0.0
    frames = [read.union.frames for read in chosen]
    in_offsets = sampling.row_offsets([len(f) for f in frames])
    try:
        result = orientkit_native.slerp_keys(
            np.concatenate(frames),
            np.concatenate([read.keyed for read in chosen]),
            tolerance=tolerance,
            min_spacing=keys.KEY_MERGE_FRAMES,
            offsets=in_offsets,
        )
    except ValueError as ex:
        raise ValueError(sampling.owner_error(ex, chosen)) from None
    out_offsets = np.asarray(result.offsets)
    counts = out_offsets[1:] - out_offsets[:-1]
    # Owner j's segment errors: rows in_offsets[j] - j : in_offsets[j + 1] - j - 1 (two keys or
    # more each: at least one segment).
    errors = np.maximum.reduceat(result.segment_error, in_offsets[:-1] - np.arange(len(chosen)))
    taken = (counts == in_offsets[1:] - in_offsets[:-1]) & (errors <= tolerance - _STORAGE_SLACK)
    fields = (result.times, result.values, result.handle_left, result.handle_right)
    if taken.all():  # no key inserted anywhere: the result is the group's keys as it is
        group = chosen
    else:
        bounds = out_offsets.tolist()
        for j in np.flatnonzero(~taken).tolist():
            rows = slice(bounds[j], bounds[j + 1])
            # slerp_handles compares it with the fit.
            chosen[j].slerp = _OwnerSlerp(*(f[rows] for f in fields), float(errors[j]))
        group = [read for read, ok in zip(chosen, taken.tolist(), strict=True) if ok]
        if not group:
            return list(reads), 0.0
        rows = np.repeat(taken, counts)
        fields = tuple(f[rows] for f in fields)
        out_offsets = sampling.row_offsets(counts[taken])
        errors = errors[taken]
    _take_slerp_keys(group, *fields, out_offsets, errors)
    taken_reads = {id(read) for read in group}
    pending = [read for read in reads if id(read) not in taken_reads]
    return pending, float(errors.max())


@dataclass(slots=True)
class _OwnerSlerp:
    """One owner's rows of a many-owner slerp_keys result (the fields _take_slerp_keys takes)
    and its largest segment error (radians)."""

    times: np.ndarray
    values: np.ndarray
    handle_left: np.ndarray
    handle_right: np.ndarray
    error: float


def _over_keys(read):
    """The owner is baked over its own key range, with at least two keys and no stepped
    segment: what slerp keys with slerp handles can play."""
    frames = read.union.frames
    if len(frames) < 2 or read.stepped.any():
        return False
    return read.start == frames[0] and read.end == frames[-1]


def _slerp_keys(read, tolerance):
    """The owner's _OwnerSlerp: keyed_slerp's where it made one, else its own slerp_keys call."""
    if read.slerp is not None:
        return read.slerp
    try:
        result = orientkit_native.slerp_keys(
            read.union.frames, read.keyed, tolerance=tolerance, min_spacing=keys.KEY_MERGE_FRAMES
        )
    except ValueError as ex:
        raise ValueError(f"{fcurves.owner_label(read.owner)}: {ex}") from None
    return _OwnerSlerp(
        result.times,
        result.values,
        result.handle_left,
        result.handle_right,
        float(result.segment_error.max()),
    )


def _take_slerp_keys(group, times, values, left, right, offsets, errors):
    """Slerp keys (of owners baked over their own key range, _over_keys) as the baked keys of
    the owners of `group`: owner j's rows offsets[j]:offsets[j+1] of times, values and the
    handles (left, right), its largest error errors[j]; with their write buffers
    (_fitted_buffers) made in one pass. slerp_keys keeps every key frame, at its own time:
    these keys remove no original key."""
    for read in group:
        read.removed = 0
    modes = np.full(len(times), keys.INTERPOLATION["BEZIER"], dtype=keys.INTERPOLATION_DTYPE)
    _take_keys(group, times, values, modes, offsets, (left, right), errors, every_key=True)


def slerp_handles(group, tolerance):
    """For the owners of a quaternion group baked by slerp at uniform speed over their own key
    range (no stepped segment): where the animator's keys with Slerp Keys' geodesic handles
    (slerp_keys.hpp: exactly on slerp's path, the handle lengths tuned to the arc) plus the
    fewest inserted keys stay within `tolerance` with fewer keys than the fit wrote, those are
    the owner's baked keys, so that such a bake writes no more keys than the animator set
    wherever their steps allow it. Returns the group's largest error in degrees."""
    for read in group:
        if not _over_keys(read):
            continue
        if len(read.times) <= len(read.union.frames):
            continue  # slerp_keys keeps every key frame: never fewer keys than this fit
        result = _slerp_keys(read, tolerance)
        if len(result.times) >= len(read.times) or result.error > tolerance - _STORAGE_SLACK:
            continue
        n = len(result.times)
        _take_slerp_keys(
            [read],
            result.times,
            result.values,
            result.handle_left,
            result.handle_right,
            np.array([0, n]),
            [result.error],
        )
    return math.degrees(max(read.error for read in group))


def group_buffers(group, times, values, constant, offsets):
    """The LINEAR/CONSTANT samples of every owner of `group` with no original key outside its
    range as write buffers (`read.buffers`), made in one pass over the group's kept samples
    (times, values, constant, offsets, as `keep_samples` returns them; keys.owner_buffers),
    with the counts of original keys they remove (sampling.owners_removed_keys). Where a check
    fails no owner gets them, so that each owner's own keys.channel_buffers call raises its
    error. An owner with buffers holds no samples, and lets go of the keys it read (the plan
    needs only the buffers and the count of original keys they remove); the others get their
    rows of the samples (own_samples)."""
    buffers = None
    if np.diff(offsets).all():
        modes = np.full(len(times), keys.INTERPOLATION["LINEAR"], dtype=keys.INTERPOLATION_DTYPE)
        modes[constant] = keys.INTERPOLATION["CONSTANT"]
        columns = sampling.representation(group[0].channels.mode)[2]
        buffers = keys.owner_buffers(times, values, modes, offsets, columns)
    if buffers is None:
        own_samples(group, times, values, constant, offsets)
        return
    key_times, _, _, start, end, key_offsets, keyed = _group_keys(group)
    # No original key outside the range: the owner's first and last key frames inside it.
    inside = (start <= key_times[key_offsets[:-1]]) & (key_times[key_offsets[1:] - 1] <= end)
    removed = sampling.owners_removed_keys(
        key_times, keyed, key_offsets, times, offsets, start, end
    ).tolist()
    bounds = offsets.tolist()
    for j, (read, owner_buffers, whole) in enumerate(
        zip(group, buffers, inside.tolist(), strict=True)
    ):
        if whole:
            read.buffers = owner_buffers
            read.removed = removed[j]
            read.all_keys = None
        else:
            rows = slice(bounds[j], bounds[j + 1])
            read.times, read.values, read.constant = times[rows], values[rows], constant[rows]


def bake_plan(read, summary):
    """The keys.Plan writing one owner's baked keys (its original keys outside the range kept);
    counts the original keys it removes."""
    channels, times = read.channels, read.times
    if read.buffers is not None:
        summary.keys_removed += read.removed
        return keys.Plan(read.owner, channels, [], [], [], [], read.buffers)
    values = sampling.from_native(channels.mode, read.values)
    left = right = None
    if read.handles is not None:
        left, right = (sampling.from_native(channels.mode, h) for h in read.handles)
        modes = read.modes
    else:
        modes = np.full(len(times), keys.INTERPOLATION["LINEAR"], dtype=keys.INTERPOLATION_DTYPE)
        modes[read.constant] = keys.INTERPOLATION["CONSTANT"]
    frames = read.union.frames
    plan = keys.Plan(read.owner, channels, [], [], [], [])
    handles = [None if left is None else (left[:, i], right[:, i]) for i in range(channels.count)]
    if read.start <= frames[0] and frames[-1] <= read.end:  # no key outside the range
        merged = [(times, values[:, i], modes, h) for i, h in enumerate(handles)]
    else:
        # The keys outside the range are the curves' own, those left out included: read again
        # where all_keys lacks them.
        known_keys = [None] * len(read.curves) if read.masked else read.all_keys
        merged = [
            _keep_outside(curve, read.start, read.end, times, values[:, i], modes, h, known)
            for i, (curve, known, h) in enumerate(
                zip(read.curves, known_keys, handles, strict=True)
            )
        ]
    summary.keys_removed += sampling.removed_keys(read.union, times, read.start, read.end)
    label = f"{fcurves.owner_label(read.owner)}: {channels.data_path}"
    if all(f is times for f, _, _, _ in merged):
        # The plan keeps only the foreach_set buffers (checked now, before anything is
        # written; float32 like Blender's keys), not the float64 samples. With no original
        # keys outside the range (the usual case) every channel has the baked frames, and one
        # call makes the buffers of all of them.
        plan.buffers = keys.channel_buffers(
            times, values, modes, label, None if left is None else (left, right)
        )
    elif left is not None:
        for f, v, m, h in merged:
            plan.frames.append(f)
            plan.values.append(v)
            plan.interpolation.append(m)
            plan.handles.append(h)
    else:
        plan.buffers = [
            keys.key_buffers(f, v, m, f"{label}[{i}]") for i, (f, v, m, _) in enumerate(merged)
        ]
    return plan


def _keep_outside(curve, start, end, frames, values, modes, handles=None, known=None):
    """Merges one channel's baked keys with its original keys outside [start, end] (with their
    handles where the baked keys have explicit ones), every key of the curve there. known: the
    curve's read_keys (all of its keys), if read."""
    if curve is None:
        return frames, values, modes, handles
    known = known or keys.read_keys(curve)
    outside = (known.frames < start) | (known.frames > end)
    if not outside.any():
        return frames, values, modes, handles
    order = np.argsort(np.concatenate([known.frames[outside], frames]), kind="stable")
    merged_frames = np.concatenate([known.frames[outside], frames])[order]
    merged_values = np.concatenate([known.values[outside], values])[order]
    merged_modes = np.concatenate([known.interpolation[outside], modes])[order]
    if handles is not None:
        left, right = keys.read_handles(curve)
        handles = (
            np.concatenate([left[outside], handles[0]])[order],
            np.concatenate([right[outside], handles[1]])[order],
        )
    return merged_frames, merged_values, merged_modes, handles
