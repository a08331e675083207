"""orientkit's demo: build, bake, sample and save the demo scenes, and print the report.

The scenes come from tools/demo_scenes.py; this script measures what Blender evaluates there.

Runs inside Blender, in the Debian binary (3.4) or the PyPI `bpy` module (5.0):

    <bpy venv>/bin/python tools/demo_report.py --addon-dir DIR [--out-dir build/demo]
    blender -b --factory-startup --python-exit-code 1 --python tools/demo_report.py -- \
        --addon-dir DIR

DIR holds the add-on as a folder `orientkit/` with the native module inside (an unpacked
legacy zip, or a staging copy of addon/ plus build/python/orientkit_native/). Nothing is
installed: the folder goes on sys.path and `orientkit.register()` is called.

The scene is saved to <out-dir>/orientkit_demo.blend; the orientations Blender evaluates at every
frame and sub-frame go to <out-dir>/paths.json (read by tools/demo_plot.py), and a summary table
is printed. All orientation mathematics is orientkit_native's.
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import bpy
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path[:0] = [str(ROOT / "tools"), str(ROOT / "tests" / "blender")]

from demo_scenes import (  # noqa: E402
    AIRCRAFT_KEYS,
    CHAIN_BONES,
    CHAIN_FRAMES,
    CHAIN_VARIANTS,
    DRIFT_STEPS,
    FRAME_END,
    FRAME_START,
    NOSE,
    SPINNER_TURN,
    WING,
    basis3,
    build_scene,
    key_quats_of,
    load_addon,
    spinner_keys,
)
from run import script_args  # noqa: E402  (tests/blender/run.py: arguments after `--`)


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="tools/demo_report.py", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--addon-dir", type=Path, required=True, help="folder holding the orientkit/ package"
    )
    parser.add_argument("--out-dir", type=Path, default=ROOT / "build" / "demo")
    parser.add_argument("--subframes", type=int, default=4, help="samples per frame")
    return parser.parse_args(argv)


# --- measures ---------------------------------------------------------------------------------


def rotation_keys(orientkit, owners):
    """(keys on the owners' rotation F-curves, distinct key frames)."""
    fc = orientkit.fcurves
    total, frames = 0, set()
    for owner in owners:
        for curve in fc.find_fcurves(fc.rotation_channels(owner)):
            if curve is not None:
                keys = orientkit.keys.read_keys(curve)
                total += len(keys.frames)
                frames.update(keys.frames.tolist())
    return total, len(frames)


def ortho_error(m):
    """Largest entry of |MᵀM − I| (scale drift counts: columns should have length 1)."""
    return float(np.abs(np.swapaxes(m, -1, -2) @ m - np.eye(3)).max())


def unit_columns(m):
    return m / np.linalg.norm(m, axis=-2, keepdims=True)


def turn_deg(ok, m_from, m_to):
    """Rotation angle in degrees between two rotation matrices."""
    q0, q1 = ok.quat_from_matrix(m_from), ok.quat_from_matrix(m_to)
    return float(np.degrees(ok.axis_angle_from_quat(ok.quat_multiply(q1, ok.quat_inverse(q0)))[1]))


def drifted_rows(ok, demo):
    """One row of measures per drifted object of `demo` (after orientkit.orthonormalize)."""
    objects, raw, exact = demo.drifted, demo.raw, demo.exact
    before, scale_before = demo.before, demo.scale_before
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
        raise SystemExit("demo_report: --subframes must be at least 1")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    orientkit, ok = load_addon(args.addon_dir)
    scene = bpy.context.scene
    demo = build_scene(orientkit, ok)
    objects = demo.objects
    drift_rows = drifted_rows(ok, demo)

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
    channels = orientkit.keys.evaluate_channels(fc.rotation_channels(spinner), times)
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
