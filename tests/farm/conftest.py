"""Shared by the farm tests: a Blender on this suite's Blender script, `openjd run` of the
template, the CLI run directly, and the runs every test reads (the `farm` fixture, once per
chunk size of CHUNKS).

Environment (tools/farm.mk sets it): ORIENTKIT_FARM_LAUNCHER, `script` (ORIENTKIT_FARM_ZIP is
the legacy zip, run as cli.py) or `extension` (the extension zip, run as `blender -c
orientkit`); ORIENTKIT_FARM_DIR, an empty work folder; BLENDER, the Blender executable;
BLENDER_USER_*, Blender's user folders (where the zip is installed).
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
CHUNKS = (1, 4)  # files per task: one each, and all four (three shots, the corrupt file) in one
TOL = 1e-5  # radians: float32 storage plus float64 mathematics
FRAMES = np.arange(1, 25)  # every frame of the shots' keyed range 1-24


def env(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set (run through `make test-farm`)")
    return value


def launcher():
    value = env("ORIENTKIT_FARM_LAUNCHER")
    assert value in ("script", "extension"), value
    return value


def blender(*args):
    """Run this suite's Blender script; returns its standard output. The extension's Blender
    reads the saved preferences (where the extension is enabled); the script's starts from the
    factory settings, as the template runs it."""
    command = [env("BLENDER"), "-b", "--python-exit-code", "1"]
    if launcher() == "script":
        command.insert(2, "--factory-startup")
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


def cli_command(params):
    """The CLI's command line as the template's launcher runs it, before the job."""
    if params["Launcher"] == "extension":
        return [params["BlenderExecutable"], "-c", "orientkit"]
    return [params["BlenderExecutable"], "-b", "--factory-startup", "--python-exit-code", "1",
            "--python", params["CliScript"], "--"]  # fmt: skip


def task_statuses(log):
    """{the task's range of indices into Files: exit status} of the Process tasks in an
    `openjd run` log, in the order run."""
    found = re.findall(
        r"Index\(CHUNK\[INT\]\) = (\S+?)\n.*?exited with code: (-?\d+)", log, flags=re.DOTALL
    )
    return {indices: int(status) for indices, status in found}


def chunks(count, size):
    """The contiguous ranges of `count` indices, `size` each, as OpenJD writes them ("2-2" for
    the one index 2)."""
    starts = range(0, count, size)
    ends = [min(start + size, count) - 1 for start in starts]
    return [f"{a}-{b}" for a, b in zip(starts, ends, strict=True)]


def digests(folder):
    return {
        p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(Path(folder).iterdir())
    }


@pytest.fixture(scope="session")
def installed():
    """The add-on installed as the launcher needs it, and the shots: the generated ones and a
    corrupt file (a .blend header, then cut off)."""
    work = Path(env("ORIENTKIT_FARM_DIR"))
    shutil.rmtree(work, ignore_errors=True)
    shots = work / "shots"
    extension = ["--extension"] if launcher() == "extension" else []
    printed = blender(
        "setup", "--zip", env("ORIENTKIT_FARM_ZIP"), *extension, "--shots", shots, "--count", SHOTS
    )
    cli_script = re.search(r"^cli\.py: (.+)$", printed, flags=re.MULTILINE).group(1)
    good = sorted(str(p) for p in shots.glob("*.blend"))
    corrupt = shots / "zz_corrupt.blend"
    corrupt.write_bytes(Path(good[0]).read_bytes()[:3000])
    params = {
        "OutputDir": None,
        "Launcher": launcher(),
        "BlenderExecutable": env("BLENDER"),
        "Tolerance": "0",
    }
    if launcher() == "script":
        params["CliScript"] = cli_script
    run = {"work": work, "good": good, "corrupt": str(corrupt), "params": params}
    run["files"] = [*good, str(corrupt)]
    # The CLI run directly over the good shots, as a user runs it in one Blender: the oracle of
    # every farm run's outputs and records.
    direct = work / "direct"
    command = cli_command(params) + ["bake", *good, "--output-dir", str(direct), "--no-isolate"]
    command += ["--tolerance", "0", "--json", str(work / "direct.json")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    run["direct_records"] = json.loads((work / "direct.json").read_text())["files"]
    outputs = [str(direct / f"{Path(p).stem}.orientkit.blend") for p in good]
    run["direct_outputs"] = dump(outputs, work / "direct-outputs.json")
    run["inputs"] = dump(good, work / "inputs.json")
    return run


@pytest.fixture(scope="session", params=CHUNKS, ids=lambda k: f"k{k}")
def farm(request, installed):
    """The runs every test reads, with ChunkSize k: Process over the shots and the corrupt file,
    Summary alone, then the whole job again (Summary with its dependencies) over the good
    shots."""
    k = request.param
    shots = Path(installed["good"][0]).parent
    out = installed["work"] / f"out-k{k}"
    files, good = installed["files"], installed["good"]
    before = digests(shots)
    params = {**installed["params"], "Files": files, "OutputDir": str(out), "ChunkSize": k}
    run = {**installed, "k": k, "out": out, "params": params}
    run["process"] = openjd_run(params, "--step", "Process")
    run["summary"] = openjd_run(params, "--step", "Summary")
    run["summary_json"] = json.loads((out / "orientkit-summary.json").read_text())
    outputs = [str(out / f"{Path(p).stem}.orientkit.blend") for p in good]
    run["results"] = {p: (out / f"{Path(p).stem}.orientkit.json").read_text() for p in files}
    run["outputs"] = dump(outputs, installed["work"] / f"outputs-k{k}.json")
    again = {**params, "Files": good}
    run["again"] = openjd_run(again, "--step", "Summary", "--run-dependencies")
    run["again_summary"] = json.loads((out / "orientkit-summary.json").read_text())
    run["again_results"] = {p: (out / f"{Path(p).stem}.orientkit.json").read_text() for p in good}
    run["again_outputs"] = dump(outputs, installed["work"] / f"outputs-again-k{k}.json")
    run["shots_before"], run["shots_after"] = before, digests(shots)
    return run
