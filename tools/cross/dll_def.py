"""Write the module-definition (.def) file of a Windows DLL's exported names.

    python3 tools/cross/dll_def.py python311.dll > python311.def

`zig dlltool -d python311.def -l libpython311.dll.a` makes the import library that a MinGW-style
link of the native module needs (the embeddable CPython ships the DLL only, no .lib). Data
exports (PyExc_*, Py*_Type, ...) are listed as functions too: the import library then gives both
the `__imp_` pointer, which the DLL-import declarations of Python's headers use, and a thunk.
"""

import struct
import sys


def exported_names(data):
    """The names in the export directory of a PE32+ image, in the table's order."""
    (pe,) = struct.unpack_from("<I", data, 0x3C)
    if data[pe : pe + 4] != b"PE\0\0":
        raise ValueError("not a PE image")
    _, n_sections, _, _, _, opt_size, _ = struct.unpack_from("<HHIIIHH", data, pe + 4)
    opt = pe + 24
    (magic,) = struct.unpack_from("<H", data, opt)
    if magic != 0x20B:
        raise ValueError("not a PE32+ (64-bit) image")
    export_rva, _ = struct.unpack_from("<II", data, opt + 112)
    sections = []
    for i in range(n_sections):
        base = opt + opt_size + 40 * i
        vsize, vaddr, rsize, raw = struct.unpack_from("<IIII", data, base + 8)
        sections.append((vaddr, max(vsize, rsize), raw))

    def offset(rva):
        for vaddr, size, raw in sections:
            if vaddr <= rva < vaddr + size:
                return rva - vaddr + raw
        raise ValueError(f"RVA {rva:#x} is in no section")

    exports = offset(export_rva)
    (n_names,) = struct.unpack_from("<I", data, exports + 24)
    (names_rva,) = struct.unpack_from("<I", data, exports + 32)
    names = []
    for i in range(n_names):
        (rva,) = struct.unpack_from("<I", data, offset(names_rva) + 4 * i)
        start = offset(rva)
        names.append(data[start : data.index(b"\0", start)].decode("ascii"))
    return names


def main(argv):
    path = argv[1]
    with open(path, "rb") as f:
        names = exported_names(f.read())
    dll = path.replace("\\", "/").rsplit("/", 1)[-1]
    sys.stdout.write(f"LIBRARY {dll}\nEXPORTS\n" + "".join(f"{n}\n" for n in names))


if __name__ == "__main__":
    main(sys.argv)
