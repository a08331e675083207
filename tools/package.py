"""Build the two add-on zips of orientkit from addon/, blender_manifest.toml and the native module.

    python3 tools/package.py --native-dir build/python --out build/dist

writes
- `orientkit-<version>.zip`, the Blender 4.2+ extension: blender_manifest.toml at the zip root,
  the add-on's files and the native module beside it;
- `orientkit-<version>-legacy.zip`, for Blender 3.x-4.1: the same files in a folder `orientkit/`
  (Blender reads `bl_info` from its __init__.py).

The version comes from blender_manifest.toml; the script stops if bl_info["version"] or
CMakeLists.txt's project(VERSION) disagree with it. The zips are reproducible (sorted entries,
fixed timestamps) and replaced atomically. Standard library only, Python 3.11+.
"""

import argparse
import ast
import os
import re
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
ADDON_DIR = ROOT / "addon"
MANIFEST = ROOT / "blender_manifest.toml"
CMAKELISTS = ROOT / "CMakeLists.txt"
NATIVE_GLOB = "orientkit_native*.so"
# Blender 3.4 (Debian) and the bpy 5.0 module both run CPython 3.11.
NATIVE_ABI = ".cpython-311-"
ZIP_TIME = (2024, 1, 1, 0, 0, 0)


class PackageError(Exception):
    pass


def manifest_version_and_id():
    manifest = tomllib.loads(MANIFEST.read_text(encoding="utf-8"))
    return manifest["version"], manifest["id"]


def bl_info_version():
    tree = ast.parse((ADDON_DIR / "__init__.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "bl_info" for t in node.targets
        ):
            return ".".join(str(n) for n in ast.literal_eval(node.value)["version"])
    raise PackageError("addon/__init__.py defines no bl_info")


def cmake_version():
    match = re.search(r"project\(\s*\w+\s+VERSION\s+([0-9.]+)", CMAKELISTS.read_text())
    return match.group(1) if match else None


def check_versions(version):
    if (found := bl_info_version()) != version:
        raise PackageError(f"bl_info version {found} != blender_manifest.toml version {version}")
    found = cmake_version()
    if found is not None and found != version:
        raise PackageError(f"CMakeLists.txt VERSION {found} != blender_manifest.toml {version}")


def find_native(native_dir):
    found = sorted(native_dir.glob(NATIVE_GLOB))
    if len(found) != 1:
        raise PackageError(
            f"expected exactly one {NATIVE_GLOB} in {native_dir}, found {len(found)}"
            + (
                ": " + ", ".join(p.name for p in found)
                if found
                else " (build it first: make build)"
            )
        )
    if NATIVE_ABI not in found[0].name:
        raise PackageError(f"{found[0].name} is not built for CPython 3.11, which Blender runs")
    return found[0]


def addon_files():
    """The add-on's files as (path inside the package, source path), sorted."""
    files = []
    for path in sorted(ADDON_DIR.rglob("*")):
        relative = path.relative_to(ADDON_DIR)
        if path.is_dir() or "__pycache__" in relative.parts or path.suffix == ".pyc":
            continue
        if path.match(NATIVE_GLOB):
            raise PackageError(f"{path} must not be in addon/: the package adds the built one")
        files.append((relative.as_posix(), path))
    return files


def write_zip(target, entries):
    """Write (name in zip, source path) entries to `target` atomically."""
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_name(target.name + ".tmp")
    with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, source in entries:
            info = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if os.access(source, os.X_OK) else 0o644) << 16
            archive.writestr(info, source.read_bytes())
    os.replace(temporary, target)


def package(native_dir, out_dir):
    version, package_id = manifest_version_and_id()
    check_versions(version)
    files = addon_files()
    if "__init__.py" not in dict(files):
        raise PackageError("addon/__init__.py is missing")
    native = find_native(native_dir)
    files.append((native.name, native))

    extension = out_dir / f"{package_id}-{version}.zip"
    legacy = out_dir / f"{package_id}-{version}-legacy.zip"
    write_zip(extension, sorted([("blender_manifest.toml", MANIFEST), *files]))
    write_zip(legacy, [(f"{package_id}/{name}", source) for name, source in sorted(files)])
    return extension, legacy


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--native-dir", type=Path, default=ROOT / "build" / "python")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "dist")
    args = parser.parse_args(argv)
    try:
        for path in package(args.native_dir, args.out):
            print(f"wrote {path}")
    except PackageError as ex:
        print(f"tools/package.py: error: {ex}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
