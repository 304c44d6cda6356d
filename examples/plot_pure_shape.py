"""
Figures 4 and 5: spiralling out on a pure-shape manifold
========================================================

With alpha_0 = 11 pi/12, alpha = 7 pi/12, lambda = 1/2 and mu = 2 (``examples/spiral.toml``)
there is no circling equilibrium: three agents started on the manifold M_2 keep their shape and
spiral out (``fig:pureShapeTrajectories``). On M_2 the motion reduces to a flow in
(kappa_1, rho_1) (``fig:phasePortrait``): the region Delta is positively invariant and kappa_1
approaches the asymptote gamma_{2,3} pi + alpha_0^+ = 5 pi/6.
"""

from beaconpursuit.views.figures import build_all

figures = build_all(("pure-shape-trajectories", "phase-portrait"))
trajectories = figures["pure-shape-trajectories"]
portrait = figures["phase-portrait"]

# %%
# The run stays on M_2 to rounding error and follows the reduced flow:

for key in (
    "manifold_residual",
    "asymptote_over_pi",
    "kappa1_end_simulated",
    "kappa1_end_reduced",
    "kappa1_deviation",
):
    print(f"{key} = {portrait.numbers[key]:.6g}")
print(
    "radial speed:",
    trajectories.numbers["radial_speed_simulated"],
    "-> asymptote",
    trajectories.numbers["radial_speed_asymptote"],
)
