"""The hosted release build's configuration, checked here where it cannot run: the workflows
against GitHub's workflow schema (check-jsonschema's vendored copy) and through actionlint
(runner labels GitHub still offers, actions at versions whose runtime is not deprecated, their
inputs, expressions), and the builds cibuildwheel selects from pyproject.toml for each
platform."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent

IDENTIFIERS = {
    "linux": [
        "cp311-manylinux_x86_64",
        "cp313-manylinux_x86_64",
        "cp311-manylinux_aarch64",
        "cp313-manylinux_aarch64",
    ],
    "macos": [
        "cp311-macosx_x86_64",
        "cp311-macosx_arm64",
        "cp313-macosx_x86_64",
        "cp313-macosx_arm64",
    ],
    "windows": ["cp311-win_amd64", "cp313-win_amd64"],
}


def test_workflow_matches_the_github_workflow_schema():
    result = subprocess.run(
        [
            BIN / "check-jsonschema",
            "--builtin-schema",
            "vendor.github-workflows",
            ROOT / ".github" / "workflows" / "wheels.yml",
        ],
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


@pytest.mark.parametrize("platform", sorted(IDENTIFIERS))
def test_cibuildwheel_builds_cpython_311_and_313(platform):
    out = subprocess.run(
        [BIN / "cibuildwheel", "--print-build-identifiers", "--platform", platform],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert sorted(out.split()) == sorted(IDENTIFIERS[platform])
