"""orientkit's version, read from its one source: the `version` line of blender_manifest.toml.

    python3 tools/version.py              prints it (X.Y.Z)
    python3 tools/version.py --check      also checks bl_info["version"] in addon/__init__.py

Every other reader calls this: CMakeLists.txt (execute_process, project(VERSION)), the make files
(`$(shell python3 tools/version.py)`), tools/package.py (import: `version()`, `bl_info_version()`).
The wheel's metadata (pyproject.toml) uses scikit-build-core's regex provider with the same
pattern, `VERSION_LINE`; tests/build/test_version.py checks that all of them agree. The installed
add-on has no tools/: it reads its bl_info (addon/native.py), which tools/package.py ships only
when it equals this version.

Only the standard library and only a regex (no tomllib), so any Python 3 that CMake or make
finds can run it.
"""

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = ROOT / "blender_manifest.toml"
ADDON_INIT = ROOT / "addon" / "__init__.py"
# The manifest's top-level version line (pyproject.toml's regex is this one).
VERSION_LINE = r'(?m)^version\s*=\s*"(?P<value>[0-9]+\.[0-9]+\.[0-9]+)"'


def version(manifest=MANIFEST):
    """The version X.Y.Z of blender_manifest.toml (ValueError if it has no version line)."""
    match = re.search(VERSION_LINE, Path(manifest).read_text(encoding="utf-8"))
    if match is None:
        raise ValueError(f'{Path(manifest).name} has no version = "X.Y.Z" line')
    return match["value"]


def bl_info_version(init=ADDON_INIT):
    """bl_info["version"] of the add-on's __init__.py as "X.Y.Z" (read, not imported: it imports
    bpy); None if it defines no bl_info."""
    tree = ast.parse(Path(init).read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "bl_info" for t in node.targets
        ):
            return ".".join(str(n) for n in ast.literal_eval(node.value)["version"])
    return None


def main(argv):
    try:
        found = version()
    except (OSError, ValueError) as ex:
        print(f"tools/version.py: {ex}", file=sys.stderr)
        return 1
    if "--check" in argv and (info := bl_info_version()) != found:
        print(
            f"tools/version.py: bl_info version {info} != blender_manifest.toml version {found}",
            file=sys.stderr,
        )
        return 1
    print(found)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
