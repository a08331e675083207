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
- The cp312-abi3 wheel installs on CPython 3.12 and every later one (its tag, as pip's own tag
  logic in `packaging` reads it), and its module imports only CPython 3.12's limited API: every
  Python symbol it needs is declared by CPython's headers under Py_LIMITED_API 0x030C0000
  (the headers of $ORIENTKIT_LIMITED_API_HEADERS, 3.12 or newer, preprocessed by the C compiler).
  The cp313 wheel holds that same package byte for byte.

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
# The wheels' python-abi tags. cp314: Debian sid's Blender 5.2.2 (tools/wheels.mk builds it from
# sid's headers); cp312-abi3: pip on CPython 3.12 and later (never in Blender's zips).
WHEEL_TAGS = ("cp311-cp311", "cp312-abi3", "cp313-cp313", "cp314-cp314")
ABI3_TAG = "cp312-abi3"
PLATFORM = "manylinux_2_28_x86_64"
# The extension module of each wheel: pip's build on CPython 3.12+ (cp313, cp312-abi3) is the
# stable-ABI module; the cp311 build and the headers-only cp314 build are version-specific
# (CMakeLists.txt, tools/wheels.mk).
MODULES = {
    "cp311-cp311": "_core.cpython-311-x86_64-linux-gnu.so",
    "cp312-abi3": "_core.abi3.so",
    "cp313-cp313": "_core.abi3.so",
    "cp314-cp314": "_core.cpython-314-x86_64-linux-gnu.so",
}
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
    """{python-abi tag: wheel path}, exactly one per tag."""
    found = {}
    for path in sorted(_env_dir("ORIENTKIT_WHEELS").glob("orientkit_native-*.whl")):
        tag = "-".join(path.name.split("-")[2:4])
        assert tag not in found, f"two {tag} wheels: {found[tag].name}, {path.name}"
        found[tag] = path
    assert sorted(found) == sorted(WHEEL_TAGS), f"wheels found: {sorted(found)}"
    return found


def wheel_module(wheel):
    """(name, bytes) of the one compiled module in a wheel."""
    with zipfile.ZipFile(wheel) as archive:
        names = [n for n in archive.namelist() if n.endswith(".so")]
        assert len(names) == 1, names
        return names[0], archive.read(names[0])


def package_files(wheel):
    """{name: bytes} of the package orientkit_native/ in a wheel."""
    with zipfile.ZipFile(wheel) as archive:
        return {
            n: archive.read(n) for n in archive.namelist() if n.startswith("orientkit_native/")
        }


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


def test_one_wheel_per_blender_python_and_the_abi3_one(shipped):
    for tag, wheel in shipped.items():
        assert wheel.name == f"orientkit_native-{VERSION}-{tag}-{PLATFORM}.whl"
        with zipfile.ZipFile(wheel) as archive:
            names = set(archive.namelist())
            wheel_file = archive.read(f"orientkit_native-{VERSION}.dist-info/WHEEL").decode()
        assert re.findall(r"(?m)^Tag: (.+)$", wheel_file) == [f"{tag}-{PLATFORM}"], wheel_file
        assert [n for n in names if n.startswith("orientkit_native/_core")] == [
            f"orientkit_native/{MODULES[tag]}"
        ]
        for typed in ("__init__.py", "__init__.pyi", "py.typed"):
            assert f"orientkit_native/{typed}" in names


@pytest.mark.parametrize("minor", [11, 12, 13, 14, 15, 20])
def test_the_abi3_wheel_installs_on_cpython_3_12_and_later(shipped, minor):
    # pip's own tag logic: the tags CPython 3.<minor> on this platform accepts.
    from packaging.tags import Tag, cpython_tags
    from packaging.utils import parse_wheel_filename

    (tag,) = parse_wheel_filename(shipped[ABI3_TAG].name)[3]
    assert tag == Tag("cp312", "abi3", PLATFORM)
    accepted = set(cpython_tags((3, minor), abis=[f"cp3{minor}"], platforms=[PLATFORM]))
    assert (tag in accepted) == (minor >= 12)
    # And a per-version wheel only on its own CPython (so 3.15 needs the abi3 one).
    (own,) = parse_wheel_filename(shipped["cp313-cp313"].name)[3]
    assert (own in accepted) == (minor == 13)


def limited_api_names():
    """The functions and data CPython's headers declare under Py_LIMITED_API 0x030C0000 (the
    stable ABI of 3.12): Python.h preprocessed by the C compiler, each exported declaration's
    name."""
    headers = _env_dir("ORIENTKIT_LIMITED_API_HEADERS")
    text = subprocess.run(
        ["cc", "-E", "-P", "-DPy_LIMITED_API=0x030C0000", f"-I{headers}", "-x", "c", "-"],
        input="#include <Python.h>\n",
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    exported = '__attribute__ ((visibility ("default")))'
    attribute = re.compile(r"__attribute__\s*\(\((?:[^()]|\((?:[^()]|\([^()]*\))*\))*\)\)")
    names = set()
    for statement in text.split(";"):
        if exported not in statement:
            continue
        declaration = attribute.sub(" ", statement.split(exported, 1)[1])
        # A pointer (int (*PyOS_InputHook)(void)), a function, else data: the last word.
        pointer = re.match(r"[^(]*\(\s*\*\s*(\w+)\s*\)", declaration)
        function = re.search(r"(\w+)\s*\(", declaration)
        last = re.findall(r"\w+", declaration)[-1]
        names.add(pointer[1] if pointer else function[1] if function else last)
    return names


def python_imports(data):
    return {s for s in undefined_symbols(ELFFile(io.BytesIO(data))) if s.startswith(("Py", "_Py"))}


def test_the_abi3_module_imports_the_limited_api_of_3_12_only(shipped):
    limited = limited_api_names()
    # The oracle itself: 3.12's stable ABI has these, not 3.13's additions nor the full API's.
    assert {"PyType_FromMetaclass", "PyObject_Vectorcall", "PyUnicode_AsUTF8AndSize"} <= limited
    assert not {"PyLong_AsInt", "PyDict_GetItemRef", "_PyObject_MakeTpCall"} & limited
    _, module = wheel_module(shipped[ABI3_TAG])
    imports = python_imports(module)
    assert "PyModule_Create2" in imports or "PyModuleDef_Init" in imports, sorted(imports)
    assert imports <= limited, sorted(imports - limited)
    # The check has teeth: the version-specific cp311 module needs more than the limited API.
    assert python_imports(wheel_module(shipped["cp311-cp311"])[1]) - limited
    # The cp313 wheel (Blender's) carries the very same package.
    assert package_files(shipped["cp313-cp313"]) == package_files(shipped[ABI3_TAG])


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
