"""Where the rotation keys of objects and pose bones live: their F-curves, the actions and
channel groups holding them, and whether they may be written (the keys themselves are `keys`).

Where the F-curves live is chosen by feature, never by version number:

- slotted actions (Blender 4.4+, detected as `AnimData.action_slot` plus
  `ActionKeyframeStrip.channelbag`): the F-curves of an ID are in the channelbag of the slot
  assigned to it (`anim_data.action_slot`), `action.layers[i].strips[j].channelbag(slot)`.
  5.0 has no `action.fcurves` at all; 4.4-4.5 still have it as a proxy for the first slot, which
  this module never uses.
- otherwise (Blender 3.x-4.3): `action.fcurves`.

An *owner* is an Object or a PoseBone. Its animation lives on its ID (`owner.id_data`: the object
itself, or the armature object of a pose bone), under the data path of its rotation property for
its current `rotation_mode`:

    QUATERNION   rotation_quaternion   4 channels [w, x, y, z]
    AXIS_ANGLE   rotation_axis_angle   4 channels [angle, x, y, z]
    XYZ ... ZYX  rotation_euler        3 channels [x, y, z] (by axis, whatever the order)

Pose bones use `pose.bones["<name>"].<property>` on the armature object's action.
"""

import contextlib
from dataclasses import dataclass

import bpy
import numpy as np


def _has_slotted_actions():
    # The whole slotted-action API used here, not just `Action.slots`: Blender 4.2-4.3 had an
    # experimental layered-action API with other names (`strip.channels(slot_handle)`).
    strip = getattr(bpy.types, "ActionKeyframeStrip", None)
    return (
        strip is not None
        and "channelbag" in strip.bl_rna.functions
        and "action_slot" in bpy.types.AnimData.bl_rna.properties
    )


SLOTTED_ACTIONS = _has_slotted_actions()

# Looked up once: bpy.types resolves its attributes on every access (a cost per owner).
POSE_BONE = bpy.types.PoseBone
OBJECT = bpy.types.Object

# Blender's own channel groups for keyed transforms.
OBJECT_GROUP = "Object Transforms"

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
ROTATION_MODES = ("QUATERNION", "AXIS_ANGLE", *EULER_MODES)


def rotation_property(mode):
    """Return `(property name, channel count)` of a Blender `rotation_mode`.

    'QUATERNION' -> ('rotation_quaternion', 4), 'AXIS_ANGLE' -> ('rotation_axis_angle', 4),
    the six Euler orders -> ('rotation_euler', 3). Anything else raises ValueError.
    """
    if mode == "QUATERNION":
        return "rotation_quaternion", 4
    if mode == "AXIS_ANGLE":
        return "rotation_axis_angle", 4
    if mode in EULER_MODES:
        return "rotation_euler", 3
    raise ValueError(f"unknown rotation_mode {mode!r}")


@dataclass(frozen=True)
class RotationChannels:
    """Where an owner's rotation is animated.

    owner: the Object or PoseBone. id: the ID holding the animation data (`owner.id_data`).
    mode: the rotation mode these channels belong to. prop: its property name. data_path: the
    F-curve data path on `id`. count: the number of channels (array indices 0..count-1).
    group: the channel group Blender files these F-curves under.
    """

    owner: object
    id: object
    mode: str
    prop: str
    data_path: str
    count: int
    group: str


def rotation_channels(owner, mode=None):
    """Return the RotationChannels of an Object or PoseBone for `mode`.

    mode: a `rotation_mode` identifier; None means the owner's current `rotation_mode`.
    """
    mode = owner.rotation_mode if mode is None else mode
    prop, count = rotation_property(mode)
    if isinstance(owner, POSE_BONE):
        group = owner.name
        data_path = f'pose.bones["{_escape(group)}"].{prop}'
    else:
        data_path = prop
        group = OBJECT_GROUP
    # The frozen dataclass's fields set without its __init__ (one object.__setattr__ per field:
    # a cost per owner); the same instance RotationChannels(...) makes.
    channels = _new(RotationChannels)
    fields = channels.__dict__
    fields["owner"] = owner
    fields["id"] = owner.id_data
    fields["mode"] = mode
    fields["prop"] = prop
    fields["data_path"] = data_path
    fields["count"] = count
    fields["group"] = group
    return channels


_new = object.__new__
_escape = bpy.utils.escape_identifier


def assigned_action(id_):
    """The action assigned to an ID, or None."""
    anim_data = id_.animation_data
    return anim_data.action if anim_data is not None else None


def assign_action(anim_data, action):
    """Assign `action` through `anim_data` (an ID's animation data), with the slot of the same
    identifier as the one assigned now, where actions have slots."""
    identifier = None
    if SLOTTED_ACTIONS and anim_data.action_slot is not None:
        identifier = anim_data.action_slot.identifier
    anim_data.action = action
    if identifier is not None:
        anim_data.action_slot = action.slots.get(identifier)


def _channelbag(action, slot, create):
    """The channelbag of `slot` in `action` (first layer/strip holding one); create it on the
    first layer's first keyframe strip if `create`, else None when there is none."""
    # bpy_extras.anim_utils has this as action_get_channelbag_for_slot (4.4+) and
    # action_ensure_channelbag_for_slot, but the latter only from 5.0 on.
    for layer in action.layers:
        for strip in layer.strips:
            if strip.type == "KEYFRAME" and (bag := strip.channelbag(slot)) is not None:
                return bag
    if not create:
        return None
    layer = action.layers[0] if len(action.layers) else action.layers.new("Layer")
    strip = layer.strips[0] if len(layer.strips) else layer.strips.new(type="KEYFRAME")
    return strip.channelbag(slot, ensure=True)


_UNREAD = object()


def _fcurve_container(id_, create=False, action=_UNREAD, anim_data=None):
    """The action (below 4.4) or channelbag (slotted actions) holding the F-curves of `id_`, or
    None; both have `.fcurves` and `.groups`. With `create=True` a missing action (see
    `new_action`), slot or channelbag is created and assigned, so the result is never None.
    action, anim_data: the ID's assigned action and animation data, if read already."""
    if action is _UNREAD:
        anim_data = id_.animation_data
        action = anim_data.action if anim_data is not None else None
    if action is None:
        if not create:
            return None
        action = new_action(id_)
        anim_data = id_.animation_data
    if not SLOTTED_ACTIONS:
        return action
    slot = anim_data.action_slot
    if slot is None:
        if not create:
            return None
        slot = action.slots.new(id_type=id_.id_type, name=id_.name)
        anim_data.action_slot = slot
    return _channelbag(action, slot, create)


def fcurve_container(id_, create=False):
    """The action or channelbag holding the F-curves of `id_` (see `fcurve_collection`)."""
    return _fcurve_container(id_, create)


def fcurve_collection(id_, create=False):
    """The F-curve collection animating `id_`, or None.

    Slotted actions: `channelbag.fcurves` of the slot assigned to `id_`; otherwise
    `action.fcurves`. With `create=True` a missing action (see `new_action`), slot or channelbag
    is created and assigned, so the result is never None.
    """
    container = _fcurve_container(id_, create)
    return container.fcurves if container is not None else None


def find_fcurves(channels, collection=_UNREAD):
    """The owner's rotation F-curves: a list of `channels.count` FCurve-or-None, by array index.
    collection: `fcurve_collection(channels.id)` (may be None), if read already."""
    if collection is _UNREAD:
        collection = fcurve_collection(channels.id)
    if collection is None:
        return [None] * channels.count
    return [collection.find(channels.data_path, index=i) for i in range(channels.count)]


# The group keyword of `fcurves.new` (see _new_fcurve), read from RNA at the first F-curve made:
# every container is an action below 4.4 and a channelbag with slotted actions, so there is one.
_GROUP_KEYWORD = [_UNREAD]


def _new_fcurve(container, data_path, index, group):
    """A new F-curve in `container` filed under the channel group `group`.

    `fcurves.new` names its group parameter `action_group` on actions (3.x-4.3) and `group_name`
    on channelbags from 5.0; 4.4-4.5 channelbags have neither, so the group is made with
    `groups.new` and assigned to the new F-curve (`FCurve.group` is writable there).
    """
    collection = container.fcurves
    keyword = _GROUP_KEYWORD[0]
    if keyword is _UNREAD:
        parameters = collection.bl_rna.functions["new"].parameters
        found = [k for k in ("group_name", "action_group") if k in parameters]
        keyword = _GROUP_KEYWORD[0] = found[0] if found else None
    if keyword is not None:
        return collection.new(data_path, index=index, **{keyword: group})
    fcurve = collection.new(data_path, index=index)
    existing = container.groups.get(group)
    fcurve.group = existing if existing is not None else container.groups.new(group)
    return fcurve


def ensure_fcurves(channels, container=None):
    """Like `find_fcurves`, creating missing F-curves (and action, slot, channelbag) in Blender's
    channel group for the owner; returns `channels.count` FCurves. container: what
    `fcurve_container(channels.id, create=True)` returns, if made already."""
    if container is None:
        container = _fcurve_container(channels.id, create=True)
    collection = container.fcurves
    fcurves = []
    for i in range(channels.count):
        fcurve = collection.find(channels.data_path, index=i)
        if fcurve is None:
            fcurve = _new_fcurve(container, channels.data_path, i, channels.group)
        fcurves.append(fcurve)
    return fcurves


def remove_fcurves(channels):
    """Remove the owner's F-curves for `channels` (e.g. after a rotation-mode conversion);
    return how many were removed."""
    collection = fcurve_collection(channels.id)
    removed = 0
    for fcurve in find_fcurves(channels):
        if fcurve is not None:
            collection.remove(fcurve)
            removed += 1
    return removed


# The name of an action orientkit makes for an ID: "<the previous action's name> (orientkit)".
ACTION_SUFFIX = " (orientkit)"


def new_action(id_, name=None, copy=False):
    """Assign a new action to `id_` and return it; the previous action (if any) gets
    `use_fake_user = True` so it survives without users.

    copy=False: an empty action; with slotted actions it gets its own slot for `id_` (named after
    it), a layer, a keyframe strip and the slot's channelbag, and the slot is assigned.
    copy=True: a copy of the previous action (same F-curves; with slotted actions the copy of the
    previously assigned slot is assigned), so channels the caller does not rewrite keep their
    animation. name: the new action's name (default: "<previous or ID name> (orientkit)").
    """
    return new_action_container(id_, name, copy)[0]


def new_action_container(id_, name=None, copy=False, anim_data=None):
    """`new_action`, and the container of the ID's F-curves in the new action (what
    `fcurve_container(id_, create=True)` returns then). anim_data: `id_.animation_data`, if
    read already (not None)."""
    if anim_data is None:
        anim_data = id_.animation_data or id_.animation_data_create()
    old = anim_data.action
    base = old.name if old is not None else f"{id_.name}Action"
    if copy and old is not None:
        action = old.copy()
        action.name = name or base + ACTION_SUFFIX
        # Read before set: setting an ID property runs its RNA update even where it changes
        # nothing.
        if action.use_fake_user:
            action.use_fake_user = False
    else:
        action = bpy.data.actions.new(name or base + ACTION_SUFFIX)
    if old is not None and not old.use_fake_user:
        old.use_fake_user = True

    if not SLOTTED_ACTIONS:
        anim_data.action = action
        return action, action
    old_slot = anim_data.action_slot
    if copy and old is not None and old_slot is not None:
        identifier = old_slot.identifier
        anim_data.action = action
        # Assigning an action assigns the slot of the identifier last assigned where it has
        # one, as the copy has; the slot is set only where that did not happen.
        slot = anim_data.action_slot
        if slot is None or slot.identifier != identifier:
            slot = action.slots.get(identifier)
            anim_data.action_slot = slot
        return action, _channelbag(action, slot, create=True) if slot is not None else None
    slot = action.slots.new(id_type=id_.id_type, name=id_.name)
    bag = _channelbag(action, slot, create=True)
    anim_data.action = action
    anim_data.action_slot = slot
    return action, bag


def locked_fcurves(fcurves):
    """The F-curves (None skipped) that are locked, directly or through their channel group
    (each group's lock read once)."""
    locked, groups = [], {}
    for f in fcurves:
        if f is None:
            continue
        if f.lock:
            locked.append(f)
            continue
        group = f.group
        if group is None:
            continue
        lock = groups.get(group)
        if lock is None:
            lock = groups[group] = group.lock
        if lock:
            locked.append(f)
    return locked


def driven_indices(channels):
    """Array indices of the owner's rotation channels that have a driver."""
    anim_data = channels.id.animation_data
    if anim_data is None:
        return []
    return _driven(channels, anim_data.drivers)


def _driven(channels, drivers):
    if not len(drivers):
        return []
    path = channels.data_path
    return [i for i in range(channels.count) if drivers.find(path, index=i) is not None]


def is_linked_or_override(datablock):
    """True if an ID (object, action, ...) comes from a library or is a library override."""
    return datablock.library is not None or datablock.override_library is not None


# While set (`keys_in_action_time`), NLA tweak mode is no reason to skip an owner.
_TWEAK_EDITABLE = [False]


@contextlib.contextmanager
def keys_in_action_time():
    """Within it, jobs read and write the keys of the tweaked action in its own time only, as
    Live's refit does (a fit of the keys, no scene frame sampled): NLA tweak mode on the action
    is no skip reason there. Elsewhere it is (a bake samples scene frames, which the NLA maps)."""
    saved = _TWEAK_EDITABLE[0]
    _TWEAK_EDITABLE[0] = True
    try:
        yield
    finally:
        _TWEAK_EDITABLE[0] = saved


class IdState:
    """What `skip_reason` and `find_fcurves` read of an ID, read once for all its owners: valid
    while nothing changes the ID's data, its action or its animation data (a plan reads every
    owner before anything is written)."""

    __slots__ = (
        "linked",
        "action",
        "action_linked",
        "tweak",
        "drivers",
        "container",
        "collection",
        "locks",
    )

    def __init__(self, id_):
        self.linked = is_linked_or_override(id_)
        anim_data = id_.animation_data
        self.action = anim_data.action if anim_data is not None else None
        self.action_linked = self.action is not None and is_linked_or_override(self.action)
        in_tweak = anim_data is not None and anim_data.use_tweak_mode
        self.tweak = in_tweak and not _TWEAK_EDITABLE[0]
        # The ID's drivers, None where it has none.
        drivers = anim_data.drivers if anim_data is not None else None
        self.drivers = drivers if drivers is not None and len(drivers) else None
        self.container = _fcurve_container(id_, action=self.action, anim_data=anim_data)
        self.collection = self.container.fcurves if self.container is not None else None
        # Whether any F-curve or channel group of the container is locked (where none is, no
        # owner's F-curve is: an F-curve's group is one of its container's groups), read by
        # `skip_reason` for the ID's second owner (_SECOND until then): one foreach_get for all
        # the F-curves of an armature's bones, where each F-curve's own lock and group would
        # be read; an ID of one owner (an object) reads that owner's F-curves only.
        self.locks = _FIRST


_FIRST, _SECOND = object(), object()


def _any_locked(collection):
    """True if an item of `collection` (F-curves or channel groups) is locked: one foreach_get."""
    n = len(collection)
    if not n:
        return False
    flags = np.zeros(n, dtype=bool)
    collection.foreach_get("lock", flags)
    return bool(flags.any())


def _locks(state):
    """False where no F-curve of the ID's owners can be locked (IdState.locks), else True."""
    locks = state.locks
    if locks is _FIRST:
        state.locks = _SECOND
        return True
    if locks is _SECOND:
        container = state.container
        locks = state.locks = container is not None and (
            _any_locked(container.fcurves) or _any_locked(container.groups)
        )
    return locks


def skip_reason(channels, curves=None, state=None):
    """Why the owner's rotation keys must not be written, as a short sentence for the report,
    or None if they can be. Checks linked/override data (the ID and its action), NLA tweak
    mode, drivers on the rotation channels and locked F-curves (`curves`: the channels'
    find_fcurves, if found already; `state`: the IdState of `channels.id`, if read already)."""
    if state is None:
        state = IdState(channels.id)
    if state.linked:
        return f"{owner_label(channels.owner)}: linked or library-override data cannot be edited"
    if state.action_linked:
        return (
            f"{owner_label(channels.owner)}: its action '{state.action.name}' is linked or a "
            "library override"
        )
    if state.tweak:
        return f"{owner_label(channels.owner)}: the NLA is in tweak mode"
    if state.drivers is not None and (driven := _driven(channels, state.drivers)):
        return f"{owner_label(channels.owner)}: {channels.prop} {driven} is driven by drivers"
    if not _locks(state):
        return None
    if curves is None:
        curves = find_fcurves(channels, state.collection)
    if locked := locked_fcurves(curves):
        indices = [f.array_index for f in locked]
        return f"{owner_label(channels.owner)}: {channels.prop} {indices} is locked"
    return None


def owner_label(owner):
    """How reports name an owner: the object's name, or "<armature object>: <bone>"."""
    if isinstance(owner, POSE_BONE):
        return f"{owner.id_data.name}: {owner.name}"
    return owner.name
