"""Live slerp keys: the managed owners are refitted (slerp_keys) whenever their keys change, so
the animator's own keys keep playing slerp while they are edited. Quaternion owners get slerp
handles (below); Euler (every order) and axis-angle owners are fitted with GENERATED keys
(live_fitted, which states what happens to those keys).

Modules: live (this one: the handlers and their registration), live_switch (the switch in the
file), live_cache (session state, the cache and change detection), live_refit (the refit of
changed sets), live_write (the quaternion fast path's writes), live_fitted (Euler, axis-angle).

The switch is plain data in the file: an ID property on the action, `action["orientkit_live"]`,
a string of one line per managed channel set, `<slot identifier>\\t<data path>` (the slot
identifier is empty where actions have no slots, Blender 3.x-4.3; an empty one matches every
slot). Objects are managed by the data path of their rotation mode (`rotation_quaternion`,
`rotation_euler`, `rotation_axis_angle`), pose bones by `pose.bones["<name>"].<that>`. A
slotted action shared by several owners keeps one line per slot, so each slot is switched on
its own. Undo, save and load carry the switch with the action; without the add-on the curves
are ordinary F-curves that play what was last fitted.

A persistent `depsgraph_update_post` handler does the work:
- it returns at once unless the update touched a managed action (`depsgraph.id_type_updated`,
  then the actions among `depsgraph.updates`, and the managed actions an updated object stopped
  playing);
- per managed channel set of those actions it reads co, handles and interpolation of its
  F-curves (`foreach_get`, one call per attribute and F-curve, every set of an action's slot in
  one pass into buffers kept between updates) and compares them with the cache; only sets that
  differ are refitted, and of those only the segments next to the keys that differ (one key
  more on either side), the sets of one key count compared together;
- quaternion sets whose four channels share key frames and interpolation are refitted
  together, in one native slerp_keys call over their windows, and written with one
  foreach_set of co and of each handle side per F-curve; a handle type is read and set key by
  key only on changed keys whose handles did not move with them (a new key, a type changed),
  since Blender 3.4 ignores foreach_set on handle types. Other quaternion sets (missing
  channel keys, GENERATED keys to add, modifiers, locked or linked data, bad keys) go through
  slerp_keys' plan, which reports them;
  Euler and axis-angle sets are refitted in one plan (live_fitted), each over a window of
  keys next to its changes where its cache holds Live's fit of its keys (live_window), else
  whole;
- the cache then holds what was written (read back after a whole refit), so the update its
  own writes cause sees no change and writes nothing; a flag guards against re-entry besides;
- a refit that adds keys (a missing channel key or a GENERATED key) waits while a modal
  operator runs (`Window.modal_operators`, where Blender has it) and is retried by a timer;
  value-only refits run during a drag;
- bad input (zero or non-finite keys, a rotation mode that does not play the managed channels,
  a missing channel, a linked action, an action nobody uses) writes nothing for that set: the
  problem is printed once and kept in `PROBLEMS` (the sidebar shows the latest), and the other
  sets are still refitted.
Edits by Blender's own tools (handle drags, Smooth, Decimate, Clean, Handle Type, Interpolation
Mode, the Euler filter, keying sets, auto-keying) are edits like any other: the refit that
follows writes the handles of managed curves again (the sidebar says they belong to orientkit).
An action in NLA tweak mode is refitted too: the fit reads and writes its keys in the action's
own time (fcurves.keys_in_action_time).
Refits use the scene's Tolerance (`Scene.orientkit.tolerance`). It never calls
`view_layer.update()`; it tags the actions it wrote (`ID.update_tag`) so the next evaluation
plays them. After file load and add-on enable every managed set is refitted whole, after undo
and redo every quaternion set is compared with the cache and every Euler and axis-angle set
refitted whole (the fit is a pure function of the animator's keys: idempotent). The mathematics
is slerp_keys' (native).
"""

import bpy

from . import fcurves
from .live_cache import (
    BUSY,
    CACHE,
    LAST_PROBLEM,
    PLAYERS,
    PROBLEMS,
    STATS,
    modal_running,
    tolerance,
)
from .live_fitted import fits_of_keys
from .live_refit import refit
from .live_switch import (
    PROPERTY,
    entries,
    is_live,
    is_quaternion_path,
    owner_entry,
    remember,
    set_live,
)

__all__ = [
    "LAST_PROBLEM",
    "PROBLEMS",
    "PROPERTY",
    "STATS",
    "entries",
    "fits_of_keys",
    "is_live",
    "modal_running",
    "on_depsgraph_update",
    "on_load",
    "on_undo",
    "owner_entry",
    "refit",
    "register",
    "remember",
    "set_live",
    "tolerance",
    "unregister",
]


def _updated_actions(depsgraph):
    """The names of the managed actions among the IDs the update touched, and of those that
    an updated object played at the last refit and plays no more (unlinked, replaced)."""
    names = set()
    for update in depsgraph.updates:
        id_ = update.id
        if isinstance(id_, bpy.types.Action):
            original = id_.original
            if PROPERTY in original:
                names.add(original.name_full)
        elif isinstance(id_, bpy.types.Object):
            original = id_.original
            played = PLAYERS.get(original.name_full)
            if played is not None:
                action = fcurves.assigned_action(original)
                if action is None or action.name_full != played:
                    names.add(played)
                    if action is not None and PROPERTY in action:
                        names.add(action.name_full)
    return names


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, depsgraph):
    if BUSY[0] or not depsgraph.id_type_updated("ACTION"):
        return
    actions = _updated_actions(depsgraph)
    if not actions:
        return
    STATS.calls += 1
    refit(scene=scene, actions=actions)


@bpy.app.handlers.persistent
def on_load(*_args):
    CACHE.clear()
    PROBLEMS.clear()
    refit(force=True)


@bpy.app.handlers.persistent
def on_undo(*_args):
    """After undo and redo the restored keys are compared with the cache, set by set. The cache
    of Euler and axis-angle sets is dropped first: it holds the keys before the undo, against
    which the restored GENERATED keys would look edited by the animator (live_fitted); those
    sets are refitted whole, which writes nothing where the restored keys are a fit already."""
    for key in [k for k in CACHE if not is_quaternion_path(k[2])]:
        del CACHE[key]
    refit()


def _refit_after_enable():
    try:
        refit(force=True)
    except Exception as ex:  # noqa: BLE001 - never a traceback from a timer
        print(f"orientkit live: {ex}")
    return None


_HANDLERS = (
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_undo),
    (bpy.app.handlers.redo_post, on_undo),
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
    CACHE.clear()
    PROBLEMS.clear()
