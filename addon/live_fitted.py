"""Live for Euler (every order) and axis-angle owners: a changed owner is fitted again with
Slerp Keys' fit (slerp_keys.plan_slerp_keys: native fit_keys within the scene's Live tolerance
at every time), from the animator's keys only.

The keys of such an owner are of two kinds:
- the animator's keys: every key that is not of the GENERATED type (JITTER where Blender lacks
  it). The fit keeps their frames, values and key types; only their handles (and, where the fit
  needs it, their interpolation) belong to orientkit;
- GENERATED keys: Live's own earlier fit. A refit reads the owner as if they were not there and
  writes the fewest GENERATED keys its tolerance needs now, so they are added and removed as the
  animator's keys change. A GENERATED key whose frame or value is not what Live last wrote on
  its channel (the animator moved it or typed a value) becomes one of the animator's keys: its
  type turns KEYFRAME before the fit, which then keeps it. Where every key of a channel moved
  by one time offset (all keys shifted together), a GENERATED key is compared with the key it
  was before the shift: moved with every other key, it stays GENERATED. A GENERATED key the
  animator deletes is simply gone; the fit adds what the tolerance needs.

A set whose curves hold Live's fit of its keys at the same tolerance (the cached state is one
Live wrote or found equal to its fit) is refitted over a window of its animator's keys around
the keys that changed (`_window`), glued to the keys it holds outside (`_glued`): equal, bit for
bit, to the whole refit of the same keys. That rests on two facts. The native fit keeps every
animator key and fits each segment between two of them from that segment's samples alone
(fit.hpp). The bake samples a segment from its two keys, its keyed turn and whether it is a spin
(is_wrap: the turns of the segments beside it), each row the equivalent nearest the row before
(and not on the sign the keys' chain of quaternion signs gives a sample: canonical_sign in
bake.cpp): so a segment's fit depends on the keys one before to two after it, and on the row at
its first key. The changed segments are then the segments next to a changed key and one more on
either side; the window holds one segment more again on either side (its own first and last
segment miss a neighbour), samples on the whole's grid (key frames on quarter frames), and is
glued at keys where it wrote the value the curves hold (the row the chain of samples passes
through is the same). Where any of that does not hold, the set is refitted whole.

A refit whose key frames are those the curves hold already writes in place (co, handles and
interpolation by foreach_set, no key added or removed), so it may run while a transform is modal.
One that adds or removes keys waits while a modal operator runs (`modal_running`) and is retried
by the caller's timer. A fit that equals what the curves hold writes nothing (a file opened, an
undo to a fitted state), so refits are idempotent.
"""

import dataclasses

import numpy as np

from . import fcurves, keys, sampling, slerp_keys
from .fcurves import owner_label
from .live_cache import ATTRS, CACHE, PROBLEMS, STATS, find_curves, problem, read_state
from .slerp_keys import GENERATED_TYPE

# (action name, slot, data path) -> (state, tolerance): the cached states that are Live's fit of
# their keys at that tolerance (a window is glued only to such a state).
FITTED = {}


def refit_fitted(items, modal, tol, schedule_retry):
    """Refit changed Euler and axis-angle sets, `items` (key, owner, state: what its curves
    hold now; the cache holds the last fit under key), in one plan where none has bad keys;
    returns how many it wrote. Problems are reported by `problem` (nothing written for that
    set); structural refits while `modal` are deferred (schedule_retry)."""
    ready = []
    for key, owner, state in items:
        read = _read(key, owner, state)
        if read is not None:
            ready.append(read)
    if not ready:
        return 0
    if len(ready) > 1:
        try:
            return _refit(ready, modal, tol, schedule_retry)
        except ValueError:  # planning raises before any write
            pass
    # One set, or bad keys somewhere: each set on its own, only the bad ones reported.
    written = 0
    for read in ready:
        try:
            written += _refit([read], modal, tol, schedule_retry)
        except ValueError as ex:
            for point in read.promoted:  # nothing written for a set that failed
                point.type = GENERATED_TYPE
            CACHE[read.key] = read.state  # printed once; a new edit is looked at again
            FITTED.pop(read.key, None)
            problem(read.key, str(ex))
    return written


class _Read:
    __slots__ = ("key", "owner", "state", "label", "curves", "masks", "promoted", "kept")

    def __init__(self, key, owner, state, label, curves, masks, promoted):
        self.key, self.owner, self.state, self.label = key, owner, state, label
        self.curves, self.masks, self.promoted = curves, masks, promoted
        self.kept = False  # the refit kept every animator key's value (_keeps_values)


def _read(key, owner, state):
    """The set's F-curves and GENERATED masks (edited GENERATED keys promoted first), or None
    with the problem reported."""
    label = owner_label(owner)
    channels = fcurves.rotation_channels(owner)
    if channels.data_path != key[2]:
        CACHE[key] = state
        problem(key, f"{label}: rotation mode {owner.rotation_mode} does not play {key[2]}")
        return None
    curves = fcurves.find_fcurves(channels)
    if not all(c is not None and len(c.keyframe_points) for c in curves):
        CACHE[key] = state
        problem(key, f"{label}: key every channel of {channels.data_path}")
        return None
    types = [[p.type for p in c.keyframe_points] for c in curves]
    promoted = _promote_edited(curves, types, CACHE.get(key))
    masks = [np.array([t == GENERATED_TYPE for t in kinds], dtype=bool) for kinds in types]
    return _Read(key, owner, state, label, curves, masks, promoted)


def _refit(reads, modal, tol, schedule_retry, windowed=True):
    """One plan of every read set (over its window where it has one), then per set: nothing
    (the fit is what it holds), an in-place write (same key frames), a deferral (modal) or a
    structural write. Sets whose window cannot be glued are refitted whole after the others."""
    fit = slerp_keys.SlerpSummary()
    windows = {read.label: _window(read, tol) if windowed else None for read in reads}
    left_out = {
        read.label: read.masks if windows[read.label] is None else windows[read.label].masks
        for read in reads
    }
    plans = slerp_keys.plan_slerp_keys([read.owner for read in reads], tol, fit, left_out=left_out)
    by_owner = {}
    for fit_plan in plans:
        for plan in fit_plan.plans:
            by_owner[owner_label(plan.owner)] = (fit_plan, plan)
    written = 0
    structural = {}
    done = []
    again = []
    for read in reads:
        found = by_owner.get(read.label)
        window = windows[read.label]
        if found is None and window is not None:
            again.append(read)
            continue
        if found is None:
            CACHE[read.key] = read.state
            FITTED.pop(read.key, None)
            problem(read.key, "; ".join(fit.skipped) or f"{read.label}: nothing to fit")
            continue
        fit_plan, plan = found
        planned = _planned(plan)
        current = [_buffers(c) for c in read.curves]
        if window is not None:
            planned = _glued(window, planned, current)
            if planned is None:
                again.append(read)
                continue
            plan = dataclasses.replace(plan, buffers=planned)
            STATS.windowed += 1
        kept = _keeps_values(read.masks, planned, current)
        same_frames = all(
            len(p[0]) == len(c[0]) and (p[0][0::2] == c[0][0::2]).all()
            for p, c in zip(planned, current, strict=True)
        )
        if same_frames:
            if not all(_same_bits(p, c) for p, c in zip(planned, current, strict=True)):
                _write_in_place(read.curves, planned)
                read.kept = kept
                done.append(read)
            else:
                PROBLEMS.pop(read.key, None)
                CACHE[read.key] = read.state
                _mark_fitted(read.key, read.state, tol, kept)
        elif modal:
            STATS.deferred += 1
            schedule_retry()
        else:
            structural.setdefault(id(fit_plan), (fit_plan, []))[1].append((plan, read))
        read.kept = kept
    for fit_plan, pairs in structural.values():
        subset = dataclasses.replace(fit_plan, plans=[plan for plan, _ in pairs])
        slerp_keys.write_slerp_keys([subset], fit)
        done.extend(read for _, read in pairs)
    actions = {}
    for read in done:
        action = read.owner.id_data.animation_data.action
        actions[action.name_full] = action
        PROBLEMS.pop(read.key, None)
        state = read_state(find_curves(read.owner.id_data, read.key[2]))
        CACHE[read.key] = state
        _mark_fitted(read.key, state, tol, read.kept)
        STATS.refits += 1
        written += 1
    for action in actions.values():
        action.update_tag()
    if again:
        written += _refit(again, modal, tol, schedule_retry, windowed=False)
    return written


def _mark_fitted(key, state, tol, kept):
    """The cached `state` is Live's fit at `tol` where the fit kept every animator key's value:
    its animator keys are then the keys it was fitted from, so a refit of them writes it again
    (a fit that moved a key's value by whole turns is followed by a whole refit)."""
    if kept:
        FITTED[key] = (state, tol)
    else:
        FITTED.pop(key, None)


def _keeps_values(masks, planned, current):
    """Every animator key of the current buffers (those `masks` does not flag) is a planned key
    with the same value bits."""
    for mask, (co, *_), (c_co, *_) in zip(masks, planned, current, strict=True):
        frames, values = co[0::2], co[1::2].view(np.int32)
        mine = ~mask
        wanted, bits = c_co[0::2][mine], c_co[1::2].view(np.int32)[mine]
        at = np.minimum(np.searchsorted(frames, wanted), len(frames) - 1)
        if not ((frames[at] == wanted) & (values[at] == bits)).all():
            return False
    return True


class _Window:
    """A set's window: per channel the mask of keys the plan reads as absent (GENERATED ones
    and those outside the window), and the frames of the keys it is glued at (None: the first
    or last animator key is in the window, which then holds that end as the whole does)."""

    __slots__ = ("masks", "lo", "hi")

    def __init__(self, masks, lo, hi):
        self.masks, self.lo, self.hi = masks, lo, hi


def _window(read, tol):
    """The _Window of a set whose cached state is Live's fit at `tol` (see the module doc), or
    None (refitted whole): no such state, no change found, or a window that is the whole."""
    old = CACHE.get(read.key)
    fitted = FITTED.get(read.key)
    if old is None or fitted is None or fitted[0] is not old or fitted[1] != tol:
        return None
    dirty = _changed_frames(old, read.state)
    if dirty is None:
        return None
    frames = [_state_frames(read.state, c) for c in range(len(read.curves))]
    mine = np.unique(np.concatenate([f[~m] for f, m in zip(frames, read.masks, strict=True)]))
    n = len(mine)
    if n < 2:
        return None
    # Segment j runs from key j to key j + 1; keys a and b are the last before and the first
    # after the changed frames; segments a - 1 to b change.
    a = int(np.searchsorted(mine, dirty[0], side="left")) - 1
    b = int(np.searchsorted(mine, dirty[1], side="right"))
    first, last = a - 2, b + 2
    lo = hi = None
    if first > 0:
        lo = mine[a - 1]
        # The window's samples on the whole's grid: both start on a quarter frame.
        grid = np.array([mine[0], mine[first]]) * sampling.SUBFRAMES
        if not (grid == np.round(grid)).all():
            return None
    else:
        first = 0
    if last < n - 1:
        hi = mine[b + 1]
    else:
        last = n - 1
    if lo is None and hi is None:
        return None
    start, end = mine[first], mine[last]
    masks = [m | (f < start) | (f > end) for f, m in zip(frames, read.masks, strict=True)]
    return _Window(masks, lo, hi)


def _state_frames(state, c):
    """The key frames (float64) of channel c of a live_cache state."""
    counts, floats, _ = state
    at = sum(n for n in counts[:c] if n > 0)
    n = counts[c]
    return floats[6 * at : 6 * at + 2 * n : 2].astype(np.float64)


def _changed_frames(old, new):
    """(first, last) frame of the keys (co, handles or interpolation) that differ between two
    live_cache states of one set, at their old and new frames; None where none differ or the
    channels keyed are not the same ones (a state lists absent channels with count -1)."""
    counts_old, counts_new = old[0], new[0]
    keyed = [n > 0 for n in counts_old]
    if keyed != [n > 0 for n in counts_new] or not any(keyed):
        return None
    found = []
    for state_old, state_new in ((old, new), (new, old)):
        for c in np.flatnonzero(keyed).tolist():
            rows, frames = _key_rows(state_old, c)
            others = {row.tobytes() for row in _key_rows(state_new, c)[0]}
            found.extend(
                f for row, f in zip(rows, frames, strict=True) if row.tobytes() not in others
            )
    if not found:
        return None
    return min(found), max(found)


def _key_rows(state, c):
    """Channel c of a live_cache state: one row of bits per key (co, handles, interpolation)
    and the key frames."""
    counts, floats, modes = state
    at = sum(n for n in counts[:c] if n > 0)
    n = counts[c]
    block = floats[6 * at : 6 * at + 6 * n].view(np.int32).reshape(3, n, 2)
    rows = np.column_stack([block.transpose(1, 0, 2).reshape(n, 6), modes[at : at + n]])
    return rows, _state_frames(state, c).tolist()


def _glued(window, planned, current):
    """Per channel the window's planned buffers between its glue keys and the current ones
    outside them: at the left glue key its left handle, at the right one its right handle and
    interpolation stay the curve's. None where a glue key is not a key of both with the same
    value bits (the chains of samples differ there: refit whole)."""
    out = []
    for (co, modes, left, right), (c_co, c_modes, c_left, c_right) in zip(
        planned, current, strict=True
    ):
        frames, c_frames = co[0::2], c_co[0::2]
        take = np.ones(len(modes), dtype=bool)
        before = np.zeros(len(c_modes), dtype=bool)
        after = np.zeros(len(c_modes), dtype=bool)
        glue = []
        for frame, side in ((window.lo, 0), (window.hi, 1)):
            if frame is None:
                continue
            i = np.flatnonzero(frames == np.float32(frame))
            j = np.flatnonzero(c_frames == np.float32(frame))
            if len(i) != 1 or len(j) != 1:
                return None
            i, j = int(i[0]), int(j[0])
            if co[2 * i + 1].view(np.int32) != c_co[2 * j + 1].view(np.int32):
                return None
            glue.append((i, j, side))
            if side == 0:
                take &= frames >= frames[i]
                before = c_frames < c_frames[j]
            else:
                take &= frames <= frames[i]
                after = c_frames > c_frames[j]
        modes, left, right = modes.copy(), left.copy(), right.copy()
        for i, j, side in glue:
            if side == 0:
                left[2 * i : 2 * i + 2] = c_left[2 * j : 2 * j + 2]
            else:
                right[2 * i : 2 * i + 2] = c_right[2 * j : 2 * j + 2]
                modes[i] = c_modes[j]
        pairs = np.repeat(take, 2)
        c_before, c_after = np.repeat(before, 2), np.repeat(after, 2)
        out.append(
            (
                np.concatenate([c_co[c_before], co[pairs], c_co[c_after]]),
                np.concatenate([c_modes[before], modes[take], c_modes[after]]),
                np.concatenate([c_left[c_before], left[pairs], c_left[c_after]]),
                np.concatenate([c_right[c_before], right[pairs], c_right[c_after]]),
            )
        )
    return out


def _promote_edited(curves, types, old):
    """GENERATED keys whose frame (its bits) is not a key frame of the cached state `old` on
    their channel, or whose value differs from the cached one there (beyond float32 rounding,
    _same_key), become KEYFRAME keys (in the curves and in `types`); returns those
    keyframe points. Without a cached state (a file just opened) no key is promoted."""
    promoted = []
    if old is None:
        return promoted
    counts, floats, _ = old
    at = 0
    for c, curve in enumerate(curves):
        n = counts[c] if c < len(counts) else -1
        known = {}
        if n > 0:
            co = floats[6 * at : 6 * at + 2 * n].reshape(n, 2)
            known = dict(zip(co[:, 0].view(np.int32).tolist(), co[:, 1].tolist(), strict=True))
            at += n
        kinds = types[c]
        if GENERATED_TYPE not in kinds:
            continue
        now = _buffers(curve)[0].reshape(-1, 2)
        frames = now[:, 0].view(np.int32).tolist()
        if n == len(now) and n > 0 and _moved_together(co[:, 0], now[:, 0]):
            # Every key of the channel moved by one time offset (a shift of all keys): each key
            # is compared with the one it was, by index.
            frames = co[:, 0].view(np.int32).tolist()
        points = curve.keyframe_points
        for i, kind in enumerate(kinds):
            if kind == GENERATED_TYPE and not _same_key(known.get(frames[i]), now[i, 1]):
                points[i].type = "KEYFRAME"
                kinds[i] = "KEYFRAME"
                promoted.append(points[i])
    return promoted


def _moved_together(old_frames, frames):
    """Every key frame of `frames` is the one of `old_frames` at its index moved by one and the
    same non-zero offset (float32, as Blender stores them)."""
    offsets = frames - old_frames
    return bool(offsets[0] != 0 and (offsets == offsets[0]).all())


# A GENERATED key's value read again within this (relative, at least 1e-6 absolute) is the one
# Live wrote: tools that rewrite every key (the Euler filter, in float32) leave it a few float32
# steps off, which no animator's edit is.
_SAME_VALUE = 1e-6


def _same_key(written, value):
    """The value `value` is the value `written` at the same frame (None: no key there)."""
    if written is None:
        return False
    return abs(float(value) - written) <= _SAME_VALUE * max(1.0, abs(written))


def _planned(plan):
    """Per channel of a keys.Plan: float32 co, int32 interpolation, float32 handle_left and
    handle_right buffers (every fitted plan has explicit handles)."""
    if plan.buffers is not None:
        return [tuple(np.asarray(b) for b in buffers) for buffers in plan.buffers]
    label = f"{owner_label(plan.owner)}: {plan.channels.data_path}"
    return [
        keys._key_buffers(f, v, m, label, h)
        for f, v, m, h in zip(
            plan.frames, plan.values, plan.interpolation, plan.handles, strict=True
        )
    ]


def _buffers(curve):
    """co, interpolation, handle_left, handle_right of the curve's keys, as _planned gives."""
    points = curve.keyframe_points
    n = len(points)
    out = []
    for name in ATTRS:
        buffer = np.empty(2 * n, dtype=np.float32)
        points.foreach_get(name, buffer)
        out.append(buffer)
    modes = np.empty(n, dtype=np.int32)
    points.foreach_get("interpolation", modes)
    return out[0], modes, out[1], out[2]


def _same_bits(planned, current):
    return all(
        np.asarray(a).tobytes() == np.asarray(b, dtype=np.asarray(a).dtype).tobytes()
        for a, b in zip(planned, current, strict=True)
    )


def _write_in_place(curves, planned):
    """Write planned keys at the frames the curves hold: no key added, removed or reordered
    (a transform in progress keeps its keys), FREE handle types where they are not."""
    for curve, (co, modes, left, right) in zip(curves, planned, strict=True):
        points = curve.keyframe_points
        for point in points:
            if point.handle_left_type != "FREE":
                point.handle_left_type = "FREE"
            if point.handle_right_type != "FREE":
                point.handle_right_type = "FREE"
        points.foreach_set("co", np.ascontiguousarray(co, dtype=np.float32))
        points.foreach_set("interpolation", np.ascontiguousarray(modes, dtype=np.int32))
        points.foreach_set("handle_left", np.ascontiguousarray(left, dtype=np.float32))
        points.foreach_set("handle_right", np.ascontiguousarray(right, dtype=np.float32))
        curve.update()
