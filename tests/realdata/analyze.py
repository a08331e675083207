"""Measure the exported variants against the captures, independently of the add-on.

    python tests/realdata/analyze.py --cache DIR --out build/realdata [--doc FILE]

Runs in .venv (numpy + scipy; no Blender, no orientkit_native). For each clip the reference
motion is the slerp (scipy.spatial.transform.Slerp) between the capture's original samples:

- BVH clips: the rotations Blender's importer keyed at the sample frames (variant `import`;
  `bvh_angle_mismatch` checks them against the file's own channels, see below);
- trajectories: the file's quaternions, at their key frames as Blender stores them (float32).

Samples with the same time stamp: the last one holds from that time on (Slerp needs increasing
times), so a measured time never sits inside a zero-length segment.

Every variant's exported F-curve values become rotations by Blender's conventions (Euler mode
'ABC' = scipy's extrinsic 'abc' with the angles of axes A, B, C; quaternions normalized as
Blender does; axis-angle [angle, axis]), and the angle to the reference is measured at the
capture's sample frames, at the other integer frames and at the sub-frames blender_export.py
chose. `--doc` writes the Markdown report (docs/realdata.md).
"""

import argparse
import json
import re
import sys
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import clips  # noqa: E402

KIND_SAMPLE, KIND_FRAME, KIND_SUB = 0, 1, 2
# Offsets blender_export.py uses besides the seeded random one (frac(t) of kind-2 times).
NAMED_OFFSETS = {"f+0.1234567": 0.1234567, "f+0.5": 0.5, "f+7/8": 0.875}

# Row order and labels of the report.
LABELS = {
    "import": "Blender's playback of the import (no operator)",
    "ok_default": "orientkit bake_rotation, defaults (tolerance 0.5°)",
    "ok_object_mode": "orientkit bake_rotation, defaults, armature in Object Mode",
    "ok_tol_0.01": "orientkit bake_rotation, tolerance 0.01°",
    "ok_tol_0.1": "orientkit bake_rotation, tolerance 0.1°",
    "ok_tol_1": "orientkit bake_rotation, tolerance 1°",
    "ok_tol_1.5": "orientkit bake_rotation, tolerance 1.5°",
    "ok_tol_2": "orientkit bake_rotation, tolerance 2°",
    "ok_tol_5": "orientkit bake_rotation, tolerance 5°",
    "ok_convert": "orientkit convert_rotation_mode, tolerance 0",
    "ok_convert_tol_0.1": "orientkit convert_rotation_mode, tolerance 0.1°",
    "ok_clean_quaternions": "orientkit clean_quaternions",
    **{
        f"ok_release_{t:g}": f"orientkit bake_rotation, tolerance {t:g}°, original keys released"
        for t in clips.COMPARE_TOLERANCES_DEG
    },
    "decimate_1": "Blender graph.decimate(mode='ERROR'), margin 1° (0.01745)",
    **{
        f"decimate_{m:g}": f"Blender graph.decimate(mode='ERROR'), margin {m:g}°"
        for m in clips.DECIMATE_MARGINS_DEG
        if m != 1.0
    },
    "clean": "Blender graph.clean, threshold 0.001",
    "euler_filter": "Blender graph.euler_filter",
    "wrapped": "Euler keys wrapped to ±180° (raw BVH channels, Blender 3.4's import), no operator",
    "ok_default_wrapped": "orientkit bake_rotation, defaults, on the wrapped keys",
    "bl53_import": "Blender 5.3: playback of its own import",
    "bl53_convert": "Blender 5.3: convert_rotation_mode(bake=True)",
}


def quat_product(p, q):
    """Hamilton products of scipy quaternions [x, y, z, w] (p applied after q)."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
            pw * qw - px * qx - py * qy - pz * qz,
        ],
        axis=-1,
    )


def from_extrinsic_euler(order, angles):
    """scipy's Rotation.from_euler(order, angles) for an extrinsic (lowercase) order, as the
    product of its three elementary rotations (Rotation.from_rotvec): the same rotations, ~40
    times faster on long arrays (checked against from_euler in check_euler())."""
    parts = []
    for i, axis in enumerate(order):
        rotvec = np.zeros((len(angles), 3))
        rotvec[:, "xyz".index(axis)] = angles[:, i]
        parts.append(Rotation.from_rotvec(rotvec).as_quat())
    return Rotation.from_quat(quat_product(parts[2], quat_product(parts[1], parts[0])))


def check_euler():
    """from_extrinsic_euler agrees with scipy's from_euler for every Blender Euler order."""
    angles = np.random.default_rng(1).uniform(-4.0, 4.0, (1000, 3))
    for order in ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx"):
        ours, theirs = from_extrinsic_euler(order, angles), Rotation.from_euler(order, angles)
        assert np.degrees(angle_between(ours, theirs)).max() < 1e-10, order


def to_rotation(values, mode):
    """Rotation of Blender channel values (T, 4) in rotation mode `mode`."""
    if mode == "QUATERNION":
        return Rotation.from_quat(values[:, [1, 2, 3, 0]])
    if mode == "AXIS_ANGLE":
        axis = values[:, 1:4]
        norm = np.linalg.norm(axis, axis=1, keepdims=True)
        return Rotation.from_rotvec(axis / np.where(norm > 0, norm, 1.0) * values[:, :1])
    order = mode.lower()
    return from_extrinsic_euler(order, values[:, ["xyz".index(a) for a in order]])


def load(path):
    with np.load(path) as data:
        found = {key: data[key] for key in data.files}
    found["meta"] = json.loads(str(found["meta"]))
    return found


def owner_rotations(variant, mask=None):
    """[Rotation per owner] of a loaded variant at its times (or at times[mask])."""
    values = variant["values"] if mask is None else variant["values"][:, mask]
    return [to_rotation(v, m) for v, m in zip(values, variant["modes"], strict=True)]


class Reference:
    """The slerp path between the original samples of every owner of a clip, at the measured
    times of its exports (every variant of a clip is measured at the same times)."""

    def __init__(self, frames, rotations, owners, times):
        self.frames = frames
        self.owners = list(owners)
        self.times = times
        # The last of equal time stamps holds from that time on.
        keep = np.append(np.diff(frames) > 0, True)
        t = np.clip(times, frames[0], frames[-1])
        self.expected = [Slerp(frames[keep], rot[np.flatnonzero(keep)])(t) for rot in rotations]
        self.order = np.argsort(times, kind="stable")
        interval = np.floor(times[self.order][:-1]).astype(np.int64)
        self.interval = interval - interval[0]
        self.steps = [path_steps(rot[self.order]) for rot in self.expected]


def angle_between(a, b):
    """Angles (radians) between the Rotations a and b, elementwise: the magnitude of a⁻¹b,
    computed from scipy's unit quaternions as 4·atan2(|p − q|, |p + q|) with q's sign chosen so
    that p·q ≥ 0 (accurate at every angle; scipy's Rotation product is slow on long arrays)."""
    p, q = a.as_quat(), b.as_quat()
    q = q * np.where(np.sum(p * q, axis=-1) < 0, -1.0, 1.0)[..., None]
    return 4.0 * np.arctan2(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))


def path_steps(rotations):
    """Angles (radians) between consecutive rotations."""
    return angle_between(rotations[:-1], rotations[1:])


def reference(clip, cache, imported):
    """The Reference of a clip from its `import` variant (and, for trajectories, the file)."""
    samples = imported["kind"] == KIND_SAMPLE
    if clip.kind == "bvh":
        frames = imported["times"][samples]
        rotations = owner_rotations(imported, samples)
    else:
        text = (cache / "files" / clips.local_name(clip)).read_text()
        frames, quats = clips.trajectory_samples(clip, text)
        # Key frames as Blender stores them.
        frames = np.asarray(frames, dtype=np.float32).astype(np.float64)
        rotations = [Rotation.from_quat(np.asarray(quats)[:, [1, 2, 3, 0]])]
    return Reference(frames, rotations, imported["owners"], imported["times"])


def bvh_channels(text):
    """[(joint, order, angles)] of a BVH file's joints with rotation channels: the order of the
    intrinsic rotations as BVH defines it ("ZXY"), their angles in degrees (frames, 3)."""
    tokens = text.split()
    joints, pos = [], 0
    motion = tokens.index("MOTION")
    while pos < motion:
        if tokens[pos] in ("ROOT", "JOINT"):
            joints.append([tokens[pos + 1], []])
        elif tokens[pos] == "CHANNELS":
            count = int(tokens[pos + 1])
            joints[-1][1] = tokens[pos + 2 : pos + 2 + count]
            pos += 1 + count
        pos += 1
    frames = int(tokens[motion + 2])
    width = sum(len(channels) for _, channels in joints)
    data = np.asarray(tokens[motion + 6 :], dtype=np.float64).reshape(frames, width)
    found, column = [], 0
    for name, channels in joints:
        rot = [i for i, c in enumerate(channels) if c.endswith("rotation")]
        order = "".join(channels[i][0].upper() for i in rot)
        found.append((name, order, data[:, [column + i for i in rot]]))
        column += len(channels)
    return found


def read_bvh(text):
    """{joint: Rotation per frame} of a BVH file's rotation channels (bvh_channels)."""
    return {
        name: Rotation.from_euler(order, angles, degrees=True)
        for name, order, angles in bvh_channels(text)
    }


def bvh_angle_mismatch(clip, cache, imported):
    """Largest difference (degrees) between the turn angle of each imported bone at its sample
    frames and that of the file's rotation on the same frame. Blender's importer keys
    rest⁻¹·R·rest, which has the angle of R, so this checks the samples are the file's."""
    file_rotations = read_bvh((cache / "files" / clips.local_name(clip)).read_text())
    samples = owner_rotations(imported, imported["kind"] == KIND_SAMPLE)
    worst = 0.0
    for owner, rot in zip(imported["owners"], samples, strict=True):
        expected = file_rotations[str(owner)].magnitude()
        worst = max(worst, float(np.abs(np.degrees(rot.magnitude() - expected)).max()))
    return worst


def spin_intervals(evaluated, ref):
    """Frame intervals [f, f+1] in which some owner's evaluated path turns more than half a turn
    further than the reference (a full turn invented between two samples), summed over the
    owners; a path's length is the sum of the angles between consecutive measured times."""
    count = 0
    for ev, ref_steps in zip(evaluated, ref.steps, strict=True):
        excess = np.bincount(ref.interval, weights=path_steps(ev[ref.order]) - ref_steps)
        count += int((np.degrees(excess) > 180.0).sum())
    return count


def measure(variant, ref, before):
    """The angles (degrees) of one variant to the reference, and its counts. `before`: the
    import's rotations at the same times (what Blender played before the operator ran), the
    motion a conversion must keep."""
    times, kind = variant["times"], variant["kind"]
    if list(variant["owners"]) != ref.owners or not np.array_equal(times, ref.times):
        raise ValueError(f"{variant['meta']['variant']}: owners or times differ from the import's")
    evaluated = owner_rotations(variant)
    angles = np.stack(
        [np.degrees(angle_between(e, r)) for e, r in zip(ref.expected, evaluated, strict=True)]
    )  # (owners, times)
    worst = angles.max(axis=0)
    frac = times - np.floor(times)
    subs = kind == KIND_SUB
    named = {
        label: float(worst[subs & np.isclose(frac, off, atol=1e-6)].max(initial=0.0))
        for label, off in NAMED_OFFSETS.items()
    }
    on_named = np.any([np.isclose(frac, off, atol=1e-6) for off in NAMED_OFFSETS.values()], 0)
    named["f+random"] = float(worst[subs & ~on_named].max(initial=0.0))
    # The owner's rotation as the depsgraph evaluated it, against its F-curves.
    spot_values = variant["values"][:, variant["spot_index"]]
    spot = 0.0
    for i, mode in enumerate(variant["modes"]):
        from_curves = to_rotation(spot_values[i], mode)
        played = Rotation.from_quat(variant["spot_quats"][:, i][:, [1, 2, 3, 0]])
        spot = max(spot, float(np.degrees(angle_between(from_curves, played)).max()))
    worst_owner = int(np.unravel_index(np.argmax(angles), angles.shape)[0])
    to_played = np.stack(
        [np.degrees(angle_between(e, p)) for e, p in zip(before, evaluated, strict=True)]
    ).max(axis=0)
    meta = variant["meta"]
    return {
        "keys": meta["keys"],
        "seconds": meta["seconds"],
        "result": meta["result"],
        "error": meta.get("error"),
        "reports": meta["reports"],
        "blender": meta["blender"],
        "at_samples": float(worst[kind == KIND_SAMPLE].max()),
        "at_frames": float(worst[kind == KIND_FRAME].max(initial=0.0)),
        "between": float(worst[kind != KIND_SAMPLE].max()),
        "played_between": float(to_played[kind != KIND_SAMPLE].max()),
        "offsets": named,
        "worst_owner": ref.owners[worst_owner],
        "worst_time": float(times[np.argmax(angles[worst_owner])]),
        "spin_intervals": spin_intervals(evaluated, ref),
        "depsgraph_vs_fcurves": spot,
    }


def ok_variant(tolerance_deg):
    """orientkit's bake variant at a tolerance (degrees); 0.5° is the default's."""
    return "ok_default" if tolerance_deg == 0.5 else f"ok_tol_{tolerance_deg:g}"


def matched(entry):
    """{tolerance: comparison} of orientkit's keys with decimate's at equal measured error, the
    issue 22 rule: at each tolerance T of clips.COMPARE_TOLERANCES_DEG, orientkit's bake at T
    with every original key released (`ok_release_T`; where a run lacks it, `ok_tol_T`, the
    same for captures with keys at least one a frame, which AUTO releases) (measured against
    the slerp between samples) against decimate at the largest margin of
    clips.DECIMATE_MARGINS_DEG whose measured angle is at most T. Decimate is measured against
    the slerp where Blender's playback of the import is within T of it, else against that
    playback, its own input (no margin brings it closer to the slerp than its input is)."""
    found = entry["variants"]
    imported = found["import"]
    out = {}
    for tol in clips.COMPARE_TOLERANCES_DEG:
        ours = found.get(f"ok_release_{tol:g}", found.get(ok_variant(tol)))
        if ours is None:
            continue
        to_slerp = max(imported["at_samples"], imported["between"]) <= tol
        ladder = []
        for margin in clips.DECIMATE_MARGINS_DEG:
            m = found.get(f"decimate_{margin:g}")
            if m is None:
                continue
            angle = max(m["at_samples"], m["between"] if to_slerp else m["played_between"])
            ladder.append({"margin": margin, "keys": m["keys"], "angle": angle})
        within = [d for d in ladder if d["angle"] <= tol]
        out[f"{tol:g}"] = {
            "tolerance": tol,
            "keys": ours["keys"],
            "angle": max(ours["at_samples"], ours["between"]),
            "decimate_against": "slerp" if to_slerp else "playback",
            "decimate": within[-1] if within else None,
            "ladder": ladder,
        }
    return out


def analyze(cache, out):
    """{clip: {"variants": {variant: measure()}, ...}} for every clip exported under `out`."""
    check_euler()
    results = {}
    for clip in clips.CLIPS:
        clip_dir = out / clip.name
        if not (clip_dir / "import.npz").is_file():
            continue
        imported = load(clip_dir / "import.npz")
        ref = reference(clip, cache, imported)
        before = owner_rotations(imported)
        entry = {"samples": int(ref.frames.size), "owners": len(ref.owners), "variants": {}}
        if clip.kind == "bvh":
            entry["bvh_angle_mismatch"] = bvh_angle_mismatch(clip, cache, imported)
        else:
            keyed = imported["times"][imported["kind"] == KIND_SAMPLE]
            entry["keyed_frames_match"] = bool(np.array_equal(keyed, ref.frames))
            text = (cache / "files" / clips.local_name(clip)).read_text()
            raw_times, raw_quats = clips.read_trajectory(clip, text)
            entry["dropped_samples"] = len(raw_times) - int(ref.frames.size)
            quats = np.asarray(clips.trajectory_samples(clip, text)[1])
            entry["sign_flips"] = int((np.sum(quats[1:] * quats[:-1], 1) < 0).sum())
        for name in LABELS:
            path = clip_dir / f"{name}.npz"
            if path.is_file():
                entry["variants"][name] = measure(load(path), ref, before)
        if "import" in entry["variants"]:
            entry["matched"] = matched(entry)
        results[clip.name] = entry
    return results


def flips_reported(reports):
    """The number of sign flips a clean_quaternions report says it fixed, or None."""
    match = re.search(r"(\d+)\s+(?:sign\s+)?flips?", reports)
    return int(match.group(1)) if match else None


def fmt_angle(value):
    if value is None:
        return "—"
    if value == 0:
        return "0"
    return f"{value:.3g}" if value < 1000 else f"{value:.0f}"


def markdown(results):
    lines = [
        "# orientkit on real captures",
        "",
        "Made by `make test-realdata` (tests/realdata): each capture is imported into Blender "
        "(the bpy 5.0 module; Blender 5.3 rows when a bpy 5.3 venv is configured), each operator "
        "runs on a fresh copy, and what Blender then evaluates is measured in numpy/scipy "
        "against the slerp path between the capture's original samples — independently of the "
        "add-on's own numbers. Angles in degrees, the largest over every bone (or object):",
        "",
        "- **at samples**: at the capture's sample frames (the original keys);",
        "- **between**: at every other measured time: integer frames that are not samples, and "
        "sub-frames f + 0.1234567, f + 0.5, f + 7/8 and a seeded random offset for every frame f;",
        "- **off-grid**: the largest of the sub-frames f + 0.1234567, f + 7/8 and the random ones "
        "(times no quarter-frame check grid contains);",
        "- **to playback**: the largest angle, between samples, to what Blender played before "
        "the operator ran (the import's own in-betweens: the motion a conversion keeps);",
        "- **time**: wall time of the operator call in seconds (one run on a shared 2-core "
        "machine; reported, never asserted).",
        "",
        "Captures (downloaded from PyPI sdists and Debian packages, never committed): "
        + "; ".join(
            f"`{c.name}` = {clips.origin(c)}"
            + (f", its first {c.frames} frames" if c.frames else "")
            + f" ({c.license})"
            for c in clips.CLIPS
        )
        + f". Trajectories are keyed at frame 1 + (t − t0) × {clips.TRAJECTORY_FPS} "
        "(one LINEAR quaternion key per sample, in a 30 fps scene).",
        "",
        "How the variants run: orientkit's operators on the armature in Pose Mode with every bone "
        "selected (the trajectory object in Object Mode); one row runs the bake on the armature "
        "in Object Mode, as the importer leaves it. Blender's Graph Editor operators run headless "
        "through `bpy.context.temp_override(window=, screen=, area=, region=)` on an area of the "
        "startup screen switched to `GRAPH_EDITOR`, with the dope sheet filter "
        "`show_only_selected` off (bones are unselected after an import; with it on, every "
        "graph operator's poll fails), the location curves hidden and the rotation curves and "
        "keys selected. `graph.euler_filter` applies to Euler curves only (BVH clips). The "
        "wrapped rows first wrap every Euler key into [−180°, 180°), as raw BVH channels and "
        "Blender 3.4's importer give them (bpy 5.0's importer writes continuous curves). "
        "Blender 5.3 rows call `convert_rotation_mode(rotation_mode, bake=True)` on every pose "
        "bone or object (BVH to QUATERNION, trajectories to XYZ, as orientkit's convert rows).",
    ]
    for name, entry in results.items():
        lines += ["", f"## {name}", ""]
        facts = [f"{entry['samples']} samples, {entry['owners']} rotation owner(s)"]
        if "bvh_angle_mismatch" in entry:
            facts.append(
                f"imported turn angles match the file's to {entry['bvh_angle_mismatch']:.1e}°"
            )
        if "sign_flips" in entry:
            facts.append(
                f"{entry['dropped_samples']} samples within {clips.KEY_MERGE_FRAMES} frame of the "
                f"previous one left out (Blender would merge them); {entry['sign_flips']} sign "
                "flips between consecutive samples"
            )
        lines += ["; ".join(facts) + ".", ""]
        if entry.get("matched"):
            lines += [
                "Keys at equal measured error (issue 22's rule): orientkit's bake at each "
                "tolerance against decimate at the largest margin whose measured angle is within "
                "it, measured against the slerp where the import's playback is within the "
                "tolerance of it, else against that playback (decimate's input).",
                "",
                "| tolerance ° | orientkit keys | measured ° | decimate margin ° | decimate keys "
                "| measured ° (against) | orientkit / decimate |",
                "|---:|---:|---:|---:|---:|---|---:|",
            ]
            for row in entry["matched"].values():
                d = row["decimate"]
                if d is None:
                    smallest = min((x["angle"] for x in row["ladder"]), default=None)
                    lines.append(
                        f"| {row['tolerance']:g} | {row['keys']} | {fmt_angle(row['angle'])} "
                        f"| none within | — | {fmt_angle(smallest)} at the smallest margin "
                        f"({row['decimate_against']}) | — |"
                    )
                    continue
                lines.append(
                    f"| {row['tolerance']:g} | {row['keys']} | {fmt_angle(row['angle'])} "
                    f"| {d['margin']:g} | {d['keys']} | {fmt_angle(d['angle'])} "
                    f"({row['decimate_against']}) | {row['keys'] / d['keys']:.2f} |"
                )
            lines.append("")
        lines += [
            "| variant | keys | at samples | between | off-grid | to playback | time (s) | note |",
            "|---|---:|---:|---:|---:|---:|---:|---|",
        ]
        for variant, m in entry["variants"].items():
            off = max(m["offsets"]["f+0.1234567"], m["offsets"]["f+7/8"], m["offsets"]["f+random"])
            note = m["error"] or ("" if m["result"] == ["FINISHED"] else "/".join(m["result"]))
            if m["spin_intervals"]:
                note += f" {m['spin_intervals']} frame intervals with an invented turn"
            lines.append(
                f"| {LABELS[variant]} | {m['keys']} | {fmt_angle(m['at_samples'])} "
                f"| {fmt_angle(m['between'])} | {fmt_angle(off)} "
                f"| {fmt_angle(m['played_between'])} | {m['seconds']:.2f} "
                f"| {note.strip().replace('|', '/')} |"
            )
    return "\n".join(lines) + "\n"


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--doc", type=Path)
    args = parser.parse_args(argv)
    results = analyze(args.cache, args.out)
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    if args.doc:
        args.doc.write_text(markdown(results))
    print(markdown(results))


if __name__ == "__main__":
    main(sys.argv[1:])
