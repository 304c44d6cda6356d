"""`beaconpursuit sweep` over the law family: a [law] table, a beacon_speed axis, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_BAD_INPUT, EXIT_OK, cli
from beaconpursuit.ensembles import SweepSpec, read_sweep, run_sweep
from beaconpursuit.params import PursuitParams
from sweeps import small_sweep

HEAD = small_sweep("moving", replicates=3, seed=4, chunk_size=None, grid=False)

LAW = """
[law]
graph = "ring"
[[law.beacons]]
motion = "circle"
center = [0.0, 0.0]
radius = 2.0
omega = 0.05
"""


def _sweep(tmp_path, text):
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return CliRunner().invoke(cli, ["sweep", str(path), "--out", str(tmp_path / "s.zarr"),
                                    "--json"])  # fmt: skip


def test_a_sweep_file_with_a_law_table_and_a_beacon_speed_axis(tmp_path):
    result = _sweep(tmp_path, HEAD + "[grid]\nbeacon_speed = [0.0]\n" + LAW)
    assert result.exit_code == EXIT_OK, result.output
    summary = json.loads(result.output)
    assert summary["parameters"] == ["beacon_speed"]
    assert summary["law"]["beacons"][0]["motion"] == "circle"
    ds = read_sweep(tmp_path / "s.zarr")
    np.testing.assert_array_equal(ds["beacon_speed"], [0.0])
    # the library's sweep of the same file: the same runs
    p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    ref = run_sweep(SweepSpec(p.replace(beacon=(2.0, 0.0)), replicates=3, seed=4,
                              t_span=(0.0, 20.0), dt=0.05, initial={"kind": "random",
                              "radius": 2.0})).dataset  # fmt: skip
    np.testing.assert_array_equal(ds["final_radius"].isel(beacon_speed=0), ref["final_radius"])


def test_the_table_names_the_law(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(HEAD + "[grid]\nbeacon_speed = { start = 0.0, stop = 0.0, num = 1 }\n" + LAW)
    result = CliRunner().invoke(cli, ["sweep", str(path), "--out", str(tmp_path / "t.zarr")])
    assert result.exit_code == EXIT_OK, result.output
    assert "law paper; pursuit graph ring; beacons: circle" in result.output


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (HEAD + "[grid]\nbeacon_speed = [0.0, 0.1]\n", "needs a moving beacon"),
        (HEAD + "[grid]\nbeacon_speed = [-0.1]\n" + LAW, "grid.beacon_speed[0]: must be >= 0"),
        (HEAD + "[grid]\nbeacon_sped = [0.1]\n" + LAW, "did you mean beacon_speed?"),
        (HEAD + LAW.replace('"circle"', '"orbit"'), "law.beacons[0].motion"),
        (HEAD + LAW.replace("radius = 2.0", "radius = -2.0"), "law.beacons[0]"),
        (HEAD + LAW + "colour = 1\n", "law.beacons[0]"),
        (HEAD + LAW.replace('graph = "ring"', 'graph = "star"'), "law.graph"),
        (HEAD + LAW.replace('graph = "ring"', 'name = "nowhere_at_all:LAW"'), "law.name"),
        (HEAD + "[law]\nshape = 1\n", "law.shape"),
    ],
)
def test_bad_law_tables_and_axes_are_one_line_exit_2(tmp_path, text, words):
    result = _sweep(tmp_path, text)
    assert result.exit_code == EXIT_BAD_INPUT, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    assert words in lines[0]
    assert not (tmp_path / "s.zarr").exists()
