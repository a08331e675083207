"""Assemble an orientkit_native wheel from a cross build's package folder.

    python3 tools/cross/make_wheel.py --package BUILD/python/orientkit_native \\
        --tag cp313-cp313-win_amd64 --out build/cross/wheels

The folder is what CMake builds into BUILD/python/orientkit_native: __init__.py, the stubs,
py.typed and the compiled module (_core + the target's extension suffix). The wheel holds that
package and the metadata `pip install .` writes (pyproject.toml's name, description, licence,
Python and numpy requirements; the version from blender_manifest.toml), the licence files of
pyproject.toml's `license-files` in .dist-info/licenses/ (PEP 639), its RECORD with sha256
hashes, and reproducible entries (sorted, fixed timestamps).
"""

import argparse
import base64
import hashlib
import re
import sys
import tomllib
import zipfile
from pathlib import Path

# tools/version.py, the version's reader
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
import version as VERSION  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ZIP_TIME = (1980, 1, 1, 0, 0, 0)
SHIPPED = re.compile(r"__init__\.pyi?|py\.typed|_core\.[A-Za-z0-9_.-]+\.(pyd|so)")


def project():
    with open(ROOT / "pyproject.toml", "rb") as f:
        meta = tomllib.load(f)["project"]
    return meta, VERSION.version()


def metadata(meta, version):
    lines = [
        "Metadata-Version: 2.4",
        f"Name: {meta['name']}",
        f"Version: {version}",
        f"Summary: {meta['description']}",
        f"License-Expression: {meta['license']}",
        *(f"License-File: {name}" for name in meta["license-files"]),
        f"Requires-Python: {meta['requires-python']}",
        *(f"Requires-Dist: {d}" for d in meta["dependencies"]),
    ]
    return "\n".join(lines) + "\n"


def wheel_file(tag):
    return f"Wheel-Version: 1.0\nGenerator: orientkit-cross\nRoot-Is-Purelib: false\nTag: {tag}\n"


def record_line(name, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def build(package, tag, out):
    if not re.fullmatch(r"cp3\d+-cp3\d+-[a-z0-9_]+", tag):
        raise SystemExit(f"{tag}: not a python-abi-platform tag")
    meta, version = project()
    dist = meta["name"].replace("-", "_")
    info = f"{dist}-{version}.dist-info"
    # The package's files; the linker's side products beside the module (.pdb, .lib) stay out.
    files = sorted(p for p in package.iterdir() if SHIPPED.fullmatch(p.name))
    if not any(p.name.startswith("_core.") for p in files):
        raise SystemExit(f"no compiled _core module in {package}")
    entries = [(f"orientkit_native/{p.name}", p.read_bytes()) for p in files]
    entries.append((f"{info}/METADATA", metadata(meta, version).encode()))
    for name in meta["license-files"]:
        entries.append((f"{info}/licenses/{name}", (ROOT / name).read_bytes()))
    entries.append((f"{info}/WHEEL", wheel_file(tag).encode()))
    record = [record_line(n, d) for n, d in entries] + [f"{info}/RECORD,,"]
    entries.append((f"{info}/RECORD", ("\n".join(record) + "\n").encode()))
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{dist}-{version}-{tag}.whl"
    temporary = target.with_suffix(".tmp")
    with zipfile.ZipFile(temporary, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries:
            entry = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            entry.compress_type = zipfile.ZIP_DEFLATED
            entry.external_attr = 0o644 << 16
            archive.writestr(entry, data)
    temporary.replace(target)
    return target


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--package", type=Path, required=True)
    parser.add_argument("--tag", required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    print(build(args.package, args.tag, args.out))


if __name__ == "__main__":
    main()
