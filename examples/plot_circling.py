"""
Figure 2: ten agents converge to a circling equilibrium
=======================================================

The shipped scenario ``examples/circling.toml`` runs the paper's Figure 2: ten agents with three
different bearing offsets alpha_i, alpha_0 = pi/4, mu = 1, lambda = 1/2. The run ends on a
circle about the beacon; Theorem 1 (``prop:existenceProp``) predicts its radius from the
parameters alone.
"""

from beaconpursuit.views.figures import build_figure

circling = build_figure("circling")

# %%
# Every number the figure shows, from the analysis functions (the drawn radius is the
# ``rho_b`` that ``find_equilibria`` lists for the equilibrium reached):

for line in circling.number_lines():
    print(line)

# %%
# The same run's shape variables converge to the equilibrium values of Theorem 1.

shape = build_figure("shape-variables")
print(shape.numbers["rho_equilibrium"], shape.numbers["kappa_equilibrium"])
