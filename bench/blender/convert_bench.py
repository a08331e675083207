"""orientkit's rotation-mode conversion against Blender's own (5.3+), in the same Blender process,
on the same keyed objects and pose bones.

    <bpy 5.3 venv>/bin/python bench/blender/convert_bench.py --dist build/dist \\
        --out build/bench/convert.json [--repeat N] [--quick]

`make bench-convert` runs it in the bpy 5.3 module (tools/blender.mk's BPY_VENV_5.3, with the
BLENDER_USER_* directories the run needs), the add-on installed from its zip in
build/dist like a user does (tests/blender/run.py's helpers, in an isolated user directory under
build/blender-user/).

Scenes: OWNERS objects, or OWNERS pose bones of one armature, each with KEYS keys KEY_STEP frames
apart (frames 1, 13, ..., 61) inserted with keyframe_insert (BEZIER, auto-clamped handles, what
an animator gets). The keys (random_keys) come from a fixed seed per kind of keys: every
contestant converts the same keys, and the objects and the bones of a kind have the same keys.
The target cases (TARGET_CASES, a small scene: 10 objects keyed at frames 1, 13 and 25) run the
same contestants; their results go to "target_cases", apart from the cases above.

Contestants, each on a freshly built scene:
  builtin            Object.convert_rotation_mode(rotation_mode, bake=False) per owner
                     (PoseBone.convert_rotation_mode for bones): the keys' values converted at
                     the key frames, nothing else
  builtin_bake       the same with bake=True: a key on every frame of the keyed range
  builtin_op         bpy.ops.anim.rotation_mode_convert(mode, bake=False) on the selection
  builtin_op_bake    the same with bake=True
  orientkit          bpy.ops.orientkit.convert_rotation_mode(mode, tolerance=0): LINEAR keys on
                     every frame
  orientkit_default  bpy.ops.orientkit.convert_rotation_mode(mode) at the operator's defaults
                     (its default tolerance: the fewest BEZIER keys within it)
  orientkit_0.01     the same with tolerance=0.01 (degrees): the BEZIER keys (FREE handles) the
                     add-on fits, the key frames among them
  floor_write        the floor: exactly the keys orientkit_default writes (read from a scene it
                     converted, untimed: times, values, handles, interpolation, handle types,
                     the F-curves it removes and makes, the rotation mode) written with the
                     fewest bpy calls (write_converted) inside one bpy.ops call of a registered
                     REGISTER|UNDO operator (bench/blender/api_floors.py), so that its undo push
                     and redo registration count as they do for orientkit's operator
Every contestant ends with the depsgraph update an operator call does, so that each leaves the
scene evaluated. floor_read, timing only: the bare foreach_get calls that read the source keys
(co, both handles, interpolation of every source F-curve, as the add-on reads them), the
F-curves found and the buffers made beforehand; floor_write_bare, timing only: floor_write's
writes and depsgraph update without the operator call. Three more rows are only timed:
orientkit_plan, orientkit_default_plan and orientkit_0.01_plan, the add-on's planning alone
(convert.plan_convert_rotation_mode: reading the keys, sampling, converting, fitting), to show
where its time goes; the rest of its operator's time is writing the keys, the snapshot it
takes to put everything back if writing fails, and the operator call. --floors-only runs only
FLOORS_ONLY on TARGET_CASES, in any Blender the add-on supports (Debian's 3.4 too).

Measured here, independently of the add-on's own numbers. Before a conversion, the original
motion: the source F-curves as Blender evaluates them (FCurve.evaluate), turned into unit
quaternions in float64 numpy (tests/blender/blender_helpers.py's blender_quats). After it, the
new F-curves at the same times, the same way. depsgraph_deg: on each case's keyed scene, the
largest angle between that reading and the scene's own evaluation (matrix_basis after
frame_set) at every frame. Reported per contestant:
  keys          keyframe points on the owners' rotation F-curves afterwards (all owners)
  frames_deg    the largest angle between the two over every frame of the keyed range
  between_deg   the same at BETWEEN times per frame interval: f + 0.1234567, f + 0.618034 and
                random offsets, none within 0.01 frame of a time any contestant samples on
                (Blender's bake: frames; orientkit: frames and its sub-frame check times)
  per_owner     the same three for each owner
  seconds       median wall time of --repeat interleaved rounds (each round runs every
                contestant once, in turn, on a fresh scene; building it is not timed)
"""

import argparse
import contextlib
import datetime
import gc
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "tests" / "blender"))
sys.path.insert(0, str(HERE))

import api_floors  # noqa: E402  (Blender's API alone: the floors)
import blender_helpers as oracle  # noqa: E402  (numpy rotation maths and keying, no add-on code)
import bpy  # noqa: E402
import mathutils  # noqa: E402
import numpy as np  # noqa: E402
import orientkit_suite  # noqa: E402
import run as suite_run  # noqa: E402  (tests/blender/run.py: install helpers)

OWNERS = 8
KEYS = 6
KEY_STEP = 12
FIRST_FRAME = 1
TOLERANCE_DEG = 0.01
BETWEEN = 8  # times per frame interval between frames
FIXED_OFFSETS = (0.1234567, 0.618034)
MIN_GAP = 0.01  # frames between a measuring time and any sampled time

# name: (owner kind, source rotation mode, source keys, target rotation mode[, owners, keys])
CASES = {
    "objects random quaternion → XYZ": ("objects", "QUATERNION", "random", "XYZ"),
    "bones random quaternion → XYZ": ("bones", "QUATERNION", "random", "XYZ"),
    "objects quaternion walk → XYZ": ("objects", "QUATERNION", "walk", "XYZ"),
    "bones quaternion walk → XYZ": ("bones", "QUATERNION", "walk", "XYZ"),
    "objects quaternion walk → ZXY": ("objects", "QUATERNION", "walk", "ZXY"),
    "objects XYZ walk → ZYX": ("objects", "XYZ", "walk", "ZYX"),
    "bones XYZ walk → ZYX": ("bones", "XYZ", "walk", "ZYX"),
}
TARGET_CASES = {
    "objects quaternion walk → XYZ, 10 × 25 frames": (
        "objects",
        "QUATERNION",
        "walk",
        "XYZ",
        10,
        3,
    ),
    "objects quaternion walk → XYZ, 100 × 997 frames": (
        "objects",
        "QUATERNION",
        "walk",
        "XYZ",
        100,
        84,
    ),
}
WALK_TURN = 1.5  # radians: the largest turn between two keys of a walk
SEEDS = {"random": 0, "walk": 1}


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="bench/blender/convert_bench.py")
    parser.add_argument("--dist", type=lambda p: Path(p).resolve(), default=ROOT / "build/dist")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--quick", action="store_true", help="one case, one round (a smoke test)")
    parser.add_argument("--targets-only", action="store_true", help="only TARGET_CASES")
    parser.add_argument(
        "--floors-only",
        action="store_true",
        help="only TARGET_CASES, only orientkit_default, its planning and the floors (FLOORS_ONLY;"
        " any Blender the add-on supports, Blender's own conversion not needed)",
    )
    parser.add_argument(
        "--profile",
        action="store_true",
        help="only the per-owner breakdown of orientkit_default on TARGET_CASES (cProfile)",
    )
    return parser.parse_args(argv)


# --- scenes -----------------------------------------------------------------------------------


def key_frames(count=KEYS):
    return FIRST_FRAME + KEY_STEP * np.arange(count, dtype=np.float64)


def random_keys(rng, mode, keys, count=KEYS):
    """`count` key values in Blender's layout of `mode` (quaternion or Euler). keys "random":
    independent random unit quaternions (neighbours often in opposite hemispheres, where
    Blender's channel-by-channel interpolation swings the long way round, through short
    quaternions); "walk": a sign-continuous random walk of turns of 0.3 to 1 times WALK_TURN,
    as Euler angles the branch nearest the previous key's."""
    if keys == "random":
        q = oracle.qunit(rng.normal(size=(count, 4)))
    else:
        q = oracle.random_quats(rng, count, WALK_TURN)
    if mode == "QUATERNION":
        return q
    euler, out = None, []
    for key in q:
        euler = mathutils.Quaternion(key).to_euler(mode, *([euler] if euler else []))
        out.append(tuple(euler))
    return np.array(out)


def build_scene(kind, mode, keys, seed, owners_count=OWNERS, count=KEYS):
    """A fresh file with `owners_count` owners of `kind`, `count` keys each, selected for the
    operators (Object Mode for objects, Pose Mode for bones); returns the owners."""
    orientkit_suite.fresh_file()
    rng = np.random.default_rng(seed)
    frames = key_frames(count)
    if kind == "objects":
        owners = [orientkit_suite.new_object(f"Owner{i}", mode) for i in range(owners_count)]
        for owner in owners:
            oracle.key_rotation(owner, frames, random_keys(rng, mode, keys, count))
            owner.select_set(True)
        bpy.context.view_layer.objects.active = owners[0]
    else:
        names = [f"Bone{i}" for i in range(owners_count)]
        rig = orientkit_suite.new_armature("Rig", names)
        owners = [rig.pose.bones[name] for name in names]
        for owner in owners:
            owner.rotation_mode = mode
            oracle.key_rotation(owner, frames, random_keys(rng, mode, keys, count))
        rig.select_set(True)
        bpy.context.view_layer.objects.active = rig
        bpy.ops.object.mode_set(mode="POSE")
        for owner in owners:
            oracle.pose_bone_select(owner, True)
    bpy.context.view_layer.update()
    return owners


# --- reading the motion back ------------------------------------------------------------------


def rotation_fcurves(owner):
    """The owner's F-curves of its current rotation property, by array index (Blender's API
    only: every F-curve of the assigned action, matched by data path)."""
    prop = oracle.PROPS[owner.rotation_mode]
    if isinstance(owner, bpy.types.PoseBone):
        prop = owner.path_from_id(prop)
    anim = owner.id_data.animation_data
    if anim is None or anim.action is None:
        return {}
    return {f.array_index: f for f in oracle.action_fcurves(anim.action) if f.data_path == prop}


def played(owner, times):
    """Unit quaternions (T, 4) of the owner's rotation as its F-curves play it at `times`; a
    channel without an F-curve holds the property's value."""
    prop = oracle.PROPS[owner.rotation_mode]
    value = list(getattr(owner, prop))
    curves = rotation_fcurves(owner)
    columns = [
        [curves[i].evaluate(t) for t in times] if i in curves else [value[i]] * len(times)
        for i in range(len(value))
    ]
    return oracle.blender_quats(owner.rotation_mode, np.array(columns).T)


def depsgraph_check(owners, frames):
    """The largest angle (degrees) between `played` and the scene's own evaluation
    (matrix_basis after frame_set) over the owners and the integer `frames`."""
    scene = bpy.context.scene
    worst = 0.0
    for frame in frames:
        scene.frame_set(int(frame))
        for owner in owners:
            q = owner.matrix_basis.to_3x3().normalized().to_quaternion()
            angle = oracle.quat_angle(np.array(tuple(q)), played(owner, [frame])[0])
            worst = max(worst, float(np.degrees(angle)))
    return worst


def rotation_keys(owners):
    return sum(len(c.keyframe_points) for o in owners for c in rotation_fcurves(o).values())


def measuring_times(rng, sampled_per_frame, count=KEYS):
    """(frames, between): every frame of the keyed range, and BETWEEN times inside each frame
    interval, each at least MIN_GAP from the multiples of 1 / sampled_per_frame."""

    def clear(offset):
        grid = offset * sampled_per_frame
        return abs(grid - round(grid)) / sampled_per_frame >= MIN_GAP

    if not all(clear(offset) for offset in FIXED_OFFSETS):
        raise ValueError(f"an offset of {FIXED_OFFSETS} is a sampled time")
    frames = np.arange(FIRST_FRAME, FIRST_FRAME + KEY_STEP * (count - 1) + 0.5)
    between = []
    for frame in frames[:-1]:
        offsets = list(FIXED_OFFSETS)
        while len(offsets) < BETWEEN:
            offset = rng.uniform(0.0, 1.0)
            if clear(offset):
                offsets.append(offset)
        between += [frame + offset for offset in offsets]
    return frames, np.array(between)


# --- the contestants --------------------------------------------------------------------------


def _evaluate():
    """The depsgraph update every operator call ends with (bpy.ops runs it after FINISHED)."""
    bpy.context.view_layer.update()


def builtin_function(target, bake):
    def body(owners):
        for owner in owners:
            owner.convert_rotation_mode(rotation_mode=target, bake=bake)
        _evaluate()

    return body


def operator_call(operator, **props):
    """A contestant calling `operator` (a bpy.ops function) on the selection with `props`."""

    def body(owners):
        result = operator(**props)
        if result != {"FINISHED"}:
            raise RuntimeError(f"{operator.idname_py()}({props}) returned {result}")
        _evaluate()

    return body


def one_thread(body):
    """`body` with the native module's batched calls on the calling thread only
    (ORIENTKIT_THREADS=1, read by each call): the like-for-like comparison with Blender's
    single-threaded conversion."""

    def call(owners):
        saved = os.environ.get("ORIENTKIT_THREADS")
        os.environ["ORIENTKIT_THREADS"] = "1"
        try:
            body(owners)
        finally:
            if saved is None:
                del os.environ["ORIENTKIT_THREADS"]
            else:
                os.environ["ORIENTKIT_THREADS"] = saved

    return call


def contestants(target):
    return {
        "builtin": builtin_function(target, False),
        "builtin_bake": builtin_function(target, True),
        "builtin_op": operator_call(bpy.ops.anim.rotation_mode_convert, mode=target, bake=False),
        "builtin_op_bake": operator_call(
            bpy.ops.anim.rotation_mode_convert, mode=target, bake=True
        ),
        "orientkit": operator_call(
            bpy.ops.orientkit.convert_rotation_mode, mode=target, tolerance=0.0
        ),
        "orientkit_default": operator_call(bpy.ops.orientkit.convert_rotation_mode, mode=target),
        "orientkit_default_1thread": one_thread(
            operator_call(bpy.ops.orientkit.convert_rotation_mode, mode=target)
        ),
        "orientkit_0.01": operator_call(
            # The operator's tolerance is an angle property (radians); TOLERANCE_DEG is degrees.
            bpy.ops.orientkit.convert_rotation_mode,
            mode=target,
            tolerance=math.radians(TOLERANCE_DEG),
        ),
    }


def orientkit_plan(target, tolerance=None):
    """Only the planning of the orientkit conversion, through the add-on's job function:
    reading the keys, sampling, converting and fitting; nothing is written. `tolerance` in
    degrees; None: the job's default."""

    def body(owners):
        convert = orientkit_suite.addon_module("convert")
        jobs = orientkit_suite.addon_module("jobs")
        extra = {} if tolerance is None else {"tolerance": math.radians(tolerance)}
        convert.plan_convert_rotation_mode(owners, jobs.ConvertOptions(mode=target, **extra))

    return body


def plans(target):
    """Timing-only rows: where the orientkit conversions spend their time."""
    return {
        "orientkit_plan": orientkit_plan(target, 0.0),
        "orientkit_default_plan": orientkit_plan(target),
        "orientkit_0.01_plan": orientkit_plan(target, TOLERANCE_DEG),
    }


# --- the floors: Blender's API alone, for the keys orientkit_default writes --------------------

# What read_curve reads of every source F-curve: (attribute, values per key, dtype).
READ_ATTRIBUTES = (
    ("co", 2, np.float32),
    ("handle_left", 2, np.float32),
    ("handle_right", 2, np.float32),
    ("interpolation", 1, np.int8),
)
# What the floor writes of every new F-curve, in the add-on's order (keys._write_buffers), in
# the buffer types the add-on writes (Blender's own one-byte storage of interpolation and of
# handle types: the fastest foreach_set there is).
KEY_ATTRIBUTES = (
    ("co", 2, np.float32),
    ("interpolation", 1, np.int8),
    ("handle_left_type", 1, np.uint8),
    ("handle_right_type", 1, np.uint8),
    ("handle_left", 2, np.float32),
    ("handle_right", 2, np.float32),
)


def _key_buffers(fcurve):
    points = fcurve.keyframe_points
    out = {}
    for name, width, dtype in KEY_ATTRIBUTES:
        out[name] = np.empty(len(points) * width, dtype=dtype)
        points.foreach_get(name, out[name])
    return out


def converted_keys(make, target):
    """Per owner of a fresh scene of `make`, what orientkit_default's operator changes: the
    (data_path, index) of the source F-curves it removes, per new F-curve (data_path, index,
    group name, KEY_ATTRIBUTES buffers) and the rotation mode it sets; read from the scene
    after one untimed call (Blender's API only)."""
    owners = make()
    removed = [[(f.data_path, f.array_index) for f in rotation_fcurves(o).values()] for o in owners]
    contestants(target)["orientkit_default"](owners)
    out = []
    for owner, gone in zip(owners, removed, strict=True):
        curves = [
            (f.data_path, f.array_index, f.group.name if f.group else "", _key_buffers(f))
            for f in rotation_fcurves(owner).values()
        ]
        out.append({"removed": gone, "curves": curves, "mode": owner.rotation_mode})
    return out


def write_converted(owners, planned):
    """The keys of `planned` (converted_keys) written with the fewest bpy calls: per ID one
    F-curve container; per owner FCurves.find and remove of each source F-curve, FCurves.new of
    each new one, keyframe_points.add, one foreach_set per KEY_ATTRIBUTES (handle types key by
    key where Blender ignores their foreach_set, as 3.4 does), update(), then the rotation mode."""
    containers = {}
    free = None
    for owner, plan in zip(owners, planned, strict=True):
        id_ = owner.id_data
        container = containers.get(id_.name_full)
        if container is None:
            container = containers[id_.name_full] = api_floors.fcurve_container(id_)
            keyword = api_floors.new_fcurve_keyword(container)
        collection = container.fcurves
        for path, index in plan["removed"]:
            collection.remove(collection.find(path, index=index))
        for path, index, group, buffers in plan["curves"]:
            fcurve = collection.new(path, index=index, **({keyword: group} if keyword else {}))
            points = fcurve.keyframe_points
            points.add(len(buffers["interpolation"]))
            for name, _, _ in KEY_ATTRIBUTES:
                points.foreach_set(name, buffers[name])
            if free is None:
                free = len(points) == 0 or points[0].handle_left_type == "FREE"
            if not free:
                for point in points:
                    point.handle_left_type = "FREE"
                    point.handle_right_type = "FREE"
                points.foreach_set("handle_left", buffers["handle_left"])
                points.foreach_set("handle_right", buffers["handle_right"])
            fcurve.update()
        owner.rotation_mode = plan["mode"]


def floors(make, target):
    """The floor contestants of a case: floor_write writes converted_keys' keys in one call of
    a registered REGISTER|UNDO operator (api_floors.operator_call) and ends with the depsgraph
    update, like the operator contestants; floor_write_bare (timing only) the same writes and
    depsgraph update without the operator call; floor_read (timing only) returns the seconds of the
    bare foreach_get calls of READ_ATTRIBUTES on every source F-curve (found beforehand)."""
    planned = converted_keys(make, target)

    def write(owners):
        api_floors.operator_call(lambda: write_converted(owners, planned))
        _evaluate()

    def bare(owners):
        write_converted(owners, planned)
        _evaluate()

    def read(owners):
        curves = [f for owner in owners for f in rotation_fcurves(owner).values()]
        return api_floors.foreach_gets(curves, READ_ATTRIBUTES)

    return {"floor_write": write}, {"floor_write_bare": bare, "floor_read": read}


# --- measuring --------------------------------------------------------------------------------


def accuracy(make, body, target, times):
    """Keys and largest angles (degrees) to the original motion of one conversion."""
    owners = make()
    before = [[played(o, t) for t in times] for o in owners]
    body(owners)
    wrong = [o.rotation_mode for o in owners if o.rotation_mode != target]
    if wrong:
        raise RuntimeError(f"owners left in {wrong} instead of {target}")
    per_owner = [
        [
            float(np.degrees(oracle.quat_angle(played(owner, t), original[i]).max()))
            for i, t in enumerate(times)
        ]
        for owner, original in zip(owners, before, strict=True)
    ]
    return {
        "keys": rotation_keys(owners),
        "frames_deg": max(p[0] for p in per_owner),
        "between_deg": max(p[1] for p in per_owner),
        "per_owner": {
            "keys": [rotation_keys([owner]) for owner in owners],
            "frames_deg": [p[0] for p in per_owner],
            "between_deg": [p[1] for p in per_owner],
        },
    }


def timed(make, body):
    """Seconds of body(owners) on a fresh scene, or what it returns if it times itself."""
    owners = make()
    gc.collect()
    start = time.perf_counter()
    seconds = body(owners)
    elapsed = time.perf_counter() - start
    return seconds if isinstance(seconds, float) else elapsed


# --floors-only: orientkit at its defaults and the floors, in any Blender the add-on supports.
FLOORS_ONLY = (
    "orientkit_default",
    "floor_write",
    "orientkit_default_plan",
    "floor_write_bare",
    "floor_read",
)


def bench_case(name, case, seed, repeat, sampled_per_frame, only=None):
    kind, source, keys, target, *size = case
    owners_count, count = size or (OWNERS, KEYS)

    def make():
        return build_scene(kind, source, keys, seed, owners_count, count)

    times = measuring_times(np.random.default_rng(seed + 1000), sampled_per_frame, count)
    bodies = contestants(target)
    written, read = floors(make, target)
    bodies.update(written)
    timed_bodies = {**bodies, **plans(target), **read}
    if only is not None:
        bodies = {k: v for k, v in bodies.items() if k in only}
        timed_bodies = {k: v for k, v in timed_bodies.items() if k in only}
    runs = {key: [] for key in timed_bodies}
    for _ in range(repeat):
        for key, body in timed_bodies.items():
            runs[key].append(timed(make, body))
    rows = {key: accuracy(make, body, target, times) for key, body in bodies.items()}
    for key in timed_bodies:
        rows.setdefault(key, {"keys": None, "frames_deg": None, "between_deg": None})
        rows[key]["seconds"] = statistics.median(runs[key])
        rows[key]["runs"] = runs[key]
    for key, row in rows.items():
        peer = rows.get("builtin", rows["orientkit_default"])
        peer_bake = rows.get("builtin_bake", rows["orientkit_default"])
        row["x_builtin"] = row["seconds"] / peer["seconds"]
        row["x_builtin_bake"] = row["seconds"] / peer_bake["seconds"]
        measured = (
            f"keys {row['keys']:5d}  frames {row['frames_deg']:9.5f}°  "
            f"between {row['between_deg']:9.5f}°"
            if row["keys"] is not None
            else f"{'(timing only)':47s}"
        )
        print(
            f"{name:32s} {key:19s} {measured}  {row['seconds'] * 1e3:8.2f} ms  "
            f"×{row['x_builtin']:6.2f} builtin  ×{row['x_builtin_bake']:6.2f} builtin_bake",
            flush=True,
        )
    keyed = make()
    checked = depsgraph_check(keyed, times[0])
    return {
        "kind": kind,
        "source": source,
        "source_keys": keys,
        "target": target,
        "owners": len(keyed),
        "key_frames": key_frames(count).tolist(),
        "keys_keyed": rotation_keys(keyed),
        "depsgraph_deg": checked,
        "measured_frames": len(times[0]),
        "measured_between": len(times[1]),
        "rows": rows,
    }


# Where orientkit_default's operator spends its time (--profile): cProfile's cumulative time of
# each of these functions (matched by name), the operator call itself the rest.
PROFILE_SPANS = (
    ("keys read, sample grid (_read_convert)", "_read_convert"),
    ("sampling (evaluate_keyed_curves)", "evaluate_keyed_curves"),
    ("native refine (refine_source_samples)", "refine_source_samples"),
    ("native convert (convert_rotation)", "convert_rotation"),
    ("native fit (fit_keys)", "fit_keys"),
    ("plan (plan_convert_rotation_mode)", "plan_convert_rotation_mode"),
    ("undo snapshot (Transaction.__enter__)", "__enter__"),
    ("writes (write_conversions)", "write_conversions"),
)


# The native functions among PROFILE_SPANS: cProfile sees only CPython's own built-in function
# type, not nanobind's, so profile_case calls them through Python wrappers of the same name.
NATIVE_SPANS = ("evaluate_keyed_curves", "refine_source_samples", "convert_rotation", "fit_keys")


@contextlib.contextmanager
def profiled_natives():
    """The native module's NATIVE_SPANS functions wrapped by Python functions while inside."""
    module = orientkit_suite.addon_module("native").load()[0]
    originals = {name: getattr(module, name) for name in NATIVE_SPANS}

    def wrapped(function):
        def call(*args, **kwargs):
            return function(*args, **kwargs)

        # cProfile names a function by its code object: the wrapper's takes the native's name.
        name = function.__name__
        call.__code__ = call.__code__.replace(co_name=name, co_qualname=name)
        call.__name__ = call.__qualname__ = name
        return call

    try:
        for name, function in originals.items():
            setattr(module, name, wrapped(function))
        yield
    finally:
        for name, function in originals.items():
            setattr(module, name, function)


def profile_case(name, case, seed, repeat):
    """{span: seconds per owner} of orientkit_default on `case`, the median of `repeat` runs."""
    import cProfile
    import pstats

    kind, source, keys, target, owners_count, count = case
    body = contestants(target)["orientkit_default"]
    runs = {label: [] for label, _ in PROFILE_SPANS}
    runs["operator (wall, no profiler)"] = []
    runs["operator (profiled total)"] = []
    for _ in range(repeat):
        owners = build_scene(kind, source, keys, seed, owners_count, count)
        gc.collect()
        start = time.perf_counter()
        body(owners)
        runs["operator (wall, no profiler)"].append(time.perf_counter() - start)
        owners = build_scene(kind, source, keys, seed, owners_count, count)
        gc.collect()
        profiler = cProfile.Profile()
        with profiled_natives():
            start = time.perf_counter()
            profiler.runcall(body, owners)
            runs["operator (profiled total)"].append(time.perf_counter() - start)
        stats = pstats.Stats(profiler).stats
        for label, func in PROFILE_SPANS:
            total = 0.0
            for (filename, _, funcname), (_, _, _, cumulative, _) in stats.items():
                named = funcname in (func, f"<built-in method {func}>") or (
                    funcname.endswith(f".{func}>") or f"'{func}'" in funcname
                )
                if named and (func != "__enter__" or "transaction" in filename):
                    total += cumulative
            runs[label].append(total)
    per_owner = {label: statistics.median(v) / owners_count for label, v in runs.items()}
    print(f"{name} ({owners_count} owners): per owner, median of {repeat}", flush=True)
    for label, seconds in per_owner.items():
        print(f"  {label:42s} {seconds * 1e6:9.1f} µs", flush=True)
    return per_owner


def main(argv):
    args = parse_args(suite_run.script_args(argv))
    suite_run.check_isolated()
    if "convert_rotation_mode" not in bpy.types.Object.bl_rna.functions and not args.floors_only:
        raise SystemExit(
            f"convert_bench.py: Blender {bpy.app.version_string} has no "
            "Object.convert_rotation_mode (Blender 5.3+); --floors-only runs without it"
        )
    extension_zip, legacy_zip = suite_run.zip_names(args.dist)
    zip_path = extension_zip if suite_run.has_extensions() else legacy_zip
    orientkit_suite.INSTALLED = suite_run.install(zip_path, args.dist)
    # orientkit's fit checks the curves at SUBFRAMES times per frame; the measuring times avoid
    # them (and with them the frames, where Blender's bake keys).
    sampled_per_frame = orientkit_suite.addon_module("sampling").SUBFRAMES
    load_average = os.getloadavg()
    print(f"orientkit convert benchmark: Blender {bpy.app.version_string}, {zip_path.name}")
    if args.profile:
        print(f"load average {load_average}")
        out = {
            name: profile_case(name, case, SEEDS[case[2]], args.repeat)
            for name, case in TARGET_CASES.items()
        }
        out["load_average"] = load_average
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1))
        return 0
    cases = dict(list(CASES.items())[:1]) if args.quick else CASES
    repeat = 1 if args.quick else args.repeat
    results, targets = {}, {}
    only = FLOORS_ONLY if args.floors_only else None
    skip = args.targets_only or args.floors_only
    for out, chosen in ((results, {} if skip else cases), (targets, TARGET_CASES)):
        for name, case in chosen.items():
            out[name] = bench_case(name, case, SEEDS[case[2]], repeat, sampled_per_frame, only)
    out = {
        "blender": bpy.app.version_string,
        "python": sys.version.split()[0],
        "install": orientkit_suite.INSTALLED.method,
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "load_average": load_average,
        # What the native module's batched calls run on by default (orientkit_default) and what
        # ORIENTKIT_THREADS said for the whole run (None: not set).
        "hardware_threads": os.cpu_count(),
        "threads_env": os.environ.get("ORIENTKIT_THREADS"),
        "repeat": repeat,
        "key_frames": key_frames().tolist(),
        "tolerance_deg": TOLERANCE_DEG,
        "default_tolerance_deg": getattr(
            orientkit_suite.addon_module("convert"), "DEFAULT_TOLERANCE_DEG", 0.0
        ),
        "walk_turn_rad": WALK_TURN,
        "fixed_offsets": FIXED_OFFSETS,
        "between_per_frame": BETWEEN,
        "sampled_per_frame": sampled_per_frame,
        "cases": results,
        "target_cases": targets,
        "floors_only": args.floors_only,
        # One profiled round per target case: where orientkit_default's time goes, per owner.
        "profile": {}
        if args.floors_only
        else {
            name: profile_case(name, case, SEEDS[case[2]], 1) for name, case in TARGET_CASES.items()
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1))
    print(f"wrote {args.out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
