"""``equilibria``: every equilibrium of Theorem 1 accounted for, coincident ones included.

The counts are checked against an enumeration written here from the closed forms of Theorem 1
(every sigma in {-1, 1}^n and every m, no canonical naming: duplicates are removed by the
shape they give), with coincident agents found from the positions about the beacon.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_OK, cli
from beaconpursuit.files.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
CIRCLING = ROOT / "examples" / "circling.toml"


def _wrap(a):
    return np.mod(a + np.pi, 2 * np.pi) - np.pi


def _theorem1(params, tol=1e-9):
    """{(direction, rounded kappa): coincident pairs} from the closed forms of Theorem 1."""
    n, lam, mu, a0 = params.n, params.lam, params.mu_common, params.alpha0
    alpha = np.asarray(params.alpha, float)
    found = {}
    for sigma in itertools.product((1, -1), repeat=n):
        sig = np.array(sigma, float)
        q = int(sig.sum())  # 2M - n
        if q == 0:
            continue
        M = (q + n) // 2
        for m in range(2 * abs(q)):
            a = ((m + M - n) * math.pi - alpha.sum()) / q
            kappa = 0.5 * math.pi * (1 - sig) + alpha + sig * a
            for s in (1, -1):
                den = lam * math.cos(a0) + s * (1 - lam) * math.sin(a)
                if den <= tol:
                    continue
                rho_b = lam / (mu * den)
                rho = 2 * s * rho_b * np.sin(kappa)
                if np.any(rho / (2 * rho_b) <= tol):
                    continue
                phi = np.concatenate([[0.0], np.cumsum(2 * kappa[:-1])])
                gap = np.abs(_wrap(phi[:, None] - phi[None, :]))
                pairs = tuple(zip(*np.nonzero(np.triu(gap <= 1e-9, k=1)), strict=True))
                key = (s, tuple(np.round(_wrap(kappa), 7) + 0.0))
                found[key] = tuple((int(i), int(j)) for i, j in pairs)
    return found


@pytest.fixture(scope="module")
def independent():
    return _theorem1(load_scenario(CIRCLING).params)


def _key(row):
    return (row["direction"], tuple(np.round(_wrap(np.array(row["kappa"])), 7) + 0.0))


def test_figure_2_counts_913_per_direction(independent):
    per_direction = {s: sum(k[0] == s for k in independent) for s in (1, -1)}
    coincident = {s: sum(k[0] == s and bool(p) for k, p in independent.items()) for s in (1, -1)}
    assert per_direction == {1: 913, -1: 913}
    assert coincident == {1: 130, -1: 130}


def test_all_branches_count_the_left_out_on_stderr(independent):
    result = CliRunner().invoke(cli, ["equilibria", str(CIRCLING), "--branch", "all", "--json"])
    assert result.exit_code == EXIT_OK, result.output
    rows = json.loads(result.stdout)
    assert len(rows) == 2 * 783
    assert {_key(r) for r in rows} == {k for k, p in independent.items() if not p}
    assert all(r["coincident"] == [] for r in rows)
    left = sum(bool(p) for p in independent.values())
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"note: left out {left} equilibria")
    assert "--include-coincident" in lines[0]


def test_include_coincident_lists_and_flags_them(independent):
    result = CliRunner().invoke(
        cli,
        ["equilibria", str(CIRCLING), "--branch", "all", "--include-coincident", "--json"],
    )
    assert result.exit_code == EXIT_OK, result.output
    rows = json.loads(result.stdout)
    assert len(rows) == 2 * 913
    assert result.stderr == ""
    got = {_key(r): tuple(tuple(p) for p in r["coincident"]) for r in rows}
    assert got == independent
    assert sum(bool(r["coincident"]) for r in rows) == 260


def test_include_coincident_table_and_csv():
    runner = CliRunner()
    table = runner.invoke(cli, ["equilibria", str(CIRCLING), "--include-coincident"])
    assert table.exit_code == EXIT_OK
    assert "coincident agents" in table.stdout and "4=6 5=7" in table.stdout  # 1-based
    for fmt, delimiter in (("csv", ","), ("tsv", "\t")):
        out = runner.invoke(
            cli, ["equilibria", str(CIRCLING), "--include-coincident", "--format", fmt]
        )
        assert out.exit_code == EXIT_OK, out.output
        rows = list(csv.DictReader(io.StringIO(out.stdout), delimiter=delimiter))
        assert len(rows) == 18  # m = 1..9 and 11..19 on the leftmost branch, m = 5 and 15 too
        assert {r["coincident"] for r in rows if r["m"] in ("5", "15")} == {"4=6 5=7"}
        assert all(r["coincident"] == "" for r in rows if r["m"] not in ("5", "15"))
        assert float(rows[1]["rho_b"]) == pytest.approx(1.1290967746731078, rel=1e-15)
