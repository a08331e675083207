"""orientkit's Blender bake benchmark: the add-on's bake against the scripts users would write,
in the same Blender process, on the same keys.

    blender -b --factory-startup --python-exit-code 1 --python bench/blender/bake_bench.py -- \\
        --dist build/dist --out build/bench/blender-3.4.json
    <bpy venv>/bin/python bench/blender/bake_bench.py --dist build/dist --out build/bench/bpy.json

`make bench` runs both (Debian's Blender 3.4 binary and the bpy 5.3 module, the two ends of the
supported range), each installing the
add-on from its zip in build/dist like a user does (tests/blender/run.py's helpers, in an isolated
user directory under build/blender-user/).

Scenes (quaternion rotation keys, random turns of up to 1.5 rad between keys):
  objects     50 empties, keys every 50 frames over frames 0-1000: 1001 baked frames each
  armature    a 60-bone armature, keys every 100 frames over frames 0-10000: 10001 frames each
  objects200  200 empties, keys every 20 frames over frames 0-200: 201 frames each
  bones200    200 pose bones of one armature, keys every 20 frames over frames 0-200
The 200-owner scenes are the shape of a shot (many owners, a few hundred frames), where what the
bake costs per owner, not per key, decides its time.
Each run bakes every owner at every frame with LINEAR keys, so all of them write the same keys:
  bake             bpy.ops.orientkit.bake_rotation(method="SLERP", step=1, tolerance=0), the
                   operator with the LINEAR path (keep_original: the bake goes into a copy of
                   the action)
  keyframe_insert  per frame and owner: mathutils Quaternion.slerp between the surrounding keys,
                   set rotation_quaternion, keyframe_insert (run on the first owners only, as it
                   is slow; reported per owner-frame)
  mathutils        per frame: mathutils slerp into a list, then per F-curve one
                   keyframe_points.add and foreach_set of "co" and "interpolation", update()
  floor            the same writes of values computed beforehand (untimed): Blender's own cost
Times are the median of --repeat runs, each on a freshly built scene (building is not timed), as
seconds per owner-frame. Memory is measured in separate runs (tracemalloc slows Python code):
  python_peak   tracemalloc peak above the start: Python objects and numpy buffers the run
                allocates (Blender's own key storage is C memory, not traced)
  rss_peak      peak resident set above the start (/proc/self/status VmHWM after resetting it
                through /proc/self/clear_refs): everything, Blender's key storage and undo included
  maxrss_delta  the growth of getrusage(RUSAGE_SELF).ru_maxrss (the process's peak so far; 0 when
                the run stays below an earlier peak)
  key_bytes     keys written × 8 bytes (a float32 frame and value, the buffer foreach_set takes)
The frame-count sweep bakes the 50 objects over several frame counts (bake, mathutils, floor) for
the plot of time against frames.

Adaptive bake: the operator with tolerance=0.01 (degrees) against the dense bake
(tolerance=0), method SLERP, in interleaved rounds on freshly built scenes:
  rig    60 pose bones, quaternion keys every 10 frames over frames 0-10000
  demo   tools/demo_scenes.py's keyed originals: the aircraft (XYZ Euler, keys at frames 1 and 25),
         the spinner (quaternion, 1 and 25) and the 4-bone tail (quaternion, 1, 9, 17, 25)
Each row gives the median seconds, the keys on the rotation F-curves afterwards, and (from one
more run through the add-on's job functions) the largest error the fit measured; keys_keyed
counts the keys before the bake (the fewest an adaptive bake can write, as it keeps them).
"""

import argparse
import gc
import json
import math
import os
import re
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "tests" / "blender"))
sys.path.insert(0, str(HERE))

import api_floors  # noqa: E402  (Blender's API alone: the least each span can cost)
import bpy  # noqa: E402
import numpy as np  # noqa: E402
import orientkit_suite  # noqa: E402
import run as suite_run  # noqa: E402  (tests/blender/run.py: install helpers)
from api_rows import (  # noqa: E402
    API_COPY,
    API_EMPTY,
    API_FLOOR_OP,
    API_FLOOR_OP_CALL,
    API_FOREACH_GET,
    API_KEEP,
    API_KEEP_OP,
    API_KEEP_OP_CALL,
    API_LOOKUPS,
)
from mathutils import Quaternion  # noqa: E402

# scene: (kind, owners, last frame, key step, keyframe_insert owners, keyframe_insert frames)
SIZES = {
    "objects": ("objects", 50, 1000, 50, 5, 1000),
    "armature": ("armature", 60, 10000, 100, 6, 1000),
    "objects200": ("objects", 200, 200, 20, 5, 200),
    "bones200": ("armature", 200, 200, 20, 5, 200),
}


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="bench/blender/bake_bench.py")
    parser.add_argument("--dist", type=lambda p: Path(p).resolve(), default=ROOT / "build/dist")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="small scenes (a smoke test)")
    parser.add_argument(
        "--scene",
        choices=(*SIZES, "adaptive"),
        action="append",
        help="only this scene (repeatable)",
    )
    parser.add_argument("--no-sweep", action="store_true", help="skip the frame-count sweep")
    parser.add_argument(
        "--profile",
        action="store_true",
        help="only the per-owner breakdown of the dense bake (profile_bake) of each scene",
    )
    return parser.parse_args(argv)


# --- scenes -----------------------------------------------------------------------------------


def random_walk(rng, n):
    """n unit quaternions [w, x, y, z], each turned 0.2 to 1.5 rad from the previous one."""
    q = [Quaternion(rng.standard_normal(4)).normalized()]
    for _ in range(n - 1):
        axis = rng.standard_normal(3)
        turn = Quaternion(axis / np.linalg.norm(axis), rng.uniform(0.2, 1.5))
        q.append((q[-1] @ turn).normalized())
    return np.array([tuple(k) for k in q])


class Scene:
    """Owners (objects or pose bones) with quaternion keys; `frames` are the baked frames."""

    def __init__(self, kind, owners_count, frames, key_step, seed=1):
        self.kind = kind
        orientkit_suite.fresh_file()
        fc = orientkit_suite.addon_module("fcurves")
        keys = orientkit_suite.addon_module("keys")
        rng = np.random.default_rng(seed)
        self.key_frames = np.arange(0.0, frames + 0.5, key_step)
        self.frames = np.arange(0.0, frames + 0.5)
        if kind == "objects":
            self.owners = []
            for i in range(owners_count):
                obj = bpy.data.objects.new(f"Bench{i:03d}", None)
                bpy.context.scene.collection.objects.link(obj)
                obj.rotation_mode = "QUATERNION"
                self.owners.append(obj)
            bpy.context.view_layer.objects.active = self.owners[0]
            for obj in self.owners:
                obj.select_set(True)
        else:
            names = [f"Bone{i:03d}" for i in range(owners_count)]
            rig = orientkit_suite.new_armature("BenchRig", names)
            self.owners = [rig.pose.bones[name] for name in names]
            for bone in self.owners:
                bone.rotation_mode = "QUATERNION"
        self.key_quats = [random_walk(rng, len(self.key_frames)) for _ in self.owners]
        for owner, quats in zip(self.owners, self.key_quats, strict=True):
            keys.write_channels(fc.rotation_channels(owner), self.key_frames, quats, "BEZIER")
        if kind == "armature":
            rig = self.owners[0].id_data
            rig.select_set(True)
            bpy.context.view_layer.objects.active = rig
            bpy.ops.object.mode_set(mode="POSE")
            for bone in self.owners:
                if "select" in bpy.types.PoseBone.bl_rna.properties:
                    bone.select = True
                else:
                    bone.bone.select = True
        # Evaluated before the timing starts, so that no contestant pays for building the scene.
        bpy.context.view_layer.update()

    @property
    def owner_frames(self):
        return len(self.owners) * len(self.frames)

    @property
    def key_bytes(self):
        return 8 * 4 * self.owner_frames


# --- the contestants --------------------------------------------------------------------------


def _segments(key_frames, frames):
    """(segment index, parameter) of every frame."""
    seg = np.clip(np.searchsorted(key_frames, frames, side="right") - 1, 0, len(key_frames) - 2)
    u = (frames - key_frames[seg]) / (key_frames[seg + 1] - key_frames[seg])
    return seg.tolist(), u.tolist()


def _buffers(frames, values):
    """Per channel, the float32 "co" buffer [frame, value, ...] of LINEAR keys, and the
    "interpolation" buffer they share, of Blender's own one-byte type (keys.INTERPOLATION_DTYPE:
    the fastest foreach_set there is, as the add-on writes it)."""
    keys = orientkit_suite.addon_module("keys")
    n = len(frames)
    modes = np.full(n, keys.INTERPOLATION["LINEAR"], dtype=keys.INTERPOLATION_DTYPE)
    out = []
    for i in range(values.shape[1]):
        co = np.empty((n, 2), dtype=np.float32)
        co[:, 0] = frames
        co[:, 1] = values[:, i]
        out.append((co.ravel(), modes))
    return out


def _write(owner, buffers):
    """One owner's rotation F-curves replaced by the keys of `buffers`: per F-curve one
    keyframe_points.add, one foreach_set of "co" and of "interpolation", update()."""
    fc = orientkit_suite.addon_module("fcurves")
    for fcurve, (co, modes) in zip(
        fc.ensure_fcurves(fc.rotation_channels(owner)), buffers, strict=True
    ):
        points = fcurve.keyframe_points
        points.clear()
        points.add(len(modes))
        points.foreach_set("co", co)
        points.foreach_set("interpolation", modes)
        fcurve.update()


def _evaluate():
    """The depsgraph update every operator call ends with (bpy.ops runs it after FINISHED): the
    scripts get it too, so that every contestant leaves the scene evaluated with its new keys."""
    bpy.context.view_layer.update()


def run_bake(scene):
    result = bpy.ops.orientkit.bake_rotation(method="SLERP", step=1, tolerance=0.0)
    if result != {"FINISHED"}:
        raise RuntimeError(f"bake_rotation returned {result}")


def run_bake_jobs(scene):
    """The same bake through the add-on's job functions, as its command line runs them: no
    operator, no undo step, no depsgraph update."""
    jobs = orientkit_suite.addon_module("jobs")
    jobs.BakeOptions(method="SLERP", step=1, tolerance=0.0).plan(scene.owners).write()
    _evaluate()


def run_keyframe_insert(scene, owners, frames):
    frames = scene.frames[:frames]
    seg, u = _segments(scene.key_frames, frames)
    frames = frames.tolist()
    for owner, keys in zip(scene.owners[:owners], scene.key_quats, strict=False):
        q = [Quaternion(k) for k in keys]
        for f, s, t in zip(frames, seg, u, strict=True):
            owner.rotation_quaternion = q[s].slerp(q[s + 1], t)
            owner.keyframe_insert("rotation_quaternion", frame=f)
    _evaluate()


def run_mathutils(scene):
    seg, u = _segments(scene.key_frames, scene.frames)
    for owner, keys in zip(scene.owners, scene.key_quats, strict=True):
        q = [Quaternion(k) for k in keys]
        values = [q[s].slerp(q[s + 1], t) for s, t in zip(seg, u, strict=True)]
        _write(owner, _buffers(scene.frames, np.array(values)))
    _evaluate()


def floor_buffers(scene):
    """The floor's keys, computed before the timing starts: foreach_set buffers of the slerp."""
    ok = orientkit_suite.addon_module("native").load()[0]
    return [
        _buffers(scene.frames, ok.interpolate(scene.key_frames, k, scene.frames))
        for k in scene.key_quats
    ]


def run_floor(scene, buffers):
    for owner, b in zip(scene.owners, buffers, strict=True):
        _write(owner, b)
    _evaluate()


# --- measuring --------------------------------------------------------------------------------


def _status_kb(key):
    with open("/proc/self/status") as f:
        return int(re.search(rf"^{key}:\s+(\d+)", f.read(), re.M).group(1))


def _reset_hwm():
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def timed(make_scene, body):
    """Seconds of body(scene) on a freshly built scene."""
    scene = make_scene()
    gc.collect()
    start = time.perf_counter()
    body(scene)
    return time.perf_counter() - start


def memory(make_scene, body):
    """Peak memory of body(scene) on a freshly built scene (see the module docstring)."""
    scene = make_scene()
    gc.collect()
    rss0 = _status_kb("VmRSS")
    hwm_ok = _reset_hwm()
    maxrss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    tracemalloc.start()
    body(scene)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    maxrss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    hwm = _status_kb("VmHWM")
    return {
        "python_peak": peak,
        "rss_peak": (hwm - rss0) * 1024 if hwm_ok else None,
        "maxrss_delta": (maxrss1 - maxrss0) * 1024,
    }


def rounds(make_scene, contestants, repeat):
    """Median seconds of every contestant over `repeat` rounds; each round runs every contestant
    once, in turn, so that a change in the machine's load hits all of them alike."""
    runs = {name: [] for name in contestants}
    for _ in range(repeat):
        for name, body in contestants.items():
            runs[name].append(timed(make_scene, body))
    return {name: (statistics.median(r), r) for name, r in runs.items()}


# The spans of the dense bake's breakdown (`profile_bake`): (label, add-on module, attribute),
# each the add-on function whose calls are timed (none nested in another); "Class.method" times
# a method.
PROFILE_SPANS = (
    ("read: RNA lookups (channels, ID state, F-curves)", "sampling", "readable"),
    ("read: foreach_get of the keys", "keys", "read_many"),
    ("native calls (with their argument arrays)", "bake_groups", "bake_group"),
    ("action copy (keep original)", "rebake", "new_bake_action"),
    ("undo state (Transaction)", "transaction", "Transaction.__enter__"),
    ("undo state (Transaction)", "transaction", "Transaction.__exit__"),
    ("write: F-curve lookups", "fcurves", "ensure_fcurves"),
    ("write: F-curve lookups", "fcurves", "fcurve_container"),
    ("write: foreach_set writes (clear, add, set, update)", "keys", "_write_buffers"),
)
# Enclosing calls the breakdown subtracts its spans from.
PROFILE_OUTER = (("plan", "bake", "plan_bake"), ("execute", "operators", "_Job.execute"))
PLAN_SPANS = PROFILE_SPANS[:3]


def _timed_wrapper(function, totals, label):
    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            totals[label] = totals.get(label, 0.0) + time.perf_counter() - start

    if function.__name__ != "execute":
        return wrapper

    # Blender passes an operator's execute as many arguments as its code names.
    def execute(self, context):
        return wrapper(self, context)

    return execute


def _profiled_call(body, scene, spans):
    """body(scene) with every span's function wrapped: (seconds of the call, {label: seconds})."""
    totals, saved = {}, []
    for label, module_name, attribute in spans:
        owner = orientkit_suite.addon_module(module_name)
        *classes, name = attribute.split(".")
        for class_name in classes:
            owner = getattr(owner, class_name)
        saved.append((owner, name, owner.__dict__[name] if classes else getattr(owner, name)))
        setattr(owner, name, _timed_wrapper(saved[-1][2], totals, label))
    try:
        gc.collect()
        start = time.perf_counter()
        body(scene)
        total = time.perf_counter() - start
    finally:
        for owner, name, function in reversed(saved):
            setattr(owner, name, function)
    return total, totals


def profile_bake(make_scene, repeat, buffers):
    """The dense bake operator's time per owner (µs) in spans (PROFILE_SPANS; "planning" is the
    rest of plan_bake, "operator call" what bpy.ops adds to execute: the undo push, the redo
    registration, the depsgraph update), the median of `repeat` runs on fresh scenes, beside the
    floor's (its foreach_set `buffers` written, then its depsgraph update) per owner and per
    F-curve, in runs of their own alternating with the bake's, and the least Blender's API costs
    for the spans (api_minimums, in the same runs)."""
    runs = []
    for _ in range(repeat):
        scene = make_scene()
        total, spans = _profiled_call(run_bake, scene, PROFILE_SPANS + PROFILE_OUTER)
        owners = len(scene.owners)
        inner = sum(v for k, v in spans.items() if k not in ("plan", "execute"))
        planned = sum(spans.get(label, 0.0) for label in {label for label, _, _ in PLAN_SPANS})
        row = {label: spans.get(label, 0.0) for label, _, _ in PROFILE_SPANS}
        row["planning (Python, the rest of plan_bake)"] = spans["plan"] - planned
        row["the rest of execute (reports, summary)"] = (
            spans["execute"] - inner - (spans["plan"] - planned)
        )
        row["operator call (undo push, redo, depsgraph)"] = total - spans["execute"]
        row["total (operator)"] = total
        floor = make_scene()
        curves = 0
        gc.collect()
        start = time.perf_counter()
        for owner, b in zip(floor.owners, buffers, strict=True):
            _write(owner, b)
            curves += len(b)
        written = time.perf_counter()
        _evaluate()
        end = time.perf_counter()
        row["floor: foreach_set writes"] = written - start
        row["floor: depsgraph update"] = end - written
        row["floor (total)"] = end - start
        row.update(api_minimums(make_scene, buffers))
        runs.append({k: v / owners * 1e6 for k, v in row.items()})
        runs[-1]["floor per F-curve"] = (end - start) / curves * 1e6
    return {k: statistics.median(r[k] for r in runs) for k in runs[0]}


def api_minimums(make_scene, buffers):
    """{API_*: seconds} on fresh scenes of `make_scene` (api_floors: Blender's API alone, what
    each call needs made beforehand, untimed): the registered empty REGISTER|UNDO operator called
    through bpy.ops, then the F-curve lookups the reader makes (FCurves.find of every rotation
    channel), its foreach_get calls (read_keys: "co" and "interpolation" of every F-curve),
    action.copy() of each owner's action (the distinct ones: one per ID); on another scene the
    floor's writes (`buffers`) inside one call of that operator; on a third, in one such call,
    each ID's action kept as the bake keeps it (api_floors.keep_originals: copied, named and
    assigned) and the floor's writes into the copies."""
    fc = orientkit_suite.addon_module("fcurves")
    rebake = orientkit_suite.addon_module("rebake")
    scene = make_scene()
    channels = [fc.rotation_channels(owner) for owner in scene.owners]
    paths = [(fc.fcurve_collection(c.id), c.data_path) for c in channels]
    actions = {}
    for c in channels:
        action = fc.assigned_action(c.id)
        actions[action.name_full] = action
    gc.collect()
    out = {API_EMPTY: api_floors.operator_call()[0]}
    out[API_LOOKUPS], curves = api_floors.lookups(paths, channels[0].count)
    keys = orientkit_suite.addon_module("keys")
    # What read_keys reads, in its buffer types.
    attributes = (("co", 2, np.float32), ("interpolation", 1, keys.INTERPOLATION_DTYPE))
    out[API_FOREACH_GET] = api_floors.foreach_gets(curves, attributes)
    out[API_COPY] = api_floors.action_copies(actions.values())
    floor = make_scene()

    def writes():
        for owner, b in zip(floor.owners, buffers, strict=True):
            _write(owner, b)

    gc.collect()
    total, inner = api_floors.operator_call(writes)
    out[API_FLOOR_OP] = total
    out[API_FLOOR_OP_CALL] = total - inner
    # What the bake's keep_original adds: each ID's action copied, named and assigned, then the
    # floor's writes into the copies, in one operator call (whose depsgraph update then
    # evaluates the new actions).
    kept = make_scene()
    ids = list({owner.id_data.name_full: owner.id_data for owner in kept.owners}.values())
    keep = [0.0]

    def keep_and_write():
        keep[0] = api_floors.keep_originals(ids, fc.ACTION_SUFFIX, rebake.ORIGINAL_PROPERTY)
        for owner, b in zip(kept.owners, buffers, strict=True):
            _write(owner, b)

    gc.collect()
    total, inner = api_floors.operator_call(keep_and_write)
    out[API_KEEP] = keep[0]
    out[API_KEEP_OP] = total
    out[API_KEEP_OP_CALL] = total - inner
    return out


def bench_scene(kind, owners, frames, key_step, repeat, insert_owners, insert_frames):
    def make():
        return Scene(kind, owners, frames, key_step)

    buffers = floor_buffers(make())
    contestants = {
        "bake": run_bake,
        "bake_jobs": run_bake_jobs,
        "mathutils": run_mathutils,
        "floor": lambda s: run_floor(s, buffers),
    }
    owner_frames = owners * (frames + 1)
    rows = {}
    for name, (seconds, runs) in rounds(make, contestants, repeat).items():
        rows[name] = {"seconds": seconds, "runs": runs, "owner_frames": owner_frames}
    insert_frames = min(insert_frames, frames + 1)

    def insert(s):
        run_keyframe_insert(s, insert_owners, insert_frames)

    contestants["keyframe_insert"] = insert
    seconds = timed(make, insert)
    rows["keyframe_insert"] = {
        "seconds": seconds,
        "runs": [seconds],
        "owner_frames": insert_owners * insert_frames,
        "note": f"the first {insert_owners} of the {owners} owners, the first {insert_frames} "
        "frames, one run",
    }
    for name, row in rows.items():
        row["per_owner_frame"] = row["seconds"] / row["owner_frames"]
        row["key_bytes"] = 8 * 4 * row["owner_frames"]
        row.update(memory(make, contestants[name]))
    bake = rows["bake"]["per_owner_frame"]
    for row in rows.values():
        row["ratio_to_bake"] = row["per_owner_frame"] / bake
    profile = profile_bake(make, max(1, min(repeat, 3)), buffers)
    print(f"{kind} {owners} x {frames + 1}: the bake per owner (us)", flush=True)
    for label, us in profile.items():
        print(f"  {label:52s} {us:9.1f}", flush=True)
    return {
        "kind": kind,
        "owners": owners,
        "frames": frames + 1,
        "key_step": key_step,
        "keys_written": 4 * owner_frames,
        "rows": rows,
        "profile": profile,
    }


def sweep(frame_counts, repeat, owners=50, key_step=50):
    """Total seconds of bake, mathutils and floor over the 50 objects for each frame count."""
    out = []
    for frames in frame_counts:

        def make(frames=frames):
            return Scene("objects", owners, frames, key_step)

        buffers = floor_buffers(make())
        contestants = {
            "bake": run_bake,
            "mathutils": run_mathutils,
            "floor": lambda s, b=buffers: run_floor(s, b),
        }
        row = {"frames": frames + 1, "owners": owners}
        for name, (seconds, _) in rounds(make, contestants, repeat).items():
            row[name] = seconds
        out.append(row)
        print(f"sweep {frames + 1} frames: " + json.dumps(row), flush=True)
    return out


# --- adaptive bake ----------------------------------------------------------------------------

TOLERANCE_DEG = 0.01


class DemoScene:
    """The keyed originals of tools/demo_scenes.py (no baked copies): the objects are baked in
    Object Mode, the tail's bones in Pose Mode."""

    def __init__(self):
        sys.path.insert(0, str(ROOT / "tools"))
        import demo_scenes

        orientkit_suite.fresh_file()
        package = orientkit_suite.addon_module()
        ok = orientkit_suite.addon_module("native").load()[0]
        scene = bpy.context.scene
        scene.frame_start, scene.frame_end = demo_scenes.FRAME_START, demo_scenes.FRAME_END
        coll = demo_scenes.collection("Demo")
        mesh = demo_scenes.aircraft_mesh()
        self.objects = [
            demo_scenes.build_aircraft(package, mesh, coll),
            demo_scenes.build_spinner(package, ok, mesh, coll),
        ]
        self.rig = demo_scenes.build_chain(package, ok, coll)
        self.owners = [*self.objects, *self.rig.pose.bones]
        self.demo = demo_scenes
        bpy.context.view_layer.update()

    def bake(self, **options):
        """The operator on the objects, then on the tail's bones; the last result."""
        self.demo.select_only(self.objects)
        result = bpy.ops.orientkit.bake_rotation(**options)
        if result == {"FINISHED"}:
            self.demo.select_only([self.rig])
            bpy.ops.object.mode_set(mode="POSE")
            self.demo.set_bone_selection(self.rig, True)
            result = bpy.ops.orientkit.bake_rotation(**options)
            bpy.ops.object.mode_set(mode="OBJECT")
        return result


def rotation_keys(owners):
    """Keys on the owners' rotation F-curves."""
    fc = orientkit_suite.addon_module("fcurves")
    return sum(
        len(curve.keyframe_points)
        for owner in owners
        for curve in fc.find_fcurves(fc.rotation_channels(owner))
        if curve is not None
    )


def _operator_bake(tolerance):
    def body(scene):
        # The operator's tolerance is an angle property (radians); `tolerance` is degrees.
        options = {"method": "SLERP", "step": 1, "tolerance": math.radians(tolerance)}
        if isinstance(scene, DemoScene):
            result = scene.bake(**options)
        else:
            result = bpy.ops.orientkit.bake_rotation(**options)
        if result != {"FINISHED"}:
            raise RuntimeError(f"bake_rotation(tolerance={tolerance}) returned {result}")

    return body


def _fit_error(make_scene, tolerance):
    """The largest error (degrees) the fit measured, through the add-on's job functions."""
    jobs = orientkit_suite.addon_module("jobs")
    options = jobs.BakeOptions(method="SLERP", step=1, tolerance=math.radians(tolerance))
    return options.plan(make_scene().owners).summary.measures["max_error_deg"]


def _key_by_key_handles(make_scene, body):
    """One more run of `body` on a fresh scene (not one of the row's rounds): its seconds, and of
    those the seconds keys._set_free_handles took where this Blender sets handle types key by
    key (3.4 ignores foreach_set on them; nothing is counted where it honours it), and the keys
    it set so."""
    keys = orientkit_suite.addon_module("keys")
    original = keys._set_free_handles
    out = {"seconds": 0.0, "handle_seconds": 0.0, "keys": 0}

    def counted(points):
        start = time.perf_counter()
        original(points)
        if keys._HANDLE_TYPE_DTYPE is False:
            out["handle_seconds"] += time.perf_counter() - start
            out["keys"] += len(points)

    keys._set_free_handles = counted
    try:
        out["seconds"] = timed(make_scene, body)
    finally:
        keys._set_free_handles = original
    return out


def bench_adaptive(repeat, quick=False):
    """Dense and adaptive bakes of the rig and the demo scene: seconds, keys, error."""
    rig_size = (6, 200) if quick else (60, 10000)
    makers = {
        "rig": lambda: Scene("armature", rig_size[0], rig_size[1], 10),
        "demo": DemoScene,
    }
    out = {}
    for name, make in makers.items():
        contestants = {"dense": _operator_bake(0.0), "adaptive": _operator_bake(TOLERANCE_DEG)}
        rows = {}
        for key, (seconds, runs) in rounds(make, contestants, repeat).items():
            scene = make()
            contestants[key](scene)
            rows[key] = {"seconds": seconds, "runs": runs, "keys": rotation_keys(scene.owners)}
        rows["adaptive"]["max_error_deg"] = _fit_error(make, TOLERANCE_DEG)
        rows["adaptive"]["handle_types_key_by_key"] = _key_by_key_handles(
            make, contestants["adaptive"]
        )
        rows["adaptive"]["tolerance_deg"] = TOLERANCE_DEG
        keyed = make()
        out[name] = {"owners": len(keyed.owners), "keys_keyed": rotation_keys(keyed.owners)}
        out[name]["rows"] = rows
        dense, adaptive = rows["dense"], rows["adaptive"]
        print(
            f"adaptive {name:5s} keys {dense['keys']} -> {adaptive['keys']} "
            f"({dense['keys'] / adaptive['keys']:.2f}x fewer), {dense['seconds']:.3f} s -> "
            f"{adaptive['seconds']:.3f} s ({dense['seconds'] / adaptive['seconds']:.2f}x), "
            f"max error {adaptive['max_error_deg']:.5f} deg",
            flush=True,
        )
    return out


def main(argv):
    args = parse_args(suite_run.script_args(argv))
    suite_run.check_isolated()
    extension_zip, legacy_zip = suite_run.zip_names(args.dist)
    zip_path = extension_zip if suite_run.has_extensions() else legacy_zip
    orientkit_suite.INSTALLED = suite_run.install(zip_path, args.dist)
    version = bpy.app.version_string
    load_start = os.getloadavg()
    print(f"orientkit bake benchmark: Blender {version}, {zip_path.name}", flush=True)
    print(f"load average at the start: {load_start}", flush=True)
    if args.profile:
        for name in args.scene or SIZES:
            kind, owners, frames, key_step = SIZES[name][:4]

            def make(kind=kind, owners=owners, frames=frames, key_step=key_step):
                return Scene(kind, owners, frames, key_step)

            buffers = floor_buffers(make())
            print(f"{name}: the bake per owner (us), median of {args.repeat}", flush=True)
            for label, us in profile_bake(make, args.repeat, buffers).items():
                print(f"  {label:52s} {us:9.1f}", flush=True)
        return 0
    if args.quick:
        scenes = {
            "objects": bench_scene("objects", 5, 100, 50, 1, 2, 50),
            "armature": bench_scene("armature", 6, 200, 100, 1, 2, 50),
        }
        frame_sweep = sweep([50, 100], 1, owners=5)
        adaptive = bench_adaptive(1, quick=True)
    else:
        chosen = args.scene or [*SIZES, "adaptive"]
        scenes = {}
        for name, (kind, *size) in SIZES.items():
            if name in chosen:
                scenes[name] = bench_scene(kind, *size[:3], args.repeat, *size[3:])
        frame_sweep = (
            [] if args.no_sweep or args.scene else sweep([250, 500, 1000, 2000, 4000], args.repeat)
        )
        adaptive = bench_adaptive(args.repeat) if "adaptive" in chosen else {}
    for name, scene in scenes.items():
        for peer, row in scene["rows"].items():
            print(
                f"{name:9s} {peer:16s} {row['per_owner_frame'] * 1e6:10.3f} us/owner-frame "
                f"x{row['ratio_to_bake']:8.2f}  python peak {row['python_peak'] / 1e6:8.2f} MB",
                flush=True,
            )
    load_end = os.getloadavg()
    print(f"load average at the end: {load_end}", flush=True)
    result = {
        "load_average": {"start": load_start, "end": load_end},
        "blender": bpy.app.version_string,
        "binary": bool(bpy.app.binary_path),
        "python": sys.version.split()[0],
        "install": orientkit_suite.INSTALLED.method,
        "scenes": scenes,
        "sweep": frame_sweep,
        "adaptive": adaptive,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
