"""The least Blender's Python API costs for the work the add-on's operators do, measured by the
benchmarks beside the add-on's own time (bake_bench.py's breakdown, convert_bench.py's floors).

Every function here uses Blender's API only (no add-on code) and times only the calls named:
whatever they need (F-curve references, buffers, data paths) is made beforehand, untimed.

  operator_call()      one bpy.ops call of an operator registered here with bl_options
                       {'REGISTER', 'UNDO'}, as the add-on's operators are, whose execute runs
                       `body` (nothing: an empty operator): the undo push, the redo
                       registration and the depsgraph update bpy.ops runs after FINISHED
  lookups()            FCurves.find(data_path, index=i) for every channel
  foreach_gets()       the bare foreach_get calls of the given attributes into preallocated
                       buffers
  action_copies()      Action.copy() of every distinct action, nothing else
  keep_originals()     what a bake that keeps the original action asks of Blender per ID: the
                       action copied, named, its fake users set, assigned (with its slot where
                       actions have slots) and pointing at the original by an ID property
"""

import time

import bpy
import numpy as np

# What the registered operator's execute runs: set by operator_call around its bpy.ops call.
_BODY = [None]


class BENCH_OT_api_floor(bpy.types.Operator):  # noqa: N801 - Blender's operator class naming
    """Runs the benchmark's body (or nothing), inside one operator call with undo"""

    bl_idname = "bench.api_floor"
    bl_label = "Benchmark API floor"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        body = _BODY[0]
        if body is not None:
            body()
        return {"FINISHED"}


def register():
    """Registers the operator once per process."""
    if not hasattr(bpy.types, "BENCH_OT_api_floor"):
        bpy.utils.register_class(BENCH_OT_api_floor)


def operator_call(body=None):
    """(seconds of the whole bpy.ops call, seconds of `body` inside it): `body` (None: nothing)
    run by the registered REGISTER|UNDO operator through bpy.ops."""
    register()
    inner = [0.0]

    def timed_body():
        start = time.perf_counter()
        body()
        inner[0] = time.perf_counter() - start

    _BODY[0] = timed_body if body is not None else None
    try:
        start = time.perf_counter()
        result = bpy.ops.bench.api_floor()
        total = time.perf_counter() - start
    finally:
        _BODY[0] = None
    if result != {"FINISHED"}:
        raise RuntimeError(f"bench.api_floor returned {result}")
    return total, inner[0]


def lookups(collections_paths, count):
    """Seconds of collection.find(data_path, index=i), i < count, for every (collection,
    data_path) pair (the collections fetched beforehand); returns (seconds, the F-curves)."""
    found = []
    start = time.perf_counter()
    for collection, path in collections_paths:
        for i in range(count):
            found.append(collection.find(path, index=i))
    return time.perf_counter() - start, found


def foreach_gets(fcurves, attributes):
    """Seconds of keyframe_points.foreach_get(attribute, buffer) of every F-curve and attribute
    (attributes: (name, values per key, numpy dtype)), the buffers allocated beforehand."""
    calls = []
    for fcurve in fcurves:
        points = fcurve.keyframe_points
        n = len(points)
        for name, width, dtype in attributes:
            calls.append((points.foreach_get, name, np.empty(n * width, dtype=dtype)))
    start = time.perf_counter()
    for get, name, buffer in calls:
        get(name, buffer)
    return time.perf_counter() - start


def action_copies(actions):
    """Seconds of Action.copy() of each action in `actions` (each distinct once)."""
    start = time.perf_counter()
    for action in actions:
        action.copy()
    return time.perf_counter() - start


def keep_originals(ids, suffix, original_property):
    """Seconds of each ID's action copied as a bake keeps its original (the add-on's contract,
    rebake.py): the copy named "<action><suffix>", without a fake user, the original with one,
    the copy assigned (the copy's slot of the previously assigned slot's identifier, where
    actions have slots: assigning the action picks it) and holding the original in the ID
    property `original_property`."""
    start = time.perf_counter()
    for id_ in ids:
        anim = id_.animation_data
        action = anim.action
        copy = action.copy()
        copy.name = action.name + suffix
        if copy.use_fake_user:
            copy.use_fake_user = False
        if not action.use_fake_user:
            action.use_fake_user = True
        slot = getattr(anim, "action_slot", None)
        identifier = slot.identifier if slot is not None else None
        anim.action = copy
        if identifier is not None:
            picked = anim.action_slot
            if picked is None or picked.identifier != identifier:
                anim.action_slot = copy.slots.get(identifier)
        copy[original_property] = action
    return time.perf_counter() - start


def fcurve_container(id_):
    """What holds the F-curves of the ID's assigned action: the action itself (before Blender
    4.4's slotted actions) or the channelbag of the ID's slot."""
    anim = id_.animation_data
    action = anim.action
    if "layers" in action.bl_rna.properties and len(action.layers):
        return action.layers[0].strips[0].channelbag(anim.action_slot)
    return action


def new_fcurve_keyword(container):
    """The keyword FCurves.new takes the channel group by ("group_name" on 5.0+ channelbags,
    "action_group" on actions before 4.4), or None."""
    parameters = container.fcurves.bl_rna.functions["new"].parameters
    return next((k for k in ("group_name", "action_group") if k in parameters), None)
