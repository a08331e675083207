"""farm/flamenco/orientkit-batch.js compiled under Node by flamenco_harness.js (the Manager's
job compiler API: author.Task/author.Command, path, JOB_TYPE and compileJob), for a folder of
files. This checks the compiled job, not a running Manager: the tasks and commands it authors,
its settings against the OpenJD template's parameters, and, run as a Worker's `exec` runs them
(the Manager's {blender} variable replaced by Debian's Blender), the compiled commands' exit
statuses and outputs against the OpenJD run's.
"""

import json
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, TEMPLATE, dump, env

JOB_TYPE_SCRIPT = ROOT / "farm" / "flamenco" / "orientkit-batch.js"
HARNESS = Path(__file__).with_name("flamenco_harness.js")

# The OpenJD template's job parameters and the Flamenco settings that mean the same.
SAME = {
    "Files": "files",
    "OutputDir": "output_dir",
    "Launcher": "launcher",
    "CliScript": "cli_script",
    "ChunkSize": "chunk_size",
    "BlenderExecutable": "blender",
    "Operation": "operation",
    "Objects": "objects",
    "Bones": "bones",
    "Method": "method",
    "Tolerance": "tolerance",
    "Step": "step",
    "FrameStart": "frame_start",
    "FrameEnd": "frame_end",
    "OriginalKeys": "original_keys",
    "Timing": "timing",
    "KeepOriginal": "keep_original",
    "KeepSpins": "keep_spins",
    "Mode": "mode",
    "KeepScale": "keep_scale",
    "ScaleTolerance": "scale_tolerance",
    "ParentInverse": "parent_inverse",
    "CustomMatrices": "custom_matrices",
    "Animated": "animated",
}


def node():
    found = shutil.which("node") or shutil.which("nodejs")
    assert found, "Node.js is not installed (make deps installs Debian's nodejs)"
    return found


def compile_job(tmp_path, settings):
    """(exit status, compiled job) of the harness for a job with these settings."""
    submitted = tmp_path / "job.json"
    submitted.write_text(json.dumps({"name": "shots", "settings": settings}))
    done = subprocess.run(
        [node(), str(HARNESS), str(JOB_TYPE_SCRIPT), str(submitted)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.stderr == "", done.stderr
    return done.returncode, json.loads(done.stdout)


SCRIPT = ["-b", "--factory-startup", "--python-exit-code", "1", "--python"]


def base_args(launcher, operation, paths, out):
    """The arguments of a task over `paths`: `launcher` is ["-c", "orientkit"] or the script's
    path."""
    start = launcher if isinstance(launcher, list) else [*SCRIPT, launcher, "--"]
    return [*start, operation, *paths, "--output-dir", out, "--json-dir", out, "--no-isolate"]


# Every option left at its default: no flag (the CLI holds the defaults).
DEFAULT_OPTIONS = ["--bones", "all"]


def test_settings_are_the_openjd_parameters(tmp_path):
    status, compiled = compile_job(
        tmp_path, {"files": "/a.blend", "output_dir": "/o", "cli_script": "/c"}
    )
    assert status == 0, compiled
    settings = {s["key"]: s for s in compiled["jobType"]["settings"]}
    parameters = {
        p["name"]: p for p in yaml.safe_load(TEMPLATE.read_text())["parameterDefinitions"]
    }
    assert sorted(SAME) == sorted(parameters)
    assert sorted(SAME.values()) == sorted(settings)
    for name, key in SAME.items():
        parameter, setting = parameters[name], settings[key]
        if key == "blender":  # the Manager's variable naming the Workers' Blender
            assert (parameter["default"], setting["default"]) == ("blender", "{blender}")
        elif "default" in parameter:
            assert setting["default"] == parameter["default"], key
        else:
            assert setting["required"] is True, key
        assert setting.get("choices") == parameter.get("allowedValues"), key


def test_one_task_per_file_of_a_folder(farm, tmp_path):
    files = farm["files"]  # the generated shots and the corrupt file, in folder order
    settings = {
        "files": ";".join(files),
        "output_dir": "/farm/out",
        "launcher": "script",
        "cli_script": "/addons/orientkit/cli.py",
        "operation": "bake",
        "method": "SQUAD",
        "tolerance": "0",
        "frame_start": "3",
        "objects": "",
        "keep_original": False,
        "keep_spins": True,
    }
    status, compiled = compile_job(tmp_path, settings)
    assert status == 0, compiled
    tasks = compiled["tasks"]
    assert [t["name"] for t in tasks] == [f"bake {Path(p).stem}" for p in files]
    for task, path in zip(tasks, files, strict=True):
        assert task["type"] == "blender" and task["dependencies"] == []
        assert len(task["commands"]) == 1
        command = task["commands"][0]
        assert command["name"] == "exec"
        assert command["parameters"]["exe"] == "{blender}"
        expected = base_args("/addons/orientkit/cli.py", "bake", [path], "/farm/out")
        expected += DEFAULT_OPTIONS + ["--method", "SQUAD", "--tolerance", "0"]
        expected += ["--frame-start", "3", "--no-keep-original"]
        assert command["parameters"]["args"] == expected


def test_settings_left_out_take_their_defaults(tmp_path):
    # The launcher's default is the extension; one file per task.
    required = {"files": " /s/a.blend ; /s/b.blend ;", "output_dir": "/o"}
    status, compiled = compile_job(tmp_path, required)
    assert status == 0, compiled
    assert [t["commands"][0]["parameters"]["args"] for t in compiled["tasks"]] == [
        base_args(["-c", "orientkit"], "bake", ["/s/a.blend"], "/o") + DEFAULT_OPTIONS,
        base_args(["-c", "orientkit"], "bake", ["/s/b.blend"], "/o") + DEFAULT_OPTIONS,
    ]
    for key in required:
        status, compiled = compile_job(tmp_path, {k: v for k, v in required.items() if k != key})
        assert (status, compiled["error"]) == (1, f'setting "{key}" is required')
    status, compiled = compile_job(tmp_path, {**required, "launcher": "script"})
    assert (status, compiled["error"]) == (
        1,
        'setting "cli_script" is required by the script launcher',
    )


@pytest.mark.parametrize("size", [1, 2, 3, 4, 5])
def test_chunks_of_files_per_task(tmp_path, size):
    # Files in their order, `size` per task (the last one the rest), each chunk one command.
    files = [f"/s/shot_{n}.blend" for n in range(4)]
    settings = {"files": ";".join(files), "output_dir": "/o", "chunk_size": size}
    status, compiled = compile_job(tmp_path, settings)
    assert status == 0, compiled
    groups = [files[i : i + size] for i in range(0, len(files), size)]
    names = [
        f"bake {Path(g[0]).stem}" + (f"..{Path(g[-1]).stem}" if len(g) > 1 else "") for g in groups
    ]
    assert [t["name"] for t in compiled["tasks"]] == names
    assert [t["commands"][0]["parameters"]["args"] for t in compiled["tasks"]] == [
        base_args(["-c", "orientkit"], "bake", g, "/o") + DEFAULT_OPTIONS for g in groups
    ]


@pytest.mark.parametrize("size", [0, -1, 1.5, "two"])
def test_a_chunk_size_below_one_is_refused(tmp_path, size):
    status, compiled = compile_job(
        tmp_path, {"files": "/a.blend", "output_dir": "/o", "chunk_size": size}
    )
    assert status == 1 and compiled["error"].startswith('setting "chunk_size" is'), compiled


@pytest.mark.parametrize(
    ("files", "error"),
    [
        ("/a/shot.blend;/b/shot.blend", "/a/shot.blend and /b/shot.blend would write one output"),
        (" ; ", "no .blend files in the files setting"),
    ],
)
def test_files_that_cannot_make_a_job_are_refused(tmp_path, files, error):
    status, compiled = compile_job(
        tmp_path, {"files": files, "output_dir": "/o", "cli_script": "/c"}
    )
    assert status == 1
    assert compiled["error"].startswith(error), compiled
    assert "tasks" not in compiled


def test_compiled_commands_run_as_the_openjd_tasks(farm, tmp_path):
    # The settings of the OpenJD run, compiled and run as a Worker runs `exec`, over a shot and
    # the corrupt file (at k 4 one task over both): the same exit statuses, and the shot's keys
    # and result as the OpenJD run wrote them.
    out = tmp_path / "out"
    good, corrupt = farm["good"][0], farm["corrupt"]
    params = farm["params"]
    settings = {
        "files": f"{good};{corrupt}",
        "output_dir": str(out),
        "launcher": params["Launcher"],
        "cli_script": params.get("CliScript", ""),
        "chunk_size": farm["k"],
        "tolerance": "0",
    }
    status, compiled = compile_job(tmp_path, settings)
    assert status == 0, compiled
    statuses = []
    for task in compiled["tasks"]:
        parameters = task["commands"][0]["parameters"]
        exe = parameters["exe"].replace("{blender}", env("BLENDER"))
        done = subprocess.run(
            [exe, *parameters["args"]], capture_output=True, timeout=600, check=False
        )
        statuses.append(done.returncode)
    assert statuses == ([0, 3] if farm["k"] == 1 else [3])
    output = str(out / f"{Path(good).stem}.orientkit.blend")
    openjd_output = str(farm["out"] / f"{Path(good).stem}.orientkit.blend")
    assert dump([output], tmp_path / "flamenco.json")[output] == farm["outputs"][openjd_output]
    result = json.loads((out / f"{Path(good).stem}.orientkit.json").read_text())
    expected = json.loads(farm["results"][good])
    expected["files"][0]["output"] = output
    assert result == expected
    record = json.loads((out / "zz_corrupt.orientkit.json").read_text())["files"][0]
    assert (record["ok"], record["retry"]) == (False, False)
