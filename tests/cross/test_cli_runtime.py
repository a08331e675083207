"""The parts of addon/cli.py that run without Blender, on Linux (tests/cross) and on Windows: the
same file runs in the embeddable CPython 3.11 and 3.13 under wine (`make test-cross-windows`).

- The module imports: its C-runtime handle (cli._LIBC, for flushing Blender's printf output) is
  the process's C library on POSIX and the Universal CRT on Windows, where `ctypes.CDLL(None)`
  raises TypeError and once stopped `blender -c orientkit`, the script CLI and both farm
  templates at import.
- Inside `_stdout_to_stderr()` what Python and the C runtime print goes to standard error and
  only the summary to standard output, even though the C runtime buffers its output to a pipe:
  the C text is written through the stdio functions CPython itself links (Windows: the CRT's API
  set, api-ms-win-crt-stdio, which Blender imports too), not through cli._LIBC.
- Run as a script without bpy, the CLI is the launcher: a Blender that is not there is exit
  status 1 (retry, another worker may have it) with a message, and nothing on standard output.

`--help` and the exit status of bad options need bpy: the parser is built from the job options
(addon/jobs.py), whose modules read Blender's RNA at import; tests/blender/test_cli.py runs them
in every Blender.
"""

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "addon" / "cli.py"
WINDOWS = sys.platform == "win32"


def load_cli():
    spec = importlib.util.spec_from_file_location("orientkit_cli", CLI)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run_python(*args):
    # Without PYTHONUNBUFFERED, which would make CPython unbuffer the C runtime's streams too
    # (setvbuf at start-up): the C text must be buffered, as Blender's is, for the check to bite.
    # Standard input a pipe as well: CPython 3.13 under wine 8 starts only with piped streams.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    return subprocess.run(
        [sys.executable, *args], input="", capture_output=True, text=True, timeout=120, env=env
    )


def test_imports_with_a_c_runtime_handle():
    cli = load_cli()
    assert cli._LIBC is not None
    if WINDOWS:
        assert Path(cli._LIBC._name).stem.lower() == "ucrtbase", cli._LIBC._name
    cli._flush_all()


REDIRECTED = r"""
import ctypes, importlib.util, os, sys
spec = importlib.util.spec_from_file_location("orientkit_cli", sys.argv[1])
cli = importlib.util.module_from_spec(spec)
spec.loader.exec_module(cli)
stdio = ctypes.CDLL("api-ms-win-crt-stdio-l1-1-0" if sys.platform == "win32" else None)
with cli._stdout_to_stderr() as stdout:
    print("printed by Python")
    stdio.puts(b"printed by the C runtime")
    os.write(stdout, b"the summary\n")
"""


def test_c_runtime_output_goes_to_stderr_and_only_the_summary_to_stdout():
    run = run_python("-c", REDIRECTED, str(CLI))
    assert run.returncode == 0, run.stderr
    assert run.stdout.replace("\r\n", "\n") == "the summary\n", run.stdout
    assert "printed by Python" in run.stderr
    assert "printed by the C runtime" in run.stderr


def test_launcher_without_that_blender_is_status_1(tmp_path):
    missing = tmp_path / ("no-such-blender.exe" if WINDOWS else "no-such-blender")
    run = run_python(str(CLI), "--blender", str(missing), "bake", str(tmp_path / "shot.blend"))
    assert run.returncode == 1, run.stdout + run.stderr
    assert "cannot run Blender" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr, run.stderr
    assert run.stdout == ""
