"""NetCDF and CSV files of trajectories: exact round trips and the provenance they carry."""

from __future__ import annotations

import json

import numpy as np
import pytest

import beaconpursuit
from beaconpursuit import ShapeError
from beaconpursuit._types import SHAPE_NAMES
from beaconpursuit.files.scenario import parse_scenario
from beaconpursuit.files.store import (
    CSV_COLUMNS,
    decode_attrs,
    read_netcdf,
    read_trajectory,
    write_csv,
    write_netcdf,
)
from beaconpursuit.simulation.simulate import simulate

SCENARIO = """
name = "store-test"
[params]
n = 4
lam = 0.5
mu = 1.0
alpha = ["pi/6", "pi/7", "pi/8", "pi/8"]
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 11
radius = 2.0
[time]
t_end = 2.0
[integrator]
dt = 0.01
save_every = 5
"""

COLLIDING = """
name = "crash"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/3"
alpha0 = "pi/4"
[initial]
kind = "explicit"
state = [[1.0, 0.0, "pi"], [0.9, 0.0, 0.0], [-1.0, 0.5, 0.0]]
[time]
t_end = 2.0
"""


@pytest.fixture(scope="module")
def scenario():
    return parse_scenario(SCENARIO, source="store-test.toml")


@pytest.fixture(scope="module")
def traj(scenario):
    out = simulate(**scenario.simulate_arguments())
    assert out.success
    return out


def test_netcdf_round_trips_states_and_shape(traj, tmp_path):
    path = write_netcdf(traj, tmp_path / "sub" / "run.nc")
    assert path.is_file()
    ds = read_netcdf(path)
    assert dict(ds.sizes) == {"time": traj.times.size, "agent": traj.n}
    for name in ("x", "y", "heading", *SHAPE_NAMES):
        assert ds[name].dims == ("time", "agent")
    np.testing.assert_array_equal(ds["time"].to_numpy(), traj.times)
    np.testing.assert_array_equal(ds["x"].to_numpy(), traj.states[..., 0])
    np.testing.assert_array_equal(ds["y"].to_numpy(), traj.states[..., 1])
    np.testing.assert_array_equal(ds["heading"].to_numpy(), traj.states[..., 2])
    shape = traj.shape_variables()
    for k, name in enumerate(SHAPE_NAMES):
        np.testing.assert_array_equal(ds[name].to_numpy(), shape[..., k])
    np.testing.assert_array_equal(ds["agent"].to_numpy(), np.arange(traj.n))


def test_netcdf_carries_version_scenario_seed_and_settings(scenario, traj, tmp_path):
    ds = read_netcdf(write_netcdf(traj, tmp_path / "run.nc"))
    attrs = decode_attrs(ds)
    assert attrs["beaconpursuit_version"] == beaconpursuit.__version__
    assert attrs["scenario"] == scenario.to_dict()
    assert attrs["seed"] == 11
    assert attrs["scenario_name"] == "store-test"
    assert attrs["scenario_source"] == "store-test.toml"
    assert attrs["params"] == traj.params.to_dict()
    assert attrs["settings"]["dt"] == 0.01 and attrs["settings"]["save_every"] == 5
    assert attrs["settings"]["method"] == "rk4"
    assert attrs["status"] == "success" and attrs["collision"] is None
    # As stored: the scenario is a JSON string any NetCDF reader can decode.
    assert json.loads(ds.attrs["scenario"]) == scenario.to_dict()


def test_read_trajectory_restores_the_run(traj, tmp_path):
    back = read_trajectory(write_netcdf(traj, tmp_path / "run.nc"))
    np.testing.assert_array_equal(back.times, traj.times)
    np.testing.assert_array_equal(back.states, traj.states)
    assert back.params == traj.params
    assert (back.status, back.message, back.method) == (traj.status, traj.message, traj.method)
    assert dict(back.settings) == json.loads(json.dumps(dict(traj.settings)))
    assert back.attrs["scenario"] == traj.attrs["scenario"]
    assert back.attrs["seed"] == traj.attrs["seed"]
    assert sorted(back.attrs) == sorted(traj.attrs)  # no attribute of the file's own


def test_a_trajectory_read_back_writes_the_conventions_of_today(traj, tmp_path, monkeypatch):
    """Conventions is the writer's attribute, not provenance: a run read from an old file is
    written with the writer's current value."""
    from beaconpursuit.simulation import trajectory as trajectory_module

    back = read_trajectory(write_netcdf(traj, tmp_path / "run.nc"))
    monkeypatch.setattr(trajectory_module, "_CF_CONVENTIONS", "CF-1.11")
    assert back.to_xarray().attrs["Conventions"] == "CF-1.11"


def test_collision_round_trips(tmp_path):
    crash = simulate(**parse_scenario(COLLIDING).simulate_arguments())
    assert crash.status == "collision"
    back = read_trajectory(write_netcdf(crash, tmp_path / "crash.nc"))
    assert back.status == "collision"
    assert back.collision == crash.collision
    np.testing.assert_array_equal(back.states, crash.states)


def test_file_is_replaced(traj, tmp_path):
    path = tmp_path / "run.nc"
    path.write_text("not netcdf")
    write_netcdf(traj, path)
    assert read_netcdf(path).sizes["agent"] == traj.n


def test_missing_and_foreign_files(traj, tmp_path):
    with pytest.raises(FileNotFoundError, match="no NetCDF file"):
        read_netcdf(tmp_path / "none.nc")
    foreign = traj.to_xarray().drop_vars(["heading"])
    foreign.attrs.pop("params")
    foreign.to_netcdf(tmp_path / "foreign.nc", engine="h5netcdf")
    with pytest.raises(ShapeError, match="is not a beaconpursuit trajectory file"):
        read_trajectory(tmp_path / "foreign.nc")


def test_csv_is_a_long_table_that_reads_back_exactly(traj, tmp_path):
    path = write_csv(traj, tmp_path / "csv" / "run.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(CSV_COLUMNS)
    assert CSV_COLUMNS == (
        "time", "agent", "x", "y", "heading", "rho", "kappa", "theta", "rho_b", "kappa_b",
    )  # fmt: skip
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    T, n = traj.times.size, traj.n
    assert table.shape == (T * n, len(CSV_COLUMNS))
    np.testing.assert_array_equal(table[:, 0], np.repeat(traj.times, n))
    np.testing.assert_array_equal(table[:, 1], np.tile(np.arange(n), T))
    np.testing.assert_array_equal(table[:, 2:5], traj.states.reshape(T * n, 3))
    np.testing.assert_array_equal(table[:, 5:], traj.shape_variables().reshape(T * n, 5))
    assert lines[1].split(",")[1] == "0"  # agent is written as an integer


def test_netcdf_follows_cf_and_decodes_cleanly(traj, tmp_path):
    import shutil
    import subprocess
    import warnings

    import xarray as xr

    path = write_netcdf(traj, tmp_path / "run.nc")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with xr.open_dataset(path, engine="h5netcdf", decode_cf=True) as ds:
            ds.load()
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert ds["time"].attrs["standard_name"] == "time"
    assert ds["time"].attrs["units"] == "s" and ds["time"].dtype == np.float64
    np.testing.assert_array_equal(ds["time"].to_numpy(), traj.times)
    units = {"x": "m", "y": "m", "rho": "m", "rho_b": "m"}
    units.update(dict.fromkeys(("heading", "kappa", "theta", "kappa_b"), "rad"))
    for name, unit in units.items():
        assert ds[name].attrs["units"] == unit, name
        assert ds[name].attrs["long_name"], name
    back = read_trajectory(path)
    np.testing.assert_array_equal(back.states, traj.states)
    np.testing.assert_array_equal(back.times, traj.times)
    ncdump = shutil.which("ncdump")
    if ncdump:  # netcdf-bin is optional; when it is there the header must read
        header = subprocess.run([ncdump, "-h", str(path)], capture_output=True, text=True)
        assert header.returncode == 0, header.stderr
        assert ':Conventions = "CF-1.10"' in header.stdout
