"""``beaconpursuit design``: stable parameters for a wanted orbit, written as a scenario."""

from __future__ import annotations

import click

from ._common import (
    _CONTEXT,
    _FLOAT_OPEN_UNIT,
    _FLOAT_POSITIVE,
    _Angle,
    _echo_json,
    _fail,
    _options_named,
    command,
    force_option,
    refuse_existing,
)

_DESIGN_NAME = "designed-orbit"


@command("design")
@click.command(context_settings=_CONTEXT)
@click.option("--n", "n", type=click.IntRange(min=2), required=True, help="Number of agents.")
@click.option("--radius", type=_FLOAT_POSITIVE, required=True, help="Orbit radius R.")
@click.option("--m", "m", type=int, default=None, help="Formation spacing (leftmost m).")
@click.option(
    "--direction",
    type=click.Choice(["ccw", "cw"]),
    default=None,
    help="Sense of the orbit [default: ccw, or as --m implies].",
)
@click.option("--lam", type=_FLOAT_OPEN_UNIT, default=None, help="Fix lambda (else searched).")
@click.option("--alpha0", type=_Angle(), default=None, help="Fix alpha_0 (else searched).")
@click.option("--alpha", type=_Angle(), default=None, help="Fix alpha (else searched).")
@click.option("--speed", type=_FLOAT_POSITIVE, default=1.0, show_default=True, help="Speed nu.")
@click.option("--max-turn-rate", type=_FLOAT_POSITIVE, default=None, help="Robots' limit.")
@click.option("--max-gain", type=_FLOAT_POSITIVE, default=None, help="Largest gain mu.")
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
@click.option("--json", "as_json", is_flag=True, help="Print the design as JSON.")
@force_option
@click.pass_context
def design_command(
    ctx: click.Context,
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
    with the best margin (Theorem THM:MAIN_Stability), within the robots' turn-rate and gain
    limits; mu follows from the radius. Writes a scenario that starts near the orbit.
    Example:

    \b
      beaconpursuit design --n 8 --radius 1.5 --out orbit.toml
      beaconpursuit run orbit.toml
    """
    import re
    from pathlib import Path

    from ..atomic import write_text
    from ..errors import BeaconPursuitError
    from ..files.scenario import parse_scenario
    from ..theory.design import design_orbit

    out = Path(out_file)
    pattern = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
    if name is None:
        name = out.stem if pattern.fullmatch(out.stem) else _DESIGN_NAME
    elif not pattern.fullmatch(name):
        _fail(
            ctx,
            f"--name must start with a letter or digit and hold only letters, digits "
            f"and _ . + - (it names files), got {name!r}",
        )
        return
    if refuse_existing(ctx, [out], force):
        return
    sense = None if direction is None else (1 if direction == "ccw" else -1)
    try:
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
    except BeaconPursuitError as err:
        names = {
            k: f"--{k.replace('_', '-')}"
            for k in (
                "m",
                "direction",
                "lam",
                "alpha0",
                "alpha",
                "radius",
                "speed",
                "max_turn_rate",
                "max_gain",
                "n",
            )
        }
        message = _options_named(str(err), names)
        for value, word in ((1, "ccw"), (-1, "cw")):
            message = message.replace(f"--direction = {value}", f"--direction {word}")
        _fail(ctx, message)
        return
    try:
        write_text(out, text)
    except OSError as err:
        _fail(ctx, f"cannot write {out_file!r}: {err.strerror or err}")
        return
    if as_json:
        summary = {**design.to_dict(), "predicted_radius": design.equilibrium.rho_b}
        summary["file"] = str(out)
        _echo_json(summary)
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
        f"predicted radius rho_b = {design.equilibrium.rho_b:.9g}, margin = "
        f"{design.margin:.6g} 1/time (a perturbation shrinks by {design.decay_per_orbit:.3g} "
        f"per orbit), turn rate {design.turn_rate:.6g}"
    )
    click.echo(f"wrote scenario: {out} (run it with: beaconpursuit run {out})")
