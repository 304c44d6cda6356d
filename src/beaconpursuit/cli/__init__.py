"""The ``beaconpursuit`` command line.

Subcommands live in the registry :data:`COMMANDS` (name -> :class:`click.Command`), which the
group :func:`cli` is built from; add a command by defining it in a module of this package,
registering it with :func:`command`, and importing that module below. This package is the only
place that parses arguments, prints for the user or exits.

* :mod:`.common` - exit codes, the registry, the one error handler, output helpers;
* :mod:`.options` - the options several commands share, and the option types;
* :mod:`.progress` - the progress bar of the long commands and their ``--quiet``;
* :mod:`.run` - ``run``;
* :mod:`.equilibria` - ``equilibria``;
* :mod:`.pure_shape` - ``portrait``, ``manifold``;
* :mod:`.stability` - ``stability``, ``stability-path``;
* :mod:`.stability_map` - ``stability-map``;
* :mod:`.continuation` - ``continue``;
* :mod:`.design` - ``design``;
* :mod:`.robots` - ``export robotarium``, ``robustness``;
* :mod:`.paper` - ``figure``, ``reproduce``, ``report``, ``animate``;
* :mod:`.ensemble` - ``sweep``, ``basins``, ``sweep-plot``;
* :mod:`.orbits` - ``orbits``;
* :mod:`.explore` - ``explore`` (the browser page; the ``explore`` extra);
* :mod:`.validate` - ``validate``.

Bad input of any kind (a missing file, malformed TOML, an unknown key, a value that breaks a
rule, a usage error) gives one line ``error: ...`` on stderr and exit status 2, never a
traceback: the commands raise, and :class:`.common.Group` turns each error into its line and
exit status. Nothing heavy (numpy, numba, scipy, matplotlib, xarray, rich) is imported at module
level, so ``beaconpursuit --help`` stays fast: each command imports what it needs.
"""

from __future__ import annotations

import click

from .. import __version__
from .common import COMMANDS as COMMANDS
from .common import CONTEXT, Group
from .common import EXIT_BAD_INPUT as EXIT_BAD_INPUT
from .common import EXIT_OK as EXIT_OK
from .common import EXIT_STOPPED as EXIT_STOPPED
from .common import command as command

# Each import registers its commands in COMMANDS; the order here is the registry's order.
# isort: off
from . import run as run
from . import equilibria as equilibria
from . import pure_shape as pure_shape
from . import stability as stability
from . import stability_map as stability_map
from . import continuation as continuation
from . import design as design
from . import robots as robots
from . import paper as paper
from . import ensemble as ensemble
from . import orbits as orbits
from . import bench as bench
from . import validate as validate
from . import explore as explore
# isort: on

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_OK", "EXIT_STOPPED", "cli", "command", "main"]


@click.group(cls=Group, context_settings=CONTEXT)
@click.version_option(__version__, "-V", "--version", prog_name="beaconpursuit")
def cli() -> None:
    """Beacon-referenced cyclic pursuit (Galloway and Dey): simulate, store and plot.

    \b
    Example:
      beaconpursuit run examples/circling.toml

    Bad input gives one line "error: ..." on stderr and exit status 2; a run that stops early
    (collision) exits with 1; Ctrl-C exits with 130. Run "beaconpursuit COMMAND --help" for a
    command's options.
    """


for _name, _command in COMMANDS.items():
    cli.add_command(_command, _name)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``beaconpursuit`` console script and of ``python -m beaconpursuit``."""
    cli.main(args=argv, prog_name="beaconpursuit")
