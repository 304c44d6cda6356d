"""Optional components some tests need: a skip where they are absent, a failure in CI.

CI (the environment variable ``CI`` set, as CI services and ``.ci/run`` do) installs every
one of them (the ``[test]`` extra, Chromium from apt), so a missing one there is a broken
install, not a reason to skip: the test fails with the reason instead.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType
from typing import NoReturn

import pytest


def in_ci() -> bool:
    """Whether these tests run under CI (``CI`` set to anything but "", "0", "false")."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def missing(reason: str) -> NoReturn:
    """Skip the test with `reason`, or fail it under CI."""
    if in_ci():
        pytest.fail(f"{reason} (CI must provide it: the [test] extra and .ci/run)", pytrace=False)
    pytest.skip(reason)


def require_module(name: str, reason: str) -> ModuleType:
    """Import `name`, or :func:`missing` with `reason` and the import error."""
    try:
        return importlib.import_module(name)
    except ImportError as err:
        why = f"{reason}: {err}"
    missing(why)  # outside the handler: no chained traceback
