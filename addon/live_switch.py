"""Live's switch, stored in the file: which channel sets of an action are managed, and who
plays them (see live.py for the whole design)."""

import bpy

from . import fcurves, live_window
from .live_cache import CACHE, PLAYERS, find_curves, read_state

PROPERTY = "orientkit_live"
QUATERNION_PROP = "rotation_quaternion"


def is_quaternion_path(path):
    """The managed channels of `path` are quaternion channels (refitted with slerp handles);
    the others (Euler, axis-angle) are fitted (live_fitted)."""
    return path.rpartition(".")[2] == QUATERNION_PROP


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


def slot_identifier(id_):
    anim_data = id_.animation_data
    slot = getattr(anim_data, "action_slot", None) if anim_data is not None else None
    return slot.identifier if slot is not None else ""


def owner_entry(owner):
    """(action, slot identifier, data path) of the channels of the owner's rotation mode
    (quaternion, Euler of any order, axis-angle), or None when it has no action."""
    action = fcurves.assigned_action(owner.id_data)
    if action is None:
        return None
    path = fcurves.rotation_channels(owner).data_path
    return action, slot_identifier(owner.id_data), path


def matches(stored_slot, slot):
    return stored_slot == slot or not stored_slot


def is_live(owner):
    entry = owner_entry(owner)
    if entry is None:
        return False
    action, slot, path = entry
    return any(p == path and matches(s, slot) for s, p in entries(action))


def set_live(owner, on, fitted_at=None):
    """Switch the owner on or off (the switch only: turning on does not fit). fitted_at: the
    tolerance at which the owner's curves were just written as Live's fit of its keys
    (live_fitted.fits_of_keys), or None."""
    entry = owner_entry(owner)
    if entry is None:
        return False
    action, slot, path = entry
    pairs = [(s, p) for s, p in entries(action) if not (p == path and matches(s, slot))]
    if on:
        pairs.append((slot, path))
    _store(action, pairs)
    for key in [k for k in CACHE if k[0] == action.name_full and k[2] == path]:
        del CACHE[key]
    if on:
        remember(owner, fitted_at)
    return True


def _owner_of(id_, path):
    prefix, dot, _ = path.rpartition(".")
    if not dot:
        return id_
    try:
        return id_.path_resolve(prefix)
    except ValueError:
        return None


_LAZY = object()  # managed_sets' owner not resolved yet: owner_of_set resolves it
IDLE = object()  # managed_sets' owner of a set only NLA strips play: nothing to refit or report


def owner_of_set(key, owner, id_):
    """The owner of a managed set as managed_sets gives it (resolved where it is _LAZY)."""
    return _owner_of(id_, key[2]) if owner is _LAZY else owner


def managed_sets(actions=None):
    """Every managed channel set (of the actions named in `actions`, if given): (key, owner,
    id or None, action), the owner being the first ID (or its pose bone) that plays the set,
    IDLE when only NLA strips play its action (pushed down: Live refits it when it is edited in
    tweak mode, where it is the ID's action), None when nobody uses the action's slot, _LAZY
    until owner_of_set resolves it (pose bones are looked up only for sets that are refitted)."""
    users = {}
    for id_ in bpy.data.objects:
        action = fcurves.assigned_action(id_)
        if action is not None and PROPERTY in action:
            users.setdefault(action.name_full, []).append((id_, slot_identifier(id_)))
            PLAYERS[id_.name_full] = action.name_full
        else:
            PLAYERS.pop(id_.name_full, None)
    sets = []
    in_strips = None
    for action in bpy.data.actions:
        if actions is not None and action.name_full not in actions:
            continue
        for slot, path in entries(action):
            found = None
            for id_, used_slot in users.get(action.name_full, ()):
                if matches(slot, used_slot):
                    found = (id_, used_slot)
                    break
            if found is None:
                if in_strips is None:
                    in_strips = _strip_actions()
                idle = IDLE if action.name_full in in_strips else None
                sets.append(((action.name_full, slot, path), idle, None, action))
                continue
            id_, used_slot = found
            sets.append(((action.name_full, used_slot, path), _LAZY, id_, action))
    return sets


def _strip_actions():
    """The names of the actions NLA strips of objects play (meta strips' inner strips too)."""
    names = set()
    for id_ in bpy.data.objects:
        data = id_.animation_data
        if data is None:
            continue
        strips = [strip for track in data.nla_tracks for strip in track.strips]
        while strips:
            strip = strips.pop()
            strips.extend(strip.strips)
            if strip.action is not None:
                names.add(strip.action.name_full)
    return names


def remember(owner, fitted_at=None):
    """Cache the owner's current curves as fitted (what the operator just wrote). fitted_at: as
    set_live's; the cached state is then marked Live's fit at that tolerance
    (live_window.mark_fitted), so the owner's first refit is over a window of its keys like
    any later one."""
    entry = owner_entry(owner)
    if entry is not None:
        action, slot, path = entry
        key = (action.name_full, slot, path)
        CACHE[key] = read_state(find_curves(owner.id_data, path))
        if fitted_at is not None:
            live_window.mark_fitted(key, CACHE[key], fitted_at, True)
