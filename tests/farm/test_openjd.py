"""farm/openjd/orientkit-batch.yaml run by openjd-cli (`openjd run`, a local session: what a
farm's worker runs for each task) with the add-on installed as its launcher needs it, over a
folder of generated shots and one corrupt file, one file per task and all four in one task
(conftest.py's `farm` runs). The baked keys are checked against scipy's Slerp, an oracle
independent of orientkit, and value for value against the CLI run directly; each file's result
against the direct run's record.
"""

import importlib.util
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import (
    FRAMES,
    OPENJD,
    ROOT,
    SHOTS,
    TEMPLATE,
    TOL,
    chunks,
    openjd_run,
    task_statuses,
)
from scipy.spatial.transform import Rotation, Slerp


def test_template_passes_openjd_check():
    done = subprocess.run(
        [str(OPENJD), "check", str(TEMPLATE)], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "passes validation checks" in done.stdout


def test_the_corrupt_file_fails_alone_with_do_not_retry(farm):
    # The corrupt file is the last of Files: its task (alone, or with the three shots) exits 3,
    # do not retry; every other task exits 0; every shot is written either way.
    status, log = farm["process"]
    assert status != 0
    ranges = chunks(len(farm["files"]), farm["k"])
    assert task_statuses(log) == {r: 3 if r == ranges[-1] else 0 for r in ranges}, log
    record = json.loads(farm["results"][farm["corrupt"]])["files"]
    assert len(record) == 1
    assert record[0]["ok"] is False and record[0]["retry"] is False
    # Blender 3.4 quotes the path with ' and 4.3 with ".
    assert record[0]["error"].startswith("cannot open: Error: Loading ")
    assert farm["corrupt"] in record[0]["error"]
    assert "summary" not in record[0]
    written = sorted(p.name for p in farm["out"].glob("*.blend"))
    assert written == [f"shot_{n:02d}.orientkit.blend" for n in range(SHOTS)]


def test_the_summary_gathers_every_result_with_the_same_contract(farm):
    status, log = farm["summary"]
    assert status != 0
    assert (
        "exited with code: 3" in log and "openjd_fail: 1 of 4 files failed for their input" in log
    )
    summary = farm["summary_json"]
    assert summary["job"] == "bake" and summary["failed"] == 1
    assert [r["file"] for r in summary["files"]] == farm["files"]
    assert [r["ok"] for r in summary["files"]] == [True] * SHOTS + [False]
    for record, path in zip(summary["files"], farm["files"], strict=True):
        assert record == json.loads(farm["results"][path])["files"][0]
    for record in summary["files"][:SHOTS]:
        assert record["summary"]["owners"] == ["Euler", "Quat"]
        assert record["summary"]["keys_written"] == len(FRAMES) * (4 + 3)
        assert record["summary"]["skipped"] == ["Bare: no rotation keys"]


def orientations(mode, channels):
    """Rotations from (channel, time) values: [w, x, y, z] or Blender's XYZ Euler
    (R = Rz Ry Rx, scipy's extrinsic "xyz")."""
    values = np.asarray(channels, dtype=np.float64).T
    if mode == "QUATERNION":
        return Rotation.from_quat(values[:, [1, 2, 3, 0]])  # scipy is [x, y, z, w]
    assert mode == "XYZ", mode
    return Rotation.from_euler("xyz", values)


def channel_keys(obj):
    """(frames, values per channel, interpolations) of an object's rotation F-curves."""
    curves = obj["fcurves"]
    frames = [np.array([k[0] for k in c["keys"]]) for c in curves]
    for other in frames[1:]:
        np.testing.assert_array_equal(other, frames[0])
    values = [[k[1] for k in c["keys"]] for c in curves]
    modes = {k[2] for c in curves for k in c["keys"]}
    return frames[0], values, modes


def test_baked_keys_are_slerp_at_every_frame(farm):
    for path in farm["good"]:
        output = str(farm["out"] / f"{Path(path).stem}.orientkit.blend")
        for name, channels in (("Quat", 4), ("Euler", 3)):
            source, baked = farm["inputs"][path][name], farm["outputs"][output][name]
            assert baked["mode"] == source["mode"]
            key_frames, key_values, _ = channel_keys(source)
            frames, values, modes = channel_keys(baked)
            assert len(baked["fcurves"]) == channels
            np.testing.assert_array_equal(frames, FRAMES)
            assert modes == {"LINEAR"}
            expected = Slerp(key_frames, orientations(source["mode"], key_values))(FRAMES)
            error = (expected.inv() * orientations(baked["mode"], values)).magnitude()
            assert error.max() < TOL, (path, name, error.max())
            if baked["mode"] == "QUATERNION":
                np.testing.assert_allclose(np.linalg.norm(values, axis=0), 1.0, atol=TOL)
        assert farm["outputs"][output]["Bare"]["fcurves"] == []


def test_outputs_and_records_are_the_cli_run_directly(farm):
    # Each shot's keys, value for value, and its result record, as the CLI run directly in one
    # Blender over the three shots wrote them (only the output's folder differs).
    for path, direct in zip(farm["good"], farm["direct_records"], strict=True):
        stem = Path(path).stem
        output = str(farm["out"] / f"{stem}.orientkit.blend")
        direct_output = direct["output"]
        assert Path(direct_output).name == f"{stem}.orientkit.blend"
        assert farm["outputs"][output] == farm["direct_outputs"][direct_output], path
        record = json.loads(farm["results"][path])
        assert record == {"job": "bake", "files": [{**direct, "output": output}], "failed": 0}


def test_a_rerun_writes_the_same_outputs_and_never_the_inputs(farm):
    status, log = farm["again"]
    assert status == 0, log
    assert task_statuses(log) == {r: 0 for r in chunks(SHOTS, farm["k"])}
    assert farm["again_summary"]["failed"] == 0
    assert [r["file"] for r in farm["again_summary"]["files"]] == farm["good"]
    # The same records, and the same keys in the saved files (Blender's .blend bytes differ
    # from save to save: they hold the memory addresses of the writing process).
    assert farm["again_results"] == {p: farm["results"][p] for p in farm["good"]}
    assert farm["again_outputs"] == farm["outputs"]
    assert farm["shots_after"] == farm["shots_before"]
    assert sorted(farm["shots_after"]) == [
        *(Path(p).name for p in farm["good"]),
        "zz_corrupt.blend",
    ]


def test_two_inputs_with_one_name_are_bad_input(farm, tmp_path):
    # Two folders' shot_00.blend write one result: the summary names the one whose result was
    # written over, as bad input.
    first, other = Path(farm["good"][0]), tmp_path / "other" / "shot_00.blend"
    result = {"job": "bake", "files": [{"file": str(other), "ok": True}], "failed": 0}
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "shot_00.orientkit.json").write_text(json.dumps(result))
    params = {**farm["params"], "Files": [str(first)], "OutputDir": str(tmp_path / "out")}
    status, log = openjd_run(params, "--step", "Summary")
    assert status != 0 and "exited with code: 3" in log, log
    record = json.loads((tmp_path / "out" / "orientkit-summary.json").read_text())["files"][0]
    assert record["file"] == str(first) and record["ok"] is False and record["retry"] is False
    assert record["error"].endswith(f"is the result of {other}: two inputs named shot_00")


def load_cli():
    spec = importlib.util.spec_from_file_location("orientkit_cli", ROOT / "addon" / "cli.py")
    cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cli)
    return cli


@pytest.mark.parametrize(
    ("records", "status"),
    [
        ([], 0),
        ([{"ok": True}], 0),
        ([{"ok": True}, {"ok": False, "retry": False}], 3),
        ([{"ok": False, "retry": False}, {"ok": False, "retry": True}], 1),
        ([{"ok": False, "retry": True}], 1),
        ([{"ok": False}], 1),  # a record that does not say: a retry may succeed
    ],
)
def test_exit_status_of_records(records, status):
    assert load_cli().exit_status(records) == status
