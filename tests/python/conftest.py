"""pytest configuration for the orientkit_native Python API tests.

Run from the repository root after building the module:
    PYTHONPATH=build/python python3 -m pytest tests/python -q
"""

import importlib.util
import os
import warnings

import pytest
from hypothesis import HealthCheck, settings

# Moderate example counts and no deadlines: no test in this suite depends on timing. The
# examples are the same on every run (derandomize), so that a run's result depends on the code
# alone; ORIENTKIT_HYPOTHESIS_EXPLORE=1 draws new random examples instead, to look for failures.
settings.register_profile(
    "orientkit",
    max_examples=200,
    deadline=None,
    derandomize=not os.environ.get("ORIENTKIT_HYPOTHESIS_EXPLORE"),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.load_profile("orientkit")

# On a failure hypothesis writes a patch with the failing example using libcst, whose import
# emits a DeprecationWarning in some environments (mypy_extensions.TypedDict). Under the
# project's filterwarnings = error that would turn a reported failure into a pytest
# INTERNALERROR that stops the run; import it once here with that warning silenced.
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    try:
        import hypothesis.extra._patching  # noqa: F401
    except ImportError:  # libcst not installed: hypothesis then writes no patches
        pass


def pytest_configure(config):
    if importlib.util.find_spec("orientkit_native") is None:
        raise pytest.UsageError(
            "orientkit_native is not importable: build it first and run with "
            "PYTHONPATH=build/python"
        )
