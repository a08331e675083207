"""Build the two add-on zips of orientkit from addon/, blender_manifest.toml and the native wheels.

    python3 tools/package.py --wheels build/wheels --out build/dist

--wheels holds exactly one orientkit_native wheel per CPython of NATIVE_PYTHONS (3.11: Blender
3.4-5.0; 3.13: Blender 5.1+), each for a manylinux platform (tools/wheels.mk builds them). Writes
- `orientkit-<version>.zip`, the Blender 4.2+ extension as Blender's manual documents compiled
  code: blender_manifest.toml at the zip root with `wheels = [...]` listing `./wheels/*.whl`,
  the add-on's files, and the wheels in `wheels/`. Blender installs only the wheel whose Python
  and platform tags match it (checked by tests/blender/test_native.py in every Blender);
- `orientkit-<version>-legacy.zip`, for Blender 3.x-4.1 (all on CPython 3.11): the add-on's files
  in a folder `orientkit/` (Blender reads `bl_info` from its __init__.py) with the
  orientkit_native package of the 3.11 wheel beside them.

The version comes from blender_manifest.toml; the script stops if bl_info["version"] or a wheel's
version disagree with it. The zips are reproducible (sorted entries, fixed timestamps) and
replaced atomically. Standard library only, Python 3.11+.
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
NATIVE_PACKAGE = "orientkit_native"
# The CPythons Blender runs: 3.11 (3.4 to 5.0) and 3.13 (5.1 and newer). The first one is the
# legacy zip's.
NATIVE_PYTHONS = ("cp311", "cp313")
# {distribution}-{version}-{python tag}-{abi tag}-{platform tag}.whl
WHEEL_NAME = re.compile(
    r"^(?P<name>[A-Za-z0-9_]+)-(?P<version>[^-]+)-(?P<python>[^-]+)-(?P<abi>[^-]+)-"
    r"(?P<platform>[^-]+)\.whl$"
)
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


def check_versions(version):
    if (found := bl_info_version()) != version:
        raise PackageError(f"bl_info version {found} != blender_manifest.toml version {version}")


def find_wheels(wheel_dir, version):
    """{python tag: wheel path} of the orientkit_native wheels in `wheel_dir`, one per
    NATIVE_PYTHONS entry, each of `version` and a manylinux platform."""
    found = {}
    for path in sorted(wheel_dir.glob("*.whl")):
        match = WHEEL_NAME.match(path.name)
        if match is None or match["name"] != NATIVE_PACKAGE:
            continue
        if match["version"] != version:
            raise PackageError(f"{path.name} is not version {version} (rebuild: make wheels)")
        if not match["platform"].startswith("manylinux"):
            raise PackageError(f"{path.name} is not a manylinux wheel")
        if match["python"] in found:
            raise PackageError(f"two {match['python']} wheels in {wheel_dir}: remove one")
        found[match["python"]] = path
    missing = [tag for tag in NATIVE_PYTHONS if tag not in found]
    if missing:
        raise PackageError(
            f"no orientkit_native wheel for {', '.join(missing)} in {wheel_dir} (make wheels)"
        )
    return {tag: found[tag] for tag in NATIVE_PYTHONS}


def wheel_package(wheel):
    """(name inside the package's folder, bytes) of every file of orientkit_native/ in a wheel."""
    with zipfile.ZipFile(wheel) as archive:
        return [
            (name, archive.read(name))
            for name in sorted(archive.namelist())
            if name.startswith(NATIVE_PACKAGE + "/") and not name.endswith("/")
        ]


def extension_manifest(wheels):
    """blender_manifest.toml's text with the `wheels` list of the extension zip appended."""
    text = MANIFEST.read_text(encoding="utf-8")
    if re.search(r"(?m)^wheels\s*=", text):
        raise PackageError("blender_manifest.toml must not list wheels: tools/package.py adds them")
    # Top-level keys must come before the first table ([permissions]).
    head, table, tail = text.partition("\n[")
    listed = ",\n".join(f'  "./wheels/{wheel.name}"' for wheel in wheels)
    head = head.rstrip("\n") + f"\n\nwheels = [\n{listed},\n]\n"
    return head + table + tail


def addon_files():
    """The add-on's files as (path inside the package, source path), sorted."""
    files = []
    for path in sorted(ADDON_DIR.rglob("*")):
        relative = path.relative_to(ADDON_DIR)
        if path.is_dir() or "__pycache__" in relative.parts or path.suffix == ".pyc":
            continue
        if relative.parts[0] == NATIVE_PACKAGE or path.suffix == ".so":
            raise PackageError(f"{path} must not be in addon/: the package adds the built one")
        files.append((relative.as_posix(), path))
    return files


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


def package(wheel_dir, out_dir):
    version, package_id = manifest_version_and_id()
    check_versions(version)
    files = addon_files()
    if "__init__.py" not in dict(files):
        raise PackageError("addon/__init__.py is missing")
    wheels = find_wheels(wheel_dir, version)
    addon = [(name, source.read_bytes(), os.access(source, os.X_OK)) for name, source in files]

    extension = out_dir / f"{package_id}-{version}.zip"
    legacy = out_dir / f"{package_id}-{version}-legacy.zip"
    manifest = extension_manifest(wheels.values()).encode()
    shipped = [(f"wheels/{w.name}", w.read_bytes(), False) for w in wheels.values()]
    write_zip(extension, sorted([("blender_manifest.toml", manifest, False), *addon, *shipped]))
    native = [
        (name, data, name.endswith(".so"))
        for name, data in wheel_package(wheels[NATIVE_PYTHONS[0]])
    ]
    write_zip(legacy, [(f"{package_id}/{name}", d, x) for name, d, x in sorted(addon + native)])
    return extension, legacy


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wheels", type=Path, default=ROOT / "build" / "wheels")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "dist")
    args = parser.parse_args(argv)
    try:
        for path in package(args.wheels, args.out):
            print(f"wrote {path}")
    except PackageError as ex:
        print(f"tools/package.py: error: {ex}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
