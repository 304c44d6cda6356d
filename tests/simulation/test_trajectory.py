"""Trajectory and BatchResult: properties, derived quantities, xarray export."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import beaconpursuit
from beaconpursuit.errors import ShapeError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import initial_from_spec, ring_state
from beaconpursuit.simulation.simulate import simulate
from beaconpursuit.simulation.trajectory import CollisionInfo, Trajectory, truncate_at_stop
from beaconpursuit.system.control import u_top_level
from beaconpursuit.system.shape import shape_from_state

SHAPE_VARS = ("rho", "kappa", "theta", "rho_b", "kappa_b")


@pytest.fixture(scope="module")
def params() -> PursuitParams:
    return PursuitParams.from_common(
        5, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6, beacon=(0.5, -0.5)
    )


@pytest.fixture(scope="module")
def traj(params) -> Trajectory:
    ic = initial_from_spec("ring", 5, radius=1.2, beacon=(0.5, -0.5), jitter=0.05, seed=4)
    return simulate(params, ic, 2.0, dt=0.01, save_every=10, attrs={"scenario": "unit test"})


def test_properties(traj):
    assert traj.success
    assert traj.n == 5
    assert traj.times.shape == (21,)
    assert traj.states.shape == (21, 5, 3)
    assert traj.t_final == pytest.approx(2.0)
    np.testing.assert_array_equal(traj.final_state, traj.states[-1])
    assert traj.collision is None
    assert "Trajectory(n=5" in repr(traj)


def test_results_are_frozen(traj):
    with pytest.raises(ValueError, match="read-only"):
        traj.states[0, 0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        traj.times[0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.status = "failed"
    with pytest.raises(TypeError):
        traj.settings["dt"] = 1.0
    with pytest.raises(TypeError):
        traj.attrs["seed"] = 1


def test_a_trajectory_of_the_callers_arrays_keeps_a_copy(params):
    t, s = np.linspace(0.0, 1.0, 3), np.stack([ring_state(5, r) for r in (1.0, 1.1, 1.2)])
    tr = Trajectory(t, s, params, "success")
    t[0], s[0, 0, 0] = 9.0, 9.0
    assert tr.times[0] == 0.0
    assert tr.states[0, 0, 0] == ring_state(5, 1.0)[0, 0]
    assert t.flags.writeable and s.flags.writeable
    again = dataclasses.replace(tr, status="failed")  # re-validated, and copied again
    assert again.status == "failed"
    assert not np.shares_memory(again.states, tr.states)


def test_owned_arrays_are_kept_without_a_copy_and_frozen(params):
    frames = np.stack([ring_state(5, r) for r in (1.0, 1.1, 1.2)])
    t = np.linspace(0.0, 1.0, 3)
    tr = Trajectory(t, frames[:], params, "success", _owned=True)
    assert np.shares_memory(tr.states, frames) and np.shares_memory(tr.times, t)
    assert not frames.flags.writeable  # the buffer itself, so no view of it can write
    with pytest.raises(ValueError, match="WRITEABLE"):
        tr.states.setflags(write=True)
    # A short slice of a long buffer is copied, so the rest of the buffer can be freed.
    long = np.repeat(frames[:1], 10, axis=0)
    tr = Trajectory(np.zeros(1), long[:1], params, "success", _owned=True)
    assert not np.shares_memory(tr.states, long)
    assert not tr.states.flags.writeable


def test_truncate_at_stop_slices_the_frames():
    frames = np.arange(4.0)
    t, f = truncate_at_stop(np.arange(4.0), frames, 1.5)
    assert t.tolist() == [0.0, 1.0, 1.5]
    assert f.tolist() == [0.0, 1.0, 2.0]
    assert np.shares_memory(f, frames)


def test_derived_quantities(traj, params):
    shape = traj.shape_variables()
    assert shape.shape == (21, 5, 5)
    np.testing.assert_array_equal(shape, shape_from_state(traj.states, params.beacon))
    d = traj.beacon_distances()
    assert d.shape == (21, 5)
    np.testing.assert_allclose(d, shape[..., 3], rtol=1e-14)
    radii = traj.orbit_radii()
    np.testing.assert_allclose(radii, 1.0 / np.abs(u_top_level(traj.states, params)))


def test_orbit_radius_is_infinite_where_the_law_vanishes():
    # In line, both heading at the beacon, alpha = alpha_b = 0: every term of u_0 vanishes.
    p = PursuitParams(n=2, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=0.0, beacon=(5.0, 0.0))
    s = np.array([[[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    tr = Trajectory(np.array([0.0]), s, p, "success")
    assert u_top_level(s, p)[0, 0] == 0.0
    assert np.isinf(tr.orbit_radii()[0, 0])


def test_validation(params):
    with pytest.raises(ShapeError, match=r"\(T, n, 3\)"):
        Trajectory(np.zeros(3), np.zeros((3, 4, 3)), params, "success")
    with pytest.raises(ShapeError, match="`status`"):
        Trajectory(np.zeros(1), ring_state(5, 1.0)[None], params, "done")
    with pytest.raises(ShapeError, match="`times`"):
        Trajectory(np.zeros((1, 1)), ring_state(5, 1.0)[None], params, "success")


def test_to_xarray_layout_and_attrs(traj, params):
    ds = traj.to_xarray()
    assert dict(ds.sizes) == {"time": 21, "agent": 5}
    assert set(ds.data_vars) == {"x", "y", "heading", *SHAPE_VARS}
    for name in ("x", "y", "heading", *SHAPE_VARS):
        assert ds[name].dims == ("time", "agent")
        assert {"units", "long_name"} <= set(ds[name].attrs)
    for name in SHAPE_VARS:
        assert ds[name].attrs["definition"] == "Scalar_Shape_DEFN"
    np.testing.assert_array_equal(ds["time"].values, traj.times)
    np.testing.assert_array_equal(ds["agent"].values, np.arange(5))
    np.testing.assert_array_equal(np.stack([ds.x, ds.y, ds.heading], axis=-1), traj.states)
    np.testing.assert_array_equal(ds.rho_b.values, traj.shape_variables()[..., 3])
    a = ds.attrs
    assert a["beaconpursuit_version"] == beaconpursuit.__version__
    assert json.loads(a["params"]) == params.to_dict()
    assert json.loads(a["settings"])["dt"] == 0.01
    assert a["status"] == "success"
    assert a["method"] == "rk4"
    assert a["message"] == traj.message
    assert json.loads(a["collision"]) is None
    assert a["scenario"] == "unit test"
    assert a["seed"] == 4
    assert json.loads(a["initial"])["kind"] == "ring"


def test_to_xarray_round_trips_through_netcdf(traj, tmp_path):
    import xarray as xr  # a dependency of the package, never optional

    path = tmp_path / "traj.nc"
    traj.to_xarray().to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        states = np.stack([back.x.values, back.y.values, back.heading.values], axis=-1)
        np.testing.assert_array_equal(states, traj.states)
        assert json.loads(back.attrs["initial"])["seed"] == 4
        assert back.attrs["status"] == "success"


def test_collision_info_in_xarray():
    p = PursuitParams(n=2, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 10))
    tr = simulate(p, np.array([[-0.1025, 0.0, 0.0], [0.1025, 0.0, np.pi]]), 1.0)
    assert isinstance(tr.collision, CollisionInfo)
    info = json.loads(tr.to_xarray().attrs["collision"])
    assert info["agents"] == [0, 1]
    assert info["time"] == pytest.approx(0.1)
    assert tr.to_xarray().attrs["status"] == "collision"
