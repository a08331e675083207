"""Collects the benchmark outputs of `make bench` into build/bench/results.json, and writes
docs/performance.md (the targets, measured, and every row) and docs/performance.png
(bake time against frame count).

    .venv/bin/python bench/report.py --dir build/bench --results build/bench/results.json \\
        --markdown docs/performance.md --plot docs/performance.png
    .venv/bin/python bench/report.py --dir build/bench --results build/bench/results.json \\
        --markdown docs/performance.md --only convert   (or --only blender, fit, live)

Inputs in --dir: cpp.json (Google Benchmark), python.json (bench/python/bench_native.py),
fit.json (bench/python/bench_fit.py), blender.json and bpy.json (bench/blender/bake_bench.py),
convert.json (bench/blender/convert_bench.py, its target cases included), convert-blender.json
(convert_bench.py --floors-only in Debian's Blender 3.4, `--only convert-blender`),
live-blender.json and
live-bpy.json (bench/blender/live_bench.py, `--only live`); a missing one is
reported as missing. With `--only NAME` only NAME's inputs are read (convert: convert.json;
blender: blender.json and bpy.json, and --plot redraws the frame-count plot): its sections of
the markdown are replaced (or appended), its rows of the targets tables rewritten and its entry
of results.json set; every other section and entry stays as it was.

Sections of the markdown that no benchmark writes (measured once, by hand, e.g. the fit time
against an older build) are kept by every run, each after the section it followed.
"""

import argparse
import datetime
import functools
import json
import os
import platform
import re
import statistics
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# bench/blender/api_rows.py: the API-minimum rows bake_bench.py measures (no bpy there).
sys.path.insert(0, str(Path(__file__).resolve().parent / "blender"))
from api_rows import (  # noqa: E402
    API_COPY,
    API_EMPTY,
    API_FOREACH_GET,
    API_KEEP,
    API_KEEP_OP_CALL,
    API_LOOKUPS,
)

CPP_ROWS = {
    "slerp_uniform": "slerp sampling, 1000 key pairs × 1000 uniformly spaced samples",
    "slerp_random": "slerp sampling, 1000 key pairs, 10⁶ random sorted sample times",
    "squad_uniform": "squad sampling, 1000 key pairs × 1000 samples (Eigen: Shoemake's formula "
    "from three Eigen slerps, orientkit's control points)",
    "slerp_call": "single slerp calls, a new key pair and t every call",
    "quat_from_matrix": "matrix → quaternion (Eigen: Quaterniond(Matrix3d))",
    "matrix_from_quat": "quaternion → matrix (Eigen: toRotationMatrix)",
    "quat_from_angles": "fixed x-y-z angles → quaternion (Eigen: three AngleAxisd)",
    "angles_from_quat": "quaternion → fixed x-y-z angles (Eigen: eulerAngles(2, 1, 0))",
    "nearest_drifted": "`nearest`, drifted rotations (N(0, 1e-3) on every entry) vs JacobiSVD "
    "polar",
    "nearest_sheared": "`nearest`, sheared rotations R (I + N(0, 0.1)) vs JacobiSVD polar",
    "cross_drifted": "`cross` (Fig. 2.14), drifted rotations vs JacobiSVD polar",
}
MATRIX_ERROR = ("nearest_drifted", "nearest_sheared", "cross_drifted")

PY_ROWS = {
    "slerp_uniform": "`interpolate(..., 'slerp')`, 10⁶ samples at every frame vs scipy `Slerp`",
    "slerp_random": "`interpolate(..., 'slerp')`, 10⁶ random sorted times vs scipy `Slerp`",
    "squad_uniform": "`interpolate(..., 'squad')` vs scipy `RotationSpline` (other spline)",
    "from_euler": "`quat_from_angles` vs `Rotation.from_euler('xyz')`",
    "as_euler": "`angles_from_quat` vs `Rotation.as_euler('xyz')`",
    "from_matrix": "`quat_from_matrix` vs `Rotation.from_matrix`",
    "nearest": "`orthonormalize(m, 'nearest')`, drifted matrices vs `numpy.linalg.svd` polar",
    "cross": "`orthonormalize(m, 'cross')` vs `numpy.linalg.svd` polar (other method)",
}

BLENDER_ROWS = {
    "bake": "orientkit bake (`bpy.ops.orientkit.bake_rotation`, as a user runs it)",
    "bake_jobs": "orientkit bake through its job functions (no operator: no undo step)",
    "mathutils": "script: mathutils slerp per frame, one `foreach_set` per F-curve",
    "floor": "floor: precomputed values, one `foreach_set` per F-curve",
    "keyframe_insert": "script: mathutils slerp and `keyframe_insert` per frame",
}


def load(path):
    return json.loads(path.read_text()) if path.is_file() else None


def machine():
    cpu = "unknown"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    with open("/proc/meminfo") as f:
        mem_kb = int(re.search(r"MemTotal:\s+(\d+)", f.read()).group(1))
    return {
        "nproc": len(os.sched_getaffinity(0)),
        "cpu": cpu,
        "memory_gib": round(mem_kb / 2**20, 1),
        "kernel": platform.release(),
        "python": platform.python_version(),
        "load_average": os.getloadavg(),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }


def cpp_rows(data):
    """Per comparison: orientkit and Eigen ns/op (median CPU time over the repetitions), their
    ratio and max errors."""
    if data is None:
        return None
    unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    runs = [b for b in data["benchmarks"] if b.get("aggregate_name") == "median"]
    if not runs:
        runs = [b for b in data["benchmarks"] if b.get("run_type", "iteration") == "iteration"]
    found = {}
    for b in runs:
        group, impl = b["run_name"].split("/")[0].removeprefix("BM_").rsplit("_", 1)
        scale = unit[b["time_unit"]] * 1e9 / b["items"]
        found.setdefault(group, {})[impl] = {
            "cpu_ns": b["cpu_time"] * scale,
            "real_ns": b["real_time"] * scale,
            "max_error": b["max_error"],
        }
    rows = []
    for group, text in CPP_ROWS.items():
        pair = found.get(group, {})
        if "orientkit" not in pair or "eigen" not in pair:
            continue
        rows.append(
            {
                "name": group,
                "what": text,
                "orientkit_ns": pair["orientkit"]["cpu_ns"],
                "eigen_ns": pair["eigen"]["cpu_ns"],
                "ratio": pair["eigen"]["cpu_ns"] / pair["orientkit"]["cpu_ns"],
                "real_ratio": pair["eigen"]["real_ns"] / pair["orientkit"]["real_ns"],
                "orientkit_error": pair["orientkit"]["max_error"],
                "eigen_error": pair["eigen"]["max_error"],
                "error_unit": "abs" if group in MATRIX_ERROR else "rad",
            }
        )
    return {"rows": rows, "context": data.get("context", {})}


def blender_runs(directory):
    runs = []
    for name in ("blender.json", "bpy.json"):
        data = load(directory / name)
        if data is not None:
            data["file"] = name
            runs.append(data)
    return runs


# --- targets ----------------------------------------------------------------------------------


def _find(rows, name):
    return next((r for r in rows or [] if r["name"] == name), None)


def _label(run):
    return f"{run['blender']} ({'binary' if run['binary'] else 'bpy module'})"


def targets(cpp, py, blender, convert=None):
    return native_targets(cpp, py) + blender_targets(blender) + convert_targets(convert)


def _adder(out):
    def add(measure, target, measured, met, why=""):
        out.append(
            {"measure": measure, "target": target, "measured": measured, "met": met, "why": why}
        )

    return add


def native_targets(cpp, py):
    """The targets rows of the C++ and Python API benchmarks."""
    out = []
    add = _adder(out)
    rows = cpp["rows"] if cpp else []
    for name, measure, limit in (
        ("slerp_uniform", "C++ slerp sampling vs Eigen `slerp` per sample", 1e-12),
        ("nearest_drifted", "C++ `nearest` vs Eigen `JacobiSVD` polar", 1e-12),
    ):
        r = _find(rows, name)
        target = f"≥ 10× faster, max error ≤ {limit:g}"
        if r is None:
            add(measure, target, "not measured", None, "bench-cpp did not run")
            continue
        unit = "rad" if r["error_unit"] == "rad" else "(max entry difference)"
        met = r["ratio"] >= 10 and r["orientkit_error"] <= limit
        why = "" if met else "ratio below 10 on this run" if r["ratio"] < 10 else "error"
        add(
            measure,
            target,
            f"{r['ratio']:.1f}× ({r['orientkit_ns']:.1f} vs {r['eigen_ns']:.1f} ns), "
            f"max error {r['orientkit_error']:.1e} {unit}",
            met,
            why,
        )
    prow = py["rows"] if py else []
    for name, measure, want in (
        ("slerp_uniform", "Python `interpolate(..., 'slerp')`, 10⁶ frames, vs scipy `Slerp`", 30),
        ("slerp_random", "the same with 10⁶ random sorted sample times", 5),
        ("nearest", "Python `orthonormalize(..., 'nearest')` vs numpy SVD polar", 10),
    ):
        r = _find(prow, name)
        if r is None:
            add(measure, f"≥ {want}× faster", "not measured", None, "bench-python did not run")
            continue
        add(
            measure,
            f"≥ {want}× faster",
            f"{r['ratio']:.0f}× ({r['orientkit'] * 1e9:.1f} vs {r['peer'] * 1e9:.0f} ns per item)",
            r["ratio"] >= want,
        )
    return out


def blender_targets(blender):
    """The targets rows of the Blender bake benchmark's scenes (`blender_runs`)."""
    out = []
    add = _adder(out)

    def per_scene(fn, names=None):
        """(measured text, all met, the cases missed) of fn over every Blender run and its
        scenes (those in `names` only, if given)."""
        parts, missed = [], []
        for run in blender:
            for scene_name, scene in run["scenes"].items():
                if names is not None and scene_name not in names:
                    continue
                text, ok = fn(scene["rows"], scene)
                case = f"{_label(run)} {scene_name}"
                parts.append(f"{case}: {text}")
                if not ok:
                    missed.append(case)
        return "; ".join(parts), (not missed if parts else None), missed

    out += bake_owner_targets(blender)

    def vs_insert(rows, scene):
        x = rows["keyframe_insert"]["per_owner_frame"] / rows["bake"]["per_owner_frame"]
        floor = rows["keyframe_insert"]["per_owner_frame"] / rows["floor"]["per_owner_frame"]
        return f"{x:.0f}× (floor {floor:.0f}×)", x >= 200

    # The long scenes: there the bake's cost per owner is spread over thousands of frames.
    insert_scenes = ("objects", "armature")
    text, met, missed = per_scene(vs_insert, insert_scenes)
    why = ""
    if missed:
        insert, floors = [], []
        for run in blender:
            for scene_name, scene in run["scenes"].items():
                if scene_name not in insert_scenes:
                    continue
                rows = scene["rows"]
                insert.append(rows["keyframe_insert"]["per_owner_frame"] * 1e6)
                if f"{_label(run)} {scene_name}" in missed:
                    floors.append(
                        rows["keyframe_insert"]["per_owner_frame"]
                        / rows["floor"]["per_owner_frame"]
                    )
        why = (
            f"missed in {', '.join(missed)}: keyframe_insert costs {min(insert):.0f}-"
            f"{max(insert):.0f} µs per owner-frame on this machine, not the 465 µs the target "
            "assumes; "
            f"there even writing precomputed values (the floor) is only {min(floors):.0f}-"
            f"{max(floors):.0f}× faster than keyframe_insert, and the bake adds its cost per "
            "owner (see the floor row) to the floor's"
        )
    add("Blender dense bake vs keyframe_insert script", "≥ 200× faster", text, met, why)

    def memory(rows, scene):
        b = rows["bake"]
        x = b["python_peak"] / b["key_bytes"]
        text = f"{x:.2f}× ({b['python_peak'] / 1e6:.1f} MB for {b['key_bytes'] / 1e6:.1f} MB)"
        return text, x <= 2

    text, met, _ = per_scene(memory)
    add(
        "peak memory of a bake (Python allocations, tracemalloc) vs the keys it writes "
        "(8 bytes a key: float32 frame and value)",
        "≤ 2×",
        text,
        met,
    )
    return out


# scenes of bake_bench.py, the bake's limit against the floor, the factor it beats the script by
BAKE_TARGETS = (
    (("objects", "armature"), 1.25, 1.6),
    (("objects200", "bones200"), 1.5, 1.0),
)


def _scene_text(name, scene):
    kind = {"objects": "objects", "armature": "pose bones"}.get(scene.get("kind", name), name)
    return f"{scene['owners']} {kind} × {scene['frames']} frames"


def _owner_costs(scene):
    """µs per owner of the floor, the bake, the script and of the bake above the floor."""
    rows, frames = scene["rows"], scene["frames"]
    cost = {k: rows[k]["per_owner_frame"] * frames * 1e6 for k in ("floor", "bake", "mathutils")}
    cost["extra"] = cost["bake"] - cost["floor"]
    return cost


# Each span of the breakdown against the least Blender's API costs for it (None: nothing of
# Blender's API, the add-on's own work).
SPAN_MINIMUM = {
    "read: RNA lookups (channels, ID state, F-curves)": API_LOOKUPS,
    "read: foreach_get of the keys": API_FOREACH_GET,
    "action copy (keep original)": API_COPY,
    "write: F-curve lookups": API_LOOKUPS,
    "write: foreach_set writes (clear, add, set, update)": "floor: foreach_set writes",
    "operator call (undo push, redo, depsgraph)": API_EMPTY,
}
OPERATOR_CALL = "operator call (undo push, redo, depsgraph)"
COPY_SPAN = "action copy (keep original)"
OWN_SPANS = (
    "native calls (with their argument arrays)",
    "undo state (Transaction)",
    "planning (Python, the rest of plan_bake)",
    "the rest of execute (reports, summary)",
)


def _span_minimum(p, span):
    """The least Blender's API costs for `span` of the breakdown `p` (µs per owner): 0 for the
    add-on's own spans, their sum for the total, None where not measured."""
    if span in OWN_SPANS:
        return 0.0
    if span == "total (operator)":
        parts = [_span_minimum(p, k) for k in p if k in SPAN_MINIMUM or k in OWN_SPANS]
        return None if None in parts else sum(parts)
    key = SPAN_MINIMUM.get(span)
    if span == COPY_SPAN and API_KEEP in p:
        # The copy as the bake must make it: named, its fake users set, assigned.
        return p[API_KEEP]
    if span == OPERATOR_CALL and API_KEEP_OP_CALL in p:
        # The call around the kept copies and the floor's writes into them: its undo push,
        # redo registration and the depsgraph update of the new actions and keys.
        return p[API_KEEP_OP_CALL]
    if span == OPERATOR_CALL and key in p:
        # The empty operator's call, then the depsgraph update of the new keys (the floor's).
        return p[key] + p["floor: depsgraph update"]
    return p.get(key) if key else None


def _api_split(p):
    """(above, api, own) µs per owner of the breakdown `p`: the bake above the floor (its writes
    and depsgraph update), of that the least Blender's API costs for what the bake does beyond
    the floor's writes, and the add-on's own rest; None where the minimums were not measured."""
    total_minimum = _span_minimum(p, "total (operator)")
    if total_minimum is None:
        return None
    above = p["total (operator)"] - p["floor (total)"]
    api = total_minimum - p["floor (total)"]
    return above, api, above - api


def _profile_why(scene, limit=None):
    """Where the bake's time above the floor goes, from its breakdown (`_bake_profile`), if
    measured: how much of it is Blender's API at its least (api_minimums) and how much the
    add-on's own Python, native calls and the spans above their minimum; without the minimums,
    the add-on's reads and bookkeeping, the action copy and the operator call."""
    p = scene.get("profile")
    if not p:
        return ""
    after = p["operator call (undo push, redo, depsgraph)"] - p["floor: depsgraph update"]
    writes = p["write: foreach_set writes (clear, add, set, update)"]
    split = _api_split(p)
    if split is None:
        own = sum(
            v
            for k, v in p.items()
            if k.startswith(("read:", "native", "planning", "undo", "the rest", "write: F-curve"))
        )
        return (
            f" (breakdown per owner: the add-on's reads, planning and bookkeeping {own:.0f} µs, "
            f"the action copy {p['action copy (keep original)']:.0f} µs, the operator call "
            f"{after:+.0f} µs against the floor's depsgraph update, the same writes "
            f"{writes - p['floor: foreach_set writes']:+.0f} µs against the floor's)"
        )
    above, api, own = split
    lookups, gets = p[API_LOOKUPS], p[API_FOREACH_GET]
    copy, call = _span_minimum(p, COPY_SPAN), _span_minimum(p, OPERATOR_CALL)
    if API_KEEP in p:
        copy_text = f"the action copy, named and assigned {copy:.0f}"
        call_text = (
            f"the REGISTER + UNDO operator's call around those copies and the floor's writes "
            f"{call:.0f} µs (its depsgraph update of the new actions included)"
        )
    else:
        copy_text = f"action.copy() {copy:.0f}"
        call_text = f"an empty REGISTER + UNDO operator's call {p[API_EMPTY]:.0f} µs"
    spans_above = sum(
        p[k] - _span_minimum(p, k)
        for k in SPAN_MINIMUM
        if k in p
        and k not in ("operator call (undo push, redo, depsgraph)",)
        and not k.startswith("write: foreach_set")
    )
    text = (
        f" (breakdown per owner, its own runs: the bake {above:.0f} µs above the floor's "
        f"{p['floor (total)']:.0f} µs; of that {api:.0f} µs is the least Blender's API costs "
        f"for what the bake does beyond the floor's writes (F-curve lookups to read and to "
        f"write 2 × {lookups:.0f}, foreach_get {gets:.0f}, {copy_text}, {call_text}) and "
        f"{own:.0f} µs the add-on's own "
        f"(planning {p['planning (Python, the rest of plan_bake)']:.0f}, native calls "
        f"{p['native calls (with their argument arrays)']:.0f}, the rest of execute "
        f"{p['the rest of execute (reports, summary)']:.0f}, undo state "
        f"{p['undo state (Transaction)']:.0f}, its reads, lookups and copy {spans_above:+.0f} "
        f"above the API's least, its writes {writes - p['floor: foreach_set writes']:+.0f} "
        "against the floor's, its operator call "
        f"{p[OPERATOR_CALL] - call:+.0f} against "
        + (
            "that call"
            if API_KEEP in p
            else "the empty operator's and the floor's depsgraph update"
        )
    )
    if limit is not None:
        least = (p["floor (total)"] + api) / p["floor (total)"]
        if least > limit:
            text += (
                f"; with no work of its own the bake would still be {least:.2f}× the floor: "
                f"no bake through Blender's API that keeps the original action can be within "
                f"{limit:g}×"
            )
        else:
            room = (limit - 1) * p["floor (total)"] - api
            text += (
                f"; Blender's API alone would be {least:.2f}× the floor, so within {limit:g}× "
                f"leaves the add-on {room:.0f} µs of its own against the {own:.0f} µs it takes"
            )
    return text + ")"


def _script_api_why(scene):
    """What Blender's API alone costs the bake beyond the floor's writes (which the script does
    not do: no action copy, no operator call, no reads), from the breakdown's minimums."""
    split = _api_split(scene.get("profile") or {}) if scene.get("profile") else None
    if split is None:
        return ""
    above, api, own = split
    return (
        f" (the breakdown: of the bake's {above:.0f} µs above the floor {api:.0f} µs is the "
        "least Blender's API costs for its reads, F-curve lookups, action copy and operator "
        f"call, which the script does without, and {own:.0f} µs the add-on's own)"
    )


def _faster(factor):
    return f"{factor:g}× faster" if factor > 1 else "faster"


def bake_owner_targets(blender):
    """Per group of BAKE_TARGETS: the dense bake against the floor and against the mathutils +
    foreach_set script, in every Blender run; the reasons computed from the costs per owner."""
    out = []
    for names, limit, factor in BAKE_TARGETS:
        cases = [
            (f"{_label(run)} {_scene_text(name, run['scenes'][name])}", run["scenes"][name])
            for run in blender
            for name in names
            if name in run["scenes"]
        ]
        sizes = sorted(
            {
                _scene_text(n, run["scenes"][n])
                for run in blender
                for n in names
                if n in run["scenes"]
            }
        )
        where = "; ".join(sizes) or ", ".join(names)
        floor_parts, floor_why, script_parts, script_why = [], [], [], []
        for case, scene in cases:
            c = _owner_costs(scene)
            x = c["bake"] / c["floor"]
            floor_parts.append(f"{case}: {x:.2f}×")
            if x > limit:
                # bake <= limit * floor  <=>  extra <= (limit - 1) * floor
                allowed = (limit - 1) * c["floor"]
                floor_why.append(
                    f"{case}: the bake costs {c['extra']:.0f} µs per owner above the floor's "
                    f"{c['floor']:.0f} µs; within {limit}× allows {allowed:.0f} µs"
                    + _profile_why(scene, limit)
                )
            y = c["mathutils"] / c["bake"]
            script_parts.append(f"{case}: {y:.2f}×")
            if not (y >= factor if factor > 1 else y > 1):
                # script / bake >= factor  <=>  extra <= script / factor - floor
                allowed = c["mathutils"] / factor - c["floor"]
                script_why.append(
                    f"{case}: the script costs {c['mathutils']:.0f} µs per owner, "
                    f"{c['mathutils'] - c['floor']:.0f} µs above the floor, the bake "
                    f"{c['extra']:.0f} µs above it; "
                    + (
                        f"{_faster(factor)} allows the bake {allowed:.0f} µs above the floor"
                        if allowed > 0
                        else f"{_faster(factor)} than the script is below the floor itself"
                    )
                    + _script_api_why(scene)
                )
        script_target = f"≥ {factor:g}× faster" if factor > 1 else "faster (> 1×)"
        for measure, target, parts, why in (
            (
                "vs the precomputed `foreach_set` floor",
                f"≤ {limit:g}× the floor",
                floor_parts,
                floor_why,
            ),
            ("vs mathutils + foreach_set script", script_target, script_parts, script_why),
        ):
            out.append(
                {
                    "measure": f"Blender dense bake {measure}, {where}",
                    "target": target,
                    "measured": "; ".join(parts) or "not measured",
                    "met": (not why) if parts else None,
                    "why": ("missed in " + "; ".join(why))
                    if why
                    else ("" if parts else "bench-blender did not run these scenes"),
                }
            )
    return out


# Issue 25: orientkit's operator at its defaults against Blender's operator with bake=True,
# within this factor of its time on the small target case and no slower on the large one.
CONVERT_TARGET_SMALL = 2.0
CONVERT_TARGET_LARGE = 1.0


def _one_thread(rows, convert):
    """ ", on one thread: X× (ms)" where the run has orientkit_default_1thread: Blender's
    conversion is single-threaded, orientkit_default uses the machine's threads."""
    one = rows.get("orientkit_default_1thread")
    if one is None:
        return ""
    threads = convert.get("hardware_threads") or "all"
    x = one["seconds"] / rows["builtin_op_bake"]["seconds"]
    return (
        f" (on {threads} threads; on one thread, like Blender's: {x:.2f}×, "
        f"{one['seconds'] * 1e3:.2f} ms)"
    )


def _call_part(rows):
    """ " (the operator call X ms of it)" from floor_write and floor_write_bare, if measured."""
    bare = rows.get("floor_write_bare")
    if bare is None:
        return ""
    return f" (the same writes without the operator call: {bare['seconds'] * 1e3:.2f} ms)"


def _convert_floor_why(rows, bound, owners):
    """The conversion's floor against Blender's operator (convert_bench.py's floor_write and
    floor_read rows), if measured: how far below `bound` × Blender's time any conversion
    through Blender's Python API writing orientkit_default's keys can get, and what orientkit
    spends above the floor."""
    write, read = rows.get("floor_write"), rows.get("floor_read")
    if write is None or read is None:
        return ""
    theirs = rows["builtin_op_bake"]["seconds"]
    mine = rows["orientkit_default"]["seconds"]
    floor = write["seconds"] + read["seconds"]
    x = floor / theirs
    plan = rows.get("orientkit_default_plan", {}).get("seconds")
    text = (
        f"; the floor (these {write['keys']} keys written by Blender's API alone in one "
        f"REGISTER + UNDO operator call, {write['seconds'] * 1e3:.2f} ms{_call_part(rows)}, and "
        "the source keys "
        f"read by foreach_get alone, {read['seconds'] * 1e3:.2f} ms) is {floor * 1e3:.2f} ms, "
        f"{x:.2f}× Blender's"
    )
    if x > bound:
        text += (
            f": no conversion through Blender's Python API that writes these keys can be "
            f"within {bound:g}×"
        )
    else:
        text += (
            f": within {bound:g}× leaves {(bound * theirs - floor) / owners * 1e6:.0f} µs per "
            f"owner above the floor, orientkit takes {(mine - floor) / owners * 1e6:.0f} µs"
        )
        if plan is not None:
            rest = mine - plan - write["seconds"]
            text += (
                f" (its planning {(plan - read['seconds']) / owners * 1e6:.0f} µs above the "
                "reads' floor, its writes, undo snapshot and operator call "
                f"{rest / owners * 1e6:+.0f} µs against the floor's written in one operator "
                "call)"
            )
    return text


def convert_targets(convert):
    """orientkit's convert_rotation_mode at its defaults against Blender's own
    anim.rotation_mode_convert(bake=True), on each target case of convert_bench.py: time (the
    small case within CONVERT_TARGET_SMALL, larger ones within CONVERT_TARGET_LARGE), no more
    keys, and between frames within the default tolerance."""
    measure = (
        "Blender rotation-mode conversion, quaternion walk → XYZ: orientkit "
        "`convert_rotation_mode` at its defaults vs Blender's "
        "`anim.rotation_mode_convert(bake=True)`"
    )
    target = (
        f"≤ {CONVERT_TARGET_SMALL:g}× its time on 10 × 25 frames, ≤ {CONVERT_TARGET_LARGE:g}× on "
        "100 × 997; no more keys; within the tolerance between frames"
    )
    cases = (convert or {}).get("target_cases") or {}
    if not cases or any("orientkit_default" not in c["rows"] for c in cases.values()):
        return [
            {
                "measure": measure,
                "target": target,
                "measured": "not measured",
                "met": None,
                "why": "bench-convert did not run its target cases at the defaults",
            }
        ]
    tol = convert.get("default_tolerance_deg", 0.0)
    parts, why = [], []
    for name, case in cases.items():
        rows = case["rows"]
        mine, theirs = rows["orientkit_default"], rows["builtin_op_bake"]
        x = mine["seconds"] / theirs["seconds"]
        bound = CONVERT_TARGET_SMALL if case["owners"] <= 10 else CONVERT_TARGET_LARGE
        parts.append(
            f"{name} (Blender {convert['blender']}, tolerance {tol:g}°): {x:.2f}× "
            f"({mine['seconds'] * 1e3:.2f} vs {theirs['seconds'] * 1e3:.2f} ms), "
            f"{mine['keys']} vs {theirs['keys']} keys, {_deg(mine['between_deg'])}° vs "
            f"{_deg(theirs['between_deg'])}° off between frames" + _one_thread(rows, convert)
        )
        owners = case["owners"]
        plan = rows.get("orientkit_default_plan", {}).get("seconds")
        problems = []
        if x > bound:
            text = (
                f"{x:.2f}× the time: {mine['seconds'] / owners * 1e6:.0f} µs per owner against "
                f"{theirs['seconds'] / owners * 1e6:.0f} µs"
            )
            if plan is not None:
                text += (
                    f", of which {plan / owners * 1e6:.0f} µs per owner is planning (reading the "
                    "keys, sampling, converting, fitting) and the rest writing, the snapshot "
                    "kept to undo a failed write and the operator call"
                )
            problems.append(text + _convert_floor_why(rows, bound, owners))
        if mine["keys"] > theirs["keys"]:
            problems.append(f"{mine['keys']} keys against {theirs['keys']}")
        if tol > 0.0 and mine["between_deg"] > tol:
            problems.append(f"{mine['between_deg']:.3g}° off between frames")
        if tol <= 0.0:
            problems.append("the default writes a LINEAR key per frame (no tolerance)")
        if problems:
            why.append(f"{name}: " + "; ".join(problems))
    return [
        {
            "measure": measure,
            "target": target,
            "measured": "; ".join(parts),
            "met": not why,
            "why": ("missed in " + "; ".join(why)) if why else "",
        }
    ]


def adaptive_targets(blender):
    """Issue 5's targets: at 0.01° ≥ 10× fewer keys than the dense bake, and faster."""
    out = []
    for measure, target, fn in (
        ("keys written, dense / adaptive", "≥ 10× fewer", _adaptive_keys),
        ("bake time, dense / adaptive", "faster (> 1×)", _adaptive_time),
    ):
        parts, missed = [], []
        for run in blender:
            for name, scene in run.get("adaptive", {}).items():
                text, met, reason = fn(scene)
                case = f"{_label(run)} {name}"
                parts.append(f"{case}: {text}")
                if not met:
                    missed.append(f"{case}: {reason}")
        out.append(
            {
                "measure": f"adaptive bake (tolerance 0.01°) vs dense bake: {measure}",
                "target": target,
                "measured": "; ".join(parts) or "not measured",
                "met": (not missed) if parts else None,
                "why": ("missed in " + "; ".join(missed)) if missed else "",
            }
        )
    return out


def _adaptive_keys(scene):
    dense, adaptive = scene["rows"]["dense"]["keys"], scene["rows"]["adaptive"]["keys"]
    keyed = scene["keys_keyed"]
    x, ceiling = dense / adaptive, dense / keyed
    text = f"{x:.2f}× ({dense} → {adaptive}; at most {ceiling:.2f}× while the keyed keys stay)"
    if ceiling < 10:
        reason = (
            "original key frames are always kept, so no bake writes fewer keys than were "
            f"keyed ({keyed}): dense / keyed is below 10× there; the adaptive bake writes "
            f"{adaptive / keyed:.2f}× the keyed keys"
        )
    else:
        reason = f"the fit writes {adaptive / keyed:.2f}× the keyed keys"
    return text, x >= 10, reason


def _ms(seconds):
    """Milliseconds to three significant figures or whole (at least 100 ms)."""
    ms = seconds * 1e3
    return f"{ms:.0f}" if ms >= 100 else f"{ms:.3g}"


def _adaptive_time(scene):
    dense, adaptive = scene["rows"]["dense"]["seconds"], scene["rows"]["adaptive"]["seconds"]
    x = dense / adaptive
    saved = scene["rows"]["dense"]["keys"] - scene["rows"]["adaptive"]["keys"]
    reason = (
        f"a bake this small (a few ms, {saved} keys fewer) costs mostly the operator calls; "
        "what the adaptive bake adds per F-curve (the sub-frame samples and the fit, and four "
        "more foreach_set calls for the FREE handles and their types) outweighs the keys it "
        "saves"
    )
    # Where this Blender sets handle types key by key (bake_bench._key_by_key_handles).
    handles = scene["rows"]["adaptive"].get("handle_types_key_by_key") or {}
    if handles.get("keys") and handles["seconds"] > 0:
        share = handles["handle_seconds"] / handles["seconds"]
        without = adaptive * (1.0 - share)
        per_key = handles["handle_seconds"] / handles["keys"] * 1e6
        key_by_key = (
            "this Blender ignores foreach_set on handle types, so the fitted keys' FREE handle "
            f"types are set key by key: {_ms(handles['handle_seconds'])} ms of a "
            f"{_ms(handles['seconds'])} ms run ({handles['keys']} keys, {per_key:.1f} µs "
            f"a key); without them the adaptive bake would take about {_ms(without)} ms "
            f"against the dense {_ms(dense)} ms"
        )
        reason = key_by_key if without < dense else f"{reason}; {key_by_key}"
    return f"{x:.2f}× ({dense * 1e3:.1f} vs {adaptive * 1e3:.1f} ms)", x > 1, reason


# --- output -----------------------------------------------------------------------------------


def _mark(met):
    return {True: "met", False: "**missed**", None: "not measured"}[met]


def _target_row(t):
    """One row of a targets table."""
    return f"| {t['measure']} | {t['measured']} | {t['target']} | {_mark(t['met'])} | {t['why']} |"


def markdown(results):
    m = results["machine"]
    lines = [
        "# Performance",
        "",
        "Generated by `make bench` (bench/report.py; every number is also in "
        "build/bench/results.json). Each comparison is a ratio of two measurements made in the "
        "same run, orientkit and its peer on the same data in the same process, because the "
        "machines are shared and noisy: absolute times move from run to run, ratios much less.",
        "",
        f"Machine: {m['nproc']} CPUs ({m['cpu']}), {m['memory_gib']} GiB memory, Linux "
        f"{m['kernel']}; load average {m['load_average'][0]:.2f} when the report was written "
        "(other jobs share the machine). Date: " + m["date"] + ".",
        "",
        "## Targets: bake and conversion",
        "",
        "| measure | measured | target | | why |",
        "|---|---|---|---|---|",
    ]
    lines += [_target_row(t) for t in results["targets"]]
    lines += [
        "",
        "## Targets: adaptive bake",
        "",
        "| measure | measured | target | | why |",
        "|---|---|---|---|---|",
    ]
    lines += [_target_row(t) for t in results.get("adaptive_targets", [])]
    lines += [
        "",
        "How the fast rows get there: slerp sampling computes no sine or cosine per sample; "
        "about the middle of each key pair's arc a sample is mid + (cos δ − 1) mid + sin δ "
        "tangent, with Taylor polynomials of δ (|δ| ≤ π/4) evaluated four samples at a time "
        "(native/include/orientkit/interpolation.hpp, native/src/batch.cpp). `nearest` takes "
        "the Newton–Schulz iteration X ← X − X(XᵀX − I)/2 (products only, two or three steps) "
        "when the matrix is close to a rotation, the scaled Newton iteration otherwise "
        "(orthonormalize.hpp). The bake makes each owner's float32 foreach_set buffers while "
        "it plans, reading its keys once, and writes each F-curve with one foreach_set of "
        '"co" and one of "interpolation" (addon/bake.py, addon/keys.py).',
    ]
    cpp = results.get("cpp")
    lines += ["", "## C++: orientkit against Eigen", ""]
    if cpp:
        lines += [
            "Google Benchmark (bench/cpp), both rows of a comparison in the same binary on the "
            "same data; times are the median CPU time per element over 5 repetitions run in "
            "random order (CPU time: less disturbed than wall time by other jobs on the machine; "
            "the wall-time ratio is in results.json). Errors are against long-double references "
            "of the same inputs: rotation angle in rad, or the max entry difference (abs) for "
            "matrices; `cross` is measured against its own long-double construction. Built as "
            "shipped (-O2, x86-64 baseline; the slerp sampling loop is also built for "
            "x86-64-v3 and chosen at load time).",
            "",
            "| comparison | orientkit ns | Eigen ns | ratio | orientkit max error | Eigen max "
            "error |",
            "|---|---|---|---|---|---|",
        ]
        for r in cpp["rows"]:
            lines.append(
                f"| {r['what']} | {r['orientkit_ns']:.1f} | {r['eigen_ns']:.1f} | "
                f"{r['ratio']:.1f}× | {r['orientkit_error']:.1e} {r['error_unit']} | "
                f"{r['eigen_error']:.1e} {r['error_unit']} |"
            )
    else:
        lines.append("not measured (build/bench/cpp.json is missing)")
    py = results.get("python")
    lines += ["", "## Python: orientkit_native against scipy and numpy", ""]
    if py:
        lines += [
            f"bench/python in .venv (numpy {py['numpy']}, scipy {py['scipy']}), median of "
            "interleaved runs, per element, including array conversions on both sides. "
            "`max diff`: largest difference between the two results (rotation angle in rad; "
            "max entry difference for `nearest`).",
            "",
            "| comparison | orientkit ns | peer ns | ratio | max diff |",
            "|---|---|---|---|---|",
        ]
        for r in py["rows"]:
            diff = "—" if r["max_diff"] is None else f"{r['max_diff']:.1e}"
            lines.append(
                f"| {PY_ROWS.get(r['name'], r['name'])} | {r['orientkit'] * 1e9:.1f} | "
                f"{r['peer'] * 1e9:.1f} | {r['ratio']:.1f}× | {diff} |"
            )
    else:
        lines.append("not measured (build/bench/python.json is missing)")
    lines += ["", *fit_section(results.get("fit"))]
    lines += ["", *blender_section(results["blender"])]
    lines += ["", *sweep_section(results["blender"])]
    lines += ["", *convert_section(results.get("convert"))]
    lines += ["", *convert_floors_section(results.get("convert-blender"))]
    lines += ["", *live_section(results.get("live"))]
    return "\n".join(lines).rstrip("\n") + "\n"


BLENDER_HEADING = "## Blender: the bake against the scripts users write"
SWEEP_HEADING = "## Cost against frame count"


def blender_section(blender):
    """The section of the Blender bake benchmark (`blender_runs`): each scene's contestants,
    then the adaptive bake."""
    lines = [BLENDER_HEADING, ""]
    if not blender:
        return [*lines, "not measured (build/bench/blender.json and bpy.json are missing)", ""]
    lines += [
        "bench/blender, in Debian's Blender binary and in the bpy module, the add-on "
        "installed from its zip. Quaternion keys (random turns of 0.2 to 1.5 rad), every "
        "contestant writes LINEAR keys at every frame of every owner and leaves the scene "
        "evaluated (the scripts end with the depsgraph update the operator call does). "
        "Times: median of interleaved rounds, each on a freshly built scene; keyframe_insert "
        "runs once on a few owners. Memory, in separate runs: Python peak = tracemalloc peak "
        "(Python objects and numpy buffers; Blender's own key storage is C memory, not "
        "traced); RSS peak = growth of the resident set's high-water mark (reset through "
        "/proc/self/clear_refs), all of Blender included; maxrss = growth of "
        "getrusage(RUSAGE_SELF).ru_maxrss (0 when the process had been bigger before). The "
        "two RSS figures are only indicative: memory freed by the previous scene is reused "
        "without growing the resident set.",
        "",
    ]
    for run in blender:
        if run.get("load_average"):
            load = run["load_average"]
            lines += [
                f"Blender {_label(run)}: the machine's load average (1, 5, 15 min) "
                f"{', '.join(f'{x:.2f}' for x in load['start'])} at the start of the run, "
                f"{', '.join(f'{x:.2f}' for x in load['end'])} at its end.",
                "",
            ]
        for name, scene in run["scenes"].items():
            lines += [
                f"### Blender {_label(run)}: {name}, {scene['owners']} owners × "
                f"{scene['frames']} frames, {scene['keys_written']} keys",
                "",
                "| contestant | µs per owner-frame | × bake | Python peak MB | RSS peak MB | "
                "maxrss MB |",
                "|---|---|---|---|---|---|",
            ]
            for key, r in scene["rows"].items():
                rss = "—" if r["rss_peak"] is None else f"{r['rss_peak'] / 1e6:.1f}"
                note = f" ({r['note']})" if r.get("note") else ""
                lines.append(
                    f"| {BLENDER_ROWS.get(key, key)}{note} | {r['per_owner_frame'] * 1e6:.3f} "
                    f"| {r['ratio_to_bake']:.2f} | {r['python_peak'] / 1e6:.2f} | {rss} | "
                    f"{r['maxrss_delta'] / 1e6:.1f} |"
                )
            lines.append("")
        lines += _bake_profile(run)
    return lines + _adaptive_section(blender)


def _bake_profile(run):
    """The per-owner breakdown of the dense bake operator in one Blender run (bake_bench.py's
    profile_bake), per scene its spans and, where measured, the least Blender's API costs for
    each (api_minimums)."""
    scenes = {name: s["profile"] for name, s in run["scenes"].items() if s.get("profile")}
    if not scenes:
        return []
    spans = [k for k in next(iter(scenes.values())) if not k.startswith("API minimum")]
    minimums = any(API_COPY in p for p in scenes.values())
    lines = [
        f"### Blender {_label(run)}: where the dense bake's time goes, µs per owner",
        "",
        "The operator (tolerance 0) with the add-on's functions timed in spans that do not nest "
        "(bake_bench.py's PROFILE_SPANS; planning is the rest of plan_bake, the operator call "
        "what bpy.ops adds to execute: its depsgraph updates, undo push and redo "
        "registration), then the floor's writes of the same keys and its depsgraph update, "
        "each on a fresh scene: the median of 3 runs. The floor's rows are what Blender's API "
        "costs at least for these keys; per F-curve: one keyframe_points.clear and add, two "
        "foreach_set and update().",
        "",
    ]
    if minimums:
        lines += [
            "*API minimum*: the least Blender's API costs for the span on the same scene, "
            "measured in the same runs with Blender's API alone (bench/blender/api_floors.py; "
            "what each call needs, F-curve references and buffers, made beforehand, untimed): "
            "the lookups FCurves.find of every rotation channel, the bare foreach_get of "
            '"co" and "interpolation" of every F-curve, action.copy() of each ID\'s action '
            "(one per object, one for the armature's bones), the floor's writes, and against "
            "the operator call one bpy.ops call of a registered empty REGISTER + UNDO operator "
            "(its undo push and redo registration) and the floor's depsgraph update of the "
            "same keys; where measured, against the action copy and the operator call what "
            "keeping the original asks of Blender (api_floors.keep_originals: each ID's action "
            "copied, named, its fake users set, assigned, holding the original in an ID "
            "property) and the call of that operator around those copies and the floor's writes "
            "into them (its undo push, redo registration and depsgraph update, which evaluates "
            "the new actions). 0: Blender's API needs nothing for the span, it is the add-on's "
            "own work. The API rows below the floor's are the measured minimums themselves; the "
            "floor's writes inside one call of that operator (and the call around them, total "
            "less the writes) show what the undo push adds once the keys are written.",
            "",
        ]
    head = " | ".join(
        _scene_text(n, run["scenes"][n]) + (" | API minimum" if minimums else "") for n in scenes
    )
    lines += [f"| span | {head} |", "|---|" + "---|" * (len(scenes) * (2 if minimums else 1))]
    for span in spans:
        cells = []
        for n in scenes:
            cells.append(f"{scenes[n].get(span, 0.0):.0f}")
            if minimums:
                least = _span_minimum(scenes[n], span)
                cells.append("—" if least is None else f"{least:.0f}")
        lines.append(f"| {span} | {' | '.join(cells)} |")
    if minimums:
        extra = [k for k in next(iter(scenes.values())) if k.startswith("API minimum")]
        for span in extra:
            cells = []
            for n in scenes:
                cells += [f"{scenes[n].get(span, 0.0):.0f}", ""]
            lines.append(f"| {span} | {' | '.join(cells)} |")
        lines += [
            "",
            "The bake above the floor, per owner (µs): Blender's API at its least "
            "for what it does beyond the floor's writes, and the add-on's own.",
            "",
            "| scene | above the floor | Blender's API, least | the add-on's own |",
            "|---|---|---|---|",
        ]
        for n in scenes:
            split = _api_split(scenes[n])
            if split is not None:
                above, api, own = split
                lines.append(
                    f"| {_scene_text(n, run['scenes'][n])} | {above:.0f} | {api:.0f} | {own:.0f} |"
                )
    return [*lines, ""]


def sweep_section(blender):
    """The bake's cost against the frame count (the sweep of the Blender bake benchmark)."""
    lines = [
        SWEEP_HEADING,
        "",
        "![bake time against frame count](performance.png)",
        "",
        "50 objects, keys every 50 frames; total seconds of each contestant (median of "
        "interleaved rounds). Every curve is a straight line through the origin plus a "
        "fixed cost: the cost per frame does not grow with the frame count.",
        "",
        "| Blender | frames | bake s | mathutils s | floor s |",
        "|---|---|---|---|---|",
    ]
    for run in blender:
        for row in run.get("sweep", []):
            lines.append(
                f"| {_label(run)} | {row['frames']} | {row['bake']:.3f} | "
                f"{row['mathutils']:.3f} | {row['floor']:.3f} |"
            )
    return [*lines, ""]


FIT_HEADING = "## fit_keys: keys, bound and time per call"


def fit_section(fit):
    """The fit_keys rows of bench/python/bench_fit.py (fit.json), with its baseline's where the
    run kept one (another build of the module on the same data)."""
    lines = [FIT_HEADING, ""]
    if not fit:
        return [*lines, "not measured (build/bench/fit.json is missing)", ""]
    base = (fit.get("baseline") or {}).get("rows", {})
    lines += [
        "bench/python/bench_fit.py: bakes at quarter frames of 200 random quaternion keys one "
        "frame apart (fast: 0.2 to 0.6 rad a frame) and of 20 keys 10 frames apart (slow), in "
        "every representation, fitted at 0.01, 0.1 and 1 degree; median of the runs. `bound °`: "
        "the returned max_error, a bound at every time of the angle between the float32-stored "
        "curves and the slerp between samples (native/include/orientkit/fit.hpp)."
        + (" `baseline`: the same rows from the build the run was compared with." if base else ""),
        "",
        "| case @ tolerance ° | keys | bound ° | ms |"
        + (" baseline keys | baseline ms | time ratio |" if base else ""),
        "|---|---|---|---|" + ("---|---|---|" if base else ""),
    ]
    for name, r in fit["rows"].items():
        row = f"| {name} | {r['keys']} | {r['max_error_deg']:.4f} | {r['seconds'] * 1e3:.3f} |"
        if name in base:
            b = base[name]
            row += f" {b['keys']} | {b['seconds'] * 1e3:.3f} | {r['seconds'] / b['seconds']:.1f}× |"
        lines.append(row)
    if base:
        ratio = fit["total_seconds"] / fit["baseline"]["total_seconds"]
        lines += ["", f"All rows together: {ratio:.1f}× the baseline's time."]
    lines += fit_clip_rows(fit)
    lines += fit_minimum_rows(fit.get("minimum"))
    return [*lines, ""]


def fit_clip_rows(fit):
    """bench/python/bench_fit_clips.py's rows in fit.json (`clips`), with the baseline's."""
    rows = fit.get("clips")
    if not rows:
        return []
    base = (fit.get("baseline") or {}).get("clips", {})
    lines = [
        "",
        "### On the real captures: keys and fit time per curve",
        "",
        "bench/python/bench_fit_clips.py: every rotation curve of tests/realdata's captures (a "
        "BVH joint's channels as fixed angles, a trajectory as one quaternion curve; the bone's "
        "rest orientation left out), baked at quarter frames and fitted as the add-on's bake "
        "of dense keys fits them (the range ends required, keys 0.01 frame apart at least). "
        "Keys: keyframe points over all channels, as Blender counts them. ms per curve: the "
        "median over the runs of the fit's time divided by the curves."
        + (
            " Baseline: another build of the module (bench_fit.py --baseline), run on the same "
            "data just before this one; time ratio = this build's time / the baseline's (two "
            "runs minutes apart on a shared machine: single rows move by tens of percent)."
            if base
            else ""
        ),
        "",
        "| capture @ tolerance ° | curves | keys | bound ° | ms per curve |"
        + (" baseline keys | baseline ms | keys ratio | time ratio |" if base else ""),
        "|---|---|---|---|---|" + ("---|---|---|---|" if base else ""),
    ]
    ratios = []
    for name, r in rows.items():
        row = (
            f"| {name} | {r['curves']} | {r['keys']} | {r['max_error_deg']:.4f} "
            f"| {r['seconds_per_curve'] * 1e3:.2f} |"
        )
        if name in base:
            b = base[name]
            ratio = r["seconds_per_curve"] / b["seconds_per_curve"]
            ratios.append(ratio)
            row += (
                f" {b['keys']} | {b['seconds_per_curve'] * 1e3:.2f} | {r['keys'] / b['keys']:.2f}"
                f" | {ratio:.2f}× |"
            )
        lines.append(row)
    above = [
        f"{name} ({r['max_error_deg']:.4f}°)"
        for name, r in rows.items()
        if r["max_error_deg"] > float(name.rsplit("@", 1)[1]) * (1 + 1e-3)
    ]
    if above:
        lines += [
            "",
            "Bound above the tolerance: " + ", ".join(above) + ". The fit returns the bound of "
            "the curve it writes, above the tolerance only where no curve it may write comes "
            "within it: where the path passes (all but) exactly through gimbal lock, where every "
            "Euler curve must jump (native/include/orientkit/fit.hpp); where the path turns "
            "between two samples closer than the keys' minimum spacing (this bench keeps the "
            "quarter-frame times next to a capture's sample times, which the add-on's bake "
            "leaves out); or where float32 cannot store values or times finely enough.",
        ]
    if ratios:
        lines += [
            "",
            f"Fit time per curve against the baseline: median {statistics.median(ratios):.2f}×, "
            f"largest {max(ratios):.2f}× (target: at most 1.5×).",
        ]
    return lines


def fit_minimum_rows(minimum):
    """bench/python/bench_fit_minimum.py's rows in fit.json (`minimum`)."""
    if not minimum:
        return []
    rows = minimum["rows"]
    lines = [
        "",
        "### The greedy against the fewest keys",
        "",
        "bench/python/bench_fit_minimum.py: the first frames of a few curves of the captures; "
        "the minimum is a dynamic programme over the candidate key times (integer frames) whose "
        "feasibility test is the fit itself on each segment alone (one cubic segment, the bound "
        "at every time within the tolerance), trying from each key up to "
        f"{minimum['gap']} candidates past the last feasible one. greedy: fit_keys on the whole "
        "curve, as shipped.",
        "",
        "| capture @ tolerance ° | curves × frames | greedy keys | minimum keys "
        "| greedy / minimum |",
        "|---|---|---|---|---|",
    ]
    for name, r in rows.items():
        lines.append(
            f"| {name} | {r['curves']} × {r['frames']} | {r['greedy_keys']} | {r['minimum_keys']} "
            f"| {r['ratio']:.3f} |"
        )
    worst = max(r["ratio"] for r in rows.values())
    lines += ["", f"Largest greedy / minimum: {worst:.3f} (target: at most 1.15)."]
    return lines


def replace_target_rows(text, rows):
    """`text` (markdown) with each targets-table row of the same measure as one of `rows`
    replaced by that row (rows without such a line are left out)."""
    lines = text.split("\n")
    for t in rows:
        start = f"| {t['measure']} |"
        lines = [_target_row(t) if line.startswith(start) else line for line in lines]
    return "\n".join(lines)


def _sections(text):
    """`text` (markdown) as (heading, lines) per "## " section; the lines before the first
    have the heading None."""
    sections = [(None, [])]
    for line in text.rstrip("\n").split("\n"):
        if line.startswith("## "):
            sections.append((line, []))
        sections[-1][1].append(line)
    return sections


def keep_hand_sections(old, new):
    """`new` (markdown) with every "## " section of `old` that `new` has no heading of put back,
    after the section it followed in `old` (or at the end)."""
    ours = _sections(new)
    headings = {heading for heading, _ in ours}
    after = None
    for heading, lines in _sections(old):
        if heading is not None and heading not in headings:
            at = next((i for i, (h, _) in enumerate(ours) if h == after), len(ours) - 1)
            ours.insert(at + 1, (heading, [*lines]))
            headings.add(heading)
        after = heading
    out = []
    for _, lines in ours:
        if out and lines:  # one blank line before each heading
            while out and out[-1] == "":
                out.pop()
            out.append("")
        out += lines
    return "\n".join(out).rstrip("\n") + "\n"


def replace_section(text, heading, section):
    """`text` (markdown) with the section under `heading` (up to the next "## " heading)
    replaced by the lines `section`, or with them appended where there is no such section."""
    lines = text.rstrip("\n").split("\n")
    if heading in lines:
        start = lines.index(heading)
        end = next(
            (i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines)
        )
        lines[start:end] = section
    else:
        lines += ["", *section]
    return "\n".join(lines).rstrip("\n") + "\n"


LIVE_HEADING = "## Live slerp keys: edit latency and the refit of a file load"

# (row, what it measures, target p95 in ms)
LIVE_ROWS = (
    ("value", "one key of one bone turned (its four channels through RNA)", 16.0),
    ("moved", "one key of one bone moved by 1 to 3 frames", 16.0),
    ("inserted", "a key inserted on one bone (`keyframe_insert`)", 16.0),
    ("deleted", "a key deleted on one bone (`keyframe_delete`)", 16.0),
    ("shift_all", "every key of every bone moved by 3 frames", 50.0),
    ("unmanaged", "a key of an action that is not managed changed", 2.0),
    ("nothing", "an object moved (no action touched)", 2.0),
)
# The Euler rows' descriptions where they differ from the quaternion rows'.
LIVE_EULER_WHAT = {"value": "one key of one bone turned (20° added to each of its three angles)"}
LIVE_LOADS = (
    ("load_edited", "file load: every bone's keys edited without the add-on (all refitted)", 100.0),
    ("load_fitted", "file load: the fitted shot (nothing differs)", 100.0),
)


def _cell(values, part):
    return f"{values[part]:.2f}" if part in values else "—"


def load_live(directory):
    """bench/blender/live_bench.py's runs: live-blender.json (3.4) and live-bpy.json (5.3)."""
    runs = [load(directory / name) for name in ("live-blender.json", "live-bpy.json")]
    runs = [run for run in runs if run]
    return {"runs": runs} if runs else None


def live_section(live):
    """The markdown section of bench/blender/live_bench.py's runs."""
    lines = [LIVE_HEADING, ""]
    if not live:
        return [*lines, "not measured (build/bench/live-blender.json, live-bpy.json missing)", ""]
    shot = live["runs"][0]["shot"]
    lines += [
        "bench/blender/live_bench.py (`make bench-live`; `make bench-live-report` rewrites only "
        f"this section): issue 21's shot, an armature of {shot['bones']} quaternion pose bones "
        f"over frames 0-{shot['frames']}, BEZIER keys every {shot['key_step']} frames, Live on "
        "for every bone, beside one object whose action is not managed; the add-on installed "
        "from its zip. Each edit row is the time of the one `view_layer.update()` after the "
        "edit (the handler and Blender's own evaluation, its second pass included; the edit "
        "itself is not timed), over that many edits of bones chosen at random; the load rows "
        "time the load_post handler (its full refit) on the saved shot. The XYZ Euler rows: "
        "the same edits on the shot with XYZ Euler bones, each refit Slerp Keys' fit of the "
        "bone's animator keys (GENERATED keys written as needed). Targets: issue 21's, "
        "on the 95th percentile of the wall time. These are absolute times on a shared "
        "machine: the load average during each run is given, and a loaded machine stretches "
        "every row; the CPU time of the Blender process (`time.process_time`) is given beside "
        "them, which other jobs stretch much less. Live off: the same edits on the same shot "
        "with Live's handler out of the handlers, the time of Blender's own evaluation of the "
        "edit (the floor of the row); ours: the row's CPU median less that floor's, the "
        "handler's own work and the second evaluation pass its writes cause.",
        "",
        "| Blender | measure | median ms | p95 ms | target p95 | | CPU median / p95 ms | "
        "Live off: median / p95 ms (CPU median) | ours: CPU ms | refits |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in live["runs"]:
        label = _label(run)
        for rows, kind in ((run["edits"], ""), (run.get("euler_edits", {}), "XYZ Euler: ")):
            for name, what, target in LIVE_ROWS:
                r = rows.get(name)
                if r is None:
                    continue
                if kind:
                    what = LIVE_EULER_WHAT.get(name, what)
                floor = r.get("floor")
                off, ours = "—", "—"
                if floor:
                    off = (
                        f"{floor['median_ms']:.2f} / {floor['p95_ms']:.2f} "
                        f"({floor['cpu_median_ms']:.2f})"
                    )
                    ours = f"{r['cpu_median_ms'] - floor['cpu_median_ms']:.2f}"
                lines.append(
                    f"| {label} | {kind}{what} | {r['median_ms']:.2f} | {r['p95_ms']:.2f} | "
                    f"≤ {target:g} | {_mark(r['p95_ms'] <= target)} | {r['cpu_median_ms']:.2f} / "
                    f"{r['cpu_p95_ms']:.2f} | {off} | {ours} | {r['refits_per_edit']:.1f} |"
                )
        for name, what, target in LIVE_LOADS:
            r = run["load"].get(name)
            if r is None:
                continue
            lines.append(
                f"| {label} | {what} | {r['median_ms']:.2f} | {r['p95_ms']:.2f} | ≤ {target:g} | "
                f"{_mark(r['p95_ms'] <= target)} | {r['cpu_median_ms']:.2f} / "
                f"{r['cpu_p95_ms']:.2f} | — | — | {r['refits']:.0f} |"
            )
    breakdown = [
        (run, kind, name, r["breakdown"])
        for run in live["runs"]
        for rows, kind in ((run["edits"], ""), (run.get("euler_edits", {}), "XYZ Euler: "))
        for name, r in rows.items()
        if r.get("breakdown")
    ]
    if breakdown:
        lines += [
            "",
            "Where the CPU time of an update goes (ms, mean over more edits of the row, timed "
            "by wrapping the add-on's functions for those edits only): Blender's own evaluation "
            "(the update less the handler: its first pass and the second one the handler's "
            "writes cause), and of the handler: the managed owners and their F-curves found, "
            "the reads of every managed set's keys (foreach_get of co, handles and "
            "interpolation per F-curve: Blender has no call that reads the keys of several "
            "F-curves), the diff against the cache, the quaternion fit (packing and the one "
            "batched native slerp_keys call) and its writes, the Euler refit (its plan: the "
            "bake's sampling and the one batched native fit) and, of all of them, the native "
            "calls.",
            "",
            "| Blender | edit | update | Blender's evaluation | handler | owners | reads | diff "
            "| quaternion fit | writes | Euler refit (plan) | native |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        what = {name: w for name, w, _target in LIVE_ROWS}
        for run, kind, name, b in breakdown:
            cell = functools.partial(_cell, b)
            fitted = "—"
            if "fitted" in b:
                fitted = f"{b['fitted']:.2f} ({b.get('fitted plan', 0.0):.2f})"
            lines.append(
                f"| {_label(run)} | {kind}"
                f"{(LIVE_EULER_WHAT.get(name) if kind else None) or what.get(name, name)} | "
                f"{b['update']:.2f} | "
                f"{b['blender']:.2f} | {cell('handler')} | {cell('owners')} | {cell('reads')} | "
                f"{cell('diff')} | {cell('fit')} | {cell('writes')} | {fitted} | "
                f"{cell('native')} |"
            )
    lines += [
        "",
        "Euler keys: the same shot with XYZ Euler bones (the same keys as continuous Euler "
        "angles), Slerp Keys at each tolerance: the GENERATED keys it adds per bone beside the "
        "animator's keys, and the job's time (plan and write).",
        "",
        "| Blender | tolerance ° | GENERATED keys per bone: mean (fewest-most) | keys per bone "
        "| bound ° | s |",
        "|---|---|---|---|---|---|",
    ]
    for run in live["runs"]:
        for degrees, r in run.get("euler_keys", {}).items():
            bound = r["max_error_deg"]
            lines.append(
                f"| {_label(run)} | {degrees} | {r['generated_mean']:.1f} ({r['generated_min']}-"
                f"{r['generated_max']}) | {r['keys_per_bone']} | "
                + ("—" if bound is None else f"{bound:.4f}")
                + f" | {r['seconds']:.2f} |"
            )
    lines.append("")
    for run in live["runs"]:
        start, end = run.get("load_average"), run.get("load_average_end")
        if start:
            value = run["edits"].get("value", {})
            stretch = ""
            if value.get("cpu_median_ms"):
                ratio = value["median_ms"] / value["cpu_median_ms"]
                stretch = (
                    f"; the one-key edit's median wall time was {ratio:.1f}× its CPU time (the "
                    "process waited for a CPU the rest of the time)"
                )
            lines.append(
                f"- {_label(run)}: load average {start[0]:.1f} at the start, "
                + (f"{end[0]:.1f} at the end " if end else "")
                + f"({run.get('nproc', '?')} CPUs){stretch}."
                + _live_misses(run)
            )
    return [*lines, ""]


def _live_misses(run):
    """Why the run's missed edit rows missed: the rows whose CPU p95 (the process's own work)
    is within the target, missed by the wait for a CPU, and those whose CPU p95 is not."""
    waited, over = [], []
    for rows, kind in ((run["edits"], ""), (run.get("euler_edits", {}), "XYZ ")):
        for name, _what, target in LIVE_ROWS:
            r = rows.get(name)
            if r is None or r["p95_ms"] <= target:
                continue
            (waited if r["cpu_p95_ms"] <= target else over).append(
                f"{kind}{name} {r['cpu_p95_ms']:.1f}"
            )
    text = ""
    if waited:
        text += (
            " Missed on the wall time only (their CPU p95 in ms within the target): "
            + ", ".join(waited)
            + "."
        )
    if over:
        text += " Missed on the CPU time too (CPU p95 ms): " + ", ".join(over) + "."
    return text


def _adaptive_section(blender):
    lines = [
        "### Adaptive bake: the fewest keys within 0.01°",
        "",
        "`bake_rotation(method='SLERP', tolerance=0.01)` against the dense bake "
        "(`tolerance=0`, LINEAR keys at every frame), interleaved rounds on freshly built "
        "scenes. rig: 60 pose bones, quaternion keys every 10 frames (random turns of 0.2 to "
        "1.5 rad) over frames 0–10 000. demo: tools/demo_scenes.py's keyed originals (the "
        "aircraft's XYZ Euler keys at frames 1 and 25, the spinner's quaternion keys at 1 and "
        "25, the 4-bone tail's at 1, 9, 17 and 25). Keys: on the rotation F-curves after the "
        "bake; keyed: before it. Max error: the fit's max_error, a bound at every time of the "
        "angle between its curves as Blender stores them (float32) and the slerp between the "
        "samples (native/include/orientkit/fit.hpp). The adaptive bake samples 4 times per "
        "frame and fits natively (native/src/fit.cpp: one Hermite segment per key pair first, "
        "checked at the check times by sin²(θ/2) from a wedge product before its bound), and "
        "keeps its float32 key and handle buffers from planning, like the dense bake. Blender 3.4 "
        "ignores foreach_set on handle types, so there FREE handles are set key by key: its "
        "rig row gains less.",
        "",
        "| Blender | scene | owners | keyed keys | dense keys | adaptive keys | × fewer | dense s "
        "| adaptive s | × faster | max error ° |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in blender:
        for name, scene in run.get("adaptive", {}).items():
            d, a = scene["rows"]["dense"], scene["rows"]["adaptive"]
            lines.append(
                f"| {_label(run)} | {name} | {scene['owners']} | {scene['keys_keyed']} | "
                f"{d['keys']} | {a['keys']} | {d['keys'] / a['keys']:.2f} | {d['seconds']:.4f} "
                f"| {a['seconds']:.4f} | {d['seconds'] / a['seconds']:.2f} | "
                f"{a['max_error_deg']:.5f} |"
            )
    return [*lines, ""]


# --- Blender 5.3's own rotation-mode conversion ------------------------------------------------

CONVERT_HEADING = "## Blender 5.3: rotation-mode conversion against Blender's own"
CONVERT_FLOORS_HEADING = "## Blender 3.4: the conversion against its floor"

CONVERT_ROWS = {
    "builtin": "Blender `convert_rotation_mode(bake=False)` (Object / PoseBone)",
    "builtin_bake": "Blender `convert_rotation_mode(bake=True)` (Object / PoseBone)",
    "builtin_op": "Blender `anim.rotation_mode_convert(bake=False)`",
    "builtin_op_bake": "Blender `anim.rotation_mode_convert(bake=True)`",
    "orientkit": "orientkit `convert_rotation_mode(tolerance=0)`",
    "orientkit_default": "orientkit `convert_rotation_mode()` (its defaults)",
    "orientkit_default_1thread": "orientkit `convert_rotation_mode()`, one thread "
    "(ORIENTKIT_THREADS=1)",
    "orientkit_0.01": "orientkit `convert_rotation_mode(tolerance=0.01)`",
    "orientkit_plan": "orientkit tolerance=0, its planning only",
    "orientkit_default_plan": "orientkit at its defaults, its planning only",
    "orientkit_0.01_plan": "orientkit tolerance=0.01, its planning only",
    "floor_write": "floor: orientkit_default's keys written by Blender's API alone (its F-curves "
    "removed and made, keys, handles, rotation mode) in one REGISTER + UNDO operator call",
    "floor_write_bare": "floor: the same writes without the operator call",
    "floor_read": "floor: the source keys read, the foreach_get calls alone (co, handles, "
    "interpolation)",
}


def _deg(x):
    if x is None:
        return "—"
    return f"{x:.1e}" if x < 1e-3 else f"{x:.3g}"


def _span(values, fmt="{:.2f}"):
    """The smallest and the largest value as "lo–hi", or one value where they print alike."""
    lo, hi = fmt.format(min(values)), fmt.format(max(values))
    return lo if lo == hi else f"{lo}–{hi}"


def convert_section(convert):
    """The markdown section of bench/blender/convert_bench.py's results."""
    lines = [CONVERT_HEADING, ""]
    if convert is None:
        return [*lines, "not measured (build/bench/convert.json is missing)", ""]
    every = {**convert["cases"], **convert.get("target_cases", {})}
    first = next(iter(convert["cases"].values() or every.values()))
    frames = convert["key_frames"]
    tol = convert["tolerance_deg"]
    lines += [
        f"bench/blender/convert_bench.py in the bpy {convert['blender']} module (Python "
        f"{convert['python']}), the add-on installed from its zip. Every case: "
        f"{first['owners']} objects, or {first['owners']} pose bones of one armature, each "
        f"keyed with keyframe_insert (BEZIER, auto-clamped) at frames "
        f"{', '.join(f'{f:g}' for f in frames)}, the same keys for every contestant, and each "
        "contestant converts a freshly built scene. Keys: *random*, independent random unit "
        "quaternions (neighbours are often in opposite hemispheres, where Blender's "
        "channel-by-channel interpolation swings the long way round through short "
        f"quaternions); *walk*, a sign-continuous random walk of turns of "
        f"{0.3 * convert['walk_turn_rad']:.2g}–{convert['walk_turn_rad']:g} rad between keys "
        "(as Euler keys, the branch nearest the previous key's).",
        "",
        "What each writes (seen in its keys): Blender's bake=False converts the keyed values "
        "at the key frames only; bake=True keys every frame of the keyed range and converts "
        "those; both leave BEZIER keys with auto-clamped handles, and the operator "
        "`anim.rotation_mode_convert` does the same as the functions. orientkit at tolerance 0 "
        "writes a LINEAR key at every frame; at a tolerance, the BEZIER keys (FREE handles) its "
        "fit chooses, the key frames among them.",
        "",
        "Measured here, not taken from the add-on: before the conversion, the source F-curves "
        "as Blender evaluates them (FCurve.evaluate), as unit quaternions (float64 numpy); "
        "after it, the new F-curves at the same times, composed the same way (at every frame "
        "of the keyed scenes this reading is within "
        f"{_deg(max(c['depsgraph_deg'] for c in every.values()))}° of the scene's "
        "own evaluation, matrix_basis after frame_set). *at frames*: the "
        "largest angle between the two over every frame of the keyed range "
        f"({first['measured_frames']} per owner); *between frames*: the same at "
        f"{convert['between_per_frame']} times inside every frame interval (f + "
        f"{convert['fixed_offsets'][0]}, f + {convert['fixed_offsets'][1]} and random "
        f"offsets; {first['measured_between']} per owner), none within 0.01 frame of a time any "
        "contestant samples on (Blender's bake: the frames; orientkit: the frames and its "
        f"{convert['sampled_per_frame']} check times per frame). Keys: keyframe points on the "
        "owners' rotation F-curves afterwards. Time: median of "
        f"{convert['repeat']} interleaved rounds, wall clock, each call ending with the "
        "depsgraph update; × = the ratio to Blender's function with bake off / on in the same "
        "run. The *planning only* rows time `convert.plan_convert_rotation_mode` alone "
        "(reading the keys, sampling, converting, fitting; nothing written). The *floor* "
        "rows are what Blender's API costs at least for what orientkit's default writes and "
        "reads: its very keys (read back from a scene it converted, untimed) written with the "
        "fewest bpy calls (per ID one F-curve container; per owner FCurves.find and remove of "
        "each source F-curve, FCurves.new of each new one, keyframe_points.add, one foreach_set "
        "each of co, interpolation, both handle types and both handles, update(), the rotation "
        "mode) inside one bpy.ops call of a registered REGISTER + UNDO operator, as orientkit's "
        "own operator is called (bench/blender/api_floors.py), the same writes without the "
        "operator, and the bare foreach_get calls that read the source keys. Threads: "
        "Blender's conversion is single-threaded C; orientkit's native calls (the refinement, "
        "the conversion and the fit) run their owners on the machine's hardware threads "
        f"({convert.get('hardware_threads', '?')} here, at most one per 2048 samples; "
        "ORIENTKIT_THREADS sets the count, bit-identical results for any), so the one-thread "
        "row (ORIENTKIT_THREADS=1, what a farm running one Blender per core should set) is the "
        "like-for-like comparison. Run on "
        f"{convert['date']}, load average {convert['load_average'][0]:.2f} at its start (other "
        "jobs share the machine). `make bench` writes this section with the others; `make "
        "bench-convert-report` runs only this benchmark and rewrites only this section.",
        "",
    ]
    for name, case in convert["cases"].items():
        lines += _convert_table(name, case)
    for name, case in (convert.get("target_cases") or {}).items():
        frames = ", ".join(f"{f:g}" for f in case["key_frames"])
        lines += _convert_table(f"Target case, {name}", case, f" at frames {frames}")
    if convert.get("profile"):
        lines += _convert_profile(convert["profile"], convert.get("target_cases") or {})
    if convert["cases"]:
        lines += ["### Where orientkit loses, and why", ""]
        lines += [f"- {text}" for text in convert_losses(convert, tol)]
    return [*lines, ""]


def convert_floors_section(convert):
    """convert_bench.py --floors-only in Debian's Blender (convert-blender.json): on the target
    cases, orientkit_default against the floor of the same keys, where Blender has no
    conversion of its own to compare with."""
    lines = [CONVERT_FLOORS_HEADING, ""]
    if convert is None:
        return [*lines, "not measured (build/bench/convert-blender.json is missing)", ""]
    lines += [
        f"bench/blender/convert_bench.py --floors-only in Blender {convert['blender']} (Python "
        f"{convert['python']}; it has no rotation-mode conversion of its own), the add-on "
        "installed from its zip, the target cases of the section above: orientkit's "
        "`convert_rotation_mode()` at its defaults, its planning alone, and the floor: the "
        "keys it writes (read from a scene it converted) written by Blender's API alone in "
        "one call of a REGISTER + UNDO operator, and the source keys read by foreach_get alone. "
        f"Median of {convert['repeat']} interleaved rounds, each on a freshly built scene; "
        f"load average {convert['load_average'][0]:.2f} at the start.",
        "",
        "| case | orientkit ms | its planning ms | floor: write ms | the same without the "
        "operator call ms | floor: read ms | × the floor | µs per owner above the floor |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, case in (convert.get("target_cases") or {}).items():
        rows = case["rows"]
        mine = rows["orientkit_default"]["seconds"]
        floor = rows["floor_write"]["seconds"] + rows["floor_read"]["seconds"]
        lines.append(
            f"| {name} ({rows['orientkit_default']['keys']} keys) | {mine * 1e3:.2f} | "
            f"{rows['orientkit_default_plan']['seconds'] * 1e3:.2f} | "
            f"{rows['floor_write']['seconds'] * 1e3:.2f} | "
            f"{rows['floor_write_bare']['seconds'] * 1e3:.2f} | "
            f"{rows['floor_read']['seconds'] * 1e3:.2f} | {mine / floor:.2f} | "
            f"{(mine - floor) / case['owners'] * 1e6:.0f} |"
        )
    return [*lines, ""]


# The floor rows beside the conversion's breakdown: (label, row of the target case).
CONVERT_PROFILE_FLOORS = (
    ("API minimum of the keys read: foreach_get alone (floor_read)", "floor_read"),
    (
        "API minimum of the writes and the depsgraph update: floor_write_bare (no operator call)",
        "floor_write_bare",
    ),
    ("API minimum of the writes in one operator call: floor_write", "floor_write"),
)


def _convert_profile(profile, cases=None):
    """The per-owner breakdown of orientkit_default on the target cases (convert_bench.py's
    profile_case: cProfile's cumulative time of each span, one profiled round), then the
    floors of those cases per owner (their rows of `cases`, the timed rounds), if measured."""
    names = [n for n in profile if n != "load_average"]
    spans = list(profile[names[0]])
    lines = [
        "### Where orientkit_default's time goes, per owner (target cases)",
        "",
        "One round of the operator under cProfile (its cumulative time of each function, "
        "µs per owner; the spans nest: the native calls are inside the plan) and one without "
        "it, on freshly built scenes.",
        "",
        "| span | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for span in spans:
        cells = " | ".join(f"{profile[n][span] * 1e6:.0f}" for n in names)
        lines.append(f"| {span} | {cells} |")
    for label, key in CONVERT_PROFILE_FLOORS:
        rows = [(cases or {}).get(n, {}).get("rows", {}).get(key) for n in names]
        if all(rows):
            cells = " | ".join(
                f"{r['seconds'] / cases[n]['owners'] * 1e6:.0f}"
                for n, r in zip(names, rows, strict=True)
            )
            lines.append(f"| {label} | {cells} |")
    return [*lines, ""]


def _convert_table(name, case, keyed_at=""):
    lines = [
        f"### {name}: {case['owners']} {case['kind']}, {case['keys_keyed']} keys keyed{keyed_at}",
        "",
        "| contestant | keys | largest ° at frames | largest ° between frames | ms | "
        "× bake=False | × bake=True |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, r in case["rows"].items():
        keys = "—" if r["keys"] is None else str(r["keys"])
        lines.append(
            f"| {CONVERT_ROWS.get(key, key)} | {keys} | {_deg(r['frames_deg'])} | "
            f"{_deg(r['between_deg'])} | {r['seconds'] * 1e3:.2f} | {r['x_builtin']:.2f} | "
            f"{r['x_builtin_bake']:.2f} |"
        )
    return [*lines, ""]


def convert_losses(convert, tol):
    """Every measure on which an orientkit row does worse than Blender's own conversion, with
    the measured figures and the reason; then where it does better."""
    cases = convert["cases"]
    names = list(cases)

    def rows(key):
        return {name: case["rows"][key] for name, case in cases.items()}

    fit, dense = rows("orientkit_0.01"), rows("orientkit")
    bake, plain = rows("builtin_bake"), rows("builtin")
    out = []
    more = [n for n in names if fit[n]["keys"] > bake[n]["keys"]]
    text = (
        f"**Keys.** orientkit at {tol}° writes "
        f"{_span([fit[n]['keys'] / plain[n]['keys'] for n in names], '{:.1f}')}× the keys of "
        "bake=False, which converts only the keyed values (and is "
        f"{_span([plain[n]['between_deg'] for n in names], '{:.3g}')}° off between frames)."
    )
    if more:
        text += (
            " It writes more keys than bake=True in "
            + "; ".join(f"{n} ({fit[n]['keys']} vs {bake[n]['keys']})" for n in more)
            + ": its fit adds BEZIER keys until the curves are within the tolerance at every "
            "check time, and where the motion turns fast"
            + (
                " (random keys: neighbours half a turn and more apart, played the long way round "
                "through short quaternions)"
                if all(cases[n]["source_keys"] == "random" for n in more)
                else ""
            )
            + " one key per frame is not enough for that. bake=True writes one key per frame "
            "whatever the error: "
            + ", ".join(f"{_deg(bake[n]['between_deg'])}°" for n in more)
            + " off between frames there."
        )
    out.append(text)
    off = [n for n in names if fit[n]["between_deg"] > tol]
    if off:
        worse = [n for n in off if fit[n]["between_deg"] > bake[n]["between_deg"]]
        text = (
            f"**The tolerance between check times.** At {tol}° orientkit is off by more than "
            f"{tol}° between frames in "
            + "; ".join(f"{n} ({_deg(fit[n]['between_deg'])}°)" for n in off)
            + f": its fit checks the curves at {convert['sampled_per_frame']} times per frame "
            "only, and between those a BEZIER segment of fast motion bulges away from the "
            "motion unseen. The promise (within the tolerance at every time) does not hold off "
            "the check times."
        )
        if worse:
            text += " That is worse than bake=True's key per frame in " + "; ".join(
                f"{n} ({_deg(fit[n]['between_deg'])}° vs {_deg(bake[n]['between_deg'])}°)"
                for n in worse
            )
            text += "."
        out.append(text)
    at = [n for n in names if fit[n]["frames_deg"] > tol]
    if at:
        out.append(
            f"**At frames.** At {tol}° orientkit is "
            + "; ".join(f"{n} {_deg(fit[n]['frames_deg'])}°" for n in at)
            + " off at frames, which are check times of its fit: the fit measures its curves in "
            "float64, Blender stores keys and handles in float32."
        )
    linear = [n for n in names if dense[n]["between_deg"] > bake[n]["between_deg"]]
    if linear:
        out.append(
            "**Between frames at tolerance 0.** orientkit's LINEAR key per frame is further off "
            "between frames than bake=True's auto-clamped BEZIER key per frame in "
            + "; ".join(
                f"{n} ({_deg(dense[n]['between_deg'])}° vs {_deg(bake[n]['between_deg'])}°)"
                for n in linear
            )
            + ": each channel runs straight from frame to frame, with a kink at every frame, "
            "where the original channels curve; Blender's smooth BEZIER curve through the "
            "per-frame values follows them more closely there."
        )
    keys = ("orientkit", "orientkit_0.01")
    x_bake = {k: [cases[n]["rows"][k]["x_builtin_bake"] for n in names] for k in keys}
    x_plain = {k: [cases[n]["rows"][k]["x_builtin"] for n in names] for k in keys}
    share = {
        k: [
            100 * cases[n]["rows"][f"{k}_plan"]["seconds"] / cases[n]["rows"][k]["seconds"]
            for n in names
        ]
        for k in keys
    }
    if min(x_bake["orientkit"] + x_bake["orientkit_0.01"]) > 1:
        out.append(
            "**Time.** orientkit is slower in every case: tolerance 0 takes "
            f"{_span(x_bake['orientkit'], '{:.1f}')}× the time of bake=True "
            f"({_span(x_plain['orientkit'], '{:.0f}')}× bake=False), tolerance {tol}° "
            f"{_span(x_bake['orientkit_0.01'], '{:.1f}')}× "
            f"({_span(x_plain['orientkit_0.01'], '{:.0f}')}× bake=False; bake=False's "
            "milliseconds are the noisiest figure here). Its planning alone takes "
            f"{_span(share['orientkit'], '{:.0f}')}% of its time at tolerance 0 and "
            f"{_span(share['orientkit_0.01'], '{:.0f}')}% at {tol}°: it reads each source "
            "F-curve's keys with four foreach_get calls (co, both handles, interpolation"
            + _read_floor_text(cases)
            + "), samples Blender's curves from those keys natively, every owner in one call "
            f"(one sample per frame, {convert['sampled_per_frame']} per frame and the "
            "refinement's at a tolerance), converts them natively and, at a tolerance, fits "
            "the keys natively. The rest is writing the keys, the copy of every action it "
            "takes to put everything back if writing fails, and the operator call"
            + _write_floor_text(cases)
            + ". Blender's conversion runs in C, without the sub-frame samples and without the "
            "fit."
        )
    wins = [
        n
        for n in names
        if fit[n]["keys"] <= bake[n]["keys"] and fit[n]["between_deg"] < bake[n]["between_deg"]
    ]
    if wins:
        out.append(
            f"**Where it does not lose.** At {tol}° orientkit writes fewer keys than bake=True "
            "and stays closer to the motion between frames in "
            + "; ".join(
                f"{n} ({fit[n]['keys']} vs {bake[n]['keys']} keys, "
                f"{_deg(fit[n]['between_deg'])}° vs {_deg(bake[n]['between_deg'])}°)"
                for n in wins
            )
            + f"; at frames it stays within {tol}° in "
            f"{sum(fit[n]['frames_deg'] <= tol for n in names)} of {len(names)} cases (bake=True: "
            f"within {_deg(max(bake[n]['frames_deg'] for n in names))}°, it keys every frame)."
        )
    return out


def _read_floor_text(cases):
    """ ", those calls alone X–Y% of its planning at 0.01°" from the floor_read rows, if any."""
    shares = [
        100 * c["rows"]["floor_read"]["seconds"] / c["rows"]["orientkit_0.01_plan"]["seconds"]
        for c in cases.values()
        if "floor_read" in c["rows"]
    ]
    if not shares:
        return ""
    return f"; those calls alone are {_span(shares, '{:.1f}')}% of its planning at 0.01°"


def _write_floor_text(cases):
    """ " (the floor: ...)" from the floor_write rows, if any: the keys orientkit_default writes,
    written by Blender's API alone in one operator call, against orientkit_default."""
    x = [
        c["rows"]["floor_write"]["seconds"] / c["rows"]["orientkit_default"]["seconds"]
        for c in cases.values()
        if "floor_write" in c["rows"]
    ]
    if not x:
        return ""
    return (
        " (writing orientkit's default keys by Blender's API alone in one operator call, the "
        f"floor_write row, takes {_span([100 * v for v in x], '{:.0f}')}% of the default's "
        "time)"
    )


def plot(results, path):
    fig, (ax_total, ax_per) = plt.subplots(1, 2, figsize=(11, 4.2))
    colors = {"bake": "tab:blue", "mathutils": "tab:orange", "floor": "tab:green"}
    styles = ["-", "--"]
    for run, style in zip(results["blender"], styles, strict=False):
        sweep = run.get("sweep", [])
        if not sweep:
            continue
        frames = [row["frames"] for row in sweep]
        owners = sweep[0]["owners"]
        for name, color in colors.items():
            seconds = [row[name] for row in sweep]
            label = f"{name}, Blender {run['blender']}"
            ax_total.plot(frames, seconds, style, color=color, marker="o", label=label)
            per = [s / (f * owners) * 1e6 for s, f in zip(seconds, frames, strict=True)]
            ax_per.plot(frames, per, style, color=color, marker="o", label=label)
    ax_total.set_xlabel("frames baked (50 objects)")
    ax_total.set_ylabel("seconds")
    ax_total.set_title("total time grows linearly with the frame count")
    ax_total.set_xlim(left=0)
    ax_total.set_ylim(bottom=0)
    ax_per.set_xlabel("frames baked (50 objects)")
    ax_per.set_ylabel("µs per object-frame")
    ax_per.set_title("cost per object-frame")
    ax_per.set_xscale("log")
    ticks = sorted({row["frames"] for run in results["blender"] for row in run.get("sweep", [])})
    ax_per.set_xticks(ticks, [str(t) for t in ticks])
    ax_per.minorticks_off()
    ax_per.set_ylim(bottom=0)
    ax_total.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


# --only: the input (NAME.json in --dir, results.json's entry) -> its sections' headings and
# renderers.
ONLY = {
    "blender": ((BLENDER_HEADING, blender_section), (SWEEP_HEADING, sweep_section)),
    "convert": ((CONVERT_HEADING, convert_section),),
    "convert-blender": ((CONVERT_FLOORS_HEADING, convert_floors_section),),
    "fit": ((FIT_HEADING, fit_section),),
    "live": ((LIVE_HEADING, live_section),),
}
# Inputs read by a function of their own (several files): NAME -> loader(directory).
LOADERS = {"blender": blender_runs, "live": load_live}
# Inputs with rows in the targets tables: NAME -> the rows (replace_target_rows).
TARGET_ROWS = {
    "blender": lambda runs: blender_targets(runs) + adaptive_targets(runs),
    "convert": convert_targets,
}


def main():
    parser = argparse.ArgumentParser(prog="bench/report.py")
    parser.add_argument("--dir", type=Path, default=Path("build/bench"))
    parser.add_argument("--results", type=Path, required=True)
    parser.add_argument("--markdown", type=Path, required=True)
    parser.add_argument(
        "--plot", type=Path, help="required unless --only is given (then read with blender only)"
    )
    parser.add_argument(
        "--only",
        choices=sorted(ONLY),
        help="read only this input and rewrite only its section and results.json entry",
    )
    args = parser.parse_args()
    if args.only is not None:
        loader = LOADERS.get(args.only, lambda d: load(d / f"{args.only}.json"))
        data = loader(args.dir)
        if not data:
            parser.error(f"the inputs of {args.only} in {args.dir} are missing")
        results = load(args.results) or {}
        results[args.only] = data
        args.results.write_text(json.dumps(results, indent=1))
        text = args.markdown.read_text() if args.markdown.is_file() else ""
        for heading, render in ONLY[args.only]:
            text = replace_section(text, heading, render(data))
        if args.only in TARGET_ROWS:
            text = replace_target_rows(text, TARGET_ROWS[args.only](data))
        args.markdown.write_text(text)
        if args.only == "blender" and args.plot is not None:
            plot({"blender": data}, args.plot)
        print(f"wrote the {args.only} rows into {args.results} and {args.markdown}")
        return
    if args.plot is None:
        parser.error("--plot is required (unless --only is given)")
    cpp = cpp_rows(load(args.dir / "cpp.json"))
    py = load(args.dir / "python.json")
    blender = blender_runs(args.dir)
    results = {
        "machine": machine(),
        "cpp": cpp,
        "python": py,
        "blender": blender,
        "convert": load(args.dir / "convert.json"),
        "convert-blender": load(args.dir / "convert-blender.json"),
        "fit": load(args.dir / "fit.json"),
        "live": load_live(args.dir),
    }
    results["targets"] = targets(cpp, py, blender, results["convert"])
    results["adaptive_targets"] = adaptive_targets(blender)
    args.results.write_text(json.dumps(results, indent=1))
    old = args.markdown.read_text() if args.markdown.is_file() else ""
    args.markdown.write_text(keep_hand_sections(old, markdown(results)))
    plot(results, args.plot)
    for t in results["targets"] + results["adaptive_targets"]:
        print(f"{_mark(t['met']):14s} {t['measure']}: {t['measured']}")
    print(f"wrote {args.results}, {args.markdown}, {args.plot}")


if __name__ == "__main__":
    main()
