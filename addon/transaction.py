"""All-or-nothing writes. A job plans first (nothing written), then writes inside a
`Transaction`: if anything raises while writing, every ID it could have touched gets back its
action, slot and fake-user flag, actions the job created are removed, actions it edited in place
are replaced by the untouched copies taken before the first write, and (unless the job writes
keys only) every owner gets back its rotation mode, rotation values, location and scale, its
parent inverse matrix and its matrix custom properties (a job that sets only rotation modes:
its rotation mode and values). The exception then propagates.

The state is kept per ID (its action, slot and fake-user flag, read once however many of its
owners the job writes) and, for jobs that set owners' properties, per owner.
"""

import bpy

from . import fcurves
from .repair import matrix_property

_ROTATION_PROPS = ("rotation_quaternion", "rotation_axis_angle", "rotation_euler")

# Transaction's owner_state of a job that sets only the owners' rotation modes (convert).
ROTATION_STATE = "rotation"


class Transaction:
    """`with Transaction(owners, in_place=True): write...`

    in_place: the job edits the assigned actions themselves (so copies are taken to restore
    them); without it, the job only assigns new actions, and restoring the assignment is enough.
    owner_state: the job may set the owners' own properties (rotation mode and values, location,
    scale, matrices), so each owner's are kept; ROTATION_STATE: the job sets only their rotation
    mode (which converts their rotation values), so only those are kept; False (a job writing
    keys only): the state kept is per ID.
    """

    def __init__(self, owners, in_place, owner_state=True):
        self.owners = list(owners)
        self.in_place = in_place
        self.owner_state = owner_state
        self._ids = []
        self._backups = {}
        self._actions_before = set()

    def __enter__(self):
        seen = set()  # the IDs (Blender's structs hash and compare by the data they wrap)
        for owner in self.owners:
            id_ = owner.id_data
            if id_ in seen:
                continue
            seen.add(id_)
            anim_data = id_.animation_data
            action = anim_data.action if anim_data is not None else None
            # The slot matters only with slotted actions (see _rollback).
            slot = None
            if fcurves.SLOTTED_ACTIONS and anim_data is not None:
                slot = anim_data.action_slot
            name = action.name_full if action is not None else None
            self._ids.append(
                (
                    id_,
                    name,
                    slot.identifier if slot is not None else None,
                    action.use_fake_user if action is not None else False,
                )
            )
            if self.in_place and action is not None and name not in self._backups:
                backup = action.copy()
                backup.use_fake_user = False
                self._backups[name] = (action, backup)
        self._actions_before = {action.name_full for action in bpy.data.actions}
        self._owner_state = []
        if self.owner_state:
            rotation_only = self.owner_state == ROTATION_STATE
            self._owner_state = [
                (owner, _owner_state(owner, rotation_only)) for owner in self.owners
            ]
        return self

    def __exit__(self, exc_type, exc, tb):
        backups = [backup for _, backup in self._backups.values()]
        if exc_type is None:
            for backup in backups:
                bpy.data.actions.remove(backup)
            return False
        self._rollback()
        return False

    def _rollback(self):
        # Actions are looked up by name: the edited ones are removed and their copies renamed.
        for action, backup in self._backups.values():
            _replace_action(action, backup)
            original_name = action.name
            bpy.data.actions.remove(action)
            backup.name = original_name
        for id_, action_name, slot_identifier, fake_user in self._ids:
            action = bpy.data.actions.get(action_name) if action_name is not None else None
            anim_data = id_.animation_data
            if action is None:
                if anim_data is not None:
                    anim_data.action = None
                continue
            anim_data = anim_data or id_.animation_data_create()
            anim_data.action = action
            if fcurves.SLOTTED_ACTIONS and slot_identifier is not None:
                anim_data.action_slot = action.slots.get(slot_identifier)
            action.use_fake_user = fake_user
        # What the job created (backups were taken before the snapshot, under other names).
        for action in list(bpy.data.actions):
            if action.name_full not in self._actions_before:
                bpy.data.actions.remove(action)
        for owner, state in self._owner_state:
            _restore_owner(owner, state)


def _replace_action(old, new):
    """Point every object (its active action and NLA strips) that uses `old` at `new`."""
    for obj in bpy.data.objects:
        anim_data = obj.animation_data
        if anim_data is None:
            continue
        if anim_data.action == old:
            fcurves.assign_action(anim_data, new)
        for track in anim_data.nla_tracks:
            for strip in track.strips:
                if strip.action == old:
                    strip.action = new


def _owner_state(owner, rotation_only=False):
    state = {"rotation_mode": owner.rotation_mode}
    for prop in _ROTATION_PROPS if rotation_only else (*_ROTATION_PROPS, "location", "scale"):
        state[prop] = tuple(getattr(owner, prop))
    if rotation_only:
        return state
    if isinstance(owner, bpy.types.Object):
        state["matrix_parent_inverse"] = owner.matrix_parent_inverse.copy()
    # The custom properties orthonormalize may repair, as the plain lists they were assigned.
    state["custom"] = {
        name: _plain(owner[name]) for name in owner.keys() if _is_matrix(owner[name])
    }
    return state


def _is_matrix(value):
    return matrix_property(value) is not None


def _plain(value):
    if isinstance(value, list):
        return [list(row) for row in value]
    return list(value)


def _restore_owner(owner, state):
    # Setting rotation_mode converts the current value, so the values are set after it.
    owner.rotation_mode = state["rotation_mode"]
    for prop in (*_ROTATION_PROPS, "location", "scale"):
        if prop in state:
            setattr(owner, prop, state[prop])
    if "matrix_parent_inverse" in state:
        owner.matrix_parent_inverse = state["matrix_parent_inverse"]
    for name, value in state.get("custom", {}).items():
        owner[name] = value
