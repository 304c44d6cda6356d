"""Sweeps in memory: seeds by run index, chunking invariance, labelled datasets, basins."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from beaconpursuit.ensembles import (
    SWEEP_METHODS,
    SWEEP_PARAMETERS,
    ClassifyOptions,
    SweepSpec,
    basins,
    run_seed,
    run_sweep,
    wilson_interval,
)
from beaconpursuit.ensembles.classify import classify
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.files.sweep_file import _METHODS, _SWEPT
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import initial_from_spec
from beaconpursuit.simulation.simulate import simulate

ROOT = Path(__file__).resolve().parents[2]
BASE = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)


def small(**changes) -> SweepSpec:
    settings = {
        "axes": [("lam", [0.4, 0.6]), ("alpha0", [0.6, 0.8, 1.0])],
        "replicates": 5,
        "seed": 11,
        "initial": {"kind": "random", "radius": 2.0},
        "t_span": (0.0, 40.0),
        "dt": 0.02,
        "chunk_size": 10,
    }
    return SweepSpec(BASE, **{**settings, **changes})


@pytest.fixture(scope="module")
def reference():
    return run_sweep(small())


def test_run_seed_is_a_pure_function_of_the_run_index():
    assert run_seed(11, 3, 4) == run_seed(11, 3, 4)
    seeds = {run_seed(11, p, r) for p in range(20) for r in range(20)}
    assert len(seeds) == 400  # distinct runs, distinct streams
    assert run_seed(12, 3, 4) != run_seed(11, 3, 4)
    ss = np.random.SeedSequence(11, spawn_key=(3, 4))
    assert run_seed(11, 3, 4) == int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def test_dataset_dims_coords_and_summary(reference):
    ds = reference.dataset
    assert ds["outcome"].dims == ("lam", "alpha0", "replicate")
    np.testing.assert_array_equal(ds["lam"], [0.4, 0.6])
    np.testing.assert_array_equal(ds["alpha0"], [0.6, 0.8, 1.0])
    assert ds["basin_fraction"].dims == ("lam", "alpha0", "basin")
    assert set(np.unique(ds["outcome"])) <= {"circling", "spiral_out", "spiral_in", "periodic",
                                             "collision", "failed", "not_settled"}  # fmt: skip
    np.testing.assert_array_equal(ds["runs"], 5)
    np.testing.assert_array_equal(ds["basin_count"].sum("basin"), 5)
    np.testing.assert_allclose(ds["basin_fraction"].sum("basin"), 1.0)
    assert (ds["basin_ci_low"] <= ds["basin_fraction"]).all()
    assert (ds["basin_fraction"] <= ds["basin_ci_high"]).all()
    circling = ds["outcome"] == "circling"
    assert bool((ds["eq_direction"].where(circling) != 0).all())
    assert bool(np.isfinite(ds["settle_time"].where(circling, 0.0)).all())
    assert reference.chunks_total == 3 and reference.computed == (0, 1, 2)
    assert ds.attrs["sweep_digest"] == small().digest()


def test_results_do_not_depend_on_how_the_work_is_split(reference):
    for chunk_size, chunks in ((1, 30), (7, 6), (30, 1)):
        other = run_sweep(small(chunk_size=chunk_size))
        assert other.chunks_total == chunks
        a, b = reference.dataset, other.dataset
        assert list(b.data_vars) == list(a.data_vars) and len(a.data_vars) >= 25
        for name in a.data_vars:
            np.testing.assert_array_equal(a[name].to_numpy(), b[name].to_numpy(), err_msg=name)


def _rebuild(spec: SweepSpec, ds: xr.Dataset, index: tuple[int, ...]) -> str:
    """Run `index` (grid indices..., replicate) again from its recorded seed; its label."""
    run = ds.isel(dict(zip(ds["outcome"].dims, index, strict=True)))
    p = spec.point_params(int(np.ravel_multi_index(index[:-1], spec.grid_shape)))
    start = initial_from_spec("random", 4, seed=int(run["seed"]), radius=2.0).state
    traj = simulate(p, start, spec.t_span[1], dt=spec.dt, save_every=spec.save_every)
    out = classify(traj, ClassifyOptions())
    assert out.label == str(run["outcome"].item())
    # NaN in both for a collision
    np.testing.assert_allclose(out.final_radius, float(run["final_radius"]), rtol=1e-12)
    named = out.equilibrium.label if out.equilibrium is not None else ""
    assert named == str(run["equilibrium"].item())
    return out.label


def test_a_run_is_rebuilt_from_its_recorded_seed(reference):
    ds, spec = reference.dataset, small()
    p = spec.point_params(3)  # (lam, alpha0) = (0.6, 0.6): C order over the axes
    assert (p.lam, p.alpha0) == (0.6, 0.6)
    assert float(ds["lam"][1]) == 0.6 and float(ds["alpha0"][0]) == 0.6
    rebuilt = [_rebuild(spec, ds, (1, 0, 3))]
    # the first run of every outcome the sweep holds, and a circling run of a longer sweep
    # (none of the reference's runs settles by t = 40), so that the equilibrium is compared
    outcomes = ds["outcome"].to_numpy()
    for label in np.unique(outcomes):
        rebuilt.append(_rebuild(spec, ds, tuple(np.argwhere(outcomes == label)[0].tolist())))
    longer = small(axes=[("lam", [0.5])], replicates=2, t_span=(0.0, 150.0))
    rebuilt.append(_rebuild(longer, run_sweep(longer).dataset, (0, 1)))
    assert "circling" in rebuilt and len(set(rebuilt)) >= 3, rebuilt


def test_points_list_and_single_point():
    pts = run_sweep(small(axes=(), points=(("lam", "alpha0"), ((0.4, 0.6), (0.6, 1.0)))))
    ds = pts.dataset
    assert ds["outcome"].dims == ("point", "replicate")
    np.testing.assert_array_equal(ds["lam"], [0.4, 0.6])
    np.testing.assert_array_equal(ds["alpha0"], [0.6, 1.0])
    one = run_sweep(small(axes=(), replicates=3))
    assert one.dataset["outcome"].dims == ("replicate",)
    assert one.dataset["basin_count"].dims == ("basin",)


def test_mu_sets_both_gains_unless_mu_b_is_swept_too():
    spec = small(axes=[("mu", [2.0])])
    assert spec.point_params(0).mu_common == 2.0
    both = small(axes=[("mu", [2.0]), ("mu_b", [3.0])])
    p = both.point_params(0)
    assert float(p.mu[0]) == 2.0 and float(p.mu_b[0]) == 3.0
    assert dict(SWEEP_PARAMETERS) == _SWEPT  # the file reader knows the same parameters
    assert SWEEP_METHODS == _METHODS  # and the same methods


def test_a_chunk_builds_its_points_parameters_as_one_batch_with_their_bits():
    """SweepSpec.batch_params: member k is point_params of point k, bit for bit, for a grid
    (with mu setting mu_b, and not when mu_b is swept too), a list of points and one point."""
    specs = [
        small(axes=[("lam", [0.4, 0.6]), ("mu", [0.5, 2.0, 3.0]), ("speed", [1.0, 1.5])]),
        small(axes=[("mu", [2.0, 2.5]), ("mu_b", [3.0]), ("alpha", [0.1, 0.2, -0.3])]),
        small(axes=(), points=(("lam", "alpha0"), ((0.4, 0.6), (0.6, 1.0), (0.5, -0.2)))),
        small(axes=()),
    ]
    for spec in specs:
        for points in (range(spec.n_points), range(spec.n_points - 1, spec.n_points)):
            batch = spec.batch_params(points)
            assert len(batch) == len(points)
            for k, p in enumerate(points):
                assert batch[k] == spec.point_params(p), (spec.names, p)


def test_bad_specs_name_the_key():
    with pytest.raises(InvalidParameterError, match=r"`grid.lamda`: unknown parameter"):
        small(axes=[("lamda", [0.1])])
    with pytest.raises(InvalidParameterError, match=r"`grid.lam` must hold at least one value"):
        small(axes=[("lam", [])])
    with pytest.raises(InvalidParameterError, match=r"point with lam = 1.5: `lam` must lie"):
        small(axes=[("lam", [0.5, 1.5])])
    with pytest.raises(InvalidParameterError, match="`replicates`"):
        small(replicates=0)
    with pytest.raises(InvalidParameterError, match=r"`initial.seed` is set by the sweep"):
        small(initial={"kind": "random", "seed": 3})
    with pytest.raises(InvalidParameterError, match=r"`classify.window`"):
        SweepSpec.from_dict({**small().to_dict(), "classify": {"window": 2.0}})
    with pytest.raises(InvalidParameterError, match="`scheduler`"):
        run_sweep(small(), scheduler="localhost:8786")


def test_canonical_form_round_trips():
    spec = small()
    again = SweepSpec.from_dict(spec.to_dict())
    assert again.to_dict() == spec.to_dict() and again.digest() == spec.digest()
    renamed = SweepSpec.from_dict({**spec.to_dict(), "name": "other", "description": "x"})
    assert renamed.digest() == spec.digest()  # labels do not change the results
    assert small(seed=12).digest() != spec.digest()


def test_wilson_interval_textbook_values():
    lo, hi = wilson_interval(np.array([0, 5, 10]), 10)
    np.testing.assert_allclose(lo, [0.0, 0.236593, 0.722467], atol=1e-6)
    np.testing.assert_allclose(hi, [0.277533, 0.763407, 1.0], atol=1e-6)
    with pytest.raises(InvalidParameterError, match="`confidence`"):
        wilson_interval(1, 2, confidence=1.0)


def test_basins_of_the_figure2_scenario():
    scenario = load_scenario(ROOT / "examples" / "circling.toml")
    res = basins(scenario, 16, t_end=150.0)
    assert res.seed == scenario.seed and res.replicates == 16
    assert int(res.counts.sum()) == 16
    assert res.fractions.sum() == pytest.approx(1.0)
    eq = [label for label in res.labels if label.startswith("ccw sigma=(+,+,+,+,+,+,+,+,+,+)")]
    assert eq, res.labels  # most starts settle on a leftmost-branch counter-clockwise circle
    assert res.settled + res.never_settled + res.fraction("collision") == pytest.approx(1.0)
    for label in eq:
        i = res.labels.index(label)
        assert res.ci_low[i] <= res.fractions[i] <= res.ci_high[i]
        assert np.isfinite(res.radius[i]) and np.isfinite(res.settle_time[i])
    d = res.to_dict()
    assert [b["basin"] for b in d["basins"]] == list(res.labels)
    again = basins(scenario.params, 4, seed=5, t_end=40.0, initial={"kind": "random",
                                                                   "radius": 3.0})  # fmt: skip
    assert again.seed == 5 and int(again.counts.sum()) == 4
    with pytest.raises(InvalidParameterError, match="`params_or_scenario`"):
        basins("circling.toml", 4)


def test_progress_reports_every_chunk():
    seen = []
    run = run_sweep(small(chunk_size=15), progress=seen.append)
    assert [p.chunks_done for p in seen] == [0, 1, 2]
    assert seen[-1].runs_done == seen[-1].runs_total == 30
    assert seen[-1].rate > 0 and seen[-1].agent_steps_per_s == pytest.approx(
        seen[-1].rate * 4 * 2000
    )
    assert run.runs_computed == 30 and run.chunks_skipped == 0
    xr.testing.assert_identical(run.dataset, run_sweep(small(chunk_size=15)).dataset)


def test_plots_of_a_sweep_and_of_basins(reference):
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from beaconpursuit.views.plots import plot_basins, plot_outcome_map

    ds = reference.dataset
    ax = plot_outcome_map(ds)
    assert isinstance(ax, Axes) and isinstance(ax.figure, Figure)
    assert ax.get_xlabel() == r"$\lambda$" and ax.get_ylabel() == r"$\alpha_0$ (rad)"
    assert ax.get_legend().get_texts()  # one entry per basin that wins somewhere
    name = str(ds["basin"][0].item())
    ax = plot_outcome_map(ds, "alpha0", "lam", basin=name)
    assert ax.get_xlabel() == r"$\alpha_0$ (rad)"
    bars = plot_basins(ds, select={"lam": 0.4, "alpha0": 0.8})
    heights = [p.get_height() for p in bars.patches]
    point = ds["basin_fraction"].sel(lam=0.4, alpha0=0.8).to_numpy()
    np.testing.assert_allclose(sorted(heights), sorted(point[point > 0]))
    with pytest.raises(InvalidParameterError, match="`select` must fix"):
        plot_basins(ds)
    with pytest.raises(InvalidParameterError, match="`basin` must be one of"):
        plot_outcome_map(ds, basin="no such basin")
    one = basins(BASE, 6, seed=2, t_end=20.0, dt=0.02, initial={"kind": "random", "radius": 2.0})
    ax = plot_basins(one)
    assert len(ax.patches) == int((one.fractions > 0).sum())


# -- dopri5 sweeps -----------------------------------------------------------------------------


def test_an_rk4_sweep_keeps_the_canonical_form_of_earlier_releases():
    """Stores written before sweeps could run dopri5 keep their digest, so they still resume."""
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    spec = SweepSpec(p, axes=[("lam", [0.4, 0.6])], replicates=3, seed=5, t_span=(0.0, 10.0),
                     dt=0.05)  # fmt: skip
    # printed by the release before this change (2d774d4) for the same spec
    assert spec.digest() == "748fc8ff296a0a9840017be196ab3cd20d3698732dd164928ecd4138829eaf91"
    assert "method" not in spec.to_dict()["integrator"]
    adaptive = SweepSpec.from_dict({**spec.to_dict(), "integrator": {
        **spec.to_dict()["integrator"], "method": "dopri5"}})  # fmt: skip
    assert adaptive.digest() != spec.digest()
    assert adaptive.to_dict()["integrator"] == {
        **spec.to_dict()["integrator"],
        "method": "dopri5",
        "rtol": 1e-9,
        "atol": 1e-12,
    }
    assert SweepSpec.from_dict(adaptive.to_dict()).digest() == adaptive.digest()


def test_bad_adaptive_settings_name_the_key():
    with pytest.raises(InvalidParameterError, match=r"`integrator.method` sweeps run on the"):
        small(method="dop853")
    with pytest.raises(InvalidParameterError, match=r"`integrator.rtol` applies to method"):
        small(rtol=1e-6)
    with pytest.raises(InvalidParameterError, match=r"`integrator.rtol` must be >= 2.22e-14"):
        small(method="dopri5", rtol=1e-15)
    with pytest.raises(InvalidParameterError, match=r"`integrator.atol` must be > 0"):
        small(method="dopri5", atol=0.0)
    with pytest.raises(InvalidParameterError, match=r"`integrator.atol` must be finite"):
        small(method="dopri5", atol=float("nan"))


def test_a_dopri5_sweep_runs_each_member_on_dopri5_and_agrees_with_rk4(reference):
    spec = small(method="dopri5", rtol=1e-8, atol=1e-10)
    run = run_sweep(spec)
    ds, ref = run.dataset, reference.dataset
    # a run of the sweep is the dopri5 run of its recorded seed, classified
    point = run.dataset.isel(lam=1, alpha0=0, replicate=3)
    p = spec.point_params(3)
    start = initial_from_spec("random", 4, seed=int(point["seed"]), radius=2.0).state
    traj = simulate(p, start, 40.0, method="dopri5", rtol=1e-8, atol=1e-10, dt=0.02,
                    save_every=spec.save_every)  # fmt: skip
    out = classify(traj, ClassifyOptions())
    assert out.label == str(point["outcome"].item())
    assert out.final_radius == pytest.approx(float(point["final_radius"]), rel=1e-12)
    # not the RK4 numbers bit for bit, but the same outcomes and radii to the tolerance of both
    np.testing.assert_array_equal(ds["seed"], ref["seed"])
    assert not np.array_equal(ds["final_radius"], ref["final_radius"])
    # the same outcomes, but where RK4's step misjudged a close encounter: there dopri5 agrees
    # with DOP853 at rtol 1e-12 (two runs here: RK4 at dt 0.02 came to 0.995e-3 of an agent,
    # under the 1e-3 guard, where the accurate closest approach is 1.02e-3; and a pass at
    # 3e-3 turned an agent by more than pi in one RK4 step, status "step_too_large")
    differ = np.argwhere(ds["outcome"].to_numpy() != ref["outcome"].to_numpy())
    assert len(differ) == 2, differ  # so the check below runs
    assert sorted(str(ref["status"][i, j, r].item()) for i, j, r in differ) == [
        "collision",
        "step_too_large",
    ]
    for i, j, r in differ:
        q = spec.point_params(int(np.ravel_multi_index((i, j), spec.grid_shape)))
        seed = int(ds["seed"][i, j, r])
        start = initial_from_spec("random", 4, seed=seed, radius=2.0).state
        tight = simulate(q, start, 40.0, method="dop853", rtol=1e-12, atol=1e-14, dt=0.02)
        assert str(ds["status"][i, j, r].item()) == tight.status
        assert tight.status != str(ref["status"][i, j, r].item())
    # radii at t = 40, still in the transient: 23 of 27 agree to 5e-6, four by 0.02-0.3 %
    ok = np.isfinite(ref["final_radius"].to_numpy())
    ok &= ds["outcome"].to_numpy() == ref["outcome"].to_numpy()
    np.testing.assert_allclose(ds["final_radius"].to_numpy()[ok],
                               ref["final_radius"].to_numpy()[ok], rtol=1e-2)  # fmt: skip
    stored = SweepSpec.from_dict(json.loads(ds.attrs["sweep"]))  # the provenance says so
    assert (stored.method, stored.rtol, stored.atol) == ("dopri5", 1e-8, 1e-10)
    # the same numbers however the work is split
    again = run_sweep(small(method="dopri5", rtol=1e-8, atol=1e-10, chunk_size=7))
    np.testing.assert_array_equal(again.dataset["final_radius"], ds["final_radius"])


def test_basins_of_a_dopri5_scenario_run_on_dopri5(tmp_path):
    text = (ROOT / "examples" / "circling.toml").read_text()
    assert "[integrator]" in text
    path = tmp_path / "adaptive.toml"
    adaptive = text.replace('method = "rk4"', 'method = "dopri5"\nrtol = 1e-7')
    assert adaptive != text
    path.write_text(adaptive)
    scenario = load_scenario(path)
    res = basins(scenario, 4, t_end=20.0)
    spec = SweepSpec.from_dict(json.loads(res.dataset.attrs["sweep"]))
    assert (spec.method, spec.rtol, spec.atol) == ("dopri5", 1e-7, 1e-12)
    rk4 = basins(load_scenario(ROOT / "examples" / "circling.toml"), 4, t_end=20.0)
    np.testing.assert_array_equal(res.dataset["seed"], rk4.dataset["seed"])
    assert not np.array_equal(res.dataset["final_radius"], rk4.dataset["final_radius"])
    path.write_text(text.replace('method = "rk4"', 'method = "RK45"'))
    with pytest.raises(InvalidParameterError, match=r"integrator.method 'RK45' is not one of"):
        basins(load_scenario(path), 4)


def test_sweep_dataset_units_are_cf_units(reference, tmp_path):
    import warnings

    ds = reference.dataset
    units = {name: ds[name].attrs.get("units") for name in ds.data_vars}
    assert units["final_radius"] == units["min_distance"] == "m"
    assert units["settle_time"] == units["stop_time"] == units["period"] == "s"
    assert units["growth"] == units["shape_spread"] == "1"
    assert "units" not in ds["outcome"].attrs  # text has no unit
    assert not {"length", "time"} & set(units.values())
    path = tmp_path / "sweep.nc"
    ds.to_netcdf(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        back = xr.open_dataset(path, decode_cf=True)
        try:
            assert back["settle_time"].dtype.kind == "f"  # "s" is a unit, not a timedelta
            np.testing.assert_array_equal(back["final_radius"], ds["final_radius"])
        finally:
            back.close()
