"""tools/package.py on the Linux and the cross-built wheels: the extension zip lists every
platform it has wheels for, and --split-platforms writes one zip per platform with its own."""

import importlib.util
import os
import re
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
WHEEL_DIRS = [
    Path(os.environ.get("ORIENTKIT_WHEELS", ROOT / "build" / "wheels")),
    Path(os.environ.get("ORIENTKIT_CROSS_WHEELS", ROOT / "build" / "cross" / "wheels")),
]
# Blender's platform names and the wheel platform tags of each.
PLATFORMS = {
    "linux-x64": "manylinux_2_28_x86_64",
    "windows-x64": "win_amd64",
    "macos-arm64": "macosx_11_0_arm64",
    "macos-x64": "macosx_10_15_x86_64",
}


def load_package_tool():
    spec = importlib.util.spec_from_file_location("package", ROOT / "tools" / "package.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def manifest_and_wheels(path):
    with zipfile.ZipFile(path) as archive:
        manifest = tomllib.loads(archive.read("blender_manifest.toml").decode())
        wheels = sorted(n for n in archive.namelist() if n.startswith("wheels/"))
    return manifest, wheels


def expected_wheels(version, platforms):
    return sorted(
        f"wheels/orientkit_native-{version}-{py}-{py}-{PLATFORMS[p]}.whl"
        for p in platforms
        for py in ("cp311", "cp313")
    )


def test_every_platform_listed_and_one_zip_each(tmp_path):
    package = load_package_tool()
    written = package.package(WHEEL_DIRS, tmp_path, split_platforms=True)
    version, package_id = package.manifest_version_and_id()
    names = sorted(p.name for p in written)
    assert names == sorted(
        [f"{package_id}-{version}.zip", f"{package_id}-{version}-legacy.zip"]
        + [f"{package_id}-{version}-{p.replace('-', '_')}.zip" for p in PLATFORMS]
    )

    manifest, wheels = manifest_and_wheels(tmp_path / f"{package_id}-{version}.zip")
    assert manifest["platforms"] == sorted(PLATFORMS)
    assert wheels == expected_wheels(version, PLATFORMS)
    assert sorted(manifest["wheels"]) == [f"./{w}" for w in wheels]

    for platform in PLATFORMS:
        zip_path = tmp_path / f"{package_id}-{version}-{platform.replace('-', '_')}.zip"
        manifest, wheels = manifest_and_wheels(zip_path)
        assert manifest["platforms"] == [platform]
        assert wheels == expected_wheels(version, [platform])
        assert sorted(manifest["wheels"]) == [f"./{w}" for w in wheels]
        assert manifest["id"] == package_id and manifest["version"] == version

    # The legacy zip (Blender 3.x-4.1) holds the Linux 3.11 module beside the add-on.
    with zipfile.ZipFile(tmp_path / f"{package_id}-{version}-legacy.zip") as archive:
        modules = [n for n in archive.namelist() if re.search(r"/_core\.", n)]
    assert modules == [f"{package_id}/orientkit_native/_core.cpython-311-x86_64-linux-gnu.so"]
