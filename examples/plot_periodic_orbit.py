"""
Beyond Theorem 2: a periodic orbit with precession
==================================================

About one random start in eight of the Figure 2 parameters (``examples/circling.toml``) never
settles on a circle. Such a run approaches a relative periodic orbit: after one period the
formation has the shape it started with, turned about the beacon by the precession angle (the
"periodic trajectories with precession" of the paper's last section). The run of random start
26 gives the seed; Newton shooting refines it, and the Floquet multipliers say it is stable.
"""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import beaconpursuit as bp
from beaconpursuit.theory.orbits import find_periodic_orbit, floquet_multipliers, orbit_seed
from beaconpursuit.views.plots import plot_trajectories

# sphinx-gallery runs an example in its own folder, without __file__
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()
p = bp.load_scenario(HERE / "circling.toml").params
start = bp.random_state(p.n, seed=26, radius=3.0, min_separation=0.1)
run = bp.simulate(p, start, 150.0, dt=0.01, save_every=10)
seed = orbit_seed(p, run.states, run.times)
orbit = find_periodic_orbit(p, seed.state, seed.period)
floquet = floquet_multipliers(p, orbit)
print(f"period {orbit.period:.4f}, precession {orbit.precession:.4f} rad")
print(f"largest non-trivial multiplier {floquet.largest:.4f}: stable {floquet.stable}")

# %%
# Three periods from the orbit's start: the paths do not close, they precess about the beacon.
# Beside them, the distance of every agent to the beacon over one period (colours as on the
# left): the swing passes from agent to agent, and the orbit repeats it every period.

three = bp.simulate(p, orbit.state0, 3 * orbit.period, method="dopri5", dt=0.05)
figure = Figure(figsize=(10, 4.5), layout="constrained")
left, right = figure.subplots(1, 2)
plot_trajectories(three, left)
left.set_title("three periods of the orbit")
times = np.asarray(three.times)
one = times <= orbit.period
beacon_distance = np.hypot(*(np.asarray(three.states)[..., :2] - p.beacon).transpose(2, 0, 1))
for i in range(p.n):
    right.plot(times[one], beacon_distance[one, i], lw=1)
right.set_xlabel("time")
right.set_ylabel("distance to the beacon")
right.set_title("one period")
