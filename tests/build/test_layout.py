"""README's Layout names every folder of the repository (each top-level folder, each folder of
tools/, bench/, farm/ and native/) and every test suite (each folder of tests/), as git lists
them."""

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent.parent


def layout():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.search(r"(?ms)^## Layout\n\n```\n(?P<body>.*?)^```", readme)["body"]


def folders():
    files = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout.split()
    found = set()
    for path in files:
        parts = path.split("/")
        if len(parts) > 1:
            found.add(parts[0])
        if len(parts) > 2 and parts[0] in ("tests", "tools", "bench", "farm", "native"):
            found.add("/".join(parts[:2]))
    return found


def test_layout_names_every_folder_and_suite():
    text = layout()
    missing = []
    for folder in sorted(folders()):
        top, _, sub = folder.partition("/")
        if sub:
            # A sub-folder is named as its path or, in its parent's entry, as "<name>/".
            named = re.search(rf"(?m)^{re.escape(folder)}\b", text) or f"{sub}/" in text
        else:
            named = re.search(rf"(?m)^{re.escape(top)}/", text)
        if not named:
            missing.append(folder)
    assert missing == []
    suites = {f for f in folders() if f.startswith("tests/")}
    assert len(suites) >= 9
    for suite in suites:
        assert re.search(rf"(?m)^{re.escape(suite)}\s", text), suite
