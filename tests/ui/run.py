"""Run tests/ui/session.py in Blender with a window on a virtual X server and report its checks.

    python3 tests/ui/run.py --blender blender --dist build/dist --out build/ui

Xvfb (through xvfb-run, a free display number) with Mesa's software OpenGL, no window manager;
the session drives the window with xdotool and reads screenshots with tesseract. The screenshots
are the X server's own image of the screen (Xvfb's -fbdir, tests/ui/xscreen.py), the same in
every Blender (Blender 4.3's and 5.2's screenshot operator gives a black image here). Blender's user
directories must be isolated as for tests/blender (BLENDER_USER_RESOURCES and the others set by
tools/blender.mk). The last line printed is `N passed, N failed`; the exit status is 0 only if
every check passed and the session ran to its end.
"""

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(prog="tests/ui/run.py", description=__doc__.split("\n")[0])
    parser.add_argument("--blender", default="blender")
    parser.add_argument("--dist", type=lambda p: Path(p).resolve(), required=True)
    parser.add_argument("--out", type=lambda p: Path(p).resolve(), required=True)
    parser.add_argument("--timeout", type=float, default=240.0)
    parser.add_argument(
        "--session", default="session.py", help="the session script beside this one to run"
    )
    args = parser.parse_args()
    for tool in ("xvfb-run", "xdotool", "tesseract"):
        if shutil.which(tool) is None:
            sys.exit(f"tests/ui/run.py: {tool} is missing (make test-ui installs it)")
    if not os.environ.get("BLENDER_USER_RESOURCES"):
        sys.exit("tests/ui/run.py: BLENDER_USER_RESOURCES is not set (run it with make test-ui)")
    shutil.rmtree(args.out, ignore_errors=True)
    args.out.mkdir(parents=True)
    results = args.out / "results.json"
    fbdir = Path(tempfile.mkdtemp(prefix="orientkit-xvfb-"))
    command = [
        "xvfb-run",
        "--auto-servernum",
        f"--server-args=-screen 0 1280x800x24 -fbdir {fbdir}",
        args.blender,
        "--factory-startup",
        "--python",
        str(HERE / args.session),
        "--",
        "--dist",
        str(args.dist),
        "--out",
        str(args.out),
        "--fbdir",
        str(fbdir),
    ]
    log = args.out / "blender.log"
    # Debian's Blender takes its Python home from the first python3 on PATH; an interpreter
    # running this script may have put its own directory first (pyenv does), whose Python has
    # none of Debian's packages (numpy), so Blender gets PATH without the directories whose
    # python3 is another interpreter than Debian's. The system's own directories stay (they
    # hold xvfb-run and blender), also when Debian's python3 runs this script.
    debian = Path("/usr/bin/python3").resolve()

    def foreign_python(directory: str) -> bool:
        candidate = Path(directory) / "python3"
        return candidate.exists() and candidate.resolve() != debian

    path = [p for p in os.environ.get("PATH", "").split(os.pathsep) if p and not foreign_python(p)]
    env = {**os.environ, "PATH": os.pathsep.join(path)}
    with log.open("w") as out:
        # A session of its own: on a timeout the whole group (xvfb-run, Xvfb, Blender) ends.
        process = subprocess.Popen(
            command, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
        try:
            status = process.wait(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
            status = "timeout"
        finally:
            shutil.rmtree(fbdir, ignore_errors=True)
    checks = json.loads(results.read_text()) if results.is_file() else []
    for check in checks:
        mark = "ok" if check["ok"] else "FAILED"
        detail = check["detail"] if not check["ok"] else ""
        print(f"{mark:6} {check['check']} {detail}".rstrip())
    failed = sum(not c["ok"] for c in checks)
    if not checks or status != 0:
        print(f"the session did not finish (exit status {status}); see {log}")
        failed += 1
    print(f"{len(checks) - sum(not c['ok'] for c in checks)} passed, {failed} failed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
