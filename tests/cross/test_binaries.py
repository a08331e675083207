"""The cross-built native modules, read with LLVM's object tools (Debian's `llvm`).

    ORIENTKIT_CROSS_WHEELS=build/cross/wheels python -m pytest tests/cross

macOS modules cannot run here, so what a Mac would check when loading one is checked from the
file: a Mach-O image of the wheel tag's architecture, built for the tag's minimum macOS
(LC_BUILD_VERSION), linking only libSystem (and libc++ if it were shared), with every symbol of
Python's C API bound in the flat namespace, i.e. looked up at load time in the interpreter
(`-undefined dynamic_lookup`: no link to a libpython, so one module serves every CPython 3.X
build) and every other import bound to libSystem or libc++. The Windows modules (also run
under wine by `make test-cross`) import only their CPython's DLL and the system's (KERNEL32,
the Universal CRT): no MinGW or C++ runtime DLL that a Windows machine would lack.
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


def macho_binds(path):
    """{symbol: dylib} of the module's bind, lazy-bind and weak-bind tables: what dyld binds
    each imported symbol to (`flat-namespace`: looked up in every loaded image, which
    `-undefined dynamic_lookup` gives)."""
    table = tool("llvm-objdump", "--macho", "--bind", "--lazy-bind", "--weak-bind", str(path))
    binds, columns = {}, []
    for line in table.splitlines():
        fields = line.split()
        if fields[:1] == ["segment"]:
            columns = fields  # each table's own header (the weak-bind table has no dylib)
        elif line.startswith("__") and "dylib" in columns and len(fields) == len(columns):
            row = dict(zip(columns, fields, strict=True))
            binds.setdefault(row["symbol"], set()).add(row["dylib"])
    return binds


@pytest.mark.parametrize("platform", sorted(MACOS))
@pytest.mark.parametrize("python", PYTHONS)
def test_macos_module(tmp_path, python, platform):
    path = module(tmp_path, python, platform)
    assert path.name == f"_core.cpython-{python}-darwin.so"
    arch, minos = MACOS[platform]
    headers = tool("llvm-objdump", "--macho", "--private-headers", str(path))

    # A dynamic library (dlopen, which Python's importer calls, loads it as it does a bundle).
    magic = re.search(r"MH_MAGIC_64\s+(\S+)\s+\S+\s+\S+\s+(\S+)", headers)
    assert magic, headers[:400]
    assert magic[1] == arch
    assert magic[2] in ("BUNDLE", "DYLIB")

    build = re.findall(r"cmd LC_BUILD_VERSION.*?platform (\S+)\s+.*?minos (\S+)", headers, re.S)
    assert build == [("macos", minos)]

    dylibs = re.findall(r"cmd LC_LOAD_DYLIB\s+cmdsize \d+\s+name (\S+)", headers)
    assert "/usr/lib/libSystem.B.dylib" in dylibs
    assert set(dylibs) <= {"/usr/lib/libSystem.B.dylib", "/usr/lib/libc++.1.dylib"}, dylibs

    undefined = re.findall(
        r"\(undefined\) (?:weak )?external (\S+)",
        tool("llvm-nm", "-m", "--undefined-only", str(path)),
    )
    binds = macho_binds(path)
    python_api = [s for s in undefined if re.match(r"__?Py", s)]
    # An undefined symbol without a bind is one no code the linker kept refers to (dyld never
    # looks it up): nanobind's enum support, stripped as dead code, leaves _PyBaseObject_Type so.
    bound = [s for s in python_api if s in binds]
    assert len(bound) > 100  # nanobind uses over a hundred of them
    for symbol in bound:
        assert binds[symbol] == {"flat-namespace"}, (symbol, binds[symbol])
    others = [s for s in undefined if s not in python_api]
    assert others
    for symbol in others:
        assert binds.get(symbol, set()) <= {"libSystem", "libc++"}, (symbol, binds.get(symbol))
    assert set().union(*binds.values()) <= {"flat-namespace", "libSystem", "libc++"}

    exported = tool("llvm-nm", "-m", "--defined-only", "--extern-only", str(path))
    assert "_PyInit__core" in re.findall(r"external (\S+)", exported)
    assert b"/cross/" not in path.read_bytes()  # no debug map naming the build's objects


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
