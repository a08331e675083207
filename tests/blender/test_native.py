"""The native module ships with the installed add-on and loads in this Blender's Python: beside
the add-on in a legacy install, from the wheel of this Python as an extension."""

import os
import sys
import unittest

import numpy as np
import orientkit_suite as suite


class TestNativeModule(unittest.TestCase):
    def test_loads_from_the_installed_addon(self):
        native = suite.addon_module("native")
        module, error = native.load()
        self.assertIsNone(error)
        self.assertEqual(module.__version__, suite.MANIFEST_VERSION)
        here = os.path.dirname(module.__file__)
        # Only the compiled module of this Python is there: Blender picked the matching wheel.
        python = f"{sys.version_info[0]}{sys.version_info[1]}"
        compiled = sorted(n for n in os.listdir(here) if n.startswith("_core"))
        # The cp313 wheel's module is the stable-ABI one; cp311's and cp314's are version-specific.
        expected = (
            "_core.abi3.so" if python == "313" else f"_core.cpython-{python}-x86_64-linux-gnu.so"
        )
        self.assertEqual(compiled, [expected])
        if suite.INSTALLED.method == "legacy":
            # Imported from the add-on's own directory, not from a build tree on sys.path.
            package_dir = os.path.dirname(suite.addon_module().__file__)
            self.assertEqual(here, os.path.join(package_dir, "orientkit_native"))
            self.assertEqual(module.__name__, f"{suite.INSTALLED.package}.orientkit_native")
        else:
            # Installed by Blender from the zip's wheels into the extensions' site-packages.
            import bpy

            local = os.path.realpath(bpy.utils.user_resource("EXTENSIONS", path=".local"))
            self.assertEqual(os.path.commonpath([local, os.path.realpath(here)]), local)
            self.assertEqual(module.__name__, "orientkit_native")

    def test_refuses_a_native_module_of_another_version(self):
        native = suite.addon_module("native")
        module, _ = native.load()

        class Other:
            __version__ = "0.0.1"
            __file__ = module.__file__

        message = native._version_error(Other())
        self.assertIn("version 0.0.1", message)
        self.assertIn(f"the add-on is {suite.MANIFEST_VERSION}", message)
        self.assertIsNone(native._version_error(module))

    def test_computes(self):
        module, _ = suite.addon_module("native").load()
        result = module.quat_normalize([[2.0, 0.0, 0.0, 0.0]])
        self.assertEqual(result.dtype, np.float64)
        np.testing.assert_array_equal(result, [[1.0, 0.0, 0.0, 0.0]])
        np.testing.assert_allclose(
            module.quat_normalize(np.array([[0.0, 3.0, 0.0, 4.0]], dtype=np.float32)),
            [[0.0, 0.6, 0.0, 0.8]],
            rtol=1e-15,
        )

    def test_batch_call_and_errors_cross_this_numpy(self):
        # Blender's numpy (Debian 1.24, bpy's 1.26) is older than the one the module is built
        # with: arrays in, arrays out and exceptions must still cross.
        module, _ = suite.addon_module("native").load()
        halfway = module.interpolate([0.0, 1.0], [[1, 0, 0, 0], [0, 1, 0, 0]], np.array([0.5]))
        self.assertEqual(halfway.shape, (1, 4))
        np.testing.assert_allclose(halfway, [[np.sqrt(0.5), np.sqrt(0.5), 0, 0]], atol=1e-15)
        with self.assertRaises(ValueError):
            module.quat_normalize([[0.0, 0.0, 0.0, 0.0]])

    def test_error_message_says_what_to_do(self):
        native = suite.addon_module("native")
        message = native._error_message(ImportError("no module named orientkit_native"))
        self.assertIn("no module named orientkit_native", message)
        self.assertIn("make package", message)
        self.assertIn(f"Python {sys.version_info[0]}.{sys.version_info[1]}", message)
        if suite.INSTALLED.method == "legacy":  # what the add-on holds
            self.assertIn("_core.cpython-311", message)
        else:
            self.assertIn("Blender installs the one of its Python from the zip's wheels/", message)

    def test_shipped_pythons_are_those_of_the_zip(self):
        # The legacy zip holds the CPython 3.11 module; the extension lists a wheel per Python.
        expected = ["3.11"] if suite.INSTALLED.method == "legacy" else ["3.11", "3.13"]
        self.assertEqual(suite.addon_module("native").shipped_pythons()[: len(expected)], expected)

    def test_error_message_names_the_zip_of_the_platform_found(self):
        # What a Windows or macOS Blender would say after installing another platform's zip:
        # the platform and Python it runs and the zip to install instead.
        native = suite.addon_module("native")
        version = native.addon_version()
        cases = [
            ("3.13", "win32", "AMD64", "windows-x64", "windows_x64"),
            ("3.11", "darwin", "arm64", "macos-arm64", "macos_arm64"),
            ("3.11", "darwin", "x86_64", "macos-x64", "macos_x64"),
            ("3.13", "linux", "x86_64", "linux-x64", "linux_x64"),
        ]
        for python, system, machine, name, zip_name in cases:
            message = native._error_message(ImportError("DLL load failed"), python, system, machine)
            self.assertIn(f"Python {python} on {name} ({system}-{machine})", message)
            self.assertIn(f"orientkit-{version}-{zip_name}.zip", message)
            self.assertIn("DLL load failed", message)
        # A Blender whose Python no zip has a module for (blender.org's 3.1-4.0 run 3.10).
        message = native._error_message(ImportError("x"), "3.10", "linux", "x86_64", ["3.11"])
        self.assertIn("built for Python 3.11, not 3.10", message)
        self.assertIn(f"Blender 4.1 with orientkit-{version}-legacy.zip", message)
        message = native._error_message(ImportError("x"), "3.13", "linux", "x86_64", ["3.13"])
        self.assertNotIn("built for Python", message)
        message = native._error_message(ImportError("x"), "3.13", "freebsd14", "amd64")
        self.assertIn("no build for freebsd14-amd64", message)
        self.assertIsNone(native.blender_platform("freebsd14", "amd64"))
        self.assertEqual(native.blender_platform("win32", "AMD64"), "windows-x64")


if __name__ == "__main__":
    unittest.main()
