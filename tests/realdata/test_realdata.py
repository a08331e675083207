"""orientkit's promises on real captures, as numbers.

Reads $REALDATA_OUT/results.json (default build/realdata), written by analyze.py from what
Blender evaluated (blender_export.py); `make test-realdata` runs all three. Every angle is the
largest over the clip's bones (or object) and over the measured times: the capture's sample
frames, the other integer frames and sub-frames no check grid of the add-on contains. The
reference is the slerp path between the capture's original samples (analyze.py).
"""

import json
import os
import re
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import clips  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent.parent
OUT = Path(os.environ.get("REALDATA_OUT", ROOT / "build" / "realdata"))

# The same rotation read from the F-curves and from the depsgraph's float32 matrix_basis differs
# by up to 2.6e-5° on these clips (one float32 rounding of a matrix entry is 6e-8).
HARNESS_BOUND_DEG = 1e-4
# Blender stores keys and handles as float32 and evaluates F-curves in float32: one rounding of
# an angle near π is 1.2e-7 rad (7e-6°), three Euler channels and the curve's arithmetic a few
# times that. 0.0003° is ten times the F-curve/depsgraph difference above and still catches the
# 0.0004° overshoot of a 0.01° tolerance.
FLOAT32_MARGIN_DEG = 3e-4
# The default bake must hold the slerp path within this angle at every time on these clips.
DEFAULT_BOUND_DEG = 1.0
TOLERANCES = {
    "ok_tol_0.01": 0.01,
    "ok_tol_0.1": 0.1,
    "ok_tol_1": 1.0,
    "ok_tol_1.5": 1.5,
    "ok_tol_2": 2.0,
    "ok_tol_5": 5.0,
}
BVH_CLIPS = tuple(c.name for c in clips.CLIPS if c.kind == "bvh")
TRAJECTORY_CLIPS = tuple(c.name for c in clips.CLIPS if c.kind != "bvh")
CLIPS = BVH_CLIPS + TRAJECTORY_CLIPS
COMMON = ("ok_default", *TOLERANCES, "ok_convert", "ok_convert_tol_0.1")
# Every orientkit run of the export, as (clip, variant).
ORIENTKIT_RUNS = [(clip, name) for clip in BVH_CLIPS for name in COMMON + ("ok_default_wrapped",)]
ORIENTKIT_RUNS += [
    (clip, name) for clip in TRAJECTORY_CLIPS for name in COMMON + ("ok_clean_quaternions",)
]


def load_results():
    path = OUT / "results.json"
    if not path.is_file():
        raise RuntimeError(f"{path} is missing: run `make test-realdata`")
    return json.loads(path.read_text())


RESULTS = load_results()


def variant(clip, name):
    """The measures of one variant; a variant missing from the export is a failure."""
    found = RESULTS.get(clip, {}).get("variants", {})
    assert name in found, f"{clip}: variant {name} was not exported (see blender_export.py)"
    return found[name]


def worst(m):
    return max(m["at_samples"], m["between"])


def where(m):
    return f"worst {m['worst_owner']} at frame {m['worst_time']:.7g}"


# --- the harness measures what Blender plays, and the captures as they are ---


@pytest.mark.parametrize("clip", CLIPS)
def test_harness_fcurves_are_what_blender_plays(clip):
    found = RESULTS[clip]["variants"]
    assert found, f"{clip}: nothing exported"
    for name, m in found.items():
        assert m["depsgraph_vs_fcurves"] <= HARNESS_BOUND_DEG, name


@pytest.mark.parametrize("clip", BVH_CLIPS)
def test_harness_import_is_the_bvh_file(clip):
    # Blender keys rest⁻¹·R·rest per bone, which turns by the angle of the file's R.
    assert RESULTS[clip]["bvh_angle_mismatch"] <= 1e-3


@pytest.mark.parametrize("clip", TRAJECTORY_CLIPS)
def test_harness_import_is_the_trajectory_file(clip):
    assert RESULTS[clip]["keyed_frames_match"]
    assert variant(clip, "import")["at_samples"] <= FLOAT32_MARGIN_DEG


# --- never crash, always finish ---


@pytest.mark.parametrize(("clip", "name"), ORIENTKIT_RUNS)
def test_operator_finishes(clip, name):
    m = variant(clip, name)
    assert m["error"] is None and m["result"] == ["FINISHED"], (m["error"], m["reports"])


@pytest.mark.parametrize("clip", BVH_CLIPS)
def test_armature_in_object_mode_bakes_its_bones_or_says_how(clip):
    m = variant(clip, "ok_object_mode")
    baked = m["result"] == ["FINISHED"] and worst(m) <= DEFAULT_BOUND_DEG
    assert baked or re.search(r"pose mode", m["reports"], re.IGNORECASE), m["reports"]


# --- the default bake follows the slerp path at every time ---


@pytest.mark.parametrize("clip", CLIPS)
def test_default_bake_holds_the_slerp_path(clip):
    m = variant(clip, "ok_default")
    assert worst(m) <= DEFAULT_BOUND_DEG, where(m)


def test_default_bake_of_wrapped_channels_holds_the_slerp_path():
    m = variant("test2", "ok_default_wrapped")
    assert worst(m) <= DEFAULT_BOUND_DEG, where(m)


@pytest.mark.parametrize("name", ["ok_default", "ok_default_wrapped"])
def test_keep_spins_invents_no_full_turn(name):
    # keep_spins is on by default; test2's ±180° wraps between dense samples are no spins.
    assert variant("test2", name)["spin_intervals"] == 0


# --- a tolerance holds at every time, as Blender plays it ---


@pytest.mark.parametrize("clip", CLIPS)
@pytest.mark.parametrize("name", sorted(TOLERANCES))
def test_tolerance_holds_at_every_time(clip, name):
    m = variant(clip, name)
    assert worst(m) <= TOLERANCES[name] + FLOAT32_MARGIN_DEG, where(m)


# Captures keyed less than once a frame on average (the add-on's AUTO rule keeps their keys as an
# animator's: sampling.dense_keys): fr2_desk_orb has 2893 keys over 2965 frames, fr1_xyz_rgbdslam
# 788 over 797 (visual SLAM at just under 30 Hz). Their conversion follows what Blender played
# (test_convert_of_sign_flips_follows_the_shortest_path_or_warns covers it), not the slerp.
SPARSE_CLIPS = ("fr2_desk_orb", "fr1_xyz_rgbdslam")


@pytest.mark.parametrize("clip", [c for c in CLIPS if c not in SPARSE_CLIPS])
def test_convert_tolerance_holds_at_every_time(clip):
    # Captures are dense keys: with a tolerance the conversion follows the shortest path between
    # them, as the bake does (the sign flips of the trajectories included), not Blender's
    # per-channel in-betweens (the "to playback" column shows how far those are).
    m = variant(clip, "ok_convert_tol_0.1")
    assert worst(m) <= 0.1 + FLOAT32_MARGIN_DEG, where(m)


@pytest.mark.parametrize("clip", SPARSE_CLIPS)
def test_convert_tolerance_holds_against_the_playback_at_every_time(clip):
    # Keys less than once a frame are an animator's to the conversion: it keeps the motion
    # Blender played before it ran ("to playback") within its tolerance at every time, and
    # within the bound its report states everywhere: across a sign flip the channels pass near
    # zero norm and the normalised playback spins faster than keys 0.01 frame apart can follow
    # (the report warns of the flips and states that larger bound).
    m = variant(clip, "ok_convert_tol_0.1")
    found = re.search(r"largest error ([0-9.e+-]+)\u00b0", m["reports"])
    assert found, m["reports"]
    bound = float(found.group(1)) * 1.005  # the report's 3 significant digits
    assert max(m["at_samples"], m["played_between"]) <= bound + FLOAT32_MARGIN_DEG, where(m)
    if not re.search(r"warning.*sign flips", m["reports"], re.I):
        assert bound <= 0.1 * 1.005 + FLOAT32_MARGIN_DEG, m["reports"]


@pytest.mark.parametrize("clip", CLIPS)
def test_convert_keeps_the_samples(clip):
    # Tolerance 0 writes a key on every sample frame: exact there up to float32.
    assert variant(clip, "ok_convert")["at_samples"] <= FLOAT32_MARGIN_DEG


# --- dense data is reduced: fewer keys than Blender's decimate, no larger error ---


def matched(clip):
    """(orientkit's keys, decimate's keys) at no larger measured angle: decimate's margin (1°) is
    no bound on the angle it leaves (1.5° to 21° measured), so the comparison takes orientkit's
    largest tolerance whose measured angle is at most decimate's."""
    theirs = variant(clip, "decimate_1")
    ours = [variant(clip, name) for name in sorted(TOLERANCES, key=TOLERANCES.get)]
    within = [m for m in ours if worst(m) <= worst(theirs)]
    assert within, [worst(m) for m in ours]
    return within[-1]["keys"], theirs["keys"]


@pytest.mark.parametrize(
    "clip",
    ["test1", "test2", "test3", "mocapbank", "fr2_desk", "V102"]
    + ["cmu_01_01", "cmu_01_03", "boxing_toes"],
)
def test_fewer_keys_than_decimate_at_no_larger_error(clip):
    # Since each segment takes its own least-squares slopes (issue 22) also on the smooth clips,
    # where decimate's margin 1° had needed fewer keys than handles fixed by finite differences
    # (7878 against 6011 on test3, 496 against 418 on V102); on the captures of other sources
    # (Debian's assimp-testmodels) as on those.
    ours, theirs = matched(clip)
    assert ours < theirs


COMPARED = [f"{t:g}" for t in (0.1, 0.5, 1.0, 2.0)]


@pytest.mark.parametrize("tolerance", COMPARED)
@pytest.mark.parametrize("clip", CLIPS)
def test_no_more_keys_than_decimate_at_equal_measured_error(clip, tolerance):
    # analyze.matched(): decimate at the largest margin of its ladder whose angle, measured at
    # every time (against the slerp, or against its own input where the import's playback is
    # not within the tolerance of the slerp), is within the tolerance; orientkit's bake at the
    # tolerance, measured against the slerp. Where no margin is within, decimate cannot reach
    # the tolerance at the margins tried and orientkit, within it, has nothing to beat.
    row = RESULTS[clip]["matched"][tolerance]
    assert row["angle"] <= row["tolerance"] + FLOAT32_MARGIN_DEG
    theirs = row["decimate"]
    if theirs is None:
        assert all(d["angle"] > row["tolerance"] for d in row["ladder"]), row["ladder"]
        return
    assert row["keys"] <= theirs["keys"], row


@pytest.mark.parametrize("clip", CLIPS)
def test_tolerance_1_holds_where_decimates_margin_1_does_not(clip):
    ours, theirs = variant(clip, "ok_tol_1"), variant(clip, "decimate_1")
    assert worst(ours) <= 1.0 + FLOAT32_MARGIN_DEG < worst(theirs)


# --- sign-flipped quaternion keys ---


@pytest.mark.parametrize("clip", TRAJECTORY_CLIPS)
@pytest.mark.parametrize("name", ["ok_convert", "ok_convert_tol_0.1"])
def test_convert_of_sign_flips_follows_the_shortest_path_or_warns(clip, name):
    m = variant(clip, name)
    bound = 0.1 + FLOAT32_MARGIN_DEG if name.endswith("0.1") else DEFAULT_BOUND_DEG
    warned = re.search(r"warning.*(flip|sign|clean_quaternions)", m["reports"], re.I)
    assert worst(m) <= bound or warned, (where(m), worst(m), m["reports"])


@pytest.mark.parametrize("clip", TRAJECTORY_CLIPS)
def test_clean_quaternions_reports_the_flips_it_fixed(clip):
    m = variant(clip, "ok_clean_quaternions")
    match = re.search(r"(\d+)\s+(?:sign\s+)?flips?", m["reports"])
    assert match, m["reports"]
    assert int(match.group(1)) == RESULTS[clip]["sign_flips"]
