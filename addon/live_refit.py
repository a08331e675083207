"""Live's refit: the managed sets whose curves differ from the cache are refitted, in one
batched native slerp_keys call where their four channels share key frames and interpolation, else
through slerp_keys' plan (see live.py for the whole design)."""

import bpy
import numpy as np

from . import fcurves, keys, native, slerp_keys
from .fcurves import owner_label
from .live_cache import (
    BUSY,
    CACHE,
    LAST_PROBLEM,
    LAYOUTS,
    PROBLEMS,
    STATS,
    Window,
    channel_curves,
    find_curves,
    keys_of_many,
    modal_running,
    problem,
    read_changed,
    read_state,
    shifted,
    tolerance,
    whole,
    windows_of,
)
from .live_fitted import refit_fitted
from .live_switch import IDLE, is_quaternion_path, managed_sets, owner_of_set
from .live_write import write_fast_many

_retry_pending = [False]


class _Changed:
    """One managed set to refit: its F-curves, what they hold now and the keys to refit."""

    __slots__ = ("key", "owner", "id_", "action", "curves", "state", "keys", "window")

    def __init__(self, key, owner, id_, action, curves, state):
        self.key, self.owner, self.id_, self.action = key, owner, id_, action
        self.curves, self.state = curves, state
        self.keys = None  # (f, m) where the fast path applies
        self.window = None


def refit(force=False, scene=None, actions=None):
    """Refit every managed set whose curves differ from the cache (force: every set; actions:
    only the sets of the actions of these names); returns the number written. Never raises.
    A refit fits keys in their action's own time, so an action in NLA tweak mode is refitted
    too (fcurves.keys_in_action_time)."""
    with fcurves.keys_in_action_time():
        return _refit(force, scene, actions)


def _refit(force, scene, actions):
    if BUSY[0]:
        return 0
    module, error = native.load()
    if module is None:
        LAST_PROBLEM[0] = error
        return 0
    BUSY[0] = True
    written = 0
    try:
        try:
            sets = managed_sets(actions)
        except Exception as ex:  # noqa: BLE001 - e.g. bpy.data not readable yet
            print(f"orientkit live: the managed owners could not be read ({ex})")
            return 0
        live_keys = set()
        changed = []
        for key, owner, id_, action, curves, state in _read_sets(sets, force):
            live_keys.add(key)
            if curves is None:
                continue
            if not force and key not in PROBLEMS and shifted(CACHE.get(key), state):
                # Every key moved by one time offset: the curves hold the shifted fit already.
                CACHE[key] = state
                STATS.shifted += 1
                continue
            try:
                owner = owner_of_set(key, owner, id_)
                if owner is None:
                    problem(key, f"{action.name_full}: no owner plays {key[2]}")
                    continue
                changed.append(_Changed(key, owner, id_, action, curves, state))
            except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
                problem(key, f"{key[0]}: {key[2]}: {ex}")
        if changed:
            try:
                written = _refit_changed(changed, force, tolerance(scene))
            except Exception as ex:  # noqa: BLE001 - the handler never raises
                LAST_PROBLEM[0] = f"orientkit live: the refit failed ({ex})"
                print(LAST_PROBLEM[0])
        if actions is None:
            for table in (CACHE, PROBLEMS):
                for key in [k for k in table if k not in live_keys]:
                    del table[key]
            tables = {(k[0], k[1]) for k in live_keys}
            for table in [t for t in LAYOUTS if t not in tables]:
                del LAYOUTS[table]
        if not PROBLEMS:
            LAST_PROBLEM[0] = ""
    finally:
        BUSY[0] = False
    return written


def _read_sets(sets, force):
    """Per managed set: (key, owner, id, action, curves, state), curves and state None where
    the set is left alone (it holds what the cache holds, only NLA strips play it, or a problem
    was reported). The sets
    of one action's slot are read in one pass (live_cache.read_changed)."""
    tables = _channel_tables(sets)
    out = []
    groups = {}
    for key, owner, id_, action in sets:
        row = [key, owner, id_, action, None, None]
        out.append(row)
        if owner is IDLE:
            continue
        if owner is None:
            problem(key, f"{action.name_full}: no owner plays {key[2]} ({key[1] or 'the action'})")
            continue
        table = tables[(key[0], key[1])]
        if isinstance(table, Exception):
            problem(key, f"{key[0]}: {key[2]}: {table}")
            continue
        groups.setdefault((key[0], key[1]), []).append((row, table[key[2]]))
    for table_key, group in groups.items():
        curve_sets = [curves for _row, curves in group]
        cached = [None] * len(group) if force else [CACHE.get(row[0]) for row, _ in group]
        try:
            states = read_changed(table_key, curve_sets, cached)
        except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
            for row, _curves in group:
                problem(row[0], f"{row[0][0]}: {row[0][2]}: {ex}")
            continue
        for (row, curves), state in zip(group, states, strict=True):
            if state is not None:
                row[4], row[5] = curves, state
    return out


def _channel_tables(sets):
    """Per (action, slot) of the sets that have an owner: live_cache.channel_curves of their
    paths in the F-curves their ID plays, or the exception reading them raised."""
    paths = {}
    for key, owner, id_, _action in sets:
        if owner is not None and owner is not IDLE:
            paths.setdefault((key[0], key[1]), (id_, []))[1].append(key[2])
    tables = {}
    for table_key, (id_, wanted) in paths.items():
        try:
            tables[table_key] = channel_curves(fcurves.fcurve_collection(id_), wanted)
        except Exception as ex:  # noqa: BLE001 - reported per set by the caller
            tables[table_key] = ex
    return tables


def _refit_changed(changed, force, tol):
    """Refit the changed sets: those whose four channels share their key frames and
    interpolation in one batched native call over the keys next to their changes (the fast
    path), the others one by one through slerp_keys' plan (missing channel keys, GENERATED
    keys, bad input and its reports)."""
    written = 0
    slow = []
    fast = []
    states = {}
    found_all = keys_of_many(
        [item.state if is_quaternion_path(item.key[2]) else None for item in changed]
    )
    for item, found in zip(changed, found_all, strict=True):
        try:
            reason = None if found is None else _fast_skip_reason(item, states)
        except Exception as ex:  # noqa: BLE001
            problem(item.key, f"{item.key[0]}: {item.key[2]}: {ex}")
            continue
        if found is None or reason is not None:
            slow.append(item)
            continue
        item.keys = found
        fast.append(item)
    if force:
        windows = [None] * len(fast)
    else:
        windows = windows_of([CACHE.get(item.key) for item in fast], [item.keys for item in fast])
    for item, window in zip(fast, windows, strict=True):
        # None: refitted whole (forced, no comparable cache, or only key counts differ)
        item.window = whole(item.keys[1].shape[1]) if window is None else window
    modal = None
    done = []
    if fast:
        results, rejected = _fast_fit(fast, tol)
        slow.extend(rejected)
        extend = [item for item, fitted in results if fitted == _EXTEND]
        done = [(item, fitted) for item, fitted in results if isinstance(fitted, tuple)]
        for item in extend:
            # The whole set, its changed keys' handle types still checked (write_fast).
            w = item.window
            item.window = Window(0, item.keys[1].shape[1], w.first, w.end, w.check, whole=True)
        if extend:
            results, rejected = _fast_fit(extend, tol)
            slow.extend(rejected)
            done += [(item, fitted) for item, fitted in results if isinstance(fitted, tuple)]
    touched = {}
    for item in write_fast_many(done):
        touched[item.action.name_full] = item.action
        written += 1
    fitted = [item for item in slow if not is_quaternion_path(item.key[2])]
    if fitted:
        modal = modal_running()
        try:
            written += refit_fitted(
                [(item.key, item.owner, item.state) for item in fitted],
                modal,
                tol,
                _schedule_retry,
            )
        except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
            for item in fitted:
                problem(item.key, f"{item.key[0]}: {item.key[2]}: {ex}")
    for item in slow:
        if not is_quaternion_path(item.key[2]):
            continue
        try:
            if modal is None:
                modal = modal_running()
            written += _refit_one(item.key, item.owner, item.state, modal, tol)
        except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
            problem(item.key, f"{item.key[0]}: {item.key[2]}: {ex}")
    for action in touched.values():
        action.update_tag()
    return written


def _fast_skip_reason(item, states):
    """Why a set whose keys the fast path could fit still goes through the plan (which
    reports it): F-curve modifiers other than Cycles, or anything fcurves.skip_reason finds
    (`states`: the IDs' fcurves.IdState, read once per ID)."""
    for curve in item.curves:
        if any(m.type != "CYCLES" for m in curve.modifiers):
            return "modifiers"
    channels = fcurves.rotation_channels(item.owner, "QUATERNION")
    name = item.id_.name_full
    if name not in states:
        states[name] = fcurves.IdState(item.id_)
    return fcurves.skip_reason(channels, item.curves, states[name])


_BEZIER = keys.INTERPOLATION["BEZIER"]
_CONSTANT = keys.INTERPOLATION["CONSTANT"]
_EXTEND = "extend"


def _span(item):
    return item.keys[1].shape[1], item.window.lo, item.window.hi


def _fast_fit(items, tol):
    """One native slerp_keys call over the windows of `items`: per item its result rows, None
    (bad keys: reported) or "extend" (the window's last key was negated, which changes the
    segment after it: refit the whole set); items whose fit inserts keys are returned to go
    through the plan."""
    ok = native.orientkit_native
    bad_items = []
    # The windows of one span [lo, hi) of one key count are packed together (stacked arrays).
    items = sorted(items, key=_span)
    while True:
        times, quats, modes, offsets = [], [], [], [0]
        at = 0
        while at < len(items):
            span = _span(items[at])
            end = at + 1
            while end < len(items) and _span(items[end]) == span:
                end += 1
            _n, lo, hi = span
            run = items[at:end]
            f = np.stack([item.keys[0][:, 0, lo:hi] for item in run])  # (sets, 4, keys, 2) co
            times.append(f[:, 0, :, 0].ravel())
            quats.append(f[:, :, :, 1].transpose(0, 2, 1).reshape(-1, 4))
            modes.append(np.stack([item.keys[1][0, lo:hi] for item in run]).ravel())
            offsets.extend((offsets[-1] + (hi - lo) * np.arange(1, len(run) + 1)).tolist())
            at = end
        if not items:
            return [], bad_items
        modes = np.concatenate(modes)
        slerp_flags = modes == _BEZIER
        try:
            result = ok.slerp_keys(
                np.concatenate(times).astype(np.float64),
                np.concatenate(quats).astype(np.float64),
                slerp=slerp_flags,
                keep_sign=(modes != _BEZIER) & (modes != _CONSTANT),
                tolerance=tol,
                min_spacing=keys.KEY_MERGE_FRAMES,
                offsets=np.asarray(offsets, dtype=np.int64),
            )
        except ValueError as ex:
            owner = getattr(ex, "owner", None)
            if owner is None:
                raise
            # Bad keys: the plan reads the owner again and reports them by its own keys.
            bad_items.append(items[owner])
            items = items[:owner] + items[owner + 1 :]
            continue
        break
    out, rejected = [], bad_items
    for j, item in enumerate(items):
        a, b = int(result.offsets[j]), int(result.offsets[j + 1])
        k0, k1 = offsets[j], offsets[j + 1]
        lo, hi = item.window.lo, item.window.hi
        n = item.keys[1].shape[1]
        if (result.source[a:b] < 0).any():
            rejected.append(item)
            out.append((item, None))
        elif hi < n and result.flipped[k1 - 1]:
            out.append((item, _EXTEND))
        else:
            out.append((item, (result, a, b, k0, k1)))
    return out, rejected


def _refit_one(key, owner, state, modal, tol):
    label = owner_label(owner)
    fit = slerp_keys.SlerpSummary()
    try:
        plans = slerp_keys.plan_slerp_keys([owner], tol, fit, quaternion_only=True)
    except ValueError as ex:
        CACHE[key] = state  # printed once; a new edit is looked at again
        problem(key, str(ex))
        return 0
    if not plans:
        CACHE[key] = state
        reasons = "; ".join(fit.skipped) or f"{label}: nothing to fit"
        problem(key, reasons)
        return 0
    if modal and (fit.keys_added or fit.channel_keys):
        STATS.deferred += 1
        _schedule_retry()
        return 0
    slerp_keys.write_slerp_keys(plans, fit)
    owner.id_data.animation_data.action.update_tag()
    PROBLEMS.pop(key, None)
    CACHE[key] = read_state(find_curves(owner.id_data, key[2]))
    STATS.refits += 1
    return 1


def _schedule_retry():
    if _retry_pending[0] or bpy.app.background:
        return
    _retry_pending[0] = True
    bpy.app.timers.register(_retry, first_interval=0.2)


def _retry():
    if modal_running():
        return 0.2
    _retry_pending[0] = False
    refit()
    return None
