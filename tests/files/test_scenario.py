"""TOML scenarios: the examples, angle expressions, the resolved form, every kind of bad input."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from beaconpursuit import ScenarioError
from beaconpursuit.files.scenario import (
    INTEGRATOR_DEFAULTS,
    load_scenario,
    parse_scenario,
    scenario_error,
    scenario_from_dict,
)
from beaconpursuit.files.toml import eval_angle
from beaconpursuit.simulation.simulate import simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
pi = math.pi

BASE = {
    "name": "base",
    "params": {"n": 3, "lam": 0.5, "mu": 1.0, "alpha": "pi/6", "alpha0": "pi/4"},
    "initial": {"kind": "random", "seed": 5, "radius": 2.0},
    "time": {"t_end": 1.0},
}

BASE_TOML = """
name = "base"
[params]
n = 3
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 5
radius = 2.0
[time]
t_end = 1.0
"""


def variant(**sections):
    """BASE with some tables updated; a value None deletes that key."""
    data = copy.deepcopy(BASE)
    for section, changes in sections.items():
        if not isinstance(changes, dict):
            data[section] = changes
            continue
        table = data.setdefault(section, {})
        if changes.get("kind") is not None and section == "initial":
            table.clear()
        for key, value in changes.items():
            if value is None:
                table.pop(key, None)
            else:
                table[key] = value
    return data


# -- the examples --------------------------------------------------------------------------------


def test_circling_example_is_figure_2():
    s = load_scenario(EXAMPLES / "circling.toml")
    assert s.name == "circling"
    p = s.params
    assert p.n == 10 and p.lam == 0.5
    np.testing.assert_allclose(p.alpha, [pi / 6] * 3 + [pi / 7] * 3 + [pi / 8] * 4, rtol=0)
    np.testing.assert_allclose(p.alpha_b, pi / 4, rtol=0)
    np.testing.assert_array_equal(p.mu, 1.0)
    np.testing.assert_array_equal(p.mu_b, 1.0)  # mu_b defaults to mu (A2)
    assert p.satisfies_a1_a3() and not p.satisfies_a4()
    assert s.initial.kind == "random" and s.seed == 19
    assert s.integrator["dt"] == 0.01 and s.integrator["save_every"] == 10
    assert s.output["netcdf"] and s.output["png"]


def test_circling_example_settles_to_one_circle():
    """Figure 2: every beacon distance equal and constant to 1e-6 over the last 20 time units."""
    s = load_scenario(EXAMPLES / "circling.toml")
    traj = simulate(**s.simulate_arguments())
    assert traj.success, traj.message
    d = traj.beacon_distances()[traj.times >= s.t_span[1] - 20.0]
    assert np.ptp(d) < 1e-6
    # At a circling equilibrium kappa_ib = +-pi/2 and the orbit radius is the beacon distance.
    shape = traj.shape_variables()[-1]
    np.testing.assert_allclose(np.abs(shape[:, 4]), pi / 2, atol=1e-6)
    np.testing.assert_allclose(traj.orbit_radii()[-1], d[-1], rtol=1e-6)


def test_spiral_example_is_figure_4_and_spirals_out():
    s = load_scenario(EXAMPLES / "spiral.toml")
    p = s.params
    assert p.n == 3 and p.lam == 0.5 and p.is_homogeneous()
    assert p.alpha0 == pytest.approx(11 * pi / 12) and p.alpha[0] == pytest.approx(7 * pi / 12)
    np.testing.assert_array_equal(p.mu, 2.0)
    traj = simulate(**{**s.simulate_arguments(), "save_every": 100})
    assert traj.success
    rho_b = traj.beacon_distances()
    assert np.all(np.diff(rho_b[len(rho_b) // 2 :, 0]) > 0)  # still growing
    assert rho_b[-1].min() > 10 * rho_b[0].max()
    np.testing.assert_allclose(rho_b[-1], rho_b[-1, 0], rtol=1e-9)  # the shape is kept


# -- angle expressions ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("pi/6", pi / 6),
        ("7*pi/12", 7 * pi / 12),
        ("-pi/4", -pi / 4),
        ("  11 * pi / 12 ", 11 * pi / 12),
        ("(1 + 2) * pi / 4", 3 * pi / 4),
        ("+2.5", 2.5),
        ("pi - pi/3", 2 * pi / 3),
        ("1e-3", 1e-3),
    ],
)
def test_angle_expressions(text, value):
    assert eval_angle(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "pi**2",
        "2^3",
        "sin(pi)",
        "__import__('os')",
        "pi.real",
        "e",
        "tau",
        "[pi]",
        "pi/0",
        "'pi'",
        "True",
        "1 if pi else 2",
        "lambda: 1",
        "9" * 400,
    ],
)
def test_angle_expressions_refuse_anything_else(text):
    with pytest.raises(ValueError, match=r"."):
        eval_angle(text)


@settings(max_examples=50, deadline=None, derandomize=True)
@given(st.integers(-24, 24), st.integers(1, 24))
def test_angle_fractions_of_pi(p, q):
    assert eval_angle(f"{p}*pi/{q}") == pytest.approx(p * pi / q, abs=1e-15)


# -- the resolved scenario -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "data",
    [
        BASE,
        variant(initial={"kind": "ring", "radius": 1.5, "phase": "pi/3", "direction": -1}),
        variant(initial={"kind": "explicit", "state": [[1, 0, "pi/2"], [0, 1, 0], [-1, 0, 1]]}),
        variant(params={"alpha0": None, "alpha_b": [0.1, 0.2, 0.3], "mu_b": 2.0}),
        variant(output={"dir": "results", "csv": True, "png": False}),
    ],
    ids=["random", "ring", "explicit", "alpha_b", "output"],
)
def test_to_dict_round_trips(data):
    s = scenario_from_dict(data)
    resolved = s.to_dict()
    again = scenario_from_dict(resolved)
    assert again.to_dict() == resolved
    assert again.params == s.params
    np.testing.assert_array_equal(again.initial.state, s.initial.state)
    assert set(resolved) == {"name", "description", "params", "initial", "time"} | {
        "integrator",
        "output",
    }
    assert resolved["integrator"] == dict(INTEGRATOR_DEFAULTS)


def test_text_and_mapping_agree():
    assert parse_scenario(BASE_TOML).to_dict() == scenario_from_dict(BASE).to_dict()


def test_missing_seed_is_drawn_and_recorded():
    data = variant(initial={"kind": "random", "radius": 2.0})
    a, b = scenario_from_dict(data), scenario_from_dict(data)
    assert isinstance(a.seed, int) and a.seed != b.seed
    replay = scenario_from_dict(a.to_dict())
    assert replay.seed == a.seed
    np.testing.assert_array_equal(replay.initial.state, a.initial.state)


def test_simulate_arguments_carry_the_provenance():
    s = parse_scenario(BASE_TOML, source="base.toml")
    traj = simulate(**s.simulate_arguments())
    assert traj.success
    assert traj.attrs["scenario"] == s.to_dict()
    assert traj.attrs["seed"] == 5
    assert traj.attrs["scenario_name"] == "base"
    assert traj.attrs["scenario_source"] == "base.toml"
    assert traj.settings["dt"] == 0.01


def test_name_defaults_to_the_file_stem(tmp_path):
    path = tmp_path / "my_run.toml"
    path.write_text(BASE_TOML.replace('name = "base"', ""))
    s = load_scenario(path)
    assert s.name == "my_run" and s.output["name"] == "my_run" and s.source == str(path)


def test_seeds_reproduce_the_start():
    a, b = scenario_from_dict(BASE), scenario_from_dict(BASE)
    np.testing.assert_array_equal(a.initial.state, b.initial.state)


# -- bad input -----------------------------------------------------------------------------------

BAD = [
    # (data, key, words of the message)
    (variant(params={"lam": 1.2}), "params.lam", "must lie in the closed interval [0, 1], got 1.2"),
    (variant(params={"lam": -1}), "params.lam", "closed interval [0, 1], got -1.0"),
    (variant(params={"lam": "half"}), "params.lam", "must be a number, got string 'half'"),
    (variant(params={"lam": None}), "params.lam", "required key is missing"),
    (variant(params={"n": 1}), "params.n", "must be an integer >= 2, got 1"),
    (variant(params={"n": 3.0}), "params.n", "must be an integer, got float 3.0"),
    (variant(params={"n": True}), "params.n", "must be an integer, got boolean True"),
    (variant(params={"mu": -1.0}), "params.mu", "must be > 0, got -1.0"),
    (variant(params={"mu": [1, -1, 1]}), "params.mu[1]", "must be > 0, got -1.0"),
    (variant(params={"mu": [1, 1]}), "params.mu", "a list of n = 3 values"),
    (variant(params={"mu_b": 0}), "params.mu_b", "must be > 0, got 0.0"),
    (variant(params={"alpha": "pi/x"}), "params.alpha", "unknown name 'x'"),
    (variant(params={"alpha": ["pi", 1, "?"]}), "params.alpha[2]", "angle expression '?'"),
    (variant(params={"alpha": [0.1, 0.2]}), "params.alpha", "list of n = 3 values"),
    (variant(params={"alpha": True}), "params.alpha", "must be an angle"),
    (variant(params={"alpha0": float("nan")}), "params.alpha0", "must be finite"),
    (variant(params={"alpha0": [0.1, 0.2, 0.3]}), "params.alpha0", "must be an angle"),
    (variant(params={"alpha0": None}), "params.alpha0", "required key is missing"),
    (variant(params={"alpha_b": 0.3}), "params.alpha_b", "not both"),
    (variant(params={"speed": 0}), "params.speed", "must be > 0, got 0.0"),
    (variant(params={"beacon": [1.0]}), "params.beacon", "must be a point [x, y]"),
    (variant(params={"beacon": [1.0, "a"]}), "params.beacon[1]", "must be a number"),
    (variant(params={"gain": 1}), "params.gain", "unknown key; expected one of alpha, alpha0"),
    (variant(params=3), "params", "must be a table"),
    (variant(parms={}), "parms", "unknown key (did you mean params?)"),
    (variant(name="a/b"), "name", "only letters, digits"),
    (variant(name=7), "name", "must be a string"),
    (variant(description=["x"]), "description", "must be a string"),
    (variant(time={"t_end": None}), "time.t_end", "required key is missing"),
    (variant(time={"t_end": 0.0}), "time.t_end", "must be greater than t0 = 0, got 0"),
    (variant(time={"t0": 5.0}), "time.t_end", "greater than t0 = 5"),
    (variant(time={"t_end": "10"}), "time.t_end", "must be a number, got string '10'"),
    (variant(time={"t_end": 1.005}), "time.t_end", "whole number of steps"),
    (variant(time={"duration": 3}), "time.duration", "unknown key"),
    (variant(integrator={"stepsize": 0.1}), "integrator.stepsize", "expected one of atol"),
    (variant(integrator={"dt": 0}), "integrator.dt", "must be > 0, got 0"),
    (variant(integrator={"dt": -0.1}), "integrator.dt", "must be > 0"),
    (variant(integrator={"save_every": 0}), "integrator.save_every", "must be >= 1, got 0"),
    (variant(integrator={"save_every": 1.5}), "integrator.save_every", "must be an integer"),
    (variant(integrator={"rtol": -1}), "integrator.rtol", "must be > 0"),
    (variant(integrator={"atol": 0}), "integrator.atol", "must be > 0"),
    (variant(integrator={"collision_distance": -1}), "integrator.collision_distance", ">= 0"),
    (variant(integrator={"method": 4}), "integrator.method", "must be a string"),
    (variant(integrator=[1]), "integrator", "must be a table"),
    (variant(initial={"kind": "grid"}), "initial.kind", "must be one of 'random', 'ring'"),
    (variant(initial={"kind": 3}), "initial.kind", "must be a string"),
    (variant(initial={"radius": -1.0}), "initial.radius", "must be finite and > 0"),
    (variant(initial={"seed": -1}), "initial.seed", "must be >= 0, got -1"),
    (variant(initial={"seed": 1.5}), "initial.seed", "must be an integer"),
    (variant(initial={"state": [[0, 0, 0]]}), "initial.state", "unknown key; expected one of"),
    (variant(initial={"radius": 0.01, "min_separation": 1.0}), "initial", "could not place"),
    (variant(initial={"kind": "ring"}), "initial.radius", "required key is missing"),
    (variant(initial={"kind": "ring", "radius": 1, "direction": 2}), "initial.direction", "+1"),
    (variant(initial={"kind": "ring", "radius": 1, "phase": "pi/"}), "initial.phase", "angle"),
    (variant(initial={"kind": "explicit"}), "initial.state", "required key is missing"),
    (
        variant(initial={"kind": "explicit", "state": [[0, 1, 0], [1, 1, 0]]}),
        "initial.state",
        "must list n = 3 rows [x, y, heading], got a list of 2",
    ),
    (
        variant(initial={"kind": "explicit", "state": [[0, 1, 0], [1, 1], [2, 2, 0]]}),
        "initial.state[1]",
        "must be a row [x, y, heading]",
    ),
    (
        variant(initial={"kind": "explicit", "state": [[0, 1, 0], [1, 1, "x"], [2, 2, 0]]}),
        "initial.state[1][2]",
        "angle expression 'x'",
    ),
    (
        variant(initial={"kind": "explicit", "state": [[0, 1, 0], [2, 2, 1], [0, 1, "pi"]]}),
        "initial.state",
        "agents 1 and 3 coincide",
    ),
    (
        variant(initial={"kind": "explicit", "state": [[0, 1, 0], [0, 0, 1], [2, 2, 0]]}),
        "initial.state",
        "agent 2 sits on the beacon",
    ),
    (variant(output={"png": "yes"}), "output.png", "must be a boolean (true or false)"),
    (variant(output={"name": "../x"}), "output.name", "it names files"),
    (variant(output={"dir": 3}), "output.dir", "must be a string"),
    (variant(output={"format": "png"}), "output.format", "unknown key"),
]


@pytest.mark.parametrize(("data", "key", "words"), BAD, ids=[k for _, k, _ in BAD])
def test_bad_input_names_the_key_the_rule_and_the_value(data, key, words):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.key == key
    assert str(err).startswith(f"{key}: ")
    assert words in str(err)
    assert "\n" not in str(err)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[params\nn = 3\n", "(at line 1, column 8)"),
        ('name = "x"\nname = "y"\n', "(at line 2, column"),
        ("[params]\nn = \n", "line 2"),
        ("[params]\nalpha = pi/6\n", "line 2"),
    ],
)
def test_malformed_toml_gives_line_and_column(text, words):
    with pytest.raises(ScenarioError, match="malformed TOML") as info:
        parse_scenario(text, source="s.toml")
    assert str(info.value).startswith("s.toml: malformed TOML: ")
    assert words in str(info.value)


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('name = "x"\n[time]\nt_end = 1.0\n', "params"),
        (BASE_TOML.split("[initial]")[0], "time"),
    ],
)
def test_missing_tables(text, key):
    with pytest.raises(ScenarioError, match=f"^{key}: required table is missing"):
        parse_scenario(text)


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path)
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(binary)


def test_simulate_errors_map_back_to_keys():
    s = scenario_from_dict(variant(integrator={"method": "euler"}))
    with pytest.raises(ValueError, match="method") as info:
        simulate(**s.simulate_arguments())
    err = scenario_error(info.value)
    assert err.key == "integrator.method" and "got 'euler'" in str(err)
    s = scenario_from_dict(variant(integrator={"collision_pairs": "some"}))
    with pytest.raises(ValueError, match="collision_pairs") as info:
        simulate(**s.simulate_arguments())
    assert scenario_error(info.value).key == "integrator.collision_pairs"
    s = scenario_from_dict(variant(integrator={"kernel": "fastest"}))
    with pytest.raises(ValueError, match="kernel") as info:
        simulate(**s.simulate_arguments())
    assert scenario_error(info.value).key == "integrator.kernel"
    s = scenario_from_dict(variant(integrator={"method": "dopri5", "kernel": "lanes"}))
    with pytest.raises(ValueError, match="'member'"):
        simulate(**s.simulate_arguments())
    plain = scenario_error(ScenarioError("x", key="a.b"))
    assert plain.key == "a.b"


def test_the_kernel_can_be_forced_from_the_scenario():
    """integrator.kernel reaches simulate: the run records the kernel it ran, and every RK4
    kernel gives the same bits."""
    runs = {}
    for kernel in ("auto", "lanes", "member"):
        s = scenario_from_dict(variant(integrator={"kernel": kernel}))
        assert s.integrator["kernel"] == kernel
        runs[kernel] = simulate(**s.simulate_arguments())
    assert runs["lanes"].settings["kernel"] == "lanes"
    assert runs["member"].settings["kernel"] == "member"
    np.testing.assert_array_equal(runs["lanes"].states, runs["member"].states)
    np.testing.assert_array_equal(runs["auto"].states, runs["member"].states)
