"""tools/package.py on the Linux and the cross-built wheels: the extension zip lists every
platform it has wheels for, and --split-platforms writes one zip per platform with its own; none
takes the cp312-abi3 wheel. Every zip and every wheel carries LICENSE and
THIRD_PARTY_NOTICES.md."""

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

LICENCE_FILES = ("LICENSE", "THIRD_PARTY_NOTICES.md")
VERSION = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]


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


# The Pythons of each platform's wheels: CPython 3.11 and 3.13 everywhere (tools/package.py's
# NATIVE_PYTHONS), and 3.14 on Linux x86-64, where `make wheels` builds it against Debian sid's
# headers (its OPTIONAL_PYTHONS).
PYTHONS = {p: ("cp311", "cp313") for p in PLATFORMS} | {"linux-x64": ("cp311", "cp313", "cp314")}


def expected_wheels(version, platforms):
    return sorted(
        f"wheels/orientkit_native-{version}-{py}-{py}-{PLATFORMS[p]}.whl"
        for p in platforms
        for py in PYTHONS[p]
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

    # The wheel folders hold Linux's cp312-abi3 wheel too; no zip takes it (expected_wheels).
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


def test_every_zip_carries_the_licence_and_the_notices(tmp_path):
    package = load_package_tool()
    written = package.package(WHEEL_DIRS, tmp_path, split_platforms=True)
    assert len(written) == 2 + len(PLATFORMS)
    for path in written:
        # The extension zips beside blender_manifest.toml, the legacy zip beside bl_info.
        folder = "orientkit/" if path.name.endswith("-legacy.zip") else ""
        with zipfile.ZipFile(path) as archive:
            for name in LICENCE_FILES:
                assert archive.read(folder + name) == (ROOT / name).read_bytes(), (path.name, name)


def test_every_wheel_carries_the_licence_and_the_notices():
    wheels = sorted(w for d in WHEEL_DIRS for w in d.glob("orientkit_native-*.whl"))
    # The zips' wheels and Linux's cp312-abi3 one, which no zip takes (tools/package.py).
    abi3 = [w for w in wheels if w.name.endswith(f"-cp312-abi3-{PLATFORMS['linux-x64']}.whl")]
    assert len(abi3) == 1, [w.name for w in wheels]
    assert len(wheels) == sum(map(len, PYTHONS.values())) + 1, [w.name for w in wheels]
    info = f"orientkit_native-{VERSION}.dist-info"
    for wheel in wheels:
        with zipfile.ZipFile(wheel) as archive:
            metadata = archive.read(f"{info}/METADATA").decode()
            for name in LICENCE_FILES:
                data = archive.read(f"{info}/licenses/{name}")
                assert data == (ROOT / name).read_bytes(), (wheel.name, name)
                assert f"\nLicense-File: {name}\n" in metadata, (wheel.name, name)
