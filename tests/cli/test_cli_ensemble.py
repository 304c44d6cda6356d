"""Ensembles on the command line: `sweep`, `basins`, `sweep-plot`.

Tiny sweeps (three agents, T = 20, in-process) so that the file stays fast: exit codes, the
files written, the printed fractions against `read_sweep` and `basins`, the store and
`--resume`, Ctrl-C, and bad input as one `error:` line with the store untouched.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from beaconpursuit.cli import COMMANDS, EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.cli.common import EXIT_INTERRUPTED, EXIT_UNFINISHED
from beaconpursuit.ensembles import run as E
from beaconpursuit.ensembles.distributed import usable_cores
from beaconpursuit.errors import DistributedError
from beaconpursuit.files.scenario import load_scenario
from beaconpursuit.files.store import read_netcdf
from beaconpursuit.files.sweep_file import load_sweep
from beaconpursuit.files.sweep_store import read_sweep_store
from optional import require_module
from sweeps import small_sweep

SWEEP = small_sweep("cli-test")
CHUNKS = 4  # one point (4 replicates) per chunk
LOCAL_N = f"--scheduler must be local:N with a whole number N from 1 to {usable_cores()} "

SCENARIO = """
name = "few"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 3
radius = 2.0
[time]
t_end = 40.0
[integrator]
dt = 0.05
"""


@pytest.fixture
def runner():
    return CliRunner()


@pytest.fixture
def sweep_file(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    return path


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished store of SWEEP, its NetCDF export and the JSON summary of `sweep`."""
    folder = tmp_path_factory.mktemp("finished")
    (folder / "sweep.toml").write_text(SWEEP)
    store, nc = folder / "results.zarr", folder / "results.nc"
    args = ["sweep", str(folder / "sweep.toml"), "--out", str(store), "--nc", str(nc), "--json"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    return store, nc, json.loads(result.stdout)


def snapshot(path: Path) -> dict[str, str]:
    """Every file under a store with a digest of its bytes (and the folder's mtime)."""
    files = {
        str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(path.rglob("*"))
        if p.is_file()
    }
    return {**files, ".": str(path.stat().st_mtime_ns)}


def one_error_line(result, *fragments):
    """Exit 2, nothing on stdout and exactly one line `error: ...` holding every fragment."""
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ")
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def table_rows(text: str) -> list[list[str]]:
    """The body rows of a rich table, as stripped cells."""
    return [
        [cell.strip() for cell in line.split("│")[1:-1]]
        for line in text.splitlines()
        if line.startswith("│")
    ]


def test_commands_are_registered(runner):
    for name in ("sweep", "basins", "sweep-plot"):
        assert name in COMMANDS
        result = runner.invoke(cli, [name, "--help"])
        assert result.exit_code == EXIT_OK and "Usage:" in result.stdout
    assert "--resume" in runner.invoke(cli, ["sweep", "--help"]).stdout


# -- sweep ----------------------------------------------------------------------------------------


def test_sweep_json_equals_read_sweep(finished):
    store, nc, summary = finished
    ds = E.read_sweep(store)
    assert summary["complete"] and summary["chunks_computed"] == CHUNKS == summary["chunks_total"]
    assert summary["chunks_skipped"] == 0 and summary["runs_computed"] == 16
    assert summary["files"] == {"store": str(store), "netcdf": str(nc)}
    assert summary["parameters"] == ["lam", "alpha0"] and len(summary["results"]) == 4
    assert summary["basins"] == [str(b) for b in ds["basin"].to_numpy()]
    for point in summary["results"]:
        at = ds.sel(**point["values"])  # exact coordinates: JSON floats round-trip
        assert point["runs"] == int(at["runs"]) == 4
        assert sum(b["count"] for b in point["basins"]) == 4
        for b in point["basins"]:
            one = at.sel(basin=b["basin"])
            assert b["count"] == int(one["basin_count"])
            assert b["fraction"] == float(one["basin_fraction"])
            assert (b["ci_low"], b["ci_high"]) == (
                float(one["basin_ci_low"]),
                float(one["basin_ci_high"]),
            )
    back = read_netcdf(nc)
    for name in ("basin_fraction", "basin_ci_low", "outcome", "seed"):
        np.testing.assert_array_equal(back[name].to_numpy(), ds[name].to_numpy())


def test_resume_of_a_finished_store_prints_the_table_and_computes_nothing(runner, finished):
    store, _, summary = finished
    before = snapshot(store)
    source = summary["source"]
    result = runner.invoke(cli, ["sweep", source, "--out", str(store), "--resume"])
    assert result.exit_code == EXIT_OK, result.output
    assert snapshot(store) == before
    lines = result.stdout.splitlines()
    assert lines[0] == "cli-test: 4 points x 4 replicates = 16 runs in 4 chunks, seed 5"
    assert lines[1] == "4 of 4 chunks were stored already (not computed again)"
    assert lines[-1] == f"wrote store: {store}"
    # The table's rows are read_sweep's numbers: each point's basins that some run reached.
    ds = E.read_sweep(store)
    expected = []
    for lam in ds["lam"].to_numpy():
        for alpha0 in ds["alpha0"].to_numpy():
            at = ds.sel(lam=lam, alpha0=alpha0)
            for b in ds["basin"].to_numpy():
                one = at.sel(basin=b)
                if int(one["basin_count"]) > 0:
                    lo, hi = float(one["basin_ci_low"]), float(one["basin_ci_high"])
                    expected.append(
                        [
                            str(b),
                            str(int(one["basin_count"])),
                            f"{float(one['basin_fraction']):.3f}",
                            f"[{lo:.3f}, {hi:.3f}]",
                        ]
                    )
    rows = table_rows(result.stdout)
    assert [row[3:] for row in rows] == expected
    assert rows[0][:3] == ["0.4", f"{np.pi / 5:.6g}", "4"]


def test_existing_store_without_resume_is_refused_untouched(runner, finished):
    store, _, summary = finished
    before = snapshot(store)
    one_error_line(
        runner.invoke(cli, ["sweep", summary["source"], "--out", str(store)]),
        f"--out '{store}' already holds this sweep (4/4 chunks done)",
        "--resume",
    )
    assert snapshot(store) == before


@pytest.mark.parametrize(
    ("change", "extra", "fragments"),
    [
        (("lam = [", "lamda = ["), [], ["grid.lamda: unknown parameter (did you mean lam?)"]),
        (("lam = [0.4, 0.6]", "lam = []"), [], ["grid.lam: empty range"]),
        (
            ("lam = [0.4, 0.6]", "lam = { start = 0.4, stop = 0.6, num = 0 }"),
            [],
            ["grid.lam.num: empty range"],
        ),
        (("lam = [0.4, 0.6]", "lam = [0.4, 1.6]"), [], ["grid.lam[1]: must lie in the closed"]),
        (None, ["--scheduler", "local:0"], ["--scheduler must be local:N", "'local:0'"]),
        (None, ["--scheduler", "127.0.0.1:8786"], ["tcp://HOST:8786, got '127.0.0.1:8786'"]),
        (None, ["--scheduler", "local:99999999999999999999"], [LOCAL_N, "'local:999"]),
        (None, ["--scheduler", f"local:{usable_cores() + 1}"], [LOCAL_N]),
        (None, ["--scheduler", "local:2.5"], [LOCAL_N, "'local:2.5'"]),
        (None, ["--scheduler", "local:-1"], [LOCAL_N, "'local:-1'"]),
    ],
)
def test_bad_sweep_input_is_one_line_and_writes_nothing(
    runner, sweep_file, change, extra, fragments
):
    if change is not None:
        sweep_file.write_text(SWEEP.replace(*change))
    out = sweep_file.parent / "s.zarr"
    one_error_line(
        runner.invoke(cli, ["sweep", str(sweep_file), "--out", str(out), *extra]), *fragments
    )
    assert not out.exists()


def test_changed_grid_under_a_store_is_refused_untouched(runner, finished, tmp_path):
    store, _, _ = finished
    before = snapshot(store)
    changed = tmp_path / "changed.toml"
    changed.write_text(SWEEP.replace("lam = [0.4, 0.6]", "lam = [0.4, 0.5, 0.6]"))
    for resume in ([], ["--resume"]):
        one_error_line(
            runner.invoke(cli, ["sweep", str(changed), "--out", str(store), *resume]),
            f"--out '{store}' holds a different sweep (changed: grid.axes)",
        )
    assert snapshot(store) == before


def test_missing_sweep_file_and_options(runner, tmp_path):
    one_error_line(
        runner.invoke(cli, ["sweep", str(tmp_path / "no.toml"), "--out", str(tmp_path / "s")]),
        "sweep file not found",
    )
    one_error_line(runner.invoke(cli, ["sweep", str(tmp_path / "no.toml")]), "--out")


def test_missing_dask_extra_is_one_line_before_any_store(runner, sweep_file, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = sweep_file.parent / "s.zarr"
    args = ["sweep", str(sweep_file), "--out", str(out), "--scheduler", "local:1"]
    one_error_line(runner.invoke(cli, args), "pip install 'beaconpursuit[distributed]'")
    assert not out.exists()


def test_unreachable_scheduler_is_one_line_and_leaves_no_store(runner, sweep_file, monkeypatch):
    require_module("distributed", "the [distributed] extra is not installed")

    def unreachable(distributed, scheduler, *args):
        raise OSError(f"Timed out trying to connect to {scheduler} after 30 s")

    monkeypatch.setattr(E, "run_on_dask", unreachable)  # as Client(address) fails, but at once
    out = sweep_file.parent / "s.zarr"
    args = ["sweep", str(sweep_file), "--out", str(out), "--scheduler", "tcp://127.0.0.1:1"]
    one_error_line(
        runner.invoke(cli, args),
        "--scheduler tcp://127.0.0.1:1: Dask failed: Timed out trying to connect",
    )
    assert not out.exists()  # run_sweep had created it; nothing reached it


def test_a_dask_failure_is_one_line_exit_3_and_the_store_resumes(
    runner, sweep_file, finished, monkeypatch
):
    require_module("distributed", "the [distributed] extra is not installed")

    def lost_after_two(distributed, scheduler, spec, pending, sink):
        payload = spec.to_json()
        for chunk in pending[:2]:
            sink(E.run_chunk(payload, chunk))
        raise DistributedError(
            f"lost the connection to the Dask scheduler {scheduler} while chunk 2 ran",
            chunk=2,
            address=scheduler,
        )

    monkeypatch.setattr(E, "run_on_dask", lost_after_two)
    out = sweep_file.parent / "s.zarr"
    args = ["sweep", str(sweep_file), "--out", str(out)]
    result = runner.invoke(cli, [*args, "--scheduler", "tcp://127.0.0.1:8786"])
    assert result.exit_code == EXIT_UNFINISHED == 3
    assert result.stdout == ""
    assert result.stderr.splitlines() == [
        "error: lost the connection to the Dask scheduler tcp://127.0.0.1:8786 while chunk 2 "
        f"ran; 2 of 4 chunks are stored in {out}: run the same command with --resume to continue"
    ]
    result = runner.invoke(cli, [*args, "--resume", "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert summary["chunks_skipped"] == 2 and summary["chunks_computed"] == 2
    assert summary["results"] == finished[2]["results"]


def test_interrupted_sweep_says_what_is_stored_and_resume_computes_only_the_rest(
    runner, sweep_file, finished, monkeypatch
):
    calls: list[int] = []
    real = E.run_chunk

    def stop_at_the_third(payload, chunk, *args):
        calls.append(chunk)
        if len(calls) == 3:
            raise KeyboardInterrupt  # Ctrl-C while the third chunk runs
        return real(payload, chunk, *args)

    monkeypatch.setattr(E, "run_chunk", stop_at_the_third)
    out = sweep_file.parent / "s.zarr"
    args = ["sweep", str(sweep_file), "--out", str(out)]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_INTERRUPTED == 130
    assert result.stdout == ""
    assert result.stderr.splitlines() == [
        f"interrupted: 2 of 4 chunks finished and stored in {out}; run the same command with "
        "--resume to continue"
    ]
    done = set(np.flatnonzero(read_sweep_store(out).done).tolist())
    assert done == set(calls[:2])
    # Not resumed by accident: the same command without --resume is refused.
    one_error_line(runner.invoke(cli, args), "(2/4 chunks done)", "--resume")
    calls.clear()
    result = runner.invoke(cli, [*args, "--resume", "--json"])
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert summary["chunks_skipped"] == 2 and summary["chunks_computed"] == 2
    assert sorted(calls) == sorted(set(range(CHUNKS)) - done)  # only the chunks not stored
    assert summary["results"] == finished[2]["results"]


CTRL_C = """
import sys
from beaconpursuit.cli import main
main(sys.argv[1:])
"""


def test_ctrl_c_in_a_real_process_exits_130(tmp_path):
    # One point, 20 chunks of 50 runs of T = 200: stopped once the first chunk is stored.
    sweep_file, out = tmp_path / "long.toml", tmp_path / "long.zarr"
    changes = {
        "replicates = 4": "replicates = 1000",
        "chunk_size = 4": "chunk_size = 50",
        'alpha0 = ["pi/5", "pi/4"]': "",
        "[0.4, 0.6]": "[0.4]",
        "t_end = 20.0": "t_end = 200.0",
    }
    text = SWEEP
    for old, new in changes.items():
        text = text.replace(old, new)
    sweep_file.write_text(text)
    child = subprocess.Popen(
        [sys.executable, "-c", CTRL_C, "sweep", str(sweep_file), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        # Generous: the child may compile the kernels first on a loaded machine.
        deadline, stored_one = time.monotonic() + 300.0, False
        while time.monotonic() < deadline and child.poll() is None:
            if out.exists() and read_sweep_store(out).done.any():
                stored_one = True
                break
            time.sleep(0.05)
        assert child.poll() is None, "the sweep finished before it could be interrupted"
        assert stored_one, "no chunk was stored within the deadline"
        os.kill(child.pid, signal.SIGINT)
        stdout, stderr = child.communicate(timeout=60)
    finally:
        child.kill()
        child.wait()
    assert child.returncode == EXIT_INTERRUPTED, stderr
    stored = int(read_sweep_store(out).done.sum())
    assert stdout == "" and stderr.splitlines() == [
        f"interrupted: {stored} of 20 chunks finished and stored in {out}; run the same command "
        "with --resume to continue"
    ]


def test_progress_bar_on_a_terminal(runner, sweep_file, monkeypatch):
    monkeypatch.setenv("FORCE_COLOR", "1")  # rich draws as on a terminal
    for columns, fragments in (("80", []), ("150", ["agent-steps/s"])):
        monkeypatch.setenv("COLUMNS", columns)
        out = sweep_file.parent / f"s{columns}.zarr"
        result = runner.invoke(cli, ["sweep", str(sweep_file), "--out", str(out), "--json"])
        assert result.exit_code == EXIT_OK, result.output
        assert json.loads(result.stdout)["complete"]  # stdout holds only the JSON
        for fragment in ("sweep cli-test", "4/4 chunks, 16/16 runs", "runs/s", "left", *fragments):
            assert fragment in result.stderr, result.stderr


def test_sweep_on_a_local_dask_cluster(runner, sweep_file, finished):
    require_module("distributed", "the [distributed] extra is not installed")
    out = sweep_file.parent / "s.zarr"
    args = ["sweep", str(sweep_file), "--out", str(out), "--scheduler", "local:1", "--json"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    assert summary["scheduler"] == "local:1" and summary["chunks_computed"] == CHUNKS
    assert summary["results"] == finished[2]["results"]  # the same bits as in-process


# -- basins ---------------------------------------------------------------------------------------


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "few.toml"
    path.write_text(SCENARIO)
    return path


def test_basins_json_and_figure_equal_the_library(runner, scenario_file, tmp_path):
    out = tmp_path / "plots"
    args = ["basins", str(scenario_file), "--replicates", "8", "--out", str(out), "--json"]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.stdout)
    expected = E.basins(load_scenario(scenario_file), 8)
    assert summary["seed"] == expected.seed == 3 and summary["replicates"] == 8
    assert summary["basins"] == expected.to_dict()["basins"]
    assert summary["settled"] == expected.settled
    assert summary["never_settled"] == expected.never_settled
    assert summary["collided"] == expected.fraction("collision")
    figure = out / "few-basins.png"
    assert summary["files"] == {"figure": str(figure)}
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_basins_table(runner, scenario_file, tmp_path):
    args = ["basins", str(scenario_file), "--replicates", "6", "--seed", "11"]
    args += ["--out", str(tmp_path)]
    result = runner.invoke(cli, args)
    assert result.exit_code == EXIT_OK, result.output
    expected = E.basins(load_scenario(scenario_file), 6, seed=11)
    lines = result.stdout.splitlines()
    assert lines[0] == "few: basins of attraction from 6 random starts (random, seed 11), t = 0..40"
    rows = table_rows(result.stdout)
    assert [row[:4] for row in rows] == [
        [label, str(c), f"{f:.3f}", f"[{lo:.3f}, {hi:.3f}]"]
        for label, c, f, lo, hi in zip(
            expected.labels,
            expected.counts,
            expected.fractions,
            expected.ci_low,
            expected.ci_high,
            strict=True,
        )
    ]
    assert lines[-1] == f"wrote figure: {tmp_path / 'few-basins.png'}"


@pytest.mark.parametrize(
    ("change", "extra", "fragments"),
    [
        (
            ('kind = "random"\nseed = 3', 'kind = "ring"'),
            [],
            ["SCENARIO: the scenario's initial condition (kind 'ring')", "random one"],
        ),
        (None, ["--replicates", "0"], ["--replicates"]),
        (None, ["--seed", "-1"], ["--seed"]),
        (None, ["--scheduler", "local"], ["--scheduler must be local:N"]),
        (("lam = 0.5", "lam = 1.5"), [], ["params.lam: must lie in the closed interval"]),
    ],
)
def test_basins_bad_input(runner, scenario_file, tmp_path, change, extra, fragments):
    if change is not None:
        scenario_file.write_text(SCENARIO.replace(*change))
    out = tmp_path / "plots"
    args = ["basins", str(scenario_file), "--replicates", "4", "--out", str(out), *extra]
    one_error_line(runner.invoke(cli, args), *fragments)
    assert not (out / "few-basins.png").exists()


# -- sweep-plot -----------------------------------------------------------------------------------


def test_sweep_plot_of_a_store_and_of_its_netcdf(runner, finished, tmp_path):
    store, nc, _ = finished
    for source, name in ((store, "map.png"), (nc, "map.svg")):
        target = tmp_path / name
        result = runner.invoke(cli, ["sweep-plot", str(source), "--out", str(target)])
        assert result.exit_code == EXIT_OK, result.output
        assert result.stdout.splitlines() == [
            "outcome map (most frequent basin) over lam x alpha0: 16 of 16 runs computed",
            f"wrote figure: {target}",
        ]
        assert target.stat().st_size > 0
    basin = finished[2]["basins"][0]
    args = ["sweep-plot", str(store), "--basin", basin, "--x", "alpha0", "--y", "lam"]
    result = runner.invoke(cli, [*args, "--out", str(tmp_path / "one.png")])
    assert result.exit_code == EXIT_OK, result.output
    assert f"(fraction of {basin}) over alpha0 x lam" in result.stdout


def test_sweep_plot_bad_input(runner, finished, tmp_path):
    store, _, _ = finished
    out = ["--out", str(tmp_path / "m.png")]
    one_error_line(
        runner.invoke(cli, ["sweep-plot", str(tmp_path / "no.zarr"), *out]), "no sweep store"
    )
    one_error_line(
        runner.invoke(cli, ["sweep-plot", str(store), "--at", "lam=0.5", *out]),
        "a map needs two grid parameters",
        "['alpha0'] after --at",
    )
    one_error_line(
        runner.invoke(cli, ["sweep-plot", str(store), "--at", "mu=1", *out]),
        "--at mu: not a grid parameter",
    )
    one_error_line(
        runner.invoke(cli, ["sweep-plot", str(store), "--basin", "nowhere", *out]),
        "--basin must be one of",
    )
    one_error_line(
        runner.invoke(cli, ["sweep-plot", str(store), "--out", "m.txt"]), "--out must end in"
    )
    assert not (tmp_path / "m.png").exists()


def _group(psutil, pgid):
    """(pid, command line) of the processes of a process group that have not ended."""
    found = []
    for process in psutil.process_iter():
        with contextlib.suppress(OSError, psutil.Error):
            if os.getpgid(process.pid) == pgid and process.status() != psutil.STATUS_ZOMBIE:
                found.append((process.pid, " ".join(process.cmdline())))
    return found


def _stored(store: Path) -> int:
    """Chunks marked done in a store being written (-1 if it cannot be read just now)."""
    try:
        return int(read_sweep_store(store).done.sum())
    except Exception:
        return -1


@pytest.mark.slow
@pytest.mark.skipif(usable_cores() < 2, reason="local:2 needs two cores")
def test_ctrl_c_stops_a_local_dask_sweep_cleanly_at_random_points(tmp_path):
    """SIGINT to the whole process group (as a terminal's Ctrl-C) at seeded random points of
    `sweep --scheduler local:2`: while Dask starts, or after k chunks are stored. Every time:
    exit 130, one line, no process left behind, and --resume completes the store to the bits of
    an uninterrupted run."""
    require_module("distributed", "the [distributed] extra is not installed")
    psutil = require_module("psutil", "psutil (with dask.distributed) is not installed")
    sweep_file = tmp_path / "sweep.toml"
    text = SWEEP.replace("replicates = 4", "replicates = 8")  # 4 points x 8 in 8 chunks
    sweep_file.write_text(text)
    spec = E.SweepSpec.from_dict(load_sweep(sweep_file))
    chunks = spec.n_chunks
    expected = E.run_sweep(spec).dataset  # the same bits as on Dask (test_distributed.py)
    rng = np.random.default_rng(18)
    interrupted = 0
    for k in range(15):  # 5 interrupted runs; a run that ended before its signal is drawn again
        if interrupted == 5:
            break
        out = tmp_path / f"s{k}.zarr"
        args = ["sweep", str(sweep_file), "--out", str(out), "--scheduler", "local:2"]
        child = subprocess.Popen(
            [sys.executable, "-c", CTRL_C, *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,  # its own process group, as a shell gives a command
        )
        try:
            after = int(rng.integers(0, chunks // 2))  # chunks stored first (0: Dask starting)
            delay = rng.uniform(0.0, 1.0 if after == 0 else 0.2)
            deadline = time.monotonic() + 120.0
            while child.poll() is None and time.monotonic() < deadline:
                if out.exists() and (after == 0 or _stored(out) >= after):
                    break
                time.sleep(0.01)
            time.sleep(delay)
            pending = chunks - _stored(out)
            os.killpg(child.pid, signal.SIGINT)
            stdout, stderr = child.communicate(timeout=120)
            settled = time.monotonic() + 3.0  # a helper process may still be ending
            while (left := _group(psutil, child.pid)) and time.monotonic() < settled:
                time.sleep(0.05)
        finally:
            with contextlib.suppress(OSError):
                os.killpg(child.pid, signal.SIGKILL)
            child.wait()
        if child.returncode == EXIT_OK and not 2 <= pending <= chunks:
            continue  # it may have ended before the signal came: not a point of the test
        interrupted += 1
        assert child.returncode == EXIT_INTERRUPTED, (after, delay, pending, stderr)
        assert stdout == "" and len(stderr.splitlines()) == 1, stderr
        assert stderr.startswith("interrupted: ") and f"stored in {out}" in stderr, stderr
        assert left == []
        resumed = E.run_sweep(spec, out, resume=True)
        xr.testing.assert_identical(resumed.dataset, expected)
    assert interrupted == 5
