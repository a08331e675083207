"""What ships: the orientkit_native wheels in $ORIENTKIT_WHEELS (tools/wheels.mk) and the module of
the development build in $ORIENTKIT_DEV_MODULE_DIR.

- Release builds define NDEBUG: no module calls glibc's `__assert_fail`, so no Eigen or nanobind
  assert can abort the Blender that loaded it instead of raising ValueError.
- The wheels load on every Linux that Blender's own builds support: `auditwheel show` places them
  in manylinux_2_28 or older, and, read independently from their ELF files, they need glibc 2.28
  or older, no libstdc++ or libgcc, and only the system libraries of the manylinux policy.
- One version everywhere: each wheel's metadata carries blender_manifest.toml's version.
- Each wheel carries LICENSE and THIRD_PARTY_NOTICES.md, the repository's own, in its
  .dist-info/licenses/ and named by License-File in its METADATA (PEP 639).

Run with .venv's python (pyelftools and auditwheel come with requirements.txt).
"""

import io
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from elftools.elf.dynamic import DynamicSection
from elftools.elf.elffile import ELFFile
from elftools.elf.gnuversions import GNUVerNeedSection

ROOT = Path(__file__).resolve().parent.parent.parent
VERSION = tomllib.loads((ROOT / "blender_manifest.toml").read_text())["version"]
# cp314: Debian sid's Blender 5.2.2 (tools/wheels.mk builds it from sid's headers).
PYTHON_TAGS = ("cp311", "cp313", "cp314")
LICENCE_FILES = ("LICENSE", "THIRD_PARTY_NOTICES.md")
# The libraries the manylinux_2_28 policy lets a wheel link without bundling them.
SYSTEM_LIBRARIES = {
    "libc.so.6",
    "libm.so.6",
    "libpthread.so.0",
    "libdl.so.2",
    "librt.so.1",
    "ld-linux-x86-64.so.2",
}
GLIBC_LIMIT = (2, 28)


def _env_dir(name):
    value = os.environ.get(name)
    if not value:
        raise pytest.UsageError(f"set {name} (make test-wheels does)")
    return Path(value)


def wheels():
    """{python tag: wheel path}, exactly one per tag."""
    found = {}
    for path in sorted(_env_dir("ORIENTKIT_WHEELS").glob("orientkit_native-*.whl")):
        tag = path.name.split("-")[2]
        assert tag not in found, f"two {tag} wheels: {found[tag].name}, {path.name}"
        found[tag] = path
    assert sorted(found) == sorted(PYTHON_TAGS), f"wheels found: {sorted(found)}"
    return found


def wheel_module(wheel):
    """(name, bytes) of the one compiled module in a wheel."""
    with zipfile.ZipFile(wheel) as archive:
        names = [n for n in archive.namelist() if n.endswith(".so")]
        assert len(names) == 1, names
        return names[0], archive.read(names[0])


def dev_modules():
    return sorted(_env_dir("ORIENTKIT_DEV_MODULE_DIR").glob("orientkit_native/_core*.so"))


def undefined_symbols(elf):
    symbols = elf.get_section_by_name(".dynsym")
    return {s.name for s in symbols.iter_symbols() if s.entry.st_shndx == "SHN_UNDEF" and s.name}


def needed_libraries(elf):
    return {
        tag.needed
        for section in elf.iter_sections()
        if isinstance(section, DynamicSection)
        for tag in section.iter_tags()
        if tag.entry.d_tag == "DT_NEEDED"
    }


def needed_versions(elf):
    """{library: {version names}} from the ELF's version-needed section."""
    out = {}
    for section in elf.iter_sections():
        if isinstance(section, GNUVerNeedSection):
            for needed, auxiliaries in section.iter_versions():
                out.setdefault(needed.name, set()).update(aux.name for aux in auxiliaries)
    return out


def glibc_version(name):
    match = re.fullmatch(r"GLIBC_(\d+)\.(\d+)(?:\.\d+)?", name)
    return (int(match[1]), int(match[2])) if match else None


@pytest.fixture(scope="module")
def shipped():
    return wheels()


def test_one_wheel_per_blender_python(shipped):
    for tag, wheel in shipped.items():
        assert wheel.name == f"orientkit_native-{VERSION}-{tag}-{tag}-manylinux_2_28_x86_64.whl"
        with zipfile.ZipFile(wheel) as archive:
            names = set(archive.namelist())
        python = f"{tag[2]}{tag[3:]}"
        # pip's build on CPython 3.12+ (cp313) is the stable-ABI module; the cp311 build and the
        # headers-only cp314 build are version-specific (CMakeLists.txt, tools/wheels.mk).
        module = (
            "_core.abi3.so" if tag == "cp313" else f"_core.cpython-{python}-x86_64-linux-gnu.so"
        )
        assert [n for n in names if n.startswith("orientkit_native/_core")] == [
            f"orientkit_native/{module}"
        ]
        for typed in ("__init__.py", "__init__.pyi", "py.typed"):
            assert f"orientkit_native/{typed}" in names


def test_wheel_metadata_carries_the_manifest_version(shipped):
    for wheel in shipped.values():
        with zipfile.ZipFile(wheel) as archive:
            metadata = archive.read(f"orientkit_native-{VERSION}.dist-info/METADATA").decode()
        assert re.search(rf"(?m)^Version: {re.escape(VERSION)}$", metadata)
        assert re.search(r"(?m)^Requires-Dist: numpy", metadata)


def test_wheels_carry_the_licence_and_the_notices(shipped):
    info = f"orientkit_native-{VERSION}.dist-info"
    for wheel in shipped.values():
        with zipfile.ZipFile(wheel) as archive:
            metadata = archive.read(f"{info}/METADATA").decode()
            for name in LICENCE_FILES:
                assert archive.read(f"{info}/licenses/{name}") == (ROOT / name).read_bytes(), (
                    wheel.name,
                    name,
                )
                assert re.search(rf"(?m)^License-File: {re.escape(name)}$", metadata), name
        assert re.search(r"(?m)^License-Expression: GPL-3\.0-or-later$", metadata)


@pytest.mark.parametrize("source", ["wheels", "development build"])
def test_release_modules_have_no_asserts(shipped, source):
    if source == "wheels":
        modules = [wheel_module(w) for w in shipped.values()]
    else:
        modules = [(p.name, p.read_bytes()) for p in dev_modules()]
        assert len(modules) == 1, modules
    for name, data in modules:
        elf = ELFFile(io.BytesIO(data))
        symbols = undefined_symbols(elf)
        # Sanity: the reader sees the module's real imports.
        assert "malloc" in symbols or "memcpy" in symbols, name
        assert "__assert_fail" not in symbols, f"{name} was built without NDEBUG"


def test_wheels_need_glibc_2_28_and_system_libraries_only(shipped):
    for wheel in shipped.values():
        name, data = wheel_module(wheel)
        elf = ELFFile(io.BytesIO(data))
        assert needed_libraries(elf) <= SYSTEM_LIBRARIES, (name, needed_libraries(elf))
        versions = needed_versions(elf)
        glibc = [glibc_version(v) for names in versions.values() for v in names]
        assert glibc and None not in glibc, versions
        assert max(glibc) <= GLIBC_LIMIT, (name, max(glibc))
        assert not any(
            v.startswith(("GLIBCXX", "CXXABI", "GCC_")) for n in versions.values() for v in n
        )


def test_auditwheel_places_them_in_manylinux_2_28_or_older(shipped):
    for wheel in shipped.values():
        result = subprocess.run(
            [sys.executable, "-m", "auditwheel", "show", str(wheel)],
            capture_output=True,
            text=True,
            check=True,
        )
        text = " ".join(result.stdout.split())
        tags = [(int(a), int(b)) for a, b in re.findall(r'"manylinux_(\d+)_(\d+)_x86_64"', text)]
        assert tags, text
        assert min(tags) <= GLIBC_LIMIT, text
