"""Long runs in slices: the same bits as one call, Ctrl-C between slices, progress (issue 18)."""

from __future__ import annotations

import importlib
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from beaconpursuit.errors import RunInterrupted
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.simulate import simulate
from sweeps import small_sweep

simulate_module = importlib.import_module("beaconpursuit.simulation.simulate")

P5 = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
Y5 = random_state(5, seed=3, radius=3.0)
# two agents that start side by side, heading the same way: they close in and collide
P3 = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
Y3 = np.array([[1.0, 0.0, np.pi / 2], [-1.0, 0.0, np.pi / 2], [0.0, -3.0, 0.0]])


def one_call_and_sliced(monkeypatch, params, y0, t_span, steps_per_slice, **options):
    """The run as one compiled call, and in slices of ``steps_per_slice`` steps."""
    monkeypatch.setattr(simulate_module, "SLICE_WORK", 10**15)
    whole = simulate(params, y0, t_span, **options)
    monkeypatch.setattr(simulate_module, "SLICE_WORK", steps_per_slice * (params.n + 16))
    monkeypatch.setattr(simulate_module, "_SLICE_MIN_STEPS", 1)
    reports = []
    sliced = simulate(params, y0, t_span, progress=lambda t, t1: reports.append((t, t1)), **options)
    return whole, sliced, reports


def assert_same_run(whole, sliced):
    assert sliced.status == whole.status
    assert sliced.message == whole.message
    assert sliced.collision == whole.collision
    assert dict(sliced.settings) == dict(whole.settings)
    np.testing.assert_array_equal(sliced.times, whole.times)
    np.testing.assert_array_equal(sliced.states, whole.states)


@pytest.mark.parametrize("save_every", [1, 3, 7, 50])
@pytest.mark.parametrize("steps_per_slice", [7, 40])
def test_a_sliced_rk4_run_has_the_bits_of_one_call(monkeypatch, save_every, steps_per_slice):
    whole, sliced, reports = one_call_and_sliced(
        monkeypatch, P5, Y5, (0.5, 10.53), steps_per_slice, dt=0.01, save_every=save_every
    )
    assert whole.status == "success"
    assert_same_run(whole, sliced)
    # a report after every slice, the time reached increasing to t1
    assert len(reports) > 10
    times = [t for t, _ in reports]
    assert times == sorted(times) and times[-1] == pytest.approx(10.53)
    assert all(t1 == pytest.approx(10.53) for _, t1 in reports)


@pytest.mark.parametrize("save_every", [1, 10, 1000])
@pytest.mark.parametrize("steps_per_slice", [5, 64])
def test_a_sliced_rk4_run_stops_on_a_collision_as_one_call(
    monkeypatch, save_every, steps_per_slice
):
    whole, sliced, _ = one_call_and_sliced(
        monkeypatch, P3, Y3, 30.0, steps_per_slice, dt=0.01, save_every=save_every,
        collision_distance=0.5,
    )  # fmt: skip
    assert whole.status == "collision" and 0 < whole.t_final < 30
    assert_same_run(whole, sliced)


def test_a_collision_at_the_start_of_a_sliced_run(monkeypatch):
    y0 = Y3.copy()
    y0[1, 0] = 0.9999
    whole, sliced, reports = one_call_and_sliced(
        monkeypatch, P3, y0, 10.0, 5, dt=0.01, collision_distance=2.0
    )
    assert whole.status == "collision" and whole.t_final == 0.0
    assert_same_run(whole, sliced)
    assert reports == []


def test_a_short_run_is_one_call_without_reports(monkeypatch):
    from beaconpursuit.simulation import integrate

    calls = []
    real = integrate.rk4_batch

    def counted(*args, **kwargs):
        calls.append(kwargs["n_steps"])
        return real(*args, **kwargs)

    monkeypatch.setattr(integrate, "rk4_batch", counted)
    monkeypatch.setattr(simulate_module, "rk4_batch", counted)
    reports = []
    simulate(P5, Y5, 10.0, progress=lambda t, t1: reports.append(t))
    assert calls == [1000] and reports == []
    monkeypatch.setattr(simulate_module, "SLICE_WORK", 100 * (5 + 16))
    monkeypatch.setattr(simulate_module, "_SLICE_MIN_STEPS", 1)
    simulate(P5, Y5, 10.0, progress=lambda t, t1: reports.append(t))
    assert calls[1:] == [100] * 10 and len(reports) == 10
    monkeypatch.setattr(simulate_module, "_SLICE_MIN_STEPS", 120)  # large rings: long slices
    simulate(P5, Y5, 10.0)
    assert calls[11:] == [120] * 8 + [40]


def test_a_sliced_dopri5_run_agrees_within_its_tolerance_and_repeats(monkeypatch):
    options = {"method": "dopri5", "dt": 0.01, "save_every": 10, "rtol": 1e-9, "atol": 1e-12}
    whole, sliced, reports = one_call_and_sliced(monkeypatch, P5, Y5, 20.0, 300, **options)
    again = simulate(P5, Y5, 20.0, **options)
    assert whole.status == sliced.status == "success" and len(reports) > 5
    np.testing.assert_array_equal(sliced.times, whole.times)
    np.testing.assert_allclose(sliced.states, whole.states, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(again.states, sliced.states)  # the slicing is deterministic


def _interrupt_after(seconds):
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("method", ["rk4", "dopri5"])
def test_ctrl_c_stops_a_long_run_between_slices_and_keeps_what_it_reached(method):
    simulate(P5, Y5, 1.0, method=method)  # compiled before the clock starts
    handler = signal.getsignal(signal.SIGINT)
    timer = _interrupt_after(0.5)
    start = time.perf_counter()
    with pytest.raises(RunInterrupted) as info:
        simulate(P5, Y5, 1e6, method=method, save_every=100)
    elapsed = time.perf_counter() - start
    timer.join()
    assert isinstance(info.value, KeyboardInterrupt)
    assert elapsed < 3.0  # a slice is 0.1-0.4 s
    assert signal.getsignal(signal.SIGINT) is handler
    traj = info.value.trajectory
    assert traj.status == "interrupted" and not traj.success
    assert 0 < traj.t_final < 1e6
    assert f"t = {traj.t_final:.6g}" in traj.message and "interrupted" in traj.message
    assert traj.times[-1] == traj.t_final and traj.states.shape == (traj.times.size, 5, 3)
    if method == "rk4":  # what it reached is the start of the whole run, bit for bit
        head = simulate(P5, Y5, traj.t_final, save_every=100)
        np.testing.assert_array_equal(traj.states, head.states)
        np.testing.assert_array_equal(traj.times, head.times)


def test_ctrl_c_during_a_run_of_one_call_keeps_the_finished_run(monkeypatch):
    monkeypatch.setattr(simulate_module, "SLICE_WORK", 10**15)
    simulate(P5, Y5, 1.0)
    timer = _interrupt_after(0.3)
    with pytest.raises(RunInterrupted) as info:
        simulate(P5, Y5, 3e4, save_every=100)  # 3 x 10^6 steps: one call of a second or more
    timer.join()
    traj = info.value.trajectory
    assert traj.status == "success" and traj.t_final == 3e4


@pytest.mark.parametrize("options", [{"t_eval": np.linspace(0.0, 3e4, 301)}, {"dt": 0.7}])
def test_ctrl_c_during_one_dopri5_call_at_given_times_keeps_the_finished_run(options):
    """A "dopri5" run at t_eval (or on a span that is no whole number of dt) is one compiled
    call, not sliced: Ctrl-C during it keeps the finished run, as for any one call."""
    simulate(P5, Y5, 1.0, method="dopri5", t_eval=[0.0, 1.0])  # compiled before the clock
    timer = _interrupt_after(0.3)
    with pytest.raises(RunInterrupted) as info:
        simulate(P5, Y5, 3e4, method="dopri5", **options)  # a second or more
    timer.join()
    traj = info.value.trajectory
    assert traj.status == "success" and traj.t_final == 3e4


def test_ctrl_c_in_a_scipy_method_keeps_the_initial_state():
    timer = _interrupt_after(0.5)
    with pytest.raises(RunInterrupted) as info:
        simulate(P5, Y5, 1e5, method="rk45", save_every=100)
    timer.join()
    traj = info.value.trajectory
    assert traj.status == "interrupted" and traj.t_final == 0.0
    np.testing.assert_array_equal(traj.states[0], Y5)


# -- the command line -------------------------------------------------------------------------

LONG = """
name = "long"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "ring"
radius = 1.0
[time]
t_end = {t_end}
[integrator]
dt = 0.01
save_every = 1000
[output]
png = false
"""


def _beaconpursuit(*args):
    return [sys.executable, "-m", "beaconpursuit", *args]


def _env():
    return {**os.environ, "PYTHONWARNINGS": "error", "TERM": "xterm", "COLUMNS": "120"}


def test_sigint_to_run_writes_the_partial_run_and_exits_130(tmp_path):
    warm = tmp_path / "warm.toml"
    warm.write_text(LONG.format(t_end=1.0))  # loads (or compiles) the kernel first
    start = time.perf_counter()
    warm_up = subprocess.run(_beaconpursuit("run", str(warm)), cwd=tmp_path, env=_env())
    assert warm_up.returncode == 0
    startup = time.perf_counter() - start  # the signal must come once the run integrates
    path = tmp_path / "long.toml"
    path.write_text(LONG.format(t_end=1e7))  # 10^9 steps: minutes of work
    child = subprocess.Popen(
        _beaconpursuit("run", str(path), "--json", "--force"), cwd=tmp_path, env=_env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    time.sleep(max(4.0, 2 * startup))
    os.kill(child.pid, signal.SIGINT)
    start = time.perf_counter()
    out, err = child.communicate(timeout=60)
    assert time.perf_counter() - start < 5.0
    assert child.returncode == 130, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: interrupted at t = "), err
    from beaconpursuit.files.store import read_trajectory

    traj = read_trajectory(tmp_path / "out" / "long" / "long.nc")
    assert traj.status == "interrupted" and 0 < traj.t_final < 1e7
    import json

    assert json.loads(out)["status"] == "interrupted"


def test_ctrl_c_before_the_work_exits_130_with_one_line(monkeypatch, capsys, tmp_path):
    from beaconpursuit.cli import main
    from beaconpursuit.files import scenario

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario, "load_scenario", interrupted)
    for command in (["run", "x.toml"], ["equilibria", "x.toml"]):
        with pytest.raises(SystemExit) as info:
            main(command)
        assert info.value.code == 130
        assert capsys.readouterr().err == "error: interrupted\n"


def test_ctrl_c_before_a_sweep_starts_exits_130(monkeypatch, capsys, tmp_path):
    from beaconpursuit.cli import main
    from beaconpursuit.files import sweep_file as _sweep

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # Ctrl-C while the sweep file loads, before any chunk

    monkeypatch.setattr(_sweep, "load_sweep", interrupted)
    with pytest.raises(SystemExit) as info:
        main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "s.zarr")])
    assert info.value.code == 130
    assert capsys.readouterr().err == "error: interrupted\n"


def _on_a_pty(args, cwd, seconds=60):
    """Run ``args`` with stderr on a pseudo-terminal; (exit status, what the terminal got)."""
    import pty
    import select

    leader, follower = pty.openpty()
    child = subprocess.Popen(
        args, cwd=cwd, env=_env(), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        stderr=follower,
    )  # fmt: skip
    os.close(follower)
    seen = b""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        ready, _, _ = select.select([leader], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(leader, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
        elif child.poll() is not None:
            break
    os.close(leader)
    return child.wait(timeout=seconds), seen.decode(errors="replace")


def test_run_draws_a_progress_bar_on_a_terminal_only(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(LONG.format(t_end=3e4).replace("save_every = 1000", "save_every = 100"))
    code, seen = _on_a_pty(_beaconpursuit("run", str(path), "--force"), tmp_path)
    assert code == 0
    assert "t = " in seen and "of 30000" in seen and "left" in seen
    code, seen = _on_a_pty(_beaconpursuit("run", str(path), "--quiet", "--force"), tmp_path)
    assert code == 0 and seen == ""
    piped = subprocess.run(
        _beaconpursuit("run", str(path), "--force"), cwd=tmp_path, env=_env(),
        capture_output=True, text=True,
    )  # fmt: skip
    assert piped.returncode == 0 and piped.stderr == ""


SWEEP = small_sweep("bar-test")


def test_every_long_command_takes_quiet():
    from click.testing import CliRunner

    from beaconpursuit.cli import cli

    for command in ("run", "sweep", "basins", "reproduce", "robustness", "stability-map"):
        result = CliRunner().invoke(cli, [command, "--help"])
        assert result.exit_code == 0 and "--quiet" in result.stdout, command


MAP = ["stability-map", "--x", "alpha=-pi:pi:1200", "--y", "alpha0=-pi:pi:1000", "--n", "10"]
MAP += ["--lam", "0.5", "--m", "3", "--force", "--out", "map.png"]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (MAP, ["stability map", "steps", "left"]),
        (["sweep", "bar.toml", "--out", "{out}"], ["sweep bar-test", "chunks", "runs"]),
    ],
    ids=["stability-map", "sweep"],
)
def test_long_commands_draw_a_bar_on_a_terminal_only(tmp_path, args, words):
    (tmp_path / "bar.toml").write_text(SWEEP)
    for k, flags in enumerate(([], ["--quiet"], None)):
        command = [a.replace("{out}", f"s{k}.zarr") for a in args]
        if flags is None:  # piped: nothing on stderr
            piped = subprocess.run(
                _beaconpursuit(*command), cwd=tmp_path, env=_env(), capture_output=True, text=True
            )
            assert piped.returncode == 0 and piped.stderr == "", piped.stderr
            continue
        code, seen = _on_a_pty(_beaconpursuit(*command, *flags), tmp_path)
        assert code == 0
        if flags:
            assert seen == ""
        else:
            for word in words:
                assert word in seen, (word, seen[-400:])


def test_a_map_in_bands_is_the_map_of_one_pass(monkeypatch, tmp_path):
    import xarray as xr
    from click.testing import CliRunner

    from beaconpursuit.cli import cli, stability_map

    args = [*MAP[:-1], str(tmp_path / "map.png")]
    args[2], args[4] = "alpha=-pi:pi:60", "alpha0=-pi:pi:50"
    monkeypatch.setattr(stability_map, "_BAND_POINTS", 10**9)
    assert CliRunner().invoke(cli, [*args, "--nc", str(tmp_path / "one.nc")]).exit_code == 0
    monkeypatch.setattr(stability_map, "_BAND_POINTS", 700)  # 4 bands of 12 or 13 rows
    assert CliRunner().invoke(cli, [*args, "--nc", str(tmp_path / "bands.nc")]).exit_code == 0
    with xr.open_dataset(tmp_path / "one.nc") as one, xr.open_dataset(tmp_path / "bands.nc") as b:
        one, b = one.load(), b.load()
    # the compiled kernel's serial and parallel paths may differ in the last bit
    xr.testing.assert_allclose(one, b, rtol=1e-13, atol=1e-15)
    for name in ("exists", "verdict", "theorem_holds", "mode", "collision_free"):
        xr.testing.assert_identical(one[name], b[name])
    assert one.attrs == b.attrs


def test_robustness_reports_each_run(monkeypatch):
    from beaconpursuit.files.scenario import load_scenario
    from beaconpursuit.robots import robustness_sweep

    root = os.path.join(os.path.dirname(__file__), "..", "examples", "robotarium.toml")
    reports = []
    robustness_sweep(
        load_scenario(root), "delay", [0.0, 1.0], duration=5.0,
        progress=lambda done, total: reports.append((done, total)),
    )  # fmt: skip
    assert reports == [(1, 3), (2, 3), (3, 3)]
