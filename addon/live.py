"""Live slerp keys: the managed quaternion owners are refitted (slerp_keys) whenever their keys
change, so the animator's own keys keep playing slerp while they are edited.

The switch is plain data in the file: an ID property on the action, `action["orientkit_live"]`,
a string of one line per managed channel set, `<slot identifier>\\t<data path>` (the slot
identifier is empty where actions have no slots, Blender 3.x-4.3; an empty one matches every
slot). Objects are managed by `rotation_quaternion`, pose bones by
`pose.bones["<name>"].rotation_quaternion`. A slotted action shared by several owners keeps one
line per slot, so each slot is switched on its own. Undo, save and load carry the switch with
the action; without the add-on the curves are ordinary F-curves that play what was last fitted.

A persistent `depsgraph_update_post` handler does the work:
- it returns at once unless the update touched an action (`depsgraph.id_type_updated`);
- per managed channel set it reads co, handles and interpolation of its four F-curves
  (`foreach_get`, one buffer per attribute and F-curve) and compares them with the cache
  (numpy); only sets that differ are refitted, each as a whole (every segment of the owner,
  not only those next to the changed keys: this version's simplification);
- the cache is then read back from what was written, so the update its own writes cause sees
  no change and writes nothing; a flag guards against re-entry besides;
- a refit that adds keys (a missing channel key or a GENERATED key) waits while a modal
  operator runs (`Window.modal_operators`, where Blender has it) and is retried by a timer;
  value-only refits run during a drag;
- bad input (zero or non-finite keys, a non-quaternion owner, a missing channel, a linked
  action, an action nobody uses) writes nothing for that set: the problem is printed once and
  kept in `PROBLEMS` (the sidebar shows the latest), and the other sets are still refitted.
It never calls `view_layer.update()`; it tags the actions it wrote (`ID.update_tag`) so the
next evaluation plays them. After file load and add-on enable every managed set is refitted (the
fit is a pure function of the keys: idempotent). The mathematics is slerp_keys' (native).
"""

import math

import bpy
import numpy as np

from . import fcurves, native, slerp_keys
from .bake import DEFAULT_TOLERANCE_DEG
from .fcurves import owner_label

PROPERTY = "orientkit_live"
DATA_PROP = "rotation_quaternion"
# The tolerance of live refits: slerp_keys' default (no key added up to 179 degrees between
# keys).
TOLERANCE = math.radians(DEFAULT_TOLERANCE_DEG)


class Stats:
    """What the handler did since the add-on was enabled (tests and the sidebar read it)."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.calls = 0  # handler calls that touched an action
        self.refits = 0  # channel sets refitted and written
        self.deferred = 0  # structural refits postponed while a modal operator ran
        self.skipped = 0  # channel sets left alone for bad input


STATS = Stats()
# (action name, slot, data path) -> the problem last found there (printed once).
PROBLEMS = {}
LAST_PROBLEM = [""]

_cache = {}  # (action name, slot, data path) -> tuple of per-F-curve state arrays
_busy = [False]
_retry_pending = [False]


# --- the switch ---


def entries(action):
    """The managed (slot identifier, data path) pairs of an action, in stored order."""
    text = action.get(PROPERTY) if action is not None else None
    if not isinstance(text, str) or not text:
        return []
    out = []
    for line in text.split("\n"):
        slot, _, path = line.rpartition("\t")
        if path:
            out.append((slot, path))
    return out


def _store(action, pairs):
    if pairs:
        action[PROPERTY] = "\n".join(f"{slot}\t{path}" for slot, path in pairs)
    elif PROPERTY in action:
        del action[PROPERTY]


def _slot_identifier(id_):
    anim_data = id_.animation_data
    slot = getattr(anim_data, "action_slot", None) if anim_data is not None else None
    return slot.identifier if slot is not None else ""


def owner_entry(owner):
    """(action, slot identifier, data path) of the owner's quaternion channels, or None when
    it has no action."""
    action = fcurves.assigned_action(owner.id_data)
    if action is None:
        return None
    path = fcurves.rotation_channels(owner, "QUATERNION").data_path
    return action, _slot_identifier(owner.id_data), path


def _matches(stored_slot, slot):
    return stored_slot == slot or not stored_slot


def is_live(owner):
    entry = owner_entry(owner)
    if entry is None:
        return False
    action, slot, path = entry
    return any(p == path and _matches(s, slot) for s, p in entries(action))


def set_live(owner, on):
    """Switch the owner on or off (the switch only: turning on does not fit)."""
    entry = owner_entry(owner)
    if entry is None:
        return False
    action, slot, path = entry
    pairs = [(s, p) for s, p in entries(action) if not (p == path and _matches(s, slot))]
    if on:
        pairs.append((slot, path))
    _store(action, pairs)
    for key in [k for k in _cache if k[0] == action.name_full and k[2] == path]:
        del _cache[key]
    if on:
        remember(owner)
    return True


# --- the cache ---


def _state(curves):
    """co, handles and interpolation of the F-curves: (key counts, one float32 buffer of every
    curve's co, handle_left and handle_right, one int32 buffer of their interpolations), each
    curve read by foreach_get into its own slices."""
    counts = tuple(-1 if c is None else len(c.keyframe_points) for c in curves)
    keys = sum(max(n, 0) for n in counts)
    floats = np.empty(6 * keys, dtype=np.float32)
    modes = np.empty(keys, dtype=np.int32)
    at = 0
    for curve, n in zip(curves, counts, strict=True):
        if n <= 0:
            continue
        points = curve.keyframe_points
        base = 6 * at
        for k, name in enumerate(("co", "handle_left", "handle_right")):
            points.foreach_get(name, floats[base + 2 * n * k : base + 2 * n * (k + 1)])
        points.foreach_get("interpolation", modes[at : at + n])
        at += n
    return counts, floats, modes


def _same(a, b):
    return (
        a is not None
        and b is not None
        and a[0] == b[0]
        and np.array_equal(a[1], b[1])
        and np.array_equal(a[2], b[2])
    )


def _curves(action_id, path):
    collection = fcurves.fcurve_collection(action_id)
    if collection is None:
        return [None] * 4
    return [collection.find(path, index=i) for i in range(4)]


def remember(owner):
    """Cache the owner's current curves as fitted (what the operator just wrote)."""
    entry = owner_entry(owner)
    if entry is not None:
        action, slot, path = entry
        _cache[(action.name_full, slot, path)] = _state(_curves(owner.id_data, path))


# --- the handler's work ---


def _owner_of(id_, path):
    if path == DATA_PROP:
        return id_
    prefix = path[: -len("." + DATA_PROP)]
    try:
        return id_.path_resolve(prefix)
    except ValueError:
        return None


def managed_sets():
    """Every managed channel set: (key, owner or None, id or None, action), the owner being the
    first ID (or its pose bone) that plays the set; None when nobody uses the action's slot."""
    users = {}
    for id_ in bpy.data.objects:
        action = fcurves.assigned_action(id_)
        if action is not None and PROPERTY in action:
            users.setdefault(action.name_full, []).append(id_)
    sets = []
    for action in bpy.data.actions:
        for slot, path in entries(action):
            found = None
            for id_ in users.get(action.name_full, ()):
                used_slot = _slot_identifier(id_)
                if _matches(slot, used_slot):
                    found = (id_, used_slot)
                    break
            if found is None:
                sets.append(((action.name_full, slot, path), None, None, action))
                continue
            id_, used_slot = found
            sets.append(((action.name_full, used_slot, path), _owner_of(id_, path), id_, action))
    return sets


def _problem(key, message):
    STATS.skipped += 1
    if PROBLEMS.get(key) != message:
        PROBLEMS[key] = message
        LAST_PROBLEM[0] = message
        print(f"orientkit live: {message}; nothing written")


def modal_running():
    """True while a modal operator (a transform drag) runs in any window; False where Blender
    does not list them (Window.modal_operators is 4.2+)."""
    wm = getattr(bpy.context, "window_manager", None)
    if wm is None:
        return False
    return any(len(getattr(window, "modal_operators", ())) for window in wm.windows)


def refit(force=False):
    """Refit every managed set whose curves differ from the cache (force: every set); returns
    the number written. Never raises."""
    if _busy[0]:
        return 0
    module, error = native.load()
    if module is None:
        LAST_PROBLEM[0] = error
        return 0
    _busy[0] = True
    written = 0
    try:
        try:
            sets = managed_sets()
        except Exception as ex:  # noqa: BLE001 - e.g. bpy.data not readable yet
            print(f"orientkit live: the managed owners could not be read ({ex})")
            return 0
        live_keys = set()
        modal = None
        for key, owner, id_, action in sets:
            live_keys.add(key)
            try:
                if owner is None:
                    _problem(
                        key,
                        f"{action.name_full}: no owner plays {key[2]} ({key[1] or 'the action'})",
                    )
                    continue
                curves = _curves(id_, key[2])
                state = _state(curves)
                if not force and _same(state, _cache.get(key)):
                    continue
                if modal is None:
                    modal = modal_running()
                done = _refit_one(key, owner, state, modal)
                written += done
            except Exception as ex:  # noqa: BLE001 - one owner's failure never stops the rest
                _problem(key, f"{key[0]}: {key[2]}: {ex}")
        for table in (_cache, PROBLEMS):
            for key in [k for k in table if k not in live_keys]:
                del table[key]
        if not PROBLEMS:
            LAST_PROBLEM[0] = ""
    finally:
        _busy[0] = False
    return written


def _refit_one(key, owner, state, modal):
    label = owner_label(owner)
    fit = slerp_keys.SlerpSummary()
    try:
        plans = slerp_keys.plan_slerp_keys([owner], TOLERANCE, fit)
    except ValueError as ex:
        _cache[key] = state  # printed once; a new edit is looked at again
        _problem(key, str(ex))
        return 0
    if not plans:
        _cache[key] = state
        reasons = "; ".join(fit.skipped) or f"{label}: nothing to fit"
        _problem(key, reasons)
        return 0
    if modal and (fit.keys_added or fit.channel_keys):
        STATS.deferred += 1
        _schedule_retry()
        return 0
    slerp_keys.write_slerp_keys(plans, fit)
    owner.id_data.animation_data.action.update_tag()
    PROBLEMS.pop(key, None)
    _cache[key] = _state(_curves(owner.id_data, key[2]))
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


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, depsgraph):
    if _busy[0] or not depsgraph.id_type_updated("ACTION"):
        return
    STATS.calls += 1
    refit()


@bpy.app.handlers.persistent
def on_load(*_args):
    _cache.clear()
    PROBLEMS.clear()
    refit(force=True)


def _refit_after_enable():
    try:
        refit(force=True)
    except Exception as ex:  # noqa: BLE001 - never a traceback from a timer
        print(f"orientkit live: {ex}")
    return None


_HANDLERS = (
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.load_post, on_load),
)


def register():
    for handlers, handler in _HANDLERS:
        # A reload of the add-on leaves no earlier copy of a handler behind.
        for old in [
            h
            for h in handlers
            if getattr(h, "__name__", "") == handler.__name__
            and getattr(h, "__module__", "") == handler.__module__
        ]:
            handlers.remove(old)
        handlers.append(handler)
    STATS.reset()
    if isinstance(bpy.data, bpy.types.BlendData):
        refit(force=True)
    else:  # bpy.data is not readable while Blender starts and enables add-ons: just after
        bpy.app.timers.register(_refit_after_enable, first_interval=0.0)


def unregister():
    for handlers, handler in _HANDLERS:
        if handler in handlers:
            handlers.remove(handler)
    _cache.clear()
    PROBLEMS.clear()
