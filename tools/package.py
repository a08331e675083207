"""Build the add-on zips of orientkit from addon/, blender_manifest.toml and the native wheels.

    python3 tools/package.py --wheels build/wheels [--wheels build/cross/wheels]
        [--split-platforms] --out build/dist

The --wheels folders hold the orientkit_native wheels: for every platform (manylinux x86-64 from
tools/wheels.mk; Windows and macOS from tools/cross.mk or the hosted build) exactly one per
CPython of NATIVE_PYTHONS (3.11: Blender 3.4-5.0; 3.13: Blender 5.1+), and at most one of
OPTIONAL_PYTHONS (3.14: Debian sid's Blender 5.2.2), linux-x64 always; a cp312-abi3 wheel among
them is left out of every zip (STABLE_ABI). Writes
- `orientkit-<version>.zip`, the Blender 4.2+ extension as Blender's manual documents compiled
  code: blender_manifest.toml at the zip root with `platforms` listing every platform it has
  wheels for and `wheels = [...]` listing `./wheels/*.whl`, the add-on's files, and the wheels
  in `wheels/`. Blender installs only the wheel whose Python and platform tags match it (checked
  by tests/blender/test_native.py in every Blender);
- with --split-platforms, `orientkit-<version>-<platform>.zip` for each platform (`linux_x64`,
  `windows_x64`, `macos_arm64`, `macos_x64`): the same with that platform's wheels only;
- `orientkit-<version>-legacy.zip`, for Blender 3.x-4.1 (all on CPython 3.11): the add-on's files
  in a folder `orientkit/` (Blender reads `bl_info` from its __init__.py) with the
  orientkit_native package of the 3.11 wheel beside them.

Every zip carries LICENSE (GPL-3.0-or-later) and THIRD_PARTY_NOTICES.md (the licences of what
the compiled module contains) from the repository root, beside the add-on's __init__.py: at the
extension zip's root, in the legacy zip's `orientkit/`.

The version comes from blender_manifest.toml; the script stops if bl_info["version"] or a wheel's
version disagree with it. The zips are reproducible (sorted entries, fixed timestamps) and
replaced atomically. Standard library only, Python 3.11+.
"""

import argparse
import os
import re
import sys
import tomllib
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tools/version.py, the version's reader
import version as VERSION  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ADDON_DIR = ROOT / "addon"
# The licence and the third-party notices, shipped beside the add-on's files in every zip.
LICENCE_FILES = ("LICENSE", "THIRD_PARTY_NOTICES.md")
MANIFEST = ROOT / "blender_manifest.toml"
NATIVE_PACKAGE = "orientkit_native"
# The CPythons Blender runs: 3.11 (3.4 to 5.0) and 3.13 (5.1 and newer), required on every
# platform. The first one is the legacy zip's.
NATIVE_PYTHONS = ("cp311", "cp313")
# Shipped where a wheel is found, never required: 3.14 (distribution builds such as Debian
# sid's Blender 5.2.2; `make wheels` builds it for linux-x64, the hosted build for every platform).
OPTIONAL_PYTHONS = ("cp314",)
# The abi tag of the stable-ABI wheel (cp312-abi3), published for pip beside the per-version
# wheels and never put into a zip: Blender's installer refuses an extension that holds it beside
# the cp311 wheel (docs/blender-chroots.md).
STABLE_ABI = "abi3"
# {distribution}-{version}-{python tag}-{abi tag}-{platform tag}.whl
WHEEL_NAME = re.compile(
    r"^(?P<name>[A-Za-z0-9_]+)-(?P<version>[^-]+)-(?P<python>[^-]+)-(?P<abi>[^-]+)-"
    r"(?P<platform>[^-]+)\.whl$"
)
ZIP_TIME = (2024, 1, 1, 0, 0, 0)
# Blender's platform names by the wheel platform tag's OS and machine (manylinux_2_28_x86_64,
# win_amd64, macosx_11_0_arm64, ...).
BLENDER_PLATFORMS = (
    (re.compile(r"manylinux_\d+_\d+_x86_64"), "linux-x64"),
    (re.compile(r"manylinux_\d+_\d+_aarch64"), "linux-arm64"),
    (re.compile(r"win_amd64"), "windows-x64"),
    (re.compile(r"macosx_\d+_\d+_arm64"), "macos-arm64"),
    (re.compile(r"macosx_\d+_\d+_x86_64"), "macos-x64"),
)
# The legacy zip (Blender 3.x-4.1) holds the native package itself, of this platform.
LEGACY_PLATFORM = "linux-x64"


class PackageError(Exception):
    pass


def manifest_version_and_id():
    manifest = tomllib.loads(MANIFEST.read_text(encoding="utf-8"))
    return VERSION.version(MANIFEST), manifest["id"]


def bl_info_version():
    found = VERSION.bl_info_version(ADDON_DIR / "__init__.py")
    if found is None:
        raise PackageError("addon/__init__.py defines no bl_info")
    return found


def check_versions(version):
    if (found := bl_info_version()) != version:
        raise PackageError(f"bl_info version {found} != blender_manifest.toml version {version}")


def blender_platform(wheel_platform):
    """Blender's name of a wheel's platform tag (a compressed tag set, `a.b`, by its parts)."""
    for tag in wheel_platform.split("."):
        for pattern, name in BLENDER_PLATFORMS:
            if pattern.fullmatch(tag):
                return name
    raise PackageError(f"no Blender platform for the wheel platform {wheel_platform}")


def find_wheels(wheel_dirs, version):
    """{Blender platform: {python tag: wheel path}} of the orientkit_native wheels in
    `wheel_dirs`: every platform found has one wheel per NATIVE_PYTHONS entry and at most one
    per OPTIONAL_PYTHONS entry, each of `version`, and LEGACY_PLATFORM is among them."""
    found = {}
    for wheel_dir in wheel_dirs:
        for path in sorted(wheel_dir.glob("*.whl")):
            match = WHEEL_NAME.match(path.name)
            if match is None or match["name"] != NATIVE_PACKAGE or match["abi"] == STABLE_ABI:
                continue
            if match["version"] != version:
                raise PackageError(f"{path.name} is not version {version} (rebuild: make wheels)")
            wheels = found.setdefault(blender_platform(match["platform"]), {})
            if match["python"] in wheels:
                raise PackageError(f"two {match['python']} wheels for one platform: {path.name}")
            wheels[match["python"]] = path
    if LEGACY_PLATFORM not in found:
        raise PackageError(f"no {LEGACY_PLATFORM} orientkit_native wheels (make wheels)")
    for platform, wheels in found.items():
        missing = [tag for tag in NATIVE_PYTHONS if tag not in wheels]
        if missing:
            raise PackageError(
                f"no orientkit_native wheel for {', '.join(missing)} on {platform} (make wheels)"
            )
    return {
        platform: {
            tag: found[platform][tag]
            for tag in NATIVE_PYTHONS + OPTIONAL_PYTHONS
            if tag in found[platform]
        }
        for platform in sorted(found)
    }


def wheel_package(wheel):
    """(name inside the package's folder, bytes) of every file of orientkit_native/ in a wheel."""
    with zipfile.ZipFile(wheel) as archive:
        return [
            (name, archive.read(name))
            for name in sorted(archive.namelist())
            if name.startswith(NATIVE_PACKAGE + "/") and not name.endswith("/")
        ]


def extension_manifest(platforms, wheels):
    """blender_manifest.toml's text with `platforms` set to the given ones and the `wheels`
    list of the extension zip appended."""
    text = MANIFEST.read_text(encoding="utf-8")
    if re.search(r"(?m)^wheels\s*=", text):
        raise PackageError("blender_manifest.toml must not list wheels: tools/package.py adds them")
    listed_platforms = ", ".join(f'"{p}"' for p in platforms)
    text, n = re.subn(r"(?m)^platforms\s*=.*$", f"platforms = [{listed_platforms}]", text)
    if n != 1:
        raise PackageError("blender_manifest.toml must have one `platforms = [...]` line")
    # Top-level keys must come before the first table ([permissions]).
    head, table, tail = text.partition("\n[")
    listed = ",\n".join(f'  "./wheels/{wheel.name}"' for wheel in wheels)
    head = head.rstrip("\n") + f"\n\nwheels = [\n{listed},\n]\n"
    return head + table + tail


def addon_files():
    """The add-on's files and LICENCE_FILES as (path inside the package, source path), sorted."""
    files = []
    for path in sorted(ADDON_DIR.rglob("*")):
        relative = path.relative_to(ADDON_DIR)
        if path.is_dir() or "__pycache__" in relative.parts or path.suffix == ".pyc":
            continue
        if relative.parts[0] == NATIVE_PACKAGE or path.suffix == ".so":
            raise PackageError(f"{path} must not be in addon/: the package adds the built one")
        files.append((relative.as_posix(), path))
    for name in LICENCE_FILES:
        if (ADDON_DIR / name).exists():
            raise PackageError(f"addon/{name} must not exist: the package adds the root's {name}")
        if not (ROOT / name).is_file():
            raise PackageError(f"{name} is missing at the repository root")
        files.append((name, ROOT / name))
    return sorted(files)


def write_zip(target, entries):
    """Write (name in zip, bytes) entries to `target` atomically."""
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data, executable in entries:
            info = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if executable else 0o644) << 16
            archive.writestr(info, data)
    os.replace(temporary, target)


def package(wheel_dirs, out_dir, split_platforms=False):
    """Write the extension zip (every platform with wheels, listed in its manifest), the legacy
    zip and, with split_platforms, one extension zip per platform,
    `<id>-<version>-<platform>.zip` (the platform's `-` as `_`), holding only its wheels, as
    Blender's `extension build --split-platforms` names them. Returns the paths written."""
    version, package_id = manifest_version_and_id()
    check_versions(version)
    files = addon_files()
    if "__init__.py" not in dict(files):
        raise PackageError("addon/__init__.py is missing")
    by_platform = find_wheels(wheel_dirs, version)
    addon = [(name, source.read_bytes(), os.access(source, os.X_OK)) for name, source in files]

    def write_extension(target, platforms):
        wheels = [w for p in platforms for w in by_platform[p].values()]
        manifest = extension_manifest(platforms, wheels).encode()
        shipped = [(f"wheels/{w.name}", w.read_bytes(), False) for w in wheels]
        write_zip(target, sorted([("blender_manifest.toml", manifest, False), *addon, *shipped]))
        return target

    written = [write_extension(out_dir / f"{package_id}-{version}.zip", list(by_platform))]
    legacy = out_dir / f"{package_id}-{version}-legacy.zip"
    native = [
        (name, data, name.endswith(".so"))
        for name, data in wheel_package(by_platform[LEGACY_PLATFORM][NATIVE_PYTHONS[0]])
    ]
    write_zip(legacy, [(f"{package_id}/{name}", d, x) for name, d, x in sorted(addon + native)])
    written.append(legacy)
    if split_platforms:
        for platform in by_platform:
            name = f"{package_id}-{version}-{platform.replace('-', '_')}.zip"
            written.append(write_extension(out_dir / name, [platform]))
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--wheels", type=Path, action="append", help="a folder of wheels (repeatable)"
    )
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "dist")
    parser.add_argument(
        "--split-platforms", action="store_true", help="also one extension zip per platform"
    )
    args = parser.parse_args(argv)
    try:
        wheel_dirs = args.wheels or [ROOT / "build" / "wheels"]
        for path in package(wheel_dirs, args.out, args.split_platforms):
            print(f"wrote {path}")
    except PackageError as ex:
        print(f"tools/package.py: error: {ex}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
