"""Copy the running interpreter's pyconfig.h into DIR for compilers of another target.

    python tools/pyconfig_h.py DIR

Debian's /usr/include/python3.X/pyconfig.h is a multiarch wrapper: it includes
<x86_64-linux-gnu/python3.X/pyconfig.h> from /usr/include/<triplet>, a directory only Debian's
own compilers search. zig, building for another glibc or for macOS, does not. DIR receives the
real header as DIR/pyconfig.h (for a build that puts DIR on its include path in place of the
interpreter's) and, when the interpreter's header is such a wrapper, also at the path the wrapper
includes, DIR/<triplet>/python3.X/pyconfig.h (for a build that keeps the interpreter's include
directory: `-isystem DIR` resolves the wrapper's include). Other interpreters (pyenv, upstream
builds) have a plain pyconfig.h, which is copied as it is.
"""

import re
import shutil
import sys
import sysconfig
from pathlib import Path


def real_pyconfig_h() -> tuple[Path, str | None]:
    """The header with the configuration itself, and the include path a wrapper names (or None)."""
    header = Path(sysconfig.get_config_h_filename())
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if not multiarch:
        return header, None
    wrapped = f"{multiarch}/python{sys.version_info[0]}.{sys.version_info[1]}/pyconfig.h"
    if not re.search(rf"#\s*include\s*<{re.escape(wrapped)}>", header.read_text()):
        return header, None
    for include_dir in (header.parent.parent, Path("/usr/include")):
        if (include_dir / wrapped).is_file():
            return include_dir / wrapped, wrapped
    raise SystemExit(f"{header} includes <{wrapped}>, which is not installed")


def main() -> None:
    if len(sys.argv) != 2:
        raise SystemExit(__doc__)
    dest = Path(sys.argv[1])
    source, wrapped = real_pyconfig_h()
    dest.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, dest / "pyconfig.h")
    if wrapped:
        (dest / wrapped).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source, dest / wrapped)
    print(dest)


if __name__ == "__main__":
    main()
