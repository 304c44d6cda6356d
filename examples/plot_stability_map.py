"""
Where the circling equilibrium is stable
========================================

Theorem 2 (``THM:MAIN_Stability``, corrected at k = 0, see the errata) decides the local
stability of the leftmost circling equilibrium. Over (alpha, alpha_0) for the laws of Figure 2
(the equilibrium its run reaches, m = 2) and Figure 4 (m = k = 2): blue stable, red unstable,
grey no equilibrium. Figure 4's parameters lie outside the existence region, where D_k <= 0
and the formation spirals out instead.
"""

from beaconpursuit.views.figures import build_figure

stability = build_figure("stability-map", resolution=121)
for key in (
    "fig2_run_verdict",
    "fig2_run_margin",
    "fig2_mean_alpha_margin",
    "fig4_exists",
    "fig4_D_k",
):
    print(f"{key} = {stability.numbers[key]}")
