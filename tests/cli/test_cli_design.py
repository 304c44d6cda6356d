"""``design`` then ``run``: the designed scenario saves often enough to draw its orbit smoothly."""

from __future__ import annotations

import numpy as np
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_OK, cli


def test_designed_run_draws_a_smooth_orbit(tmp_path):
    """The README's example: the saved polyline of every agent hugs the circle of radius 1.5.

    A chord between two saved frames on a circle of radius R dips R (1 - cos(dphi / 2))
    inside it (its sagitta); at 64 frames per revolution that is 0.12 % of R. Every chord
    midpoint of the settled second half must lie within 0.5 % of R.
    """
    from beaconpursuit.files.scenario import load_scenario
    from beaconpursuit.simulation.simulate import simulate

    out = tmp_path / "orbit.toml"
    result = CliRunner().invoke(cli, ["design", "--n", "8", "--radius", "1.5", "--out", str(out)])
    assert result.exit_code == EXIT_OK, result.output
    scenario = load_scenario(out)
    traj = simulate(**scenario.simulate_arguments())
    assert traj.success
    xy = traj.states[traj.times.size // 2 :, :, :2] - np.asarray(scenario.params.beacon)
    radius = np.hypot(xy[..., 0], xy[..., 1])
    np.testing.assert_allclose(radius, 1.5, rtol=1e-3)  # settled on the orbit
    middle = 0.5 * (xy[1:] + xy[:-1])
    drawn = np.hypot(middle[..., 0], middle[..., 1])
    assert drawn.min() > (1 - 5e-3) * 1.5, drawn.min()
    # ... and not by saving every step: the frames per revolution stay near 64
    turn = np.abs(np.diff(np.unwrap(np.arctan2(xy[..., 1], xy[..., 0]), axis=0), axis=0))
    assert 2 * np.pi / turn.mean() < 130
