"""Helpers of orientkit's Blender test modules (this module holds no tests).

Rotation mathematics in float64 numpy, written out here independently of the code under test
(Blender's conventions: rotation_mode 'XYZ' is R = Rz Ry Rx, Euler values stored by axis); keying
and reading owners with Blender's own API; snapshots of a file's actions and owners; and
`OperatorTestCase`, the base class of the tests that call the operators.

Reports: in background mode Blender prints an operator's reports to stdout ("Warning: ...");
`captured_reports` reads them from the process's file descriptors. ERROR reports also make
bpy.ops raise RuntimeError.
"""

import contextlib
import ctypes
import os
import sys
import tempfile
import unittest

import bpy
import numpy as np
import orientkit_suite as suite

EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
PROPS = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}
PROPS.update({mode: "rotation_euler" for mode in EULER_MODES})
TOL = 1e-5  # radians, or quaternion components: float32 storage plus float64 mathematics
STEP_LIMIT = 0.5  # radians: "continuous" channel values never change more per frame here

_LIBC = ctypes.CDLL(None)


# --- float64 rotation mathematics written out here (independent of the code under test) ---


def qmul(a, b):
    """Hamilton product of (..., 4) [w, x, y, z] arrays (b applied first)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qconj(q):
    return np.asarray(q, dtype=np.float64) * [1.0, -1.0, -1.0, -1.0]


def qunit(q):
    q = np.asarray(q, dtype=np.float64)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def axis_quat(axis, angle):
    """Rotations by `angle` (...) about the axis 'X', 'Y' or 'Z'."""
    angle = np.asarray(angle, dtype=np.float64)
    q = np.zeros((*angle.shape, 4))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + "XYZ".index(axis)] = np.sin(angle / 2)
    return q


def euler_quat(mode, values):
    """Blender Euler values (..., 3), stored by axis, of rotation_mode `mode`: the first letter's
    rotation is applied first (about the fixed axes)."""
    values = np.asarray(values, dtype=np.float64)
    q = np.zeros((*values.shape[:-1], 4))
    q[..., 0] = 1.0
    for axis in mode:
        q = qmul(axis_quat(axis, values[..., "XYZ".index(axis)]), q)
    return q


def axis_angle_quat(values):
    """Blender axis-angle values (..., 4) [angle, x, y, z] (axis of any length) -> quaternions."""
    values = np.asarray(values, dtype=np.float64)
    axis = values[..., 1:] / np.linalg.norm(values[..., 1:], axis=-1, keepdims=True)
    half = values[..., :1] / 2
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def blender_quats(mode, values):
    """Quaternions (..., 4) of Blender channel values of `mode`."""
    if mode == "QUATERNION":
        return qunit(values)
    if mode == "AXIS_ANGLE":
        return axis_angle_quat(values)
    return euler_quat(mode, values)


def quat_angle(a, b):
    """Rotation angle (...) between the orientations a and b (either sign, any length)."""
    rel = qmul(qconj(qunit(a)), qunit(b))
    return 2.0 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), np.abs(rel[..., 0]))


def polar(m):
    """The closest rotation to a 3x3 matrix (Frobenius norm), by SVD."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def cross_orthonormalize(m):
    """Textbook Fig. 2.14 on the columns: x = c0/|c0|, z = x × c1 normalized, y = z × x."""
    x = m[:, 0] / np.linalg.norm(m[:, 0])
    z = np.cross(x, m[:, 1])
    z /= np.linalg.norm(z)
    return np.column_stack([x, np.cross(z, x), z])


def random_quats(rng, n, step):
    """n unit quaternions, a random walk of turns up to `step` radians (sign-continuous)."""
    q = [qunit(rng.normal(size=4))]
    for _ in range(n - 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(0.3, 1.0) * step
        q.append(qmul(q[-1], np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])))
    return np.array(q)


# --- Blender data, read and written with Blender's own API ---


def pose_bone_select(bone, state):
    """Select a pose bone: PoseBone.select on Blender 5.0+, Bone.select before."""
    if "select" in bpy.types.PoseBone.bl_rna.properties:
        bone.select = state
    else:
        bone.bone.select = state


def key_rotation(owner, frames, values, interpolation=None):
    """Key the owner's rotation property with keyframe_insert, one key per frame (what an
    animator does); `interpolation`: one Keyframe.interpolation per key, or None (Blender's
    default, BEZIER)."""
    prop = PROPS[owner.rotation_mode]
    # Objects' transform keys go into Blender's "Object Transforms" group, as the UI files them
    # (bones get a group named after the bone by themselves).
    group = {"group": "Object Transforms"} if isinstance(owner, bpy.types.Object) else {}
    for frame, value in zip(frames, values, strict=True):
        setattr(owner, prop, [float(v) for v in value])
        owner.keyframe_insert(prop, frame=float(frame), **group)
    if interpolation is not None:
        index = {float(frame): mode for frame, mode in zip(frames, interpolation, strict=True)}
        for fcurve in rotation_fcurves(owner):
            for point in fcurve.keyframe_points:
                point.interpolation = index[point.co[0]]


def rotation_fcurves(owner):
    """The owner's F-curves of its current rotation property (found by the add-on's I/O layer,
    which test_fcurves.py tests)."""
    fc = suite.addon_module("fcurves")
    return [f for f in fc.find_fcurves(fc.rotation_channels(owner)) if f is not None]


def fcurve_keys(fcurve):
    """(frames, values, interpolation identifiers) of every key."""
    points = fcurve.keyframe_points
    frames = np.array([p.co[0] for p in points])
    values = np.array([p.co[1] for p in points])
    return frames, values, [p.interpolation for p in points]


def shift_keys(fcurve, frames):
    """Move every key of `fcurve` (co and both handles) by `frames`, as a Graph Editor G-drag of
    all its keys writes them."""
    points = fcurve.keyframe_points
    for name in ("co", "handle_left", "handle_right"):
        buffer = np.empty(2 * len(points), dtype=np.float32)
        points.foreach_get(name, buffer)
        buffer[0::2] += frames
        points.foreach_set(name, buffer)
    fcurve.update()


def action_fcurves(action):
    """Every F-curve of an action, of every slot (Blender 4.4+) or action.fcurves (before)."""
    if "layers" in action.bl_rna.properties and "slots" in action.bl_rna.properties:
        return [
            fcurve
            for layer in action.layers
            for strip in layer.strips
            for bag in strip.channelbags
            for fcurve in bag.fcurves
        ]
    return list(action.fcurves)


def action_snapshot(action):
    """Everything a bake could change in an action, as comparable plain data."""
    curves = []
    for fcurve in action_fcurves(action):
        frames, values, modes = fcurve_keys(fcurve)
        curves.append(
            (
                fcurve.data_path,
                fcurve.array_index,
                fcurve.lock,
                tuple(frames),
                tuple(values),
                tuple(modes),
            )
        )
    return {"fake_user": action.use_fake_user, "curves": sorted(curves)}


def owner_snapshot(owner):
    """An owner's rotation mode, rotation values and matrix, its ID's action and that action's
    F-curves of the owner's rotation. The scene is evaluated at its frame first, so animated
    values are what the keys give there."""
    scene = bpy.context.scene
    scene.frame_set(scene.frame_current)
    action = owner.id_data.animation_data.action if owner.id_data.animation_data else None
    return {
        "mode": owner.rotation_mode,
        "values": {prop: tuple(getattr(owner, prop)) for prop in set(PROPS.values())},
        "matrix": tuple(tuple(row) for row in owner.matrix_basis),
        "action": action.name_full if action is not None else None,
        "keys": [fcurve_keys(f)[:2] for f in rotation_fcurves(owner)],
    }


def scene_snapshot():
    """Every action and every object (and pose bone) of the file."""
    objects = {}
    for obj in bpy.data.objects:
        objects[obj.name_full] = owner_snapshot(obj)
        if obj.pose is not None:
            for bone in obj.pose.bones:
                objects[f"{obj.name_full}/{bone.name}"] = owner_snapshot(bone)
    return {
        "actions": {a.name_full: action_snapshot(a) for a in bpy.data.actions},
        "objects": repr(objects),
    }


def scene_quats(owner, frames):
    """The owner's orientation (quaternions) with the scene at each integer frame: Blender's
    own animation evaluation through the depsgraph. The scene returns to its frame."""
    scene = bpy.context.scene
    current = scene.frame_current
    out = []
    for frame in frames:
        scene.frame_set(int(frame))
        out.append(tuple(owner.matrix_basis.to_3x3().normalized().to_quaternion()))
    scene.frame_set(current)
    return np.array(out)


@contextlib.contextmanager
def captured_reports():
    """Collects the reports Blender prints (fd 1 and 2, background mode) as (level, message)."""
    reports = []
    sys.stdout.flush()
    sys.stderr.flush()
    _LIBC.fflush(None)
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield reports
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            _LIBC.fflush(None)
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)
            tmp.seek(0)
            for line in tmp.read().decode(errors="replace").splitlines():
                for level in ("Info", "Warning", "Error"):
                    if line.startswith(f"{level}: "):
                        reports.append((level.upper(), line[len(level) + 2 :]))


class OperatorTestCase(unittest.TestCase):
    def setUp(self):
        suite.fresh_file()
        self.fc = suite.addon_module("fcurves")
        self.keys = suite.addon_module("keys")
        self.ok = suite.addon_module("native").load()[0]
        self.assertIsNotNone(self.ok)

    # -- running operators --

    def run_op(self, operator, *args, **props):
        """(result, reports) of an operator call."""
        with captured_reports() as reports:
            result = operator(*args, **props)
        return result, reports

    def bake(self, **props):
        return self.run_op(bpy.ops.orientkit.bake_rotation, **props)

    def assert_report(self, reports, level, *fragments):
        messages = [message for found, message in reports if found == level]
        self.assertTrue(
            any(all(f in message for f in fragments) for message in messages),
            f"no {level} report with {fragments} in {reports}",
        )

    def assert_no_report(self, reports, level):
        self.assertEqual([r for r in reports if r[0] == level], [])

    # -- owners --

    def keyed_object(self, name, mode, frames, values, interpolation=None, select=True):
        obj = suite.new_object(name, mode)
        key_rotation(obj, frames, values, interpolation)
        obj.select_set(select)
        return obj

    def pose_mode(self, rig, selected):
        bpy.context.view_layer.objects.active = rig
        rig.select_set(True)
        bpy.ops.object.mode_set(mode="POSE")
        for bone in rig.pose.bones:
            pose_bone_select(bone, bone.name in selected)
        self.assertEqual(bpy.context.mode, "POSE")
        self.assertEqual(sorted(b.name for b in bpy.context.selected_pose_bones), sorted(selected))

    def evaluated(self, owner, frames):
        """Blender's F-curve evaluation of the owner's rotation channels at `frames`."""
        return self.keys.evaluate_channels(self.fc.rotation_channels(owner), frames)

    def baked_frames(self, owner):
        """The key frames of each rotation F-curve of the owner; all channels must agree."""
        frames = [fcurve_keys(f)[0] for f in rotation_fcurves(owner)]
        self.assertEqual(len(frames), self.fc.rotation_channels(owner).count)
        for other in frames[1:]:
            np.testing.assert_array_equal(other, frames[0])
        return frames[0]

    def assert_slerp_bake(self, owner, key_frames, keyed, frames):
        """The quaternion owner holds keys at exactly `frames`, and its channels there are the
        slerp of its `keyed` quaternions at `key_frames`; returns those slerp quaternions."""
        np.testing.assert_array_equal(self.baked_frames(owner), frames)
        expected = self.ok.interpolate(key_frames, keyed, frames)
        np.testing.assert_allclose(self.evaluated(owner, frames), expected, rtol=0, atol=TOL)
        return expected

    def assert_orientations(self, actual, expected, tol=TOL):
        angles = quat_angle(actual, expected)
        self.assertLess(float(angles.max()), tol, f"orientation off by {angles.max()} rad")

    def assert_continuous(self, values, limit=STEP_LIMIT):
        jumps = np.abs(np.diff(values, axis=0)).max()
        self.assertLess(float(jumps), limit, f"values jump by {jumps} between frames")
