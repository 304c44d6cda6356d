"""The example outputs of docs/cli.md for ``basins --orbits``, ``orbits`` and ``continue``.

Each command is run in a scratch folder and every printed line of the doc with numbers is
compared with the line the command prints now (:func:`test_doc_numbers.check_cli_block`). The
periodic orbits named by ``basins --orbits`` are also checked against ``orbits``: the same two
orbits from two routes (basins' frames against the orbits command's own runs).
"""

from __future__ import annotations

import os
import re

import pytest

from scenarios import hopf_scenario
from test_doc_numbers import DOCS, ROOT, check_cli_block, doc_output

HOPF5 = hopf_scenario("hopf5", lam=0.62)


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    os.symlink(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.slow
def test_cli_basins_orbits(scratch):
    out = check_cli_block(
        "beaconpursuit basins examples/circling.toml --replicates 200 --orbits", min_lines=10
    )
    # the 24 periodic runs of the plain table, split between the two orbits
    counts = re.findall(r"periodic orbit P\d \(T = [-\d.]+, phi = [-\d.]+\)\s*│\s*(\d+)", out)
    plain = doc_output("cli.md", "beaconpursuit basins examples/circling.toml --replicates 200")
    periodic = next(line for line in plain if "│ periodic " in line)
    assert sum(map(int, counts)) == int(periodic.split("│")[2])


@pytest.mark.slow
def test_cli_orbits(scratch):
    out = check_cli_block("beaconpursuit orbits examples/circling.toml --from-runs 20", min_lines=5)
    # the orbits command and basins --orbits find the same periods and precessions
    shown = doc_output("cli.md", "beaconpursuit basins examples/circling.toml --replicates 200 "
                       "--orbits")  # fmt: skip
    numbers = re.compile(r"period ([\d.]+), precession (-?[\d.]+) rad")
    from_basins = {m.groups() for line in shown for m in numbers.finditer(line)}
    from_orbits = {m.groups() for m in numbers.finditer(out)}
    assert from_basins == from_orbits and len(from_orbits) == 2


@pytest.mark.slow
def test_cli_continue(scratch):
    # the file the doc shows, as the doc shows it
    (scratch / "hopf5.toml").write_text(HOPF5)
    assert HOPF5.strip() in (DOCS / "cli.md").read_text(encoding="utf-8")
    out = check_cli_block(
        "beaconpursuit continue hopf5.toml --param lam=0.6:0.66 --m 2 --out diagram.png",
        min_lines=5,
    )
    assert (scratch / "diagram.png").is_file()
    # the prose: the equilibrium's stable points run from the Hopf point to the range's end
    row = next(line for line in out.splitlines() if "│ equilibrium" in line)
    assert row.split("│")[4].strip() == "0.66"
