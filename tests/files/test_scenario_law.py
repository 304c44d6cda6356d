"""The [law] table of scenario files: law, pursuit graph, beacons; bad input; round trips."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import user_laws
from beaconpursuit import ScenarioError
from beaconpursuit.files.scenario import load_scenario, parse_scenario, scenario_from_dict
from beaconpursuit.files.toml import dumps_toml, loads_toml
from beaconpursuit.system.beacons import Circle, ConstantVelocity, Custom, Fixed, Waypoints
from beaconpursuit.system.laws import PAPER_LAW, LawSetup
from law_family import needs_lambda_zero, needs_setup

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
LAW_EXAMPLES = ("moving_beacon", "two_beacons", "lambda_zero")
pi = math.pi

BASE = {
    "name": "law",
    "params": {"n": 6, "lam": 0.5, "mu": 1.0, "alpha": "pi/6", "alpha0": "pi/4"},
    "initial": {"kind": "random", "seed": 5, "radius": 3.0},
    "time": {"t_end": 1.0},
}


def with_law(law, **params):
    data = copy.deepcopy(BASE)
    data["law"] = law
    data["params"].update(params)
    return data


def motions(setup):
    return None if setup.beacons is None else [b.to_dict() for b in setup.beacons]


# -- the default ---------------------------------------------------------------------------------


def test_no_law_table_is_the_papers_system():
    s = scenario_from_dict(BASE)
    assert s.setup.law is PAPER_LAW and s.setup.is_default()
    assert s.setup.graph is None and s.setup.beacons is None and s.setup.beacon_of is None
    assert s.law_table is None and "law" not in s.to_dict()
    assert not {"law", "graph", "beacons", "beacon_of"} & set(s.simulate_arguments())


def test_a_law_table_of_defaults_is_recorded_but_runs_as_the_paper():
    s = scenario_from_dict(with_law({}))
    assert s.setup.is_default()
    assert s.to_dict()["law"] == {"name": "paper", "graph": "ring"}
    assert s.to_dict()["params"]["beacon"] == [0.0, 0.0]
    assert not {"law", "graph", "beacons", "beacon_of"} & set(s.simulate_arguments())


# -- graphs --------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("graph", "successor", "spelling"),
    [
        ("ring", None, "ring"),
        ({"step": 1}, None, "ring"),
        ({"step": 7}, None, "ring"),  # 7 = 1 mod 6
        ("chain", [1, 2, 3, 4, 5, -1], "chain"),
        ({"step": 2}, [2, 3, 4, 5, 0, 1], {"step": 2}),
        ({"step": -1}, [5, 0, 1, 2, 3, 4], {"step": -1}),
        ({"cycles": [3, 3]}, [1, 2, 0, 4, 5, 3], {"cycles": [3, 3]}),
        ({"cycles": [2, 4]}, [1, 0, 3, 4, 5, 2], {"cycles": [2, 4]}),
        ({"successor": [1, 2, 0, 4, 5, 0]}, [1, 2, 0, 4, 5, 0], {"successor": [1, 2, 0, 4, 5, 0]}),
    ],
)
def test_graphs(graph, successor, spelling):
    s = scenario_from_dict(with_law({"graph": graph}))
    if successor is None:
        assert s.setup.graph is None
    else:
        assert list(s.setup.graph.successor) == successor
    assert s.to_dict()["law"]["graph"] == spelling
    again = scenario_from_dict(s.to_dict())
    assert again.setup.graph == s.setup.graph


def test_the_graph_decides_whether_the_closed_forms_apply():
    one_cycle = scenario_from_dict(with_law({"graph": {"step": 5}}))  # 0 -> 5 -> 4 -> ...
    assert one_cycle.setup.closed_forms_apply(one_cycle.params) is None
    two = scenario_from_dict(with_law({"graph": {"cycles": [3, 3]}}))
    assert "not one cycle" in two.setup.closed_forms_apply(two.params)
    assert {"law", "graph"} <= set(two.simulate_arguments())


# -- beacons -------------------------------------------------------------------------------------


def test_every_motion_is_read_with_its_keys():
    law = {
        "beacon_of": [0, 1, 2, 3, 4, 4],
        "beacons": [
            {"motion": "fixed", "at": [1.0, -2.0]},
            {"motion": "constant_velocity", "start": [0, 1], "velocity": [0.1, -0.05]},
            {"motion": "circle", "center": [1, 1], "radius": 2, "omega": "pi/50", "phase": "pi/3"},
            {"motion": "waypoints", "points": [[0, 0], [3, 0], [3, 4]], "speed": 0.5, "loop": True},
            {"motion": "custom", "path": "user_laws:figure_eight", "params": [2.0, 0.1]},
        ],
    }
    s = scenario_from_dict(with_law(law))
    fixed, drift, circle, way, custom = s.setup.beacons
    assert isinstance(fixed, Fixed) and isinstance(drift, ConstantVelocity)
    assert isinstance(circle, Circle) and isinstance(way, Waypoints) and isinstance(custom, Custom)
    assert s.setup.beacon_of == (0, 1, 2, 3, 4, 4)
    t = np.array([0.0, 1.5, 7.0, 13.0])
    # each motion against its formula, written here
    np.testing.assert_array_equal(fixed.position(t), [[1.0, -2.0]] * 4)
    np.testing.assert_allclose(drift.position(t), np.c_[0.1 * t, 1 - 0.05 * t], rtol=1e-15)
    a = pi / 50 * t + pi / 3
    np.testing.assert_allclose(circle.position(t), np.c_[1 + 2 * np.cos(a), 1 + 2 * np.sin(a)])
    # waypoints: 3 along x (6 time units at speed 0.5), 4 up (8), 5 back (10); loop of 24
    expected = [[0, 0], [0.75, 0], [3, 0.5], [3, 3.5]]
    np.testing.assert_allclose(way.position(t), expected, atol=1e-12)
    np.testing.assert_allclose(way.position(t + 24.0), expected, atol=1e-12)
    assert custom.path is user_laws.figure_eight and custom.params == (2.0, 0.1)
    np.testing.assert_allclose(
        custom.position(t), np.c_[2 * np.sin(0.1 * t), 2 * np.sin(0.1 * t) * np.cos(0.1 * t)]
    )
    table = s.to_dict()["law"]
    assert "beacon" not in s.to_dict()["params"]
    assert table["beacons"][2] == {
        "motion": "circle", "center": [1.0, 1.0], "radius": 2.0, "omega": pi / 50, "phase": pi / 3
    }  # fmt: skip
    assert table["beacons"][4]["path"] == "user_laws:figure_eight"
    assert "moves" in s.setup.closed_forms_apply(s.params) or "beacons" in (
        s.setup.closed_forms_apply(s.params)
    )


def test_motion_defaults_are_filled_in():
    law = {"beacons": [{"motion": "circle", "radius": 1.5, "omega": 0.1}]}
    table = scenario_from_dict(with_law(law)).to_dict()["law"]
    assert table["beacons"] == [
        {"motion": "circle", "center": [0.0, 0.0], "radius": 1.5, "omega": 0.1, "phase": 0.0}
    ]


def test_the_start_is_about_the_first_beacon():
    law = {"beacons": [{"motion": "circle", "center": [4, 0], "radius": 1, "omega": 0.1}]}
    data = with_law(law)
    data["initial"] = {"kind": "ring", "radius": 0.5}
    s = scenario_from_dict(data)
    d = np.hypot(*(s.initial.state[:, :2] - [5.0, 0.0]).T)  # the beacon at t = 0
    np.testing.assert_allclose(d, 0.5, rtol=1e-12)


def test_a_user_law_is_imported():
    s = scenario_from_dict(with_law({"name": "user_laws:SAME_AS_PAPER"}))
    assert s.setup.law is user_laws.SAME_AS_PAPER
    assert not s.setup.is_default()
    assert "same-as-paper" in s.setup.closed_forms_apply(s.params)
    assert s.simulate_arguments()["law"] is user_laws.SAME_AS_PAPER
    assert scenario_from_dict(s.to_dict()).setup.law is user_laws.SAME_AS_PAPER


def test_a_module_that_fails_to_import_is_one_line(tmp_path):
    (tmp_path / "broken_laws_1.py").write_text("raise RuntimeError('first\\nsecond')\n")
    (tmp_path / "s.toml").write_text(dumps_toml(with_law({"name": "broken_laws_1:LAW"})))
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "s.toml")
    assert str(info.value) == (
        "law.name: cannot import module 'broken_laws_1': RuntimeError: first second"
    )


def test_a_module_beside_the_scenario_file_is_found(tmp_path):
    (tmp_path / "beside_laws_1.py").write_text(
        "from beaconpursuit.system.laws import PAPER_LAW as LAW\n"
        "import numba\n"
        "@numba.njit\n"
        "def still(t, p0, p1, p2, p3, p4, p5):\n"
        "    return p0, p1\n"
    )
    text = dumps_toml(
        with_law(
            {"name": "beside_laws_1:LAW",
             "beacons": [{"motion": "custom", "path": "beside_laws_1:still", "params": [1, 2]}]}
        )
    )  # fmt: skip
    (tmp_path / "s.toml").write_text(text)
    s = load_scenario(tmp_path / "s.toml")
    assert s.setup.law is PAPER_LAW
    np.testing.assert_array_equal(s.setup.beacons[0].position([3.0]), [[1.0, 2.0]])


# -- round trips ---------------------------------------------------------------------------------

ROUND_TRIPS = [
    {},
    {"graph": "chain"},
    {"graph": {"step": 2}, "name": "user_laws:SAME_AS_PAPER"},
    {"graph": {"cycles": [3, 3]}, "beacon_of": [0, 0, 0, 1, 1, 1],
     "beacons": [{"motion": "fixed", "at": [-3, 0]},
                 {"motion": "waypoints", "points": [[3, 0], [3, 2]], "speed": 0.1}]},
    {"beacons": [{"motion": "custom", "path": "user_laws:figure_eight", "params": [1.0]}]},
    {"beacons": [{"motion": "constant_velocity", "velocity": [0.01, 0.0]}]},
]  # fmt: skip


@pytest.mark.parametrize("law", ROUND_TRIPS, ids=range(len(ROUND_TRIPS)))
def test_scenario_to_toml_and_back(law):
    s = scenario_from_dict(with_law(law))
    text = s.to_toml()
    again = parse_scenario(text)
    assert again.to_dict() == s.to_dict()
    assert again.to_toml() == text
    assert tomllib.loads(text) == s.to_dict()
    assert again.setup.law is s.setup.law and again.setup.graph == s.setup.graph
    assert again.setup.beacon_of == s.setup.beacon_of and motions(again.setup) == motions(s.setup)
    np.testing.assert_array_equal(again.initial.state, s.initial.state)
    assert s.simulate_arguments()["attrs"]["scenario"]["law"] == s.to_dict()["law"]


@pytest.mark.parametrize("name", LAW_EXAMPLES)
def test_the_law_examples_round_trip(name):
    text = (EXAMPLES / f"{name}.toml").read_text()
    data = loads_toml(text)
    data["params"]["lam"] = data["params"]["lam"] or 0.5  # lambda = 0: see test_lambda_zero_...
    s = scenario_from_dict(data)
    assert not s.setup.is_default() or name == "lambda_zero"
    assert parse_scenario(s.to_toml()).to_dict() == s.to_dict()


def test_dumps_toml_quotes_what_toml_needs():
    data = {"description": 'a "quoted"\nline\\', "x y": 1, "f": [1e-9, -0.0, 2.5], "b": False}
    assert tomllib.loads(dumps_toml(data)) == data
    for bad in (None, math.nan, math.inf, object()):
        with pytest.raises(ScenarioError, match=r"^v: cannot write"):
            dumps_toml({"v": bad})


# -- the examples --------------------------------------------------------------------------------


def test_moving_beacon_example():
    s = load_scenario(EXAMPLES / "moving_beacon.toml")
    (beacon,) = s.setup.beacons
    assert isinstance(beacon, Circle) and beacon.omega > 0
    assert beacon.velocity_bound() < 0.1 * s.params.speed.min()  # a slowly moving beacon
    assert s.setup.closed_forms_apply(s.params) == "the beacon moves (circle)"


def test_two_beacons_example():
    s = load_scenario(EXAMPLES / "two_beacons.toml")
    succ, of = np.array(s.setup.graph.successor), np.array(s.setup.beacon_of)
    assert len(s.setup.beacons) == 2 and sorted(of.tolist()) == [0, 0, 0, 1, 1, 1]
    assert np.sum(of[succ] != of) == 1  # one pursuit link between the groups
    assert s.setup.closed_forms_apply(s.params) == "there are 2 beacons"
    # every agent starts at distance 1 from its own beacon
    where = np.array([b.position(0.0) for b in s.setup.beacons])[of]
    np.testing.assert_allclose(np.hypot(*(s.initial.state[:, :2] - where).T), 1.0, atol=1e-3)


@needs_lambda_zero
def test_lambda_zero_example():
    s = load_scenario(EXAMPLES / "lambda_zero.toml")
    assert s.params.lam == 0.0
    assert "outside the open interval (0, 1)" in s.setup.closed_forms_apply(s.params)


def test_lambda_zero_example_keys_other_than_lam():
    data = loads_toml((EXAMPLES / "lambda_zero.toml").read_text())
    assert data["params"]["lam"] == 0.0
    data["params"]["lam"] = 0.5
    s = scenario_from_dict(data)
    assert s.to_dict()["law"] == {"name": "paper", "graph": "ring"}
    assert s.params.alpha[0] == pytest.approx(pi / s.params.n)


@needs_setup
def test_a_run_records_the_resolved_law_table(tmp_path):
    from beaconpursuit.files.store import read_trajectory, write_netcdf
    from beaconpursuit.simulation.simulate import simulate

    s = scenario_from_dict(with_law(ROUND_TRIPS[3]))
    traj = simulate(**s.simulate_arguments())
    write_netcdf(traj, tmp_path / "r.nc")
    recorded = read_trajectory(tmp_path / "r.nc").attrs["scenario"]
    assert recorded["law"] == s.to_dict()["law"]
    replay = scenario_from_dict(recorded)
    assert motions(replay.setup) == motions(s.setup) and replay.setup.graph == s.setup.graph


# -- bad input -----------------------------------------------------------------------------------

BAD = [
    ({"nmae": "paper"}, {}, "law.nmae: unknown key (did you mean name?)"),
    ({"name": 1}, {}, "law.name: must be a string"),
    ({"name": "saturated"}, {}, 'law.name: must be "paper" or "module:ATTRIBUTE"'),
    ({"name": "no_such_module_xyz:LAW"}, {}, "law.name: cannot import module 'no_such_module_xyz'"),
    ({"name": "user_laws:NOPE"}, {}, "law.name: module 'user_laws' has no attribute 'NOPE'"),
    ({"name": "user_laws:NOT_A_LAW"}, {}, "law.name: 'user_laws:NOT_A_LAW' must name a"),
    ({"name": "user_laws:"}, {}, 'law.name: must read "module:attribute"'),
    ({"graph": "star"}, {}, 'law.graph: must be "ring", "chain"'),
    ({"graph": 2}, {}, "law.graph: must be a table"),
    ({"graph": {"step": 6}}, {}, "law.graph.step: must not be a multiple of n = 6"),
    ({"graph": {"step": 1.5}}, {}, "law.graph.step: must be an integer"),
    ({"graph": {"cycles": [3, 2]}}, {}, "law.graph.cycles: the cycle sizes must add up to n = 6"),
    ({"graph": {"cycles": [5, 1]}}, {}, "law.graph.cycles[1]: must be"),
    ({"graph": {"successor": [1, 2, 0]}}, {}, "law.graph.successor: must list n = 6 successors"),
    ({"graph": {"successor": [1, 2, 0, 4, 5, 9]}}, {}, "law.graph.successor[5]: must be an agent"),
    ({"graph": {"successor": [0, 2, 0, 4, 5, 3]}}, {}, "law.graph: agent 1 cannot pursue itself"),
    ({"graph": {"step": 2, "cycles": [6]}}, {}, "law.graph: must hold exactly one of"),
    ({"graph": {"spoke": 2}}, {}, "law.graph.spoke: unknown key"),
    ({"beacon_of": [0, 0]}, {}, "law.beacon_of: must list n = 6 beacons"),
    ({"beacon_of": "all"}, {}, "law.beacon_of: must be a non-empty list of integers"),
    ({"beacon_of": [0, 0, 0, 1, 1, 1]}, {}, "law.beacon_of[3]: must be a beacon index in 0 .. 0"),
    ({"beacons": [{"motion": "fixed"}] * 2}, {}, "law.beacon_of: required with 2 beacons"),
    ({"beacons": [{"motion": "fixed"}]}, {"beacon": [1.0, 0.0]}, "params.beacon: give the beacon"),
    ({"beacons": 3}, {}, "law.beacons: must be one or more [[law.beacons]] tables"),
    ({"beacons": [3]}, {}, "law.beacons[0]: must be a table"),
    ({"beacons": [{"at": [0, 0]}]}, {}, "law.beacons[0].motion: required key is missing"),
    ({"beacons": [{"motion": "spiral"}]}, {}, "law.beacons[0].motion: must be one of 'fixed'"),
    ({"beacons": [{"motion": "circle", "omega": 1.0}]}, {},
     "law.beacons[0].radius: required key is missing"),
    ({"beacons": [{"motion": "circle", "radius": -1.0, "omega": 1.0}]}, {},
     "law.beacons[0].radius: must be finite and >= 0, got -1.0"),
    ({"beacons": [{"motion": "circle", "radius": 1, "omega": 1, "speed": 2}]}, {},
     "law.beacons[0].speed: unknown key"),
    ({"beacons": [{"motion": "constant_velocity", "velocity": "fast"}]}, {},
     "law.beacons[0].velocity: must be a point [x, y]"),
    ({"beacons": [{"motion": "waypoints", "points": [[0, 0]], "speed": 1}]}, {},
     "law.beacons[0].points: must be a list of at least 2 points"),
    ({"beacons": [{"motion": "waypoints", "points": [[0, 0], [1, 0]], "speed": 0}]}, {},
     "law.beacons[0].speed: must be"),
    ({"beacons": [{"motion": "custom", "path": "user_laws:not_compiled"}]}, {},
     "law.beacons[0].path: 'user_laws:not_compiled' must name a numba-compiled function"),
    ({"beacons": [{"motion": "custom", "path": "user_laws:figure_eight", "params": [0] * 7}]},
     {}, "law.beacons[0].params: must hold at most 6 values"),
    ({"beacons": [{"motion": "custom", "path": "nowhere_xyz:f"}]}, {},
     "law.beacons[0].path: cannot import module 'nowhere_xyz'"),
]  # fmt: skip


@pytest.mark.parametrize(("law", "params", "message"), BAD, ids=[m for _, _, m in BAD])
def test_bad_law_tables(law, params, message):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(with_law(law, **params))
    text = str(info.value)
    assert text.startswith(message), text
    assert "\n" not in text and "`" not in text
    assert info.value.key == message.split(":")[0]


def test_the_law_must_be_a_table():
    with pytest.raises(ScenarioError, match=r"^law: must be a table \(\[law\]\)"):
        scenario_from_dict({**BASE, "law": "paper"})


def test_setups_are_frozen():
    s = scenario_from_dict(with_law(ROUND_TRIPS[3]))
    assert isinstance(s.setup, LawSetup)
    with pytest.raises(TypeError):
        s.law_table["graph"] = "ring"
