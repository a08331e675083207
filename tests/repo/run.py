"""The extension repository a user adds by URL: install from it, then receive the next version.

    <bpy 5.3 venv>/bin/python tests/repo/run.py --dist build/dist --work build/repo \
        --sdist-python <a Python with scikit-build-core and nanobind>

What a release publishes, rebuilt here from this tree:
- version V is build/dist/orientkit-V.zip (`make package`);
- version V+1 (the patch number plus one) is built as a release builds it: tools/sdist.py writes
  the sdist with V+1 in it, `pip wheel` builds it with CMake told not to look for a system Eigen
  (so the sdist's own copy is what compiles), and Blender's `extension build` makes the zip
  from the add-on's files and that wheel;
- the repository is a folder indexed by Blender's `extension server-generate` and served over
  HTTP on 127.0.0.1, as a static site (the project's pages) serves it.

In Blender (the bpy module, user directories under $BLENDER_USER_RESOURCES, online access on):
add the repository by its URL (`preferences.extension_repo_add`), `extensions.repo_sync`,
`extensions.package_install` of V; then V+1 is added to the folder and indexed again, a sync
offers it (Blender's own count of outdated packages is 1), `extensions.package_upgrade_all`
installs it, and a new Blender process with the saved preferences runs the upgraded add-on:
its native module is V+1 and its slerp of two rotations 90° apart about z at t = 0.5 is the
45° rotation (closed form). The last line printed is `N passed, N failed`.
"""

import argparse
import functools
import http.server
import importlib.util
import math
import os
import shutil
import subprocess
import sys
import tarfile
import threading
import tomllib
from pathlib import Path

import bpy

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_ID = "orientkit"
BL_PKG = Path(bpy.utils.system_resource("SCRIPTS")) / "addons_core" / "bl_pkg"
BLENDER_EXT = BL_PKG / "cli" / "blender_ext.py"


class Checks:
    """Named checks of values; a failed one is printed with what was found."""

    def __init__(self):
        self.passed = self.failed = 0

    def equal(self, name, found, expected):
        if found == expected:
            self.passed += 1
            print(f"ok   {name}: {found!r}")
        else:
            self.failed += 1
            print(f"FAIL {name}: {found!r}, expected {expected!r}")
        return found == expected


def next_version(version):
    major, minor, patch = (int(n) for n in version.split("."))
    return f"{major}.{minor}.{patch + 1}"


def run(cmd, **kwargs):
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{done.stdout}\n{done.stderr}")
    return done.stdout


def build_next_release(work, sdist_python, version):
    """orientkit-<version>.zip built as a release builds it (module docstring); returns its path."""
    sdist = Path(
        run([sdist_python, ROOT / "tools" / "sdist.py", "--out", work, "--version", version])
        .strip()
        .splitlines()[-1]
    )
    wheels = work / "wheels"
    run(
        [sdist_python, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
        + ["-w", wheels, "-C", f"build-dir={work / 'wheel-build'}"]
        + ["-C", "cmake.define.CMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON", sdist]
    )
    (wheel,) = wheels.glob(f"orientkit_native-{version}-*.whl")
    # The add-on's files and the manifest of the sdist's own tree, with the wheel listed.
    src = work / f"src-{version}"
    spec = importlib.util.spec_from_file_location("package_next", src / "tools" / "package.py")
    package_tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(package_tool)
    stage = work / "stage"
    shutil.rmtree(stage, ignore_errors=True)
    for name, source in package_tool.addon_files():
        (stage / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, stage / name)
    (stage / "wheels").mkdir()
    shutil.copyfile(wheel, stage / "wheels" / wheel.name)
    manifest = package_tool.extension_manifest(["linux-x64"], [wheel])
    (stage / "blender_manifest.toml").write_text(manifest, encoding="utf-8")
    out = work / "zips"
    out.mkdir()
    run([sys.executable, BLENDER_EXT, "build", "--source-dir", stage, "--output-dir", out])
    return sdist, out / f"{PACKAGE_ID}-{version}.zip"


def sdist_licences(sdist):
    """Which of the licence files an sdist must carry are in it."""
    with tarfile.open(sdist) as archive:
        names = {name.split("/", 1)[-1] for name in archive.getnames()}
    wanted = ["LICENSE", "THIRD_PARTY_NOTICES.md", "third_party/eigen/COPYING.MPL2"]
    return [name for name in wanted if name in names]


def server_generate(repo):
    run([sys.executable, BLENDER_EXT, "server-generate", "--repo-dir", repo])


def serve(folder):
    """Serve `folder` over HTTP on 127.0.0.1 from a thread; returns (server, base URL)."""
    handler = functools.partial(_QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}"


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def repo_index(remote_url):
    """(index, repository) of the repository with `remote_url` in the preferences."""
    repos = bpy.context.preferences.extensions.repos
    for index, repo in enumerate(repos):
        if repo.remote_url == remote_url:
            return index, repo
    found = ", ".join(r.remote_url or r.module for r in repos)
    raise RuntimeError(f"no extension repository at {remote_url} (found {found})")


def installed_version(repo):
    manifest = Path(repo.directory) / PACKAGE_ID / "blender_manifest.toml"
    return tomllib.loads(manifest.read_text())["version"] if manifest.is_file() else None


def outdated_count(repo):
    """Blender's own count of installed packages of `repo` that have a newer version offered."""
    import bl_pkg

    store = bl_pkg.repo_cache_store_ensure()
    return bl_pkg.repo_stats_calc_outdated_for_repo_directory(store, repo.directory)


def first_process(args, checks):
    version = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
    upgrade = next_version(version)
    work = args.work.resolve()
    shutil.rmtree(work, ignore_errors=True)
    repo_dir = work / "site"
    repo_dir.mkdir(parents=True)
    shutil.copyfile(
        args.dist / f"{PACKAGE_ID}-{version}.zip", repo_dir / f"{PACKAGE_ID}-{version}.zip"
    )
    server_generate(repo_dir)
    server, url = serve(repo_dir)
    try:
        bpy.context.preferences.system.use_online_access = True
        remote_url = f"{url}/index.json"
        result = bpy.ops.preferences.extension_repo_add(
            name="orientkit", remote_url=remote_url, type="REMOTE"
        )
        checks.equal("repository added", result, {"FINISHED"})
        index, repo = repo_index(remote_url)
        checks.equal(
            "repository synced", bpy.ops.extensions.repo_sync(repo_index=index), {"FINISHED"}
        )
        result = bpy.ops.extensions.package_install(
            repo_index=index, pkg_id=PACKAGE_ID, enable_on_install=True
        )
        checks.equal("installed from the repository", result, {"FINISHED"})
        checks.equal("installed version", installed_version(repo), version)
        checks.equal(
            "add-on enabled",
            f"bl_ext.{repo.module}.{PACKAGE_ID}" in bpy.context.preferences.addons,
            True,
        )
        checks.equal("nothing offered yet", outdated_count(repo), 0)

        # The site holds the current release only: an index listing two versions of one id
        # makes Blender install the first listed, not the newest.
        sdist, zip_next = build_next_release(work / "next", args.sdist_python, upgrade)
        checks.equal(
            "the sdist's licences",
            sdist_licences(sdist),
            ["LICENSE", "THIRD_PARTY_NOTICES.md", "third_party/eigen/COPYING.MPL2"],
        )
        (repo_dir / f"{PACKAGE_ID}-{version}.zip").unlink()
        shutil.copyfile(zip_next, repo_dir / zip_next.name)
        server_generate(repo_dir)
        checks.equal("synced again", bpy.ops.extensions.repo_sync(repo_index=index), {"FINISHED"})
        checks.equal("the next version offered", outdated_count(repo), 1)
        checks.equal("upgraded", bpy.ops.extensions.package_upgrade_all(), {"FINISHED"})
        checks.equal("installed version after the upgrade", installed_version(repo), upgrade)
        checks.equal("nothing offered after the upgrade", outdated_count(repo), 0)
        bpy.ops.wm.save_userpref()
    finally:
        server.shutdown()
    return upgrade, repo.module


# The bpy module starts before `bl_ext` exists, so it loads the saved add-ons on read_userpref.
SECOND_PROCESS = """
import math, sys, bpy, numpy
bpy.ops.wm.read_userpref()
name = "bl_ext.{repo}.{package}"
print("enabled", name in bpy.context.preferences.addons)
native, error = sys.modules[name + ".native"].load()
print("error", error)
print("native", native.__version__)
turn = numpy.array([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
q = native.slerp(numpy.array([1.0, 0, 0, 0]), turn, 0.5)
print("slerp", " ".join(repr(float(v)) for v in numpy.ravel(q)))
"""


def second_process(checks, upgrade, repo_module):
    """The saved preferences in a new Blender: the upgraded add-on and its native module."""
    code = SECOND_PROCESS.format(repo=repo_module, package=PACKAGE_ID)
    out = run([sys.executable, "-c", code])
    lines = dict(line.split(" ", 1) for line in out.splitlines() if " " in line)
    checks.equal("enabled in a new Blender", lines.get("enabled"), "True")
    checks.equal("native module version in a new Blender", lines.get("native"), upgrade)
    found = [float(v) for v in lines.get("slerp", "").split()]
    half = math.pi / 8  # 45 degrees about z: (cos 22.5°, 0, 0, sin 22.5°)
    expected = [math.cos(half), 0.0, 0.0, math.sin(half)]
    close = len(found) == 4 and all(
        abs(a - b) <= 1e-12 for a, b in zip(found, expected, strict=True)
    )
    checks.equal("slerp at t = 0.5 within 1e-12 of the 45° rotation", close, True)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dist", type=Path, required=True)
    parser.add_argument("--work", type=Path, required=True)
    parser.add_argument("--sdist-python", type=Path, required=True)
    args = parser.parse_args(argv)
    if not os.environ.get("BLENDER_USER_RESOURCES"):
        raise SystemExit(
            "tests/repo/run.py: run it with `make test-repo` (isolated user directories)"
        )
    checks = Checks()
    try:
        upgrade, repo_module = first_process(args, checks)
        second_process(checks, upgrade, repo_module)
    except Exception as ex:  # a failed step is a failed check, with its message
        checks.failed += 1
        print(f"FAIL {type(ex).__name__}: {ex}")
    print(f"{checks.passed} passed, {checks.failed} failed")
    return 1 if checks.failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
