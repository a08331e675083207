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
    batch, samples = [], 0.0
    for read in group:
        count = (read.end - read.start) / step + len(read.union.frames)
        if batch and samples + count > BATCH_SAMPLES:
            yield batch
            batch, samples = [], 0.0
        batch.append(read)
        samples += count
    if batch:
        yield batch


@dataclass
class BakeRead:
    """One owner's keys as a bake reads them, then (filled by the native pass) its samples and,
    with a tolerance, its fitted keys, in the native representation's layout."""

    owner: object
    channels: fcurves.RotationChannels
    curves: list
    all_keys: list  # per F-curve: read_keys or None (without the keys `left_out` masks)
    union: sampling.UnionKeys
    keyed: np.ndarray  # (m, C) the values at the union key frames
    start: float
    end: float
    rep: str
    order: str
    times: np.ndarray = None  # the bake's samples (then its fitted keys)
    values: np.ndarray = None
    constant: np.ndarray = None
    modes: np.ndarray = None  # interpolation codes of the keys
    handles: tuple = None  # (left, right) of fitted keys, or None
    error: float = 0.0  # radians: the fitted keys' bound
    buffers: list = None  # the write buffers, where `group_buffers` made them
    slerp: object = None  # keyed_slerp's native slerp_keys result where it was not taken
    removed: int = 0  # with buffers: the original keys they remove (sampling.removed_keys)
    masked: bool = False  # `left_out` masked keys out of all_keys


def read_bake(owner, summary, frame_start, frame_end, states=None, left_out=None):
    """A BakeRead of the owner (RNA work only), or None (and a skip reason); the keys that
    `left_out` (see plan_bake) masks for the owner are not read."""
    found = sampling.readable(owner, summary, states)
    if found is None:
        return None
    channels, curves, modified = found
    all_keys = sampling.read_all(curves)
    masks = left_out.get(fcurves.owner_label(owner)) if left_out else None
    masked = masks is not None and any(m is not None and m.any() for m in masks)
    if masked:
        all_keys = [
            k
            if k is None or mask is None or not mask.any()
            else keys.Keys(k.frames[~mask], k.values[~mask], k.interpolation[~mask])
            for k, mask in zip(all_keys, masks, strict=True)
        ]
        if not any(k is not None and len(k.frames) for k in all_keys):
            summary.skipped.append(f"{fcurves.owner_label(owner)}: no rotation keys")
            return None
    union = sampling.union_keys(all_keys)
    values = sampling.keyed_values(channels, curves, all_keys, union.frames, union.shared, modified)
    frames = union.frames
    keyed = np.ascontiguousarray(sampling.to_native(channels.mode, values))
    start = frames[0] if frame_start is None else float(frame_start)
    end = frames[-1] if frame_end is None else float(frame_end)
    if end < start:
        label = fcurves.owner_label(owner)
        raise ValueError(f"{label}: frame_end {end} is before frame_start {start}")
    rep, order, _ = sampling.representation(channels.mode)
    read = BakeRead(owner, channels, curves, all_keys, union, keyed, start, end, rep, order)
    read.masked = masked
    return read


def bake_group(group, method, step, keep_spins, timing, wraps):
    """The bake samples of every owner of `group` (one representation and order) into their
    BakeRead, in one native call. With timing KEYS the original curves are evaluated where
    the bake samples them: their easing sets the pace. wraps: as bake.plan_bake's."""
    offsets = sampling.row_offsets([len(read.union.frames) for read in group])
    key_times = np.concatenate([read.union.frames for read in group])
    stepped = np.concatenate([read.union.stepped for read in group])
    start = np.array([read.start for read in group])
    end = np.array([read.end for read in group])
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
            np.concatenate([read.keyed for read in group]),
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
    """The samples of the batched bake `result` each owner of `group` keeps, as views into
    its BakeRead: the CONSTANT ones, the range ends and those sampling.clear_of_keys of the
    owner's union key frames, in one pass over all owners' samples. Returns the group's kept
    (times, values, constant, offsets), of which the owners' rows are views."""
    times, offsets = result.times, result.offsets
    owner_of = np.repeat(np.arange(len(group)), np.diff(offsets))
    clear = sampling.clear_of_keys(
        times,
        np.concatenate([read.union.frames for read in group]),
        offsets,
        sampling.row_offsets([len(read.union.frames) for read in group]),
    )
    start = np.array([read.start for read in group])[owner_of]
    end = np.array([read.end for read in group])[owner_of]
    keep = result.constant | (times == start) | (times == end) | clear
    values, constant = result.values, result.constant
    if keep.all():  # no copies: the owners' rows are views of the native result
        kept = offsets
    else:
        kept = np.concatenate([[0], np.cumsum(keep)])[offsets]
        times, values, constant = times[keep], values[keep], constant[keep]
    for j, read in enumerate(group):
        rows = slice(kept[j], kept[j + 1])
        read.times, read.values, read.constant = times[rows], values[rows], constant[rows]
    return times, values, constant, kept


def fit_group(group, original_keys, tolerance, times, values, constant, offsets):
    """The fewest BEZIER keys within `tolerance` (radians) of every owner's samples, into its
    BakeRead, in one native call (sampling.fit) on the group's kept samples (times, values,
    constant, offsets, as `keep_samples` returns them: the owners' rows one after another, no
    copy made); returns the largest error in degrees. The original key frames `original_keys`
    keeps and the range ends stay keys."""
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
    for j, read in enumerate(group):
        rows = slice(fit.offsets[j], fit.offsets[j + 1])
        read.times, read.values, read.modes = fit.times[rows], fit.values[rows], codes[rows]
        read.handles = (fit.handle_left[rows], fit.handle_right[rows])
        read.error = float(np.atleast_1d(fit.max_error)[j])
    _fitted_buffers(
        group, fit.times, fit.values, codes, fit.offsets, (fit.handle_left, fit.handle_right)
    )
    return float(np.degrees(np.max(fit.max_error)))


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
    modes = np.asarray(modes, dtype=np.int32)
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


def keyed_slerp(read, original_keys, tolerance):
    """A quaternion owner baked by slerp at uniform speed over its own key range (no stepped
    segment) whose every key frame stays a key (`original_keys`): where its keys with Slerp
    Keys' geodesic handles alone stay within `tolerance`, no key inserted, they are the owner's
    baked keys (the fewest a fit that keeps every key frame can write), put into its BakeRead
    without sampling or fitting; returns whether they were."""
    frames = read.union.frames
    if read.rep != "quaternion" or not _over_keys(read):
        return False
    if len(sampling.required_keys(read.union, original_keys)) != len(frames):
        return False
    result = _slerp_keys(read, tolerance)
    error = float(result.segment_error.max())
    if len(result.times) != len(frames) or error > tolerance - _STORAGE_SLACK:
        read.slerp = result  # slerp_handles compares it with the fit
        return False
    _take_slerp_keys(read, result, error)
    return True


def _over_keys(read):
    """The owner is baked over its own key range, with at least two keys and no stepped
    segment: what slerp keys with slerp handles can play."""
    frames = read.union.frames
    if len(frames) < 2 or read.union.stepped.any():
        return False
    return read.start == frames[0] and read.end == frames[-1]


def _slerp_keys(read, tolerance):
    if read.slerp is not None:
        return read.slerp
    try:
        return orientkit_native.slerp_keys(
            read.union.frames, read.keyed, tolerance=tolerance, min_spacing=keys.KEY_MERGE_FRAMES
        )
    except ValueError as ex:
        raise ValueError(f"{fcurves.owner_label(read.owner)}: {ex}") from None


def _take_slerp_keys(read, result, error):
    """The slerp keys `result` (of an owner baked over its own key range, _over_keys) as the
    owner's baked keys, with their write buffers (_fitted_buffers). slerp_keys keeps every key
    frame, at its own time: these keys remove no original key."""
    read.times, read.values, read.error = result.times, result.values, error
    read.modes = np.full(len(result.times), keys.INTERPOLATION["BEZIER"], dtype=np.int32)
    read.handles = (result.handle_left, result.handle_right)
    read.removed = 0
    _fitted_buffers(
        [read], read.times, read.values, read.modes, result.offsets, read.handles, every_key=True
    )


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
        error = float(result.segment_error.max())
        if len(result.times) >= len(read.times) or error > tolerance - _STORAGE_SLACK:
            continue
        _take_slerp_keys(read, result, error)
    return math.degrees(max(read.error for read in group))


def group_buffers(group, times, values, constant, offsets):
    """The LINEAR/CONSTANT samples of every owner of `group` with no original key outside its
    range as write buffers (`read.buffers`), made in one pass over the group's kept samples
    (times, values, constant, offsets, as `keep_samples` returns them; keys.owner_buffers).
    Where a check fails no owner gets them, so that each owner's own keys.channel_buffers call
    raises its error. An owner with buffers lets go of its samples and of the keys it read
    (the plan needs only the buffers and the count of original keys they remove)."""
    if not np.diff(offsets).all():
        return
    modes = np.full(len(times), keys.INTERPOLATION["LINEAR"], dtype=np.int32)
    modes[constant] = keys.INTERPOLATION["CONSTANT"]
    columns = sampling.representation(group[0].channels.mode)[2]
    buffers = keys.owner_buffers(times, values, modes, offsets, columns)
    if buffers is None:
        return
    for read, owner_buffers in zip(group, buffers, strict=True):
        frames = read.union.frames
        if read.start <= frames[0] and frames[-1] <= read.end:  # no key outside the range
            read.buffers = owner_buffers
            read.removed = sampling.removed_keys(read.union, read.times, read.start, read.end)
            read.times = read.values = read.constant = None
            read.all_keys = read.union = read.keyed = None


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
        modes = np.full(len(times), keys.INTERPOLATION["LINEAR"], dtype=np.int32)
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
