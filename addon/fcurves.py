"""F-curve I/O: find, read and write the rotation keys of objects and pose bones.

No mathematics here (the native module does that): this module only moves key values between
Blender's F-curves and numpy arrays, in bulk (`foreach_get`/`foreach_set`, never per-key
`keyframe_insert`).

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

Keys are written with Blender's default handles (AUTO_CLAMPED, what `keyframe_points.add` gives
and `fcurve.update()` recalculates): handle types are not set through `foreach_set` because
Blender 3.4 silently ignores `foreach_set("handle_left_type", ...)` (and `foreach_get` returns
garbage), while `interpolation` works in both.
"""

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

# Keyframe.interpolation identifiers -> the integers foreach_get/foreach_set use, read from RNA
# (CONSTANT 0, LINEAR 1, BEZIER 2 in both 3.4 and 5.0).
INTERPOLATION = {
    item.identifier: item.value
    for item in bpy.types.Keyframe.bl_rna.properties["interpolation"].enum_items
}

# Which integers are interpolation codes (a lookup table for checking code arrays).
_VALID_CODE = np.zeros(max(INTERPOLATION.values()) + 1, dtype=bool)
_VALID_CODE[list(INTERPOLATION.values())] = True
_ALL_VALID = bool(_VALID_CODE.all())

# Keys closer than this (frames) are merged into one when Blender updates an F-curve
# (BEZT_BINARYSEARCH_THRESH): planned keys keep at least this far apart.
KEY_MERGE_FRAMES = 0.01

# Blender's own channel groups for keyed transforms.
OBJECT_GROUP = "Object Transforms"

_EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


def rotation_property(mode):
    """Return `(property name, channel count)` of a Blender `rotation_mode`.

    'QUATERNION' -> ('rotation_quaternion', 4), 'AXIS_ANGLE' -> ('rotation_axis_angle', 4),
    the six Euler orders -> ('rotation_euler', 3). Anything else raises ValueError.
    """
    if mode == "QUATERNION":
        return "rotation_quaternion", 4
    if mode == "AXIS_ANGLE":
        return "rotation_axis_angle", 4
    if mode in _EULER_MODES:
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
    if isinstance(owner, bpy.types.PoseBone):
        name = bpy.utils.escape_identifier(owner.name)
        data_path = f'pose.bones["{name}"].{prop}'
        group = owner.name
    else:
        data_path = prop
        group = OBJECT_GROUP
    return RotationChannels(owner, owner.id_data, mode, prop, data_path, count, group)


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


def _fcurve_container(id_, create=False):
    """The action (below 4.4) or channelbag (slotted actions) holding the F-curves of `id_`, or
    None; both have `.fcurves` and `.groups`. With `create=True` a missing action (see
    `new_action`), slot or channelbag is created and assigned, so the result is never None."""
    action = assigned_action(id_)
    if action is None:
        if not create:
            return None
        action = new_action(id_)
    if not SLOTTED_ACTIONS:
        return action
    anim_data = id_.animation_data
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


_UNREAD = object()


def find_fcurves(channels, collection=_UNREAD):
    """The owner's rotation F-curves: a list of `channels.count` FCurve-or-None, by array index.
    collection: `fcurve_collection(channels.id)` (may be None), if read already."""
    if collection is _UNREAD:
        collection = fcurve_collection(channels.id)
    if collection is None:
        return [None] * channels.count
    return [collection.find(channels.data_path, index=i) for i in range(channels.count)]


def _new_fcurve(container, data_path, index, group):
    """A new F-curve in `container` filed under the channel group `group`.

    `fcurves.new` names its group parameter `action_group` on actions (3.x-4.3) and `group_name`
    on channelbags from 5.0; 4.4-4.5 channelbags have neither, so the group is made with
    `groups.new` and assigned to the new F-curve (`FCurve.group` is writable there).
    """
    collection = container.fcurves
    parameters = collection.bl_rna.functions["new"].parameters
    for keyword in ("group_name", "action_group"):
        if keyword in parameters:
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


@dataclass(frozen=True)
class Keys:
    """All keys of one F-curve, in key order (increasing frames after `fcurve.update()`).

    frames, values: float64 arrays (n,), exactly the stored float32 numbers. interpolation: int
    array (n,) of `INTERPOLATION` values; key i's interpolation applies from key i to key i+1.
    """

    frames: np.ndarray
    values: np.ndarray
    interpolation: np.ndarray


def read_keys(fcurve):
    """Read every key of `fcurve` in one `foreach_get` per attribute; returns Keys."""
    points = fcurve.keyframe_points
    n = len(points)
    co = np.empty(2 * n, dtype=np.float64)
    points.foreach_get("co", co)
    interpolation = np.empty(n, dtype=np.int32)
    points.foreach_get("interpolation", interpolation)
    co = co.reshape(n, 2)
    return Keys(co[:, 0].copy(), co[:, 1].copy(), interpolation)


def read_handles(fcurve):
    """(left, right) handle positions of every key, (n, 2) float64 arrays of (frame, value)."""
    points = fcurve.keyframe_points
    n = len(points)
    left = np.empty(2 * n, dtype=np.float64)
    right = np.empty(2 * n, dtype=np.float64)
    points.foreach_get("handle_left", left)
    points.foreach_get("handle_right", right)
    return left.reshape(n, 2), right.reshape(n, 2)


def key_frames(fcurves):
    """Sorted union (float64 array) of the frames keyed on the given F-curves (None skipped)."""
    frames = [read_keys(fcurve).frames for fcurve in fcurves if fcurve is not None]
    return np.unique(np.concatenate(frames)) if frames else np.empty(0)


def write_keys(
    fcurve, frames=None, values=None, interpolation="LINEAR", handles=None, buffers=None
):
    """Replace every key of `fcurve` with keys at `frames` holding `values`.

    buffers: instead of frames, values, interpolation and handles, a (co, interpolation) pair
    or (co, interpolation, handle_left, handle_right) tuple made and checked beforehand by
    `key_buffers` or `channel_buffers` (a bake makes them while it plans, so that writing is
    Blender's work only).

    handles: None (Blender's default AUTO_CLAMPED handles, recalculated), or a pair
    (left, right) of (n, 2) arrays of (frame, value): the handles are then written as given with
    FREE handle types, so Blender never recalculates them.

    frames, values: array-likes of shape (n,), n >= 1; frames strictly increasing and finite,
    values finite. Both are stored as float32 (Blender's key storage). interpolation: one
    `Keyframe.interpolation` identifier for all keys ('LINEAR', 'CONSTANT', 'BEZIER', ...), or a
    sequence of n identifiers or `INTERPOLATION` integers, one per key.

    One `keyframe_points.add(n)`, one `foreach_set("co", ...)` and one
    `foreach_set("interpolation", ...)`, then `fcurve.update()` (which recalculates the default
    AUTO_CLAMPED handles). Raises ValueError, leaving the F-curve untouched, on bad input; the
    caller checks `fcurve.lock` (see `skip_reason`).
    """
    if buffers is not None:
        _write_buffers(fcurve, *buffers)
        return
    label = f"{fcurve.data_path}[{fcurve.array_index}]"
    _write_buffers(fcurve, *_key_buffers(frames, values, interpolation, label, handles))


def write_channels(channels, frames, values, interpolation="LINEAR"):
    """Write all rotation channels of an owner: `values` is (n, channels.count), one column per
    array index; frames and interpolation as in `write_keys`. Missing F-curves are created.
    Everything is validated before the first write (ValueError). Returns the F-curves."""
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 2 or values.shape[1] != channels.count:
        raise ValueError(
            f"{channels.data_path}: values must have shape (n, {channels.count}), "
            f"got {values.shape}"
        )
    buffers = [
        _key_buffers(frames, column, interpolation, f"{channels.data_path}[{i}]")
        for i, column in enumerate(values.T)
    ]
    fcurves = ensure_fcurves(channels)
    for fcurve, (co, modes) in zip(fcurves, buffers, strict=True):
        _write_buffers(fcurve, co, modes)
    return fcurves


def key_buffers(frames, values, interpolation="LINEAR", label="keys"):
    """The checked foreach_set buffers of keys, for `write_keys(fcurve, buffers=...)`: float32
    (n*2,) "co" and int32 (n,) "interpolation". Arguments and errors as in `write_keys` (no
    handles); `label` names the keys in error messages."""
    return _key_buffers(frames, values, interpolation, label)


def channel_buffers(frames, values, interpolation="LINEAR", label="keys", handles=None):
    """`key_buffers` of every channel of an owner at once, for keys at the same frames:
    values (n, C) -> C tuples (co, interpolation), frames and interpolation checked once. The C
    "co" buffers are rows of one float32 (C, n*2) block; the interpolation buffer is shared.

    handles: None, or (left, right), each (n, C, 2) of (frame, value): each tuple then also
    holds the channel's float32 "handle_left" and "handle_right" buffers, written with FREE
    handle types (as `write_keys` does with handles)."""
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = len(frames) if frames.ndim == 1 else 0
    if n == 0 or values.ndim != 2 or len(values) != n:
        raise ValueError(
            f"{label}: frames (n,) and values (n, C) with n >= 1 needed, "
            f"got {frames.shape} and {values.shape}"
        )
    if not (np.isfinite(frames).all() and np.isfinite(values).all()):
        raise ValueError(f"{label}: frames and values must be finite")
    if not (np.diff(frames) > 0).all():
        raise ValueError(f"{label}: frames must strictly increase")
    modes = _interpolation_codes(interpolation, n, label)
    co = np.empty((values.shape[1], n, 2), dtype=np.float32)
    co[:, :, 0] = frames
    co[:, :, 1] = values.T
    if handles is None:
        return [(row.ravel(), modes) for row in co]
    shape = (n, values.shape[1], 2)
    left, right = (np.asarray(h, dtype=np.float32) for h in handles)
    if left.shape != shape or right.shape != shape:
        raise ValueError(
            f"{label}: handles must be two {shape} arrays, got {left.shape} and {right.shape}"
        )
    if not (np.isfinite(left).all() and np.isfinite(right).all()):
        raise ValueError(f"{label}: handles must be finite")
    # Per channel one contiguous (n*2,) buffer of each side.
    left, right = (np.ascontiguousarray(h.transpose(1, 0, 2)) for h in (left, right))
    return [
        (row.ravel(), modes, hl.ravel(), hr.ravel())
        for row, hl, hr in zip(co, left, right, strict=True)
    ]


def _key_buffers(frames, values, interpolation, label, handles=None):
    """Validate keys; return the float32 (n*2,) "co" and int32 (n,) "interpolation" buffers,
    and with handles ((n, 2) each) the "handle_left" and "handle_right" ones."""
    frames = np.asarray(frames, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    n = len(frames) if frames.ndim == 1 else 0
    if n == 0 or values.shape != frames.shape:
        raise ValueError(
            f"{label}: frames and values must have the same shape (n,) with n >= 1, "
            f"got {frames.shape} and {values.shape}"
        )
    if handles is not None:  # one channel: (n, 1, 2) each, as channel_buffers takes them
        handles = tuple(np.asarray(h, dtype=np.float64).reshape(-1, 1, 2) for h in handles)
    return channel_buffers(frames, values[:, None], interpolation, label, handles)[0]


def _interpolation_codes(interpolation, n, label):
    """The int32 (n,) "interpolation" buffer of one identifier, or of n identifiers or integers
    (an integer array is checked in one pass, without a Python loop over the keys)."""
    if isinstance(interpolation, str):
        if interpolation not in INTERPOLATION:
            raise ValueError(f"{label}: unknown interpolation {interpolation!r}")
        return np.full(n, INTERPOLATION[interpolation], dtype=np.int32)
    if len(interpolation) != n:
        raise ValueError(f"{label}: interpolation needs {n} entries, got {len(interpolation)}")
    codes = np.asarray(interpolation)
    if codes.dtype.kind in "iu":
        # The codes are 0..12 in 3.4 and 5.0: a range check is enough there.
        ok = codes.min() >= 0 and codes.max() < len(_VALID_CODE)
        ok = ok and (_ALL_VALID or _VALID_CODE[codes].all())
        if not ok:
            inside = (codes >= 0) & (codes < len(_VALID_CODE))
            bad = np.flatnonzero(~inside | ~_VALID_CODE[np.where(inside, codes, 0)])[0]
            raise ValueError(f"{label}: unknown interpolation {interpolation[bad]!r}")
        return codes.astype(np.int32, copy=False)
    valid = set(INTERPOLATION.values())
    modes = []
    for mode in interpolation:
        value = INTERPOLATION.get(mode) if isinstance(mode, str) else int(mode)
        if value not in valid:
            raise ValueError(f"{label}: unknown interpolation {mode!r}")
        modes.append(value)
    return np.asarray(modes, dtype=np.int32)


def _write_buffers(fcurve, co, modes, left=None, right=None):
    points = fcurve.keyframe_points
    points.clear()
    points.add(len(modes))
    points.foreach_set("co", co)
    points.foreach_set("interpolation", modes)
    if left is not None:
        _set_free_handles(points)
        points.foreach_set("handle_left", left)
        points.foreach_set("handle_right", right)
    fcurve.update()


_HANDLE_FREE = bpy.types.Keyframe.bl_rna.properties["handle_left_type"].enum_items["FREE"].value


def _set_free_handles(points):
    """FREE handle types on every key: one foreach_set each where Blender honours it (5.0);
    Blender 3.4 silently ignores foreach_set on handle types, so there it is set key by key."""
    free = np.full(len(points), _HANDLE_FREE, dtype=np.int32)
    points.foreach_set("handle_left_type", free)
    points.foreach_set("handle_right_type", free)
    if len(points) and points[0].handle_left_type != "FREE":
        for point in points:
            point.handle_left_type = "FREE"
            point.handle_right_type = "FREE"


def evaluate_channels(channels, frames):
    """What Blender's F-curves give for the owner's rotation at `frames`: (S, count) float64.

    A channel without an F-curve holds the owner's current property value. Drivers, NLA and
    constraints are not applied (this reads the action only).
    """
    frames = np.asarray(frames, dtype=np.float64).ravel()
    current = np.asarray(getattr(channels.owner, channels.prop), dtype=np.float64)
    result = np.empty((len(frames), channels.count))
    for i, fcurve in enumerate(find_fcurves(channels)):
        if fcurve is None:
            result[:, i] = current[i]
        else:
            result[:, i] = [fcurve.evaluate(frame) for frame in frames]
    return result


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
    anim_data = id_.animation_data or id_.animation_data_create()
    old = anim_data.action
    base = old.name if old is not None else f"{id_.name}Action"
    if copy and old is not None:
        action = old.copy()
        action.name = name or base + ACTION_SUFFIX
        action.use_fake_user = False
    else:
        action = bpy.data.actions.new(name or base + ACTION_SUFFIX)
    if old is not None:
        old.use_fake_user = True

    if not SLOTTED_ACTIONS:
        anim_data.action = action
        return action
    old_slot = anim_data.action_slot
    if copy and old is not None and old_slot is not None:
        slot = action.slots.get(old_slot.identifier)
    else:
        slot = action.slots.new(id_type=id_.id_type, name=id_.name)
        _channelbag(action, slot, create=True)
    anim_data.action = action
    anim_data.action_slot = slot
    return action


def locked_fcurves(fcurves):
    """The F-curves (None skipped) that are locked, directly or through their channel group."""
    return [
        f for f in fcurves if f is not None and (f.lock or (f.group is not None and f.group.lock))
    ]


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


class IdState:
    """What `skip_reason` and `find_fcurves` read of an ID, read once for all its owners: valid
    while nothing changes the ID's data, its action or its animation data (a plan reads every
    owner before anything is written)."""

    __slots__ = ("linked", "action", "action_linked", "tweak", "drivers", "collection")

    def __init__(self, id_):
        self.linked = is_linked_or_override(id_)
        anim_data = id_.animation_data
        self.action = anim_data.action if anim_data is not None else None
        self.action_linked = self.action is not None and is_linked_or_override(self.action)
        self.tweak = anim_data is not None and anim_data.use_tweak_mode
        self.drivers = anim_data.drivers if anim_data is not None else None
        self.collection = fcurve_collection(id_)


def skip_reason(channels, curves=None, state=None):
    """Why the owner's rotation keys must not be written, as a short sentence for the report,
    or None if they can be. Checks linked/override data (the ID and its action), NLA tweak
    mode, drivers on the rotation channels and locked F-curves (`curves`: the channels'
    find_fcurves, if found already; `state`: the IdState of `channels.id`, if read already)."""
    if state is None:
        state = IdState(channels.id)
    if state.linked:
        return f"{_owner_label(channels)}: linked or library-override data cannot be edited"
    if state.action_linked:
        return (
            f"{_owner_label(channels)}: its action '{state.action.name}' is linked or a "
            "library override"
        )
    if state.tweak:
        return f"{_owner_label(channels)}: the NLA is in tweak mode"
    if state.drivers is not None and (driven := _driven(channels, state.drivers)):
        return f"{_owner_label(channels)}: {channels.prop} {driven} is driven by drivers"
    if curves is None:
        curves = find_fcurves(channels, state.collection)
    if locked := locked_fcurves(curves):
        indices = [f.array_index for f in locked]
        return f"{_owner_label(channels)}: {channels.prop} {indices} is locked"
    return None


def _owner_label(channels):
    if isinstance(channels.owner, bpy.types.PoseBone):
        return f"{channels.id.name}: {channels.owner.name}"
    return channels.id.name
