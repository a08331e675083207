"""Print CHANGELOG.md's section for a version: the text of that version's GitHub release.

    python tools/release_notes.py [VERSION]     (default: blender_manifest.toml's version)

The section is everything between the `## VERSION` heading and the next `## ` heading, without
either heading. Exits with 1 and a message when the changelog has no such section, so a
release cannot be published without notes.
"""

import argparse
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tools/version.py, the version's reader
import version as VERSION  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def section(changelog, version):
    """The stripped text of `version`'s section of `changelog`, or None if there is none."""
    match = re.search(rf"(?ms)^## {re.escape(version)}[ \t]*\n(?P<body>.*?)(?=^## |\Z)", changelog)
    return match["body"].strip() if match and match["body"].strip() else None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("version", nargs="?")
    args = parser.parse_args(argv)
    version = args.version or VERSION.version()
    notes = section((ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), version.lstrip("v"))
    if notes is None:
        print(
            f"tools/release_notes.py: CHANGELOG.md has no section '## {version}'", file=sys.stderr
        )
        return 1
    print(notes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
