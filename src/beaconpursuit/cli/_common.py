"""The former name of :mod:`.common`, kept while ``cli/bench.py`` imports from it."""

from typing import Any

from .common import CONTEXT as _CONTEXT  # noqa: F401 (cli/bench.py imports it)
from .common import Failure
from .common import command as command


def _fail(ctx: Any, error: object) -> None:
    """Raise :class:`~.common.Failure`: one ``error:`` line, exit status 2."""
    raise Failure(error)
