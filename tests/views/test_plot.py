"""Plots of one run: what is drawn, where, and that nothing leaks into pyplot."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from beaconpursuit import InvalidParameterError, PursuitParams
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.trajectory import Trajectory
from beaconpursuit.views.plots import plot_run, plot_shape_variables, plot_trajectories, save_figure


def circling(n=4, radius=1.5, frames=50):
    """Agents on the circling orbit of radius `radius` about the beacon, unit speed."""
    params = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    start = ring_state(n, radius)
    t = np.linspace(0.0, 10.0, frames)
    ang = np.arctan2(start[:, 1], start[:, 0])[None, :] + t[:, None] / radius
    states = np.stack([radius * np.cos(ang), radius * np.sin(ang), ang + np.pi / 2], axis=-1)
    return Trajectory(t, states, params, "success", attrs={"scenario_name": "ring"})


def test_backend_is_headless():
    assert matplotlib.get_backend().lower() == "agg"


def test_plot_trajectories_new_axes():
    traj = circling()
    ax = plot_trajectories(traj)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    paths = [line for line in ax.get_lines() if line.get_label().startswith("agent")]
    assert len(paths) == traj.n
    np.testing.assert_array_equal(paths[0].get_xdata(), traj.states[:, 0, 0])
    beacon = [line for line in ax.get_lines() if line.get_label() == "beacon"]
    assert len(beacon) == 1 and list(beacon[0].get_xydata()[0]) == [0.0, 0.0]
    assert ax.get_aspect() == 1.0
    assert len(ax.collections) >= 2  # start and end markers


def test_plot_trajectories_into_given_axes():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert plot_trajectories(circling(), ax) is ax
    assert len(fig.axes) == 1


def test_many_agents_have_no_legend_per_agent():
    ax = plot_trajectories(circling(n=12))
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["beacon"]


def test_plot_shape_variables():
    traj = circling()
    axes = plot_shape_variables(traj)
    assert len(axes) == 5
    assert [a.get_ylabel() for a in axes] == [
        r"$\rho_i$", r"$\rho_{ib}$", r"$\kappa_i$ (rad)", r"$\theta_i$ (rad)",
        r"$\kappa_{ib}$ (rad)",
    ]  # fmt: skip
    rho_b = axes[1].get_lines()[0].get_ydata()
    np.testing.assert_allclose(rho_b, 1.5)
    kappa_b = axes[4].get_lines()[0].get_ydata()
    np.testing.assert_allclose(kappa_b, np.pi / 2)  # counter-clockwise circling
    assert axes[-1].get_xlabel() == "time"


def spinning(n=4, radius=1.5, frames=400):
    """Agents fixed on a ring, their headings turning at 1 rad per time unit for 20 time units.

    Every angle shape variable (bearing minus heading) falls through -pi, wrapping about three
    times per agent.
    """
    params = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    t = np.linspace(0.0, 20.0, frames)
    states = np.repeat(ring_state(n, radius)[None], frames, axis=0)
    states[:, :, 2] += t[:, None]
    return Trajectory(t, states, params, "success")


def test_wrapped_angles_break_the_line():
    traj = spinning()
    shape = traj.shape_variables()
    axes = plot_shape_variables(traj)
    for panel, column in ((2, 1), (3, 2), (4, 4)):  # kappa, theta, kappa_b
        lines = axes[panel].get_lines()
        assert len(lines) == traj.n
        for i, line in enumerate(lines):
            raw = shape[:, i, column]
            wraps = np.flatnonzero(np.abs(np.diff(raw)) > np.pi) + 1
            assert wraps.size >= 3  # the angle does cross +-pi
            y = np.asarray(line.get_ydata(), dtype=float)
            np.testing.assert_array_equal(np.flatnonzero(np.isnan(y)), wraps)  # there, only there
            keep = np.isfinite(y)
            np.testing.assert_array_equal(y[keep], raw[keep])
            steps = np.diff(y)
            steps = steps[np.isfinite(steps)]
            assert steps.size >= traj.times.size - 2 * wraps.size - 1
            assert np.abs(steps).max() < 0.1  # no vertical stroke of ~2 pi across the panel
    for panel in (0, 1):  # distances never break
        assert all(np.isfinite(line.get_ydata()).all() for line in axes[panel].get_lines())


def test_plot_shape_variables_needs_five_axes():
    fig = Figure()
    with pytest.raises(InvalidParameterError, match="`axes` must hold 5 axes"):
        plot_shape_variables(circling(), fig.subplots(1, 3))


def test_plot_run_and_save(tmp_path):
    import matplotlib.pyplot as plt

    fig = plot_run(circling())
    assert isinstance(fig, Figure)
    assert len(fig.axes) == 6
    png = save_figure(fig, tmp_path / "a" / "run.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    svg = save_figure(fig, tmp_path / "run.svg")
    assert b"<svg" in svg.read_bytes()[:1000]
    assert plt.get_fignums() == []  # the views never register figures with pyplot


def test_save_figure_refuses_unknown_formats(tmp_path):
    with pytest.raises(InvalidParameterError, match=r"`path` must end in one of \.pdf, \.png"):
        save_figure(Figure(), tmp_path / "run.jpg")


# -- a run that stopped on a collision says so on its figure --------------------------------


@pytest.fixture(scope="module")
def crash():
    """Agents 0 and 1 start 0.1 apart, heading at each other: the run stops on a collision."""
    from beaconpursuit import simulate

    params = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 3)
    start = np.array([[1.0, 0.0, np.pi], [0.9, 0.0, 0.0], [-1.0, 0.5, 0.0]])
    traj = simulate(params, start, (0.0, 2.0), dt=0.01)
    assert traj.status == "collision" and traj.collision is not None
    return traj


def test_collision_rings_the_colliding_agents_where_they_stopped(crash):
    from drawn import box, draw

    ax = plot_trajectories(crash)
    (ring,) = [line for line in ax.get_lines() if line.get_gid() == "collision"]
    i, j = crash.collision.agents
    np.testing.assert_allclose(ring.get_xydata(), crash.states[-1, [i, j], :2])
    assert "collision" in [t.get_text() for t in ax.get_legend().get_texts()]
    (note,) = [t for t in ax.texts if t.get_gid() == "collision-note"]
    assert f"{crash.collision.time:.4g}" in note.get_text()
    assert str(i) in note.get_text() and str(j) in note.get_text()
    draw(ax.figure)
    assert ax.bbox.contains(*box(note).p0) and ax.bbox.contains(*box(note).p1)  # inside


def test_collision_time_is_marked_in_every_shape_panel(crash):
    axes = plot_shape_variables(crash)
    for ax in axes:
        (line,) = [ln for ln in ax.get_lines() if ln.get_gid() == "collision-time"]
        assert list(line.get_xdata()) == [crash.collision.time] * 2
    assert f"{crash.collision.time:.4g}" in axes[0].get_title(loc="left")


def test_collision_with_the_beacon_rings_the_agent_and_the_beacon():
    from beaconpursuit.simulation.trajectory import CollisionInfo

    ok = circling(n=3)
    hit = Trajectory(ok.times, ok.states, ok.params, "collision",
                     collision=CollisionInfo(float(ok.times[-1]), (2, -1), 1e-4))  # fmt: skip
    ax = plot_trajectories(hit)
    (ring,) = [line for line in ax.get_lines() if line.get_gid() == "collision"]
    np.testing.assert_allclose(ring.get_xydata(), [ok.states[-1, 2, :2], ok.params.beacon])
    assert "beacon" in next(t.get_text() for t in ax.texts if t.get_gid() == "collision-note")


def test_a_run_that_ended_normally_marks_no_collision():
    traj = circling()
    ax = plot_trajectories(traj)
    assert not [a for a in ax.get_children() if str(a.get_gid()).startswith("collision")]
    axes = plot_shape_variables(traj)
    assert not [ln for ax in axes for ln in ax.get_lines() if ln.get_gid() == "collision-time"]
