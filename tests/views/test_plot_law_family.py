"""Figures of the law family: a moving beacon's path, several beacons, agents coloured by beacon."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.colors import to_hex

from beaconpursuit.files.scenario import scenario_from_dict
from beaconpursuit.files.toml import loads_toml
from beaconpursuit.simulation.trajectory import Trajectory
from beaconpursuit.views.animate import _Scene
from beaconpursuit.views.plots import plot_run, plot_trajectories
from law_family import simulate_takes_a_setup

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
T_END = 20.0


@dataclasses.dataclass(frozen=True, eq=False)
class _WithBeacons(Trajectory):
    """A trajectory with the law family's beacon fields, for a tree where Trajectory has none
    yet (the fields as the contract of issue 20 names them)."""

    law_setup: Any = None

    @property
    def setup(self):
        return self.law_setup

    @property
    def beacon_path(self):
        return self.law_setup.resolve(self.params).beacon_path(self.times)

    @property
    def beacon_of(self):
        return self.law_setup.resolve(self.params).beacon_of


def example_run(name: str) -> tuple[Any, Trajectory]:
    """The first T_END time units of an example: by simulate where it takes a setup, else by
    scipy on the numpy field of the setup."""
    data = loads_toml((EXAMPLES / f"{name}.toml").read_text())
    data["time"]["t_end"] = T_END
    s = scenario_from_dict(data)
    if simulate_takes_a_setup():
        from beaconpursuit.simulation.simulate import simulate

        return s, simulate(**s.simulate_arguments())
    from scipy.integrate import solve_ivp

    from beaconpursuit.system.field import closed_loop_rhs

    p, n = s.params, s.params.n
    times = np.linspace(0.0, T_END, 201)
    sol = solve_ivp(
        lambda t, y: closed_loop_rhs(t, y.reshape(n, 3), p, s.setup).reshape(-1),
        (0.0, T_END), s.initial.state.reshape(-1), t_eval=times, rtol=1e-9, atol=1e-12,
    )  # fmt: skip
    states = sol.y.T.reshape(-1, n, 3)
    return s, _WithBeacons(times, states, p, "success", law_setup=s.setup)


def by_gid(ax, prefix: str) -> dict[str, Any]:
    return {a.get_gid(): a for a in ax.lines if (a.get_gid() or "").startswith(prefix)}


def stars(ax) -> dict[str, Any]:
    """The beacons' markers by gid (not their paths)."""
    return {g: a for g, a in by_gid(ax, "beacon-").items() if not g.startswith("beacon-path")}


def test_a_moving_beacon_draws_its_path_and_ends_where_it_is():
    s, traj = example_run("moving_beacon")
    ax = plot_trajectories(traj)
    (path,) = by_gid(ax, "beacon-path-").values()
    (star,) = stars(ax).values()
    # the circle of the scenario, written here: centre (0, 0), radius 2, omega t
    c = s.setup.beacons[0]
    angle = c.omega * traj.times + c.phase
    expected = np.c_[c.radius * np.cos(angle), c.radius * np.sin(angle)] + c.center
    np.testing.assert_allclose(np.c_[path.get_xdata(), path.get_ydata()], expected, atol=1e-12)
    np.testing.assert_allclose([star.get_xdata()[0], star.get_ydata()[0]], expected[-1])
    assert path.get_linestyle() == "--"
    # one beacon: the agents keep one colour each
    agents = by_gid(ax, "agent-")
    assert len({to_hex(a.get_color()) for a in agents.values()}) == traj.n


def test_two_beacons_colour_each_agent_by_its_beacon():
    s, traj = example_run("two_beacons")
    ax = plot_trajectories(traj)
    of = np.asarray(s.setup.beacon_of)
    agents = by_gid(ax, "agent-")
    colours = [to_hex(agents[f"agent-{i}"].get_color()) for i in range(traj.n)]
    assert len(set(colours)) == 2  # one colour per beacon
    for k in (0, 1):
        assert len({c for c, b in zip(colours, of, strict=True) if b == k}) == 1
    ends = stars(ax)
    assert sorted(ends) == ["beacon-0", "beacon-1"]
    for k, beacon in enumerate(s.setup.beacons):
        star = ends[f"beacon-{k}"]
        np.testing.assert_array_equal([star.get_xdata()[0], star.get_ydata()[0]], beacon.at)
        group = colours[int(np.flatnonzero(of == k)[0])]
        assert to_hex(star.get_color()) == group  # the beacon in its agents' colour
    assert not by_gid(ax, "beacon-path-")  # beacons at rest draw no path
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "agents of beacon 1" in labels and "agents of beacon 2" in labels
    # the agent lines are the runs' paths
    for i in range(traj.n):
        np.testing.assert_array_equal(agents[f"agent-{i}"].get_xdata(), traj.states[:, i, 0])


def test_the_run_figure_and_the_movie_move_the_beacon():
    _, traj = example_run("moving_beacon")
    fig = plot_run(traj)
    assert fig.axes  # paths and the five shape panels
    scene = _Scene(traj, (160, 160), None)
    half = traj.times.size // 2
    scene.render(half, None)
    (marker,) = scene.beacons
    np.testing.assert_allclose(
        [marker.get_xdata()[0], marker.get_ydata()[0]], traj.beacon_path[half, 0]
    )
    (trail,) = scene.beacon_trails.values()
    assert len(trail.get_xdata()) == half + 1


def test_a_paper_run_draws_as_before():
    from beaconpursuit.params import PursuitParams

    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=math.pi / 4, alpha=math.pi / 6)
    states = np.zeros((2, 3, 3))
    states[:, :, 0] = [1.0, -0.5, -0.5]
    states[:, :, 1] = [0.0, 0.866, -0.866]
    ax = plot_trajectories(Trajectory(np.array([0.0, 1.0]), states, p, "success"))
    (star,) = stars(ax).values()
    assert to_hex(star.get_color()) == to_hex("crimson") and star.get_label() == "beacon"
    assert not by_gid(ax, "beacon-path-")
    assert len({to_hex(a.get_color()) for a in by_gid(ax, "agent-").values()}) == 3


@pytest.mark.parametrize("name", ["moving_beacon", "two_beacons"])
def test_law_family_figures_save(tmp_path, name):
    from beaconpursuit.views.plots import save_figure

    _, traj = example_run(name)
    out = save_figure(plot_run(traj), tmp_path / f"{name}.png", dpi=40)
    assert out.stat().st_size > 1000
