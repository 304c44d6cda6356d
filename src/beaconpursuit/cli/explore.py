"""``beaconpursuit explore``: serve the interactive explorer (:mod:`beaconpursuit.views.explore`).

The page needs the ``explore`` extra (Panel, Bokeh); without it the command says how to
install it in one line and exits with 2. The address is the loopback one unless ``--host``
names another, which is served with a warning on stderr. Ctrl-C stops the server: exit 0.
"""

from __future__ import annotations

import click

from .common import Failure, command

_LOOPBACK = "127.0.0.1"
"""``beaconpursuit.views.explore.server.LOOPBACK``, kept here so that ``--help`` imports nothing."""


@command("explore")
@click.argument("scenario", metavar="[SCENARIO]", required=False)
@click.option(
    "--port",
    type=click.IntRange(0, 65535),
    default=0,
    help="The port to serve on [default: 0, a free port the system picks].",
)
@click.option(
    "--host",
    default=_LOOPBACK,
    show_default=True,
    help="The address to serve on. Another than the loopback address lets other machines "
    "open the page and run simulations here: it is served with a warning.",
)
@click.option("--no-browser", is_flag=True, help="Do not open the page in a web browser.")
def explore_command(scenario: str | None, port: int, host: str, no_browser: bool) -> None:
    """Serve the interactive explorer: drag the parameters, see the theory and the motion.

    One page in the web browser: inputs for n, lam, mu, alpha0 and alpha (common or per
    agent), the beacon's motion, the pursuit graph and the seed; the stability map of two
    parameters (a click moves them there); the circling equilibria of Theorem 1 with the
    verdicts of Theorem 2; the phase portrait for n = 3; a live run from the seed. Buttons
    save the setting as a scenario file, save the picture, and copy the command that
    reproduces the run.

    SCENARIO (a scenario file, or the name of a shipped one: circling, spiral) is where the
    page starts [default: the parameters of Figure 2]. Prints "Explorer at URL" and serves
    until Ctrl-C (exit status 0). Needs the explore extra: pip install "beaconpursuit[explore]".

    \b
    Example:
      beaconpursuit explore --no-browser --port 5006
    """
    import functools

    from ..views.explore import session
    from ..views.explore.page import explore, panel_module
    from ..views.explore.server import serve
    from .paper import load_named_scenario

    panel_module()  # a missing extra is one line, before anything else
    setting = None
    if scenario is not None:
        setting = session.setting_from_scenario(load_named_scenario(scenario))

    def say(line: str) -> None:
        click.echo(line, err=line.startswith("warning:"))

    try:
        serve(functools.partial(explore, setting), host=host, port=port, show=not no_browser,
              ready=say)  # fmt: skip
    except OSError as err:
        raise Failure(f"cannot serve on {host}:{port}: {err.strerror or err}") from None
