"""The former name of :mod:`.common`, kept while ``cli/bench.py`` imports from it."""

from .common import _CONTEXT as _CONTEXT
from .common import _fail as _fail
from .common import command as command
