"""``beaconpursuit design``: stable parameters for a wanted orbit, written as a scenario."""

from __future__ import annotations

import click

from .common import (
    Failure,
    cannot_write,
    command,
    echo_json,
    options_named,
    refuse_existing,
    reworded,
)
from .options import (
    FLOAT_OPEN_UNIT,
    FLOAT_POSITIVE,
    Angle,
    agents_option,
    force_option,
    json_option,
    speed_option,
)

_DESIGN_NAME = "designed-orbit"
_ARGUMENTS = "m direction lam alpha0 alpha radius speed max_turn_rate max_gain n"
_NAMES = {k: f"--{k.replace('_', '-')}" for k in _ARGUMENTS.split()}
"""The arguments of ``design_orbit`` -> the options of ``design``."""


def _design_error(err: Exception) -> str:
    message = options_named(str(err), _NAMES)
    for value, word in ((1, "ccw"), (-1, "cw")):
        message = message.replace(f"--direction = {value}", f"--direction {word}")
    return message


@command("design")
@agents_option
@click.option("--radius", type=FLOAT_POSITIVE, required=True, help="Orbit radius R.")
@click.option("--m", "m", type=int, default=None, help="Formation spacing (leftmost m).")
@click.option(
    "--direction",
    type=click.Choice(["ccw", "cw"]),
    default=None,
    help="Sense of the orbit [default: ccw, or as --m implies].",
)
@click.option("--lam", type=FLOAT_OPEN_UNIT, default=None, help="Fix lambda (else searched).")
@click.option("--alpha0", type=Angle(), default=None, help="Fix alpha_0 (else searched).")
@click.option("--alpha", type=Angle(), default=None, help="Fix alpha (else searched).")
@speed_option
@click.option("--max-turn-rate", type=FLOAT_POSITIVE, default=None, help="Robots' limit.")
@click.option("--max-gain", type=FLOAT_POSITIVE, default=None, help="Largest gain mu.")
@click.option(
    "--out",
    "out_file",
    metavar="FILE",
    required=True,
    help="Scenario TOML file to write (runs with 'beaconpursuit run FILE').",
)
@click.option(
    "--name",
    default=None,
    help=f"Scenario name [default: FILE's stem, else {_DESIGN_NAME!r}].",
)
@json_option("Print the design as JSON.")
@force_option
def design_command(
    n: int,
    radius: float,
    m: int | None,
    direction: str | None,
    lam: float | None,
    alpha0: float | None,
    alpha: float | None,
    speed: float,
    max_turn_rate: float | None,
    max_gain: float | None,
    out_file: str,
    name: str | None,
    as_json: bool,
    force: bool,
) -> None:
    """Design stable parameters for a circling orbit of radius R, and write its scenario.

    Searches the parameters not fixed by options (alpha, alpha0, lam, and m unless given) for
    the leftmost-branch circling equilibrium of radius R that is locally exponentially stable
    with the most negative spectral abscissa (Theorem 2), within the robots' turn-rate and gain
    limits; mu follows from the radius. Writes a scenario that starts near the orbit.
    Example:

    \b
      beaconpursuit design --n 8 --radius 1.5 --out orbit.toml
      beaconpursuit run orbit.toml
    """
    import re
    from pathlib import Path

    from ..atomic import write_text
    from ..files.scenario import parse_scenario
    from ..theory.design import design_orbit

    out = Path(out_file)
    pattern = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
    if name is None:
        name = out.stem if pattern.fullmatch(out.stem) else _DESIGN_NAME
    elif not pattern.fullmatch(name):
        raise Failure(
            f"--name must start with a letter or digit and hold only letters, digits "
            f"and _ . + - (it names files), got {name!r}"
        )
    refuse_existing([out], force)
    sense = None if direction is None else (1 if direction == "ccw" else -1)
    with reworded(_design_error):
        design = design_orbit(
            n,
            radius,
            m=m,
            direction=sense,
            lam=lam,
            alpha0=alpha0,
            alpha=alpha,
            speed=speed,
            max_turn_rate=max_turn_rate,
            max_gain=max_gain,
        )
        text = design.to_scenario_toml(name=name)
        parse_scenario(text, source=str(out))
    with cannot_write(f"cannot write {out_file!r}"):
        write_text(out, text)
    if as_json:
        summary = {**design.to_dict(), "predicted_radius": design.equilibrium.rho_b}
        summary["file"] = str(out)
        echo_json(summary)
        return
    p = design.params
    sense_name = "ccw" if design.direction > 0 else "cw"
    click.echo(
        f"designed circling orbit: n = {p.n}, radius {radius:g}, m = {design.m} "
        f"({sense_name}); searched {', '.join(design.free) or 'nothing'}"
    )
    click.echo(
        f"parameters: lam = {p.lam:.9g}, mu = {p.mu_common:.9g}, alpha = "
        f"{float(p.alpha[0]):.9g}, alpha0 = {p.alpha0:.9g}, speed = {p.speed_common:.9g}"
    )
    click.echo(
        f"predicted radius rho_b = {design.equilibrium.rho_b:.9g}, spectral abscissa = "
        f"{design.margin:.6g} 1/time (a perturbation shrinks by {design.decay_per_orbit:.3g} "
        f"per orbit), turn rate {design.turn_rate:.6g}"
    )
    click.echo(f"wrote scenario: {out} (run it with: beaconpursuit run {out})")
