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

A set whose curves hold Live's fit of its keys is refitted over a window of its animator's keys
around the keys that changed, glued to the keys it holds outside: bit for bit the whole refit of
the same keys (live_window); elsewhere whole.

A refit whose key frames are those the curves hold already writes in place (co, handles and
interpolation by foreach_set, no key added or removed), so it may run while a transform is modal.
One that adds or removes keys waits while a modal operator runs (`modal_running`) and is retried
by the caller's timer. A fit that equals what the curves hold writes nothing (a file opened, an
undo to a fitted state), so refits are idempotent.
"""

import dataclasses

import numpy as np

from . import fcurves, keys, live_window, slerp_fit, slerp_keys
from .fcurves import owner_label
from .live_cache import ATTRS, CACHE, PROBLEMS, STATS, find_curves, problem, read_state
from .slerp_keys import GENERATED_TYPE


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
            live_window.FITTED.pop(read.key, None)
            problem(read.key, str(ex))
    return written


def fits_of_keys(plans):
    """The labels of the Euler and axis-angle owners of Slerp Keys' `plans` (made at Live's
    tolerance, not written yet) whose write is Live's fit of their animator keys, the curves a
    refit of those keys writes again, and keeps every key's value (live_window's windows are
    glued to such curves only): no GENERATED key is read (a refit reads those as absent), every
    key's value bits are planned at its frame (keeps_values), and the fit did not keep every
    keyed turn (slerp_fit's every_spin: always refitted whole)."""
    labels = set()
    for fit_plan in plans:
        if not isinstance(fit_plan, slerp_fit.FitPlan):
            continue
        for plan in fit_plan.plans:
            label = owner_label(plan.owner)
            if label in (fit_plan.every_spin or ()):
                continue
            if any(GENERATED_TYPE in kinds.values() for kinds in fit_plan.types[label]):
                continue
            curves = fcurves.find_fcurves(plan.channels)
            if not all(c is not None and len(c.keyframe_points) for c in curves):
                continue
            masks = [np.zeros(len(c.keyframe_points), dtype=bool) for c in curves]
            if live_window.keeps_values(masks, _planned(plan), [_buffers(c) for c in curves]):
                labels.add(label)
    return labels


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
    windows = {read.label: live_window.window(read, tol) if windowed else None for read in reads}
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
            live_window.FITTED.pop(read.key, None)
            problem(read.key, "; ".join(fit.skipped) or f"{read.label}: nothing to fit")
            continue
        fit_plan, plan = found
        planned = _planned(plan)
        current = [_buffers(c) for c in read.curves]
        # A fit with every keyed turn kept is the owner's choice as a whole (slerp_fit): never
        # glued, and no window is glued to it.
        every_spin = read.label in (fit_plan.every_spin or ())
        if window is not None and every_spin:
            again.append(read)
            continue
        if window is not None:
            planned = live_window.glued(window, planned, current)
            if planned is None:
                again.append(read)
                continue
            plan = dataclasses.replace(plan, buffers=planned)
            STATS.windowed += 1
        kept = not every_spin and live_window.keeps_values(read.masks, planned, current)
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
                live_window.mark_fitted(read.key, read.state, tol, kept)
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
        live_window.mark_fitted(read.key, state, tol, read.kept)
        STATS.refits += 1
        written += 1
    for action in actions.values():
        action.update_tag()
    if again:
        written += _refit(again, modal, tol, schedule_retry, windowed=False)
    return written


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
    """Per channel of a keys.Plan: float32 co, keys.INTERPOLATION_DTYPE interpolation, float32
    handle_left and handle_right buffers (every fitted plan has explicit handles)."""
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
    modes = np.empty(n, dtype=keys.INTERPOLATION_DTYPE)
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
        points.foreach_set(
            "interpolation", np.ascontiguousarray(modes, dtype=keys.INTERPOLATION_DTYPE)
        )
        points.foreach_set("handle_left", np.ascontiguousarray(left, dtype=np.float32))
        points.foreach_set("handle_right", np.ascontiguousarray(right, dtype=np.float32))
        curve.update()
