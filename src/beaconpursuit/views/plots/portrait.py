"""Phase portraits of the reduced flow on a pure-shape manifold M_k (Figure 5 of the paper)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

if TYPE_CHECKING:  # pragma: no cover
    from ...theory.pure_shape import PhasePortrait

__all__ = ["plot_phase_portrait"]

# Colour and line width of the streamlines of the reduced field.
_STREAMLINE_COLOR = "0.55"
_STREAMLINE_WIDTH = 0.75
# Trajectory colours: none of the nullclines' green and olive or the asymptote's red.
_TRAJECTORY_COLORS = ("tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:pink", "black")


def plot_phase_portrait(portrait: PhasePortrait, ax: Axes | None = None) -> Axes:
    r"""Draw the (kappa_1, rho_1) phase portrait of `eqn:dynamics_on_manifold`.

    Streamlines of the reduced field, the kappa_1-nullcline (solid) and the rho_1-nullclines
    kappa_1 = k pi/n, k pi/n + pi (dotted), the equilibria (filled: stable, open: unstable,
    labelled with their type), the region Delta of `prop:invariantRegionReducedDynamics`
    (shaded, when it is positively invariant), the asymptote of kappa_1 (dashed) and the
    trajectories of the portrait (a dot at each start).

    Parameters
    ----------
    portrait : PhasePortrait
        From :func:`beaconpursuit.theory.pure_shape.phase_portrait`.
    ax : matplotlib Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    matplotlib Axes
    """
    if ax is None:
        ax = Figure(figsize=(6.5, 5.0), layout="constrained").add_subplot()
    K, R = portrait.kappa1, portrait.rho1
    # The grid's first row sits just above rho_1 = 0 (the field is singular there), which
    # breaks the even spacing streamplot needs: stream from the second row up.
    # One mid grey for every streamline: shading by speed left the slow parts near white (the
    # field grows without bound as rho_1 -> 0), and the direction is what the portrait shows.
    dk, dr = portrait.d_kappa1[1:], portrait.d_rho1[1:]
    stream = ax.streamplot(
        K,
        R[1:],
        dk,
        dr,
        color=_STREAMLINE_COLOR,
        density=1.2,
        linewidth=_STREAMLINE_WIDTH,
        arrowsize=1.0,
        zorder=1.5,
    )
    stream.lines.set_gid("streamlines")
    handles: list[Line2D | Patch] = []
    delta = portrait.delta
    if delta.positively_invariant:
        ax.contourf(
            K,
            R,
            portrait.delta_mask.astype(float),
            levels=[0.5, 1.5],
            colors=["tab:blue"],
            alpha=0.15,
            zorder=0.5,  # under the streamlines, which it would wash out
        )
        handles.append(Patch(color="tab:blue", alpha=0.15, label=r"$\Delta$ (invariant)"))
    ax.plot(K, portrait.kappa1_nullcline, color="tab:green", lw=1.5)
    handles.append(Line2D([], [], color="tab:green", label=r"$\dot\kappa_1 = 0$"))
    for x in portrait.rho1_nullcline:
        ax.axvline(x, color="tab:olive", ls=":", lw=1.2)
    handles.append(Line2D([], [], color="tab:olive", ls=":", label=r"$\dot\rho_1 = 0$"))
    if math.isfinite(portrait.asymptote_kappa1):
        ax.axvline(portrait.asymptote_kappa1, color="tab:red", ls="--", lw=1.2)
        handles.append(
            Line2D(
                [],
                [],
                color="tab:red",
                ls="--",
                label=rf"asymptote $\kappa_1 = {portrait.asymptote_kappa1:.4g}$",
            )
        )
    for eq in portrait.equilibria:
        face = "black" if eq.stable else "white"
        ax.plot(eq.kappa1, eq.rho1, "o", mfc=face, mec="black", ms=7, zorder=5)
        ax.annotate(
            eq.kind, (eq.kappa1, eq.rho1), textcoords="offset points", xytext=(6, 6), fontsize=8
        )
    for i, traj in enumerate(portrait.trajectories):
        color = _TRAJECTORY_COLORS[i % len(_TRAJECTORY_COLORS)]
        ax.plot(traj.kappa1, traj.rho1, color=color, lw=1.6)
        ax.plot(traj.kappa1[0], traj.rho1[0], "o", color=color, ms=5)
    ax.set_xlim(K[0], K[-1])
    ax.set_ylim(R[0], R[-1])
    ax.set_xlabel(r"$\kappa_1$ (rad)")
    ax.set_ylabel(r"$\rho_1$")
    p = portrait.params
    ax.set_title(
        rf"reduced flow on $M_{{{portrait.k}}}$: n={p.n}, $\lambda$={p.lam:g}, "
        rf"$\mu$={p.mu[0]:g}, $\alpha_0$={p.alpha_b[0]:.4g}, $\alpha$={p.alpha[0]:.4g}",
        fontsize=9,
    )
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    return ax
