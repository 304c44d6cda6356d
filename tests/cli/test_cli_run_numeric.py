"""`run` where the closed forms do not apply: Newton's relative equilibrium from the end state.

The open chain 1 -> 2 -> ... -> n with its head on the beacon alone settles with every agent on
the head's circle: the beacon-only law circles at radius 1 / (mu_b cos alpha_0), turning at
speed / radius. The line `run` prints must say so, with the stability that numeric_stability
finds, and the JSON must carry the same numbers.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from click.testing import CliRunner

from beaconpursuit.cli import EXIT_OK, cli

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

CHAIN = """
name = "chain"
[params]
n = 4
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[law]
graph = "chain"
[initial]
kind = "ring"
radius = 1.5
[time]
t_end = 150.0
[integrator]
method = "rk4"
dt = 0.01
save_every = 100
"""


def _run(tmp_path, scenario, *extra):
    out = tmp_path / "out"
    result = CliRunner().invoke(cli, ["run", str(scenario), "--out", str(out), *extra])
    assert result.exit_code == EXIT_OK, result.output
    return result.stdout


def test_a_settled_chain_prints_its_numeric_equilibrium(tmp_path):
    path = tmp_path / "chain.toml"
    path.write_text(CHAIN)
    text = _run(tmp_path, path)
    line = next(x for x in text.splitlines() if x.startswith("numeric relative equilibrium"))
    got = re.search(r"beacons ([\d.]+) \.\. ([\d.]+), turning rates ([\d.]+) \.\. ([\d.]+); "
                    r"(\w+) \(spectral abscissa (-?[\d.e-]+)\)", line)  # fmt: skip
    assert got, line
    radius = 1.0 / math.cos(math.pi / 4)
    lo, hi, w_lo, w_hi = (float(got.group(k)) for k in range(1, 5))
    assert abs(lo - radius) < 1e-7 and abs(hi - radius) < 1e-7
    assert abs(w_lo - 1 / radius) < 1e-5 and abs(w_hi - 1 / radius) < 1e-5
    assert got.group(5) == "stable" and float(got.group(6)) < 0


def test_the_json_carries_the_numeric_equilibrium(tmp_path):
    path = tmp_path / "chain.toml"
    path.write_text(CHAIN)
    summary = json.loads(_run(tmp_path, path, "--json"))
    num = summary["numeric_equilibrium"]
    assert num["converged"] and num["verdict"] == "stable"
    assert max(abs(r - math.sqrt(2.0)) for r in num["radius"]) < 1e-7
    assert summary["equilibrium"] is None and "not one cycle" in summary["closed_forms"]


def test_a_polygon_circling_off_the_beacon_is_no_equilibrium_about_it(tmp_path):
    """lambda = 0: the pentagon circles its own centre, not the beacon."""
    text = _run(tmp_path, EXAMPLES / "lambda_zero.toml")
    assert "numeric relative equilibrium: none about the beacons near the end state" in text


def test_a_moving_beacon_looks_for_none(tmp_path):
    text = _run(tmp_path, EXAMPLES / "moving_beacon.toml")
    assert "closed forms do not apply: the beacon moves (circle)" in text
    assert "numeric relative equilibrium" not in text
