"""Write orientkit_native's source distribution, carrying its own copy of Eigen.

    python tools/sdist.py --out DIR [--eigen /usr/include/eigen3] [--version X.Y.Z]

The files git tracks (and untracked ones it does not ignore) are copied to DIR/src-<version>,
Eigen's headers (the `Eigen` folder of --eigen, Debian's libeigen3-dev by default) to its
third_party/eigen, and the sdist is built there by scikit-build-core's PEP 517 hook, run by the
Python running this script (it needs scikit-build-core: tools/requirements-wheel.txt). So
`pip install orientkit_native-<version>.tar.gz` builds on a machine without Eigen
(CMakeLists.txt falls back to third_party/eigen).

--version writes another version into the copy's blender_manifest.toml and addon/__init__.py
(the tests of the extension repository build the next release this way); the sdist of the
checkout's own version is what the release workflow publishes. Prints the sdist's path.
"""

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tools/version.py, the version's reader
import version as VERSION  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EIGEN_LICENCE = "COPYING.MPL2"


class SdistError(Exception):
    pass


def source_files(root):
    """The paths (relative to `root`) git tracks or would track: what a clone of the tree holds."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=root,
        check=True,
        capture_output=True,
    ).stdout.decode()
    return sorted(p for p in listed.split("\0") if p and (root / p).is_file())


def set_version(src, version):
    """Write `version` into src's blender_manifest.toml and addon/__init__.py's bl_info."""
    if not re.fullmatch(r"[0-9]+\.[0-9]+\.[0-9]+", version):
        raise SdistError(f"--version must be X.Y.Z, not {version!r}")
    manifest = src / "blender_manifest.toml"
    text, n = re.subn(r'(?m)^version\s*=\s*"[^"]*"', f'version = "{version}"', manifest.read_text())
    init = src / "addon" / "__init__.py"
    numbers = ", ".join(version.split("."))
    code, m = re.subn(r'("version":\s*)\([0-9, ]+\)', rf"\g<1>({numbers})", init.read_text())
    if n != 1 or m != 1:
        raise SdistError("cannot find the version in blender_manifest.toml and bl_info")
    manifest.write_text(text)
    init.write_text(code)


def copy_eigen(eigen, src):
    """Eigen's `Eigen` header folder and its licence into src/third_party/eigen."""
    if not (eigen / "Eigen" / "Core").is_file():
        raise SdistError(f"no Eigen headers in {eigen} (Debian: apt-get install libeigen3-dev)")
    target = src / "third_party" / "eigen"
    shutil.copytree(eigen / "Eigen", target / "Eigen")
    licence = Path("/usr/share/common-licenses/MPL-2.0")
    if (eigen / EIGEN_LICENCE).is_file():
        licence = eigen / EIGEN_LICENCE
    if not licence.is_file():
        raise SdistError(f"no MPL-2.0 text for Eigen's copy (looked in {eigen} and {licence})")
    shutil.copyfile(licence, target / EIGEN_LICENCE)


def build_sdist(out, eigen, version=None):
    out = out.resolve()
    src = out / f"src-{version or VERSION.version()}"
    shutil.rmtree(src, ignore_errors=True)
    for relative in source_files(ROOT):
        (src / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / relative, src / relative)
    if version:
        set_version(src, version)
    copy_eigen(eigen, src)
    hook = "import sys, scikit_build_core.build as b; print(b.build_sdist(sys.argv[1]))"
    done = subprocess.run(
        [sys.executable, "-c", hook, str(out)], cwd=src, check=True, capture_output=True
    )
    return out / done.stdout.decode().strip().splitlines()[-1]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--eigen", type=Path, default=Path("/usr/include/eigen3"))
    parser.add_argument("--version", help="write this version into the copy (X.Y.Z)")
    args = parser.parse_args(argv)
    try:
        print(build_sdist(args.out, args.eigen, args.version))
    except (SdistError, subprocess.CalledProcessError) as ex:
        detail = getattr(ex, "stderr", b"") or b""
        print(f"tools/sdist.py: error: {ex}\n{detail.decode()}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
