"""Pure-shape manifolds (Sec. ``sec:Pure_Shape``): ``beaconpursuit portrait`` and ``manifold``."""

from __future__ import annotations

from typing import Any

import click

from ..errors import show_value
from .common import Failure, cannot_write, command, echo_json, finite_or_none, refuse_existing
from .options import (
    Angle,
    agents_option,
    figure_option,
    force_option,
    json_option,
    scenario_argument,
)


def _parse_pair(text: str, what: str) -> tuple[float, float]:
    from ..files.toml import eval_angle

    parts = text.split(",")
    if len(parts) != 2:
        raise Failure(f"{what} must be two values 'A,B', got {show_value(text)}")
    try:
        return eval_angle(parts[0]), eval_angle(parts[1])
    except ValueError as err:
        raise Failure(f"{what}: {err}") from None


@command("portrait")
@agents_option
@click.option("--k", "k", type=int, required=True, help="The manifold M_k, 1 <= k <= n-1.")
@click.option("--mu", type=float, default=2.0, show_default=True, help="Gain mu (A2).")
@click.option("--lam", type=float, default=0.5, show_default=True, help="lambda in (0, 1).")
@click.option("--alpha0", type=Angle(), required=True, help="Beacon offset, e.g. 11pi/12.")
@click.option("--alpha", type=Angle(), required=True, help="Neighbour offset, e.g. 7pi/12.")
@click.option(
    "--start",
    "starts",
    multiple=True,
    metavar="KAPPA1,RHO1",
    help="Start of a trajectory to draw (repeatable), e.g. --start 3.14,0.5.",
)
@click.option("--kappa-range", metavar="LO,HI", default=None, help="kappa_1 window [radians].")
@click.option("--rho-range", metavar="LO,HI", default=None, help="rho_1 window.")
@figure_option("portrait.png")
@json_option("Print the portrait's summary as JSON.")
@force_option
def portrait_command(
    n: int,
    k: int,
    mu: float,
    lam: float,
    alpha0: float,
    alpha: float,
    starts: tuple[str, ...],
    kappa_range: str | None,
    rho_range: str | None,
    out_file: str,
    as_json: bool,
    force: bool,
) -> None:
    """Draw the (kappa_1, rho_1) phase portrait of the reduced flow on M_k (Figure 5).

    Streamlines, nullclines, equilibria with their type, the region Delta, the asymptote of
    kappa_1 and trajectories from the given starts. Example (Figure 5):

    \b
      beaconpursuit portrait --n 3 --k 2 --mu 2 --lam 0.5 --alpha0 11pi/12 --alpha 7pi/12
    """
    refuse_existing([out_file], force)
    from ..errors import BeaconPursuitError
    from ..params import PursuitParams
    from ..theory.pure_shape import phase_portrait

    params = PursuitParams.from_common(n, lam=lam, mu=mu, alpha0=alpha0, alpha=alpha)
    kwargs: dict[str, Any] = {}
    if kappa_range:
        kwargs["kappa1_range"] = _parse_pair(kappa_range, "--kappa-range")
    if rho_range:
        kwargs["rho1_range"] = _parse_pair(rho_range, "--rho-range")
    start_points = [_parse_pair(s, "--start") for s in starts]
    portrait = phase_portrait(params, k, starts=start_points, **kwargs)
    from pathlib import Path

    from ..views.plots import plot_phase_portrait, save_figure

    with cannot_write(f"cannot write {show_value(out_file)}", BeaconPursuitError):
        path = save_figure(plot_phase_portrait(portrait).figure, Path(out_file))
    summary = {
        "k": k,
        "params": params.to_dict(),
        "equilibria": [eq.to_dict() for eq in portrait.equilibria],
        "delta": portrait.delta.to_dict(),
        "asymptote_kappa1": finite_or_none(portrait.asymptote_kappa1),
        "trajectories": [
            {
                "start": [float(t.kappa1[0]), float(t.rho1[0])],
                "outcome": t.outcome,
                "message": t.message,
            }
            for t in portrait.trajectories
        ],
        "file": str(path),
    }
    if as_json:
        echo_json(summary, default=float)
        return
    for eq in portrait.equilibria:
        click.echo(f"equilibrium kappa_1 = {eq.kappa1:.6g}, rho_1 = {eq.rho1:.6g}: {eq.kind}")
    if not portrait.equilibria:
        click.echo("no equilibrium on M_k (no circling orbit for these parameters)")
    invariant = "positively invariant" if portrait.delta.positively_invariant else "not invariant"
    click.echo(
        f"Delta = ({portrait.delta.kappa1_low:.6g}, {portrait.delta.kappa1_high:.6g}) "
        f"x (0, inf): {invariant}"
    )
    click.echo(f"asymptote kappa_1 = {portrait.asymptote_kappa1:.6g}")
    for row in summary["trajectories"]:
        click.echo(f"trajectory from {tuple(round(v, 6) for v in row['start'])}: {row['outcome']}")
    click.echo(f"wrote {path}")


@command("manifold")
@scenario_argument
@json_option("Print the result as JSON.")
def manifold_command(scenario: str, as_json: bool) -> None:
    """Is SCENARIO's initial state on a pure-shape manifold M_k, and what happens on it?

    Reports the nearest M_k and the distance to every M_k, and what the reduced flow
    (equation (80) of the paper) predicts from the state: circling at rho_1*, spiral out,
    spiral in then out. Needs A1-A4 (one speed, gain, alpha_0 and alpha).
    """
    from ..files.scenario import load_scenario
    from ..theory.pure_shape import predict_manifold_motion

    loaded = load_scenario(scenario)
    result = predict_manifold_motion(loaded.params, loaded.initial.state)
    if as_json:
        echo_json(result.to_dict(), default=float)
        return
    where = "on" if result.on_manifold else "not on"
    click.echo(
        f"{loaded.name}: the initial state is {where} M_{result.k} (distance {result.distance:.3g})"
    )
    click.echo(f"kappa_1 = {result.kappa1:.6g}, rho_1 = {result.rho1:.6g}")
    click.echo(f"reduced flow: {result.outcome}: {result.message}")
