"""One version: tools/version.py reads blender_manifest.toml, and every other reader agrees with
it: the manifest parsed as TOML (the oracle), bl_info in addon/__init__.py, the make files'
WHEEL_VERSION ($(shell ...)), CMake's project(VERSION) (a configure of its own, in a temporary
directory), tools/package.py and tools/cross/make_wheel.py (by import) and pyproject.toml's
regex for the wheel's metadata. Needs only python3, make and cmake (no build)."""

import importlib.util
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent
VERSION_PY = ROOT / "tools" / "version.py"
MANIFEST_VERSION = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]


def load(path, name):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_helper_prints_the_manifest_version():
    out = subprocess.run(
        [sys.executable, VERSION_PY, "--check"], check=True, capture_output=True, text=True
    )
    assert out.stdout.strip() == MANIFEST_VERSION
    assert re.fullmatch(r"[0-9]+\.[0-9]+\.[0-9]+", MANIFEST_VERSION)


def test_bl_info_and_the_python_readers_agree():
    version = load(VERSION_PY, "version_under_test")
    assert version.bl_info_version() == MANIFEST_VERSION
    package = load(ROOT / "tools" / "package.py", "package_under_test")
    assert package.manifest_version_and_id() == (MANIFEST_VERSION, "orientkit")
    assert package.bl_info_version() == MANIFEST_VERSION
    make_wheel = load(ROOT / "tools" / "cross" / "make_wheel.py", "make_wheel_under_test")
    assert make_wheel.project()[1] == MANIFEST_VERSION


def test_pyproject_regex_is_the_helpers():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    metadata = pyproject["tool"]["scikit-build"]["metadata"]["version"]
    assert metadata["input"] == "blender_manifest.toml"
    version = load(VERSION_PY, "version_regex")
    assert metadata["regex"] == version.VERSION_LINE
    text = (ROOT / "blender_manifest.toml").read_text()
    assert re.search(metadata["regex"], text)["value"] == MANIFEST_VERSION


def test_make_reads_the_helper():
    out = subprocess.run(
        [
            "make",
            "-s",
            "--no-print-directory",
            "-f",
            "Makefile",
            "--eval",
            "print-version: ; @echo $(WHEEL_VERSION) $(ADDON_VERSION)",
            "print-version",
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    )
    assert out.stdout.split()[-2:] == [MANIFEST_VERSION, MANIFEST_VERSION]


def test_cmake_project_version(tmp_path):
    # The lines of CMakeLists.txt before project(), then a project of no language with the
    # version they read: configures in a second, compiles nothing.
    source = tmp_path / "src"
    source.mkdir()
    cmake = (ROOT / "CMakeLists.txt").read_text()
    head = cmake[: cmake.index("project(")]
    (source / "CMakeLists.txt").write_text(
        head.replace("${CMAKE_CURRENT_SOURCE_DIR}", str(ROOT))
        + "project(version_probe VERSION ${ORIENTKIT_VERSION} LANGUAGES NONE)\n"
        + 'message(STATUS "version=${PROJECT_VERSION}")\n'
    )
    out = subprocess.run(
        ["cmake", "-S", source, "-B", tmp_path / "build", f"-DPython_EXECUTABLE={sys.executable}"],
        check=True,
        capture_output=True,
        text=True,
    )
    assert f"version={MANIFEST_VERSION}" in out.stdout
