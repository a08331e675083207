"""The cross-built native modules, read with LLVM's object tools (Debian's `llvm`).

    ORIENTKIT_CROSS_WHEELS=build/cross/wheels python -m pytest tests/cross

macOS modules cannot run here, so what a Mac would check when loading one is checked from the
file: a Mach-O bundle of the wheel tag's architecture, built for the tag's minimum macOS
(LC_BUILD_VERSION), linking only libSystem (and libc++ if it were shared), with every symbol of
Python's C API looked up at load time in the interpreter (`-undefined dynamic_lookup`: no link
to a libpython, so one module serves every CPython 3.X build) and every other import bound to
libSystem or libc++. The Windows modules (also run under wine by `make test-cross`) import only
their CPython's DLL and the system's (KERNEL32, the Universal CRT): no MinGW or C++ runtime DLL
that a Windows machine would lack.
"""

import os
import re
import subprocess
import zipfile
from pathlib import Path

import pytest

WHEELS = Path(os.environ.get("ORIENTKIT_CROSS_WHEELS", "build/cross/wheels"))
PYTHONS = ("311", "313")
MACOS = {"macosx_11_0_arm64": ("ARM64", "11.0"), "macosx_10_15_x86_64": ("X86_64", "10.15")}


def wheel(python, platform):
    found = sorted(WHEELS.glob(f"orientkit_native-*-cp{python}-cp{python}-{platform}.whl"))
    assert len(found) == 1, f"one cp{python} {platform} wheel in {WHEELS}: {found}"
    return found[0]


def module(tmp_path, python, platform):
    """The wheel's compiled module, extracted; its name is the target's extension suffix."""
    with zipfile.ZipFile(wheel(python, platform)) as archive:
        names = [n for n in archive.namelist() if n.startswith("orientkit_native/_core.")]
        assert len(names) == 1, names
        return Path(archive.extract(names[0], tmp_path))


def tool(*args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


@pytest.mark.parametrize("platform", sorted(MACOS))
@pytest.mark.parametrize("python", PYTHONS)
def test_macos_module(tmp_path, python, platform):
    path = module(tmp_path, python, platform)
    assert path.name == f"_core.cpython-{python}-darwin.so"
    arch, minos = MACOS[platform]
    headers = tool("llvm-objdump", "--macho", "--private-headers", str(path))

    magic = re.search(r"MH_MAGIC_64\s+(\S+)\s+\S+\s+\S+\s+(\S+)", headers)
    assert magic, headers[:400]
    assert magic.groups() == (arch, "BUNDLE")

    build = re.findall(r"cmd LC_BUILD_VERSION.*?platform (\S+)\s+.*?minos (\S+)", headers, re.S)
    assert build == [("macos", minos)]

    dylibs = re.findall(r"cmd LC_LOAD_DYLIB\s+cmdsize \d+\s+name (\S+)", headers)
    assert dylibs, headers
    assert set(dylibs) <= {"/usr/lib/libSystem.B.dylib", "/usr/lib/libc++.1.dylib"}
    assert "/usr/lib/libSystem.B.dylib" in dylibs

    undefined = tool("llvm-nm", "-m", "--undefined-only", str(path)).splitlines()
    imports = {}
    for line in undefined:
        found = re.fullmatch(r"\s*\(undefined\) (?:weak )?external (\S+) \((.+)\)", line)
        assert found, line
        imports[found[1]] = found[2]
    python_api = {s: how for s, how in imports.items() if re.match(r"__?Py", s)}
    assert len(python_api) > 100  # pybind11 uses a few hundred of them
    assert set(python_api.values()) == {"dynamically looked up"}
    others = {s: how for s, how in imports.items() if s not in python_api}
    assert others and set(others.values()) <= {"from libSystem", "from libc++"}, others

    exported = tool("llvm-nm", "-m", "--defined-only", "--extern-only", str(path))
    assert re.findall(r"external (\S+)", exported) == ["_PyInit__core"]


UCRT = re.compile(r"api-ms-win-crt-[a-z]+-l1-1-0\.dll")


@pytest.mark.parametrize("python", PYTHONS)
def test_windows_module(tmp_path, python):
    path = module(tmp_path, python, "win_amd64")
    assert path.name == f"_core.cp{python}-win_amd64.pyd"
    headers = tool("llvm-objdump", "-p", str(path))
    assert "file format coff-x86-64" in tool("llvm-objdump", "-f", str(path))
    dlls = re.findall(r"DLL Name: (\S+)", headers)
    assert f"python{python}.dll" in dlls
    assert "KERNEL32.dll" in dlls
    assert all(d in (f"python{python}.dll", "KERNEL32.dll") or UCRT.fullmatch(d) for d in dlls), (
        dlls
    )
    exports = re.findall(r"^\s+\d+\s+0x[0-9a-f]+\s+(\S+)$", headers, re.M)
    assert "PyInit__core" in exports
