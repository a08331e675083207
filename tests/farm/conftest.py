"""Shared by the farm tests: Debian's Blender on this suite's Blender script, `openjd run` of
the template, and the runs every test reads (the `farm` fixture).

Environment (tools/farm.mk sets it): ORIENTKIT_FARM_ZIP, the legacy zip; ORIENTKIT_FARM_DIR, an
empty work folder; BLENDER, the Blender executable; BLENDER_USER_*, Blender's user folders
(where the zip is installed).
"""

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
TEMPLATE = ROOT / "farm" / "openjd" / "orientkit-batch.yaml"
OPENJD = Path(sys.executable).with_name("openjd")
BLENDER_SIDE = Path(__file__).with_name("blender_side.py")
SHOTS = 3
TOL = 1e-5  # radians: float32 storage plus float64 mathematics
FRAMES = np.arange(1, 25)  # every frame of the shots' keyed range 1-24


def env(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set (run through `make test-farm`)")
    return value


def blender(*args):
    """Run this suite's Blender script; returns its standard output."""
    command = [env("BLENDER"), "-b", "--factory-startup", "--python-exit-code", "1"]
    command += ["--python", str(BLENDER_SIDE), "--", *map(str, args)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def dump(files, out):
    blender("dump", "--json", out, *files)
    return json.loads(Path(out).read_text())


def openjd_run(params, *options):
    """`openjd run` of the template; returns (exit status, log)."""
    command = [str(OPENJD), "run", str(TEMPLATE), "-p", json.dumps(params), *options]
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, check=False)
    return done.returncode, done.stdout + done.stderr


def task_statuses(log):
    """{file: exit status} of the Process tasks in an `openjd run` log, in the order run."""
    found = re.findall(r"File\(PATH\) = (.+?)\n.*?exited with code: (-?\d+)", log, flags=re.DOTALL)
    return {path: int(status) for path, status in found}


def digests(folder):
    return {
        p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(Path(folder).iterdir())
    }


@pytest.fixture(scope="session")
def farm():
    """The runs every test reads: Process over the shots and the corrupt file, Summary alone,
    then the whole job again (Summary with its dependencies) over the good shots."""
    work = Path(env("ORIENTKIT_FARM_DIR"))
    shutil.rmtree(work, ignore_errors=True)
    shots, out = work / "shots", work / "out"
    printed = blender(
        "setup", "--zip", env("ORIENTKIT_FARM_ZIP"), "--shots", shots, "--count", SHOTS
    )
    cli_script = re.search(r"^cli\.py: (.+)$", printed, flags=re.MULTILINE).group(1)
    good = sorted(str(p) for p in shots.glob("*.blend"))
    corrupt = shots / "zz_corrupt.blend"  # a .blend header, then cut off
    corrupt.write_bytes(Path(good[0]).read_bytes()[:3000])
    files = [*good, str(corrupt)]
    before = digests(shots)
    params = {
        "Files": files,
        "OutputDir": str(out),
        "CliScript": cli_script,
        "BlenderExecutable": env("BLENDER"),
        "Tolerance": "0",
    }
    run = {"files": files, "good": good, "corrupt": str(corrupt), "out": out, "params": params}
    run["process"] = openjd_run(params, "--step", "Process")
    run["summary"] = openjd_run(params, "--step", "Summary")
    run["summary_json"] = json.loads((out / "orientkit-summary.json").read_text())
    outputs = [str(out / f"{Path(p).stem}.orientkit.blend") for p in good]
    run["results"] = {p: (out / f"{Path(p).stem}.orientkit.json").read_text() for p in files}
    run["inputs"] = dump(good, work / "inputs.json")
    run["outputs"] = dump(outputs, work / "outputs.json")
    again = {**params, "Files": good}
    run["again"] = openjd_run(again, "--step", "Summary", "--run-dependencies")
    run["again_summary"] = json.loads((out / "orientkit-summary.json").read_text())
    run["again_results"] = {p: (out / f"{Path(p).stem}.orientkit.json").read_text() for p in good}
    run["again_outputs"] = dump(outputs, work / "outputs-again.json")
    run["shots_before"], run["shots_after"] = before, digests(shots)
    return run
