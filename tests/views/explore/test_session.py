"""The explorer's session: the setting as a scenario and a command, the theory, the map, the
motion, each against the mathematics or an independent route (no Panel involved)."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import cli
from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError, ScenarioError
from beaconpursuit.files.scenario import load_scenario, parse_scenario
from beaconpursuit.params import PursuitParams
from beaconpursuit.theory.equilibria import Equilibrium, equilibrium_values, evaluate_candidate
from beaconpursuit.theory.stability import stability_map, stability_report
from beaconpursuit.views.explore import session as S

ROOT = Path(__file__).resolve().parents[3]
PI = math.pi
FIGURE2_RADIUS = 1.129097  # examples/circling.toml's comment, Theorem 1 for Figure 2


def _rho_b(lam: float, mu: float, alpha_mean: float, alpha0: float, m: int, n: int, s: int):
    """Theorem 1 on the leftmost branch, written out: alpha* = m pi / n - mean(alpha_i),
    rho_b = lam / (mu (lam cos alpha0 + s (1 - lam) sin alpha*))."""
    a_star = m * PI / n - alpha_mean
    return lam / (mu * (lam * math.cos(alpha0) + s * (1 - lam) * math.sin(a_star)))


# -- the setting as a scenario ---------------------------------------------------------------


def test_defaults_are_figure_2():
    ours = S.scenario_of(S.Setting())
    shipped = load_scenario(ROOT / "examples" / "circling.toml")
    assert ours.params == shipped.params
    np.testing.assert_array_equal(ours.initial.state, shipped.initial.state)
    assert ours.t_span == shipped.t_span
    for key in ("method", "dt", "save_every"):
        assert ours.integrator[key] == shipped.integrator[key]
    assert S.setting_from_scenario(shipped) == S.Setting()


SETTINGS = {
    "figure 2": S.Setting(),
    "common float alpha": S.Setting(n=7, alpha=0.3141, alpha0=1.1, lam=0.3, mu=1.7, seed=3),
    "per agent, not pi": S.Setting(n=3, alpha=(0.1, -0.25, 1e-3), t_end=12.5, dt=0.005),
    "step graph": S.Setting(graph="step", graph_step=3),
    "chain": S.Setting(n=5, graph="chain", alpha=0.4),
    "circling beacon": S.Setting(n=6, alpha=PI / 6, beacon="circle", beacon_radius=2.0,
                                 beacon_speed=0.04, initial="ring", radius=1.2, t_end=20.0),
    "drift": S.Setting(n=4, alpha=0.5, beacon="drift", beacon_speed=-0.05, t_end=10.0),
    "lambda 0": S.Setting(n=5, lam=0.0, alpha=PI / 5, seed=4, min_separation=0.3),
    "lambda 1": S.Setting(n=4, lam=1.0, alpha=0.2),
    "ring cw": S.Setting(n=3, alpha=0.2, initial="ring", direction=-1, radius=1.0, save_every=5),
}  # fmt: skip


@pytest.mark.parametrize("name", SETTINGS)
def test_scenario_round_trip(name):
    setting = SETTINGS[name]
    text = S.scenario_toml(setting)
    scenario = parse_scenario(text)
    assert scenario.name == "explore"
    assert S.setting_from_scenario(scenario) == setting
    again = parse_scenario(scenario.to_toml())  # the resolved scenario reads back the same
    assert again.params == scenario.params
    np.testing.assert_array_equal(again.initial.state, scenario.initial.state)
    assert dict(again.integrator) == dict(scenario.integrator)
    # the parameters, independently of the scenario reader
    alpha = np.broadcast_to(np.asarray(setting.alpha, dtype=float), (setting.n,))
    expect = PursuitParams(
        n=setting.n, lam=setting.lam, mu=setting.mu, mu_b=setting.mu, alpha=alpha,
        alpha_b=setting.alpha0, speed=1.0,
    )  # fmt: skip
    assert scenario.params == expect


def test_angles_written_as_pi_only_where_exact():
    text = S.scenario_toml(S.Setting(n=3, alpha=(PI / 6, 7 * PI / 12, 0.5236), alpha0=-PI))
    assert 'alpha = ["pi/6", "7*pi/12", 0.5236]' in text
    assert 'alpha0 = "-pi"' in text


def test_saved_file_runs_to_the_same_end_state(tmp_path):
    setting = dataclasses.replace(S.Setting(), t_end=20.0)
    motion = S.motion_of(setting)
    path = tmp_path / "explore.toml"
    path.write_text(S.scenario_toml(setting))
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["run", str(path), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["t_final"] == motion.times[-1]
    ran = [a["beacon_distance"] for a in summary["agents"]]
    np.testing.assert_array_equal(ran, motion.rho_b[-1])
    assert (out / "explore.nc").is_file()


def _venv_env() -> dict[str, str]:
    bin_dir = str(Path(sys.executable).parent)
    src = str(ROOT / "src")
    path = os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", ""),
            "PYTHONPATH": path}  # fmt: skip


@pytest.mark.slow
def test_command_text_runs_in_bash(tmp_path):
    setting = dataclasses.replace(S.Setting(), t_end=5.0)
    command = S.command_text(setting)
    assert command.startswith("cat > explore.toml <<'")
    assert command.rstrip().endswith("beaconpursuit run explore.toml")
    done = subprocess.run(
        ["bash", "-c", command], cwd=tmp_path, env=_venv_env(), capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "explore.toml").read_text() == S.scenario_toml(setting)
    assert (tmp_path / "out" / "explore" / "explore.nc").is_file()
    assert "status: success" in done.stdout


def test_bad_values_get_the_command_lines_message(tmp_path):
    cases = [
        S.Setting(lam=1.2),
        S.Setting(n=1, alpha=0.3),
        S.Setting(alpha=(0.1, 0.2)),
        S.Setting(mu=-1.0),
        S.Setting(t_end=0.015),
        S.Setting(alpha0=float("nan")),
        S.Setting(graph="step", graph_step=10),
    ]
    for i, setting in enumerate(cases):
        with pytest.raises(ScenarioError) as info:
            S.scenario_of(setting)
        path = tmp_path / f"bad{i}.toml"
        path.write_text(S.scenario_toml(setting))
        result = CliRunner().invoke(cli, ["run", str(path), "--out", str(tmp_path / "o")])
        assert result.exit_code == 2
        assert result.output.strip().splitlines()[-1] == f"error: {info.value}"
        assert "\n" not in str(info.value)
        # every computation refuses it the same way
        for compute in (S.theory_of, S.map_of, S.motion_of, S.command_text):
            with pytest.raises(ScenarioError, match=f"^{_escape(str(info.value))}$"):
                compute(setting)


def _escape(text: str) -> str:
    import re

    return re.escape(text)


def test_wrong_types_refused_one_line():
    with pytest.raises(ScenarioError, match=r"^params.n: must be an integer"):
        S.scenario_of(S.Setting(n=10.0))
    with pytest.raises(InvalidParameterError, match="`lam` must be a number"):
        S.scenario_of(S.Setting(lam=None))
    with pytest.raises(ScenarioError, match=r"^law.graph: must be one of"):
        S.scenario_of(S.Setting(graph="star"))
    with pytest.raises(ScenarioError, match=r"^law.beacons\[0\].radius: must be > 0"):
        S.scenario_of(S.Setting(beacon="circle", beacon_radius=0.0, beacon_speed=0.1))


def test_setting_from_scenario_refuses_what_it_cannot_show():
    two = load_scenario(ROOT / "examples" / "two_beacons.toml")
    with pytest.raises(ScenarioError, match=r"^law.graph: the explorer cannot show the pursuit"):
        S.setting_from_scenario(two)
    ring_two = S.scenario_toml(S.Setting(n=4, alpha=0.3, beacon="drift")) + (
        '[[law.beacons]]\nmotion = "fixed"\nat = [1.0, 1.0]\n'
    )
    ring_two = ring_two.replace('graph = "ring"', 'graph = "ring"\nbeacon_of = [0, 0, 1, 1]')
    with pytest.raises(ScenarioError, match=r"^law.beacons: the explorer cannot show 2 beacons"):
        S.setting_from_scenario(parse_scenario(ring_two))
    explicit = parse_scenario(
        S.scenario_toml(S.Setting(n=3, alpha=0.2)).replace(
            'kind = "random"\nseed = 19\nradius = 3.0\nmin_separation = 0.1',
            'kind = "explicit"\nstate = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]',
        )
    )
    with pytest.raises(ScenarioError, match=r"^initial.kind: the explorer cannot show"):
        S.setting_from_scenario(explicit)
    moving = parse_scenario(
        S.scenario_toml(S.Setting()).replace("beacon = [0.0, 0.0]", "beacon = [1.0, 0.0]")
    )
    with pytest.raises(ScenarioError, match=r"^params.beacon: the explorer cannot show"):
        S.setting_from_scenario(moving)


def test_presets_are_the_shipped_scenarios():
    spiral = load_scenario(ROOT / "examples" / "spiral.toml")
    assert S.scenario_of(S.preset("Figure 4")).params == spiral.params
    np.testing.assert_array_equal(
        S.scenario_of(S.preset("Figure 4")).initial.state, spiral.initial.state
    )
    for name, file in (("Moving beacon", "moving_beacon"),
                       ("Pure pursuit (lambda = 0)", "lambda_zero")):  # fmt: skip
        shipped = load_scenario(ROOT / "examples" / f"{file}.toml")
        ours = S.scenario_of(S.preset(name))
        assert ours.params == shipped.params
        np.testing.assert_allclose(ours.initial.state, shipped.initial.state, rtol=0, atol=1e-15)
        assert ours.t_span == shipped.t_span
    with pytest.raises(InvalidParameterError, match="`preset` must be one of"):
        S.preset("Figure 9")


# -- alpha as text ---------------------------------------------------------------------------


def test_parse_alpha_patterns():
    assert S.parse_alpha("pi/6 x3, pi/7 x3, pi/8 x4", 10) == S.Setting().alpha
    assert S.parse_alpha(" 0.3 ", 4) == 0.3
    assert S.parse_alpha("0.1, 0.2, -pi/3", 3) == (0.1, 0.2, -PI / 3)
    assert S.parse_alpha("7pi/12 x2", 2) == (7 * PI / 12,) * 2


@pytest.mark.parametrize(
    ("text", "n", "message"),
    [
        ("", 3, "^params.alpha: required: one angle or n angles"),
        ("pi/", 3, r"^params.alpha: angle expression 'pi/' is invalid"),
        ("0.1, foo, 0.3", 3, r"^params.alpha\[1\]: angle expression 'foo' is invalid"),
        ("0.1 x2, pi/", 3, r"^params.alpha\[2\]: angle expression 'pi/' is invalid"),
        ("0.1, 0.2", 3, r"^params.alpha: must be one value or a list of n = 3 values \(one per "
                        r"agent\), got a list of 2$"),
        ("0.1 x0, 0.2", 1, r"^params.alpha\[0\]: repeat count must be >= 1"),
        ("0.1 x99999999999", 3, r"^params.alpha: must be one value or a list of n = 3 values"),
        ("0.1,", 2, r"^params.alpha\[1\]: must be an angle, got ''"),
    ],
)  # fmt: skip
def test_parse_alpha_errors(text, n, message):
    with pytest.raises(ScenarioError, match=message):
        S.parse_alpha(text, n)


def test_parse_alpha_errors_match_the_scenario_reader():
    """The same bad angle in a scenario file gets the same message."""
    with pytest.raises(ScenarioError) as ours:
        S.parse_alpha("0.1, 2*pi/x, 0.3", 3)
    text = S.scenario_toml(S.Setting(n=3, alpha=(0.1, 0.2, 0.3))).replace("0.2", '"2*pi/x"')
    with pytest.raises(ScenarioError) as reader:
        parse_scenario(text)
    assert str(ours.value) == str(reader.value)


def test_format_alpha_round_trips():
    rng = np.random.default_rng(23)
    cases = [PI / 4, -PI / 2, 0.0, 1e-300, *rng.uniform(-3, 3, 5)]
    cases += [tuple(rng.uniform(-1, 1, 5)), (PI / 6,) * 3 + (PI / 7,) * 3 + (PI / 8,) * 4, (0.2,)]
    cases += [tuple(float(v) for v in rng.integers(1, 12, 6) * PI / 12)]
    for alpha in cases:
        n = len(alpha) if isinstance(alpha, tuple) else 4
        assert S.parse_alpha(S.format_alpha(alpha), n) == alpha
    assert S.format_alpha(S.Setting().alpha) == "pi/6 x3, pi/7 x3, pi/8 x4"


# -- the theory ------------------------------------------------------------------------------


def _paper(setting):
    return S.scenario_of(setting).params


@pytest.mark.parametrize(
    "setting",
    [S.Setting(), S.Setting(n=7, alpha=0.3, alpha0=1.0, lam=0.3, mu=1.7),
     S.Setting(n=20, alpha=tuple(0.01 * np.sin(np.arange(20))))],
    ids=["figure 2", "common", "n = 20 per agent"],
)  # fmt: skip
def test_theory_rows_are_theorem_1(setting):
    theory = S.theory_of(setting)
    p = _paper(setting)
    assert theory.applies is None and theory.rows
    for row in theory.rows:
        _, rho_b, _ = equilibrium_values(p, (1,) * p.n, row.m, direction=row.direction)
        assert row.rho_b == pytest.approx(rho_b, rel=1e-12)
        written = _rho_b(p.lam, p.mu_common, float(np.mean(p.alpha)), p.alpha0, row.m, p.n,
                         row.direction)  # fmt: skip
        assert row.rho_b == pytest.approx(written, rel=1e-10)
        assert row.angular_speed == pytest.approx(row.direction / row.rho_b, rel=1e-12)
        eq = evaluate_candidate(p, (1,) * p.n, row.m, direction=row.direction)
        assert eq.key == (row.direction, (1,) * p.n, row.m)
    # the rows are exactly the leftmost candidates that evaluate_candidate accepts
    accepted = set()
    for m in range(1, 2 * p.n):
        eq = evaluate_candidate(p, (1,) * p.n, m)
        if isinstance(eq, Equilibrium):
            accepted.add((eq.direction, eq.m))
    assert {(r.direction, r.m) for r in theory.rows} == accepted
    assert theory.expected == tuple(r.rho_b for r in theory.rows if r.verdict == "stable")


def test_n20_per_agent_has_38_equilibria():
    theory = S.theory_of(S.Setting(n=20, alpha=tuple(0.01 * np.sin(np.arange(20)))))
    assert len(theory.rows) == 38
    assert theory.method == "numeric"


@pytest.mark.parametrize(
    "setting",
    [S.Setting(), S.Setting(n=7, alpha=0.3, alpha0=1.0, lam=0.3, mu=1.7),
     S.Setting(n=6, alpha=(0.1, 0.3, 0.2, 0.25, 0.15, 0.2), alpha0=0.4, lam=0.7)],
    ids=["figure 2", "common (closed form)", "per agent"],
)  # fmt: skip
def test_verdicts_are_stability_reports(setting):
    """The fast route against stability_report's full one, and a second numeric route."""
    theory = S.theory_of(setting)
    p = _paper(setting)
    for row in theory.rows:
        eq = evaluate_candidate(p, (1,) * p.n, row.m, direction=row.direction)
        full = stability_report(p, eq)
        assert row.verdict == full.verdict
        assert row.spectral_abscissa == pytest.approx(full.spectral_abscissa, abs=1e-9)
        assert row.frequency == pytest.approx(full.frequency, abs=1e-6)
        tangent = stability_report(p, eq, method="tangent")
        if abs(tangent.spectral_abscissa) > 1e-4:
            assert row.verdict == tangent.verdict
        assert row.spectral_abscissa == pytest.approx(tangent.spectral_abscissa, abs=1e-5)


def test_step_graph_theory_in_pursuit_order():
    """i -> i + 3 on 10 agents is one cycle: the ring relabelled, so the equilibria are those
    of the alpha_i taken in pursuit order."""
    setting = S.Setting(graph="step", graph_step=3)
    theory = S.theory_of(setting)
    assert theory.applies is None
    order = [(3 * k) % 10 for k in range(10)]
    alpha = tuple(np.asarray(setting.alpha)[order])
    relabelled = S.theory_of(dataclasses.replace(setting, graph="ring", alpha=alpha))
    assert theory.rows == relabelled.rows


@pytest.mark.parametrize(
    ("setting", "reason"),
    [
        (S.Setting(n=5, lam=0.0, alpha=PI / 5), "lambda = 0 lies outside the open interval"),
        (S.Setting(lam=1.0), "lambda = 1 lies outside the open interval"),
        (S.Setting(graph="chain"), "is not one cycle through all agents"),
        (S.Setting(graph="step", graph_step=2), "is not one cycle through all agents"),
        (S.Setting(beacon="circle", beacon_speed=0.05), "the beacon moves (circle)"),
        (S.Setting(beacon="drift", beacon_speed=0.05), "the beacon moves (constant_velocity)"),
    ],
)
def test_law_family_theory_says_why_and_motion_runs(setting, reason):
    setting = dataclasses.replace(setting, t_end=10.0)
    theory = S.theory_of(setting)
    assert reason in theory.applies and "\n" not in theory.applies
    assert theory.rows == () and theory.expected == ()
    data = S.map_of(setting)
    assert data.available is not None and reason in data.available
    assert data.verdict.size == 0
    motion = S.motion_of(setting)
    assert motion.status == "success"
    assert motion.predicted_radius is None
    assert reason in motion.message


def test_no_equilibrium_says_why():
    theory = S.theory_of(S.preset("Figure 4"))
    assert theory.rows == ()
    assert theory.reason.startswith("no circling equilibrium")


# -- the map ---------------------------------------------------------------------------------


def test_map_is_stability_map():
    setting = S.Setting(n=8, alpha=0.3, map_m=3)
    data = S.map_of(setting, size=(41, 31))
    ds = stability_map(("alpha", data.x), ("alpha0", data.y), n=8, m=3, lam=0.5, mu=1.0)
    np.testing.assert_array_equal(data.verdict, ds.verdict.values)
    sa = ds.spectral_abscissa.values
    exists = ~np.isnan(sa)
    np.testing.assert_array_equal(data.spectral_abscissa[exists], sa[exists])
    assert np.all(data.spectral_abscissa[~exists] == 0.0)
    assert np.all(data.verdict[~exists] == -2)
    assert np.isfinite(data.spectral_abscissa).all()
    assert data.x[0] == -PI / 2 and data.x[-1] == PI / 2 and data.y.shape == (31,)
    assert data.note is None and data.available is None


def test_move_to_then_the_map_point():
    setting = S.set_axes(S.Setting(n=6, alpha=0.2, map_m=1), "lam", "mu")
    moved = S.move_to(setting, 0.35, 1.4)
    assert (moved.lam, moved.mu) == (0.35, 1.4)
    data = S.map_of(moved)
    assert data.point == (0.35, 1.4)
    assert data.x_name == "lam" and data.y_name == "mu"
    p = S.scenario_of(moved).params
    assert data.point_verdict == stability_report(p, m=1).verdict
    assert S.theory_of(moved).rows[0].verdict == data.point_verdict  # ccw m = 1 first


def test_per_agent_alpha_map_is_the_mean():
    setting = S.Setting()  # Figure 2: alpha_i per agent, the map over (alpha, alpha0)
    motion = S.motion_of(setting)
    data = S.map_of(setting, motion=motion)
    assert data.m == 2  # the run settled on ccw m = 2
    assert data.note is not None and "mean" in data.note
    assert data.point == (pytest.approx(np.mean(setting.alpha), abs=1e-15), PI / 4)
    moved = S.move_to(setting, 0.1, 0.5)
    np.testing.assert_allclose(np.diff(moved.alpha), np.diff(setting.alpha), atol=1e-15)
    assert np.mean(moved.alpha) == pytest.approx(0.1, abs=1e-15)
    assert moved.alpha0 == 0.5
    # the mean's equilibrium has the per-agent setting's orbit radius (Theorem 1)
    common = S.theory_of(dataclasses.replace(setting, alpha=float(np.mean(setting.alpha))))
    per_agent = S.theory_of(setting)
    radius = {(r.direction, r.m): r.rho_b for r in per_agent.rows}
    for row in common.rows:
        assert row.rho_b == pytest.approx(radius[(row.direction, row.m)], rel=1e-12)


def test_map_input_errors():
    with pytest.raises(InvalidParameterError, match="`map_x` must be one of"):
        S.map_of(S.Setting(map_x="n"))
    with pytest.raises(InvalidParameterError, match="must name different parameters"):
        S.map_of(S.Setting(map_y="alpha"))
    with pytest.raises(InvalidParameterError, match="must lie in the open interval"):
        S.map_of(S.Setting(map_x="lam", map_x_range=(0.0, 1.0)))
    with pytest.raises(InvalidParameterError, match="must be increasing"):
        S.map_of(S.Setting(map_y_range=(1.0, 0.5)))
    with pytest.raises(InvalidParameterError, match=r"`map_m` must lie in 1..19"):
        S.map_of(S.Setting(map_m=10))
    with pytest.raises(InvalidParameterError):
        S.move_to(S.Setting(), float("nan"), 0.0)


# -- the motion ------------------------------------------------------------------------------


def test_figure_2_settles_on_theorem_1():
    motion = S.motion_of(S.Setting())
    assert motion.status == "success"
    assert motion.settled_label == "ccw m = 2" and motion.settled_m == 2
    assert round(motion.settled_radius, 6) == FIGURE2_RADIUS
    assert round(motion.predicted_radius, 6) == FIGURE2_RADIUS
    alpha = np.mean(S.Setting().alpha)
    assert motion.predicted_radius == pytest.approx(_rho_b(0.5, 1.0, alpha, PI / 4, 2, 10, 1))
    assert motion.settled_radius == pytest.approx(motion.predicted_radius, abs=1e-9)
    assert motion.message == (
        "settled on ccw m = 2, distance to the beacon 1.129097 (Theorem 1: 1.129097)"
    )
    # every agent on the circle at the end, measured from the positions
    end = np.hypot(*motion.positions[-1].T)
    np.testing.assert_allclose(end, motion.predicted_radius, atol=1e-8)
    assert motion.times.shape == (1501,) and motion.positions.shape == (1501, 10, 2)
    assert motion.beacon.shape == (1501, 1, 2) and motion.rho_b.shape == (1501, 10)


def test_frames_are_subsampled():
    motion = S.motion_of(dataclasses.replace(S.Setting(), t_end=10.0), frames=7)
    assert motion.times.tolist() == pytest.approx([0, 1.7, 3.3, 5, 6.7, 8.3, 10], abs=0.051)
    assert motion.times[0] == 0.0 and motion.times[-1] == 10.0
    assert motion.positions.shape == (7, 10, 2)


def test_a_run_that_does_not_settle_says_so():
    motion = S.motion_of(S.Setting(n=10, alpha=PI / 7, t_end=20.0))
    assert motion.status == "success"
    assert motion.settled_radius is None and motion.predicted_radius is None
    assert motion.message.startswith("no circling equilibrium reached by t = 20")


@pytest.mark.parametrize(
    ("setting", "who"),
    [
        (S.Setting(n=6, alpha=-1.0, alpha0=1.3, seed=1, t_end=40.0), "agents 5 and 6"),
        (S.Setting(n=6, alpha=-0.3, alpha0=0.0, seed=1, t_end=40.0), "agent 4 and the beacon"),
    ],
)
def test_collision_is_a_status(setting, who):
    motion = S.motion_of(setting)
    assert motion.status == "collision"
    c = motion.trajectory.collision
    assert motion.message.startswith(f"collision of {who} at t = {c.time:.6g}")
    assert motion.settled_radius is None
    assert np.isfinite(motion.positions).all()


def test_too_large_a_step_is_the_command_lines_error():
    with pytest.raises(ScenarioError, match=r"^integrator.dt: step too large"):
        S.motion_of(S.Setting(n=5, lam=0.0, alpha=0.0, t_end=100.0))


def test_picture_png():
    setting = dataclasses.replace(S.Setting(), t_end=5.0)
    png = S.picture_png(setting, S.motion_of(setting))
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 10_000
    with pytest.raises(InvalidParameterError):
        S.picture_png(setting, None)


# -- the portrait ----------------------------------------------------------------------------


def test_portrait_of_figure_4():
    from beaconpursuit.theory.pure_shape import phase_portrait

    setting = S.preset("Figure 4")
    portrait = S.portrait_of(setting)
    assert portrait.k == 2 and portrait.reason == ""
    p = S.scenario_of(setting).params
    again = phase_portrait(p, 2, kappa1_range=(0.0, 2 * PI), rho1_range=(0.0, 6.0), grid=(41, 31))
    np.testing.assert_array_equal(portrait.data.d_kappa1, again.d_kappa1)
    assert portrait.data.asymptote_kappa1 == pytest.approx(5 * PI / 6)
    assert S.portrait_of(S.Setting()) is None
    # the spiral's own path: from the ring start (kappa_1 = 5 pi/3, rho_1 = sqrt 3) towards
    # the asymptote while rho_1 grows
    with_run = S.portrait_of(setting, motion=S.motion_of(setting))
    assert with_run.run_kappa1[0] == pytest.approx(5 * PI / 3)
    assert with_run.run_rho1[0] == pytest.approx(math.sqrt(3))
    assert abs(with_run.run_kappa1[-1] - portrait.data.asymptote_kappa1) < 0.05
    assert with_run.run_rho1[-1] > 10 * with_run.run_rho1[0]
    assert S.portrait_of(setting, k=1).k == 1
    with pytest.raises(InvalidParameterError, match="`k` must be 1 or 2"):
        S.portrait_of(setting, k=3)
    none = S.portrait_of(dataclasses.replace(setting, alpha=(0.1, 0.2, 0.3)))
    assert none.data is None and "one alpha" in none.reason
    moving = S.portrait_of(dataclasses.replace(setting, beacon="drift", beacon_speed=0.1))
    assert moving.data is None and "closed forms do not apply" in moving.reason


def test_session_imports_no_panel():
    code = (
        "import sys; import beaconpursuit.views.explore.session as s; s.theory_of(s.Setting());"
        "print(sorted(m for m in ('panel', 'bokeh') if m in sys.modules))"
    )
    env = _venv_env()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          check=True, timeout=300)  # fmt: skip
    assert done.stdout.strip() == "[]"


def test_every_error_is_typed():
    for bad in (S.Setting(seed=-1), S.Setting(radius=-1.0), S.Setting(initial="grid")):
        with pytest.raises(BeaconPursuitError):
            S.motion_of(bad)


def test_with_n_keeps_the_pattern():
    figure2 = S.Setting()
    assert S.with_n(figure2, 10) == figure2
    for n in range(2, 31):
        alpha = S.with_n(figure2, n).alpha
        assert len(alpha) == n
        assert list(alpha) == sorted(alpha, reverse=True)  # the groups stay in order
        counts = [alpha.count(a) for a in (PI / 6, PI / 7, PI / 8)]
        if n >= 3:
            assert min(counts) >= 1
            share = np.array([3, 3, 4]) * n / 10
            assert np.all(np.abs(np.array(counts) - share) < 1)  # largest remainders
    assert S.with_n(S.Setting(alpha=0.3), 7) == S.Setting(n=7, alpha=0.3)
    assert S.scenario_of(S.with_n(figure2, 20)).params.n == 20
    with pytest.raises(InvalidParameterError, match="`n` must be an integer >= 2"):
        S.with_n(figure2, 1)


def test_setting_from_scenario_overrides():
    shipped = load_scenario(ROOT / "examples" / "circling.toml")
    assert S.setting_from_scenario(shipped, map_m=3).map_m == 3
    with pytest.raises(InvalidParameterError, match="`colour` is not a field of Setting"):
        S.setting_from_scenario(shipped, colour="red")


def test_batched_jacobians_are_minimal_jacobian():
    """The numeric route (minimal_jacobians) evaluates every equilibrium's differences in one
    call: the same matrices as minimal_jacobian, one at a time."""
    from beaconpursuit.theory.equilibria import find_equilibria
    from beaconpursuit.theory.stability import minimal_jacobian, minimal_jacobians

    p = _paper(S.Setting(n=20, alpha=tuple(0.01 * np.sin(np.arange(20)))))
    eqs = list(find_equilibria(p))
    batched = minimal_jacobians(p, eqs)
    assert batched.shape == (38, 59, 59)
    for e, J in zip(eqs, batched, strict=True):
        np.testing.assert_allclose(J, minimal_jacobian(p, e), rtol=0, atol=1e-12)


def test_simulate_refusals_get_the_command_lines_message(tmp_path):
    """Values the scenario reader passes but simulate refuses (frames beyond the memory)."""
    setting = S.Setting(t_end=1e10)
    with pytest.raises(ScenarioError) as info:
        S.motion_of(setting)
    path = tmp_path / "big.toml"
    path.write_text(S.scenario_toml(setting))
    result = CliRunner().invoke(cli, ["run", str(path), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    line = result.output.strip().splitlines()[-1]
    ours = str(info.value)
    assert ours.startswith("integrator.save_every: the saved frames need 25.6 TB")
    assert line.startswith("error: " + ours.split(", more than")[0])


def test_no_nan_reaches_the_page():
    """Random settings (seeded): every number the page shows is finite, every message one
    line, or the setting is refused with the command line's one line."""
    rng = np.random.default_rng(2023)
    for _ in range(12):
        n = int(rng.integers(3, 13))
        common = rng.random() < 0.5
        alpha = float(rng.uniform(-PI, PI)) if common else tuple(rng.uniform(-1.5, 1.5, n))
        setting = S.Setting(
            n=n, lam=float(rng.uniform(0.05, 0.95)), mu=float(rng.uniform(0.3, 2.5)),
            alpha0=float(rng.uniform(-PI, PI)), alpha=alpha, seed=int(rng.integers(0, 1000)),
            t_end=10.0,
        )  # fmt: skip
        theory = S.theory_of(setting)
        for row in theory.rows:
            assert all(math.isfinite(v) for v in (row.rho_b, row.spectral_abscissa,
                                                  row.frequency, row.angular_speed))  # fmt: skip
        data = S.map_of(setting, size=(21, 11))
        assert np.isfinite(data.spectral_abscissa).all() and np.isfinite(data.point).all()
        try:
            motion = S.motion_of(setting, frames=50)
        except ScenarioError as err:
            refused = str(err)
            motion = None
        if motion is None:
            assert refused.startswith("integrator.dt: step too large")
            continue
        for a in (motion.times, motion.positions, motion.headings, motion.rho_b, motion.beacon):
            assert np.isfinite(a).all()
        assert "\n" not in motion.message and motion.message


def test_theory_key_names_what_the_theory_reads():
    base = S.Setting()
    others = dict(seed=3, initial="ring", radius=2.0, min_separation=0.2, direction=-1,
                  t_end=20.0, dt=0.02, save_every=5, map_x="lam", map_x_range=(0.1, 0.9),
                  map_y="mu", map_y_range=(0.5, 2.0), map_m=3)  # fmt: skip
    assert set(others) | set(S.THEORY_FIELDS) == {f.name for f in dataclasses.fields(S.Setting)}
    changed = dataclasses.replace(base, **others)
    assert S.theory_key(changed) == S.theory_key(base)
    assert S.theory_of(changed) == S.theory_of(base)
    assert S.theory_key(dataclasses.replace(base, lam=0.4)) != S.theory_key(base)


def _wrapped_gap(shape: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    gap = shape - predicted
    gap[:, [1, 2, 4]] = (gap[:, [1, 2, 4]] + np.pi) % (2 * np.pi) - np.pi  # the angles
    return np.abs(gap)


@pytest.mark.parametrize(
    "setting",
    [S.Setting(), S.Setting(graph="step", graph_step=3)],
    ids=["figure2", "figure2-ring-i+3"],
)
def test_the_run_ends_on_the_shape_theorem1_predicts(setting):
    m = S.motion_of(setting, frames=200)
    assert m.shape.shape == (m.times.size, setting.n, 5)
    np.testing.assert_allclose(m.shape[..., 3], m.rho_b, rtol=0, atol=1e-12)
    assert m.predicted_shape is not None and m.predicted_shape.shape == (setting.n, 5)
    # every agent's five shape variables against eqn:equilibriumValuesFromTheorem, row i =
    # agent i also when the ring runs i -> i + 3 (the equilibrium is in pursuit order)
    assert _wrapped_gap(m.shape[-1].copy(), m.predicted_shape).max() < 1e-6
    assert not np.allclose(m.predicted_shape[0], m.predicted_shape[-1])  # per-agent alpha_i


def test_no_predicted_shape_without_an_equilibrium():
    m = S.motion_of(S.preset("Figure 4"), frames=50)
    assert m.predicted_shape is None and np.isfinite(m.shape).all()
