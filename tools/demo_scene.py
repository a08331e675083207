"""orientkit's demo scene: build it, bake it, sample it, save it.

Runs inside Blender, in the Debian binary (3.4) or the PyPI `bpy` module (5.0):

    <bpy venv>/bin/python tools/demo_scene.py --addon-dir DIR [--out-dir build/demo]
    blender -b --factory-startup --python-exit-code 1 --python tools/demo_scene.py -- \
        --addon-dir DIR

DIR holds the add-on as a folder `orientkit/` with the native module inside (an unpacked
legacy zip, or a staging copy of addon/ plus build/python/orientkit_native/). Nothing is
installed: the folder goes on sys.path and `orientkit.register()` is called.

The scene (every object uses one mesh, a small aircraft whose nose is its local +Y axis, wings
along local X, tail fin up local +Z):

- "Aircraft": the textbook's §2.2.1 example in XYZ Euler, fixed x-y-z angles (0, 90, 0) at
  frame 1 and (90, 45, 90) degrees at frame 25, a 45° turn about the global x axis. The true
  halfway orientation is (90, 67.5, 90) (the textbook's (90, 22.5, 90) is an erratum, see
  DESIGN.md); Blender's per-channel Euler curves give (45, 67.5, 45).
- "Spinner": quaternion keys in opposite hemispheres, the identity at frame 1 and a 160° turn
  about +Z stored with negative w at frame 25 (dot product with the first key < 0). Blender
  interpolates the four channels on their own, through non-unit quaternions, and turns 200° the
  long way round; slerp turns 160°.
- "Tail": an armature chain of four bones with quaternion keys at frames 1, 9, 17 and 25 (the
  only keys with interior key frames, where squad and slerp differ).
- "Drifted.<n>": matrices accumulated from n float32 increments of 1e-4 rad, assigned to
  matrix_basis, then repaired with orientkit.orthonormalize.

Every key is LINEAR, so Blender's "original" motion shows the per-channel interpolation alone,
not Bezier easing on top of it. Each animated object is duplicated once per bake method
("Aircraft.SLERP", ...; "Aircraft.ORIGINAL" keeps the keyed action) and baked with
bpy.ops.orientkit.bake_rotation (keep_original=True, so the keyed action survives with a fake
user). The scene is saved to <out-dir>/orientkit_demo.blend; the orientations Blender evaluates
at every frame and sub-frame go to <out-dir>/paths.json (read by tools/demo_plot.py), and a
summary table is printed. All orientation mathematics is orientkit_native's.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix

ROOT = Path(__file__).resolve().parent.parent
METHODS = ("SLERP", "SQUAD", "NLERP", "EULER", "AXIS_ANGLE", "EXPMAP")
VARIANTS = ("ORIGINAL", *METHODS)
CHAIN_VARIANTS = ("ORIGINAL", "SLERP", "SQUAD")
FRAME_START, FRAME_END = 1, 25
NOSE = (0.0, 1.0, 0.0)  # the aircraft's nose: local +Y
WING = (1.0, 0.0, 0.0)  # its right wing: local +X
AIRCRAFT_KEYS = ((1, (0.0, 90.0, 0.0)), (25, (90.0, 45.0, 90.0)))  # fixed x-y-z degrees
SPINNER_TURN = 160.0  # degrees about +Z, second key stored as -q
CHAIN_FRAMES = (1, 9, 17, 25)
CHAIN_ANGLES = ((0, 0, 0), (50, 0, 35), (-40, 25, -30), (25, -15, 70))  # fixed x-y-z degrees
CHAIN_BONES = ("Root", "Mid", "Upper", "Tip")
DRIFT_STEPS = (10_000, 100_000, 1_000_000)
DRIFT_AXES = ((1.0, 2.0, 3.0), (-2.0, 1.0, 0.5), (0.3, -1.0, 2.0))
DRIFT_INCREMENT = 1e-4  # radians
SPACING = 5.0


def script_args(argv):
    """Arguments after `--` in the Blender binary, after argv[0] in the bpy module."""
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    return [] if bpy.app.binary_path else argv[1:]


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="tools/demo_scene.py", description=__doc__.split("\n")[0])
    parser.add_argument(
        "--addon-dir", type=Path, required=True, help="folder holding the orientkit/ package"
    )
    parser.add_argument("--out-dir", type=Path, default=ROOT / "build" / "demo")
    parser.add_argument("--subframes", type=int, default=4, help="samples per frame")
    return parser.parse_args(argv)


def load_addon(addon_dir):
    """Import and register the add-on from addon_dir/orientkit; return (package, native)."""
    package_dir = (addon_dir / "orientkit").resolve()
    if not (package_dir / "__init__.py").is_file():
        raise SystemExit(f"demo_scene: no orientkit/__init__.py in {addon_dir}")
    sys.path.insert(0, str(package_dir.parent))
    import orientkit

    if Path(orientkit.__file__).resolve().parent != package_dir:
        raise SystemExit(
            f"demo_scene: imported orientkit from {orientkit.__file__}, not {addon_dir}"
        )
    orientkit.register()
    ok, error = orientkit.native.load()
    if ok is None:
        raise SystemExit(error)
    return orientkit, ok


# --- scene building ---------------------------------------------------------------------------


def box(center, size):
    """Vertices and quad faces of an axis-aligned box."""
    (cx, cy, cz), (sx, sy, sz) = center, (s / 2 for s in size)
    verts = [
        (cx + x * sx, cy + y * sy, cz + z * sz) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)
    ]
    faces = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return verts, faces


def aircraft_mesh():
    """A small aircraft: fuselage along +Y with the nose at +Y, wings along X, fin up +Z."""
    parts = [
        box((0, 0, 0), (0.3, 2.4, 0.3)),  # fuselage
        box((0, 0.2, 0), (3.0, 0.6, 0.06)),  # wings
        box((0, -1.0, 0), (1.2, 0.35, 0.05)),  # tailplane
        box((0, -1.0, 0.35), (0.05, 0.4, 0.6)),  # fin
    ]
    nose = [(-0.15, 1.2, -0.15), (0.15, 1.2, -0.15), (0.15, 1.2, 0.15), (-0.15, 1.2, 0.15)]
    parts.append((nose + [(0, 1.8, 0)], [(0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]))
    verts, faces = [], []
    for part_verts, part_faces in parts:
        faces += [tuple(i + len(verts) for i in face) for face in part_faces]
        verts += part_verts
    mesh = bpy.data.meshes.new("AircraftMesh")
    mesh.from_pydata(verts, [], faces)
    mesh.update()
    return mesh


def collection(name):
    coll = bpy.data.collections.new(name)
    bpy.context.scene.collection.children.link(coll)
    return coll


def label(coll, text, location):
    """A text object standing upright (readable in the front view) above an object."""
    curve = bpy.data.curves.new(f"Label {text}", type="FONT")
    curve.body = text
    curve.size = 0.45
    curve.align_x = "CENTER"
    obj = bpy.data.objects.new(f"Label {text}", curve)
    obj.location = location
    obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
    coll.objects.link(obj)


def set_linear(orientkit, owner):
    """Make every key of the owner's rotation channels LINEAR."""
    fc = orientkit.fcurves
    for curve in fc.find_fcurves(fc.rotation_channels(owner)):
        if curve is not None:
            for point in curve.keyframe_points:
                point.interpolation = "LINEAR"
            curve.update()


def build_aircraft(orientkit, mesh, coll):
    obj = bpy.data.objects.new("Aircraft.ORIGINAL", mesh)
    coll.objects.link(obj)
    obj.rotation_mode = "XYZ"
    for frame, angles in AIRCRAFT_KEYS:
        obj.rotation_euler = [math.radians(a) for a in angles]
        obj.keyframe_insert("rotation_euler", frame=frame)
    set_linear(orientkit, obj)
    obj.animation_data.action.name = "Aircraft keys"
    return obj


def key_quats_of(ok, keys):
    """Quaternions of (frame, fixed x-y-z degrees) keys."""
    return ok.quat_from_angles(np.radians([angles for _, angles in keys]), "xyz", "fixed")


def spinner_keys(ok):
    """The identity and -q, q a SPINNER_TURN° turn about +Z (w < 0 after the negation)."""
    q = ok.quat_from_axis_angle([0.0, 0.0, 1.0], math.radians(SPINNER_TURN))
    return np.array([[1.0, 0.0, 0.0, 0.0], -q])


def build_spinner(orientkit, ok, mesh, coll):
    obj = bpy.data.objects.new("Spinner.ORIGINAL", mesh)
    coll.objects.link(obj)
    obj.rotation_mode = "QUATERNION"
    for frame, q in zip((FRAME_START, FRAME_END), spinner_keys(ok), strict=True):
        obj.rotation_quaternion = q.tolist()
        obj.keyframe_insert("rotation_quaternion", frame=frame)
    set_linear(orientkit, obj)
    obj.animation_data.action.name = "Spinner keys"
    return obj


def set_bone_selection(arm_obj, selected):
    """Select or deselect every bone: PoseBone.select on 5.0, Bone.select before."""
    for pose_bone in arm_obj.pose.bones:
        if "select" in pose_bone.bl_rna.properties:
            pose_bone.select = selected
        else:
            pose_bone.bone.select = selected


def build_chain(orientkit, ok, coll):
    armature = bpy.data.armatures.new("TailRig")
    obj = bpy.data.objects.new("Tail.ORIGINAL", armature)
    coll.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for i, name in enumerate(CHAIN_BONES):
        bone = armature.edit_bones.new(name)
        bone.head = (0.0, 0.0, 0.8 * i)
        bone.tail = (0.0, 0.0, 0.8 * (i + 1))
        if parent is not None:
            bone.parent = parent
            bone.use_connect = True
        parent = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    for i, pose_bone in enumerate(obj.pose.bones):
        pose_bone.rotation_mode = "QUATERNION"
        scale = 1.0 - 0.15 * i
        angles = np.radians(np.array(CHAIN_ANGLES) * scale)
        for frame, q in zip(CHAIN_FRAMES, ok.quat_from_angles(angles, "xyz", "fixed"), strict=True):
            pose_bone.rotation_quaternion = q.tolist()
            pose_bone.keyframe_insert("rotation_quaternion", frame=frame)
        set_linear(orientkit, pose_bone)
    obj.animation_data.action.name = "Tail keys"
    return obj


def duplicate(obj, variant, coll, index, row):
    """A copy of obj (sharing its mesh/armature and, until baked, its action) named
    '<base>.<variant>', placed in the row of its kind."""
    copy = obj if variant == "ORIGINAL" else obj.copy()
    base = obj.name.split(".")[0]
    copy.name = f"{base}.{variant}"
    if copy is not obj:
        coll.objects.link(copy)
    copy.location = (SPACING * index, row, 0.0)
    label(coll, variant, (SPACING * index, row, 2.6))
    return copy


def select_only(objects):
    view_layer = bpy.context.view_layer
    for other in view_layer.objects:
        other.select_set(False)
    for obj in objects:
        obj.select_set(True)
    view_layer.objects.active = objects[0]


def bake(obj, method, pose=False):
    """Bake one object (or all bones of an armature in Pose Mode) with the add-on's operator;
    rename the baked action '<object>'. Returns the operator's result."""
    select_only([obj])
    if pose:
        bpy.ops.object.mode_set(mode="POSE")
        set_bone_selection(obj, True)
    try:
        result = bpy.ops.orientkit.bake_rotation(method=method)
    finally:
        if pose:
            bpy.ops.object.mode_set(mode="OBJECT")
    if "FINISHED" not in result:
        raise SystemExit(f"demo_scene: bake_rotation(method={method!r}) on {obj.name}: {result}")
    anim_data = obj.animation_data
    anim_data.action.name = obj.name
    slot = getattr(anim_data, "action_slot", None)  # Blender 4.4+: the copied slot's name
    if slot is not None:
        slot.name_display = obj.name
    return result


def rotation_keys(orientkit, owners):
    """(keys on the owners' rotation F-curves, distinct key frames)."""
    fc = orientkit.fcurves
    total, frames = 0, set()
    for owner in owners:
        for curve in fc.find_fcurves(fc.rotation_channels(owner)):
            if curve is not None:
                keys = fc.read_keys(curve)
                total += len(keys.frames)
                frames.update(keys.frames.tolist())
    return total, len(frames)


# --- drifted matrices -------------------------------------------------------------------------


def drifted_matrices(ok):
    """float32 matrices after DRIFT_STEPS[i] increments about DRIFT_AXES[i], and the exact
    rotations they approximate."""
    axes = np.array(DRIFT_AXES) / np.linalg.norm(DRIFT_AXES, axis=1, keepdims=True)
    inc = ok.matrix_from_quat(ok.quat_from_axis_angle(axes, DRIFT_INCREMENT)).astype(np.float32)
    m = np.broadcast_to(np.eye(3, dtype=np.float32), (len(axes), 3, 3)).copy()
    out = np.empty((len(axes), 3, 3))
    done = 0
    for i, steps in sorted(enumerate(DRIFT_STEPS), key=lambda item: item[1]):
        for _ in range(steps - done):
            m = inc @ m
        done = steps
        out[i] = m[i]
    angles = np.array(DRIFT_STEPS) * DRIFT_INCREMENT
    exact = ok.matrix_from_quat(ok.quat_from_axis_angle(axes, angles))
    return out, exact


def ortho_error(m):
    """Largest entry of |MᵀM − I| (scale drift counts: columns should have length 1)."""
    return float(np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max())


def unit_columns(m):
    return m / np.linalg.norm(m, axis=-2, keepdims=True)


def turn_deg(ok, m_from, m_to):
    """Rotation angle in degrees between two rotation matrices."""
    q0, q1 = ok.quat_from_matrix(m_from), ok.quat_from_matrix(m_to)
    return float(np.degrees(ok.axis_angle_from_quat(ok.quat_multiply(q1, ok.quat_inverse(q0)))[1]))


def build_drifted(ok, mesh, coll, row):
    raw, exact = drifted_matrices(ok)
    objects = []
    for i, (steps, matrix) in enumerate(zip(DRIFT_STEPS, raw, strict=True)):
        obj = bpy.data.objects.new(f"Drifted.{steps}", mesh)
        coll.objects.link(obj)
        basis = np.eye(4)
        basis[:3, :3] = matrix
        basis[:3, 3] = (SPACING * i, row, 0.0)
        # Blender keeps loc/rot/scale only: the column lengths become the scale, a rotation is
        # read off the non-orthogonal columns, and the shear is gone.
        obj.matrix_basis = Matrix(basis.tolist())  # mathutils.Matrix takes rows
        obj["orientkit_drifted_matrix"] = matrix.ravel().tolist()  # row-major, as accumulated
        label(coll, f"{steps:,} steps", (SPACING * i, row, 2.6))
        objects.append(obj)
    return objects, raw, exact


def basis3(obj):
    """The 3x3 part of obj.matrix_basis as numpy (rows, columns)."""
    return np.array(obj.matrix_basis, dtype=np.float64)[:3, :3]


def repair_drifted(ok, objects, raw, exact):
    """Run orientkit.orthonormalize on the drifted objects; return one row of measures each."""
    before = [basis3(obj) for obj in objects]
    scale_before = [np.array(obj.scale) for obj in objects]
    select_only(objects)
    # The raw matrices stay as recorded (custom_matrices=False): the table compares with them.
    result = bpy.ops.orientkit.orthonormalize(
        method="NEAREST", keep_scale=False, custom_matrices=False
    )
    if "FINISHED" not in result:
        raise SystemExit(f"demo_scene: orthonormalize: {result}")
    rows = []
    for i, obj in enumerate(objects):
        after = basis3(obj)
        nearest = ok.orthonormalize(raw[i], "nearest")
        rows.append(
            {
                "object": obj.name,
                "increments": DRIFT_STEPS[i],
                "raw_error": ortho_error(raw[i]),
                "basis_error_before": ortho_error(before[i]),
                "unit_error_before": ortho_error(unit_columns(before[i])),
                "scale_drift_before": float(np.abs(scale_before[i] - 1).max()),
                "basis_error_after": ortho_error(after),
                "scale_drift_after": float(np.abs(np.array(obj.scale) - 1).max()),
                "blender_vs_nearest_deg": turn_deg(ok, nearest, unit_columns(before[i])),
                "repair_moved_deg": turn_deg(ok, unit_columns(before[i]), after),
                "nearest_vs_exact_deg": turn_deg(ok, exact[i], nearest),
            }
        )
    return rows


# --- sampling ---------------------------------------------------------------------------------


def sample(scene, getters, times):
    """3x3 orientations that Blender evaluates at `times` (frames with sub-frames)."""
    out = {key: np.empty((len(times), 3, 3)) for key in getters}
    for i, t in enumerate(times):
        frame = int(math.floor(t))
        scene.frame_set(frame, subframe=float(t - frame))
        for key, get in getters.items():
            out[key][i] = get()
    return out


def world3(obj):
    return lambda: unit_columns(np.array(obj.matrix_world, dtype=np.float64)[:3, :3])


def bone3(obj, name):
    return lambda: unit_columns(np.array(obj.pose.bones[name].matrix, dtype=np.float64)[:3, :3])


def measures(ok, times, matrices, subframes, key_frames=None, key_quats=None):
    """Quaternions, nose directions, angular speed in degrees per frame (between consecutive
    samples, at their midpoints; and from frame to frame), total turn and, with keys, the
    largest angle off the keys' slerp path."""
    q = ok.quat_make_continuous(ok.quat_from_matrix(matrices))
    step_deg = np.degrees(
        ok.axis_angle_from_quat(ok.quat_multiply(q[1:], ok.quat_inverse(q[:-1])))[1]
    )
    speed = step_deg / np.diff(times)
    whole = q[::subframes]  # the samples on whole frames
    frame_speed = np.degrees(
        ok.axis_angle_from_quat(ok.quat_multiply(whole[1:], ok.quat_inverse(whole[:-1])))[1]
    )
    result = {
        "quat": q,
        "nose": ok.quat_rotate(q, np.array(NOSE)),
        "wing": ok.quat_rotate(q, np.array(WING)),
        "speed_times": (times[1:] + times[:-1]) / 2,
        "speed": speed,
        "total_turn_deg": float(step_deg.sum()),
        "min_speed": float(speed.min()),
        "max_speed": float(speed.max()),
        "min_frame_speed": float(frame_speed.min()),
        "max_frame_speed": float(frame_speed.max()),
    }
    if key_frames is not None:
        ref = ok.interpolate(key_frames, key_quats, times, "slerp")
        off = ok.axis_angle_from_quat(ok.quat_multiply(q, ok.quat_inverse(ref)))[1]
        result["off_slerp_deg"] = float(np.degrees(off).max())
    return result


def velocity_changes(ok, times, q, subframes):
    """Whole frames f (all but the first and last) and the change of the angular velocity
    vector (degrees per frame) from frame f-1..f to frame f..f+1. A curve that is smooth (C1)
    through its keys changes no more at a key than between keys."""
    whole = q[::subframes]
    step = ok.quat_multiply(whole[1:], ok.quat_inverse(whole[:-1]))
    velocity = np.degrees(ok.expmap_from_quat(step))
    return times[::subframes][1:-1], np.linalg.norm(np.diff(velocity, axis=0), axis=1)


def rounded(value, digits=7):
    if isinstance(value, np.ndarray):
        return np.round(value, digits).tolist()
    if isinstance(value, float):
        return round(value, digits)
    if isinstance(value, dict):
        return {k: rounded(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [rounded(v, digits) for v in value]
    return value


# --- report -----------------------------------------------------------------------------------


def fmt_angles(a):
    return "(" + ", ".join(f"{x:6.2f}" for x in a) + ")"


def print_summary(ok, data, drift_rows, seconds):
    print()
    print(
        f"orientkit demo, Blender {data['blender']}: every key LINEAR; speed = angle of "
        "q(i+1) q(i)^-1 per frame, frame to frame and between samples "
        f"1/{data['subframes']} frame apart"
    )
    header = (
        f"{'object':<10}{'method':<12}{'keys':>5}{'frames':>7}{'turn°':>8}"
        f"{'frame °/fr min':>16}{'max':>7}{'sub-frame min':>15}{'max':>7}{'off slerp°':>11}"
        "  halfway, fixed xyz°"
    )
    rule = "-" * (len(header) + 8)
    print(header)
    print(rule)
    for kind, entry in data["objects"].items():
        for variant, m in entry["methods"].items():
            off = f"{m['off_slerp_deg']:11.2f}" if "off_slerp_deg" in m else f"{'—':>11}"
            half = fmt_angles(m["halfway_fixed_xyz_deg"]) if kind == "aircraft" else ""
            print(
                f"{entry['label']:<10}{variant:<12}{m['keys']:>5}{m['key_frames']:>7}"
                f"{m['total_turn_deg']:>8.2f}{m['min_frame_speed']:>16.3f}"
                f"{m['max_frame_speed']:>7.3f}{m['min_speed']:>15.3f}{m['max_speed']:>7.3f}"
                f"{off}  {half}"
            )
        print(rule)

    def turn(q_from, q_to):
        rel = ok.quat_multiply(q_to, ok.quat_inverse(q_from))
        return float(np.degrees(ok.axis_angle_from_quat(rel)[1]))

    aircraft = data["objects"]["aircraft"]
    keys = key_quats_of(ok, AIRCRAFT_KEYS)
    slerp = aircraft["methods"]["SLERP"]
    half = ok.quat_from_angles(np.radians(slerp["halfway_fixed_xyz_deg"]))
    wrong = ok.quat_from_angles(np.radians([90.0, 22.5, 90.0]))
    print(
        f"Aircraft: the keys are {turn(keys[0], keys[1]):.2f}° apart; the slerp halfway "
        f"{fmt_angles(slerp['halfway_fixed_xyz_deg'])} is {turn(keys[0], half):.2f}° from key 0; "
        f"the textbook's (90, 22.5, 90) is {turn(keys[0], wrong):.2f}° from key 0 (erratum)."
    )
    first = np.asarray(slerp["speed_times"]) < FRAME_START + 1
    later = np.asarray(slerp["speed"])[~first]
    middle = np.degrees(ok.angles_from_quat(keys[0]))[1]
    why = (
        f"key 0 has Y = {middle:.1f}°, gimbal lock, and " if abs(abs(middle) - 90.0) < 1e-6 else ""
    )
    print(
        f"  Baked SLERP between frames {FRAME_START} and {FRAME_START + 1}: up to "
        f"{np.asarray(slerp['speed'])[first].max():.3f}°/fr ({why}Blender interpolates the "
        "baked Euler keys channel by channel between frames); from frame "
        f"{FRAME_START + 1} on {later.min():.3f}-{later.max():.3f}°/fr."
    )
    spin = data["objects"]["spinner"]
    way = " the long way" if spin["methods"]["ORIGINAL"]["total_turn_deg"] > 180.0 else ""
    print(
        f"Spinner: key dot product q0·q1 = {spin['key_dot']:.3f}; Blender's channel values "
        f"shrink to |q| = {spin['min_channel_norm']:.3f} at frame {spin['min_norm_frame']:g} and "
        f"it turns {spin['methods']['ORIGINAL']['total_turn_deg']:.1f}°{way} "
        f"(slerp: {spin['methods']['SLERP']['total_turn_deg']:.1f}°)."
    )
    tail = data["objects"]["tail"]["methods"]
    print(
        "Tail (tip bone in armature space): largest change of the angular velocity from one frame "
        "to the next, across an interior key / elsewhere: "
        + ", ".join(
            f"{v} {tail[v]['velocity_jump_at_keys']:.1f} / {tail[v]['velocity_jump_elsewhere']:.1f}"
            for v in CHAIN_VARIANTS
        )
        + " °/fr"
    )

    print()
    print(
        "Drifted objects: float32 matrices assigned to matrix_basis, then "
        "orientkit.orthonormalize(method='NEAREST', keep_scale=False)"
    )
    header = (
        f"{'object':<16}{'raw |MᵀM−I|':>13}{'before':>11}{'|s−1|':>10}{'op. measure':>13}"
        f"{'after':>11}{'|s−1|':>10}{'Blender rot vs nearest°':>25}{'nearest vs exact°':>19}"
    )
    print(header)
    print("-" * len(header))
    for r in drift_rows:
        print(
            f"{r['object']:<16}{r['raw_error']:>13.2e}{r['basis_error_before']:>11.2e}"
            f"{r['scale_drift_before']:>10.2e}{r['unit_error_before']:>13.2e}"
            f"{r['basis_error_after']:>11.2e}{r['scale_drift_after']:>10.2e}"
            f"{r['blender_vs_nearest_deg']:>25.4f}{r['nearest_vs_exact_deg']:>19.4f}"
        )
    print(
        "raw: the accumulated matrix; before/after: |MᵀM−I| of matrix_basis and the largest "
        "|scale − 1|; op. measure: the operator's own\nerror_before (columns normalized first). "
        "Blender keeps loc/rot/scale only: assigning the drifted matrix dropped its shear, kept "
        "its\ncolumn lengths as scale and read a rotation off the skewed columns. The operator "
        "resets that scale; the raw matrix is kept\nas the custom property "
        "'orientkit_drifted_matrix'."
    )
    print(f"\n{data['blend']} and {data['json']} written in {seconds:.1f} s")


# --- main -------------------------------------------------------------------------------------


def main(argv):
    started = time.perf_counter()
    args = parse_args(script_args(argv))
    if args.subframes < 1:
        raise SystemExit("demo_scene: --subframes must be at least 1")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    orientkit, ok = load_addon(args.addon_dir)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAME_START, FRAME_END

    mesh = aircraft_mesh()
    rows = {"aircraft": 0.0, "spinner": -SPACING, "tail": -2 * SPACING, "drifted": -3 * SPACING}
    colls = {
        "aircraft": collection("Aircraft (textbook 2.2.1)"),
        "spinner": collection("Spinner (opposite hemispheres)"),
        "tail": collection("Tail (pose bones)"),
        "drifted": collection("Drifted matrices"),
    }
    originals = {
        "aircraft": build_aircraft(orientkit, mesh, colls["aircraft"]),
        "spinner": build_spinner(orientkit, ok, mesh, colls["spinner"]),
        "tail": build_chain(orientkit, ok, colls["tail"]),
    }
    objects = {}
    for kind, obj in originals.items():
        variants = CHAIN_VARIANTS if kind == "tail" else VARIANTS
        copies = {}
        for i, variant in enumerate(variants):
            copies[variant] = duplicate(obj, variant, colls[kind], i, rows[kind])
        for variant in variants[1:]:
            bake(copies[variant], variant, pose=kind == "tail")
        objects[kind] = copies

    drifted, raw, exact = build_drifted(ok, mesh, colls["drifted"], rows["drifted"])
    drift_rows = repair_drifted(ok, drifted, raw, exact)

    # Sample everything Blender evaluates, frame by frame and between frames.
    times = FRAME_START + np.arange((FRAME_END - FRAME_START) * args.subframes + 1) / args.subframes
    getters = {}
    for kind in ("aircraft", "spinner"):
        for variant, obj in objects[kind].items():
            getters[kind, variant] = world3(obj)
    for variant, obj in objects["tail"].items():
        getters["tail", variant] = bone3(obj, CHAIN_BONES[-1])
    samples = sample(scene, getters, times)

    on_key = np.isin(times, [FRAME_START, FRAME_END])
    halfway = int(np.argmin(np.abs(times - (FRAME_START + FRAME_END) / 2)))
    labels = {"aircraft": "Aircraft", "spinner": "Spinner", "tail": "Tail tip"}
    air_keys = key_quats_of(ok, AIRCRAFT_KEYS)
    axis, angle = ok.axis_angle_from_quat(
        ok.quat_multiply(air_keys[1], ok.quat_inverse(air_keys[0]))
    )
    key_text = " -> ".join(
        "(" + ", ".join(f"{a:g}" for a in angles) + ")" for _, angles in AIRCRAFT_KEYS
    )
    titles = {
        "aircraft": f"Aircraft: XYZ Euler keys {key_text} deg, a {np.degrees(angle):.1f}° turn "
        "about (" + ", ".join(f"{c:.2f}" for c in axis + 0.0) + ")",
        "spinner": f"Spinner: quaternion keys 1 -> -(q of {SPINNER_TURN:g}° about +Z)",
        "tail": f"Tail: tip bone of a {len(CHAIN_BONES)}-bone chain, quaternion keys at frames "
        + ", ".join(str(f) for f in CHAIN_FRAMES),
    }
    data = {
        "blender": bpy.app.version_string,
        "subframes": args.subframes,
        "frame_start": FRAME_START,
        "frame_end": FRAME_END,
        "nose_axis": list(NOSE),
        "nose_axis_name": "+Y",
        "wing_axis": list(WING),
        "wing_axis_name": "+X",
        "times": times,
        "objects": {},
    }
    for kind in ("aircraft", "spinner", "tail"):
        entry = {"label": labels[kind], "title": titles[kind], "methods": {}}
        original = samples[kind, "ORIGINAL"]
        if kind == "tail":
            key_frames = np.array(CHAIN_FRAMES, dtype=float)
        else:
            key_frames = times[on_key]
            key_quats = ok.quat_from_matrix(original[on_key])
        entry["key_frames"] = key_frames
        for variant, obj in objects[kind].items():
            owners = list(obj.pose.bones) if kind == "tail" else [obj]
            keys, frames = rotation_keys(orientkit, owners)
            if kind == "tail":
                m = measures(ok, times, samples[kind, variant], args.subframes)
                at, change = velocity_changes(ok, times, m["quat"], args.subframes)
                at_key = np.isin(at, key_frames[1:-1])
                m.update(
                    velocity_change_frames=at,
                    velocity_change=change,
                    velocity_jump_at_keys=float(change[at_key].max()),
                    velocity_jump_elsewhere=float(change[~at_key].max()),
                )
            else:
                m = measures(
                    ok, times, samples[kind, variant], args.subframes, key_frames, key_quats
                )
            m["halfway_fixed_xyz_deg"] = np.degrees(ok.angles_from_quat(m["quat"][halfway]))
            m.update(
                object=obj.name, action=obj.animation_data.action.name, keys=keys, key_frames=frames
            )
            entry["methods"][variant] = m
        data["objects"][kind] = entry

    # The spinner's raw channel values (Blender normalizes them before building the matrix).
    fc = orientkit.fcurves
    spinner = objects["spinner"]["ORIGINAL"]
    channels = fc.evaluate_channels(fc.rotation_channels(spinner), times)
    norms = np.linalg.norm(channels, axis=1)
    keys_q = spinner_keys(ok)
    data["objects"]["spinner"].update(
        key_dot=float(keys_q[0] @ keys_q[1]),
        channel_norm=norms,
        min_channel_norm=float(norms.min()),
        min_norm_frame=float(times[np.argmin(norms)]),
    )
    data["objects"]["aircraft"].update(
        halfway_frame=float(times[halfway]),
        key0_fixed_xyz_deg=np.degrees(ok.angles_from_quat(key_quats_of(ok, AIRCRAFT_KEYS)[0])),
    )
    data["drifted"] = drift_rows

    args.out_dir.mkdir(parents=True, exist_ok=True)
    blend = (args.out_dir / "orientkit_demo.blend").resolve()
    path_json = (args.out_dir / "paths.json").resolve()
    data["blend"], data["json"] = str(blend), str(path_json)
    scene.frame_set((FRAME_START + FRAME_END) // 2)
    blend.unlink(missing_ok=True)  # no orientkit_demo.blend1 backup beside it
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), check_existing=False, compress=True)
    path_json.write_text(json.dumps(rounded(data), indent=1) + "\n", encoding="utf-8")
    print_summary(ok, data, drift_rows, time.perf_counter() - started)


if __name__ == "__main__":
    main(sys.argv)
