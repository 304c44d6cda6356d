"""The explorer's text outputs: the status line, the error line, the parameters, the equilibria.

:class:`Readouts` holds four Bokeh ``Div`` models and writes into them, as HTML, what
:mod:`.session` computed: the status of a :class:`.session.Motion`, the parameters of a
:class:`.session.Setting`, the equilibrium table of a :class:`.session.Theory`, an error's
one line. Every number the browser test reads is a ``data-*`` attribute with all its
digits. Bokeh is imported inside the functions.
"""

from __future__ import annotations

import html
import math
from typing import Any

from ...errors import BeaconPursuitError
from . import session

__all__ = ["Readouts"]

_TABLE_STYLE = (
    "<style>table.bp-equilibria-table {border-collapse: collapse; font-size: 90%}"
    " .bp-equilibria-table td, .bp-equilibria-table th {padding: 1px 10px; text-align: right}"
    " .bp-equilibria-table caption {text-align: left; font-weight: bold}</style>"
)


def _number(value: float) -> str:
    """A number for a data-* attribute: every digit (``repr``), '' for None or NaN."""
    if value is None or not math.isfinite(float(value)):
        return ""
    return repr(float(value))


def _attributes(values: dict[str, Any]) -> str:
    return " ".join(f'data-{k}="{html.escape(str(v), quote=True)}"' for k, v in values.items())


class Readouts:
    """The explorer's text outputs, Bokeh ``Div`` models written as HTML.

    Bokeh Divs, not Panel HTML panes: a pane's update sends its style sheets again, which
    makes the document walk all its models (tens of milliseconds a change).

    Attributes
    ----------
    status, error, params, equilibria : bokeh.models.Div
        The status line of the run, the error line, the parameters, the equilibrium table.
    """

    def __init__(self) -> None:
        from bokeh.models import Div

        self.status = Div(text="", sizing_mode="stretch_width")
        self.error = Div(
            text="", sizing_mode="stretch_width",
            styles={"color": "#b00020", "font-weight": "bold"},
        )  # fmt: skip
        self.params = Div(text="", sizing_mode="stretch_width")
        self.equilibria = Div(text="", sizing_mode="stretch_width")

    def draw_error(self, err: BaseException) -> None:
        """The error's line: the command line's message for bad input (a
        BeaconPursuitError), the type and the first line of anything else."""
        line = str(err) if isinstance(err, BeaconPursuitError) else (
            f"unexpected error ({type(err).__name__}): {(str(err).splitlines() or [''])[0]}"
        )  # fmt: skip
        self.error.text = f'<span class="bp-error-line">{html.escape(line)}</span>'

    def draw_status(self, motion: Any) -> None:
        """The run's status line, with its radii as data-* attributes."""
        values = {
            "status": motion.status,
            "settled-radius": _number(motion.settled_radius),
            "predicted-radius": _number(motion.predicted_radius),
        }
        self.status.text = (
            f'<div class="bp-status-line" {_attributes(values)}>{html.escape(motion.message)}</div>'
        )

    def draw_params(self, setting: session.Setting) -> None:
        """The parameters the plots show, with every digit as data-* attributes."""
        alpha = setting.alpha if isinstance(setting.alpha, tuple) else (setting.alpha,)
        values = {
            "n": setting.n,
            "lam": _number(setting.lam),
            "mu": _number(setting.mu),
            "alpha0": _number(setting.alpha0),
            "alpha": ",".join(_number(a) for a in alpha),
            "seed": setting.seed,
            "map-x": setting.map_x,
            "map-y": setting.map_y,
        }
        shown = (
            f"n = {setting.n}, lam = {setting.lam:.4g}, mu = {setting.mu:.4g}, "
            f"alpha0 = {setting.alpha0:.4g}, alpha = {session.format_alpha(setting.alpha)}, "
            f"seed = {setting.seed}"
        )
        self.params.text = (
            f'<div class="bp-params-data" {_attributes(values)}>{html.escape(shown)}</div>'
        )

    def draw_theory(self, theory: Any) -> None:
        """The circling equilibria (Theorem 1) and their verdicts (Theorem 2), one row each."""
        if theory.applies is not None:
            self.equilibria.text = (
                f'<p class="bp-equilibria-none">{html.escape(theory.applies)}</p>'
            )
            return
        how = "Theorem 2" if theory.method != "numeric" else "the Jacobian, per-agent alpha_i"
        head = (
            f"<caption>circling equilibria (Theorem 1), stability by {how}</caption>"
            "<tr><th>direction</th><th>m</th><th>rho_b</th><th>angular speed</th>"
            "<th>verdict</th><th>spectral abscissa</th></tr>"
        )
        rows = []
        for row in theory.rows:
            direction = "ccw" if row.direction > 0 else "cw"
            data = _attributes(
                {
                    "direction": direction,
                    "m": row.m,
                    "rho-b": _number(row.rho_b),
                    "verdict": row.verdict,
                }
            )
            rows.append(
                f'<tr class="bp-equilibrium" {data}>'
                f"<td>{direction}</td><td>{row.m}</td>"
                f'<td class="bp-rho-b" {data}>{row.rho_b:.6f}</td>'
                f"<td>{row.angular_speed:.6g}</td><td>{html.escape(str(row.verdict))}</td>"
                f"<td>{row.spectral_abscissa:.6g}</td></tr>"
            )
        self.equilibria.text = (
            f'{_TABLE_STYLE}<table class="bp-equilibria-table">{head}{"".join(rows)}</table>'
            if rows
            else '<p class="bp-equilibria-none">'
            f"{html.escape(theory.reason or 'no circling equilibrium (Theorem 1)')}</p>"
        )
