"""The two zips in build/dist: their layout (with LICENSE and THIRD_PARTY_NOTICES.md beside the
add-on), the manifest's listing fields, and the extension zip passing Blender's own
`extension validate` where this Blender has the extension system (4.2+)."""

import ast
import contextlib
import importlib.util
import io
import tempfile
import tomllib
import unittest
import zipfile
from pathlib import Path

import orientkit_suite as suite

MANIFEST = tomllib.loads((suite.ROOT / "blender_manifest.toml").read_text())
STEM = f"{MANIFEST['id']}-{MANIFEST['version']}"
EXTENSION_ZIP = f"{STEM}.zip"
LEGACY_ZIP = f"{STEM}-legacy.zip"
# The wheels of the extension zip: CPython 3.11 (Blender 3.4-5.0), 3.13 (5.1+) and 3.14 (Debian
# sid's 5.2.2), manylinux.
WHEELS = [
    f"orientkit_native-{MANIFEST['version']}-{tag}-{tag}-manylinux_2_28_x86_64.whl"
    for tag in ("cp311", "cp313", "cp314")
]
# The licence and the notices, the repository's own, beside the add-on's __init__.py in each zip.
LICENCE_FILES = ("LICENSE", "THIRD_PARTY_NOTICES.md")
# The add-on tags of the Blender Extensions Platform (Blender manual, Extensions Tags).
PLATFORM_ADDON_TAGS = {
    "3D View", "Add Curve", "Add Mesh", "Animation", "Bake", "Camera", "Compositing",
    "Development", "Game Engine", "Geometry Nodes", "Grease Pencil", "Import-Export", "Lighting",
    "Material", "Modeling", "Mesh", "Node", "Object", "Paint", "Pipeline", "Physics", "Render",
    "Rigging", "Scene", "Sculpt", "Sequencer", "System", "Text Editor", "Tracking",
    "User Interface", "UV",
}  # fmt: skip
# The orientkit_native package beside the add-on in the legacy zip (3.x-4.1 run CPython 3.11).
NATIVE_PACKAGE_311 = [
    "__init__.py",
    "__init__.pyi",
    "_core.cpython-311-x86_64-linux-gnu.so",
    "py.typed",
]


def zip_names(path):
    with zipfile.ZipFile(path) as archive:
        return sorted(archive.namelist())


def bl_info(source):
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and node.targets[0].id == "bl_info":
            return ast.literal_eval(node.value)
    raise AssertionError("no bl_info")


class TestZips(unittest.TestCase):
    def setUp(self):
        self.extension = suite.INSTALLED.dist_dir / EXTENSION_ZIP
        self.legacy = suite.INSTALLED.dist_dir / LEGACY_ZIP

    def test_extension_layout(self):
        names = zip_names(self.extension)
        self.assertIn("blender_manifest.toml", names)
        self.assertIn("__init__.py", names)
        self.assertIn("fcurves.py", names)
        self.assertIn("native.py", names)
        # The native module ships as one wheel per CPython Blender runs, as the manual documents.
        wheels = [n for n in names if n.startswith("wheels/")]
        self.assertEqual(wheels, [f"wheels/{name}" for name in WHEELS])
        self.assertFalse([n for n in names if "orientkit_native" in n and n not in wheels])
        self.assertFalse([n for n in names if "__pycache__" in n or n.endswith(".pyc")])
        with zipfile.ZipFile(self.extension) as archive:
            manifest = tomllib.loads(archive.read("blender_manifest.toml").decode())
        self.assertEqual(manifest.pop("wheels"), [f"./wheels/{name}" for name in WHEELS])
        self.assertEqual(manifest, MANIFEST)

    def test_legacy_has_the_same_files_in_a_folder(self):
        extension = set(zip_names(self.extension)) - {"blender_manifest.toml"}
        addon = sorted(f"orientkit/{n}" for n in extension if not n.startswith("wheels/"))
        native = [f"orientkit/orientkit_native/{n}" for n in NATIVE_PACKAGE_311]
        self.assertEqual(zip_names(self.legacy), sorted(addon + native))
        with zipfile.ZipFile(self.legacy) as archive:
            info = bl_info(archive.read("orientkit/__init__.py").decode())
        self.assertEqual(info["name"], "Orientkit")
        self.assertEqual(info["category"], "Animation")
        self.assertEqual(info["blender"], (3, 4, 0))
        self.assertEqual(".".join(map(str, info["version"])), MANIFEST["version"])

    def test_both_carry_the_licence_and_the_notices(self):
        for path, folder in ((self.extension, ""), (self.legacy, "orientkit/")):
            with zipfile.ZipFile(path) as archive:
                for name in LICENCE_FILES:
                    shipped = archive.read(folder + name)
                    self.assertEqual(shipped, (suite.ROOT / name).read_bytes(), (path.name, name))
        self.assertIn(b"GNU GENERAL PUBLIC LICENSE", (suite.ROOT / "LICENSE").read_bytes())
        notices = (suite.ROOT / "THIRD_PARTY_NOTICES.md").read_text(encoding="utf-8")
        for licence in ("Mozilla Public License", "nanobind", "robin-map", "LLVM Exceptions"):
            self.assertIn(licence, notices)

    def test_manifest_contract(self):
        self.assertEqual(MANIFEST["schema_version"], "1.0.0")
        self.assertEqual(MANIFEST["id"], "orientkit")
        self.assertEqual(MANIFEST["type"], "add-on")
        self.assertEqual(MANIFEST["blender_version_min"], "4.2.0")
        self.assertEqual(MANIFEST["license"], ["SPDX:GPL-3.0-or-later"])
        self.assertEqual(MANIFEST["platforms"], ["linux-x64"])

    def test_listing_fields_follow_the_platform_rules(self):
        # What Blender's strict validation checks, for every Blender (3.4 has no validator).
        tagline = MANIFEST["tagline"]
        self.assertLessEqual(len(tagline), 64)
        self.assertEqual(tagline, tagline.strip())
        self.assertTrue(tagline[-1].isalnum() or tagline[-1] in ")]}", tagline)
        self.assertTrue(MANIFEST["tags"])
        self.assertLessEqual(set(MANIFEST["tags"]), PLATFORM_ADDON_TAGS)
        self.assertRegex(MANIFEST["maintainer"], r"^\S.* <\S+>$")  # a name and a contact
        for entry in MANIFEST["copyright"]:
            self.assertRegex(entry, r"^\d{4}(-\d{4})? \S")


class TestInstalledAddon(unittest.TestCase):
    def test_disable_and_enable_again(self):
        # unregister() undoes register() exactly: a second enable registers cleanly.
        import addon_utils
        import bpy

        package = suite.INSTALLED.package
        addon_utils.disable(package, default_set=True, handle_error=_raise)
        self.assertNotIn(package, bpy.context.preferences.addons)
        addon_utils.enable(package, default_set=True, handle_error=_raise)
        self.assertIn(package, bpy.context.preferences.addons)
        self.assertTrue(addon_utils.check(package)[1])


def _raise(ex):
    raise ex


def blender_extension_cli():
    """Blender's `blender --command extension` handler, where this Blender has one."""
    if importlib.util.find_spec("bl_pkg") is None:
        return None
    from bl_pkg import bl_extension_cli

    return bl_extension_cli.cli_extension_handler


def run_extension_cli(handler, args):
    """Run `blender --command extension <args>` in-process; return (exit code, its output)."""
    output = io.StringIO()
    with contextlib.redirect_stdout(output), contextlib.redirect_stderr(output):
        code = handler(args)
    return code, output.getvalue()


if blender_extension_cli() is not None:

    class TestBlenderValidation(unittest.TestCase):
        """What `blender --command extension validate <zip>` checks, run from Python (the same
        handler `bpy.utils.register_cli_command("extension", ...)` registers in bl_pkg)."""

        def test_extension_zip_validates(self):
            zip_path = suite.INSTALLED.dist_dir / EXTENSION_ZIP
            code, output = run_extension_cli(blender_extension_cli(), ["validate", str(zip_path)])
            self.assertEqual(code, 0, output)
            self.assertIn("Success", output)

        def test_validation_rejects_a_broken_manifest(self):
            # The check is live: the same zip with an invalid id and no tagline fails.
            source = suite.INSTALLED.dist_dir / EXTENSION_ZIP
            with tempfile.TemporaryDirectory() as tmp:
                broken = Path(tmp) / "broken.zip"
                with zipfile.ZipFile(source) as src, zipfile.ZipFile(broken, "w") as dst:
                    for name in src.namelist():
                        data = src.read(name)
                        if name == "blender_manifest.toml":
                            text = data.decode().replace('id = "orientkit"', 'id = "orient kit"')
                            data = text.replace("tagline =", "# tagline =").encode()
                        dst.writestr(name, data)
                code, output = run_extension_cli(blender_extension_cli(), ["validate", str(broken)])
            self.assertNotEqual(code, 0, output)
            self.assertIn("id", output)


if __name__ == "__main__":
    unittest.main()
