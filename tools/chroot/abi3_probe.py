"""Does this Blender's extension installer take a stable-ABI (`cp312-abi3`) wheel?

    blender -b --factory-startup --python tools/chroot/abi3_probe.py -- MODULE   (Blender 4.2+)

MODULE is tools/chroot/abi3_probe.c compiled with Py_LIMITED_API = 3.12 (`_native.abi3.so`;
tools/chroot.mk's probe-abi3 builds it and sets Blender's user directories apart). Builds two
throw-away extensions in a temporary folder and installs each with the operator a user's
*Install from Disk* runs (`bpy.ops.extensions.package_install_files`):

- `abi3_alone`: one wheel, `abi3_alone_abi3-1.0-cp312-abi3-manylinux_2_28_x86_64.whl`, its
  package holding MODULE as `_native.abi3.so`;
- `abi3_beside_cp311`: such a wheel and a `cp311-cp311` one (a pure-Python package named as a
  compiled one), the pair an add-on supporting Blender 4.2-5.0 (CPython 3.11) and newer would
  ship.

Each zip is first checked by `blender --command extension validate`. For each case it prints
one line `abi3-probe: <case> validate=<exit status> installed=<bool> <module>_imports=<bool>
... message=<what Blender reported>`, where an abi3 package imports only when its compiled
module loads and answers `add(2, 3) == 5`, then, last, `abi3-probe: Python X.Y done`.
It asserts nothing: the findings are written up in docs/blender-chroots.md.
"""

import base64
import hashlib
import importlib
import io
import os
import subprocess
import sys
import tempfile
import zipfile

import bpy

PLATFORM = "manylinux_2_28_x86_64"
ADDON_INIT = "def register():\n    pass\n\n\ndef unregister():\n    pass\n"
# case: the tags of its wheels (each wheel's module is named after the case and its ABI tag).
CASES = {
    "abi3_alone": ["cp312-abi3"],
    "abi3_beside_cp311": ["cp311-cp311", "cp312-abi3"],
}


def wheel(folder, name, tag, module):
    """The wheel `name`-1.0-`tag`-PLATFORM.whl of package `name`, which holds TAG; an abi3 one
    also holds the compiled `module` (bytes) as `_native.abi3.so` and imports it."""
    info = f"{name}-1.0.dist-info"
    init = f"TAG = {tag!r}\n"
    files = {}
    if tag.endswith("-abi3"):
        init += "from ._native import add, limited_api  # noqa: F401\n"
        files[f"{name}/_native.abi3.so"] = module
    files.update(
        {
            f"{name}/__init__.py": init.encode(),
            f"{info}/METADATA": f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n".encode(),
            f"{info}/WHEEL": (
                f"Wheel-Version: 1.0\nRoot-Is-Purelib: false\nTag: {tag}-{PLATFORM}\n"
            ).encode(),
        }
    )
    record = []
    for path, data in files.items():
        digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=")
        record.append(f"{path},sha256={digest.decode()},{len(data)}")
    files[f"{info}/RECORD"] = ("\n".join(record + [f"{info}/RECORD,,"]) + "\n").encode()
    target = os.path.join(folder, f"{name}-1.0-{tag}-{PLATFORM}.whl")
    with zipfile.ZipFile(target, "w") as archive:
        for path, data in files.items():
            archive.writestr(path, data)
    return target


def extension(folder, ext_id, wheels):
    manifest = f"""schema_version = "1.0.0"
id = "{ext_id}"
version = "1.0.0"
name = "{ext_id}"
tagline = "A probe of the wheel filter"
maintainer = "orientkit"
type = "add-on"
blender_version_min = "4.2.0"
license = ["SPDX:GPL-3.0-or-later"]
platforms = ["linux-x64"]
wheels = [{", ".join(f'"./wheels/{os.path.basename(w)}"' for w in wheels)}]
"""
    target = os.path.join(folder, f"{ext_id}.zip")
    with zipfile.ZipFile(target, "w") as archive:
        archive.writestr("blender_manifest.toml", manifest)
        archive.writestr("__init__.py", ADDON_INIT)
        for w in wheels:
            archive.write(w, f"wheels/{os.path.basename(w)}")
    return target


def imports(module):
    """Whether package `module` imports (and, for an abi3 one, its compiled module answers)."""
    sys.modules.pop(module, None)
    importlib.invalidate_caches()
    try:
        package = importlib.import_module(module)
    except ImportError:
        return False
    if hasattr(package, "add"):
        return package.add(2, 3) == 5 and package.limited_api() == 0x030C0000
    return True


def validate(path):
    """`blender --command extension validate` on the zip `path`: its exit status."""
    done = subprocess.run(
        [bpy.app.binary_path, "--command", "extension", "validate", path],
        capture_output=True,
        text=True,
    )
    return done.returncode


def main():
    with open(sys.argv[sys.argv.index("--") + 1], "rb") as source:
        module = source.read()
    with tempfile.TemporaryDirectory(prefix="abi3-probe-") as folder:
        # Module names of their own per case: a module one case installed never answers for
        # another.
        for case, tags in CASES.items():
            modules = {tag: f"{case}_{tag.split('-')[1]}" for tag in tags}
            wheels = [wheel(folder, modules[tag], tag, module) for tag in tags]
            path = extension(folder, case, wheels)
            status = validate(path)
            # The operator reports a refusal with an error (RuntimeError in background mode);
            # what it prints is kept too.
            out = io.StringIO()
            sys.stdout, saved = out, sys.stdout
            try:
                result = bpy.ops.extensions.package_install_files(
                    filepath=path, repo="user_default", enable_on_install=True
                )
                message = ""
            except RuntimeError as ex:
                result, message = {"CANCELLED"}, str(ex).strip()
            finally:
                sys.stdout = saved
            printed = " | ".join(line for line in out.getvalue().splitlines() if line.strip())
            found = " ".join(f"{m}_imports={imports(m)}" for m in modules.values())
            print(
                f"abi3-probe: {case} validate={status} installed={result == {'FINISHED'}} {found} "
                f"message={(message or printed)!r}"
            )
    print(f"abi3-probe: Python {sys.version_info[0]}.{sys.version_info[1]} done", flush=True)


main()
