"""orientkit's Live slerp keys benchmark: the latency of an edit of a managed owner's keys, and
the full refit of a file load, on issue 21's shot.

    blender -b --factory-startup --python-exit-code 1 --python bench/blender/live_bench.py -- \\
        --dist build/dist --out build/bench/live-blender.json
    <bpy venv>/bin/python bench/blender/live_bench.py --dist build/dist \\
        --out build/bench/live-bpy.json

`make bench-live` runs both (Debian's Blender 3.4 binary and the bpy 5.3 module), each installing
the add-on from its zip in build/dist like a user does (tests/blender/run.py's helpers, in an
isolated user directory under build/blender-user/).

The shot: one armature of 100 pose bones in quaternion mode over frames 0-500, BEZIER keys every
25 frames (21 keys a bone, random turns of 0.2 to 1.5 rad between keys), Live on for every bone;
beside it one object whose action is not managed. Rows (each the time of the one
`view_layer.update()` after the edit, which runs the handler and Blender's own evaluation,
its second pass included; the edit itself is not timed), repeated --repeat times on bones chosen
at random, median and 95th percentile of the wall time and of this process's CPU time (which
other jobs on a shared machine stretch much less):
  value      one key of one bone turned (its four channels' values set through RNA)
  moved      one key of one bone moved in time by 1 to 3 frames (co of its four channels)
  inserted   a key inserted on one bone (PoseBone.keyframe_insert between two keys)
  deleted    a key deleted on one bone (PoseBone.keyframe_delete)
  shift_all  every key of every bone moved by 3 frames (co and handles through foreach_set)
  unmanaged  a key value of the unmanaged object's action changed (an action update that
             touches no managed action)
  nothing    an update after an object moved (no action touched)
  load       the load_post handler on the saved shot whose keys were edited by a Blender
             without the add-on (every bone refitted), and on the fitted shot (nothing to write)
Each edit row has its floor ("floor" in its results): the same edits, as many, on the same
shot with Live's depsgraph handler out of the handlers, timed the same way (Blender's own
evaluation of the edit, against which the handler's cost is judged).
The value and shift_all rows have a breakdown besides (repeat / 4 more edits, at least 3): the
mean CPU time per update of the handler and of its parts (the owners found, the reads, the
diff, the fit, the writes, the Euler and axis-angle refit and its plan, the native calls), by
wrapping those functions of the add-on for these edits only, and Blender's own evaluation (the
update less the handler).
--profile N prints a cProfile (CPU time) of N more value and shift_all updates per shot;
--keys-out FILE writes the digest of every F-curve after each edit instead of the timings' rows
(two versions of the add-on write the same keys when their digests are the same).
Euler edits: the same edit rows (but load) on the shot with XYZ Euler bones (the random walk's
keys as continuous Euler angles), Live on for every bone: each edit refits the bone with Slerp
Keys' fit, writing GENERATED keys (the value edit adds 20 degrees to each angle of the key); the
edits choose the animator's keys, never GENERATED ones. --euler-repeat edits per row.
Euler keys: the same XYZ shot, Slerp Keys at 0.5 and 0.1 degrees: the GENERATED keys it adds per
bone (mean, fewest, most) and the time of the job (planning and writing, no operator).
"""

import argparse
import cProfile
import hashlib
import io
import json
import math
import os
import pstats
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(ROOT / "tests" / "blender"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
import orientkit_suite  # noqa: E402
import run as suite_run  # noqa: E402  (tests/blender/run.py: install helpers)
from mathutils import Euler, Quaternion  # noqa: E402

BONES = 100
LAST_FRAME = 500
KEY_STEP = 25
EDITS = ("value", "moved", "inserted", "deleted", "shift_all", "unmanaged", "nothing")


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="bench/blender/live_bench.py")
    parser.add_argument("--dist", type=lambda p: Path(p).resolve(), default=ROOT / "build/dist")
    parser.add_argument(
        "--addon-dir",
        type=lambda p: Path(p).resolve(),
        help="import the add-on package `orientkit` from this directory instead of installing "
        "a zip (a development run)",
    )
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--repeat", type=int, default=40)
    parser.add_argument("--euler-repeat", type=int, default=20)
    parser.add_argument("--bones", type=int, default=BONES)
    parser.add_argument(
        "--profile",
        type=int,
        default=0,
        help="after the timed rows, profile this many more value and shift_all edits (cProfile "
        "of CPU time around view_layer.update(), printed; not in the results)",
    )
    parser.add_argument(
        "--keys-out",
        type=Path,
        help="write the digest of every F-curve of the shot (co, handles, interpolation, handle "
        "and key types) after each edit to this JSON file, to compare the keys two versions "
        "of the add-on write",
    )
    return parser.parse_args(argv)


def random_walk(rng, n):
    """n unit quaternions [w, x, y, z], each turned 0.2 to 1.5 rad from the previous one."""
    q = [Quaternion(rng.standard_normal(4)).normalized()]
    for _ in range(n - 1):
        axis = rng.standard_normal(3)
        turn = Quaternion(axis / np.linalg.norm(axis), rng.uniform(0.2, 1.5))
        q.append((q[-1] @ turn).normalized())
    return np.array([tuple(k) for k in q])


def keyed_rig(bones, mode, seed):
    """In a fresh file, the shot's armature with BEZIER keys of the random walk on every bone,
    in `mode` (QUATERNION, or XYZ: the keys as continuous Euler angles); (rig, bones, rng)."""
    orientkit_suite.fresh_file()
    fc = orientkit_suite.addon_module("fcurves")
    keys = orientkit_suite.addon_module("keys")
    rng = np.random.default_rng(seed)
    frames = np.arange(0.0, LAST_FRAME + 0.5, KEY_STEP)
    names = [f"Bone{i:03d}" for i in range(bones)]
    rig = orientkit_suite.new_armature("Shot", names)
    owners = [rig.pose.bones[name] for name in names]
    for bone in owners:
        bone.rotation_mode = mode
        values = random_walk(rng, len(frames))
        if mode == "XYZ":
            angles, last = [], Euler()
            for q in values:
                last = Quaternion(q).to_euler("XYZ", last)
                angles.append(tuple(last))
            values = np.array(angles)
        keys.write_channels(fc.rotation_channels(bone), frames, values, "BEZIER")
    return rig, owners, rng


def build_shot(bones, seed=1, mode="QUATERNION"):
    """The shot in `mode`, Live on for every bone (its keys fitted); returns (rig, bones,
    other)."""
    rig, owners, rng = keyed_rig(bones, mode, seed)
    fc = orientkit_suite.addon_module("fcurves")
    keys = orientkit_suite.addon_module("keys")
    frames = np.arange(0.0, LAST_FRAME + 0.5, KEY_STEP)
    other = orientkit_suite.new_object("Unmanaged", "QUATERNION")
    keys.write_channels(
        fc.rotation_channels(other), frames, random_walk(rng, len(frames)), "BEZIER"
    )
    rig.select_set(True)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="POSE")
    for bone in owners:
        if "select" in bpy.types.PoseBone.bl_rna.properties:
            bone.select = True
        else:
            bone.bone.select = True
    result = bpy.ops.orientkit.slerp_live(enable=True)
    if result != {"FINISHED"}:
        raise RuntimeError(f"slerp_live returned {result}")
    bpy.context.view_layer.update()
    return rig, owners, other


def curves_of(owner):
    fc = orientkit_suite.addon_module("fcurves")
    return [c for c in fc.find_fcurves(fc.rotation_channels(owner)) if c is not None]


def animator_indices(curve):
    """The indices of the keys of `curve` that are not GENERATED (Live's own)."""
    kind = orientkit_suite.addon_module("slerp_keys").GENERATED_TYPE
    return [i for i, p in enumerate(curve.keyframe_points) if p.type != kind]


def rotation_prop(owner):
    return orientkit_suite.addon_module("fcurves").rotation_channels(owner).prop


def timed_update():
    """(wall seconds, CPU seconds of this process) of one view_layer.update()."""
    start, cpu = time.perf_counter(), time.process_time()
    bpy.context.view_layer.update()
    return time.perf_counter() - start, time.process_time() - cpu


class Edits:
    """The edits of the rows, each leaving the shot in a state the next one can edit again."""

    def __init__(self, owners, other, rng):
        self.owners, self.other, self.rng = owners, other, rng
        self.flip = 1.0

    def bone(self):
        return self.owners[int(self.rng.integers(len(self.owners)))]

    def key(self, curves):
        """A random animator key of the bone (not its first or last): its index per curve."""
        mine = [animator_indices(c) for c in curves]
        k = int(self.rng.integers(1, len(mine[0]) - 1))
        return [m[k] for m in mine]

    def value(self):
        bone = self.bone()
        curves = curves_of(bone)
        at = self.key(curves)
        if bone.rotation_mode != "QUATERNION":
            for curve, i in zip(curves, at, strict=True):
                curve.keyframe_points[i].co[1] += math.radians(20.0) * self.flip
            self.flip = -self.flip
            return
        i = at[0]
        q = Quaternion([c.keyframe_points[i].co[1] for c in curves])
        axis = self.rng.standard_normal(3)
        q = q @ Quaternion(axis / np.linalg.norm(axis), math.radians(20.0))
        for c, curve in enumerate(curves):
            curve.keyframe_points[i].co[1] = q[c]

    def moved(self):
        bone = self.bone()
        curves = curves_of(bone)
        at = self.key(curves)
        shift = float(self.rng.integers(1, 4)) * (1 if self.rng.random() < 0.5 else -1)
        for curve, i in zip(curves, at, strict=True):
            point = curve.keyframe_points[i]
            point.co[0] += shift
            point.handle_left[0] += shift
            point.handle_right[0] += shift

    def inserted(self):
        bone = self.bone()
        points = curves_of(bone)[0].keyframe_points
        frames = [p.co[0] for p in points]
        mine = [frames[i] for i in animator_indices(curves_of(bone)[0])]
        i = int(self.rng.integers(len(mine) - 1))
        frame = float(round((mine[i] + mine[i + 1]) / 2))
        while frame in frames:
            frame += 0.5
        bpy.context.scene.frame_set(int(frame))
        bone.keyframe_insert(rotation_prop(bone), frame=frame)

    def deleted(self):
        bone = self.bone()
        curve = curves_of(bone)[0]
        frames = [curve.keyframe_points[i].co[0] for i in animator_indices(curve)]
        if len(frames) <= 4:  # keep a few keys
            return self.inserted()
        frame = frames[int(self.rng.integers(1, len(frames) - 1))]
        bone.keyframe_delete(rotation_prop(bone), frame=frame)

    def shift_all(self):
        shift = 3.0 * self.flip
        self.flip = -self.flip
        for bone in self.owners:
            for curve in curves_of(bone):
                points = curve.keyframe_points
                n = len(points)
                for name in ("co", "handle_left", "handle_right"):
                    buffer = np.empty(2 * n, dtype=np.float32)
                    points.foreach_get(name, buffer)
                    buffer[0::2] += shift
                    points.foreach_set(name, buffer)
                curve.update()

    def unmanaged(self):
        curve = curves_of(self.other)[0]
        curve.keyframe_points[1].co[1] += 0.01 * self.flip
        self.flip = -self.flip

    def nothing(self):
        self.other.location.x += 0.01


class live_off:
    """Live's depsgraph handler out of the handlers for the block: an update runs Blender's own
    evaluation of the edit only (the floor of an edit row)."""

    def __enter__(self):
        self.handler = orientkit_suite.addon_module("live").on_depsgraph_update
        handlers = bpy.app.handlers.depsgraph_update_post
        self.position = list(handlers).index(self.handler)
        handlers.remove(self.handler)

    def __exit__(self, *_exc):
        bpy.app.handlers.depsgraph_update_post.insert(self.position, self.handler)


def keys_digest():
    """sha256 of every F-curve of every action: data path, index and, per key, co, handles,
    interpolation, handle types and key type."""
    digest = hashlib.sha256()
    for action in sorted(bpy.data.actions, key=lambda a: a.name_full):
        for curve in sorted(_action_fcurves(action), key=lambda c: (c.data_path, c.array_index)):
            points = curve.keyframe_points
            n = len(points)
            digest.update(f"{action.name_full}/{curve.data_path}/{curve.array_index}/{n}".encode())
            for name in ("co", "handle_left", "handle_right"):
                buffer = np.empty(2 * n, dtype=np.float32)
                points.foreach_get(name, buffer)
                digest.update(buffer.tobytes())
            for name in ("interpolation", "handle_left_type", "handle_right_type", "type"):
                digest.update("".join(getattr(p, name)[0] for p in points).encode())
    return digest.hexdigest()


def _action_fcurves(action):
    """Every F-curve of the action (of every layer, strip and channelbag of a slotted one)."""
    if hasattr(action, "fcurves") and not getattr(action, "layers", None):
        return list(action.fcurves)
    out = []
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                out.extend(bag.fcurves)
    return out


class Spans:
    """CPU seconds spent in named add-on functions (wrapped while the block runs), per part of
    the handler's work: the spans of a breakdown, measured in the bench only."""

    # (part, module, function): every function is looked up by its module at each call, so
    # wrapping the module's attribute times each call. Parts may nest (handler holds them all).
    PARTS = (
        ("handler", "live", "refit"),
        ("owners", "live_refit", "managed_sets"),
        ("owners", "live_refit", "_channel_tables"),
        ("reads", "live_refit", "read_state"),
        ("reads", "live_refit", "read_changed"),
        ("diff", "live_refit", "keys_of"),
        ("diff", "live_refit", "keys_of_many"),
        ("diff", "live_refit", "window_of"),
        ("diff", "live_refit", "windows_of"),
        ("diff", "live_refit", "_fast_skip_reason"),
        ("fit", "live_refit", "_fast_fit"),
        ("writes", "live_refit", "write_fast"),
        ("writes", "live_refit", "write_fast_many"),
        ("fitted", "live_refit", "refit_fitted"),
        ("fitted plan", "slerp_keys", "plan_slerp_keys"),
    )
    NATIVE = ("slerp_keys", "fit_keys", "bake_rotation")

    def __init__(self):
        self.seconds = {}

    def _wrap(self, part, function):
        seconds = self.seconds

        def timed(*args, **kwargs):
            start = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                seconds[part] = seconds.get(part, 0.0) + time.process_time() - start

        return timed

    def __enter__(self):
        self.saved = []
        targets = [
            (part, orientkit_suite.addon_module(module), name) for part, module, name in self.PARTS
        ]
        native = orientkit_suite.addon_module("native").load()[0]
        targets += [("native", native, name) for name in self.NATIVE]
        for part, module, name in targets:
            function = getattr(module, name, None)
            if function is None:  # another version of the add-on: a part it does not have
                continue
            self.saved.append((module, name, function))
            setattr(module, name, self._wrap(part, function))
        return self

    def __exit__(self, *_exc):
        for module, name, function in reversed(self.saved):
            setattr(module, name, function)


def bench_breakdown(edits, name, count):
    """Mean CPU ms per update of `count` more `name` edits: the whole update, the handler
    and its parts (Spans), and Blender's own evaluation (the update less the handler)."""
    total = 0.0
    with Spans() as spans:
        for _ in range(count):
            getattr(edits, name)()
            total += timed_update()[1]
            timed_update()
    out = {part: seconds / count * 1e3 for part, seconds in spans.seconds.items()}
    out["update"] = total / count * 1e3
    out["blender"] = out["update"] - out.get("handler", 0.0)
    return out


def bench_edits(owners, other, repeat, seed=3, label="live", digests=None, profile=0):
    """The edit rows, each with its floor: the same edits on the same shot with Live's handler
    out (Blender's own evaluation of the edit, what the handler's cost is judged against)."""
    rng = np.random.default_rng(seed)
    edits = Edits(owners, other, rng)
    live = orientkit_suite.addon_module("live")
    rows = {}
    for name in EDITS:
        times = []
        refits = 0
        for _ in range(repeat):
            getattr(edits, name)()
            before = live.STATS.refits
            times.append(timed_update())
            refits += live.STATS.refits - before
            # The scene settles: nothing more to write.
            timed_update()
            if digests is not None:
                digests.append(f"{label} {name} {keys_digest()}")
        rows[name] = summarize(times)
        rows[name]["refits_per_edit"] = refits / repeat
    for name in ("value", "shift_all"):
        rows[name]["breakdown"] = bench_breakdown(edits, name, max(3, repeat // 4))
        print(
            f"{label} {name} breakdown (CPU ms per update): "
            + ", ".join(f"{k} {v:.2f}" for k, v in rows[name]["breakdown"].items()),
            flush=True,
        )
    for name in ("value", "shift_all") if profile else ():
        profiler = cProfile.Profile(time.process_time)
        for _ in range(profile):
            getattr(edits, name)()
            profiler.enable()
            bpy.context.view_layer.update()
            profiler.disable()
            timed_update()
        text = io.StringIO()
        stats = pstats.Stats(profiler, stream=text)
        stats.sort_stats("cumulative").print_stats(40)
        stats.sort_stats("tottime").print_stats(25)
        print(f"{label} {name}: profile of {profile} updates\n{text.getvalue()}", flush=True)
    with live_off():
        for name in EDITS:
            times = []
            for _ in range(repeat):
                getattr(edits, name)()
                times.append(timed_update())
            rows[name]["floor"] = summarize(times)
    for name in EDITS:
        r, floor = rows[name], rows[name]["floor"]
        print(
            f"{label} {name:10s} median {r['median_ms']:7.2f} ms  p95 {r['p95_ms']:7.2f} ms  "
            f"(CPU {r['cpu_median_ms']:6.2f} / {r['cpu_p95_ms']:6.2f} ms)  "
            f"refits/edit {r['refits_per_edit']:.1f}  Live off: median {floor['median_ms']:6.2f} "
            f"p95 {floor['p95_ms']:6.2f} (CPU {floor['cpu_median_ms']:6.2f})",
            flush=True,
        )
    return rows


def summarize(times):
    """Median, 95th percentile and largest of (wall, CPU) second pairs, in ms."""
    ms = np.array(times, dtype=np.float64).reshape(len(times), 2) * 1e3
    wall, cpu = ms[:, 0], ms[:, 1]
    return {
        "median_ms": float(np.median(wall)),
        "p95_ms": float(np.percentile(wall, 95)),
        "max_ms": float(wall.max()),
        "cpu_median_ms": float(np.median(cpu)),
        "cpu_p95_ms": float(np.percentile(cpu, 95)),
        "runs": len(ms),
    }


def bench_load(repeat, bones):
    """The load_post handler's time on the saved shot: fitted (nothing to write), and with every
    bone's keys edited by a Blender without the add-on (every bone refitted)."""
    live = orientkit_suite.addon_module("live")
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        fitted = os.path.join(tmp, "fitted.blend")
        edited = os.path.join(tmp, "edited.blend")
        _rig, owners, _other = build_shot(bones)
        bpy.ops.wm.save_as_mainfile(filepath=fitted)
        # Edit every key value (a turn of each key) with the handler away: what a Blender
        # without the add-on leaves.
        live.unregister()
        try:
            rng = np.random.default_rng(5)
            for bone in owners:
                curves = curves_of(bone)
                n = len(curves[0].keyframe_points)
                for i in range(n):
                    q = Quaternion([c.keyframe_points[i].co[1] for c in curves])
                    axis = rng.standard_normal(3)
                    q = q @ Quaternion(axis / np.linalg.norm(axis), math.radians(10.0))
                    for c, curve in enumerate(curves):
                        curve.keyframe_points[i].co[1] = q[c]
            bpy.ops.wm.save_as_mainfile(filepath=edited)
        finally:
            live.register()
        handlers = bpy.app.handlers.load_post
        seconds = []

        @bpy.app.handlers.persistent
        def timed_on_load(*args):
            start, cpu = time.perf_counter(), time.process_time()
            live.on_load(*args)
            seconds.append((time.perf_counter() - start, time.process_time() - cpu))

        position = list(handlers).index(live.on_load)
        handlers[position] = timed_on_load
        try:
            for name, path in (("load_edited", edited), ("load_fitted", fitted)):
                seconds.clear()
                refits = []
                for _ in range(repeat):
                    before = live.STATS.refits
                    bpy.ops.wm.open_mainfile(filepath=path, load_ui=False)
                    refits.append(live.STATS.refits - before)
                out[name] = summarize(seconds)
                out[name]["refits"] = float(np.median(refits))
                print(
                    f"live {name:11s} median {out[name]['median_ms']:7.2f} ms  "
                    f"p95 {out[name]['p95_ms']:7.2f} ms  (CPU {out[name]['cpu_median_ms']:6.2f} / "
                    f"{out[name]['cpu_p95_ms']:6.2f} ms)  refits {out[name]['refits']:.0f}",
                    flush=True,
                )
        finally:
            handlers[list(handlers).index(timed_on_load)] = live.on_load
    return out


def bench_euler_keys(bones, seed=1):
    """GENERATED keys per XYZ Euler bone of the shot at 0.5 and 0.1 degrees."""

    jobs = orientkit_suite.addon_module("jobs")
    kind = orientkit_suite.addon_module("slerp_keys").GENERATED_TYPE
    frames = np.arange(0.0, LAST_FRAME + 0.5, KEY_STEP)
    out = {}
    for degrees in (0.5, 0.1):
        _rig, owners, _rng = keyed_rig(bones, "XYZ", seed)
        start = time.perf_counter()
        summary = jobs.SlerpKeysOptions(tolerance=math.radians(degrees)).plan(owners).write()
        seconds = time.perf_counter() - start
        added = [sum(p.type == kind for p in curves_of(bone)[0].keyframe_points) for bone in owners]
        out[str(degrees)] = {
            "generated_mean": float(np.mean(added)),
            "generated_min": int(min(added)),
            "generated_max": int(max(added)),
            "keys_per_bone": len(frames),
            "seconds": seconds,
            "max_error_deg": summary.measures.get("max_error_deg"),
        }
        print(
            f"euler keys at {degrees} deg: {np.mean(added):.1f} GENERATED keys per bone "
            f"({min(added)}-{max(added)}) beside {len(frames)} keys, {seconds:.2f} s",
            flush=True,
        )
    return out


def install(args):
    if args.addon_dir is not None:
        sys.path.insert(0, str(args.addon_dir))
        import addon_utils  # noqa: F401
        import orientkit

        orientkit.register()
        orientkit_suite.INSTALLED = orientkit_suite.Installed(
            "orientkit", args.addon_dir, args.addon_dir, "development"
        )
        return "development: " + str(args.addon_dir)
    suite_run.check_isolated()
    extension_zip, legacy_zip = suite_run.zip_names(args.dist)
    zip_path = extension_zip if suite_run.has_extensions() else legacy_zip
    orientkit_suite.INSTALLED = suite_run.install(zip_path, args.dist)
    return zip_path.name


def main(argv):
    args = parse_args(suite_run.script_args(argv))
    source = install(args)
    print(f"orientkit live benchmark: Blender {bpy.app.version_string}, {source}", flush=True)
    load_start = list(os.getloadavg())
    _rig, owners, other = build_shot(args.bones)
    digests = [] if args.keys_out else None
    edits = bench_edits(owners, other, args.repeat, digests=digests, profile=args.profile)
    if digests is None:
        load = bench_load(max(3, args.repeat // 8), args.bones)
    _rig, owners, other = build_shot(args.bones, mode="XYZ")
    euler_edits = bench_edits(
        owners, other, args.euler_repeat, label="live XYZ", digests=digests, profile=args.profile
    )
    if digests is not None:
        args.keys_out.parent.mkdir(parents=True, exist_ok=True)
        args.keys_out.write_text(json.dumps(digests, indent=0))
        print(f"wrote {args.keys_out}", flush=True)
        return 0
    euler = bench_euler_keys(args.bones)
    result = {
        "blender": bpy.app.version_string,
        "binary": bool(bpy.app.binary_path),
        "python": sys.version.split()[0],
        "install": orientkit_suite.INSTALLED.method,
        "shot": {"bones": args.bones, "frames": LAST_FRAME, "key_step": KEY_STEP},
        "load_average": load_start,
        "load_average_end": list(os.getloadavg()),
        "nproc": len(os.sched_getaffinity(0)),
        "edits": edits,
        "load": load,
        "euler_edits": euler_edits,
        "euler_keys": euler,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1))
    print(f"wrote {args.out}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
