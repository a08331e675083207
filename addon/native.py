"""Lazy access to the native module `orientkit_native` that ships inside the add-on.

The add-on registers even when the native module cannot be imported (not built, built for another
Python, a zip for another platform); operators call `load()` in `execute` and report its error
message with `self.report({'ERROR'}, message)` and return {'CANCELLED'} instead of a traceback.
"""

import os
import platform
import sys

_NATIVE_NAME = "orientkit_native"

# (module, None) once the import succeeded, (None, message) once it failed; None before the first
# call. A failed import is not retried: reinstalling the add-on reloads this module anyway.
_result = None


def load():
    """Return `(orientkit_native, None)`, or `(None, message)` if it cannot be imported.

    The message says what is wrong and what to build or install; it is meant for the user, as
    the text of an operator's error report.
    """
    global _result
    if _result is None:
        try:
            from . import orientkit_native
        except ImportError as ex:
            _result = (None, _error_message(ex))
        else:
            _result = (orientkit_native, None)
    return _result


def _error_message(ex):
    here = os.path.dirname(os.path.abspath(__file__))
    found = sorted(name for name in os.listdir(here) if name.startswith(_NATIVE_NAME))
    if found:
        shipped = "the add-on holds " + ", ".join(found)
    else:
        shipped = "the add-on holds no native module (it was packaged without one)"
    python = f"{sys.version_info[0]}.{sys.version_info[1]}"
    machine = f"{sys.platform}-{platform.machine()}"
    return (
        f"orientkit: the native module '{_NATIVE_NAME}' could not be loaded ({ex}); {shipped}, "
        f"and this Blender runs Python {python} on {machine}. Build orientkit for this Python and "
        "platform with `make package` and install build/dist/orientkit-<version>.zip "
        "(Blender 4.2+) or build/dist/orientkit-<version>-legacy.zip (Blender 3.x-4.1) again."
    )
