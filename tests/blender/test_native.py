"""The native module ships inside the installed add-on and loads in this Blender's Python."""

import os
import unittest

import numpy as np
import orientkit_suite as suite


class TestNativeModule(unittest.TestCase):
    def test_loads_from_the_installed_addon(self):
        native = suite.addon_module("native")
        module, error = native.load()
        self.assertIsNone(error)
        package_dir = os.path.dirname(suite.addon_module().__file__)
        # Imported from the add-on's own directory, not from a build tree on sys.path.
        self.assertEqual(os.path.dirname(module.__file__), package_dir)
        self.assertEqual(module.__name__, f"{suite.INSTALLED.package}.orientkit_native")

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
        self.assertIn("orientkit_native.cpython-311", message)  # what the add-on holds


if __name__ == "__main__":
    unittest.main()
