"""orientkit's demo scenes, built inside Blender with the add-on's operators: the keyed
objects, their baked copies and the repaired drifted matrices. tools/demo_report.py builds them,
measures them and prints the report; bench/blender/bake_bench.py bakes the keyed originals.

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
user).
"""

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix

CHAIN_VARIANTS = ("ORIGINAL", "SLERP", "SQUAD")  # the tail's keys: where squad and slerp differ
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


def load_addon(addon_dir):
    """Import and register the add-on from addon_dir/orientkit; return (package, native)."""
    package_dir = (addon_dir / "orientkit").resolve()
    if not (package_dir / "__init__.py").is_file():
        raise SystemExit(f"demo_scenes: no orientkit/__init__.py in {addon_dir}")
    sys.path.insert(0, str(package_dir.parent))
    import orientkit

    if Path(orientkit.__file__).resolve().parent != package_dir:
        raise SystemExit(
            f"demo_scenes: imported orientkit from {orientkit.__file__}, not {addon_dir}"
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
        raise SystemExit(f"demo_scenes: bake_rotation(method={method!r}) on {obj.name}: {result}")
    anim_data = obj.animation_data
    anim_data.action.name = obj.name
    slot = getattr(anim_data, "action_slot", None)  # Blender 4.4+: the copied slot's name
    if slot is not None:
        slot.name_display = obj.name
    return result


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


def orthonormalize_drifted(objects):
    """Run orientkit.orthonormalize on the drifted objects; return their 3x3 matrix_basis and
    scale before it."""
    before = [basis3(obj) for obj in objects]
    scale_before = [np.array(obj.scale) for obj in objects]
    select_only(objects)
    # The raw matrices stay as recorded (custom_matrices=False): the report compares with them.
    result = bpy.ops.orientkit.orthonormalize(
        method="NEAREST", keep_scale=False, custom_matrices=False
    )
    if "FINISHED" not in result:
        raise SystemExit(f"demo_scenes: orthonormalize: {result}")
    return before, scale_before


# --- the whole demo ---------------------------------------------------------------------------


@dataclass
class DemoScene:
    """What build_scene made: objects[kind][variant] for the kinds 'aircraft', 'spinner' and
    'tail' (variant 'ORIGINAL' keeps the keyed action); the drifted objects with their raw
    float32 matrices, the exact rotations those approximate, and their matrix_basis and scale
    before orthonormalize."""

    objects: dict
    drifted: list
    raw: np.ndarray
    exact: np.ndarray
    before: list
    scale_before: list


def variants(ok):
    """'ORIGINAL' (the keyed action), then every bake method of orientkit_native.METHODS, named
    as the operator's method property names it."""
    return ("ORIGINAL", *(name.upper() for name in ok.METHODS))


def build_scene(orientkit, ok):
    """Build every demo object in the current (empty) file, bake the copies, repair the drifted
    matrices."""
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
        names = CHAIN_VARIANTS if kind == "tail" else variants(ok)
        copies = {}
        for i, variant in enumerate(names):
            copies[variant] = duplicate(obj, variant, colls[kind], i, rows[kind])
        for variant in names[1:]:
            bake(copies[variant], variant, pose=kind == "tail")
        objects[kind] = copies
    drifted, raw, exact = build_drifted(ok, mesh, colls["drifted"], rows["drifted"])
    before, scale_before = orthonormalize_drifted(drifted)
    return DemoScene(objects, drifted, raw, exact, before, scale_before)
