"""
The law family: a moving beacon, two beacons, lambda = 0
========================================================

Three systems next to the paper's, each a scenario file with a ``[law]`` table
(``docs/law_family.md``): a beacon that moves slowly round a circle
(``examples/moving_beacon.toml``), two groups of agents on two beacons joined by one pursuit
link (``examples/two_beacons.toml``), and the law without its beacon term, lambda = 0, which
is the original cyclic constant-bearing pursuit (``examples/lambda_zero.toml``). The paper's
closed forms hold for none of them; each run says which of their assumptions fails.
"""

from pathlib import Path

import numpy as np

from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.simulation.simulate import simulate
from beaconpursuit.views.plots import plot_trajectories

# sphinx-gallery runs an example in its own folder, without __file__
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()


def run(name):
    """The scenario ``examples/NAME.toml`` and its run, as ``beaconpursuit run`` makes it."""
    scenario = load_scenario(HERE / f"{name}.toml")
    print(f"{name}: closed forms do not apply:", scenario.setup.closed_forms_apply(scenario.params))
    return scenario, simulate(**scenario.simulate_arguments())


def group_distances(traj):
    """Each beacon's group at the end: the mean distance of its agents to it."""
    where = traj.beacon_path[-1][traj.beacon_of]
    distances = np.hypot(*(traj.final_state[:, :2] - where).T)
    return [float(distances[traj.beacon_of == k].mean()) for k in np.unique(traj.beacon_of)]


# %%
# A moving beacon
# ---------------
# The beacon goes round a circle of radius 2 at angular speed 0.02; the dashed line is its
# path, the star where it is at the end. The six agents keep circling it as it moves.

moving, moving_run = run("moving_beacon")
moving_ax = plot_trajectories(moving_run)
print("mean distance to the beacon at the end:", group_distances(moving_run))

# %%
# Two beacons
# -----------
# Agents 1-3 pursue each other round a cycle about the beacon at (-3, 0); agents 4-6
# reference the beacon at (3, 0), and agent 6 pursues agent 1 of the other group. Each agent
# has the colour of its beacon. The first group pursues only within itself: it is the paper's
# system for three agents and settles on the circle Theorem 1 predicts for n = 3; the second
# group, pulled between its beacon and the other group, does not settle.

two, two_run = run("two_beacons")
two_ax = plot_trajectories(two_run)
print("mean distance of each group to its beacon at the end:", group_distances(two_run))

# %%
# lambda = 0: cyclic pursuit without a beacon
# -------------------------------------------
# Five agents, bearing offset alpha = pi/5 = pi/n: cyclic CB pursuit keeps a regular polygon
# at this offset, and the agents settle into a pentagon circling on its own; the beacon
# (the star) plays no part.

zero, zero_run = run("lambda_zero")
zero_ax = plot_trajectories(zero_run)
rho = zero_run.shape_variables()[-1, :, 0]
print("side lengths of the pentagon at the end:", rho.round(6))
