"""Run orientkit's Blender test suite after installing the add-on from its zip, as a user does.

    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- [options]
    <bpy venv>/bin/python tests/blender/run.py [options]

Blender 4.2+ (the extension system exists) installs build/dist/orientkit-<version>.zip into the
"user_default" extension repository with `bpy.ops.extensions.package_install_files`; older
Blenders install build/dist/orientkit-<version>-legacy.zip with
`bpy.ops.preferences.addon_install` and enable it with `addon_utils.enable`. Then every
`test_*.py` beside this file runs under unittest. The last line printed is `N passed, N failed`;
the exit status is 0 only if nothing failed. The suite has no skips: a skipped test counts as
failed (a missing feature must be a test that fails, or a test that is not defined).

Blender's user directories must be isolated from ~/.config/blender: BLENDER_USER_RESOURCES must be
set (tools/blender.mk sets it and the other BLENDER_USER_* variables to a directory under build/),
and the run stops before installing anything if any user resource path lies outside it.
"""

import argparse
import os
import sys
import tomllib
import traceback
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bpy  # noqa: E402  (Blender's own modules, such as addon_utils, come with bpy)
import orientkit_suite  # noqa: E402


def script_args(argv):
    """Arguments meant for this script: after `--` inside Blender, after argv[0] in Python."""
    if "--" in argv:
        return argv[argv.index("--") + 1 :]
    return [] if bpy.app.binary_path else argv[1:]


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="tests/blender/run.py", description=__doc__.split("\n")[0]
    )
    # Absolute paths: Blender's install operators refuse relative ones.
    absolute = lambda path: Path(path).resolve()  # noqa: E731
    parser.add_argument("--dist", type=absolute, default=orientkit_suite.ROOT / "build" / "dist")
    parser.add_argument(
        "--zip", type=absolute, help="install this zip instead of the one in --dist"
    )
    parser.add_argument(
        "-k",
        dest="patterns",
        action="append",
        default=[],
        help="only run tests whose name contains this substring (repeatable)",
    )
    parser.add_argument("-v", "--verbose", action="store_true")
    return parser.parse_args(argv)


def has_extensions():
    """Blender 4.2+: extension repositories in the preferences and the operators using them."""
    return hasattr(bpy.context.preferences, "extensions") and hasattr(
        bpy.ops.extensions, "package_install_files"
    )


def check_isolated():
    """Stop unless every Blender user directory lies inside $BLENDER_USER_RESOURCES."""
    root = os.environ.get("BLENDER_USER_RESOURCES")
    if not root:
        raise SystemExit(
            "run.py: BLENDER_USER_RESOURCES is not set; run the suite with `make test-blender`, "
            "which points Blender's user directories into build/ instead of ~/.config/blender"
        )
    root = os.path.realpath(root)
    kinds = ["CONFIG", "SCRIPTS", "DATAFILES"] + (["EXTENSIONS"] if has_extensions() else [])
    for kind in kinds:
        path = os.path.realpath(bpy.utils.user_resource(kind))
        if os.path.commonpath([root, path]) != root:
            raise SystemExit(f"run.py: Blender's {kind} directory {path} is outside {root}")


def zip_names(dist):
    """(extension zip, legacy zip) in `dist`, named after blender_manifest.toml."""
    manifest = tomllib.loads((orientkit_suite.ROOT / "blender_manifest.toml").read_text())
    stem = f"{manifest['id']}-{manifest['version']}"
    return dist / f"{stem}.zip", dist / f"{stem}-legacy.zip"


def install(zip_path, dist):
    """Install and enable the add-on from `zip_path`; return orientkit_suite.Installed.

    Raises RuntimeError if Blender did not install or enable it.
    """
    import addon_utils

    if not zip_path.is_file():
        raise RuntimeError(f"{zip_path} does not exist (build it with `make package`)")
    if has_extensions():
        method, repo = "extension", "user_default"
        result = bpy.ops.extensions.package_install_files(
            filepath=str(zip_path), repo=repo, enable_on_install=True
        )
        package = f"bl_ext.{repo}.orientkit"
    else:
        method, package = "legacy", "orientkit"
        result = bpy.ops.preferences.addon_install(filepath=str(zip_path), overwrite=True)
        if result == {"FINISHED"}:
            addon_utils.enable(package, default_set=True, handle_error=_raise)
    if result != {"FINISHED"}:
        raise RuntimeError(f"installing {zip_path} returned {result}")
    if package not in bpy.context.preferences.addons or package not in sys.modules:
        raise RuntimeError(f"{zip_path} installed, but the add-on {package} is not enabled")
    return orientkit_suite.Installed(package, zip_path, dist, method)


def _raise(ex):
    raise ex


class _Result(unittest.TextTestResult):
    def addSkip(self, test, reason):  # noqa: N802  (unittest's name)
        # The suite is skip-free: report a skip as a failure, with its reason.
        self.addFailure(test, (AssertionError, AssertionError(f"skipped: {reason}"), None))


def run_tests(patterns, verbose):
    loader = unittest.TestLoader()
    if patterns:
        loader.testNamePatterns = [f"*{p}*" for p in patterns]
    suite = loader.discover(str(HERE), pattern="test_*.py", top_level_dir=str(HERE))
    runner = unittest.TextTestRunner(
        stream=sys.stdout, verbosity=2 if verbose else 1, resultclass=_Result
    )
    result = runner.run(suite)
    failed = len(result.failures) + len(result.errors) + len(result.unexpectedSuccesses)
    return result.testsRun - failed, failed


def main(argv):
    args = parse_args(script_args(argv))
    check_isolated()
    extension_zip, legacy_zip = zip_names(args.dist)
    zip_path = args.zip or (extension_zip if has_extensions() else legacy_zip)
    print(f"orientkit Blender suite: Blender {bpy.app.version_string}, installing {zip_path}")
    try:
        orientkit_suite.INSTALLED = install(zip_path, args.dist)
    except Exception:
        traceback.print_exc()
        print("installation failed")
        passed, failed = 0, 1
    else:
        print(
            f"installed as {orientkit_suite.INSTALLED.package} ({orientkit_suite.INSTALLED.method})"
        )
        passed, failed = run_tests(args.patterns, args.verbose)
        if passed + failed == 0:
            print("no tests ran")
            failed = 1
    sys.stdout.flush()
    print(f"{passed} passed, {failed} failed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
