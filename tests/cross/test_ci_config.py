"""The hosted release build's configuration, checked here where it cannot run: the workflows
against GitHub's workflow schema (check-jsonschema's vendored copy) and through actionlint
(runner labels GitHub still offers, actions at versions whose runtime is not deprecated, their
inputs, expressions), and the builds cibuildwheel selects from pyproject.toml for each
platform, and in wheels.yml's second, Linux-only run for the cp312-abi3 wheel."""

import importlib.util
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent

PYTHONS = ["cp311", "cp313", "cp314"]
PLATFORMS = {
    "linux": ["manylinux_x86_64", "manylinux_aarch64"],
    "macos": ["macosx_x86_64", "macosx_arm64"],
    "windows": ["win_amd64"],
}
IDENTIFIERS = {
    system: [f"{py}-{arch}" for py in PYTHONS for arch in archs]
    for system, archs in PLATFORMS.items()
}


WORKFLOWS = sorted((ROOT / ".github" / "workflows").glob("*.yml"))


def test_the_release_and_wheel_workflows_are_there():
    assert [w.name for w in WORKFLOWS] == ["release.yml", "wheels.yml"]


@pytest.mark.parametrize("workflow", WORKFLOWS, ids=lambda w: w.name)
def test_workflow_matches_the_github_workflow_schema(workflow):
    result = subprocess.run(
        [BIN / "check-jsonschema", "--builtin-schema", "vendor.github-workflows", workflow],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_actionlint_finds_nothing():
    # actionlint's own checks only: shellcheck and pyflakes, which it would run on the `run:`
    # scripts when found on PATH, are off, so the result does not depend on what this machine
    # happens to have installed.
    result = subprocess.run(
        [BIN / "actionlint", "-no-color", "-shellcheck=", "-pyflakes="],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout == "", result.stdout


def load_release_notes():
    spec = importlib.util.spec_from_file_location("notes", ROOT / "tools" / "release_notes.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_changelog_has_this_version():
    # The release workflow stops without it: the section is the GitHub release's text.
    notes = load_release_notes()
    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    text = notes.section((ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), version)
    assert text is not None and len(text) >= 40, text


def test_release_notes_take_one_section():
    notes = load_release_notes()
    changelog = "# Changelog\n\n## 1.2.0\n\nNew.\n\n- a\n\n## 1.1.0\n\nOld.\n\n## 1.0.0\n"
    assert notes.section(changelog, "1.2.0") == "New.\n\n- a"
    assert notes.section(changelog, "1.1.0") == "Old."
    assert notes.section(changelog, "1.0.0") is None  # a heading without text
    assert notes.section(changelog, "1.1") is None
    assert notes.section(changelog, "2.0.0") is None


@pytest.mark.parametrize("platform", sorted(IDENTIFIERS))
def test_cibuildwheel_builds_cpython_311_313_and_314(platform):
    out = subprocess.run(
        [BIN / "cibuildwheel", "--print-build-identifiers", "--platform", platform],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert sorted(out.split()) == sorted(IDENTIFIERS[platform])


def wheel_steps():
    workflow = yaml.safe_load((ROOT / ".github" / "workflows" / "wheels.yml").read_text())
    return [s for s in workflow["jobs"]["wheels"]["steps"] if "cibuildwheel" in s.get("uses", "")]


def test_the_abi3_run_is_a_linux_run_of_its_own():
    # The per-version run takes pyproject.toml's selection; the second one, on Linux only,
    # builds cp312 with scikit-build-core's wheel.py-api=cp312 (the cp312-abi3 wheel) and selects
    # 3.13 and 3.14 too, where cibuildwheel tests that wheel instead of building.
    per_version, abi3 = wheel_steps()
    assert not {"CIBW_BUILD", "CIBW_CONFIG_SETTINGS"} & set(per_version["env"])
    assert abi3["if"] == "matrix.platform == 'linux'"
    assert abi3["env"]["CIBW_CONFIG_SETTINGS"] == "wheel.py-api=cp312"
    out = subprocess.run(
        [BIN / "cibuildwheel", "--print-build-identifiers", "--platform", "linux"],
        cwd=ROOT,
        env=os.environ | {"CIBW_BUILD": abi3["env"]["CIBW_BUILD"]},
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert sorted(out.split()) == sorted(
        f"{py}-{arch}" for py in ("cp312", "cp313", "cp314") for arch in PLATFORMS["linux"]
    )
